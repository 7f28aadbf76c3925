/* minibake.h: a small baker for the render tests, from the bake and
 * compression libraries straight to a baked glTF + .radm, used only until
 * (and beside) `radm bake`. Two translation units because radm/compress.h
 * names enum values that radm/container.h also names. */
#ifndef RADM_TEST_MINIBAKE_H
#define RADM_TEST_MINIBAKE_H

#include <stdint.h>
#include "radm/result.h"

typedef struct mb_patch {
    uint32_t voxel[3];
    uint32_t axis, part;
    float albedo[3], emission[3], point[3], area;
} mb_patch;

typedef struct mb_result {
    uint32_t n, channels, tile_size, tiles_per_side, decoder, split;
    double voxel_size, origin[3];
    uint32_t dims[3];
    float bounds_min[3], bounds_max[3];
    mb_patch *patches;       /* sorted as the bake sorts them */
    float *F;                /* n x n, F[receiver * n + sender] */
    uint32_t *perm;          /* storage -> patch */
    float vmax[3], log_range[3], threshold;
    const uint8_t **tile_blocks; /* tiles_per_side^2, NULL = absent */
    uint32_t nnz;
    uint32_t *row_start, *col;
    float *value;
    void *keep;              /* what owns the arrays */
} mb_result;

/* Bakes scene_path (3 bounces, about target patches, spatial order). */
radm_result mb_bake(const char *scene_path, uint32_t target, mb_result *out, radm_error *err);
void mb_free(mb_result *r);

#endif
