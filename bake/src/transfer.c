/* The transfer T = sum M^k (Horner) or (I - M)^-1 M (LU), the spectral
 * radius by power iteration, and the measured truncation. */
#include "radm_transfer.h"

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
    if (o.precision == RADM_PRECISION_FLOAT32 && (o.bounces == 0 || o.bounces == RADM_BOUNCES_INFINITE) && !o.force_lu)
        /* the symmetric inverse works in T itself: T and an n x 256 panel */
        return nn * 4u * (uint64_t)channels + (uint64_t)n * 256u * 4u;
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

static radm_result channel_f32(const float *F, const float *K, const radm_patch_set *set, int c, uint32_t bounces,
                               float *T, float *W1, float *W2, uint32_t threads, radm_error *err)
{
    uint32_t n = set->count;
    size_t nn = (size_t)n * n;
    for (uint32_t i = 0; i < n; i++) {
        float rho = set->patches[i].albedo[c];
        for (uint32_t j = 0; j < n; j++) W1[(size_t)i * n + j] = rho * F[(size_t)i * n + j];
    }
    if (bounces == RADM_BOUNCES_INFINITE) {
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
        for (uint32_t k = 2; k <= bounces; k++) {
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
    for (uint32_t k = 2; k <= bounces; k++) {
        memcpy(W2, T, nn * sizeof(float));
        add_identity_f(W2, n, 1.0f);
        radm_la_sgemm(n, 1.0f, W1, W2, 0.0f, T, threads);
    }
    return RADM_OK;
}

/* Below this albedo a patch reflects nothing in the channel for the
 * symmetric solve (its row of T is 0, its column comes from the product
 * below): 1e-6 of the light it receives, far under float32's T. */
#define RADM_TRANSFER_RHO_MIN 1e-6f

/* Infinite bounces through the symmetric form, in T itself. With
 * v = patch areas, Kh = V^1/2 F V^-1/2 (symmetric by reciprocity, made
 * exact) and P = diag(albedo) over the reflecting patches R,
 *   S = P^1/2 Kh P^1/2,  Z = (I - S)^-1 (positive definite: one Cholesky),
 *   T_RR = C ((I - S)^-1 S) C^-1,  C = V^-1/2 P^1/2,
 * whose off-diagonal is Z's and whose diagonal is sum_k Z_ik S_ki (no
 * cancellation against the identity). The rows of the patches outside R
 * are 0; their columns are (I + T) M: T_Rj = rho F_Rj + T_RR P F_Rj.
 * N^3 flops against 8/3 N^3 for the LU with N right-hand sides, and no
 * work matrix. Returns RADM_ERROR_UNSUPPORTED (nothing computed) when too
 * many patches are outside R for the product to be cheap. */
static radm_result channel_inf_sym(const float *F, const radm_patch_set *set, const uint32_t *index, uint32_t m, int c,
                                   float *T, uint32_t threads, radm_error *err)
{
    uint32_t n = set->count, r = 0, z = 0;
    /* sub, zs: patch indices (into F) of R and of the rest; ms, mz: their matrix rows */
    uint32_t *sub = malloc(sizeof *sub * m), *zs = malloc(sizeof *zs * m);
    uint32_t *ms = malloc(sizeof *ms * m), *mz = malloc(sizeof *mz * m);
    float *sq = malloc(sizeof *sq * m); /* sqrt(albedo) over R */
    float *sv = malloc(sizeof *sv * m); /* sqrt(area) over R */
    if (!sub || !zs || !ms || !mz || !sq || !sv) {
        free(sub), free(zs), free(ms), free(mz), free(sq), free(sv);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "transfer", UINT64_MAX, "index for %u patches", m);
    }
    for (uint32_t a = 0; a < m; a++) {
        uint32_t i = index[a];
        if (set->patches[i].albedo[c] > RADM_TRANSFER_RHO_MIN)
            ms[r] = a, sub[r++] = i;
        else
            mz[z] = a, zs[z++] = i;
    }
    if (z > m / 4) {
        free(ms), free(mz);
        free(sub), free(zs), free(sq), free(sv);
        return RADM_ERROR_UNSUPPORTED;
    }
    for (uint32_t a = 0; a < r; a++) {
        sq[a] = sqrtf(set->patches[sub[a]].albedo[c]);
        sv[a] = (float)sqrt(vox_area(set, sub[a]));
    }
    /* S_ab = sqrt(rho_a rho_b) Kh_ab; Kh_ab = (v_a F_ab + v_b F_ba) / (2 sqrt(v_a v_b)) */
#define KH(a, b)                                                 \
    ((double)(sv[a] * sv[a]) * F[(size_t)sub[a] * n + sub[b]] +  \
     (double)(sv[b] * sv[b]) * F[(size_t)sub[b] * n + sub[a]]) / \
        (2.0 * (double)sv[a] * (double)sv[b])
    for (uint32_t a = 0; a < r; a++)
        for (uint32_t b = 0; b <= a; b++) {
            double sab = (double)sq[a] * sq[b] * (KH(a, b));
            T[(size_t)a * r + b] = (float)((a == b ? 1.0 : 0.0) - sab);
        }
    uint32_t bad = UINT32_MAX;
    radm_result rc = radm_la_sinverse_spd(r, T, threads, &bad, err);
    if (rc == RADM_ERROR_INCONSISTENT && bad < r)
        rc = radm_error_set(err, RADM_ERROR_INCONSISTENT, "", "transfer", UINT64_MAX,
                            "channel %d: I - albedo F is singular near patch %u (the bounces do not "
                            "converge: albedo 1 in a closed room?)",
                            c, sub[bad]);
    if (rc) {
        free(sub), free(zs), free(ms), free(mz), free(sq), free(sv);
        return rc;
    }
    /* diagonal of (I - S)^-1 S, then T = C Y C^-1 */
    for (uint32_t a = 0; a < r; a++) {
        const float *za = T + (size_t)a * r;
        double d = 0.0;
        for (uint32_t k = 0; k < r; k++) d += (double)za[k] * sq[k] * sq[a] * (KH(k, a));
        T[(size_t)a * r + a] = (float)d;
    }
#undef KH
    for (uint32_t a = 0; a < r; a++) {
        float *ta = T + (size_t)a * r;
        for (uint32_t b = 0; b < r; b++) ta[b] *= (sq[a] * sv[b]) / (sv[a] * sq[b]);
    }
    /* columns of the patches outside R: B = P_R F_RZ, T_RZ = B + T_RR B */
    float *Bz = NULL, *Tz = NULL;
    if (z && r) {
        Bz = malloc(sizeof(float) * (size_t)r * z);
        Tz = malloc(sizeof(float) * (size_t)r * z);
        if (!Bz || !Tz) {
            free(Bz), free(Tz), free(sub), free(zs), free(ms), free(mz), free(sq), free(sv);
            return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "transfer", UINT64_MAX,
                                  "%u x %u columns of non-reflecting patches", r, z);
        }
        for (uint32_t a = 0; a < r; a++)
            for (uint32_t q = 0; q < z; q++)
                Bz[(size_t)a * z + q] = set->patches[sub[a]].albedo[c] * F[(size_t)sub[a] * n + zs[q]];
        radm_la_sgemm_nk(r, z, T, Bz, Tz, threads);
        for (size_t k = 0; k < (size_t)r * z; k++) Tz[k] += Bz[k];
    }
    /* spread the r x r block over m x m (back to front: every entry moves to
     * an offset at or after its own), then the zero rows and R x Z columns */
    if (z) {
        for (uint32_t a = r; a-- > 0;)
            for (uint32_t b = r; b-- > 0;) T[(size_t)ms[a] * m + ms[b]] = T[(size_t)a * r + b];
        for (uint32_t q = 0; q < z; q++) memset(T + (size_t)mz[q] * m, 0, sizeof(float) * m);
        for (uint32_t a = 0; a < r; a++)
            for (uint32_t q = 0; q < z; q++) T[(size_t)ms[a] * m + mz[q]] = Tz ? Tz[(size_t)a * z + q] : 0.0f;
    }
    free(Bz), free(Tz), free(sub), free(zs), free(ms), free(mz), free(sq), free(sv);
    return RADM_OK;
}

static radm_result channel_f64(const float *F, const radm_patch_set *set, int c, uint32_t bounces, float *T, double *W1,
                               double *W2, double *W3, uint32_t threads, radm_error *err)
{
    uint32_t n = set->count;
    size_t nn = (size_t)n * n;
    for (uint32_t i = 0; i < n; i++) {
        double rho = set->patches[i].albedo[c];
        for (uint32_t j = 0; j < n; j++) W1[(size_t)i * n + j] = rho * F[(size_t)i * n + j];
    }
    if (bounces == RADM_BOUNCES_INFINITE) {
        memcpy(W3, W1, nn * sizeof(double));
        for (size_t k = 0; k < nn; k++) W1[k] = -W1[k];
        for (uint32_t i = 0; i < n; i++) W1[(size_t)i * n + i] += 1.0;
        radm_result r = radm_la_dsolve(n, W1, n, W3, threads, err);
        if (r) return r;
    } else {
        memcpy(W3, W1, nn * sizeof(double));
        for (uint32_t k = 2; k <= bounces; k++) {
            memcpy(W2, W3, nn * sizeof(double));
            for (uint32_t i = 0; i < n; i++) W2[(size_t)i * n + i] += 1.0;
            radm_la_dgemm(n, 1.0, W1, W2, 0.0, W3, threads);
        }
    }
    for (size_t k = 0; k < nn; k++) T[k] = (float)W3[k];
    return RADM_OK;
}

/* Largest eigenvalue of the symmetric tridiagonal (a, b) of order k by
 * bisection on Sturm counts. */
static double tridiag_max(const double *a, const double *b, int k)
{
    double lo = INFINITY, hi = -INFINITY;
    for (int i = 0; i < k; i++) {
        double r = (i > 0 ? fabs(b[i - 1]) : 0.0) + (i + 1 < k ? fabs(b[i]) : 0.0);
        lo = fmin(lo, a[i] - r);
        hi = fmax(hi, a[i] + r);
    }
    for (int it = 0; it < 200 && hi - lo > 1e-15 * fmax(1.0, fabs(hi)); it++) {
        double x = 0.5 * (lo + hi), d = 1.0;
        int above = 0; /* eigenvalues > x: sign changes of the LDL^T of T - x */
        for (int i = 0; i < k; i++) {
            d = (a[i] - x) - (i > 0 ? b[i - 1] * b[i - 1] / d : 0.0);
            if (d == 0.0) d = -1e-300;
            if (d > 0) above++;
        }
        if (above > 0)
            lo = x;
        else
            hi = x;
    }
    return 0.5 * (lo + hi);
}

/* The spectral radius of M_c = diag(albedo_c) F for every channel at once,
 * by Lanczos (full reorthogonalisation, float64 vectors) on the symmetric
 * S_c = P^1/2 V^1/2 F V^-1/2 P^1/2, similar to M_c (reciprocity), whose
 * largest eigenvalue is the spectral radius (non-negative: Perron). The
 * extreme eigenvalue converges in tens of products where the power
 * iteration needed hundreds. Returns 0 when the areas do not allow it
 * (the caller falls back to the power iteration), 1 when done, -1 when out
 * of memory. */
#define RADM_LANCZOS_MAX 160
int radm_transfer_radius_lanczos(const radm_patch_set *set, int nc, radm_transfer_matvec mul, void *user, double lam[3])
{
    uint32_t n = set->count;
    for (uint32_t i = 0; i < n; i++)
        if (!(set->patches[i].area > 0)) return 0;
    const int K = RADM_LANCZOS_MAX;
    double *Q = malloc(sizeof(double) * (size_t)n * nc * (K + 1)); /* basis, per channel contiguous */
    double *sv = malloc(sizeof(double) * n), *w = malloc(sizeof(double) * (size_t)n * nc);
    float *X = malloc(sizeof(float) * (size_t)n * nc), *Y = malloc(sizeof(float) * (size_t)n * nc);
    double *al = malloc(sizeof(double) * nc * K), *be = malloc(sizeof(double) * nc * K);
    if (!Q || !sv || !w || !X || !Y || !al || !be) {
        free(Q), free(sv), free(w), free(X), free(Y), free(al), free(be);
        return -1;
    }
#define QV(c, k)  (Q + ((size_t)(c) * (K + 1) + (size_t)(k)) * n)
#define RHO(i, c) ((double)set->patches[i].albedo[nc == 1 ? 0 : (c)])
    for (uint32_t i = 0; i < n; i++) sv[i] = sqrt(vox_area(set, i));
    int done[3] = {0, 0, 0};
    double prev[3] = {-1, -1, -1};
    for (int c = 0; c < nc; c++) {
        lam[c] = 0.0;
        double nrm = 0;
        for (uint32_t i = 0; i < n; i++) nrm += RHO(i, c) > 0 ? 1.0 : 0.0;
        if (!(nrm > 0)) done[c] = 1; /* black channel: M = 0 */
        for (uint32_t i = 0; i < n; i++) QV(c, 0)[i] = RHO(i, c) > 0 ? 1.0 / sqrt(nrm) : 0.0;
    }
    for (int k = 0; k < K; k++) {
        int all = 1;
        for (int c = 0; c < nc; c++) all = all && done[c];
        if (all) break;
        /* Y = F (V^-1/2 P^1/2 q) per channel column, then w = P^1/2 V^1/2 Y */
        for (uint32_t i = 0; i < n; i++)
            for (int c = 0; c < nc; c++)
                X[(size_t)i * nc + c] = done[c] ? 0.0f : (float)(QV(c, k)[i] * sqrt(RHO(i, c)) / sv[i]);
        mul(user, (uint32_t)nc, X, Y);
        for (int c = 0; c < nc; c++) {
            if (done[c]) continue;
            double *wc = w + (size_t)c * n, *q = QV(c, k), a = 0.0;
            for (uint32_t i = 0; i < n; i++) {
                wc[i] = sqrt(RHO(i, c)) * sv[i] * (double)Y[(size_t)i * nc + c];
                a += wc[i] * q[i];
            }
            al[c * K + k] = a;
            for (int pass = 0; pass < 2; pass++) /* full reorthogonalisation, twice */
                for (int j = 0; j <= k; j++) {
                    const double *qj = QV(c, j);
                    double d = 0.0;
                    for (uint32_t i = 0; i < n; i++) d += wc[i] * qj[i];
                    for (uint32_t i = 0; i < n; i++) wc[i] -= d * qj[i];
                }
            double b = 0.0;
            for (uint32_t i = 0; i < n; i++) b += wc[i] * wc[i];
            b = sqrt(b);
            be[c * K + k] = b;
            double th = tridiag_max(al + c * K, be + c * K, k + 1);
            lam[c] = th > 0 ? th : 0.0;
            if (b <= 1e-12 * fmax(fabs(th), 1e-300) || (k >= 2 && fabs(th - prev[c]) <= 1e-9 * fabs(th))) {
                done[c] = 1;
                continue;
            }
            prev[c] = th;
            double *qn = QV(c, k + 1);
            for (uint32_t i = 0; i < n; i++) qn[i] = wc[i] / b;
        }
    }
#undef QV
#undef RHO
    free(Q), free(sv), free(w), free(X), free(Y), free(al), free(be);
    return 1;
}

typedef struct dense_mul {
    const float *F;
    uint32_t n;
    uint32_t threads;
} dense_mul;

static void dense_matvec(void *user, uint32_t cols, const float *X, float *Y)
{
    const dense_mul *d = user;
    radm_la_sgemm_nk(d->n, cols, d->F, X, Y, d->threads);
}

radm_result radm_transfer_analyse(const float *F, const radm_patch_set *set, int channels, uint32_t bounces,
                                  uint32_t threads, double radius[3], double *spectral_radius, double *truncation,
                                  int *estimated, int *uniform_d, radm_error *err)
{
    dense_mul dm = {F, set->count, threads};
    return radm_transfer_analyse_by(set, channels, bounces, dense_matvec, &dm, radius, spectral_radius, truncation,
                                    estimated, uniform_d, err);
}

radm_result radm_transfer_analyse_by(const radm_patch_set *set, int channels, uint32_t bounces,
                                     radm_transfer_matvec mul, void *user, double radius[3], double *spectral_radius,
                                     double *truncation, int *estimated, int *uniform_d, radm_error *err)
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
        if (bounces == RADM_BOUNCES_INFINITE) sdone[c] = 1;
    }
    int lz = radm_transfer_radius_lanczos(set, nc, mul, user, lam);
    if (lz < 0) {
        free(X);
        free(Y);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "transfer", UINT64_MAX,
                              "Lanczos vectors for %u patches", n);
    }
    for (int c = 0; c < nc && lz; c++) pdone[c] = 1;
    const uint32_t max_iter = 2000;
    uint32_t it;
    for (it = 1; it <= max_iter; it++) {
        int all = 1;
        for (int c = 0; c < nc; c++) all = all && pdone[c] && sdone[c];
        if (all) break;
        mul(user, (uint32_t)cols, X, Y);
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
                for (uint32_t i = 0; i < n && np > 0; i++)
                    Y[(size_t)i * cols + c] = (float)(Y[(size_t)i * cols + c] / np);
            }
            if (!sdone[c]) {
                double term = scale[c] * ns; /* ||M^k D||_1: nonnegative, so norms add */
                total[c] += term;
                if (it > bounces) tail[c] += term;
                last[c] = term;
                if (!(ns > 0) || (it > bounces && term <= 1e-6 * total[c])) sdone[c] = 1;
                if (ns > 0) {
                    scale[c] *= ns; /* renormalise: no float underflow on long series */
                    for (uint32_t i = 0; i < n; i++)
                        Y[(size_t)i * cols + nc + c] = (float)(Y[(size_t)i * cols + nc + c] / ns);
                }
            }
        }
        float *sw = X;
        X = Y;
        Y = sw;
    }
    double rmax = 0, tsum = 0, asum = 0;
    for (int c = 0; c < nc; c++) {
        if (!sdone[c] && bounces != RADM_BOUNCES_INFINITE) {
            double r = lam[c];
            *estimated = 1;
            if (r < 1.0)
                tail[c] += last[c] * r / (1.0 - r), total[c] += last[c] * r / (1.0 - r);
            else
                tail[c] = total[c] = 1.0; /* divergent: everything is "left out" */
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
    /* An infinite series that does not converge (albedo 1 in a closed room)
     * leaves float32 rounding as the only thing keeping I - M invertible:
     * refused rather than returned as huge numbers. */
    return bounces == RADM_BOUNCES_INFINITE ? radm_transfer_converges(rmax, err) : RADM_OK;
}

radm_result radm_transfer_converges(double spectral_radius, radm_error *err)
{
    if (spectral_radius > 1.0 - 1e-5)
        return radm_error_set(err, RADM_ERROR_INCONSISTENT, "", "transfer", UINT64_MAX,
                              "the bounces do not converge: spectral radius %.6f (albedo 1 in a closed "
                              "room?); lower the albedos or bake a finite --bounces",
                              spectral_radius);
    return RADM_OK;
}

/* Which patches exchange light: they reflect (albedo > 0 in a channel) or
 * emit, and see some surface (a non-zero row of F; by reciprocity the
 * column is then non-zero too). The rest have rows and columns of T that
 * are exactly 0 or never met by a non-zero D, so T is computed without
 * them: index[a] is the patch of matrix row a. */
uint32_t radm_transfer_select(const float *F, const radm_patch_set *set, uint32_t *index)
{
    uint32_t n = set->count, m = 0;
    for (uint32_t i = 0; i < n; i++) {
        const radm_bake_patch *p = &set->patches[i];
        if (!radm_bake_patch_reflects(p) && !radm_bake_patch_emits(p)) continue;
        const float *row = F + (size_t)i * n;
        int sees = 0;
        for (uint32_t j = 0; j < n && !sees; j++) sees = row[j] > 0;
        if (sees) index[m++] = i;
    }
    return m;
}

/* The LU, Horner and float64 paths on the matrix patches alone: F and the
 * patch list compacted (when some patches are left out) for the channels
 * not done yet. */
static radm_result dense_channels(const float *F0, const radm_patch_set *set0, const uint32_t *index, uint32_t m,
                                  const radm_transfer_options *op, int nc, int done[3], float *const *T,
                                  radm_error *err)
{
    radm_transfer_options o = *op;
    uint32_t n0 = set0->count, n = m;
    size_t nn = (size_t)n * n;
    const float *F = F0;
    radm_patch_set cs = *set0;
    float *Fs = NULL;
    if (m < n0) {
        Fs = malloc(nn * sizeof(float));
        cs.patches = malloc(sizeof *cs.patches * (m ? m : 1));
        if (!Fs || !cs.patches) {
            free(Fs);
            free(cs.patches);
            return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "transfer", UINT64_MAX,
                                  "the %u x %u matrix of the patches that exchange light", m, m);
        }
        for (uint32_t a = 0; a < m; a++) {
            cs.patches[a] = set0->patches[index[a]];
            for (uint32_t b = 0; b < m; b++) Fs[(size_t)a * m + b] = F0[(size_t)index[a] * n0 + index[b]];
        }
        cs.count = m;
        F = Fs;
    }
    const radm_patch_set *set = &cs;
    radm_result r = RADM_OK;
    if (o.precision == RADM_PRECISION_FLOAT64) {
        double *W1 = malloc(nn * sizeof(double)), *W2 = malloc(nn * sizeof(double)), *W3 = malloc(nn * sizeof(double));
        if (!W1 || !W2 || !W3)
            r = radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "transfer", UINT64_MAX,
                               "float64 work matrices for %u patches", n);
        for (int c = 0; c < nc && !r; c++) {
            if (done[c]) continue;
            r = channel_f64(F, set, c, o.bounces, T[c], W1, W2, W3, o.threads, err);
            if (o.progress) o.progress(o.progress_user, (double)(c + 1) / nc);
        }
        free(W1);
        free(W2);
        free(W3);
    } else {
        int areas_ok = 1;
        for (uint32_t i = 0; i < n; i++)
            if (!(set->patches[i].area > 0)) areas_ok = 0;
        float *W1 = malloc(nn * sizeof(float)), *W2 = malloc(nn * sizeof(float)), *K = NULL;
        if (!W1 || !W2)
            r = radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "transfer", UINT64_MAX,
                               "work matrices for %u patches", n);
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
            if (done[c]) continue;
            r = channel_f32(F, K, set, c, o.bounces, T[c], W1, W2, o.threads, err);
            if (o.progress) o.progress(o.progress_user, (double)(c + 1) / nc);
        }
        free(K);
        free(W1);
        free(W2);
    }
    free(Fs);
    if (cs.patches != set0->patches) free(cs.patches);
    return r;
}

radm_result radm_transfer_compute(const float *F, const radm_patch_set *set, const radm_transfer_options *opts,
                                  radm_transfer *out, radm_error *err)
{
    memset(out, 0, sizeof *out);
    radm_transfer_options o = {0};
    if (opts) o = *opts;
    if (o.bounces == 0) o.bounces = RADM_BOUNCES_INFINITE;
    if (o.bounces > 255 && o.bounces != RADM_BOUNCES_INFINITE)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "transfer", UINT64_MAX,
                              "bounces %u: need 1..255 or infinite", o.bounces);
    uint32_t n = set->count;
    int nc = pick_channels(set, &o);
    out->n = n;
    out->channels = nc;
    out->bounces = o.bounces;
    if (!n) return RADM_OK;
    out->index = malloc(sizeof *out->index * n);
    if (!out->index)
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "transfer", UINT64_MAX, "index of %u patches", n);
    uint32_t m = out->m = radm_transfer_select(F, set, out->index);
    size_t mm = (size_t)m * m;
    for (int c = 0; c < nc; c++) {
        out->T[c] = malloc((mm ? mm : 1) * sizeof(float));
        if (!out->T[c]) {
            radm_transfer_free(out);
            return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "transfer", UINT64_MAX, "T for %u patches", m);
        }
    }
    radm_result r = RADM_OK;
    int done[3] = {0, 0, 0}, left = nc;
    int areas_ok = 1;
    for (uint32_t a = 0; a < m; a++)
        if (!(set->patches[out->index[a]].area > 0)) areas_ok = 0;
    /* Infinite bounces in float32: the symmetric form in T itself, channel
     * by channel; a channel it does not suit falls back to the LU. */
    if (o.bounces == RADM_BOUNCES_INFINITE && o.precision == RADM_PRECISION_FLOAT32 && areas_ok && !o.force_lu) {
        for (int c = 0; c < nc && !r && m; c++) {
            radm_result q = channel_inf_sym(F, set, out->index, m, c, out->T[c], o.threads, err);
            if (q == RADM_ERROR_UNSUPPORTED) continue;
            r = q;
            done[c] = 1;
            left--;
            if (o.progress) o.progress(o.progress_user, (double)(c + 1) / nc);
        }
    }
    if (!r && left && m) r = dense_channels(F, set, out->index, m, &o, nc, done, out->T, err);
    if (!r && !o.no_analysis)
        r = radm_transfer_analyse(F, set, nc, o.bounces, o.threads, out->channel_radius, &out->spectral_radius,
                                  &out->truncation, &out->truncation_estimated, &out->truncation_uniform_d, err);
    if (r) {
        radm_transfer_free(out);
        return r;
    }
    for (int c = 0; c < nc; c++)
        for (size_t k = 0; k < mm; k++)
            if (!isfinite(out->T[c][k])) {
                uint32_t i = out->index[k / m], j = out->index[k % m];
                radm_transfer_free(out);
                return radm_error_set(err, RADM_ERROR_NOT_FINITE, "", "transfer", UINT64_MAX,
                                      "T channel %d entry (%u, %u) is not finite", c, i, j);
            }
    return RADM_OK;
}

void radm_transfer_apply(const radm_transfer *t, const float *D, double *B)
{
    uint32_t n = t->n, m = t->m;
    for (size_t k = 0; k < (size_t)n * 3; k++) B[k] = D[k];
    for (uint32_t a = 0; a < m; a++)
        for (int c = 0; c < 3; c++) {
            const float *T = t->T[t->channels == 1 ? 0 : c];
            const float *row = T + (size_t)a * m;
            double acc = 0.0;
            for (uint32_t b = 0; b < m; b++) acc += (double)row[b] * D[(size_t)t->index[b] * 3 + c];
            B[(size_t)t->index[a] * 3 + c] += acc;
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
    free(t->index);
    memset(t, 0, sizeof *t);
}
