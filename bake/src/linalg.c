/* The linear-algebra seam on OpenBLAS (cblas) and the LAPACK inside
 * Debian's libopenblas. Row-major in, column-major LAPACK underneath: a
 * row-major A seen column-major is A^T, so getrf factors A^T and getrs with
 * 'T' solves A x = b; the right-hand sides are transposed around the call.
 * Parallelism is ours (fixed blocks over pthreads, BLAS single-threaded) so
 * results do not depend on the thread count. */
#include "radm_linalg.h"
#include "radm_common.h"
#include "radm_parallel.h"

#include <cblas.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

/* Fortran LAPACK prototypes (declared here: no lapacke dependency). */
void sgetrf_(const int *m, const int *n, float *a, const int *lda, int *ipiv, int *info);
void sgetrs_(const char *trans, const int *n, const int *nrhs, const float *a, const int *lda, const int *ipiv,
             float *b, const int *ldb, int *info);
void dgetrf_(const int *m, const int *n, double *a, const int *lda, int *ipiv, int *info);
void dgetrs_(const char *trans, const int *n, const int *nrhs, const double *a, const int *lda, const int *ipiv,
             double *b, const int *ldb, int *info);

#define RADM_LA_BLOCK 256u /* rows (or right-hand sides) per task: fixed, for determinism */

static void la_run(void (*fn)(void *, uint32_t), void *ctx, uint32_t count, uint32_t threads)
{
    openblas_set_num_threads(1);
    radm_parallel_for(fn, ctx, count, threads);
}

typedef struct gemm_ctx {
    uint32_t n, k;
    int dbl;
    double alpha, beta;
    const void *A, *B;
    void *C;
} gemm_ctx;

static void gemm_block(void *p, uint32_t b)
{
    gemm_ctx *g = p;
    uint32_t r0 = b * RADM_LA_BLOCK, r1 = r0 + RADM_LA_BLOCK < g->n ? r0 + RADM_LA_BLOCK : g->n;
    int m = (int)(r1 - r0), n = (int)g->n, k = (int)g->k;
    if (g->dbl)
        cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, m, k, n, g->alpha,
                    (const double *)g->A + (size_t)r0 * g->n, n, (const double *)g->B, k, g->beta,
                    (double *)g->C + (size_t)r0 * g->k, k);
    else
        cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, m, k, n, (float)g->alpha,
                    (const float *)g->A + (size_t)r0 * g->n, n, (const float *)g->B, k, (float)g->beta,
                    (float *)g->C + (size_t)r0 * g->k, k);
}

static void gemm_any(uint32_t n, uint32_t k, int dbl, double alpha, const void *A, const void *B, double beta, void *C,
                     uint32_t threads)
{
    if (!n || !k) return;
    gemm_ctx g = {n, k, dbl, alpha, beta, A, B, C};
    la_run(gemm_block, &g, (n + RADM_LA_BLOCK - 1) / RADM_LA_BLOCK, threads);
}

void radm_la_sgemm(uint32_t n, float alpha, const float *A, const float *B, float beta, float *C, uint32_t threads)
{
    gemm_any(n, n, 0, alpha, A, B, beta, C, threads);
}

void radm_la_dgemm(uint32_t n, double alpha, const double *A, const double *B, double beta, double *C, uint32_t threads)
{
    gemm_any(n, n, 1, alpha, A, B, beta, C, threads);
}

void radm_la_sgemm_nk(uint32_t n, uint32_t k, const float *A, const float *X, float *Y, uint32_t threads)
{
    gemm_any(n, k, 0, 1.0, A, X, 0.0, Y, threads);
}

typedef struct sym_ctx {
    uint32_t n, tiles;
    const float *A, *B, *C0;
    float *C;
} sym_ctx;

static void sym_block(void *p, uint32_t t)
{
    sym_ctx *g = p;
    /* task t -> lower tile (ti, tj), tj <= ti, row-major over ti (not I/J: complex.h) */
    uint32_t ti = 0;
    while ((ti + 1) * (ti + 2) / 2 <= t) ti++;
    uint32_t tj = t - ti * (ti + 1) / 2;
    uint32_t n = g->n, r0 = ti * RADM_LA_BLOCK, c0 = tj * RADM_LA_BLOCK;
    uint32_t rm = n - r0 < RADM_LA_BLOCK ? n - r0 : RADM_LA_BLOCK;
    uint32_t cm = n - c0 < RADM_LA_BLOCK ? n - c0 : RADM_LA_BLOCK;
    for (uint32_t i = 0; i < rm; i++)
        memcpy(g->C + (size_t)(r0 + i) * n + c0, g->C0 + (size_t)(r0 + i) * n + c0, cm * sizeof(float));
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, (int)rm, (int)cm, (int)n, 1.0f, g->A + (size_t)r0 * n,
                (int)n, g->B + c0, (int)n, 1.0f, g->C + (size_t)r0 * n + c0, (int)n);
    /* Mirror: the upper tile (tj, ti), or the upper half of a diagonal tile. */
    for (uint32_t i = 0; i < rm; i++)
        for (uint32_t j = 0; j < cm; j++) {
            if (ti == tj && j >= i) break;
            g->C[(size_t)(c0 + j) * n + r0 + i] = g->C[(size_t)(r0 + i) * n + c0 + j];
        }
}

void radm_la_sgemm_sym(uint32_t n, const float *A, const float *B, const float *C0, float *C, uint32_t threads)
{
    if (!n) return;
    uint32_t tiles = (n + RADM_LA_BLOCK - 1) / RADM_LA_BLOCK;
    sym_ctx g = {n, tiles, A, B, C0, C};
    la_run(sym_block, &g, tiles * (tiles + 1) / 2, threads);
}

typedef struct getrs_ctx {
    int dbl, n, nrhs;
    const void *A;
    const int *ipiv;
    void *bt; /* column-major n x nrhs */
    int info;
    pthread_mutex_t lock;
} getrs_ctx;

static void getrs_block(void *p, uint32_t b)
{
    getrs_ctx *g = p;
    int c0 = (int)(b * RADM_LA_BLOCK);
    int nc = g->nrhs - c0 < (int)RADM_LA_BLOCK ? g->nrhs - c0 : (int)RADM_LA_BLOCK;
    int info = 0;
    if (g->dbl)
        dgetrs_("T", &g->n, &nc, g->A, &g->n, g->ipiv, (double *)g->bt + (size_t)c0 * g->n, &g->n, &info);
    else
        sgetrs_("T", &g->n, &nc, g->A, &g->n, g->ipiv, (float *)g->bt + (size_t)c0 * g->n, &g->n, &info);
    if (info) {
        pthread_mutex_lock(&g->lock);
        g->info = info;
        pthread_mutex_unlock(&g->lock);
    }
}

#define RADM_SOLVE_IMPL(NAME, T, GETRF, DBL)                                                                           \
    radm_result NAME(uint32_t n, T *A, uint32_t nrhs, T *B, uint32_t threads, radm_error *err)                         \
    {                                                                                                                  \
        if (!n || !nrhs) return RADM_OK;                                                                               \
        if (n > 46340u || nrhs > 46340u)                                                                               \
            return radm_error_set(err, RADM_ERROR_TOO_LARGE, "", "linalg", UINT64_MAX,                                 \
                                  "%u x %u is beyond 32-bit LAPACK indexing", n, nrhs);                                \
        int nn = (int)n, info = 0;                                                                                     \
        int *ipiv = malloc(sizeof(int) * n);                                                                           \
        T *bt = malloc(sizeof(T) * (size_t)n * nrhs);                                                                  \
        if (!ipiv || !bt) {                                                                                            \
            free(ipiv);                                                                                                \
            free(bt);                                                                                                  \
            return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "linalg", UINT64_MAX,                             \
                                  "scratch for a %u x %u solve", n, nrhs);                                             \
        }                                                                                                              \
        openblas_set_num_threads(1);                                                                                   \
        GETRF(&nn, &nn, A, &nn, ipiv, &info);                                                                          \
        if (info != 0) {                                                                                               \
            free(ipiv);                                                                                                \
            free(bt);                                                                                                  \
            return radm_error_set(err, info > 0 ? RADM_ERROR_INCONSISTENT : RADM_ERROR_INVALID_ARGUMENT, "", "linalg", \
                                  UINT64_MAX, "LU factorisation failed (info %d)", info);                              \
        }                                                                                                              \
        for (size_t i = 0; i < n; i++)                                                                                 \
            for (size_t j = 0; j < nrhs; j++) bt[j * n + i] = B[i * nrhs + j];                                         \
        getrs_ctx g = {DBL, nn, (int)nrhs, A, ipiv, bt, 0, PTHREAD_MUTEX_INITIALIZER};                                 \
        la_run(getrs_block, &g, (nrhs + RADM_LA_BLOCK - 1) / RADM_LA_BLOCK, threads);                                  \
        for (size_t i = 0; i < n; i++)                                                                                 \
            for (size_t j = 0; j < nrhs; j++) B[i * nrhs + j] = bt[j * n + i];                                         \
        free(ipiv);                                                                                                    \
        free(bt);                                                                                                      \
        if (g.info != 0)                                                                                               \
            return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "linalg", UINT64_MAX,                          \
                                  "LU solve failed (info %d)", g.info);                                                \
        return RADM_OK;                                                                                                \
    }

RADM_SOLVE_IMPL(radm_la_ssolve, float, sgetrf_, 0)
RADM_SOLVE_IMPL(radm_la_dsolve, double, dgetrf_, 1)

/* ---- the inverse of a symmetric positive definite matrix ------------------
 *
 * Three blocked passes over fixed RADM_LA_BLOCK tiles, each tile operation a
 * single-threaded BLAS call (or the small serial kernels below), tiles spread
 * over the pthreads, so the bytes do not depend on the thread count:
 *   1. Cholesky A = L L^T, left-looking by tile column (the tile's update by
 *      all the columns left of it is one GEMM);
 *   2. X = L^-1 in place, tile columns right to left (LAPACK's trtri order:
 *      a panel is -X_trail L_panel L_JJ^-1, using the already inverted tiles);
 *   3. A^-1 = X^T X in place, tile rows top to bottom (a row of the result
 *      needs only the rows of X below it, still untouched).
 * N^3 flops in all (1/3 each), against 8/3 N^3 for LU and N right-hand
 * sides, and no second n x n matrix. Row-major lower triangle throughout;
 * the upper triangle is zeroed after pass 1 and mirrored at the end. */

typedef struct spd_ctx {
    float *A;
    uint32_t n, nb, tile; /* the tile column (pass 1, 2) or tile row (pass 3) being done */
    float *panel;         /* n x RADM_LA_BLOCK scratch (pass 2), RADM_LA_BLOCK x n (pass 3) */
} spd_ctx;

static uint32_t tile_rows(uint32_t n, uint32_t t)
{
    uint32_t r0 = t * RADM_LA_BLOCK;
    return n - r0 < RADM_LA_BLOCK ? n - r0 : RADM_LA_BLOCK;
}

/* Serial Cholesky of one diagonal tile (lower, row-major, lda), float64
 * sums. Returns the first row whose pivot is not positive, or -1. */
static int tile_potrf(float *a, uint32_t m, uint32_t lda)
{
    for (uint32_t j = 0; j < m; j++) {
        float *rj = a + (size_t)j * lda;
        double d = rj[j];
        for (uint32_t k = 0; k < j; k++) d -= (double)rj[k] * rj[k];
        if (!(d > 0.0)) return (int)j;
        double ljj = sqrt(d);
        rj[j] = (float)ljj;
        for (uint32_t i = j + 1; i < m; i++) {
            float *ri = a + (size_t)i * lda;
            double s = ri[j];
            for (uint32_t k = 0; k < j; k++) s -= (double)ri[k] * rj[k];
            ri[j] = (float)(s / ljj);
        }
    }
    return -1;
}

/* Serial inverse of one lower triangular tile in place, float64 sums. */
static void tile_trtri(float *a, uint32_t m, uint32_t lda, double *col)
{
    for (uint32_t j = 0; j < m; j++) {
        /* column j of X: X_jj = 1 / L_jj, X_ij = -(sum_{k=j}^{i-1} L_ik X_kj) / L_ii */
        col[j] = 1.0 / a[(size_t)j * lda + j];
        for (uint32_t i = j + 1; i < m; i++) {
            const float *ri = a + (size_t)i * lda;
            double s = 0.0;
            for (uint32_t k = j; k < i; k++) s += (double)ri[k] * col[k];
            col[i] = -s / ri[i];
        }
        for (uint32_t i = j; i < m; i++) a[(size_t)i * lda + j] = (float)col[i];
    }
}

/* Pass 1, tile (ti, tj) below the diagonal: A_IJ -= A_I,<tj A_J,<tj^T, then
 * A_IJ = A_IJ L_JJ^-T. */
static void spd_panel_potrf(void *p, uint32_t t)
{
    spd_ctx *g = p;
    uint32_t ti = g->tile + 1 + t, n = g->n, tj = g->tile;
    uint32_t mi = tile_rows(n, ti), mj = tile_rows(n, tj), k = tj * RADM_LA_BLOCK;
    float *aij = g->A + (size_t)ti * RADM_LA_BLOCK * n + (size_t)tj * RADM_LA_BLOCK;
    const float *ljj = g->A + (size_t)tj * RADM_LA_BLOCK * n + (size_t)tj * RADM_LA_BLOCK;
    if (k)
        cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, (int)mi, (int)mj, (int)k, -1.0f,
                    g->A + (size_t)ti * RADM_LA_BLOCK * n, (int)n, g->A + (size_t)tj * RADM_LA_BLOCK * n, (int)n, 1.0f,
                    aij, (int)n);
    cblas_strsm(CblasRowMajor, CblasRight, CblasLower, CblasTrans, CblasNonUnit, (int)mi, (int)mj, 1.0f, ljj, (int)n,
                aij, (int)n);
}

/* Pass 2, tile row ti below tj: panel_I = -(X_I,tj+1..ti L_J+1..ti,tj) L_JJ^-1
 * into the scratch (the original panel is still read by the other rows). */
static void spd_panel_trtri(void *p, uint32_t t)
{
    spd_ctx *g = p;
    uint32_t ti = g->tile + 1 + t, n = g->n, tj = g->tile;
    uint32_t mi = tile_rows(n, ti), mj = tile_rows(n, tj);
    uint32_t k0 = (tj + 1) * RADM_LA_BLOCK, k = ti * RADM_LA_BLOCK + mi - k0;
    float *out = g->panel + (size_t)(ti * RADM_LA_BLOCK) * RADM_LA_BLOCK;
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, (int)mi, (int)mj, (int)k, -1.0f,
                g->A + (size_t)ti * RADM_LA_BLOCK * n + k0, (int)n, g->A + (size_t)k0 * n + (size_t)tj * RADM_LA_BLOCK,
                (int)n, 0.0f, out, RADM_LA_BLOCK);
    cblas_strsm(CblasRowMajor, CblasRight, CblasLower, CblasNoTrans, CblasNonUnit, (int)mi, (int)mj, 1.0f,
                g->A + (size_t)tj * RADM_LA_BLOCK * n + (size_t)tj * RADM_LA_BLOCK, (int)n, out, RADM_LA_BLOCK);
}

/* Pass 3, tile (ti, tj <= ti) of X^T X: sum over the rows K >= ti of
 * X_KI^T X_KJ, into the row scratch. */
static void spd_row_lauum(void *p, uint32_t tj)
{
    spd_ctx *g = p;
    uint32_t ti = g->tile, n = g->n;
    uint32_t mi = tile_rows(n, ti), mj = tile_rows(n, tj), r0 = ti * RADM_LA_BLOCK;
    cblas_sgemm(CblasRowMajor, CblasTrans, CblasNoTrans, (int)mi, (int)mj, (int)(n - r0), 1.0f,
                g->A + (size_t)r0 * n + r0, (int)n, g->A + (size_t)r0 * n + (size_t)tj * RADM_LA_BLOCK, (int)n, 0.0f,
                g->panel + (size_t)tj * RADM_LA_BLOCK, (int)n);
}

radm_result radm_la_sinverse_spd(uint32_t n, float *A, uint32_t threads, uint32_t *bad_row, radm_error *err)
{
    if (bad_row) *bad_row = UINT32_MAX;
    if (!n) return RADM_OK;
    uint32_t nb = (n + RADM_LA_BLOCK - 1) / RADM_LA_BLOCK;
    size_t scratch = (size_t)n * RADM_LA_BLOCK;
    float *panel = malloc(sizeof(float) * scratch);
    double *col = malloc(sizeof(double) * RADM_LA_BLOCK);
    if (!panel || !col) {
        free(panel);
        free(col);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "linalg", UINT64_MAX, "scratch for a %u x %u inverse",
                              n, n);
    }
    openblas_set_num_threads(1);
    spd_ctx g = {A, n, nb, 0, panel};
    /* 1. Cholesky */
    for (uint32_t tj = 0; tj < nb; tj++) {
        uint32_t mj = tile_rows(n, tj), r0 = tj * RADM_LA_BLOCK;
        float *ajj = A + (size_t)r0 * n + r0;
        if (r0)
            cblas_ssyrk(CblasRowMajor, CblasLower, CblasNoTrans, (int)mj, (int)r0, -1.0f, A + (size_t)r0 * n, (int)n,
                        1.0f, ajj, (int)n);
        int bad = tile_potrf(ajj, mj, n);
        if (bad >= 0) {
            free(panel);
            free(col);
            if (bad_row) *bad_row = r0 + (uint32_t)bad;
            return radm_error_set(err, RADM_ERROR_INCONSISTENT, "", "linalg", UINT64_MAX,
                                  "the matrix is not positive definite (pivot %u of %u)", r0 + (uint32_t)bad, n);
        }
        g.tile = tj;
        if (tj + 1 < nb) la_run(spd_panel_potrf, &g, nb - tj - 1, threads);
    }
    for (uint32_t i = 0; i < n; i++) memset(A + (size_t)i * n + i + 1, 0, sizeof(float) * (n - i - 1));
    /* 2. X = L^-1 */
    for (uint32_t tj = nb; tj-- > 0;) {
        uint32_t mj = tile_rows(n, tj), r0 = tj * RADM_LA_BLOCK;
        if (tj + 1 < nb) {
            g.tile = tj;
            la_run(spd_panel_trtri, &g, nb - tj - 1, threads);
            for (uint32_t i = r0 + mj; i < n; i++)
                memcpy(A + (size_t)i * n + r0, panel + (size_t)i * RADM_LA_BLOCK, sizeof(float) * mj);
        }
        tile_trtri(A + (size_t)r0 * n + r0, mj, n, col);
    }
    /* 3. A^-1 = X^T X */
    for (uint32_t ti = 0; ti < nb; ti++) {
        uint32_t mi = tile_rows(n, ti), r0 = ti * RADM_LA_BLOCK;
        g.tile = ti;
        la_run(spd_row_lauum, &g, ti + 1, threads);
        for (uint32_t i = 0; i < mi; i++)
            memcpy(A + (size_t)(r0 + i) * n, panel + (size_t)i * n, sizeof(float) * (r0 + i + 1));
    }
    for (uint32_t i = 0; i < n; i++)
        for (uint32_t j = i + 1; j < n; j++) A[(size_t)i * n + j] = A[(size_t)j * n + i];
    free(panel);
    free(col);
    return RADM_OK;
}
