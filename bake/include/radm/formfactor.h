/* radm/formfactor.h: the form-factor matrix F of the voxel model.
 *
 * F[i*N + j] is the usual radiosity F_ij: the fraction of the energy leaving
 * patch i that arrives at patch j, so that B_i = E_i + rho_i sum_j F_ij B_j
 * (row i = receiver i gathering from senders j).
 *
 * Every patch is a voxel face of the same area, so reciprocity
 * A_i F_ij = A_j F_ji makes F symmetric: each pair is computed once, as the
 * mean of its two directions. Rule per direction: Gauss-Legendre points on
 * the receiving face; at each, the exact differential-area-to-polygon form
 * factor of the sending face (Lambert's contour integral) after clipping it
 * to the point's hemisphere; the order grows as the pair gets closer
 * (distance / size), so touching and near pairs stay accurate where the
 * point-to-point 1/r^2 form blows up. Visibility: the march through the
 * occupied voxels (radm_patch_visible) between points a thousandth of a
 * voxel in front of the faces: one segment between the centres for far
 * pairs, the 4 x 4 segments between the quadrant centres for near ones
 * (distance under 4 voxels), whose open fraction scales F.
 *
 * Rows then get what the voxel model says they must sum to: the coverage c_i,
 * the cosine-weighted fraction of patch i's hemisphere that meets an
 * occupied voxel (1024 low-discrepancy rays; 1 in a closed room, less where
 * the sky or an open side shows). A symmetric scaling F_ij <- d_i F_ij d_j
 * (matrix balancing) brings each row sum to c_i: the quadrature's own rows
 * are within a few percent of it where faces half hide each other (stats
 * raw_*), and this keeps energy exact without breaking reciprocity.
 * radm_formfactor_finish finally scales back any row still over 1 (energy
 * from nothing), entry-wise by max(1, s_i, s_j), which keeps F symmetric,
 * and counts it (callers warn beyond RADM_FF_ROWSUM_TOLERANCE). Everything runs in voxel units, so F does not depend on the
 * scene's scale; results are bit-identical for any thread count. */
#ifndef RADM_FORMFACTOR_H
#define RADM_FORMFACTOR_H

#include <stdint.h>
#include "radm/patches.h"
#include "radm/result.h"
#include "radm/scene.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct radm_ff_options {
    int quality;       /* 0 = default (1); 2 = higher quadrature orders (tests) */
    int no_visibility; /* 1: no occlusion (unoccluded analytic F; for tests) */
} radm_ff_options;

/* Rows may exceed 1 by this much before radm_formfactor_finish scales them:
 * the stated quadrature and visibility-sampling tolerance. */
#define RADM_FF_ROWSUM_TOLERANCE 0.01

/* Row-sum spread, computed by radm_formfactor_finish. */
typedef struct radm_ff_stats {
    /* F as the bake uses it (after balancing, before the final clamp to 1) */
    double rowsum_min, rowsum_mean, rowsum_max;
    uint32_t rows_clamped;        /* rows that were over 1 (scaled back to 1) */
    uint32_t rows_over_tolerance; /* rows that were over 1 + RADM_FF_ROWSUM_TOLERANCE */
    /* the quadrature's own rows, before balancing: its accuracy */
    double raw_rowsum_min, raw_rowsum_mean, raw_rowsum_max;
    uint32_t raw_rows_over, raw_rows_over_tolerance;
    double coverage_mean; /* mean hemisphere coverage (1 in a closed room) */
    double balance_max;   /* largest |d_i - 1| of the balancing */
    double max_asymmetry; /* max |F_ij - F_ji| / max of the two quadratures */
    uint64_t rays;        /* segments and rays marched */
} radm_ff_stats;

typedef struct radm_ff_context radm_ff_context;

/* The patch geometry (voxel units) and the occupancy to march through.
 * scene is not used beyond validation (kept for the API); set must outlive
 * the context. */
radm_result radm_ff_context_create(const radm_scene *scene, const radm_patch_set *set, const radm_ff_options *opts,
                                   radm_ff_context **out, radm_error *err);
void radm_ff_context_destroy(radm_ff_context *ctx);

/* Fills rows [r0, r1) of F (before radm_formfactor_finish) into rows, a
 * (r1 - r0) x N row-major float array: the same values radm_formfactor_compute
 * gives those rows before finishing. Thread-safe on one context. Returns the
 * number of segments marched. */
uint64_t radm_formfactor_rows(const radm_ff_context *ctx, uint32_t r0, uint32_t r1, float *rows);

/* The building blocks of radm_formfactor_compute, for a caller that holds
 * F in its own layout (the distributed bake's block-cyclic tiles):
 * the pair's value before balancing (F_ij = F_ji, 0 for i == j; adds the
 * segments marched to *rays, raises *asym to the two directions'
 * disagreement when asym is not NULL), patch i's coverage (the row's target before
 * the sampling band), and the target a row of sum `rowsum` is balanced to. */
double radm_formfactor_pair(const radm_ff_context *ctx, uint32_t i, uint32_t j, uint64_t *rays, double *asym);
double radm_formfactor_coverage(const radm_ff_context *ctx, uint32_t i);
double radm_formfactor_row_target(double rowsum, double coverage);

/* Progress callback: fraction 0..1 of the pairs done; called on the calling
 * thread only. A nonzero return stops the computation (RADM_ERROR_CANCELLED). */
typedef int (*radm_ff_progress_fn)(void *user, double fraction);

/* All of F with `threads` threads (0 = one per online processor): each pair once (the upper
 * triangle, in blocks of rows pulled from a shared counter), mirrored; then
 * radm_formfactor_finish. F: N*N floats. */
radm_result radm_formfactor_compute(const radm_ff_context *ctx, uint32_t threads, float *F, radm_ff_stats *stats,
                                    radm_ff_progress_fn progress, void *user, radm_error *err);

/* The row-sum stats, and the clamp of rows over 1 (see above), on a full
 * symmetric F. */
void radm_formfactor_finish(float *F, uint32_t n, radm_ff_stats *stats);

/* The exact unoccluded form factor from a differential area at point x
 * (unit normal nx) to a planar polygon (vertices counterclockwise seen from
 * its front), clipped to x's hemisphere. 0 when x is behind the polygon.
 * Exposed for the tests (analytic checks). */
double radm_ff_point_polygon(const double x[3], const double nx[3], const double (*poly)[3], int n);


#ifdef __cplusplus
}
#endif
#endif
