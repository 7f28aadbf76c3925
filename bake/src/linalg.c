/* The linear-algebra seam on OpenBLAS (cblas) and the LAPACK inside
 * Debian's libopenblas. Row-major in, column-major LAPACK underneath: a
 * row-major A seen column-major is A^T, so getrf factors A^T and getrs with
 * 'T' solves A x = b; the right-hand sides are transposed around the call.
 * Parallelism is ours (fixed blocks over pthreads, BLAS single-threaded) so
 * results do not depend on the thread count. */
#include "radm/linalg.h"

#include <cblas.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* Fortran LAPACK prototypes (declared here: no lapacke dependency). */
void sgetrf_(const int *m, const int *n, float *a, const int *lda, int *ipiv, int *info);
void sgetrs_(const char *trans, const int *n, const int *nrhs, const float *a, const int *lda,
             const int *ipiv, float *b, const int *ldb, int *info);
void dgetrf_(const int *m, const int *n, double *a, const int *lda, int *ipiv, int *info);
void dgetrs_(const char *trans, const int *n, const int *nrhs, const double *a, const int *lda,
             const int *ipiv, double *b, const int *ldb, int *info);

#define RADM_LA_BLOCK 256u /* rows (or right-hand sides) per task: fixed, for determinism */

typedef struct la_tasks {
    void (*fn)(void *ctx, uint32_t block);
    void *ctx;
    uint32_t count;
    uint32_t next;
    pthread_mutex_t lock;
} la_tasks;

static void *la_worker(void *arg)
{
    la_tasks *t = arg;
    for (;;) {
        pthread_mutex_lock(&t->lock);
        uint32_t b = t->next < t->count ? t->next++ : UINT32_MAX;
        pthread_mutex_unlock(&t->lock);
        if (b == UINT32_MAX) break;
        t->fn(t->ctx, b);
    }
    return NULL;
}

static void la_run(void (*fn)(void *, uint32_t), void *ctx, uint32_t count, int threads)
{
    openblas_set_num_threads(1);
    if (threads <= 0) {
        long c = sysconf(_SC_NPROCESSORS_ONLN);
        threads = c > 0 ? (int)c : 1;
    }
    if ((uint32_t)threads > count) threads = (int)count;
    if (threads > 64) threads = 64;
    la_tasks t = {fn, ctx, count, 0, PTHREAD_MUTEX_INITIALIZER};
    pthread_t tid[64];
    int started = 0;
    for (int k = 1; k < threads; k++)
        if (pthread_create(&tid[started], NULL, la_worker, &t) == 0) started++;
    la_worker(&t);
    for (int k = 0; k < started; k++) pthread_join(tid[k], NULL);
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

static void gemm_any(uint32_t n, uint32_t k, int dbl, double alpha, const void *A, const void *B,
                     double beta, void *C, int threads)
{
    if (!n || !k) return;
    gemm_ctx g = {n, k, dbl, alpha, beta, A, B, C};
    la_run(gemm_block, &g, (n + RADM_LA_BLOCK - 1) / RADM_LA_BLOCK, threads);
}

void radm_la_sgemm(uint32_t n, float alpha, const float *A, const float *B, float beta, float *C,
                   int threads)
{
    gemm_any(n, n, 0, alpha, A, B, beta, C, threads);
}

void radm_la_dgemm(uint32_t n, double alpha, const double *A, const double *B, double beta, double *C,
                   int threads)
{
    gemm_any(n, n, 1, alpha, A, B, beta, C, threads);
}

void radm_la_sgemm_nk(uint32_t n, uint32_t k, const float *A, const float *X, float *Y, int threads)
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
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, (int)rm, (int)cm, (int)n, 1.0f,
                g->A + (size_t)r0 * n, (int)n, g->B + c0, (int)n, 1.0f, g->C + (size_t)r0 * n + c0, (int)n);
    /* Mirror: the upper tile (tj, ti), or the upper half of a diagonal tile. */
    for (uint32_t i = 0; i < rm; i++)
        for (uint32_t j = 0; j < cm; j++) {
            if (ti == tj && j >= i) break;
            g->C[(size_t)(c0 + j) * n + r0 + i] = g->C[(size_t)(r0 + i) * n + c0 + j];
        }
}

void radm_la_sgemm_sym(uint32_t n, const float *A, const float *B, const float *C0, float *C,
                       int threads)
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

#define RADM_SOLVE_IMPL(NAME, T, GETRF, DBL)                                                     \
    radm_result NAME(uint32_t n, T *A, uint32_t nrhs, T *B, int threads, radm_error *err)        \
    {                                                                                           \
        if (!n || !nrhs) return RADM_OK;                                                        \
        if (n > 46340u || nrhs > 46340u)                                                        \
            return radm_error_set(err, RADM_ERROR_TOO_LARGE, "", "linalg", UINT64_MAX,          \
                                  "%u x %u is beyond 32-bit LAPACK indexing", n, nrhs);         \
        int nn = (int)n, info = 0;                                                              \
        int *ipiv = malloc(sizeof(int) * n);                                                    \
        T *bt = malloc(sizeof(T) * (size_t)n * nrhs);                                           \
        if (!ipiv || !bt) {                                                                     \
            free(ipiv);                                                                         \
            free(bt);                                                                           \
            return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "linalg", UINT64_MAX,      \
                                  "scratch for a %u x %u solve", n, nrhs);                      \
        }                                                                                       \
        openblas_set_num_threads(1);                                                            \
        GETRF(&nn, &nn, A, &nn, ipiv, &info);                                                   \
        if (info != 0) {                                                                        \
            free(ipiv);                                                                         \
            free(bt);                                                                           \
            return radm_error_set(err, info > 0 ? RADM_ERROR_INCONSISTENT : RADM_ERROR_INVALID_ARGUMENT, \
                                  "", "linalg", UINT64_MAX, "LU factorisation failed (info %d)", info); \
        }                                                                                       \
        for (size_t i = 0; i < n; i++)                                                          \
            for (size_t j = 0; j < nrhs; j++) bt[j * n + i] = B[i * nrhs + j];                  \
        getrs_ctx g = {DBL, nn, (int)nrhs, A, ipiv, bt, 0, PTHREAD_MUTEX_INITIALIZER};          \
        la_run(getrs_block, &g, (nrhs + RADM_LA_BLOCK - 1) / RADM_LA_BLOCK, threads);           \
        for (size_t i = 0; i < n; i++)                                                          \
            for (size_t j = 0; j < nrhs; j++) B[i * nrhs + j] = bt[j * n + i];                  \
        free(ipiv);                                                                             \
        free(bt);                                                                               \
        if (g.info != 0)                                                                        \
            return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "linalg", UINT64_MAX,   \
                                  "LU solve failed (info %d)", g.info);                         \
        return RADM_OK;                                                                         \
    }

RADM_SOLVE_IMPL(radm_la_ssolve, float, sgetrf_, 0)
RADM_SOLVE_IMPL(radm_la_dsolve, double, dgetrf_, 1)
