/* Float64 reference radiosity: one LU per distinct albedo channel. */
#include "radm_reference.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "radm_linalg.h"
#include "radm_parallel.h"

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

/* ---- the iterative solve -------------------------------------------------- */

/* y = F x over all three channels (float64), 64 rows a task. */
typedef struct mv_job {
    const float *F;
    uint32_t n;
    const double *x;
    double *y;
} mv_job;

static void mv_task(void *arg, uint32_t t)
{
    const mv_job *j = arg;
    const uint32_t n = j->n;
    for (uint32_t i = t * 64u; i < n && i < t * 64u + 64u; i++) {
        const float *row = j->F + (size_t)i * n;
        double a0 = 0, a1 = 0, a2 = 0;
        for (uint32_t k = 0; k < n; k++) {
            const double f = row[k];
            if (f == 0.0) continue;
            a0 += f * j->x[3 * (size_t)k];
            a1 += f * j->x[3 * (size_t)k + 1];
            a2 += f * j->x[3 * (size_t)k + 2];
        }
        j->y[3 * (size_t)i] = a0;
        j->y[3 * (size_t)i + 1] = a1;
        j->y[3 * (size_t)i + 2] = a2;
    }
}

static void matvec(const float *F, uint32_t n, const double *x, double *y, uint32_t threads)
{
    mv_job j = {F, n, x, y};
    radm_parallel_for(mv_task, &j, (n + 63u) / 64u, threads);
}

/* y = U F U^-1 x with U = diag(sqrt(area)): the symmetric operator when A F
 * is symmetric (radm_formfactor.h). tmp: n x 3 scratch. */
static void sym_matvec(const float *F, uint32_t n, const double *u, const double *x, double *y, double *tmp,
                       uint32_t threads)
{
    for (size_t k = 0; k < (size_t)n * 3; k++) tmp[k] = x[k] / u[k / 3];
    matvec(F, n, tmp, y, threads);
    for (size_t k = 0; k < (size_t)n * 3; k++) y[k] *= u[k / 3];
}

radm_result radm_reference_indirect(const float *F, const radm_patch_set *set, const double *D, double *H,
                                    uint32_t threads, double *residual, radm_error *err)
{
    const uint32_t n = set->count;
    if (residual) *residual = 0;
    if (!n) return RADM_OK;
    const size_t n3 = (size_t)n * 3;
    double *s = malloc(n3 * sizeof(double)), *z = calloc(n3, sizeof(double)), *r = malloc(n3 * sizeof(double));
    double *p = malloc(n3 * sizeof(double)), *q = malloc(n3 * sizeof(double)), *t = malloc(n3 * sizeof(double));
    double *u = malloc(n * sizeof(double)), *w = malloc(n3 * sizeof(double));
    if (!s || !z || !r || !p || !q || !t || !u || !w) {
        free(s), free(z), free(r), free(p), free(q), free(t), free(u), free(w);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "reference", UINT64_MAX,
                              "out of memory for the iterative reference of %u patches", n);
    }
    const double face = set->voxel_size * set->voxel_size;
    for (uint32_t i = 0; i < n; i++) {
        const double a = face > 0 ? (double)set->patches[i].area / face : 1.0;
        u[i] = sqrt(a > 0 ? a : 1.0);
    }
    for (size_t k = 0; k < n3; k++) {
        s[k] = sqrt(fmax(0.0, (double)set->patches[k / 3].albedo[k % 3]));
        if (!isfinite(D[k])) {
            free(s), free(z), free(r), free(p), free(q), free(t), free(u), free(w);
            return radm_error_set(err, RADM_ERROR_NOT_FINITE, "", "reference", UINT64_MAX,
                                  "the direct light of patch %zu is not finite", k / 3);
        }
    }
    /* With Y = U F U^-1 (U = diag(sqrt(area)), symmetric): (I - S) z = s Y U D,
     * S = diag(s) Y diag(s), per channel, z = P^1/2 U H: CG from z = 0. */
    for (size_t k = 0; k < n3; k++) w[k] = u[k / 3] * D[k];
    sym_matvec(F, n, u, w, t, q, threads);
    double rr[3] = {0, 0, 0}, bb[3] = {0, 0, 0};
    for (size_t k = 0; k < n3; k++) {
        r[k] = p[k] = s[k] * t[k];
        rr[k % 3] += r[k] * r[k];
    }
    memcpy(bb, rr, sizeof bb);
    radm_result rc = RADM_OK;
    for (int it = 0; it < 2000; it++) {
        double worst = 0;
        for (int c = 0; c < 3; c++)
            if (bb[c] > 0) worst = fmax(worst, sqrt(rr[c] / bb[c]));
        if (residual) *residual = worst;
        if (worst < 1e-12) break;
        for (size_t k = 0; k < n3; k++) t[k] = s[k] * p[k];
        sym_matvec(F, n, u, t, q, w, threads);
        double pq[3] = {0, 0, 0};
        for (size_t k = 0; k < n3; k++) {
            q[k] = p[k] - s[k] * q[k];
            pq[k % 3] += p[k] * q[k];
        }
        double alpha[3], rn[3] = {0, 0, 0};
        for (int c = 0; c < 3; c++) {
            if (!(pq[c] > 0) && rr[c] > 0) {
                rc = radm_error_set(err, RADM_ERROR_INCONSISTENT, "", "reference", UINT64_MAX,
                                    "I - albedo F is not positive definite in channel %d (the series diverges)", c);
                break;
            }
            alpha[c] = rr[c] > 0 ? rr[c] / pq[c] : 0.0;
        }
        if (rc != RADM_OK) break;
        for (size_t k = 0; k < n3; k++) {
            z[k] += alpha[k % 3] * p[k];
            r[k] -= alpha[k % 3] * q[k];
            rn[k % 3] += r[k] * r[k];
        }
        for (size_t k = 0; k < n3; k++) p[k] = r[k] + (rr[k % 3] > 0 ? rn[k % 3] / rr[k % 3] : 0.0) * p[k];
        memcpy(rr, rn, sizeof rr);
    }
    if (rc == RADM_OK) {
        /* H = F (D + P H), P H = diag(s) U^-1 z: the irradiance, albedo-0 patches included */
        for (size_t k = 0; k < n3; k++) t[k] = D[k] + s[k] * z[k] / u[k / 3];
        matvec(F, n, t, H, threads);
        for (size_t k = 0; k < n3; k++)
            if (!isfinite(H[k])) {
                rc = radm_error_set(err, RADM_ERROR_NOT_FINITE, "", "reference", UINT64_MAX,
                                    "the reference irradiance of patch %zu is not finite", k / 3);
                break;
            }
    }
    free(s), free(z), free(r), free(p), free(q), free(t), free(u), free(w);
    return rc;
}
