/* radm_reference.h: the float64 dense exact radiosity of the patch model.
 *
 * Solves (I - diag(albedo_c) F) B_c = D_c per channel by LU with partial
 * pivoting in float64 (radm_linalg.h), with no truncation and no
 * compression: the yardstick the tests and the report measure against.
 * B here is the total radiosity (D included), so the transfer's answer to
 * compare is D + T D. */
#ifndef RADM_REFERENCE_H
#define RADM_REFERENCE_H

#include <stdint.h>
#include "radm_patches.h"
#include "radm/result.h"

#ifdef __cplusplus
extern "C" {
#endif

/* F: n x n float (as radm_formfactor_compute leaves it). D: n x 3 doubles,
 * or NULL for the patches' emission. B: n x 3 doubles out. O(n^3) time and
 * 8 n^2 bytes. RADM_ERROR_INCONSISTENT if I - M is singular (an albedo-1
 * closed room), RADM_ERROR_OUT_OF_MEMORY, RADM_ERROR_NOT_FINITE. */
radm_result radm_reference_solve(const float *F, const radm_patch_set *set, const double *D, double *B,
                                 radm_error *err);

/* The same model's indirect irradiance H = F B (B = D + diag(albedo) H, so
 * B = D + diag(albedo) H is the total radiosity), float64, all bounces, by
 * conjugate gradients on the symmetric form (I - S) z = P^1/2 Y U D with
 * Y = U F U^-1, U = diag(sqrt(area)) (A F symmetric: reciprocity with the
 * patches' areas), S = P^1/2 Y P^1/2, P = diag(albedo_c), then
 * H = F (D + P U^-1 P^-1/2 z). O(n^2) per step, no n x n work matrix: for figures
 * on bakes too large for the LU. D: n x 3 (the direct light fed, exitance);
 * H: n x 3 out; *residual: the final relative residual (largest channel).
 * RADM_ERROR_INCONSISTENT when I - S is not positive definite. */
radm_result radm_reference_indirect(const float *F, const radm_patch_set *set, const double *D, double *H,
                                    uint32_t threads, double *residual, radm_error *err);

#ifdef __cplusplus
}
#endif
#endif
