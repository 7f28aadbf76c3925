/* Float64 reference radiosity: one LU per distinct albedo channel. */
#include "radm/reference.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "radm/linalg.h"

radm_result radm_reference_solve(const float *F, const radm_patch_set *set, const double *D, double *B, radm_error *err)
{
    uint32_t n = set->count;
    if (!n) return RADM_OK;
    size_t nn = (size_t)n * n;
    double *A = malloc(nn * sizeof(double));
    double *rhs = malloc((size_t)n * 3 * sizeof(double));
    if (!A || !rhs) {
        free(A);
        free(rhs);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "reference", UINT64_MAX,
                              "%zu bytes for the float64 reference", nn * sizeof(double));
    }
    /* Grey albedos: one factorisation solves all three channels at once. */
    int passes = set->grey ? 1 : 3;
    radm_result r = RADM_OK;
    for (int c = 0; c < passes && !r; c++) {
        for (uint32_t i = 0; i < n; i++) {
            double rho = set->patches[i].albedo[c];
            for (uint32_t j = 0; j < n; j++)
                A[(size_t)i * n + j] = (i == j ? 1.0 : 0.0) - rho * (double)F[(size_t)i * n + j];
        }
        uint32_t nrhs = passes == 1 ? 3u : 1u;
        for (uint32_t i = 0; i < n; i++)
            for (uint32_t k = 0; k < nrhs; k++) {
                int ch = passes == 1 ? (int)k : c;
                rhs[(size_t)i * nrhs + k] = D ? D[(size_t)i * 3 + ch] : (double)set->patches[i].emission[ch];
            }
        r = radm_la_dsolve(n, A, nrhs, rhs, 0, err);
        if (r) break;
        for (uint32_t i = 0; i < n; i++)
            for (uint32_t k = 0; k < nrhs; k++) {
                int ch = passes == 1 ? (int)k : c;
                B[(size_t)i * 3 + ch] = rhs[(size_t)i * nrhs + k];
            }
    }
    free(A);
    free(rhs);
    if (r) return r;
    for (size_t k = 0; k < (size_t)n * 3; k++)
        if (!isfinite(B[k]))
            return radm_error_set(err, RADM_ERROR_NOT_FINITE, "", "reference", UINT64_MAX,
                                  "reference radiosity of patch %zu is not finite", k / 3);
    return RADM_OK;
}
