/* minibake_core.c: the bake half of minibake.h (bake + compression libraries). */
#include "minibake.h"

#include <math.h>
#include <float.h>
#include <stdlib.h>
#include <string.h>

#include "radm/bake.h"
#include "radm/compress.h"
#include "radm/scene.h"

typedef struct mb_keep {
    radm_bake_result bake;
    radm_compressed comp;
    float *T[3];     /* merged transfer, m x m */
    float *F;        /* merged form factors */
} mb_keep;

/* The container keeps one patch per voxel face; the bake may cut a face in
 * parts (a wall through the voxel). Parts are merged for this fixture:
 * a merged receiver's row is the area-weighted mean of its parts' rows
 * (its exitance is their mean), a merged sender's column the sum of its
 * parts' columns (they send the same exitance). group[i] = merged index. */
static uint32_t merge_groups(const radm_patch_set *ps, uint32_t *group)
{
    uint32_t m = 0;
    for (uint32_t i = 0; i < ps->count; i++) {
        const radm_bake_patch *p = &ps->patches[i], *q = i ? &ps->patches[i - 1] : NULL;
        if (q && memcmp(p->voxel, q->voxel, sizeof p->voxel) == 0 && p->axis == q->axis)
            group[i] = m - 1;
        else
            group[i] = m++;
    }
    return m;
}

static void merge_matrix(const float *A, uint32_t n, const uint32_t *group, const double *wrow,
                         uint32_t m, float *out)
{
    memset(out, 0, sizeof(float) * (size_t)m * m);
    for (uint32_t i = 0; i < n; i++)
        for (uint32_t j = 0; j < n; j++)
            out[(size_t)group[i] * m + group[j]] += (float)(wrow[i] * A[(size_t)i * n + j]);
}

radm_result mb_bake(const char *scene_path, uint32_t target, mb_result *out, radm_error *err)
{
    memset(out, 0, sizeof *out);
    radm_scene *scene = NULL;
    radm_scene_load_options lo = {1, 0};
    radm_result r = radm_scene_load(scene_path, &lo, &scene, err);
    if (r != RADM_OK)
        return r;
    mb_keep *k = calloc(1, sizeof *k);
    radm_bake_options bo;
    memset(&bo, 0, sizeof bo);
    bo.target_patches = target;
    bo.force_rgb = 1;
    bo.threads = 2;
    r = radm_bake_run(scene, &bo, &k->bake, err);
    uint32_t m = 0;
    mb_patch *merged = NULL;
    if (r == RADM_OK) {
        const radm_patch_set *ps = &k->bake.patches;
        const uint32_t n0 = ps->count;
        uint32_t *group = malloc(sizeof(uint32_t) * n0);
        m = merge_groups(ps, group);
        double *garea = calloc(m, sizeof(double)), *wrow = malloc(sizeof(double) * n0);
        for (uint32_t i = 0; i < n0; i++)
            garea[group[i]] += ps->patches[i].area;
        merged = calloc(m, sizeof(mb_patch));
        for (uint32_t i = 0; i < n0; i++) {
            const radm_bake_patch *p = &ps->patches[i];
            mb_patch *g = &merged[group[i]];
            wrow[i] = p->area / garea[group[i]];
            for (int d = 0; d < 3; d++) {
                g->voxel[d] = (uint32_t)p->voxel[d];
                g->albedo[d] += (float)(wrow[i] * p->albedo[d]);
                g->emission[d] += (float)(wrow[i] * p->emission[d]);
            }
            g->axis = p->axis;
        }
        const int ch = k->bake.transfer.channels;
        for (int c = 0; c < ch; c++) {
            k->T[c] = malloc(sizeof(float) * (size_t)m * m);
            merge_matrix(k->bake.transfer.T[c], n0, group, wrow, m, k->T[c]);
        }
        k->F = malloc(sizeof(float) * (size_t)m * m);
        merge_matrix(k->bake.F, n0, group, wrow, m, k->F);
        free(garea);
        free(wrow);
        const uint32_t n = m;
        float (*centre)[3] = calloc(n, sizeof(float) * 3);
        uint8_t *axis = malloc(n);
        uint32_t *perm = malloc(sizeof(uint32_t) * n);
        for (uint32_t i = 0; i < n0; i++) {
            for (int d = 0; d < 3; d++)
                centre[group[i]][d] = (float)(ps->origin[d] + (merged[group[i]].voxel[d] + 0.5) * ps->voxel_size);
            axis[group[i]] = ps->patches[i].axis;
        }
        free(group);
        r = radm_reorder(RADM_ORDER_SPATIAL, n, (const float(*)[3])centre, axis, NULL, 0, perm, err);
        if (r == RADM_OK) {
            radm_compress_options co;
            memset(&co, 0, sizeof co);
            co.threads = 2;
            const float *T[3] = {k->T[0], k->T[1], k->T[2]};
            r = radm_compress(T, n, (uint32_t)k->bake.transfer.channels, perm, &co, &k->comp, err);
        }
        free(centre);
        free(axis);
        free(perm);
    }
    if (r == RADM_OK) {
        const radm_patch_set *ps = &k->bake.patches;
        const radm_compressed *c = &k->comp;
        out->n = m;
        out->channels = c->channels;
        out->tile_size = c->tile_size;
        out->tiles_per_side = c->tiles_per_side;
        out->decoder = (uint32_t)c->decoder;
        out->split = (uint32_t)c->split;
        out->voxel_size = ps->voxel_size;
        memcpy(out->origin, ps->origin, sizeof out->origin);
        memcpy(out->dims, ps->dims, sizeof out->dims);
        memcpy(out->bounds_min, scene->bounds_min, sizeof out->bounds_min);
        memcpy(out->bounds_max, scene->bounds_max, sizeof out->bounds_max);
        out->patches = merged;
        merged = NULL;
        out->F = k->F;
        out->perm = c->perm;
        memcpy(out->vmax, c->vmax, sizeof out->vmax);
        memcpy(out->log_range, c->log_range, sizeof out->log_range);
        out->threshold = isfinite(c->threshold) ? c->threshold : FLT_MAX;
        const uint32_t tiles = c->tiles_per_side * c->tiles_per_side;
        out->tile_blocks = calloc(tiles, sizeof(uint8_t *));
        for (uint32_t t = 0; t < tiles; t++)
            out->tile_blocks[t] = c->tile_present[t] ? c->blocks + c->tile_offset[t] : NULL;
        out->nnz = c->nnz;
        out->row_start = c->row_start;
        out->col = c->col;
        out->value = c->value;
        out->keep = k;
    } else {
        radm_bake_result_free(&k->bake);
        radm_compressed_free(&k->comp);
        for (int c = 0; c < 3; c++)
            free(k->T[c]);
        free(k->F);
        free(k);
    }
    free(merged);
    radm_scene_free(scene);
    return r;
}

void mb_free(mb_result *r)
{
    mb_keep *k = r->keep;
    if (k) {
        radm_bake_result_free(&k->bake);
        radm_compressed_free(&k->comp);
        for (int c = 0; c < 3; c++)
            free(k->T[c]);
        free(k->F);
        free(k);
    }
    free(r->patches);
    free(r->tile_blocks);
    memset(r, 0, sizeof *r);
}
