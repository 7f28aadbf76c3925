/* synth.c: see synth.h. */
#include "synth.h"
#include "radm_synth.h" /* radm_synth_next: the one splitmix64 */

#include <stdlib.h>
#include <string.h>

static float unit(uint64_t *st) { return (float)(radm_synth_next(st) >> 40) / (float)(1u << 24); }

int synth_make(synth *s, const synth_params *p)
{
    memset(s, 0, sizeof *s);
    uint64_t st = p->seed;
    radm_meta *m = &s->desc.meta;
    uint32_t n = p->patches;
    m->patch_count = n;
    m->channel_count = p->channels;
    m->bounces = 3;
    m->feed = RADM_FEED_DIRECT;
    m->split = RADM_SPLIT_CLAMP;
    m->dense_codec = RADM_CODEC_BC1;
    m->bc1_decoder = p->bc1_decoder ? p->bc1_decoder : 1;
    m->tile_size = p->tile_size;
    m->voxel_size = 0.25f;
    m->grid_origin[0] = -1.0f;
    m->grid_origin[1] = 0.0f;
    m->grid_origin[2] = -1.0f;
    m->grid_dims[0] = 8;
    m->grid_dims[1] = 8;
    m->grid_dims[2] = 8;
    for (int d = 0; d < 3; d++) {
        m->bounds_min[d] = m->grid_origin[d];
        m->bounds_max[d] = m->grid_origin[d] + 2.0f;
    }
    for (uint32_t c = 0; c < p->channels; c++) {
        m->channel[c].vmax = 0.02f + 0.01f * (float)c;
        m->channel[c].log_range = 25.0f - 3.0f * (float)c;
        m->channel[c].threshold = m->channel[c].vmax;
    }
    /* Patches: walk voxels in linear order, pick faces at random, and split
     * some faces in two parts (a thin wall across the face): sorted by
     * construction. Points are the face centre (one part) or the centres of
     * the two halves; areas the whole face, or the halves' 0.6 / 0.4 (a part
     * after the third patch, so damaged files that swap patches 0 and 1 show
     * only the order problem). */
    s->patches = calloc(n ? n : 1, sizeof *s->patches);
    if (!s->patches) return -1;
    uint32_t made = 0, in = 0;
    const float h = m->voxel_size;
    for (uint32_t v = 0; v < 512 && made < n; v++) {
        for (uint8_t axis = 0; axis < 6 && made < n; axis++) {
            if (radm_synth_next(&st) % 4 != 0) continue;
            uint32_t parts = made >= 3 && radm_synth_next(&st) % 5 == 0 && made + 1 < n ? 2 : 1;
            for (uint32_t part = 0; part < parts; part++) {
                radm_patch *q = &s->patches[made];
                q->voxel[0] = v % 8;
                q->voxel[1] = (v / 8) % 8;
                q->voxel[2] = v / 64;
                q->axis = axis;
                q->part = (uint8_t)part;
                radm_patch_center(m, q, q->point);
                q->area = h * h;
                if (parts == 2) {
                    /* The wall runs across the first axis along the face. */
                    int lat = (axis / 2 + 1) % 3;
                    float share = part == 0 ? 0.6f : 0.4f;
                    q->point[lat] += (part == 0 ? -0.5f + 0.3f : 0.5f - 0.2f) * h;
                    q->area = share * h * h;
                }
                for (int c = 0; c < 3; c++) q->albedo[c] = 0.2f + 0.7f * unit(&st);
                if (p->emitters && made % (uint32_t)p->emitters == 1) {
                    q->flags |= RADM_PATCH_EMITTER;
                    for (int c = 0; c < 3; c++) q->emission[c] = 1.0f + (float)c;
                }
                if (!(p->out_every && made % p->out_every == p->out_every - 1)) {
                    q->flags |= RADM_PATCH_IN_MATRIX;
                    in++;
                }
                made++;
            }
        }
    }
    if (made < n) return -1;
    m->matrix_size = in;
    s->perm = calloc(in ? in : 1, sizeof *s->perm);
    if (!s->perm) return -1;
    uint32_t k = 0;
    for (uint32_t i = 0; i < n; i++)
        if (s->patches[i].flags & RADM_PATCH_IN_MATRIX) s->perm[k++] = i;
    for (uint32_t i = in; i > 1; i--) { /* Fisher-Yates */
        uint32_t j = (uint32_t)(radm_synth_next(&st) % i);
        uint32_t t = s->perm[i - 1];
        s->perm[i - 1] = s->perm[j];
        s->perm[j] = t;
    }
    uint32_t edge = radm_tiles_per_edge(in, p->tile_size);
    s->tile_count = edge * edge;
    s->tiles = calloc(s->tile_count ? s->tile_count : 1, sizeof *s->tiles);
    if (!s->tiles) return -1;
    radm_asset shape;
    memset(&shape, 0, sizeof shape);
    shape.meta = *m;
    shape.padded_size = (in + 3) & ~3u;
    shape.tiles_x = shape.tiles_y = edge;
    for (uint32_t t = 0; t < s->tile_count; t++) {
        if (p->absent_every && t % (uint32_t)p->absent_every == 1) continue;
        uint32_t tw, th;
        radm_tile_extent(&shape, t % edge, t / edge, &tw, &th);
        size_t bytes = (size_t)(tw / 4) * (th / 4) * 8;
        s->tiles[t] = malloc(bytes);
        if (!s->tiles[t]) return -1;
        for (size_t b = 0; b < bytes; b++) s->tiles[t][b] = (uint8_t)radm_synth_next(&st);
        /* Texels past M must decode to black: 3-colour mode, index 3. */
        for (uint32_t by = 0; by < th / 4; by++)
            for (uint32_t bx = 0; bx < tw / 4; bx++) {
                uint32_t gx = (t % edge) * p->tile_size + bx * 4, gy = (t / edge) * p->tile_size + by * 4;
                if (gx + 4 <= in && gy + 4 <= in) continue;
                uint8_t *blk = s->tiles[t] + ((size_t)by * (tw / 4) + bx) * 8;
                uint16_t c0 = (uint16_t)(blk[0] | blk[1] << 8), c1 = (uint16_t)(blk[2] | blk[3] << 8);
                if (c0 > c1) {
                    uint16_t tmp = c0;
                    c0 = c1;
                    c1 = tmp;
                }
                blk[0] = (uint8_t)c0;
                blk[1] = (uint8_t)(c0 >> 8);
                blk[2] = (uint8_t)c1;
                blk[3] = (uint8_t)(c1 >> 8);
                uint32_t idx =
                    (uint32_t)blk[4] | (uint32_t)blk[5] << 8 | (uint32_t)blk[6] << 16 | (uint32_t)blk[7] << 24;
                for (uint32_t texel = 0; texel < 16; texel++)
                    if (gx + texel % 4 >= in || gy + texel / 4 >= in) idx |= 3u << (2 * texel);
                for (int i = 0; i < 4; i++) blk[4 + i] = (uint8_t)(idx >> (8 * i));
            }
    }
    s->desc.patches = s->patches;
    s->desc.perm = s->perm;
    s->desc.tile_blocks = (const uint8_t *const *)s->tiles;
    if (p->sparse_per_row && in) {
        uint32_t per = (uint32_t)p->sparse_per_row < in ? (uint32_t)p->sparse_per_row : in;
        s->row_start = calloc(in + 1, sizeof *s->row_start);
        s->col = calloc((size_t)in * per, sizeof *s->col);
        s->value = calloc((size_t)in * per * p->channels, sizeof *s->value);
        if (!s->row_start || !s->col || !s->value) return -1;
        uint32_t nnz = 0;
        for (uint32_t r = 0; r < in; r++) {
            s->row_start[r] = nnz;
            uint32_t stride = in / per;
            uint32_t c0 = (uint32_t)(radm_synth_next(&st) % stride);
            for (uint32_t e = 0; e < per; e++) {
                s->col[nnz] = c0 + e * stride;
                for (uint32_t c = 0; c < p->channels; c++) s->value[(size_t)nnz * p->channels + c] = 0.05f * unit(&st);
                nnz++;
            }
        }
        s->row_start[in] = nnz;
        s->desc.sparse_row_start = s->row_start;
        s->desc.sparse_col = s->col;
        s->desc.sparse_value = s->value;
    }
    if (p->emitters && in) {
        uint32_t cnt = 0;
        for (uint32_t r = 0; r < in; r++)
            if (s->patches[s->perm[r]].flags & RADM_PATCH_EMITTER) cnt++;
        if (cnt) {
            s->emit_index = calloc(cnt, sizeof *s->emit_index);
            s->emit_ff = calloc((size_t)cnt * in, sizeof *s->emit_ff);
            if (!s->emit_index || !s->emit_ff) return -1;
            uint32_t e = 0;
            for (uint32_t r = 0; r < in; r++)
                if (s->patches[s->perm[r]].flags & RADM_PATCH_EMITTER) s->emit_index[e++] = r;
            for (size_t i = 0; i < (size_t)cnt * in; i++) s->emit_ff[i] = 0.1f * unit(&st);
            s->desc.emitter_count = cnt;
            s->desc.emitter_index = s->emit_index;
            s->desc.emitter_ff = s->emit_ff;
        }
    }
    if (p->provenance) {
        s->desc.tool_version = "radm 0.1.0 (synthetic)";
        s->desc.options = "--bounces 3 --threshold auto";
        for (int i = 0; i < 32; i++) s->desc.scene_hash[i] = (uint8_t)(i * 7 + 1);
    }
    if (p->stats) {
        static const char *names[4] = {"transfer_rel_fro", "radiosity_rel_rms", "spectral_radius", "truncation"};
        static const double vals[4] = {0.0123, 0.0061, 0.83, 0.41};
        for (int i = 0; i < 4; i++) {
            memset(&s->stats[i], 0, sizeof s->stats[i]);
            strcpy(s->stats[i].name, names[i]);
            s->stats[i].value = vals[i];
        }
        s->desc.stat_count = 4;
        s->desc.stats = s->stats;
    }
    return 0;
}

void synth_free(synth *s)
{
    if (s->tiles)
        for (uint32_t t = 0; t < s->tile_count; t++) free(s->tiles[t]);
    free(s->tiles);
    free(s->patches);
    free(s->perm);
    free(s->row_start);
    free(s->col);
    free(s->value);
    free(s->emit_index);
    free(s->emit_ff);
    memset(s, 0, sizeof *s);
}

static uint32_t rd32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static uint64_t rd64(const uint8_t *p) { return (uint64_t)rd32(p) | ((uint64_t)rd32(p + 4) << 32); }

static void wr32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++) p[i] = (uint8_t)(v >> (8 * i));
}

void synth_fix_crcs(uint8_t *b, size_t size)
{
    if (size < RADM_HEADER_SIZE) return;
    uint32_t count = rd32(b + 16);
    uint64_t dir = rd64(b + 24);
    if (count <= RADM_MAX_SECTIONS && dir <= size && (uint64_t)count * 32 <= size - dir) {
        for (uint32_t i = 0; i < count; i++) {
            uint8_t *e = b + dir + 32 * (uint64_t)i;
            uint64_t off = rd64(e + 8), sz = rd64(e + 16);
            if (off <= size && sz <= size - off) wr32(e + 24, radm_crc32(0, b + off, (size_t)sz));
        }
        wr32(b + 40, radm_crc32(0, b + dir, (size_t)count * 32));
    }
    wr32(b + 60, radm_crc32(0, b, 60));
}
