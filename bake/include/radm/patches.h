/* radm/patches.h: voxel patches, the simplified scene the transfer is built on.
 *
 * The triangles are voxelised conservatively (every voxel a triangle passes
 * through with non-zero area gets the piece of it inside the voxel, by exact
 * polygon clipping). Each piece is assigned to the voxel face its normal
 * points through most (dominant axis and sign; both signs for double-sided
 * materials), and every (voxel, face) that receives surface becomes a patch;
 * when a wall thinner than the voxel separates surface on the same face (two
 * rooms' floors under their shared wall), each side becomes its own patch
 * ("part", found by rays against the triangles), so no light leaks.
 *
 * A patch is an axis-aligned rectangle: the voxel face square clipped to the
 * tangent bounding box of the surface it stands for, placed at the plane
 * through that surface's area-weighted centroid. Interior patches are the
 * full square voxel_size^2; patches at a surface's border are smaller, which
 * keeps the senders of a closed room from overlapping (rows of F sum to 1)
 * instead of poking past the walls by the grid offset. `area` holds it.
 *
 * The grid origin is the scene's minimum corner minus a fraction of a voxel
 * chosen (among a few candidates) to keep axis-aligned surfaces away from
 * voxel boundaries; all arithmetic runs in voxel units relative to it, so the
 * patches do not depend on the scene's scale. */
#ifndef RADM_PATCHES_H
#define RADM_PATCHES_H

#include <stdint.h>
#include "radm/result.h"
#include "radm/scene.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Patch flags. */
#define RADM_PATCH_BLACK 1u   /* albedo 0 in every channel: reflects nothing */

/* Axis codes: 0 +x, 1 -x, 2 +y, 3 -y, 4 +z, 5 -z (the outward normal). */
typedef struct radm_bake_patch {
    int32_t voxel[3];      /* integer voxel (i, j, k) */
    uint8_t axis;          /* 0..5 */
    uint8_t flags;         /* RADM_PATCH_* */
    uint8_t vis_count;     /* 1..4 visibility points in vis[] */
    uint8_t part;          /* 0.. when a wall inside the voxel splits the face's surface */
    float albedo[3];       /* area-weighted, textures sampled */
    float emission[3];     /* area-weighted, textures sampled (W/m^2/sr units of the scene) */
    float point[3];        /* area-weighted centroid of the surface (world, metres) */
    float normal[3];       /* area-weighted surface normal, unit, facing the face side */
    float rect_min[2];     /* the rectangle in the face's tangent axes (world metres): */
    float rect_max[2];     /*   tangent axes are (a+1)%3 and (a+2)%3 for axis a = axis/2 */
    float plane;           /* the rectangle's coordinate along its axis (world metres) */
    float area;            /* rectangle area, m^2 (voxel_size^2 for interior patches) */
    float surface_area;    /* area of the triangles it stands for, m^2 */
    float vis[4][3];       /* surface points (per face quadrant) for visibility rays, world */
} radm_bake_patch;

typedef struct radm_patch_set {
    uint32_t count;
    radm_bake_patch *patches;   /* sorted by (voxel linear index, axis, part) */
    double voxel_size;     /* metres */
    double origin[3];      /* world position of voxel (0,0,0)'s minimum corner */
    uint32_t dims[3];      /* grid size in voxels */
    int grey;              /* 1 when every patch's albedo has r == g == b */
    int has_emission;      /* 1 when some patch emits */
    uint64_t pieces;       /* triangle pieces voxelised (statistics) */
} radm_patch_set;

typedef struct radm_patch_options {
    double voxel_size;        /* metres; 0 = choose one for about target_patches */
    uint32_t target_patches;  /* used when voxel_size == 0 (default 1024) */
    uint32_t max_dim;         /* refuse grids larger than this per axis (default 4096) */
} radm_patch_options;

/* Voxelises the scene into patches. Needs a scene with finite positions;
 * an empty scene (no triangles, or only degenerate ones) gives count 0 and
 * RADM_OK. Returns RADM_ERROR_INVALID_ARGUMENT for a bad voxel size,
 * RADM_ERROR_NOT_FINITE for NaN/Inf coordinates (err names the triangle),
 * RADM_ERROR_TOO_LARGE for a grid over max_dim. *out is zeroed on failure.
 * When searching by target_patches the result has the count closest to the
 * target among a few voxel sizes tried (deterministic). */
radm_result radm_patches_build(const radm_scene *scene, const radm_patch_options *opts,
                               radm_patch_set *out, radm_error *err);

/* Frees the patch array; the set is zeroed. NULL-safe. */
void radm_patches_free(radm_patch_set *set);

/* The patch that covers the world point p on a surface with normal n (any
 * length): the voxel containing p, the face the normal points through most;
 * among that face's parts, the one with the nearest surface point; when the
 * (voxel, face) has no patch the 26 neighbouring voxels are tried, nearest
 * point wins. Returns the index into set->patches or -1. Binary search in the
 * sorted list: O(log N). */
int32_t radm_patches_lookup(const radm_patch_set *set, const float p[3], const float n[3]);

/* Index of the first patch (part 0) for (voxel i, j, k, axis), or -1; its
 * other parts, if any, follow it directly. */
int32_t radm_patches_find(const radm_patch_set *set, int32_t i, int32_t j, int32_t k, int axis);

#ifdef __cplusplus
}
#endif
#endif
