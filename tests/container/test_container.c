/* test_container: round trip through the writer and parser, every truncated
 * length, every single-bit flip, absurd sizes, the worked example of SPEC.md
 * 9.5, the voxel-face lookup, and the atomic file write. */
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "check.h"
#include "golden.h"
#include "radm/bc1.h"
#include "radm/container.h"
#include "radm/logcode.h"
#include "synth.h"

static uint8_t *build(const synth_params *p, synth *s, size_t *size)
{
    CHECK_EQ_INT(synth_make(s, p), 0);
    uint8_t *bytes = NULL;
    radm_error err = {0};
    CHECK_EQ_INT(radm_write_memory(&s->desc, &bytes, size, &err), RADM_OK);
    return bytes;
}

static const synth_params rgb = {7, 40, 7, 3, 8, 1, 3, 3, 5, 1, 1};

static void roundtrip_one(const synth_params *p)
{
    synth s;
    size_t size = 0;
    uint8_t *bytes = build(p, &s, &size);
    radm_asset *a = calloc(1, sizeof *a);
    radm_error err = {0};
    CHECK_EQ_INT(radm_parse(bytes, size, a, &err), RADM_OK);
    if (err.code) fprintf(stderr, "%s / %s\n", err.where, err.message);
    const radm_meta *m = &a->meta;
    CHECK(memcmp(m, &s.desc.meta, sizeof *m) == 0);
    CHECK(memcmp(a->patches, s.patches, (size_t)m->patch_count * sizeof *s.patches) == 0);
    CHECK(m->matrix_size == 0 || memcmp(a->perm, s.perm, (size_t)m->matrix_size * 4) == 0);
    CHECK_EQ_INT(a->size % 64, 0);
    /* Every payload 64-aligned, so a mmapped tile is a GL upload as is. */
    for (uint32_t i = 0; i < a->section_count; i++) CHECK_EQ_INT(a->sections[i].offset % 64, 0);
    uint32_t absent = 0;
    for (uint32_t ty = 0; ty < a->tiles_y; ty++)
        for (uint32_t tx = 0; tx < a->tiles_x; tx++) {
            size_t nb = 0;
            const uint8_t *blk = radm_tile_blocks(a, tx, ty, &nb);
            const uint8_t *want = s.tiles[ty * a->tiles_x + tx];
            if (!want) {
                CHECK(blk == NULL);
                absent++;
                continue;
            }
            uint32_t tw, th;
            radm_tile_extent(a, tx, ty, &tw, &th);
            CHECK_EQ_INT(nb, (tw / 4) * (th / 4) * 8);
            CHECK(blk && memcmp(blk, want, nb) == 0);
            CHECK_EQ_INT(((uintptr_t)blk - (uintptr_t)bytes) % 64, 0);
        }
    if (p->absent_every > 1 && a->tiles_x > 1) CHECK(absent > 0);
    /* Entries: dense from the writer's own blocks + logcode, plus sparse. */
    double max_diff = 0;
    for (uint32_t r = 0; r < m->matrix_size; r++)
        for (uint32_t c = 0; c < m->matrix_size; c++) {
            uint32_t tx = c / m->tile_size, ty = r / m->tile_size;
            const uint8_t *tile = s.tiles[ty * a->tiles_x + tx];
            uint8_t rgbv[3] = {0, 0, 0};
            if (tile) {
                uint32_t tw, th;
                radm_tile_extent(a, tx, ty, &tw, &th);
                uint32_t x = c % m->tile_size, y = r % m->tile_size;
                radm_bc1_decode_texel(tile + ((y / 4) * (tw / 4) + x / 4) * 8, (radm_bc1_decoder)m->bc1_decoder,
                                      (y % 4) * 4 + x % 4, rgbv);
            }
            for (uint32_t ch = 0; ch < m->channel_count; ch++) {
                uint8_t q = m->channel_count == 1 ? rgbv[1] : rgbv[ch];
                float dense = radm_logcode_decode(q, m->channel[ch].vmax, m->channel[ch].log_range);
                float sparse = 0;
                if (s.row_start)
                    for (uint32_t k = s.row_start[r]; k < s.row_start[r + 1]; k++)
                        if (s.col[k] == c) sparse = s.value[(size_t)k * m->channel_count + ch];
                CHECK_EQ_INT(radm_decode_dense(a, r, c, ch) == dense, 1);
                CHECK_EQ_INT(radm_decode_sparse(a, r, c, ch) == sparse, 1);
                double d = fabs((double)radm_decode_entry(a, r, c, ch) - ((double)dense + sparse));
                if (d > max_diff) max_diff = d;
            }
        }
    CHECK_LE(max_diff, 1e-7);
    if (s.row_start) CHECK_EQ_INT(a->sparse_nnz, s.row_start[m->matrix_size]);
    CHECK_EQ_INT(a->emitter_count, s.desc.emitter_count);
    if (a->emitter_count) CHECK(memcmp(a->emitter_ff, s.emit_ff, (size_t)a->emitter_count * m->matrix_size * 4) == 0);
    if (p->provenance) {
        CHECK(a->has_provenance);
        CHECK(a->tool_version_len == strlen(s.desc.tool_version) &&
              memcmp(a->tool_version, s.desc.tool_version, a->tool_version_len) == 0);
        CHECK(memcmp(a->scene_hash, s.desc.scene_hash, 32) == 0);
    }
    if (p->stats) {
        CHECK_EQ_INT(a->stat_count, 4);
        CHECK_EQ_STR(a->stats[1].name, "radiosity_rel_rms");
        CHECK_NEAR(a->stats[1].value, 0.0061, 0);
    }
    CHECK_EQ_INT(radm_validate(bytes, size, NULL, NULL), 0);
    /* Deterministic: same description, same bytes. */
    uint8_t *again = NULL;
    size_t size2 = 0;
    CHECK_EQ_INT(radm_write_memory(&s.desc, &again, &size2, &err), RADM_OK);
    CHECK(size2 == size && memcmp(again, bytes, size) == 0);
    free(again);
    free(a);
    free(bytes);
    synth_free(&s);
}

static void test_roundtrip(void)
{
    roundtrip_one(&rgb);
    for (uint64_t seed = 1; seed <= 6; seed++) {
        synth_params p = {seed,
                          20 + (uint32_t)seed * 13,
                          (uint32_t)(seed % 4),
                          seed % 2 ? 3 : 1,
                          4u * (uint32_t)(1 + seed % 5),
                          (uint32_t)(1 + seed % 4),
                          (int)(seed % 3),
                          (int)(seed % 4),
                          (int)(seed % 3) * 3,
                          (int)(seed % 2),
                          (int)(seed % 2)};
        roundtrip_one(&p);
    }
}

static void test_every_truncation_rejected(void)
{
    synth s;
    size_t size = 0;
    uint8_t *bytes = build(&rgb, &s, &size);
    radm_asset *a = calloc(1, sizeof *a);
    size_t rejected = 0;
    for (size_t len = 0; len < size; len++) {
        /* A fresh allocation of exactly len bytes: ASan sees any over-read. */
        uint8_t *cut = malloc(len ? len : 1);
        memcpy(cut, bytes, len);
        radm_error err = {0};
        radm_result r = radm_parse(cut, len, a, &err);
        if (r != RADM_OK) rejected++;
        CHECK_MSG(r != RADM_OK, "length %zu accepted", len);
        CHECK_MSG(r == RADM_ERROR_TRUNCATED || len < 64, "length %zu: code %d, %s", len, r, err.message);
        CHECK(err.message[0] != '\0');
        if (len % 97 == 0) CHECK(radm_validate(cut, len, NULL, NULL) > 0);
        free(cut);
    }
    CHECK_EQ_INT(rejected, size);
    free(a);
    free(bytes);
    synth_free(&s);
}

static void test_every_bit_flip_detected(void)
{
    synth s;
    size_t size = 0;
    uint8_t *bytes = build(&rgb, &s, &size);
    radm_asset *a = calloc(1, sizeof *a);
    uint8_t *copy = malloc(size);
    size_t missed = 0;
    for (size_t i = 0; i < size; i++)
        for (int bit = 0; bit < 8; bit++) {
            memcpy(copy, bytes, size);
            copy[i] ^= (uint8_t)(1u << bit);
            radm_error err = {0};
            if (radm_parse(copy, size, a, &err) == RADM_OK) {
                if (missed < 5) fprintf(stderr, "flip of byte %zu bit %d not detected\n", i, bit);
                missed++;
            }
        }
    CHECK_EQ_INT(missed, 0);
    free(copy);
    free(a);
    free(bytes);
    synth_free(&s);
}

static void test_worked_example(void)
{
    uint8_t *bytes = NULL;
    size_t size = 0;
    CHECK_EQ_INT(golden_worked_example(&bytes, &size), 0);
    radm_asset a;
    radm_error err = {0};
    CHECK_EQ_INT(radm_parse(bytes, size, &a, &err), RADM_OK);
    /* SPEC.md 9.5: storage (2, 1) is patch order T[3][0]. */
    CHECK_EQ_INT(a.perm[2], 3);
    CHECK_EQ_INT(a.perm[1], 0);
    uint8_t texel[3];
    radm_bc1_decode_texel(a.dense, RADM_BC1_DECODER_D3D10, 9, texel);
    CHECK_EQ_INT(texel[0], 214);
    CHECK_EQ_INT(texel[1], 213);
    CHECK_EQ_INT(texel[2], 170);
    CHECK_NEAR(radm_decode_dense(&a, 2, 1, 0), 3.592001157812774e-04, 1e-12);
    CHECK_NEAR(radm_decode_dense(&a, 2, 1, 1), 3.256556228734553e-04, 1e-12);
    CHECK_NEAR(radm_decode_dense(&a, 2, 1, 2), 4.8073893594846595e-06, 1e-14);
    CHECK_NEAR(radm_decode_entry(&a, 2, 1, 0), 0.1253592073917389, 1e-9);
    CHECK_NEAR(radm_decode_entry(&a, 2, 1, 1), 0.25032564997673035, 1e-9);
    CHECK_NEAR(radm_decode_entry(&a, 2, 1, 2), 0.5000048279762268, 1e-9);
    /* Texel t = 0 (index 1): c1 = (132, 130, 0); t = 15 (index 3): c3. */
    CHECK_NEAR(radm_decode_entry(&a, 0, 0, 0), 1.1586425330278871e-07, 1e-15);
    CHECK_EQ_INT(radm_decode_entry(&a, 0, 0, 2), 0);      /* code 0 is exactly 0 */
    CHECK_NEAR(radm_decode_entry(&a, 0, 1, 0), 0.02f, 0); /* index 0: white, code 255 = vmax */
    /* The same texel under the other rules (SPEC.md 9.2). */
    radm_bc1_decode_texel(a.dense, RADM_BC1_DECODER_NVIDIA, 9, texel);
    CHECK_EQ_INT(texel[0], 214);
    CHECK_EQ_INT(texel[1], 216);
    CHECK_EQ_INT(texel[2], 170);
    radm_bc1_decode_texel(a.dense, RADM_BC1_DECODER_AMD, 9, texel);
    CHECK_EQ_INT(texel[0], 215);
    radm_bc1_decode_texel(a.dense, RADM_BC1_DECODER_MESA, 9, texel);
    CHECK_EQ_INT(texel[0], 214);
    /* Patch centre: voxel (1,0,0) +y face: x = 0 + 1.5*0.5, y = 0.5, z = 0.25. */
    float ctr[3];
    radm_patch_center(&a.meta, &a.patches[2], ctr);
    CHECK_NEAR(ctr[0], 0.75, 1e-7);
    CHECK_NEAR(ctr[1], 0.5, 1e-7);
    CHECK_NEAR(ctr[2], 0.25, 1e-7);
    CHECK_EQ_INT(radm_find_patch(&a, 1, 0, 0, RADM_AXIS_NEG_Y), 3);
    CHECK_EQ_INT(radm_find_patch(&a, 0, 0, 0, RADM_AXIS_POS_Y), 0);
    CHECK_EQ_INT(radm_find_patch(&a, 0, 0, 0, RADM_AXIS_POS_X), -1);
    CHECK_EQ_INT(radm_find_patch(&a, 2, 0, 0, RADM_AXIS_POS_Y), -1);
    free(bytes);
}

static void test_find_patch_all(void)
{
    synth s;
    size_t size = 0;
    uint8_t *bytes = build(&rgb, &s, &size);
    radm_asset *a = calloc(1, sizeof *a);
    CHECK_EQ_INT(radm_parse(bytes, size, a, NULL), RADM_OK);
    static const float normal[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    uint32_t split = 0;
    for (uint32_t i = 0; i < a->meta.patch_count; i++) {
        const radm_patch *p = &a->patches[i];
        /* radm_find_patch gives part 0; the parts follow it. */
        CHECK_EQ_INT(radm_find_patch(a, p->voxel[0], p->voxel[1], p->voxel[2], p->axis), i - p->part);
        if (p->part) split++;
        /* By point: the synthetic points lie on the face, which floor() puts
         * in the neighbour for a + face: step a quarter voxel back in. */
        float q[3];
        for (int d = 0; d < 3; d++) q[d] = p->point[d] - 0.25f * a->meta.voxel_size * normal[p->axis][d];
        CHECK_EQ_INT(radm_lookup_patch(a, q, normal[p->axis]), i);
    }
    CHECK(split > 0); /* the synthetic set has split faces */
    free(a);
    free(bytes);
    synth_free(&s);
}

typedef struct collected {
    size_t count;
    radm_problem_id ids[16];
    char spec[16][8];
} collected;

static void collect(void *user, const radm_problem *p)
{
    collected *c = user;
    if (c->count < 16) {
        c->ids[c->count] = p->id;
        snprintf(c->spec[c->count], sizeof c->spec[0], "%s", p->spec);
    }
    c->count++;
}

static void test_validate_reports_every_problem(void)
{
    synth s;
    size_t size = 0;
    uint8_t *bytes = build(&rgb, &s, &size);
    radm_asset a0;
    CHECK_EQ_INT(radm_parse(bytes, size, &a0, NULL), RADM_OK);
    uint64_t meta = radm_find_section(&a0, RADM_SECTION_META)->offset;
    uint64_t stat = radm_find_section(&a0, RADM_SECTION_STAT)->offset;
    /* Three independent problems: a reserved META field, a bad tile size, a
     * statistic name. */
    bytes[meta + 92] = 1;
    bytes[meta + 32] = 6;
    bytes[stat] = 'Q';
    synth_fix_crcs(bytes, size);
    collected c = {0};
    size_t n = radm_validate(bytes, size, collect, &c);
    CHECK_EQ_INT(n, 3);
    CHECK_EQ_INT(c.count, 3);
    int saw_stat = 0, saw_meta = 0;
    for (size_t i = 0; i < c.count && i < 16; i++) {
        if (c.ids[i] == RADM_PROBLEM_STAT_FIELD) saw_stat = 1;
        if (c.ids[i] == RADM_PROBLEM_META_FIELD) {
            saw_meta++;
            CHECK_EQ_STR(c.spec[i], "5");
        }
    }
    CHECK(saw_stat);
    CHECK_EQ_INT(saw_meta, 2);
    radm_asset a;
    radm_error err = {0};
    CHECK_EQ_INT(radm_parse(bytes, size, &a, &err), RADM_ERROR_MALFORMED);
    CHECK_EQ_INT(err.offset, meta + 32);
    CHECK(strstr(err.where, "META") != NULL);
    free(bytes);
    synth_free(&s);
}

/* A 2 x 1 x 1 grid, voxel 0.5 m: the +y face of voxel 0 split by a thin wall
 * at x = 0.2 into part 0 (x 0..0.2) and part 1 (x 0.2..0.5), and the whole +y
 * face of voxel 1. */
static void parts_desc(radm_write_desc *d, radm_patch patches[3], uint32_t perm[3])
{
    memset(d, 0, sizeof *d);
    radm_meta *m = &d->meta;
    m->patch_count = 3;
    m->matrix_size = 3;
    m->channel_count = 1;
    m->bounces = 1;
    m->feed = RADM_FEED_EMISSION;
    m->split = RADM_SPLIT_ZERO;
    m->dense_codec = RADM_CODEC_BC1;
    m->bc1_decoder = 1;
    m->tile_size = 4;
    m->voxel_size = 0.5f;
    m->grid_dims[0] = 2;
    m->grid_dims[1] = 1;
    m->grid_dims[2] = 1;
    m->bounds_max[0] = 1.0f;
    m->bounds_max[1] = 0.5f;
    m->bounds_max[2] = 0.5f;
    m->channel[0].vmax = 0.1f;
    m->channel[0].log_range = 20.0f;
    memset(patches, 0, 3 * sizeof *patches);
    static const float point[3][3] = {{0.1f, 0.5f, 0.25f}, {0.35f, 0.5f, 0.25f}, {0.75f, 0.5f, 0.25f}};
    static const float area[3] = {0.1f, 0.15f, 0.25f};
    for (int i = 0; i < 3; i++) {
        patches[i].voxel[0] = i == 2;
        patches[i].axis = RADM_AXIS_POS_Y;
        patches[i].part = (uint8_t)(i == 1);
        patches[i].flags = RADM_PATCH_IN_MATRIX;
        patches[i].albedo[0] = patches[i].albedo[1] = patches[i].albedo[2] = 0.5f;
        memcpy(patches[i].point, point[i], sizeof point[i]);
        patches[i].area = area[i];
        perm[i] = (uint32_t)i;
    }
    static const uint8_t *const tiles[1] = {NULL};
    d->patches = patches;
    d->perm = perm;
    d->tile_blocks = tiles;
}

/* The first problem radm_validate reports after setting the 4 bytes at
 * record offset field of patch index to value (CRCs fixed). */
static radm_problem_id patch_problem(uint32_t index, uint32_t field, const void *value, size_t len)
{
    radm_write_desc d;
    radm_patch patches[3];
    uint32_t perm[3];
    parts_desc(&d, patches, perm);
    uint8_t *bytes = NULL;
    size_t size = 0;
    radm_error err = {0};
    CHECK_EQ_INT(radm_write_memory(&d, &bytes, &size, &err), RADM_OK);
    if (!bytes) return RADM_PROBLEM_MAX_ENUM;
    radm_asset a;
    CHECK_EQ_INT(radm_parse(bytes, size, &a, NULL), RADM_OK);
    uint64_t ptch = radm_find_section(&a, RADM_SECTION_PTCH)->offset;
    memcpy(bytes + ptch + (uint64_t)index * RADM_PATCH_SIZE + field, value, len);
    synth_fix_crcs(bytes, size);
    collected c = {0};
    radm_validate(bytes, size, collect, &c);
    radm_problem_id first = c.count ? c.ids[0] : RADM_PROBLEM_NONE;
    /* radm_parse stops at the same problem. */
    CHECK_EQ_INT(radm_parse(bytes, size, &a, &err) == RADM_OK, first == RADM_PROBLEM_NONE);
    free(bytes);
    return first;
}

static void test_parts_point_area(void)
{
    radm_write_desc d;
    radm_patch patches[3];
    uint32_t perm[3];
    parts_desc(&d, patches, perm);
    uint8_t *bytes = NULL;
    size_t size = 0;
    radm_error err = {0};
    /* Two patches on one voxel face with parts 0 and 1: accepted. */
    CHECK_EQ_INT(radm_write_memory(&d, &bytes, &size, &err), RADM_OK);
    radm_asset a;
    CHECK_EQ_INT(radm_parse(bytes, size, &a, &err), RADM_OK);
    CHECK_EQ_INT(radm_find_patch(&a, 0, 0, 0, RADM_AXIS_POS_Y), 0);
    CHECK_EQ_INT(radm_find_patch(&a, 1, 0, 0, RADM_AXIS_POS_Y), 2);
    /* By point: the part whose point is nearest. */
    const float up[3] = {0, 1, 0}, tilted[3] = {0.3f, 0.8f, -0.2f}, down[3] = {0, -1, 0}, zero[3] = {0, 0, 0};
    const float p0[3] = {0.05f, 0.4f, 0.1f}, p1[3] = {0.3f, 0.45f, 0.4f}, p2[3] = {0.9f, 0.2f, 0.25f};
    const float mid_left[3] = {0.2f, 0.3f, 0.25f}, outside[3] = {1.01f, 0.3f, 0.25f};
    CHECK_EQ_INT(radm_lookup_patch(&a, p0, up), 0);
    CHECK_EQ_INT(radm_lookup_patch(&a, p1, up), 1);
    CHECK_EQ_INT(radm_lookup_patch(&a, p1, tilted), 1);   /* the axis nearest n is +y */
    CHECK_EQ_INT(radm_lookup_patch(&a, mid_left, up), 0); /* 0.1 from part 0, 0.15 from part 1 */
    CHECK_EQ_INT(radm_lookup_patch(&a, p2, up), 2);
    CHECK_EQ_INT(radm_lookup_patch(&a, p0, down), -1);    /* no -y patch there */
    CHECK_EQ_INT(radm_lookup_patch(&a, outside, up), -1); /* past the grid */
    CHECK_EQ_INT(radm_lookup_patch(&a, p0, zero), -1);
    free(bytes);

    /* The writer refuses a gap in the parts and a repeated key. */
    patches[1].part = 2;
    bytes = NULL;
    CHECK_EQ_INT(radm_write_memory(&d, &bytes, &size, &err), RADM_ERROR_INVALID_ARGUMENT);
    CHECK(bytes == NULL);
    patches[1].part = 0;
    CHECK_EQ_INT(radm_write_memory(&d, &bytes, &size, &err), RADM_ERROR_INVALID_ARGUMENT);
    CHECK(bytes == NULL);

    /* Each rule, planted in the bytes. */
    uint8_t u8v = 2;
    CHECK_EQ_INT(patch_problem(1, 14, &u8v, 1), RADM_PROBLEM_PTCH_PART); /* 0, 2: gap */
    u8v = 1;
    CHECK_EQ_INT(patch_problem(0, 14, &u8v, 1), RADM_PROBLEM_PTCH_PART); /* face starts at 1 */
    CHECK_EQ_INT(patch_problem(2, 14, &u8v, 1), RADM_PROBLEM_PTCH_PART); /* lone face part 1 */
    u8v = 0;
    CHECK_EQ_INT(patch_problem(1, 14, &u8v, 1), RADM_PROBLEM_PTCH_ORDER); /* key twice */
    u8v = 1;
    CHECK_EQ_INT(patch_problem(1, 15, &u8v, 1), RADM_PROBLEM_PTCH_FIELD); /* reserved */
    /* Voxel 0 grown by half a voxel is x in [-0.25, 0.75]. */
    float f = -0.25f;
    CHECK_EQ_INT(patch_problem(0, 40, &f, 4), RADM_PROBLEM_NONE);
    f = 0.75f;
    CHECK_EQ_INT(patch_problem(1, 40, &f, 4), RADM_PROBLEM_NONE);
    f = -0.26f;
    CHECK_EQ_INT(patch_problem(0, 40, &f, 4), RADM_PROBLEM_PTCH_POINT);
    f = 0.76f;
    CHECK_EQ_INT(patch_problem(1, 40, &f, 4), RADM_PROBLEM_PTCH_POINT);
    f = 1.01f; /* z past voxel 1's grown box [-0.25, 0.75] */
    CHECK_EQ_INT(patch_problem(2, 48, &f, 4), RADM_PROBLEM_PTCH_POINT);
    f = NAN;
    CHECK_EQ_INT(patch_problem(2, 44, &f, 4), RADM_PROBLEM_PTCH_NOT_FINITE);
    /* Area in (0, 0.25 (1 + 1e-4)]. */
    f = 0.25f * (1.0f + 5e-5f);
    CHECK_EQ_INT(patch_problem(2, 52, &f, 4), RADM_PROBLEM_NONE);
    f = 0.25f * 1.001f;
    CHECK_EQ_INT(patch_problem(2, 52, &f, 4), RADM_PROBLEM_PTCH_AREA);
    f = 0.0f;
    CHECK_EQ_INT(patch_problem(0, 52, &f, 4), RADM_PROBLEM_PTCH_AREA);
    f = -0.1f;
    CHECK_EQ_INT(patch_problem(0, 52, &f, 4), RADM_PROBLEM_PTCH_AREA);
    f = INFINITY;
    CHECK_EQ_INT(patch_problem(0, 52, &f, 4), RADM_PROBLEM_PTCH_NOT_FINITE);
    CHECK_EQ_STR(radm_problem_name(RADM_PROBLEM_PTCH_PART), "patch-part");
    CHECK_EQ_STR(radm_problem_spec(RADM_PROBLEM_PTCH_PART), "6.2");
}

static void test_absurd_sizes(void)
{
    /* A 64-byte header that announces a directory of the maximum size far
     * past the end, and sizes near 2^64: refused from the header alone. */
    uint8_t *h = calloc(1, 128);
    memcpy(h, radm_magic, 8);
    h[8] = 1;
    h[16] = 64; /* 64 sections */
    for (int i = 24; i < 32; i++) h[i] = 0xFF;
    h[24] = 0xC0; /* directory offset 2^64 - 64 */
    for (int i = 32; i < 40; i++) h[i] = 0xFF;
    synth_fix_crcs(h, 64);
    radm_asset a;
    radm_error err = {0};
    CHECK_EQ_INT(radm_parse(h, 64, &a, &err), RADM_ERROR_TRUNCATED);
    CHECK(radm_validate(h, 64, NULL, NULL) >= 1);
    /* One entry whose offset + size wraps: rejected without reading it. */
    memset(h, 0, 128);
    memcpy(h, radm_magic, 8);
    h[8] = 1;
    h[16] = 1;
    h[24] = 64;
    h[32] = 128;
    h[64] = 'M';
    h[65] = 'E';
    h[66] = 'T';
    h[67] = 'A';
    h[68] = 1;
    h[64 + 8] = 64; /* offset 64, size 2^64-64 */
    for (int i = 16; i < 24; i++) h[64 + i] = 0xFF;
    h[64 + 16] = 0xC0;
    synth_fix_crcs(h, 128);
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_parse(h, 128, &a, &err), RADM_ERROR_TRUNCATED);
    CHECK(strstr(err.message, "past the end") != NULL);
    free(h);
    /* The writer refuses what the spec forbids. */
    synth s;
    CHECK_EQ_INT(synth_make(&s, &rgb), 0);
    radm_patch tmp = s.patches[0];
    s.patches[0] = s.patches[1];
    s.patches[1] = tmp;
    uint8_t *out = NULL;
    size_t out_size = 0;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_write_memory(&s.desc, &out, &out_size, &err), RADM_ERROR_INVALID_ARGUMENT);
    CHECK(out == NULL);
    CHECK(strstr(err.where, "PTCH") != NULL);
    synth_free(&s);
}

static void test_files_atomic(void)
{
    char dir[] = "/tmp/radm-container-XXXXXX";
    CHECK(mkdtemp(dir) != NULL);
    char path[512];
    snprintf(path, sizeof path, "%s/out.radm", dir);
    synth s;
    CHECK_EQ_INT(synth_make(&s, &rgb), 0);
    radm_error err = {0};
    CHECK_EQ_INT(radm_write_file(path, &s.desc, &err), RADM_OK);
    radm_file_bytes fb, rb;
    CHECK_EQ_INT(radm_file_map(path, &fb, &err), RADM_OK);
    CHECK_EQ_INT(radm_file_read(path, &rb, &err), RADM_OK);
    CHECK(fb.size == rb.size && memcmp(fb.data, rb.data, fb.size) == 0);
    radm_asset a;
    CHECK_EQ_INT(radm_parse(fb.data, fb.size, &a, &err), RADM_OK);
    CHECK_EQ_INT(a.meta.patch_count, 40);
    radm_file_release(&fb);
    radm_file_release(&rb);
    /* radm_file_load: the same asset; a damaged file's record names it,
     * with the parser's section and offset, and nothing stays mapped. */
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_file_load(path, &fb, &a, &err), RADM_OK);
    CHECK_EQ_INT(a.meta.patch_count, 40);
    radm_file_unmap(&fb); /* the older name: the same release */
    {
        char cut[600];
        snprintf(cut, sizeof cut, "%s/cut.radm", dir);
        CHECK_EQ_INT(radm_file_read(path, &rb, &err), RADM_OK);
        CHECK_EQ_INT(radm_write_file_atomic(cut, rb.data, rb.size / 2, &err), RADM_OK);
        radm_file_release(&rb);
        memset(&err, 0, sizeof err);
        CHECK_EQ_INT(radm_file_load(cut, &fb, &a, &err), RADM_ERROR_TRUNCATED);
        CHECK_EQ_STR(err.file, cut);
        CHECK(err.where[0] != 0);
        CHECK(fb.data == NULL && fb.size == 0);
        memset(&err, 0, sizeof err);
        snprintf(cut, sizeof cut, "%s/none.radm", dir);
        CHECK_EQ_INT(radm_file_load(cut, &fb, &a, &err), RADM_ERROR_IO);
        CHECK_EQ_STR(err.file, cut);
        snprintf(cut, sizeof cut, "%s/cut.radm", dir);
        unlink(cut);
    }
    /* Only the final file is left in the folder: no temporary. */
    DIR *d = opendir(dir);
    int entries = 0;
    for (struct dirent *e; d && (e = readdir(d));)
        if (e->d_name[0] != '.') entries++;
    if (d) closedir(d);
    CHECK_EQ_INT(entries, 1);
    /* A failed write (folder missing) leaves nothing and says where. */
    char bad[600];
    snprintf(bad, sizeof bad, "%s/missing/x.radm", dir);
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_write_file(bad, &s.desc, &err), RADM_ERROR_IO);
    CHECK_EQ_STR(err.file, bad);
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_file_map(bad, &fb, &err), RADM_ERROR_IO);
    /* Overwrite keeps the name whole. */
    CHECK_EQ_INT(radm_write_file_atomic(path, "abc", 3, &err), RADM_OK);
    struct stat st;
    CHECK(stat(path, &st) == 0 && st.st_size == 3);
    /* The file's mode is what the user's umask gives a new file (0666 &
     * ~umask), not a fixed one. */
    const mode_t masks[2] = {022, 077};
    for (int k = 0; k < 2; k++) {
        const mode_t old = umask(masks[k]);
        CHECK_EQ_INT(radm_write_file_atomic(path, "abcd", 4, &err), RADM_OK);
        umask(old);
        CHECK(stat(path, &st) == 0 && st.st_size == 4);
        CHECK_EQ_INT((int)(st.st_mode & 0777), (int)(0666 & ~masks[k]));
    }
    unlink(path);
    rmdir(dir);
    synth_free(&s);
}

static void test_problem_table(void)
{
    for (int id = 1; id < RADM_PROBLEM_MAX_ENUM; id++) {
        CHECK(strcmp(radm_problem_name((radm_problem_id)id), "unknown") != 0);
        for (int j = 1; j < id; j++)
            CHECK(strcmp(radm_problem_name((radm_problem_id)id), radm_problem_name((radm_problem_id)j)) != 0);
    }
    CHECK_EQ_STR(radm_problem_spec(RADM_PROBLEM_SECTION_CRC), "4.3");
    CHECK_EQ_INT(radm_crc32(0, "123456789", 9), 0xCBF43926u); /* the CRC-32 check value */
}

/* radm_validate on bytes at every alignment and cut anywhere: the same
 * problems as on aligned bytes plus one memory-align, and valid exactly when
 * radm_parse accepts (under the sanitizer build: no misaligned access). */
static void check_validate_agrees(const uint8_t *bytes, size_t size, const char *what)
{
    uint8_t *store = malloc(size + 16);
    if (!store) return;
    collected base = {0};
    memcpy(store, bytes, size);
    const size_t n0 = radm_validate(store, size, collect, &base);
    radm_asset a;
    const radm_result r0 = radm_parse(store, size, &a, NULL);
    CHECK_MSG((n0 == 0) == (r0 == RADM_OK), "%s: validate %zu problems, parse %d", what, n0, (int)r0);
    for (size_t off = 1; off < 8; off++) {
        memmove(store + off, bytes, size);
        collected c = {0};
        const size_t n = radm_validate(store + off, size, collect, &c);
        CHECK_MSG(n == n0 + 1 || (n0 >= 1000 && n == n0), "%s at +%zu: %zu problems, aligned %zu", what, off, n, n0);
        if (n == n0 + 1 && n <= 16) {
            CHECK(memcmp(c.ids, base.ids, n0 * sizeof *c.ids) == 0);
            CHECK_EQ_INT(c.ids[n0], RADM_PROBLEM_MEMORY_ALIGN);
        }
        CHECK_EQ_INT(radm_parse(store + off, size, &a, NULL), RADM_ERROR_INVALID_ARGUMENT);
    }
    free(store);
}

static void test_validate_any_memory(void)
{
    synth s;
    size_t size = 0;
    uint8_t *bytes = build(&rgb, &s, &size);
    check_validate_agrees(bytes, size, "valid file");
    char what[64];
    for (size_t cut = 0; cut < size; cut += size / 23 + 1) {
        snprintf(what, sizeof what, "cut at %zu", cut);
        check_validate_agrees(bytes, cut, what);
    }
    bytes[size / 2] ^= 0x40u; /* a payload bit: a CRC problem */
    check_validate_agrees(bytes, size, "flipped bit");
    free(bytes);
    synth_free(&s);
    collected c = {0};
    CHECK_EQ_INT(radm_validate(NULL, 0, collect, &c), 1);
}

/* A counting allocator that can fail its k-th request (fail_at, 1-based; 0
 * never): every allocation the container library makes for the writer, the
 * atomic write and the validator goes through it, and none outlives the
 * call but the writer's output. */
typedef struct counting {
    size_t allocs, releases, fail_at;
} counting;

static void *counting_alloc(void *user, size_t size)
{
    counting *c = user;
    if (c->fail_at && c->allocs + 1 == c->fail_at) return NULL;
    c->allocs++;
    return malloc(size);
}

static void counting_release(void *user, void *ptr)
{
    counting *c = user;
    c->releases++;
    free(ptr);
}

static void test_writer_validator_allocator(void)
{
    synth s;
    CHECK_EQ_INT(synth_make(&s, &rgb), 0);
    counting cnt = {0};
    const radm_allocator al = {counting_alloc, counting_release, &cnt};
    radm_error err = {0};
    uint8_t *bytes = NULL, *plain = NULL;
    size_t size = 0, psize = 0;
    CHECK_EQ_INT(radm_write_memory_with(&s.desc, &al, &bytes, &size, &err), RADM_OK);
    CHECK_EQ_INT(radm_write_memory(&s.desc, &plain, &psize, &err), RADM_OK);
    CHECK(size == psize && memcmp(bytes, plain, size) == 0); /* the same bytes */
    free(plain);
    /* the output, the check's asset and the parse's bitmap */
    CHECK(cnt.allocs >= 3);
    CHECK_EQ_INT(cnt.allocs, cnt.releases + 1);
    counting_release(&cnt, bytes);
    const size_t write_allocs = cnt.allocs;
    /* Each allocation failing in turn: out of memory, nothing left. */
    for (size_t k = 1; k <= write_allocs; k++) {
        counting f = {0, 0, k};
        const radm_allocator fa = {counting_alloc, counting_release, &f};
        uint8_t *out = (uint8_t *)&f;
        size_t osz = 7;
        memset(&err, 0, sizeof err);
        CHECK_EQ_INT(radm_write_memory_with(&s.desc, &fa, &out, &osz, &err), RADM_ERROR_OUT_OF_MEMORY);
        CHECK(out == NULL && osz == 0);
        CHECK_EQ_INT(f.allocs, f.releases);
    }
    /* The validator: aligned and not (its copy), a broken file too. */
    CHECK_EQ_INT(radm_write_memory(&s.desc, &bytes, &size, &err), RADM_OK);
    uint8_t *odd = malloc(size + 1);
    CHECK(odd != NULL);
    memcpy(odd + 1, bytes, size);
    for (int pass = 0; pass < 3; pass++) {
        const uint8_t *data = pass == 1 ? odd + 1 : bytes;
        if (pass == 2) bytes[size / 2] ^= 0x40u;
        counting v = {0};
        const radm_allocator va = {counting_alloc, counting_release, &v};
        collected c = {0}, plain_c = {0};
        const size_t n = radm_validate_with(data, size, &va, collect, &c);
        CHECK_EQ_INT(n, radm_validate(data, size, collect, &plain_c));
        CHECK_EQ_INT(n, pass == 0 ? 0 : 1);
        CHECK(v.allocs >= (pass == 1 ? 2u : 1u));
        CHECK_EQ_INT(v.allocs, v.releases);
        for (size_t k = 1; k <= v.allocs; k++) {
            counting f = {0, 0, k};
            const radm_allocator fa = {counting_alloc, counting_release, &f};
            collected fc = {0};
            CHECK(radm_validate_with(data, size, &fa, collect, &fc) >= 1);
            CHECK_EQ_INT(f.allocs, f.releases);
        }
    }
    free(odd);
    free(bytes);
    /* The atomic write's temporary name. */
    char dir[] = "/tmp/radm-container-al-XXXXXX", path[512];
    CHECK(mkdtemp(dir) != NULL);
    snprintf(path, sizeof path, "%s/out.radm", dir);
    counting w = {0};
    const radm_allocator wa = {counting_alloc, counting_release, &w};
    CHECK_EQ_INT(radm_write_file_with(path, &s.desc, &wa, &err), RADM_OK);
    CHECK(w.allocs >= 4);
    CHECK_EQ_INT(w.allocs, w.releases);
    counting wf = {0, 0, w.allocs};
    const radm_allocator wfa = {counting_alloc, counting_release, &wf};
    unlink(path);
    CHECK_EQ_INT(radm_write_file_with(path, &s.desc, &wfa, &err), RADM_ERROR_OUT_OF_MEMORY);
    CHECK_EQ_INT(wf.allocs, wf.releases);
    CHECK(access(path, F_OK) != 0); /* nothing half-written */
    rmdir(dir);
    /* One function without the other: refused, nothing allocated. */
    const radm_allocator half = {counting_alloc, NULL, &w};
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_write_memory_with(&s.desc, &half, &bytes, &size, &err), RADM_ERROR_INVALID_ARGUMENT);
    CHECK_EQ_STR(err.where, "allocator");
    collected hc = {0};
    CHECK_EQ_INT(radm_validate_with(NULL, 0, &half, collect, &hc), 1);
    synth_free(&s);
}

/* SPEC.md 6.2 steps 1 and 2 by hand: the voxel, the axis, ties, and the
 * cases with no face. */
static void test_voxel_face(void)
{
    const double origin[3] = {-1.0, 0.0, 2.0};
    const uint32_t dims[3] = {4, 3, 2};
    uint32_t v[3] = {9, 9, 9}, axis = 9;
    const float up[3] = {0.1f, 0.9f, -0.2f};
    const float q[3] = {0.25f, 1.25f, 2.5f};
    CHECK_EQ_INT(radm_voxel_face(origin, 0.5, dims, q, up, v, &axis), 1);
    CHECK(v[0] == 2 && v[1] == 2 && v[2] == 1);
    CHECK_EQ_INT((int)axis, 2);                 /* +y */
    const float down[3] = {0.3f, -0.3f, -0.3f}; /* a three-way tie in magnitude: x, the lowest */
    CHECK_EQ_INT(radm_voxel_face(origin, 0.5, dims, q, down, v, &axis), 1);
    CHECK_EQ_INT((int)axis, 0);
    const float negz[3] = {0.0f, 0.1f, -0.7f};
    CHECK_EQ_INT(radm_voxel_face(origin, 0.5, dims, q, negz, v, &axis), 1);
    CHECK_EQ_INT((int)axis, 5);
    const float zero[3] = {0.0f, 0.0f, 0.0f}, nan3[3] = {NAN, 0.0f, 0.0f};
    const float below[3] = {-1.01f, 1.25f, 2.5f};
    CHECK_EQ_INT(radm_voxel_face(origin, 0.5, dims, q, zero, v, &axis), 0);
    CHECK_EQ_INT(radm_voxel_face(origin, 0.5, dims, nan3, up, v, &axis), 0);
    CHECK_EQ_INT(radm_voxel_face(origin, 0.5, dims, below, up, v, &axis), 0);
    const float past[3] = {0.25f, 1.75f, 2.5f}; /* y: 1.75 / 0.5 = 3.5, past dims[1] = 3 */
    CHECK_EQ_INT(radm_voxel_face(origin, 0.5, dims, past, up, v, &axis), 0);
    CHECK_EQ_INT(radm_voxel_face(origin, 0.0, dims, q, up, v, &axis), 0);
}

/* RCVR [11a]: the receivers round-trip bit for bit through the stream,
 * and the writer's own check (the validator) refuses each broken rule
 * naming the receiver. */
static radm_result write_receivers(synth *s, const uint64_t *slot, const uint32_t *first, const uint32_t *patch,
                                   const float *weight, uint32_t count, uint8_t **bytes, size_t *size, radm_error *err)
{
    s->desc.receiver_count = count;
    s->desc.receiver_subdiv = 2;
    s->desc.receiver_rays = 64;
    s->desc.receiver_scale = 8;
    s->desc.receiver_slot = slot;
    s->desc.receiver_first = first;
    s->desc.receiver_patch = patch;
    s->desc.receiver_weight = weight;
    memset(err, 0, sizeof *err);
    return radm_write_memory(&s->desc, bytes, size, err);
}

static void test_receivers_section(void)
{
    synth s;
    CHECK_EQ_INT(synth_make(&s, &rgb), 0);
    const uint64_t fine = 16ull * 16 * 16 * 6; /* the 8^3 grid at subdiv 2, 6 directions */
    uint64_t slot[3] = {5, 700, fine - 1};
    uint32_t first[4] = {0, 2, 2, 5}, patch[5] = {1, 7, 0, 3, 39};
    float weight[5] = {0.25f, 0.5f, 0.125f, 0.125f, 0.75f}; /* codes 2 4 1 1 6 of scale 8 */
    uint8_t *bytes = NULL;
    size_t size = 0;
    radm_error err;
    CHECK_EQ_INT(write_receivers(&s, slot, first, patch, weight, 3, &bytes, &size, &err), RADM_OK);
    radm_asset a;
    CHECK_EQ_INT(radm_parse(bytes, size, &a, &err), RADM_OK);
    CHECK_EQ_INT(a.receiver_count, 3);
    CHECK_EQ_INT(a.receiver_subdiv, 2);
    CHECK_EQ_INT(a.receiver_rays, 64);
    CHECK_EQ_INT(a.receiver_entries, 5);
    CHECK_EQ_INT(a.receiver_scale, 8);
    uint64_t slot_back[3] = {0};
    uint32_t first_back[4] = {0}, patch_back[5] = {0};
    float weight_back[5] = {0};
    radm_decode_receivers(&a, slot_back, first_back, patch_back, weight_back);
    CHECK(memcmp(slot_back, slot, sizeof slot) == 0);
    CHECK(memcmp(first_back, first, sizeof first) == 0);
    CHECK(memcmp(patch_back, patch, sizeof patch) == 0);
    CHECK(memcmp(weight_back, weight, sizeof weight) == 0);
    CHECK_EQ_INT(radm_validate(bytes, size, NULL, NULL), 0);
    const radm_section_info *sec = NULL;
    for (uint32_t i = 0; i < a.section_count; i++)
        if (a.sections[i].type == RADM_SECTION_RCVR) sec = &a.sections[i];
    /* the stream: receiver 0 (slot step 5, 2 entries: patch 1 code 2, step 6 code 4) 6 bytes, receiver 1
     * (step 695 in 2 bytes, no entries) 3, receiver 2 (step 23875 in 3 bytes, 3 entries) 10 */
    CHECK(sec && sec->size == 32 + 6 + 3 + 10);
    CHECK(sec && a.receiver_stream_size == 19 && radm_encode_receivers(3, slot, first, patch, weight, 8, NULL) == 19);
    CHECK(sec && !(sec->flags & RADM_SECTION_FLAG_REQUIRED)); /* a reader that does not know it goes on */
    /* a file whose RCVR bytes are wrong but whose CRCs agree (as a writer
     * with a bug would make it): the validator names the rule, spec 11a */
    if (sec) {
        const uint64_t o = sec->offset;
        struct {
            uint64_t at;
            uint32_t value, bytes;
            radm_problem_id id;
        } bad_bytes[] = {{o + 0, 30, 4, RADM_PROBLEM_RCVR_SIZE},          /* R: 30 receivers cannot fit */
                         {o + 4, 6, 4, RADM_PROBLEM_RCVR_ENTRY},          /* E: 6, the stream has 5 */
                         {o + 16, 0, 4, RADM_PROBLEM_RCVR_SIZE},          /* scale 0 */
                         {o + 20, 1, 4, RADM_PROBLEM_RCVR_SIZE},          /* a reserved field */
                         {o + 32 + 6, 0x00, 1, RADM_PROBLEM_RCVR_SLOT},   /* receiver 1's slot step 0 */
                         {o + 32 + 11, 0x7F, 1, RADM_PROBLEM_RCVR_SLOT},  /* receiver 2's step past the grid */
                         {o + 32 + 17, 40, 1, RADM_PROBLEM_RCVR_ENTRY},   /* its last patch 3 + 40 past N */
                         {o + 32 + 14, 0, 1, RADM_PROBLEM_RCVR_ENTRY},    /* its first code 0 */
                         {o + 32 + 18, 9, 1, RADM_PROBLEM_RCVR_ENTRY},    /* its last code 9, over the scale */
                         {o + 32 + 5, 0x80, 1, RADM_PROBLEM_RCVR_ENTRY},  /* receiver 0's last code runs on */
                         {o + 32 + 6, 0x0080, 2, RADM_PROBLEM_RCVR_SLOT}, /* receiver 1's step 0x80 0x00: not minimal */
                         {o + 32 + 12, 0x80, 1, RADM_PROBLEM_RCVR_ENTRY}, /* receiver 2's count 0x80 0x00 */
                         {o + 32 + 18, 0x86, 1, RADM_PROBLEM_RCVR_ENTRY}}; /* its last code runs past the end */
        for (size_t b = 0; b < sizeof bad_bytes / sizeof bad_bytes[0]; b++) {
            uint8_t *copy = malloc(size);
            memcpy(copy, bytes, size);
            for (uint32_t k = 0; k < bad_bytes[b].bytes; k++)
                copy[bad_bytes[b].at + k] = (uint8_t)(bad_bytes[b].value >> (8 * k));
            synth_fix_crcs(copy, size);
            collected c = {0};
            CHECK_MSG(radm_validate(copy, size, collect, &c) >= 1, "RCVR byte %llu: valid",
                      (unsigned long long)(bad_bytes[b].at - o));
            CHECK_MSG(c.count >= 1 && c.ids[0] == bad_bytes[b].id && strcmp(c.spec[0], "11a") == 0,
                      "RCVR byte %llu: problem %d (spec %s)", (unsigned long long)(bad_bytes[b].at - o),
                      c.count ? (int)c.ids[0] : -1, c.count ? c.spec[0] : "");
            radm_asset back;
            memset(&err, 0, sizeof err);
            CHECK(radm_parse(copy, size, &back, &err) != RADM_OK);
            CHECK_MSG(strstr(err.where, "section RCVR") != NULL && err.offset >= o && err.offset < o + sec->size,
                      "RCVR byte %llu: parse names %s at %llu", (unsigned long long)(bad_bytes[b].at - o), err.where,
                      (unsigned long long)err.offset);
            free(copy);
        }
    }
    free(bytes);
    /* each rule broken on its own */
    struct {
        const char *what;
        int k;
    } bad[] = {{"slot past the fine grid", 0},
               {"slots not increasing", 1},
               {"patch past N", 2},
               {"patches not increasing", 3},
               {"weight over 1", 4},
               {"weights sum over 1", 5},
               {"weight 0", 6},
               {"ranges decreasing", 7},
               {"weight NaN", 8},
               {"scale 0", 9}};
    for (size_t b = 0; b < sizeof bad / sizeof bad[0]; b++) {
        uint64_t sl[3] = {5, 700, fine - 1};
        uint32_t fi[4] = {0, 2, 2, 5}, pa[5] = {1, 7, 0, 3, 39};
        float we[5] = {0.25f, 0.5f, 0.125f, 0.125f, 0.75f};
        switch (bad[b].k) {
        case 0: sl[2] = fine; break;
        case 1: sl[1] = 5; break;
        case 2: pa[4] = 40; break;
        case 3: pa[1] = 1; break;
        case 4: we[0] = 1.5f; break;
        case 5: we[3] = 0.9f; break;
        case 6: we[2] = 0.0f; break;
        case 7: fi[2] = 6; break;
        case 8: we[1] = NAN; break;
        default: break;
        }
        bytes = NULL;
        if (bad[b].k == 9) s.desc.receiver_scale = 0;
        const radm_result r = bad[b].k == 9 ? radm_write_memory(&s.desc, &bytes, &size, &err)
                                            : write_receivers(&s, sl, fi, pa, we, 3, &bytes, &size, &err);
        CHECK_MSG(r != RADM_OK, "%s: written", bad[b].what);
        CHECK_MSG(strstr(err.message, "receiver") != NULL || strstr(err.message, "RCVR") != NULL, "%s: %s", bad[b].what,
                  err.message);
        free(bytes);
    }
    s.desc.receiver_count = 0;
    synth_free(&s);
}

RADM_TESTS(test_voxel_face, test_receivers_section, test_roundtrip, test_every_truncation_rejected,
           test_every_bit_flip_detected, test_worked_example, test_find_patch_all, test_validate_reports_every_problem,
           test_parts_point_area, test_absurd_sizes, test_files_atomic, test_problem_table, test_validate_any_memory,
           test_writer_validator_allocator)
