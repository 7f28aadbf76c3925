/* radm_patches.h: the voxel model, the simplified scene the transfer is built on.
 *
 * The scene is voxelised into equal cubes. A voxel is occupied (opaque) when
 * surface passes through it (a triangle piece of at least a millionth of a
 * face, by exact clipping). The empty space reachable from the outside of the
 * scene, from a light or from a camera is found by a flood fill; every face
 * between an occupied voxel and a reachable empty one is a patch: a square of
 * exactly voxel_size^2 on the voxel boundary, facing the empty side. So:
 *
 * - the patches do not depend on how the mesh is cut into triangles;
 * - they are watertight: the occupied voxels are the opaque volume they
 *   enclose, a wall thinner than a voxel still fills one and has a patch on
 *   each side, and nothing leaks through it (visibility is a march through
 *   the same voxels, radm_patch_visible);
 * - N grows with the surface's voxel area, not with its triangles; faces of
 *   closed cavities (inside solid objects) are left out;
 * - a surface point finds its patch from its voxel and normal.
 *
 * A face stands for the surface inside its voxel as seen through it: its
 * albedo is the surface's mean weighted by projected area (area |n . d|, d the
 * face's outward normal; back sides reflect too, as in the path tracer), its
 * emission the emitted flux through the face over its area (area max(n . d, 0)
 * on the emitting side, both sides for double-sided materials), its point the
 * same-weighted centroid of that surface (where lighting is evaluated). A
 * face whose voxel holds only surface parallel to it (a floor's edge) takes
 * the plain area-weighted means. Textures are integrated over each piece
 * (about one sample per four texels).
 *
 * The reachable space is the light's (emitters, point and spot lights, the
 * outside for a directional light) plus that of any camera standing where no
 * light reaches (counted: a camera in a closed box); a scene with neither
 * lights nor cameras is seen from the outside.
 *
 * The grid has one empty voxel of padding on every side; its origin (per
 * axis, a fraction of a voxel) is chosen to bring axis-aligned surfaces close
 * to the face in front of them, which keeps rooms at their true size. All
 * arithmetic runs in voxel units relative to the origin, so the model does
 * not depend on the scene's scale. */
#ifndef RADM_PATCHES_H
#define RADM_PATCHES_H

#include <stdint.h>
#include "radm/result.h"
#include "radm_scene.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Bake patch flags (not the container's RADM_PATCH_* bits). */
#define RADM_BAKE_PATCH_BLACK 1u /* albedo 0 in every channel: reflects nothing */

/* Axis codes: 0 +x, 1 -x, 2 +y, 3 -y, 4 +z, 5 -z (the outward normal). */
typedef struct radm_bake_patch {
    int32_t voxel[3]; /* the occupied voxel (i, j, k) whose face it is */
    uint8_t axis;     /* 0..5 */
    uint8_t flags;    /* RADM_BAKE_PATCH_* */
    uint8_t reserved[2];
    float albedo[3];   /* projected-area weighted, textures integrated */
    float emission[3]; /* exitance through the face (the scene's emissive unit) */
    float point[3];    /* centroid of the surface it stands for (world, metres) */
    float normal[3];   /* the face's outward unit normal */
    float area;        /* m^2: voxel_size^2 from the voxel model; the form factors replace it by the area of
                          the surface it stands for (radm_formfactor_compute's areas); the container records
                          min(area, voxel_size^2) */
    float coverage;    /* projected surface area / face area (>= 0; can exceed 1) */
    uint32_t samples;  /* its sample points found (radm_patch_set.sample_*), <= RADM_PATCH_SAMPLES;
                          0: edge-on, the face's own points stand in */
} radm_bake_patch;

/* Sample points a patch keeps of the surface it stands for. */
#define RADM_PATCH_SAMPLES 16u

static inline int radm_bake_patch_emits(const radm_bake_patch *p)
{
    return p->emission[0] > 0 || p->emission[1] > 0 || p->emission[2] > 0;
}

static inline int radm_bake_patch_reflects(const radm_bake_patch *p)
{
    return p->albedo[0] > 0 || p->albedo[1] > 0 || p->albedo[2] > 0;
}

typedef struct radm_patch_set {
    uint32_t count;
    radm_bake_patch *patches; /* sorted by (voxel linear index, axis) */
    double voxel_size;        /* metres */
    double origin[3];         /* world position of voxel (0,0,0)'s minimum corner */
    uint32_t dims[3];         /* grid size in voxels (one empty voxel of padding per side) */
    int grey;                 /* 1 when every patch's albedo has r == g == b */
    int has_emission;         /* 1 when some patch emits */
    uint64_t pieces;          /* triangle pieces voxelised (statistics) */
    uint64_t occupied;        /* occupied voxels */
    uint64_t cavity_faces;    /* faces onto unreachable empty space, left out */
    uint32_t dark_cameras;    /* cameras standing where no light reaches (a closed box) */
    uint64_t *occupancy;      /* bit per voxel (linear i + X (j + Y k)): occupied */
    uint64_t *reach;          /* bit per voxel: empty and reached by the flood fill (lights, cameras, outside) */
    /* The surface each patch stands for, sampled: RADM_PATCH_SAMPLES points
     * per patch (voxel units, relative to origin) and their unit normals
     * turned toward the face, the first `samples` of them real (the look
     * rays' hits in Halton order). What the form factors start from. */
    float *sample_p, *sample_n;
} radm_patch_set;

typedef struct radm_patch_options {
    double voxel_size;       /* metres; 0 = choose one for about target_patches */
    uint32_t target_patches; /* used when voxel_size == 0 (default 4096) */
    uint32_t max_dim;        /* refuse grids larger than this per axis (default 4096) */
    uint64_t max_voxels;     /* refuse grids with more voxels (default 2^33) */
} radm_patch_options;

/* Voxelises the scene into patches. Needs finite positions; an empty scene
 * (no triangles, or only degenerate ones) gives count 0 and RADM_OK.
 * RADM_ERROR_INVALID_ARGUMENT for a bad voxel size, RADM_ERROR_NOT_FINITE for
 * NaN/Inf coordinates (err names the triangle), RADM_ERROR_TOO_LARGE for a
 * grid over max_dim or max_voxels, RADM_ERROR_OUT_OF_MEMORY. *out is zeroed
 * on failure. When searching by target_patches the result has the count
 * closest to the target among the voxel sizes tried (deterministic). */
radm_result radm_patches_build(const radm_scene *scene, const radm_patch_options *opts, radm_patch_set *out,
                               radm_error *err);

/* The exposed-face count at voxel size h without building the patches
 * (occupancy and the flood fill only): what --plan prints. */
radm_result radm_patches_count(const radm_scene *scene, double h, const radm_patch_options *opts, uint32_t *count,
                               uint32_t dims[3], radm_error *err);

/* The same, and how many of those faces see some surface (256 rays each
 * into the voxel model): the plan's estimate of the patches that exchange
 * light, over which the transfer is computed. seeing may be NULL. */
radm_result radm_patches_estimate(const radm_scene *scene, double h, const radm_patch_options *opts, uint32_t *count,
                                  uint32_t *seeing, uint32_t dims[3], radm_error *err);

/* The same estimate for a built set (its occupancy). */
uint32_t radm_patches_seeing(const radm_patch_set *set);

/* The voxel size the search would choose for target patches, and the count
 * it gives (no materials sampled). */
radm_result radm_patches_choose(const radm_scene *scene, const radm_patch_options *opts, double *h, uint32_t *count,
                                radm_error *err);

/* A scene's voxelisations, kept between the plan's search, its estimate
 * and the bake's build so that each voxel size is voxelised (surface
 * clipped, empty space flood-filled) once: the search keeps the size it
 * chooses, the estimate the size it counts, and the build takes that one
 * and samples only its materials. The scene must outlive the walk and stay
 * unchanged; every call names it and a walk of another scene is refused
 * (RADM_ERROR_INVALID_ARGUMENT). One thread at a time. opts as
 * radm_patches_build's (target_patches is the search's target when a call
 * gives none). */
typedef struct radm_patch_walk radm_patch_walk;
radm_result radm_patch_walk_open(const radm_scene *scene, const radm_patch_options *opts, radm_patch_walk **out,
                                 radm_error *err);
void radm_patch_walk_close(radm_patch_walk *w); /* NULL-safe */
/* radm_patches_choose, radm_patches_estimate and radm_patches_build on a
 * walk: the same results, bit for bit. target 0: the walk's target; h 0 in
 * the build: the walk's voxel_size, or the search's. */
radm_result radm_patch_walk_choose(radm_patch_walk *w, const radm_scene *scene, uint32_t target, double *h,
                                   uint32_t *count, radm_error *err);
radm_result radm_patch_walk_estimate(radm_patch_walk *w, const radm_scene *scene, double h, uint32_t *count,
                                     uint32_t *seeing, uint32_t dims[3], radm_error *err);
radm_result radm_patch_walk_build(radm_patch_walk *w, const radm_scene *scene, double h, radm_patch_set *out,
                                  radm_error *err);
/* How well voxels of size h meet the scene's axis-aligned surfaces: the
 * share of their area on one phase of the voxel per axis (*share_h), and
 * the size in [lo, hi] with the largest share (*best_h, *best_share; h
 * itself when none beats it). A scene modelled on a grid (a game map, a
 * modular kit) has sizes that divide its grid, on which every wall meets a
 * voxel boundary alike; elsewhere the shares are all low. With lo <= 0 or
 * hi < lo, the share at h alone (*best_h = h). Deterministic. */
void radm_patch_walk_align(const radm_patch_walk *w, double h, double lo, double hi, double *best_h, double *best_share,
                           double *share_h);

/* Frees the patch array and the occupancy; the set is zeroed. NULL-safe. */
void radm_patches_free(radm_patch_set *set);

/* The patch for a surface point p with normal n (any length), by the rule
 * of SPEC.md 6.2 that radm_lookup_patch applies to a file: the face of the
 * voxel holding p along the axis nearest n (largest |n| component, ties to
 * the lower of x, y, z). -1 when p is outside the grid, p or n is not
 * finite, n is zero, or that face has no patch. O(log N). */
int64_t radm_patches_lookup(const radm_patch_set *set, const float p[3], const float n[3]);

/* Index of the patch (voxel i, j, k, axis), or -1. */
int64_t radm_patches_find(const radm_patch_set *set, int32_t i, int32_t j, int32_t k, int axis);

/* 1 when the segment between two world points crosses no occupied voxel (the
 * visibility every form factor uses). */
int radm_patch_visible(const radm_patch_set *set, const double a[3], const double b[3]);

#ifdef __cplusplus
}
#endif
#endif
