/* synth.c: synthetic .radm files (see synth.h). */
#include "radm_synth.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

uint64_t radm_synth_next(uint64_t *state)
{
    uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* A draw of radm_synth_next as a double in [0, 1). */
static double unit_interval(uint64_t r) { return (double)(r >> 11) * (1.0 / 9007199254740992.0); }

double radm_synth_uniform(uint64_t *state) { return unit_interval(radm_synth_next(state)); }

/* A random block; texels past m (padding) get index 3 of a 3-colour block,
 * which every rule decodes to black. A block is zero (both endpoints 0) with
 * probability zero, or 1/16 when zero is 0. */
static void random_block(uint8_t *b, uint64_t *rng, uint32_t row0, uint32_t col0, uint32_t m, double zero)
{
    uint64_t r = radm_synth_next(rng);
    uint16_t c0 = (uint16_t)r, c1 = (uint16_t)(r >> 16);
    uint32_t idx = (uint32_t)(r >> 32);
    int padding = row0 + 4 > m || col0 + 4 > m;
    /* Energy-free blocks are common in real matrices. */
    const uint64_t z = radm_synth_next(rng);
    if (zero > 0.0 ? unit_interval(z) < zero : (z & 15u) == 0) c0 = c1 = 0;
    if (padding && c0 > c1) {
        uint16_t t = c0;
        c0 = c1;
        c1 = t;
    }
    if (padding)
        for (uint32_t t = 0; t < 16; t++)
            if (row0 + t / 4 >= m || col0 + t % 4 >= m) idx |= 3u << (2 * t);
    b[0] = (uint8_t)c0;
    b[1] = (uint8_t)(c0 >> 8);
    b[2] = (uint8_t)c1;
    b[3] = (uint8_t)(c1 >> 8);
    b[4] = (uint8_t)idx;
    b[5] = (uint8_t)(idx >> 8);
    b[6] = (uint8_t)(idx >> 16);
    b[7] = (uint8_t)(idx >> 24);
}

/* What radm_synth_write allocates, freed together whatever happened. */
typedef struct synth_buffers {
    radm_patch *patches;
    uint32_t *perm;
    uint32_t *in;
    const uint8_t **tile_ptr;
    uint8_t *blocks;
    uint32_t *row_start, *col, *emit_index;
    float *val, *ff;
} synth_buffers;

static void synth_buffers_free(synth_buffers *sb)
{
    free(sb->patches);
    free(sb->perm);
    free(sb->in);
    free(sb->tile_ptr);
    free(sb->blocks);
    free(sb->row_start);
    free(sb->col);
    free(sb->val);
    free(sb->emit_index);
    free(sb->ff);
}

/* The META of a g x g x g grid of 0.1 voxels. */
static void synth_meta(const radm_synth_options *o, uint32_t g, radm_meta *meta)
{
    meta->patch_count = o->n;
    meta->matrix_size = o->m;
    meta->channel_count = o->channels;
    meta->bounces = 3;
    meta->feed = o->feed;
    meta->split = RADM_SPLIT_CLAMP;
    meta->dense_codec = RADM_CODEC_BC1;
    meta->bc1_decoder = o->decoder;
    meta->tile_size = o->tile_size;
    meta->voxel_size = 0.1f;
    for (int k = 0; k < 3; k++) {
        meta->grid_dims[k] = g;
        meta->bounds_max[k] = 0.1f * (float)g;
    }
    for (uint32_t c = 0; c < o->channels; c++) {
        meta->channel[c].vmax = 0.02f + 0.01f * (float)c;
        meta->channel[c].log_range = c == 1 ? 25.0f : 18.5f;
        meta->channel[c].threshold = meta->channel[c].vmax;
    }
}

/* Patches: one per voxel in linear order (so sorted), axes cycling;
 * the first m of a shuffled order are in the matrix. */
static void synth_patches(const radm_meta *meta, uint32_t g, synth_buffers *sb, uint64_t *rng)
{
    const uint32_t n = meta->patch_count, m = meta->matrix_size;
    for (uint32_t p = 0; p < n; p++) {
        radm_patch *pa = &sb->patches[p];
        pa->voxel[0] = p % g;
        pa->voxel[1] = (p / g) % g;
        pa->voxel[2] = p / (g * g);
        pa->axis = (uint8_t)(p % 6);
        /* Whole faces: the point is the face centre, the area the face's. */
        radm_patch_center(meta, pa, pa->point);
        pa->area = meta->voxel_size * meta->voxel_size;
        for (int c = 0; c < 3; c++) pa->albedo[c] = (float)(0.2 + 0.7 * radm_synth_uniform(rng));
        sb->in[p] = p;
    }
    for (uint32_t i = n; i > 1; i--) {
        uint32_t j = (uint32_t)(radm_synth_next(rng) % i), t = sb->in[i - 1];
        sb->in[i - 1] = sb->in[j];
        sb->in[j] = t;
    }
    for (uint32_t s = 0; s < m; s++) {
        sb->perm[s] = sb->in[s];
        sb->patches[sb->in[s]].flags |= RADM_PATCH_IN_MATRIX;
    }
}

/* Emitters: storage indices spread over the matrix, increasing. 0: out of memory. */
static int synth_emitters(const radm_synth_options *o, radm_write_desc *d, synth_buffers *sb, uint64_t *rng)
{
    const uint32_t m = o->m;
    uint32_t k_emit = o->emitters < m ? o->emitters : m;
    if (!k_emit) return 1;
    sb->emit_index = calloc(k_emit, sizeof *sb->emit_index);
    sb->ff = calloc((size_t)k_emit * m, sizeof *sb->ff);
    if (!sb->emit_index || !sb->ff) return 0;
    for (uint32_t e = 0; e < k_emit; e++) {
        sb->emit_index[e] = (uint32_t)((uint64_t)e * m / k_emit);
        radm_patch *pa = &sb->patches[sb->perm[sb->emit_index[e]]];
        pa->flags |= RADM_PATCH_EMITTER;
        pa->emission[0] = 17.0f;
        pa->emission[1] = 12.0f;
        pa->emission[2] = 4.0f;
        for (uint32_t s = 0; s < m; s++)
            sb->ff[(size_t)e * m + s] = s == sb->emit_index[e] ? 0.0f : (float)(0.01 * radm_synth_uniform(rng));
    }
    d->emitter_count = k_emit;
    d->emitter_index = sb->emit_index;
    d->emitter_ff = sb->ff;
    return 1;
}

/* Dense tiles: random blocks, a fraction o->absent of the tiles left out.
 * 0: out of memory. */
static int synth_tiles(const radm_synth_options *o, radm_write_desc *d, uint32_t tiles_edge, synth_buffers *sb,
                       uint64_t *rng)
{
    const uint32_t m = o->m;
    const size_t tiles = (size_t)tiles_edge * tiles_edge;
    size_t total_blocks = 0;
    radm_asset shape;
    memset(&shape, 0, sizeof shape);
    shape.meta = d->meta;
    shape.padded_size = (m + 3) & ~3u;
    shape.tiles_x = shape.tiles_y = tiles_edge;
    for (size_t t = 0; t < tiles; t++) {
        uint32_t w, h;
        radm_tile_extent(&shape, (uint32_t)(t % tiles_edge), (uint32_t)(t / tiles_edge), &w, &h);
        total_blocks += (size_t)(w / 4) * (h / 4);
    }
    sb->blocks = malloc(total_blocks * 8 + 8);
    if (!sb->blocks) return 0;
    size_t at = 0;
    for (size_t t = 0; t < tiles; t++) {
        uint32_t tx = (uint32_t)(t % tiles_edge), ty = (uint32_t)(t / tiles_edge), w, h;
        radm_tile_extent(&shape, tx, ty, &w, &h);
        if (radm_synth_uniform(rng) < o->absent) continue;
        sb->tile_ptr[t] = sb->blocks + at * 8;
        for (uint32_t by = 0; by < h / 4; by++)
            for (uint32_t bx = 0; bx < w / 4; bx++, at++)
                random_block(sb->blocks + at * 8, rng, ty * o->tile_size + by * 4, tx * o->tile_size + bx * 4, m,
                             o->zero);
    }
    d->tile_blocks = sb->tile_ptr;
    return 1;
}

/* Sparse part: a few strong entries per row (the near field). 0: out of memory. */
static int synth_sparse(const radm_synth_options *o, radm_write_desc *d, synth_buffers *sb, uint64_t *rng)
{
    const uint32_t m = o->m, ch = o->channels;
    if (!o->sparse || m == 0) return 1;
    uint32_t *row_start = sb->row_start = calloc((size_t)m + 1, sizeof *sb->row_start);
    uint32_t *col = sb->col = calloc((size_t)m * 3, sizeof *sb->col);
    float *val = sb->val = calloc((size_t)m * 3 * ch, sizeof *sb->val);
    if (!row_start || !col || !val) return 0;
    uint32_t nnz = 0;
    for (uint32_t s = 0; s < m; s++) {
        row_start[s] = nnz;
        uint32_t c = (uint32_t)(radm_synth_next(rng) % m);
        uint32_t count = (uint32_t)(radm_synth_next(rng) % 4);
        for (uint32_t k = 0; k < count && c < m; k++) {
            col[nnz] = c;
            for (uint32_t q = 0; q < ch; q++) val[(size_t)nnz * ch + q] = (float)(0.05 * radm_synth_uniform(rng));
            nnz++;
            c += 1 + (uint32_t)(radm_synth_next(rng) % 7);
            if (nnz >= m * 3) break;
        }
        if (nnz >= m * 3) {
            for (uint32_t s2 = s + 1; s2 <= m; s2++) row_start[s2] = nnz;
            break;
        }
    }
    row_start[m] = nnz;
    if (nnz > 0) {
        d->sparse_row_start = row_start;
        d->sparse_col = col;
        d->sparse_value = val;
    }
    return 1;
}

radm_result radm_synth_write(const radm_synth_options *o, uint8_t **out, size_t *size, radm_error *err)
{
    uint64_t rng = o->seed * 2654435761u + 1;
    const uint32_t n = o->n, m = o->m;
    radm_write_desc d;
    memset(&d, 0, sizeof d);
    uint32_t g = 1;
    while ((uint64_t)g * g * g < n) g++;
    synth_meta(o, g, &d.meta);

    synth_buffers sb;
    memset(&sb, 0, sizeof sb);
    sb.patches = calloc(n, sizeof *sb.patches);
    sb.perm = calloc(m ? m : 1, sizeof *sb.perm);
    sb.in = calloc(n, sizeof *sb.in);
    const uint32_t tiles_edge = radm_tiles_per_edge(m, o->tile_size);
    const size_t tiles = (size_t)tiles_edge * tiles_edge;
    sb.tile_ptr = calloc(tiles ? tiles : 1, sizeof *sb.tile_ptr);
    radm_result r = RADM_ERROR_OUT_OF_MEMORY;
    if (!sb.patches || !sb.perm || !sb.in || !sb.tile_ptr) goto done;

    synth_patches(&d.meta, g, &sb, &rng);
    if (!synth_emitters(o, &d, &sb, &rng) || !synth_tiles(o, &d, tiles_edge, &sb, &rng) ||
        !synth_sparse(o, &d, &sb, &rng))
        goto done;
    d.patches = sb.patches;
    d.perm = sb.perm;
    r = radm_write_memory(&d, out, size, err);
done:
    if (r == RADM_ERROR_OUT_OF_MEMORY && !(err && err->code))
        radm_error_set(err, r, "", "synth", UINT64_MAX, "out of memory");
    synth_buffers_free(&sb);
    return r;
}
