/* surface.h (internal to radm_bake): the scene's surface cut into voxels.
 *
 * Every triangle is clipped exactly against the voxel slabs (half-open, so a
 * polygon lying on a voxel boundary belongs to one voxel, the upper one); each
 * piece with area reports its voxel, area, normal and, when sampling, its
 * mean albedo and emission (textures integrated with about one sample per
 * four texels, at least one per piece) and centroid. A cut-out material's
 * alpha is sampled the same way (also without sampling): the solid fraction,
 * over which albedo and emission are averaged. Coordinates are voxel
 * units relative to the grid origin. Pieces arrive triangle by triangle in
 * index order, so any reduction in arrival order is deterministic. */
#ifndef RADM_SURFACE_H
#define RADM_SURFACE_H

#include <stdint.h>
#include "radm/result.h"
#include "radm_scene.h"

typedef struct radm_piece {
    uint64_t voxel;       /* linear index i + X (j + Y k) */
    uint32_t tri;         /* the triangle it came from */
    uint8_t double_sided; /* the material emits on both sides */
    uint8_t emissive;     /* the material's emissive factor is not zero (known without sampling) */
    uint8_t cutout;       /* the material has cut-outs (alphaMode MASK or BLEND) */
    double area;          /* voxel units^2 */
    double solid;         /* the fraction of it that is surface (1 unless cutout; sampled always) */
    double normal[3];     /* unit, the triangle's front side */
    double albedo[3];     /* means over the piece's solid part (sampling only) */
    double emission[3];
    double centroid[3]; /* voxel units (sampling only) */
} radm_piece;

/* Returns 0 to stop (out of memory in the callee); radm_surface_clip then
 * returns RADM_ERROR_OUT_OF_MEMORY. */
typedef int (*radm_piece_fn)(void *user, const radm_piece *piece);

/* Pieces smaller than this (voxel units^2: a millionth of a face) are a
 * surface grazing a voxel: they carry nothing and would make the voxel model
 * depend on the tessellation, so they are not reported. */
#define RADM_PIECE_MIN_AREA 1e-6

/* Clips every triangle of s into the grid (origin, h, dims) and calls fn per
 * piece. sample = 0 skips materials and centroids (occupancy only). */
radm_result radm_surface_clip(const radm_scene *s, const double origin[3], double h, const uint32_t dims[3], int sample,
                              radm_piece_fn fn, void *user, radm_error *err);

#endif
