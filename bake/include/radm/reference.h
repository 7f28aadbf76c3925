/* radm/reference.h: the float64 dense exact radiosity of the patch model.
 *
 * Solves (I - diag(albedo_c) F) B_c = D_c per channel by LU with partial
 * pivoting in float64 (radm/linalg.h), with no truncation and no
 * compression: the yardstick the tests and the report measure against.
 * B here is the total radiosity (D included), so the transfer's answer to
 * compare is D + T D. */
#ifndef RADM_REFERENCE_H
#define RADM_REFERENCE_H

#include <stdint.h>
#include "radm/patches.h"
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

#ifdef __cplusplus
}
#endif
#endif
