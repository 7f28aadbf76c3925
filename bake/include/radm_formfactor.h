/* radm_formfactor.h: the form-factor matrix F of the patch model.
 *
 * F[i*N + j] is the usual radiosity F_ij: the fraction of the energy leaving
 * patch i that arrives at patch j, so that B_i = E_i + rho_i sum_j F_ij B_j
 * (row i = receiver i gathering from senders j).
 *
 * A patch stands for the real surface seen through its voxel face
 * (radm_patches.h: its sample points are hits of straight rays from the
 * face up to three voxels deep, then of the look's rays, that belong to it
 * by rule 1 below, with their normals turned toward the face). Its row is measured by rays against the
 * real triangles: `rays` per patch (radm_ff_options, default
 * RADM_FF_DEFAULT_RAYS) from its sample points in turn, cosine-distributed
 * about each point's normal (stratified: the Halton pair (5, 7) under a
 * per-patch random shift), to the first hit (cut-outs pass, as in the path
 * tracer). A hit belongs to the patch whose surface it lands on:
 *   1. among the faces of the orientation nearest its normal in the voxels
 *      around it (one to either side, up to two along the axis) that have
 *      samples, with the hit behind their plane, the nearest (distance to
 *      the face's square) whose empty voxel in front the hit sees past the
 *      real triangles (the rule a patch's own samples pass, so a patch
 *      receives light where its surface is; the lid 2 mm over a floor does
 *      not belong to the bottom face of their voxel layer);
 *   2. else (a surface buried between occupied voxels) the face the ray
 *      entered the occupied voxels through last;
 *   3. else (a surface next to the ray's origin that no patch stands for)
 *      the surface's reflection carries it on: a new cosine ray from the
 *      hit, its weight times the hit's albedo (the mean of the channels),
 *      at most eight times; what is left then stays with the patch itself
 *      (a ray absorbed by albedo 0 on the way is counted lost).
 *      Giving a hit to any exposed face near it leaked sunlit walls' light
 *      into the corridors behind them (1.5x the path tracer's indirect light
 *      inside the Godot demo's zdm2); taking the faces along the axis before
 *      those beside gave a wall in a balcony's shade to the slab's sunlit
 *      edge (docs/BENCHMARKS.md, "Real scenes").
 * A ray that meets nothing is the sky. So a row sums to the share of the
 * patch's hemisphere that meets the scene (its coverage: 1 in a closed room),
 * a surface does not see itself through the voxel staircase it is drawn as,
 * nothing finer than a voxel blocks light that the real scene lets through,
 * and F_ii may be > 0 (a surface that sees itself: the inside of a groove).
 *
 * Reciprocity A_i F_ij = A_j F_ji, with A_i the area of the surface patch i
 * stands for, measured by the rays themselves (A_i c_i = sum_j A_j a_ji,
 * c_i its coverage, weighed against a straight-ray estimate where the
 * patch's rays mostly meet the sky: radm_formfactor_area_step; the strip of
 * a block's top in an edge voxel is a quarter of a face, a slope more than
 * one; radm_formfactor_compute's areas): each pair's exchange
 * is the mean of its two directions' estimates, X_ij = (A_i a_ij + A_j
 * a_ji) / 2, and F_ij = X_ij / A_i (the two directions' disagreement is the
 * stats' max_asymmetry). Counting every patch as a whole face instead gave
 * the edge strips of the Cornell box's blocks, lit from above, the ceiling's
 * weight: its indirect light 1.2 times the path tracer's. A symmetric
 * scaling F_ij <- d_i F_ij d_j (matrix balancing; A F stays symmetric) then
 * brings each row back to its own coverage (within its binomial band), which
 * keeps energy exact without breaking reciprocity. radm_formfactor_finish finally scales back any row
 * still over 1 (energy from nothing), entry-wise by max(1, s_i, s_j), which
 * keeps A F symmetric, and counts it (callers warn beyond
 * RADM_FF_ROWSUM_TOLERANCE). Everything runs in voxel units, so F does not
 * depend on the scene's scale; results are bit-identical for any thread
 * count (each row is one patch's fixed ray pattern). */
#ifndef RADM_FORMFACTOR_H
#define RADM_FORMFACTOR_H

#include <stdint.h>
#include "radm_patches.h"
#include "radm/result.h"
#include "radm_scene.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct radm_ff_options {
    int quality;   /* 0 = default (1); 2: four times the rays */
    uint32_t rays; /* per patch; 0 = RADM_FF_DEFAULT_RAYS (x 4 at quality 2) */
} radm_ff_options;

/* Rays per patch by default: 1.1% binomial noise on a row of coverage 1/2,
 * far under the 8-bit code's step (docs/BENCHMARKS.md, "Form factors"). */
#define RADM_FF_DEFAULT_RAYS 2048u

/* Rows may exceed 1 by this much before radm_formfactor_finish scales them:
 * the rays' sampling tolerance. */
#define RADM_FF_ROWSUM_TOLERANCE 0.01

/* Row-sum spread, computed by radm_formfactor_finish. */
typedef struct radm_ff_stats {
    /* F as the bake uses it (after balancing, before the final clamp to 1) */
    double rowsum_min, rowsum_mean, rowsum_max;
    uint32_t rows_clamped;        /* rows that were over 1 (scaled back to 1) */
    uint32_t rows_over_tolerance; /* rows that were over 1 + RADM_FF_ROWSUM_TOLERANCE */
    /* the rays' own rows (after reciprocity, before balancing): their accuracy */
    double raw_rowsum_min, raw_rowsum_mean, raw_rowsum_max;
    uint32_t raw_rows_over, raw_rows_over_tolerance;
    double coverage_mean; /* mean hemisphere coverage (1 in a closed room) */
    double balance_max;   /* largest |d_i - 1| of the balancing */
    double max_asymmetry; /* max |F_ij - F_ji| / max of the two directions' estimates (pairs of
                             more than 8 rays) */
    uint64_t rays;        /* rays cast */
    uint64_t rays_lost;   /* rays absorbed: they met a surface that carries no light on */
} radm_ff_stats;

typedef struct radm_ff_context radm_ff_context;

/* The patches, their occupancy and an Embree scene of the triangles in
 * voxel units. scene and set must outlive the context. */
radm_result radm_ff_context_create(const radm_scene *scene, const radm_patch_set *set, const radm_ff_options *opts,
                                   radm_ff_context **out, radm_error *err);
void radm_ff_context_destroy(radm_ff_context *ctx);
uint32_t radm_ff_rays(const radm_ff_context *ctx); /* rays per patch */

/* Where each of patch i's rays lands (radm_ff_rays of them): the patch it
 * belongs to (possibly i itself) with the share of its light that gets
 * there (weight: 1, less when it was carried by reflection through surface
 * no patch stands for), RADM_FF_SKY when it meets nothing, RADM_FF_LOST
 * when it is absorbed on the way (weight 0). Thread-safe on one context; the
 * building block of a caller that holds F in its own layout (the
 * distributed bake's block-cyclic tiles). */
#define RADM_FF_SKY  UINT32_MAX
#define RADM_FF_LOST (UINT32_MAX - 1u)
void radm_formfactor_trace(const radm_ff_context *ctx, uint32_t i, uint32_t *target, float *weight);

/* Which of the rules above gave a hit its patch. */
#define RADM_FF_RULE_MEMBER  1 /* 1: the surface of the patch it lands on */
#define RADM_FF_RULE_ENTRY   2 /* 2: buried surface, the face the ray entered through */
#define RADM_FF_RULE_CARRIED 3 /* 3: surface no patch stands for, its reflection carried on */

typedef struct radm_ff_hit {
    uint32_t target; /* the patch the hit is given to; RADM_FF_LOST: carried on; RADM_FF_SKY: no hit */
    int rule;        /* RADM_FF_RULE_*; 0: no hit */
    double y[3];     /* the hit, voxel units (radm_patch_set's origin and voxel_size give metres) */
    double n[3];     /* its unit normal, facing the ray */
    uint32_t tri;    /* the triangle, and the hit's barycentrics on it */
    float b1, b2;
} radm_ff_hit;

/* Ray k of patch i's row (the rays of radm_formfactor_trace, the same
 * directions), up to its first hit: 1 with the hit, 0 when it meets
 * nothing or patch i has no row (hit->target RADM_FF_SKY). For a
 * diagnostic that weighs each rule's hits against the real light there
 * (radm compare --per-patch's `landing`); the trace's target for the ray is
 * hit->target unless the rule is RADM_FF_RULE_CARRIED. */
int radm_formfactor_first_hit(const radm_ff_context *ctx, uint32_t i, uint32_t k, radm_ff_hit *hit);

/* The patch a surface point y with unit normal n (voxel units) belongs to,
 * by the rule rays land by (radm_patches_member); -1 when none: a surface
 * no exposed face stands for (inside a solid, behind another surface). */
int64_t radm_formfactor_member(const radm_ff_context *ctx, const double y[3], const double n[3]);

/* 1 when a surface point y with unit normal n (voxel units) can be seen
 * from the empty space: it belongs to a patch (radm_formfactor_member), or
 * the segment from it (lifted along n) to the centre of an empty voxel the
 * flood fill reached, its own or one of its six neighbours, meets no triangle (a thin surface
 * inside an occupied voxel, as a banner or a leaf). 0: inside a solid. */
int radm_formfactor_exposed(const radm_ff_context *ctx, const double y[3], const double n[3]);

/* The same rays from any surface point p with unit normal n (voxel units,
 * the point on its surface), numbered by seed: what a fine receiver
 * (radm_receivers.h) gathers from the patches. A ray still among surfaces no
 * patch stands for after the carries is RADM_FF_LOST. */
void radm_formfactor_gather(const radm_ff_context *ctx, const double p[3], const double n[3], uint64_t seed,
                            uint32_t rays, uint32_t *target, float *weight);

/* Fills rows [r0, r1) of the raw F (each patch's own estimate: hits / rays,
 * before reciprocity and balancing) into rows, a (r1 - r0) x N row-major
 * float array. Returns the rays cast (0 when out of memory). */
uint64_t radm_formfactor_rows(const radm_ff_context *ctx, uint32_t r0, uint32_t r1, float *rows);

/* The target a row of sum `rowsum` is balanced to, for a patch whose rays'
 * coverage is `coverage` (of `rays` rays): the sum itself within the
 * coverage's binomial band (2 sigma), at most 1. */
double radm_formfactor_row_target(double rowsum, double coverage, uint32_t rays);

/* Progress callback: fraction 0..1 of the rows done; called on the calling
 * thread only. A nonzero return stops the computation (RADM_ERROR_CANCELLED). */
typedef int (*radm_ff_progress_fn)(void *user, double fraction);

/* The geometric estimate of the area of the surface patch i stands for, in
 * faces (within [1/64, 16]): 64 straight rays from its face into its voxel,
 * each first hit on its own surface counting 1 / |n . axis| (at most 8); 1
 * for a patch with no samples. Where the reciprocity steps of the areas
 * start (radm_formfactor_compute, the distributed bake's tiles). */
double radm_formfactor_area_prior(const radm_ff_context *ctx, uint32_t i);
/* One step of the areas for one patch: (incoming + w prior) / (coverage +
 * w), w = 128 / rays (the prior counts as 128 of its rays), within [1/64,
 * 16]; incoming = sum_j A_j a_ji over the raw rows. */
double radm_formfactor_area_step(double incoming, double coverage, double prior, uint32_t rays);

/* All of F with `threads` threads (0 = one per online processor): each row
 * once (blocks of rows pulled from a shared counter), then reciprocity, the
 * balancing and radm_formfactor_finish. F: N*N floats. areas (N doubles, or
 * NULL): the area of the surface each patch stands for, in faces, which
 * reciprocity weighs F by (A F is symmetric): the transfer needs them as the
 * patches' areas (radm_bake_patch.area = areas[i] voxel_size^2). */
radm_result radm_formfactor_compute(const radm_ff_context *ctx, uint32_t threads, float *F, double *areas,
                                    radm_ff_stats *stats, radm_ff_progress_fn progress, void *user, radm_error *err);

/* The row-sum stats, and the clamp of rows over 1 (see above), on a full
 * reciprocal F. Returns 0 (nothing scaled) when out of memory. */
int radm_formfactor_finish(float *F, uint32_t n, radm_ff_stats *stats);

/* The exact unoccluded form factor from a differential area at point x
 * (unit normal nx) to a planar polygon (vertices counterclockwise seen from
 * its front), clipped to x's hemisphere. 0 when x is behind the polygon.
 * Exposed for the tests (analytic checks). */
double radm_ff_point_polygon(const double x[3], const double nx[3], const double (*poly)[3], int n);


#ifdef __cplusplus
}
#endif
#endif
