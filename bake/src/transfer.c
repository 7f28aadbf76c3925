/* The transfer T = sum M^k (Horner) or (I - M)^-1 M (LU), the spectral
 * radius by power iteration, and the measured truncation. */
#include "radm/transfer.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static int pick_channels(const radm_patch_set *set, const radm_transfer_options *o)
{
    return (set->grey && !o->force_rgb) ? 1 : 3;
}

uint64_t radm_transfer_bytes(uint32_t n, int channels, const radm_transfer_options *opts)
{
    radm_transfer_options o = {0};
    if (opts) o = *opts;
    uint64_t nn = (uint64_t)n * n;
    uint64_t elt = o.precision == RADM_PRECISION_FLOAT64 ? 8 : 4;
    /* T for every channel (float) + two n x n work matrices of the working
     * precision (M and the Horner temporary, or I - M and the solution) + a
     * double output when working in float64 (before rounding to T). */
    uint64_t bytes = nn * 4u * (uint64_t)channels + 3u * nn * elt; /* + K for the symmetric series */
    if (o.precision == RADM_PRECISION_FLOAT64) bytes += nn * 8u;
    bytes += nn * elt; /* getrs right-hand side transpose scratch */
    return bytes;
}

/* Patch area in voxel faces (1 for interior patches): scale-free numbers. */
static double vox_area(const radm_patch_set *set, uint32_t i)
{
    return (double)set->patches[i].area / (set->voxel_size * set->voxel_size);
}

static void add_identity_f(float *A, uint32_t n, float s)
{
    for (uint32_t i = 0; i < n; i++) A[(size_t)i * n + i] += s;
}

static radm_result channel_f32(const float *F, const float *K, const radm_patch_set *set, int c,
                               int bounces, float *T, float *W1, float *W2, int threads,
                               radm_error *err)
{
    uint32_t n = set->count;
    size_t nn = (size_t)n * n;
    for (uint32_t i = 0; i < n; i++) {
        float rho = set->patches[i].albedo[c];
        for (uint32_t j = 0; j < n; j++) W1[(size_t)i * n + j] = rho * F[(size_t)i * n + j];
    }
    if (bounces == RADM_BOUNCES_INF) {
        /* (I - M) X = M */
        memcpy(T, W1, nn * sizeof(float));
        for (size_t k = 0; k < nn; k++) W1[k] = -W1[k];
        add_identity_f(W1, n, 1.0f);
        return radm_la_ssolve(n, W1, n, T, threads, err);
    }
    if (K && bounces >= 2) {
        /* Symmetric Horner: with K = A F symmetric (reciprocity) and
         * W = diag(albedo / area), M = W K and M + ... + M^n = W H_n where
         * H_1 = K, H_{k+1} = K + H_k M is symmetric: each step is a half GEMM. */
        for (uint32_t i = 0; i < n; i++) {
            double w = (double)set->patches[i].albedo[c] / vox_area(set, i);
            for (uint32_t j = 0; j < n; j++) W1[(size_t)i * n + j] = (float)(w * K[(size_t)i * n + j]);
        }
        float *H = T, *Hn = W2;
        memcpy(H, K, nn * sizeof(float));
        for (int k = 2; k <= bounces; k++) {
            radm_la_sgemm_sym(n, H, W1, K, Hn, threads);
            float *sw = H;
            H = Hn;
            Hn = sw;
        }
        if (H != T) memcpy(T, H, nn * sizeof(float));
        for (uint32_t i = 0; i < n; i++) {
            float w = (float)((double)set->patches[i].albedo[c] / vox_area(set, i));
            for (uint32_t j = 0; j < n; j++) T[(size_t)i * n + j] *= w;
        }
        return RADM_OK;
    }
    memcpy(T, W1, nn * sizeof(float));
    for (int k = 2; k <= bounces; k++) {
        memcpy(W2, T, nn * sizeof(float));
        add_identity_f(W2, n, 1.0f);
        radm_la_sgemm(n, 1.0f, W1, W2, 0.0f, T, threads);
    }
    return RADM_OK;
}

static radm_result channel_f64(const float *F, const radm_patch_set *set, int c, int bounces,
                               float *T, double *W1, double *W2, double *W3, int threads,
                               radm_error *err)
{
    uint32_t n = set->count;
    size_t nn = (size_t)n * n;
    for (uint32_t i = 0; i < n; i++) {
        double rho = set->patches[i].albedo[c];
        for (uint32_t j = 0; j < n; j++) W1[(size_t)i * n + j] = rho * F[(size_t)i * n + j];
    }
    if (bounces == RADM_BOUNCES_INF) {
        memcpy(W3, W1, nn * sizeof(double));
        for (size_t k = 0; k < nn; k++) W1[k] = -W1[k];
        for (uint32_t i = 0; i < n; i++) W1[(size_t)i * n + i] += 1.0;
        radm_result r = radm_la_dsolve(n, W1, n, W3, threads, err);
        if (r) return r;
    } else {
        memcpy(W3, W1, nn * sizeof(double));
        for (int k = 2; k <= bounces; k++) {
            memcpy(W2, W3, nn * sizeof(double));
            for (uint32_t i = 0; i < n; i++) W2[(size_t)i * n + i] += 1.0;
            radm_la_dgemm(n, 1.0, W1, W2, 0.0, W3, threads);
        }
    }
    for (size_t k = 0; k < nn; k++) T[k] = (float)W3[k];
    return RADM_OK;
}

radm_result radm_transfer_analyse(const float *F, const radm_patch_set *set, int channels,
                                  int bounces, int threads, double radius[3],
                                  double *spectral_radius, double *truncation, int *estimated,
                                  int *uniform_d, radm_error *err)
{
    uint32_t n = set->count;
    int nc = channels;
    int cols = 2 * nc; /* power-iteration vectors, then series vectors */
    *spectral_radius = 0;
    *truncation = 0;
    *estimated = 0;
    *uniform_d = !set->has_emission;
    for (int c = 0; c < 3; c++) radius[c] = 0;
    if (!n) return RADM_OK;
    float *X = malloc(sizeof(float) * n * cols), *Y = malloc(sizeof(float) * n * cols);
    if (!X || !Y) {
        free(X);
        free(Y);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "transfer", UINT64_MAX,
                              "analysis vectors for %u patches", n);
    }
    double lam[3] = {0, 0, 0}, scale[3], total[3] = {0, 0, 0}, tail[3] = {0, 0, 0}, last[3] = {0, 0, 0};
    int pdone[3] = {0, 0, 0}, sdone[3] = {0, 0, 0};
    for (int c = 0; c < nc; c++) {
        double sum = 0;
        for (uint32_t i = 0; i < n; i++) {
            const radm_bake_patch *P = &set->patches[i];
            double d = 1.0;
            if (set->has_emission)
                d = nc == 1 ? (double)P->emission[0] + P->emission[1] + P->emission[2] : P->emission[c];
            sum += d;
            X[(size_t)i * cols + c] = 1.0f / (float)n;
            X[(size_t)i * cols + nc + c] = (float)d;
        }
        scale[c] = 1.0;
        if (!(sum > 0)) sdone[c] = 1;
        if (bounces == RADM_BOUNCES_INF) sdone[c] = 1;
    }
    const int max_iter = 2000;
    int it;
    for (it = 1; it <= max_iter; it++) {
        int all = 1;
        for (int c = 0; c < nc; c++) all = all && pdone[c] && sdone[c];
        if (all) break;
        radm_la_sgemm_nk(n, (uint32_t)cols, F, X, Y, threads);
        for (int c = 0; c < nc; c++) {
            double np = 0, ns = 0;
            for (uint32_t i = 0; i < n; i++) {
                double rho = nc == 1 ? set->patches[i].albedo[0] : set->patches[i].albedo[c];
                float *y = Y + (size_t)i * cols;
                y[c] = (float)(rho * y[c]);
                y[nc + c] = (float)(rho * y[nc + c]);
                np += y[c];
                ns += y[nc + c];
            }
            if (!pdone[c]) {
                /* X's power column has unit 1-norm, so ||M x||_1 estimates rho. */
                double prev = lam[c];
                lam[c] = np;
                if (it > 5 && fabs(lam[c] - prev) <= 1e-6 * lam[c]) pdone[c] = 1;
                if (!(np > 0)) pdone[c] = 1, lam[c] = 0;
                for (uint32_t i = 0; i < n && np > 0; i++) Y[(size_t)i * cols + c] = (float)(Y[(size_t)i * cols + c] / np);
            }
            if (!sdone[c]) {
                double term = scale[c] * ns; /* ||M^k D||_1: nonnegative, so norms add */
                total[c] += term;
                if (it > bounces) tail[c] += term;
                last[c] = term;
                if (!(ns > 0) || (it > bounces && term <= 1e-6 * total[c])) sdone[c] = 1;
                if (ns > 0) {
                    scale[c] *= ns; /* renormalise: no float underflow on long series */
                    for (uint32_t i = 0; i < n; i++) Y[(size_t)i * cols + nc + c] = (float)(Y[(size_t)i * cols + nc + c] / ns);
                }
            }
        }
        float *sw = X;
        X = Y;
        Y = sw;
    }
    double rmax = 0, tsum = 0, asum = 0;
    for (int c = 0; c < nc; c++) {
        if (!sdone[c] && bounces != RADM_BOUNCES_INF) {
            double r = lam[c];
            *estimated = 1;
            if (r < 1.0) tail[c] += last[c] * r / (1.0 - r), total[c] += last[c] * r / (1.0 - r);
            else tail[c] = total[c] = 1.0; /* divergent: everything is "left out" */
        }
        radius[c] = lam[c];
        if (lam[c] > rmax) rmax = lam[c];
        tsum += tail[c];
        asum += total[c];
    }
    if (nc == 1) radius[1] = radius[2] = radius[0];
    *spectral_radius = rmax;
    *truncation = asum > 0 ? tsum / asum : 0.0;
    free(X);
    free(Y);
    return RADM_OK;
}

radm_result radm_transfer_compute(const float *F, const radm_patch_set *set,
                                  const radm_transfer_options *opts, radm_transfer *out,
                                  radm_error *err)
{
    memset(out, 0, sizeof *out);
    radm_transfer_options o = {0};
    if (opts) o = *opts;
    if (o.bounces == 0) o.bounces = RADM_BOUNCES_INF;
    if (o.bounces < 1 && o.bounces != RADM_BOUNCES_INF)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "transfer", UINT64_MAX,
                              "bounces %d: need >= 1 or infinite", o.bounces);
    uint32_t n = set->count;
    int nc = pick_channels(set, &o);
    out->n = n;
    out->channels = nc;
    out->bounces = o.bounces;
    if (!n) return RADM_OK;
    size_t nn = (size_t)n * n;
    for (int c = 0; c < nc; c++) {
        out->T[c] = malloc(nn * sizeof(float));
        if (!out->T[c]) {
            radm_transfer_free(out);
            return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "transfer", UINT64_MAX,
                                  "T for %u patches", n);
        }
    }
    radm_result r = RADM_OK;
    if (o.precision == RADM_PRECISION_FLOAT64) {
        double *W1 = malloc(nn * sizeof(double)), *W2 = malloc(nn * sizeof(double)),
               *W3 = malloc(nn * sizeof(double));
        if (!W1 || !W2 || !W3) r = radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "transfer", UINT64_MAX,
                                                  "float64 work matrices for %u patches", n);
        for (int c = 0; c < nc && !r; c++) {
            r = channel_f64(F, set, c, o.bounces, out->T[c], W1, W2, W3, o.threads, err);
            if (o.progress) o.progress(o.progress_user, (double)(c + 1) / nc);
        }
        free(W1);
        free(W2);
        free(W3);
    } else {
        float *W1 = malloc(nn * sizeof(float)), *W2 = malloc(nn * sizeof(float)), *K = NULL;
        if (!W1 || !W2) r = radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "transfer", UINT64_MAX,
                                           "work matrices for %u patches", n);
        int areas_ok = 1;
        for (uint32_t i = 0; i < n; i++)
            if (!(set->patches[i].area > 0)) areas_ok = 0;
        if (!r && o.bounces >= 2 && areas_ok) {
            K = malloc(nn * sizeof(float));
            if (K) /* K = A F, made exactly symmetric */
                for (uint32_t i = 0; i < n; i++)
                    for (uint32_t j = 0; j <= i; j++) {
                        float v = (float)(0.5 * (vox_area(set, i) * F[(size_t)i * n + j] +
                                                 vox_area(set, j) * F[(size_t)j * n + i]));
                        K[(size_t)i * n + j] = K[(size_t)j * n + i] = v;
                    }
        }
        for (int c = 0; c < nc && !r; c++) {
            r = channel_f32(F, K, set, c, o.bounces, out->T[c], W1, W2, o.threads, err);
            if (o.progress) o.progress(o.progress_user, (double)(c + 1) / nc);
        }
        free(K);
        free(W1);
        free(W2);
    }
    if (!r && !o.no_analysis)
        r = radm_transfer_analyse(F, set, nc, o.bounces, o.threads, out->channel_radius, &out->spectral_radius,
                                  &out->truncation, &out->truncation_estimated,
                                  &out->truncation_uniform_d, err);
    if (r) {
        radm_transfer_free(out);
        return r;
    }
    for (int c = 0; c < nc; c++)
        for (size_t k = 0; k < nn; k++)
            if (!isfinite(out->T[c][k])) {
                radm_transfer_free(out);
                return radm_error_set(err, RADM_ERROR_NOT_FINITE, "", "transfer", UINT64_MAX,
                                      "T channel %d entry (%zu, %zu) is not finite", c, k / n, k % n);
            }
    return RADM_OK;
}

void radm_transfer_apply(const radm_transfer *t, const float *D, double *B)
{
    uint32_t n = t->n;
    for (uint32_t i = 0; i < n; i++)
        for (int c = 0; c < 3; c++) {
            const float *T = t->T[t->channels == 1 ? 0 : c];
            const float *row = T + (size_t)i * n;
            double acc = D[(size_t)i * 3 + c];
            for (uint32_t j = 0; j < n; j++) acc += (double)row[j] * D[(size_t)j * 3 + c];
            B[(size_t)i * 3 + c] = acc;
        }
}

void radm_transfer_direct_emission(const float *F, const radm_patch_set *set, double *D)
{
    uint32_t n = set->count;
    for (uint32_t i = 0; i < n; i++) {
        const float *row = F + (size_t)i * n;
        double acc[3] = {0, 0, 0};
        for (uint32_t j = 0; j < n; j++)
            for (int c = 0; c < 3; c++) acc[c] += (double)row[j] * set->patches[j].emission[c];
        for (int c = 0; c < 3; c++) D[(size_t)i * 3 + c] = set->patches[i].albedo[c] * acc[c];
    }
}

void radm_transfer_free(radm_transfer *t)
{
    if (!t) return;
    for (int c = 0; c < 3; c++) free(t->T[c]);
    memset(t, 0, sizeof *t);
}
