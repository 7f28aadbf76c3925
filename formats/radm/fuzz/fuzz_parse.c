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

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    /* radm_parse wants 8-byte aligned bytes (zero-copy views): copy. */
    uint8_t *copy = malloc(size ? size : 1);
    if (!copy) return 0;
    if (size) memcpy(copy, data, size);
    radm_asset *a = malloc(sizeof *a);
    if (!a) {
        free(copy);
        return 0;
    }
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
            if (radm_find_patch(a, p->voxel[0], p->voxel[1], p->voxel[2], p->axis) != (int64_t)i) abort();
        }
        if (!(sum == sum)) abort(); /* decoded values are finite by construction */
    }
    free(a);
    free(copy);
    return 0;
}
