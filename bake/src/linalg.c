/* The linear-algebra seam on OpenBLAS (cblas) and the LAPACK inside
 * Debian's libopenblas. Row-major in, column-major LAPACK underneath: a
 * row-major A seen column-major is A^T, so getrf factors A^T and getrs with
 * 'T' solves A x = b; the right-hand sides are transposed around the call. */
#include "radm/linalg.h"

#include <cblas.h>
#include <stdlib.h>
#include <string.h>

/* Fortran LAPACK prototypes (declared here: no lapacke dependency). */
void sgetrf_(const int *m, const int *n, float *a, const int *lda, int *ipiv, int *info);
void sgetrs_(const char *trans, const int *n, const int *nrhs, const float *a, const int *lda,
             const int *ipiv, float *b, const int *ldb, int *info);
void dgetrf_(const int *m, const int *n, double *a, const int *lda, int *ipiv, int *info);
void dgetrs_(const char *trans, const int *n, const int *nrhs, const double *a, const int *lda,
             const int *ipiv, double *b, const int *ldb, int *info);

void radm_la_sgemm(uint32_t n, float alpha, const float *A, const float *B, float beta, float *C)
{
    if (!n) return;
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, (int)n, (int)n, (int)n, alpha, A, (int)n,
                B, (int)n, beta, C, (int)n);
}

void radm_la_dgemm(uint32_t n, double alpha, const double *A, const double *B, double beta, double *C)
{
    if (!n) return;
    cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, (int)n, (int)n, (int)n, alpha, A, (int)n,
                B, (int)n, beta, C, (int)n);
}

void radm_la_sgemm_nk(uint32_t n, uint32_t k, const float *A, const float *X, float *Y)
{
    if (!n || !k) return;
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, (int)n, (int)k, (int)n, 1.0f, A, (int)n, X,
                (int)k, 0.0f, Y, (int)k);
}

void radm_la_set_threads(int threads)
{
    if (threads > 0) openblas_set_num_threads(threads);
}

#define RADM_SOLVE_IMPL(NAME, T, GETRF, GETRS)                                                   \
    radm_result NAME(uint32_t n, T *A, uint32_t nrhs, T *B, radm_error *err)                    \
    {                                                                                           \
        if (!n || !nrhs) return RADM_OK;                                                        \
        if (n > 46340u || nrhs > 46340u)                                                        \
            return radm_error_set(err, RADM_ERROR_TOO_LARGE, "", "linalg", UINT64_MAX,          \
                                  "%u x %u is beyond 32-bit LAPACK indexing", n, nrhs);         \
        int nn = (int)n, nr = (int)nrhs, info = 0;                                              \
        int *ipiv = malloc(sizeof(int) * n);                                                    \
        T *bt = malloc(sizeof(T) * (size_t)n * nrhs);                                           \
        if (!ipiv || !bt) {                                                                     \
            free(ipiv);                                                                         \
            free(bt);                                                                           \
            return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "linalg", UINT64_MAX,      \
                                  "scratch for a %u x %u solve", n, nrhs);                      \
        }                                                                                       \
        GETRF(&nn, &nn, A, &nn, ipiv, &info);                                                   \
        if (info != 0) {                                                                        \
            free(ipiv);                                                                         \
            free(bt);                                                                           \
            return radm_error_set(err, info > 0 ? RADM_ERROR_INCONSISTENT : RADM_ERROR_INVALID_ARGUMENT, \
                                  "", "linalg", UINT64_MAX, "LU factorisation failed (info %d)", info); \
        }                                                                                       \
        /* B row-major (n x nrhs) -> column-major (n x nrhs) */                                 \
        for (size_t i = 0; i < n; i++)                                                          \
            for (size_t j = 0; j < nrhs; j++) bt[j * n + i] = B[i * nrhs + j];                  \
        GETRS("T", &nn, &nr, A, &nn, ipiv, bt, &nn, &info);                                     \
        for (size_t i = 0; i < n; i++)                                                          \
            for (size_t j = 0; j < nrhs; j++) B[i * nrhs + j] = bt[j * n + i];                  \
        free(ipiv);                                                                             \
        free(bt);                                                                               \
        if (info != 0)                                                                          \
            return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "linalg", UINT64_MAX,   \
                                  "LU solve failed (info %d)", info);                           \
        return RADM_OK;                                                                         \
    }

RADM_SOLVE_IMPL(radm_la_ssolve, float, sgetrf_, sgetrs_)
RADM_SOLVE_IMPL(radm_la_dsolve, double, dgetrf_, dgetrs_)
