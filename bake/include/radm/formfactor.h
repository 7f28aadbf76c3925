/* radm/formfactor.h: the form-factor matrix F of a patch set.
 *
 * F[i*N + j] is the usual radiosity F_ij: the fraction of the energy leaving
 * patch i that arrives at patch j, so that B_i = E_i + rho_i sum_j F_ij B_j
 * (row i = receiver i gathering from senders j).
 *
 * Rule: for receiver i, Gauss-Legendre points on its rectangle; at each, the
 * exact differential-area-to-polygon form factor of sender j's rectangle
 * (Lambert's contour integral), with the sender first clipped to the
 * receiver point's hemisphere; the quadrature order grows as the pair gets
 * closer (distance / size), so touching and near pairs stay accurate where
 * the point-to-point 1/r^2 form blows up. Visibility: rays against the
 * ORIGINAL triangles (Embree 3) between the patches' surface points (one ray
 * for far pairs, up to 16 for near ones), offset a thousandth of a voxel off
 * the surface on the patch's side, so a wall thinner than a voxel blocks.
 *
 * Rows are computed independently (radm_formfactor_rows), so a block of rows
 * can run anywhere; radm_formfactor_finish then enforces reciprocity
 * (A_i F_ij = A_j F_ji by averaging the two directions: with equal areas F is
 * exactly symmetric) and rows summing to at most 1 (entry-wise division by
 * max(1, s_i, s_j), which keeps reciprocity). Everything runs in voxel units,
 * so F does not depend on the scene's scale; results are bit-identical for
 * any thread count. */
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
    int quality;          /* 0 = default (1); 2 = more receiver points and rays (tests) */
    int no_visibility;    /* 1: skip the rays (unoccluded analytic F; for tests) */
} radm_ff_options;

/* Row-sum spread, computed by radm_formfactor_finish. */
typedef struct radm_ff_stats {
    double rowsum_min, rowsum_mean, rowsum_max; /* before the clamp to 1 */
    uint32_t rows_clamped;                      /* rows that were over 1 */
    double max_asymmetry;                       /* max |A_i F_ij - A_j F_ji| / max before averaging */
    uint64_t rays;                              /* visibility rays traced */
} radm_ff_stats;

typedef struct radm_ff_context radm_ff_context;

/* Builds the Embree scene of the original triangles once (voxel units) and
 * the patch geometry. scene and set must outlive the context. */
radm_result radm_ff_context_create(const radm_scene *scene, const radm_patch_set *set,
                                   const radm_ff_options *opts, radm_ff_context **out,
                                   radm_error *err);
void radm_ff_context_destroy(radm_ff_context *ctx);

/* Fills rows [r0, r1) of the raw (unsymmetrised) F into rows, a
 * (r1 - r0) x N row-major float array. Thread-safe on one context (each
 * call only reads the context). Returns the number of rays traced. */
uint64_t radm_formfactor_rows(const radm_ff_context *ctx, uint32_t r0, uint32_t r1, float *rows);

/* Progress callback: fraction 0..1 of the rows done; called on the calling
 * thread only. */
typedef void (*radm_ff_progress_fn)(void *user, double fraction);

/* All rows with `threads` threads (0 = all cores), in blocks of rows pulled
 * from a shared counter; then radm_formfactor_finish. F: N*N floats. */
radm_result radm_formfactor_compute(const radm_ff_context *ctx, int threads, float *F,
                                    radm_ff_stats *stats, radm_ff_progress_fn progress,
                                    void *user, radm_error *err);

/* Reciprocity and the row-sum clamp on a full raw F (see above). areas are
 * the patch rectangle areas (any common unit). Fills the row-sum stats. */
void radm_formfactor_finish(float *F, uint32_t n, const float *areas, radm_ff_stats *stats);

/* The exact unoccluded form factor from a differential area at point x
 * (unit normal nx) to a planar polygon (vertices counterclockwise seen from
 * its front), clipped to x's hemisphere. 0 when x is behind the polygon.
 * Exposed for the tests (analytic checks). */
double radm_ff_point_polygon(const double x[3], const double nx[3], const double (*poly)[3], int n);

/* Number of cores online (at least 1). */
int radm_cpu_count(void);

#ifdef __cplusplus
}
#endif
#endif
