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
} mb_keep;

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
    mb_patch *merged = NULL; /* the patches in the neutral form minibake.c writes */
    if (r == RADM_OK) {
        const radm_patch_set *ps = &k->bake.patches;
        const uint32_t n0 = ps->count;
        m = n0;
        merged = calloc(m, sizeof(mb_patch));
        for (uint32_t g = 0; g < m; g++) {
            const radm_bake_patch *p = &ps->patches[g];
            for (int d = 0; d < 3; d++) {
                merged[g].voxel[d] = (uint32_t)p->voxel[d];
                merged[g].albedo[d] = p->albedo[d];
                merged[g].emission[d] = p->emission[d];
                merged[g].point[d] = p->point[d];
            }
            merged[g].axis = p->axis;
            merged[g].part = p->part;
            merged[g].area = p->area;
        }
        const uint32_t n = m;
        float (*centre)[3] = calloc(n, sizeof(float) * 3);
        uint8_t *axis = malloc(n);
        uint32_t *perm = malloc(sizeof(uint32_t) * n);
        for (uint32_t g = 0; g < m; g++) {
            memcpy(centre[g], ps->patches[g].point, sizeof centre[g]);
            axis[g] = ps->patches[g].axis;
        }
        r = radm_reorder(RADM_ORDER_SPATIAL, n, (const float(*)[3])centre, axis, NULL, 0, perm, err);
        if (r == RADM_OK) {
            radm_compress_options co;
            memset(&co, 0, sizeof co);
            co.threads = 2;
            const float *T[3] = {k->bake.transfer.T[0], k->bake.transfer.T[1], k->bake.transfer.T[2]};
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
        out->F = k->bake.F;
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
        free(k);
    }
    free(r->patches);
    free(r->tile_blocks);
    memset(r, 0, sizeof *r);
}
