/* radm_linalg.h: the one linear-algebra seam of the bake.
 *
 * Every dense product and factorisation of the transfer and the reference
 * solver goes through these calls (OpenBLAS and its LAPACK today), so a later
 * distributed build can swap in ScaLAPACK behind the same signatures. All
 * matrices are square n x n, row-major, contiguous.
 *
 * Determinism: the work is cut into a FIXED set of blocks (independent of the
 * thread count), each computed by a single-threaded BLAS/LAPACK call, and the
 * blocks are spread over `threads` pthreads. The bytes of every result are
 * therefore the same for any thread count (OpenBLAS's own threading is not:
 * it changes the summation order with the thread count). */
#ifndef RADM_LINALG_H
#define RADM_LINALG_H

#include <stdint.h>
#include "radm/result.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum radm_precision {
    RADM_PRECISION_FLOAT32 = 0, /* products and LU in float32 (default; error measured by the tests) */
    RADM_PRECISION_FLOAT64 = 1  /* products and LU in float64, T rounded to float32 at the end */
} radm_precision;

/* C = alpha * A * B + beta * C (n x n), `threads` pthreads (0 = one per online processor). */
void radm_la_sgemm(uint32_t n, float alpha, const float *A, const float *B, float beta, float *C, uint32_t threads);
void radm_la_dgemm(uint32_t n, double alpha, const double *A, const double *B, double beta, double *C,
                   uint32_t threads);

/* C = C0 + A * B for products the caller knows to be symmetric (as
 * K + H (W K) with K, H symmetric and W diagonal): only the lower block
 * triangle is multiplied and mirrored, half the flops of a GEMM, and C comes
 * out exactly symmetric. C0 may equal neither A, B nor C. */
void radm_la_sgemm_sym(uint32_t n, const float *A, const float *B, const float *C0, float *C, uint32_t threads);

/* Y = A * X with X and Y n x k row-major (k small: several vectors at once). */
void radm_la_sgemm_nk(uint32_t n, uint32_t k, const float *A, const float *X, float *Y, uint32_t threads);

/* Solves A X = B in place by LU with partial pivoting (getrf, then getrs on
 * fixed blocks of right-hand sides in parallel): A (n x n) is overwritten by
 * its factors, B (n x nrhs, row-major) by X. RADM_ERROR_INCONSISTENT when A is
 * singular, RADM_ERROR_OUT_OF_MEMORY when scratch cannot be allocated. */
radm_result radm_la_ssolve(uint32_t n, float *A, uint32_t nrhs, float *B, uint32_t threads, radm_error *err);
radm_result radm_la_dsolve(uint32_t n, double *A, uint32_t nrhs, double *B, uint32_t threads, radm_error *err);

/* Overwrites the symmetric positive definite A (n x n; only its lower
 * triangle is read) by its inverse, full and exactly symmetric: blocked
 * Cholesky, triangular inverse and X^T X in place, N^3 flops and no second
 * n x n matrix (scratch: n x 256 floats). RADM_ERROR_INCONSISTENT when A is
 * not positive definite; *bad_row (may be NULL) is then the failing pivot. */
radm_result radm_la_sinverse_spd(uint32_t n, float *A, uint32_t threads, uint32_t *bad_row, radm_error *err);

#ifdef __cplusplus
}
#endif
#endif
