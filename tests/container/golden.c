/* golden.c: see golden.h. Damaged files start from valid_rgb and plant one
 * kind of damage; synth_fix_crcs() then makes the checksums agree, except in
 * the files about checksums, so each file shows the one problem it names. */
#include "golden.h"

#include <stdlib.h>
#include <string.h>

#include "synth.h"

static const golden_file files[] = {
    {"valid_grey.radm", 1, RADM_PROBLEM_NONE, "grey, one tile, no optional sections"},
    {"valid_rgb.radm", 1, RADM_PROBLEM_NONE, "RGB, 5x5 tiles (some absent), sparse, emitters, provenance, statistics"},
    {"valid_unknown_optional.radm", 1, RADM_PROBLEM_NONE, "valid_rgb plus an unknown optional section"},
    {"worked_example.radm", 1, RADM_PROBLEM_NONE, "the worked example of SPEC.md 9.5"},
    {"bad_magic.radm", 0, RADM_PROBLEM_BAD_MAGIC, "magic byte 1 changed"},
    {"bad_version.radm", 0, RADM_PROBLEM_VERSION, "version 2"},
    {"header_crc.radm", 0, RADM_PROBLEM_HEADER_CRC, "header CRC changed"},
    {"truncated.radm", 0, RADM_PROBLEM_FILE_SIZE, "cut to half its length"},
    {"trailing_data.radm", 0, RADM_PROBLEM_TRAILING_DATA, "64 bytes appended"},
    {"directory_crc.radm", 0, RADM_PROBLEM_DIRECTORY_CRC, "a directory byte changed, CRCs not fixed"},
    {"section_crc.radm", 0, RADM_PROBLEM_SECTION_CRC, "a STAT payload bit flipped, CRCs not fixed"},
    {"padding.radm", 0, RADM_PROBLEM_PADDING, "a padding byte after the directory set"},
    {"unknown_required.radm", 0, RADM_PROBLEM_UNKNOWN_REQUIRED, "an unknown section marked required"},
    {"overlap.radm", 0, RADM_PROBLEM_SECTION_ORDER, "PERM moved onto PTCH"},
    {"offset_past_end.radm", 0, RADM_PROBLEM_SECTION_RANGE, "DENS size 2^63"},
    {"size_overflow.radm", 0, RADM_PROBLEM_SECTION_RANGE, "PTCH offset + size wraps 64 bits"},
    {"section_count_huge.radm", 0, RADM_PROBLEM_SECTION_COUNT, "section_count 1000"},
    {"missing_section.radm", 0, RADM_PROBLEM_SECTION_MISSING, "PERM renamed to an unknown optional type"},
    {"patch_count_2p31.radm", 0, RADM_PROBLEM_META_FIELD, "patch_count 2^31"},
    {"patch_count_max.radm", 0, RADM_PROBLEM_PTCH_SIZE, "patch_count 2^31-1 with 40 patches present"},
    {"nan_vmax.radm", 0, RADM_PROBLEM_META_NOT_FINITE, "channel 1 vmax NaN"},
    {"tile_size_bad.radm", 0, RADM_PROBLEM_META_FIELD, "tile_size 6"},
    {"meta_reserved.radm", 0, RADM_PROBLEM_META_FIELD, "META reserved (offset 92) = 1"},
    {"meta_transfer_form.radm", 0, RADM_PROBLEM_META_FIELD, "META transfer form 2 (only 0 and 1 exist)"},
    {"patch_unsorted.radm", 0, RADM_PROBLEM_PTCH_ORDER, "patches 0 and 1 swapped"},
    {"patch_part_gap.radm", 0, RADM_PROBLEM_PTCH_PART, "patch 0 has part 1 (its face has no part 0)"},
    {"patch_point_outside.radm", 0, RADM_PROBLEM_PTCH_POINT,
     "patch 0's point x 1.5 voxels past its voxel grown by half a voxel"},
    {"perm_duplicate.radm", 0, RADM_PROBLEM_PERM_VALUE, "perm[1] = perm[0]"},
    {"tile_entry.radm", 0, RADM_PROBLEM_TDIR_ENTRY, "first present tile 8 bytes too large"},
    {"dense_padding.radm", 0, RADM_PROBLEM_DENS_PADDING, "a texel past M decodes to non-black"},
    {"sparse_columns.radm", 0, RADM_PROBLEM_SPRS_COLS, "row 0 columns out of order"},
    {"sparse_nan.radm", 0, RADM_PROBLEM_SPRS_VALUE, "sparse value NaN (any finite value of either sign is valid)"},
    {"emitter_index.radm", 0, RADM_PROBLEM_EMIT_INDEX, "emitter index past M"},
    {"stat_name.radm", 0, RADM_PROBLEM_STAT_FIELD, "statistic name with an upper-case letter"},
    {"valid_receivers.radm", 1, RADM_PROBLEM_NONE, "valid_rgb plus an RCVR section: 5 receivers, S = 2, 9 entries"},
    {"receiver_size.radm", 0, RADM_PROBLEM_RCVR_SIZE, "RCVR's R 2^24 - 1, more than its payload can hold"},
    {"receiver_slot.radm", 0, RADM_PROBLEM_RCVR_SLOT, "RCVR's receiver 1 slot step 0 (not increasing)"},
    {"receiver_entry.radm", 0, RADM_PROBLEM_RCVR_ENTRY, "RCVR's first weight code 0"},
};

size_t golden_count(void) { return sizeof files / sizeof files[0]; }
const golden_file *golden_info(size_t index) { return index < golden_count() ? &files[index] : NULL; }

static void wr32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++) p[i] = (uint8_t)(v >> (8 * i));
}

static void wr64(uint8_t *p, uint64_t v)
{
    wr32(p, (uint32_t)v);
    wr32(p + 4, (uint32_t)(v >> 32));
}

static uint32_t rd32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static int build_synth(const synth_params *p, const radm_extra_section *extra, uint8_t **bytes, size_t *size)
{
    synth s;
    int rc = synth_make(&s, p);
    if (rc == 0) {
        if (extra) {
            s.desc.extra_count = 1;
            s.desc.extras = extra;
        }
        radm_error err = {0};
        rc = radm_write_memory(&s.desc, bytes, size, &err) == RADM_OK ? 0 : -1;
    }
    synth_free(&s);
    return rc;
}

/* valid_rgb's file plus the receivers of valid_receivers.radm (SPEC 11a):
 * five receivers on the S = 2 fine grid, their slots increasing, entries
 * over increasing patch indices, each receiver's weights summing to <= 1. */
static int build_receivers(const synth_params *p, uint8_t **bytes, size_t *size)
{
    synth s;
    int rc = synth_make(&s, p);
    static const uint32_t first[6] = {0, 2, 3, 5, 8, 9};
    static const uint32_t patch[9] = {0, 3, 1, 2, 39, 4, 5, 6, 38};
    static const float weight[9] = {0.25f, 0.5f, 1.0f, 0.125f, 0.75f, 0.3f, 0.3f, 0.3f, 1e-3f};
    uint64_t slot[5];
    if (rc == 0) {
        const uint64_t X = 2ull * s.desc.meta.grid_dims[0], Y = 2ull * s.desc.meta.grid_dims[1],
                       Z = 2ull * s.desc.meta.grid_dims[2];
        /* cells (0, 0, 0), (1, 0, 0), (X - 1, Y - 1, 0), (0, 0, 1) and the grid's last */
        slot[0] = 0 * 6 + RADM_AXIS_POS_Y;
        slot[1] = 1 * 6 + RADM_AXIS_NEG_X;
        slot[2] = ((X - 1) + X * (Y - 1)) * 6 + RADM_AXIS_POS_Z;
        slot[3] = (X * Y) * 6 + RADM_AXIS_NEG_Y;
        slot[4] = (X * Y * Z - 1) * 6 + 5;
        s.desc.receiver_count = 5;
        s.desc.receiver_subdiv = 2;
        s.desc.receiver_rays = 64;
        s.desc.receiver_scale = 1000; /* every weight above a multiple of 1/1000 */
        s.desc.receiver_slot = slot;
        s.desc.receiver_first = first;
        s.desc.receiver_patch = patch;
        s.desc.receiver_weight = weight;
        radm_error err = {0};
        rc = radm_write_memory(&s.desc, bytes, size, &err) == RADM_OK ? 0 : -1;
    }
    synth_free(&s);
    return rc;
}

static const synth_params grey_params = {11, 12, 0, 1, 16, 1, 0, 0, 0, 0, 0};
static const synth_params rgb_params = {7, 40, 7, 3, 8, 1, 3, 3, 5, 1, 1};

int golden_worked_example(uint8_t **bytes, size_t *size)
{
    radm_write_desc d;
    memset(&d, 0, sizeof d);
    radm_meta *m = &d.meta;
    m->patch_count = 4;
    m->matrix_size = 4;
    m->channel_count = 3;
    m->bounces = 3;
    m->feed = RADM_FEED_DIRECT;
    m->split = RADM_SPLIT_CLAMP;
    m->dense_codec = RADM_CODEC_BC1;
    m->bc1_decoder = 1; /* D3D10 */
    m->tile_size = 4;
    m->voxel_size = 0.5f;
    m->grid_dims[0] = 2;
    m->grid_dims[1] = 1;
    m->grid_dims[2] = 1;
    m->bounds_max[0] = 1.0f;
    m->bounds_max[1] = 0.5f;
    m->bounds_max[2] = 0.5f;
    for (int c = 0; c < 3; c++) {
        m->channel[c].vmax = 0.02f;
        m->channel[c].log_range = 25.0f;
        m->channel[c].threshold = 0.02f;
    }
    /* Two voxels side by side, each showing its +y and -y faces. */
    static radm_patch patches[4];
    static const uint8_t axes[4] = {RADM_AXIS_POS_Y, RADM_AXIS_NEG_Y, RADM_AXIS_POS_Y, RADM_AXIS_NEG_Y};
    for (int i = 0; i < 4; i++) {
        memset(&patches[i], 0, sizeof patches[i]);
        patches[i].voxel[0] = (uint32_t)(i / 2);
        patches[i].axis = axes[i];
        patches[i].flags = RADM_PATCH_IN_MATRIX;
        for (int c = 0; c < 3; c++) patches[i].albedo[c] = 0.5f;
        /* Whole faces: the point is the face centre, the area the face's. */
        radm_patch_center(m, &patches[i], patches[i].point);
        patches[i].area = 0.25f;
    }
    static const uint32_t perm[4] = {2, 0, 3, 1};
    /* One block: c0 = 0xFFFF (white), c1 = 0x8400 (r5 16, g6 32, b5 0):
     * 4-colour mode. Texel (x 1, y 2), t = 9, has index 2; every other texel
     * index 0 except t = 0 (index 1) and t = 15 (index 3). */
    static const uint8_t block[8] = {0xFF, 0xFF, 0x00, 0x84, 0x01, 0x00, 0x08, 0xC0};
    static const uint8_t *const tiles[1] = {block};
    static const uint32_t row_start[5] = {0, 0, 0, 1, 1};
    static const uint32_t col[1] = {1};
    static const float value[3] = {0.125f, 0.25f, 0.5f};
    d.patches = patches;
    d.perm = perm;
    d.tile_blocks = tiles;
    d.sparse_row_start = row_start;
    d.sparse_col = col;
    d.sparse_value = value;
    radm_error err = {0};
    return radm_write_memory(&d, bytes, size, &err) == RADM_OK ? 0 : -1;
}

int golden_build(size_t index, uint8_t **bytes, size_t *size)
{
    *bytes = NULL;
    *size = 0;
    if (index >= golden_count()) return -1;
    const char *name = files[index].name;
    if (!strcmp(name, "valid_grey.radm")) return build_synth(&grey_params, NULL, bytes, size);
    if (!strcmp(name, "worked_example.radm")) return golden_worked_example(bytes, size);
    static const char xtra[16] = "optional extra.";
    if (!strcmp(name, "valid_unknown_optional.radm")) {
        radm_extra_section e = {RADM_FOURCC('X', 'T', 'R', 'A'), 0, xtra, sizeof xtra};
        return build_synth(&rgb_params, &e, bytes, size);
    }
    if (!strcmp(name, "unknown_required.radm")) {
        radm_extra_section e = {RADM_FOURCC('X', 'T', 'R', 'A'), 1, xtra, sizeof xtra};
        return build_synth(&rgb_params, &e, bytes, size);
    }
    if (!strcmp(name, "valid_receivers.radm")) return build_receivers(&rgb_params, bytes, size);
    const int rcvr = !strncmp(name, "receiver_", 9);
    uint8_t *b = NULL;
    size_t n = 0;
    if ((rcvr ? build_receivers(&rgb_params, &b, &n) : build_synth(&rgb_params, NULL, &b, &n)) != 0) return -1;
    if (!strcmp(name, "valid_rgb.radm")) {
        *bytes = b;
        *size = n;
        return 0;
    }
    radm_asset *a = calloc(1, sizeof *a);
    if (!a || radm_parse(b, n, a, NULL) != RADM_OK) {
        free(a);
        free(b);
        return -1;
    }
    uint64_t meta = radm_find_section(a, RADM_SECTION_META)->offset;
    uint64_t ptch = radm_find_section(a, RADM_SECTION_PTCH)->offset;
    uint64_t perm = radm_find_section(a, RADM_SECTION_PERM)->offset;
    uint64_t tdir = radm_find_section(a, RADM_SECTION_TDIR)->offset;
    uint64_t dens = radm_find_section(a, RADM_SECTION_DENS)->offset;
    uint64_t sprs = radm_find_section(a, RADM_SECTION_SPRS)->offset;
    uint64_t emit = radm_find_section(a, RADM_SECTION_EMIT)->offset;
    uint64_t stat = radm_find_section(a, RADM_SECTION_STAT)->offset;
    uint32_t msize = a->meta.matrix_size;
    /* Directory entry index of a section type (the writer's fixed order). */
    uint32_t ent_perm = 2, ent_dens = 4, ent_ptch = 1;
    uint8_t *dir = b + 64;
    int fix = 1;
    if (!strcmp(name, "bad_magic.radm")) {
        b[1] = 'X';
        fix = 0;
    } else if (!strcmp(name, "bad_version.radm"))
        wr32(b + 8, 2);
    else if (!strcmp(name, "header_crc.radm")) {
        b[60] ^= 0x10;
        fix = 0;
    } else if (!strcmp(name, "truncated.radm")) {
        n /= 2;
        fix = 0;
    } else if (!strcmp(name, "trailing_data.radm")) {
        uint8_t *nb = realloc(b, n + 64);
        if (!nb) {
            free(a);
            free(b);
            return -1;
        }
        b = nb;
        memset(b + n, 0, 64);
        n += 64;
        fix = 0;
    } else if (!strcmp(name, "directory_crc.radm")) {
        dir[28] ^= 1;
        fix = 0;
    } else if (!strcmp(name, "section_crc.radm")) {
        b[stat + 24] ^= 1;
        fix = 0;
    } else if (!strcmp(name, "padding.radm")) {
        b[64 + 32 * a->section_count] = 0x5A;
        fix = 0;
    } else if (!strcmp(name, "overlap.radm"))
        wr64(dir + 32 * ent_perm + 8, ptch);
    else if (!strcmp(name, "offset_past_end.radm"))
        wr64(dir + 32 * ent_dens + 16, 1ull << 63);
    else if (!strcmp(name, "size_overflow.radm"))
        wr64(dir + 32 * ent_ptch + 16, UINT64_MAX - 63);
    else if (!strcmp(name, "section_count_huge.radm"))
        wr32(b + 16, 1000);
    else if (!strcmp(name, "missing_section.radm")) {
        wr32(dir + 32 * ent_perm, RADM_FOURCC('Z', 'Z', 'Z', 'Z'));
        wr32(dir + 32 * ent_perm + 4, 0);
    } else if (!strcmp(name, "patch_count_2p31.radm"))
        wr32(b + meta, 0x80000000u);
    else if (!strcmp(name, "patch_count_max.radm"))
        wr32(b + meta, 0x7FFFFFFFu);
    else if (!strcmp(name, "nan_vmax.radm"))
        wr32(b + meta + 96 + 16, 0x7FC00000u);
    else if (!strcmp(name, "tile_size_bad.radm"))
        wr32(b + meta + 32, 6);
    else if (!strcmp(name, "meta_reserved.radm"))
        wr32(b + meta + 92, 1);
    else if (!strcmp(name, "meta_transfer_form.radm"))
        wr32(b + meta + 36, 2);
    else if (!strcmp(name, "patch_unsorted.radm")) {
        uint8_t tmp[RADM_PATCH_SIZE];
        memcpy(tmp, b + ptch, RADM_PATCH_SIZE);
        memcpy(b + ptch, b + ptch + RADM_PATCH_SIZE, RADM_PATCH_SIZE);
        memcpy(b + ptch + RADM_PATCH_SIZE, tmp, RADM_PATCH_SIZE);
    } else if (!strcmp(name, "patch_part_gap.radm"))
        b[ptch + 14] = 1;
    else if (!strcmp(name, "patch_point_outside.radm")) {
        /* x = origin + (voxel + 3) * size: 1.5 voxels past the grown box. */
        float x = a->meta.grid_origin[0] + ((float)rd32(b + ptch) + 3.0f) * a->meta.voxel_size;
        uint32_t u;
        memcpy(&u, &x, sizeof u);
        wr32(b + ptch + 40, u);
    } else if (!strcmp(name, "perm_duplicate.radm"))
        wr32(b + perm + 4, rd32(b + perm));
    else if (!strcmp(name, "tile_entry.radm"))
        wr32(b + tdir + 8, rd32(b + tdir + 8) + 8);
    else if (!strcmp(name, "dense_padding.radm")) {
        /* The last tile (4x4 texels, one block) has column and row 35 as
         * padding: put it in 4-colour mode with white endpoints first. */
        uint64_t last = tdir + (uint64_t)(a->tiles_x * a->tiles_y - 1) * RADM_TILE_ENTRY_SIZE;
        uint64_t off = dens + (uint64_t)b[last] + ((uint64_t)b[last + 1] << 8);
        b[off] = 0xFF;
        b[off + 1] = 0xFF;
        b[off + 2] = 0x00;
        b[off + 3] = 0x00;
        memset(b + off + 4, 0, 4);
    } else if (!strcmp(name, "sparse_columns.radm")) {
        uint64_t c0 = sprs + 4 * ((uint64_t)msize + 1);
        uint32_t x = rd32(b + c0);
        wr32(b + c0, rd32(b + c0 + 4));
        wr32(b + c0 + 4, x);
    } else if (!strcmp(name, "sparse_nan.radm")) {
        uint32_t nnz = a->sparse_nnz;
        wr32(b + sprs + 4 * ((uint64_t)msize + 1) + 4 * (uint64_t)nnz, 0x7FC00000u);
    } else if (!strcmp(name, "emitter_index.radm"))
        wr32(b + emit + 8, msize);
    else if (!strcmp(name, "stat_name.radm"))
        b[stat] = 'T';
    else if (rcvr) {
        const radm_section_info *rs = radm_find_section(a, RADM_SECTION_RCVR);
        const uint64_t rv = rs ? rs->offset : 0;
        const uint32_t R = a->receiver_count;
        if (!rs) {
            free(a);
            free(b);
            return -1;
        }
        if (!strcmp(name, "receiver_size.radm"))
            wr32(b + rv, 0xFFFFFFu);
        else if (!strcmp(name, "receiver_slot.radm")) {
            /* receiver 1's slot step, right after receiver 0's record */
            uint64_t *slot = malloc(sizeof(uint64_t) * R);
            uint32_t *first = malloc(sizeof(uint32_t) * (R + 1)),
                     *patch = malloc(sizeof(uint32_t) * a->receiver_entries);
            float *weight = malloc(sizeof(float) * a->receiver_entries);
            if (slot && first && patch && weight) {
                radm_decode_receivers(a, slot, first, patch, weight);
                b[rv + 32 + radm_encode_receivers(1, slot, first, patch, weight, a->receiver_scale, NULL)] = 0;
            }
            free(slot);
            free(first);
            free(patch);
            free(weight);
        } else /* receiver_entry.radm: the first weight code, after receiver 0's slot step, count and patch */
            b[rv + 32 + 3] = 0;
    } else {
        free(a);
        free(b);
        return -1;
    }
    if (fix) synth_fix_crcs(b, n);
    free(a);
    *bytes = b;
    *size = n;
    return 0;
}
