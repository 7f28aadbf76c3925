/* radm_transfer.h: the multi-bounce transfer T per colour channel.
 *
 * M_c = diag(albedo_c) F. For n bounces T_c = M + M^2 + ... + M^n, by a
 * symmetric Horner scheme: reciprocity makes K = A F symmetric (A the patch
 * areas), M = W K with W = diag(albedo / A), and T = W H_n with H_1 = K,
 * H_{k+1} = K + H_k M symmetric, so each of the n - 1 products needs only
 * its lower block triangle (radm_la_sgemm_sym: half a GEMM) and T costs
 * (n - 1) n^3 flops per channel instead of 2 (n - 1) n^3. For infinite bounces
 * T_c = (I - M)^-1 - I = (I - M)^-1 M through its symmetric form: with
 * Kh = A^1/2 F A^-1/2 (symmetric by reciprocity) and P = diag(albedo_c),
 * S = P^1/2 Kh P^1/2 and T = C ((I - S)^-1 - I) C^-1 (C = A^-1/2 P^1/2), so
 * one in-place Cholesky inverse of I - S (N^3 flops, positive definite when
 * the series converges) replaces the LU of I - M with M as N right-hand
 * sides (8/3 N^3 flops and a second matrix; still there, force_lu, and the
 * fallback when over a quarter of the patches reflect nothing in a
 * channel). A series that does not converge (spectral radius 1: albedo 1 in
 * a closed room) is refused. At run time B = D + T D. When every albedo is
 * grey one channel is computed and stored. T covers the patches that
 * exchange light (radm_transfer_select) alone.
 *
 * Precision: RADM_PRECISION_FLOAT32 by default (tests measure its error
 * against the float64 reference: below 1e-3 relative on the albedo-0.99
 * closed box), RADM_PRECISION_FLOAT64 on request. Everything goes through
 * radm_linalg.h. */
#ifndef RADM_TRANSFER_H
#define RADM_TRANSFER_H

#include <stdint.h>
#include "radm/container.h" /* RADM_BOUNCES_INFINITE */
#include "radm_linalg.h"
#include "radm_patches.h"
#include "radm/result.h"

#ifdef __cplusplus
extern "C" {
#endif

#define RADM_TRUNCATION_WARN 0.05 /* callers warn when truncation is above this */

typedef struct radm_transfer_options {
    uint32_t bounces;         /* 1..255, or RADM_BOUNCES_INFINITE ((I - M)^-1 - I); 0 = default: infinite */
    radm_precision precision; /* default float32 */
    uint32_t threads;         /* pthreads for the products (0 = one per online processor); bytes do not depend on it */
    int force_rgb;            /* 1: three channels even when all albedos are grey */
    void (*progress)(void *user, double fraction); /* after each channel; may be NULL */
    void *progress_user;
    int force_lu;    /* 1: infinite bounces by LU with N right-hand sides (the
                                  method before the symmetric one; for tests and benchmarks) */
    int no_analysis; /* 1: skip spectral radius and truncation (call
                                  radm_transfer_analyse yourself, e.g. to time it apart) */
} radm_transfer_options;

typedef struct radm_transfer {
    uint32_t n;             /* patches */
    uint32_t m;             /* patches that exchange light (radm_transfer_select) */
    uint32_t *index;        /* m: the patch of each matrix row and column */
    int channels;           /* 1 (grey) or 3 */
    uint32_t bounces;       /* as computed (RADM_BOUNCES_INFINITE for infinite) */
    float *T[3];            /* m x m row-major each, over index; T[1], T[2] NULL when
                                   channels == 1. The other patches' rows and columns of
                                   T are 0 or meet only D = 0 */
    int irradiance;         /* 1: T[c] holds G_c = T_c / albedo_c already (the file's
                                   irradiance form, as the distributed bake computes it) */
    double spectral_radius; /* max over channels of rho(M_c) */
    double channel_radius[3];
    double truncation;        /* share of the infinite-bounce indirect energy left out; 0 for inf */
    int truncation_estimated; /* 1 when the measured series did not converge and the tail was
                                   extrapolated geometrically with the spectral radius */
    int truncation_uniform_d; /* 1 when measured with D = 1 (the scene emits nothing) */
} radm_transfer;

/* The patches that exchange light: they reflect (albedo > 0 in some
 * channel) or emit, and see some surface (a non-zero row of F). Writes
 * their indices to index (n entries of room) in patch order; returns how
 * many. T is computed over them alone: the others' rows of T are 0 (they
 * reflect nothing or receive nothing) and their columns meet only a direct
 * light of 0 (they neither emit nor reflect, or no one sees them). */
uint32_t radm_transfer_select(const float *F, const radm_patch_set *set, uint32_t *index);

/* Bytes the transfer needs at its peak for n patches (T plus temporaries). */
uint64_t radm_transfer_bytes(uint32_t n, int channels, const radm_transfer_options *opts);

/* Computes T from F (n x n, as radm_formfactor_compute leaves it) and the
 * patch albedos; also the spectral radius and the truncation (see
 * radm_transfer_analyse). *out is zeroed on failure. */
radm_result radm_transfer_compute(const float *F, const radm_patch_set *set, const radm_transfer_options *opts,
                                  radm_transfer *out, radm_error *err);

/* The spectral radius of M_c and the truncation of `bounces` bounces,
 * measured: with D = the patches' emission (or 1 where nothing emits),
 * truncation = sum_c ||sum_{k>n} M_c^k D_c||_1 / sum_c ||sum_{k>=1} M_c^k D_c||_1
 * by repeated products with F until the terms fall below 1e-6 of the sum
 * (2000 at most; then the rest is extrapolated as a geometric series with
 * rho and *estimated is set). Works from F alone: no N^2 temporaries. */
radm_result radm_transfer_analyse(const float *F, const radm_patch_set *set, int channels, uint32_t bounces,
                                  uint32_t threads, double radius[3], double *spectral_radius, double *truncation,
                                  int *estimated, int *uniform_d, radm_error *err);

/* The spectral radius of M_c = diag(albedo_c) F per channel (lam[c]) by
 * Lanczos on its symmetric form, as radm_transfer_analyse measures it, with
 * the products Y = F X (X and Y: n x cols row-major, n = set->count) left
 * to mul: the distributed bake passes its own. Returns 1 when done, 0 when
 * a patch has no area (no symmetric form), -1 when out of memory. */
typedef void (*radm_transfer_matvec)(void *user, uint32_t cols, const float *X, float *Y);
int radm_transfer_radius_lanczos(const radm_patch_set *set, int channels, radm_transfer_matvec mul, void *user,
                                 double lam[3]);

/* radm_transfer_analyse with the products Y = F X left to mul (see
 * radm_transfer_radius_lanczos): the distributed bake's, over the patches
 * that exchange light (the same figures: the others' rows of M are 0). */
radm_result radm_transfer_analyse_by(const radm_patch_set *set, int channels, uint32_t bounces,
                                     radm_transfer_matvec mul, void *user, double radius[3], double *spectral_radius,
                                     double *truncation, int *estimated, int *uniform_d, radm_error *err);

/* RADM_ERROR_INCONSISTENT ("the bounces do not converge") when an
 * infinite series with this spectral radius is refused (above 1 - 1e-5). */
radm_result radm_transfer_converges(double spectral_radius, radm_error *err);

/* B = D + T D for one patch vector per channel (D and B: n x 3, float64
 * accumulation; a grey transfer applies T[0] to all three channels). */
void radm_transfer_apply(const radm_transfer *t, const float *D, double *B);

/* The first bounce of the patches' own emission, exactly (no matrix
 * compression): D_c = diag(albedo_c) F E_c, n x 3 doubles. For the
 * mission's way (b) the runtime then evaluates B = E + D + T D, with D here
 * plus the punctual lights' direct light (computed by the caller). */
void radm_transfer_direct_emission(const float *F, const radm_patch_set *set, double *D);

void radm_transfer_free(radm_transfer *t);

#ifdef __cplusplus
}
#endif
#endif
