/* radm_pipeline.h: the bake as a library, scene in, .radm bytes and figures
 * out: one call, radm_pipeline_run, as `radm bake`, `radm report` and
 * `radm demo` run it, for a content pipeline to link without the command
 * line. It runs the voxel model, form factors and transfer (radm_bake.h),
 * chooses the patches that take part in the matrix, reorders and
 * compresses it (radm_compress.h), adds the emitter columns, writes the
 * container (formats/radm) and measures the error figures of docs/CLI.md
 * through the real CPU runtime (runtime/). Progress and cancellation come
 * through the callbacks of radm_bake_options; the library never prints.
 *
 * Which patches are in the matrix: a patch has a row and a column of T when
 * it can exchange light: its form-factor row is not all zero (it sees some
 * surface), and it reflects (albedo > 0 in some channel) or emits. The rest
 * (albedo-0 surfaces, enclosed pieces such as the floor under a block) stay
 * in the patch list, so lookups and shadows still see them, but cost no
 * matrix bytes. */
#ifndef RADM_PIPELINE_H
#define RADM_PIPELINE_H

#include <stddef.h>
#include <stdint.h>

#include "radm_bake.h"
#include "radm_compress.h"
#include "radm/container.h"
#include "radm/result.h"
#include "radm/runtime.h"
#include "radm_scene.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct radm_pipeline_options {
    radm_bake_options bake;         /* voxel size / patch target, bounces, threads, memory */
    radm_compress_options compress; /* split, threshold, log range, encoder, decoder, tiles */
    radm_order order;               /* storage order (0: spatial) */
    radm_feed feed;                 /* 0: RADM_FEED_DIRECT (measured better: docs/BENCHMARKS.md) */
    int skip_exact;                 /* 1: no float64 exact solution (saves O(n^3)) */
    const char *options_text;       /* recorded in PROV (NULL: none) */
    const char *tool_version;       /* recorded in PROV (NULL: no PROV section) */
    uint8_t scene_hash[32];         /* SHA-256 of the input file, for PROV */
} radm_pipeline_options;

typedef struct radm_pipeline_errors {
    double transfer_rel_fro;      /* ||Td - T||_F / ||T||_F, decoded vs uncompressed */
    double radiosity_rel_rms;     /* runtime's B (decoded T) vs B with the uncompressed T,
                                   relative RMS over patches and channels, scene's lights */
    double radiosity_max_rel;     /* worst patch (|B| > 1e-3 max |B|), same comparison */
    double radiosity_max_rel_lit; /* worst patch among those with |B| >= 1% of the mean |B| */
    double exact_rel_rms;         /* runtime's B vs the exact float64 infinite-bounce solution */
    double exact_max_rel;
    double uncompressed_exact_rel_rms; /* B with the uncompressed T (truncation only) vs exact */
    double exact_residual;             /* relative residual of the exact solution: 0 from the float64
                                   LU (finite bounces), the last refinement step's for inf */
} radm_pipeline_errors;

typedef struct radm_pipeline_result {
    radm_bake_result bake; /* patches, F, T (patch order, all n patches) */
    radm_compressed comp;  /* the dense and sparse parts (storage order over M) */
    uint32_t n;            /* patches */
    uint32_t m;            /* patches in the matrix */
    uint32_t channels;
    uint32_t emitters; /* emitter columns written */
    uint8_t *file;     /* the .radm bytes (malloc'd) */
    size_t file_size;
    radm_pipeline_errors error;
    float *direct;         /* n x 3: D of the scene's own lights (patch order) */
    float *radiosity;      /* n x 3: what the runtime computes from it */
    double seconds_matrix; /* choosing the in-matrix patches, copying T */
    double seconds_order;
    double seconds_compress;
    double seconds_write;  /* container serialisation (both passes) */
    double seconds_verify; /* runtime + error figures + exact solution */
} radm_pipeline_result;

/* Runs the whole bake. On failure returns the code with err filled; *r may
 * hold partial results (free it with radm_pipeline_result_free either way). */
radm_result radm_pipeline_run(const radm_scene *scene, const radm_pipeline_options *opts, radm_pipeline_result *r,
                              radm_error *err);

/* What follows the bake: the same as radm_pipeline_run after r->bake has
 * been filled by radm_bake_run or by the distributed bake (radm_distributed.h,
 * which leaves F NULL, G in the transfer and the emitter columns beside it;
 * without F the exact solution is skipped). */
radm_result radm_pipeline_finish(const radm_scene *scene, const radm_pipeline_options *opts, radm_pipeline_result *r,
                                 radm_error *err);

/* The storage order of the m matrix patches (sub: matrix index -> patch):
 * radm_reorder over their centres and axes (T only for
 * RADM_ORDER_SIMILARITY; may be NULL otherwise). perm_sub[s] = matrix index. */
radm_result radm_pipeline_order(const radm_patch_set *set, const uint32_t *sub, uint32_t m, radm_order order,
                                const float *const *T, uint32_t channels, uint32_t *perm_sub, radm_error *err);

/* A matrix radm_pipeline_finish_compressed does not hold (the distributed
 * bake's, spread over the ranks): apply gives acc[3 a + c] = sum_b G_c(a, b)
 * x[3 index[b] + c] for every matrix row a (x: n x 3, patch order; a grey
 * matrix applies G_0 to every channel). */
typedef struct radm_pipeline_matrix {
    radm_result (*apply)(void *user, const float *x, double *acc, radm_error *err);
    void *user;
} radm_pipeline_matrix;

/* radm_pipeline_finish when r->comp has been made already (its perm over
 * the matrix indices) and the matrix is reached through mx: the container
 * and the verify; transfer_rel_fro is r->comp.rows_rel_fro. */
radm_result radm_pipeline_finish_compressed(const radm_scene *scene, const radm_pipeline_options *opts,
                                            radm_pipeline_result *r, const radm_pipeline_matrix *mx, radm_error *err);

void radm_pipeline_result_free(radm_pipeline_result *r);

/* The container's patch records (patch order, malloc'd; NULL when out of
 * memory) from the bake's patches; in_matrix (per patch, may be NULL: none)
 * sets RADM_PATCH_IN_MATRIX. */
radm_patch *radm_pipeline_container_patches(const radm_patch_set *set, const uint8_t *in_matrix);

/* The compression's sender weights (radm_compress_options.sender_weight)
 * and row feeds (row_feed): for each of the m matrix patches (sub: matrix
 * index -> patch) the norm over channels of albedo x the irradiance the
 * scene's own punctual lights give it, in two feeds: feeds[0..m) on the
 * real triangles (mean over its surface samples, shadowed by the
 * triangles), feeds[m..2m) as the runtime's helper computes it
 * (radm_direct_compute: the patch's point, the face's normal, shadows
 * through the occupied voxels). weight is each patch's larger share of the
 * two plus RADM_SENDER_FLOOR x the mean, so that a sender those lights leave
 * dark still counts. emit_irr (m x 3, or NULL) is the irradiance the
 * emissive patches give each matrix patch (F times their exitance, as the
 * file's emitter columns give it), added to both feeds. feeds may be NULL.
 * *any = 0 (weights all 0: use none) when the scene has no punctual light
 * and no emitter irradiance, or they light no patch. Deterministic (one
 * thread). */
#define RADM_SENDER_FLOOR 0.05
radm_result radm_pipeline_sender_weights(const radm_scene *scene, const radm_patch_set *set, const uint32_t *sub,
                                         uint32_t m, const float *emit_irr, float *weight, float *feeds, int *any,
                                         radm_error *err);

/* *out (m x 3 floats in matrix order, the caller frees; NULL when no matrix
 * patch emits): the irradiance the emissive matrix patches give each matrix
 * patch, F[receiver][emitter] x exitance summed in matrix order, as the
 * runtime's direct light takes it from the file's emitter columns. From F
 * (n x n, patch order) or, when F is NULL, from emitter_ff (one row of m per
 * emitter in matrix order, the distributed bake's emitter columns). */
radm_result radm_pipeline_emitter_irradiance(const radm_patch_set *set, const uint32_t *sub, uint32_t m, const float *F,
                                             uint32_t n, const float *emitter_ff, float **out, radm_error *err);

/* co->sender_weight and co->row_feed from radm_pipeline_sender_weights
 * unless the caller gave sender weights (or the scene's lights give none);
 * *owned is what the caller frees after the compression (NULL when nothing
 * was made). */
radm_result radm_pipeline_default_sender_weights(const radm_scene *scene, const radm_patch_set *set,
                                                 const uint32_t *sub, uint32_t m, const float *emit_irr,
                                                 radm_compress_options *co, float **owned, radm_error *err);

#ifdef __cplusplus
}
#endif
#endif
