/* fuzz_parse: libFuzzer target for the .radm parser and validator.
 * Build: CC=clang cmake -DRADM_FUZZ=ON ...; run: radm_fuzz_parse -dict=radm.dict seeds/
 * tests/container/fuzz_replay.c calls the same entry point on the saved
 * inputs under ctest. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "radm/container.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void count_problem(void *user, const radm_problem *p)
{
    size_t *n = user;
    /* Touch every string so ASan sees a dangling one. */
    *n += strlen(p->name) + strlen(p->spec) + strlen(p->where) + strlen(p->message) > 0;
}

static uint32_t get32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static uint64_t get64(const uint8_t *p) { return (uint64_t)get32(p) | ((uint64_t)get32(p + 4) << 32); }

static void put32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++) p[i] = (uint8_t)(v >> (8 * i));
}

/* Random mutations almost never keep the CRCs right, so most inputs would
 * stop at the first checksum: a second pass recomputes them (and the header's
 * file_size) to let the fuzzer reach the section checks and the decoders. */
static void fix_crcs(uint8_t *b, size_t size)
{
    if (size < RADM_HEADER_SIZE) return;
    uint32_t count = get32(b + 16);
    uint64_t dir = get64(b + 24);
    if (count <= RADM_MAX_SECTIONS && dir <= size && (uint64_t)count * 32 <= size - dir) {
        for (uint32_t i = 0; i < count; i++) {
            uint8_t *e = b + dir + 32 * (uint64_t)i;
            uint64_t off = get64(e + 8), sz = get64(e + 16);
            if (off <= size && sz <= size - off) put32(e + 24, radm_crc32(0, b + off, (size_t)sz));
        }
        put32(b + 40, radm_crc32(0, b + dir, (size_t)count * 32));
    }
    put32(b + 60, radm_crc32(0, b, 60));
}

static void one_input(uint8_t *copy, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    uint8_t *copy = malloc(size ? size : 1);
    if (!copy) return 0;
    if (size) memcpy(copy, data, size);
    one_input(copy, size);
    if (size) memcpy(copy, data, size);
    fix_crcs(copy, size);
    one_input(copy, size);
    free(copy);
    return 0;
}

static void one_input(uint8_t *copy, size_t size)
{
    /* copy is a malloc'd (8-byte aligned) copy: radm_parse wants aligned bytes. */
    radm_asset *a = malloc(sizeof *a);
    if (!a) return;
    radm_error err = {0};
    radm_result r = radm_parse(copy, size, a, &err);
    size_t problems = 0;
    size_t reported = radm_validate(copy, size, count_problem, &problems);
    /* parse and validate must agree on the verdict. */
    if ((r == RADM_OK) != (reported == 0)) abort();
    if (r == RADM_OK) {
        /* Decode a spread of entries and every tile: all reads must stay in bounds. */
        const radm_meta *m = &a->meta;
        uint32_t step = m->matrix_size / 7 + 1;
        float sum = 0;
        for (uint32_t row = 0; row < m->matrix_size; row += step)
            for (uint32_t col = 0; col < m->matrix_size; col += step)
                for (uint32_t ch = 0; ch < m->channel_count; ch++) sum += radm_decode_entry(a, row, col, ch);
        for (uint32_t ty = 0; ty < a->tiles_y; ty++)
            for (uint32_t tx = 0; tx < a->tiles_x; tx++) {
                size_t n = 0;
                const uint8_t *b = radm_tile_blocks(a, tx, ty, &n);
                if (b && n) sum += b[n - 1];
            }
        for (uint32_t i = 0; i < m->patch_count; i += step) {
            float c[3];
            radm_patch_center(m, &a->patches[i], c);
            const radm_patch *p = &a->patches[i];
            /* The face lookup gives part 0; the parts follow it. */
            if (radm_find_patch(a, p->voxel[0], p->voxel[1], p->voxel[2], p->axis) != (int64_t)i - p->part) abort();
            /* The point lookup lands on a patch of the voxel holding the
             * point (not always this one: points may lie half a voxel out). */
            static const float nrm[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
            int64_t q = radm_lookup_patch(a, p->point, nrm[p->axis]);
            if (q < -1 || q >= (int64_t)m->patch_count || (q >= 0 && a->patches[q].axis != p->axis)) abort();
        }
        if (!(sum == sum)) abort(); /* decoded values are finite by construction */
    }
    free(a);
}
