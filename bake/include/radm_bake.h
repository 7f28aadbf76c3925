/* radm_bake.h: the whole bake from a scene to the transfer, in stages, with
 * options, a resource guard, stage timings and a progress callback. The
 * `radm bake` command is a thin layer on this (plus compression and the
 * container). The library never prints. */
#ifndef RADM_BAKE_H
#define RADM_BAKE_H

#include <stdint.h>
#include "radm_formfactor.h"
#include "radm_linalg.h"
#include "radm_patches.h"
#include "radm_receivers.h"
#include "radm/result.h"
#include "radm_scene.h"
#include "radm_transfer.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Called on the calling thread: stage is one of "voxelise", "form factors",
 * "transfer", "analysis" (and the pipeline's "compress", "verify"); fraction 0..1 within the stage
 * (0 once when it starts, 1 once when it ends, in between where known). */
typedef void (*radm_bake_progress_fn)(void *user, const char *stage, double fraction);

/* Zero-initialised means defaults. */
typedef struct radm_bake_options {
    double voxel_size;        /* metres; 0 = search for target_patches */
    uint32_t target_patches;  /* 0 = the plan's default (radm_bake_plan) */
    uint32_t bounces;         /* 0 or RADM_BOUNCES_INFINITE = infinite ((I - M)^-1 - I); 1..255: M + ... + M^N */
    uint32_t threads;         /* 0 = one per online processor (form factors and BLAS) */
    uint64_t max_memory;      /* bytes; 0 = what the machine has available */
    uint64_t max_bytes;       /* the .radm's bytes at most (radm_bake_file_bytes plans the patches for it, the
                                 pipeline holds the compression to it); 0 = no limit */
    radm_precision precision; /* transfer precision, default float32 */
    int ff_quality;           /* 0/1 default, 2 more quadrature and rays */
    int force_rgb;            /* three channels even for grey scenes */
    int no_analysis;          /* skip spectral radius / truncation */
    uint32_t receivers;       /* fine receivers (radm_receivers.h): cells per voxel edge, 2..8; 0 = none */
    uint32_t receiver_rays;   /* per receiver; 0 = RADM_RECEIVERS_DEFAULT_RAYS */
    radm_bake_progress_fn progress;
    void *progress_user;
    /* Polled between stages and between blocks of form-factor rows; a
     * nonzero return stops the bake with RADM_ERROR_CANCELLED. NULL: never. */
    int (*cancel)(void *user);
    void *cancel_user;
    /* The scene's voxelisations (radm_patch_walk_open), shared by radm_bake_plan_make and radm_bake_run so that the
     * plan's sizes are not voxelised again; NULL: each makes its own. The
     * caller closes it after the bake. */
    radm_patch_walk *walk;
} radm_bake_options;

#define RADM_BAKE_MAX_STAGES 8

typedef struct radm_bake_stage {
    const char *name;   /* static string */
    double seconds;     /* wall clock */
    double cpu_seconds; /* process CPU time (all threads): on a shared machine the
                                   honest measure of work, wall / cpu shows the contention */
    uint64_t peak_rss;  /* bytes, process peak (getrusage) at the stage's end */
} radm_bake_stage;

typedef struct radm_bake_result {
    radm_patch_set patches; /* sorted; the order of F's and T's rows */
    float *F;               /* n x n, reciprocal, rows <= 1; NULL from the distributed
                                   bake, whose F stays spread over the ranks (then
                                   transfer.irradiance is 1 and emitter_ff holds what the
                                   container needs of F) */
    float *emitter_ff;      /* F == NULL: emitter_count x m, the F columns of the matrix's
                                   emitting patches in matrix order (row e: F[index[a]][emitter e]) */
    uint32_t emitter_count;
    radm_ff_stats ff;
    radm_transfer transfer;   /* T per channel, spectral radius, truncation */
    radm_receivers receivers; /* subdiv 0 when none were asked for */
    radm_bake_stage stages[RADM_BAKE_MAX_STAGES];
    int stage_count;
    double seconds_total;
    uint64_t bytes_needed;    /* the guard's estimate */
    uint64_t bytes_available; /* the limit it compared against */
} radm_bake_result;

/* Bytes a bake of n patches, m of which exchange light (m <= n), needs at
 * its peak: F (n x n), T per channel and the transfer's work over m, the
 * pipeline's verify (the CPU runtime's decoded m x m matrix), the analysis'
 * vectors, the patch list, the voxel pieces of the triangles. */
uint64_t radm_bake_bytes(uint32_t n, uint32_t m, uint32_t triangles, int channels, const radm_bake_options *opts);

/* The process's peak resident set so far (getrusage), bytes. */
uint64_t radm_peak_rss(void);

/* Memory this process may use: MemAvailable from /proc/meminfo, else
 * physical pages * page size. */
uint64_t radm_available_memory(void);

/* The guard: RADM_ERROR_TOO_LARGE with the numbers in err when
 * radm_bake_bytes exceeds opts->max_memory (if set) or the available
 * memory; RADM_OK otherwise. Allocates nothing. *needed / *limit filled
 * when not NULL. */
radm_result radm_bake_check(uint32_t n, uint32_t m, uint32_t triangles, int channels, const radm_bake_options *opts,
                            uint64_t *needed, uint64_t *limit, radm_error *err);

/* What a bake of the scene will take, before it runs: the voxel size (given,
 * or the default chosen from the scene), the patch count it gives (counted
 * exactly, by voxelising without materials), the peak memory (the guard's
 * estimate) and the seconds of each stage from a cost model measured on a
 * 2-core machine (docs/BENCHMARKS.md: "Plan"), scaled by the thread count.
 * The default voxel size gives about RADM_BAKE_DEFAULT_PATCHES patches, or
 * fewer when the memory available or RADM_BAKE_TIME_BUDGET seconds of the
 * estimated bake do not allow that many. */
#define RADM_BAKE_DEFAULT_PATCHES 8192u
#define RADM_BAKE_TIME_BUDGET     300.0

typedef struct radm_bake_plan {
    double voxel_size;        /* metres */
    uint32_t patches;         /* exposed voxel faces at that size */
    uint32_t matrix_patches;  /* of those, the faces that see some surface (256 rays each):
                                   the estimate of the patches that exchange light (T is m x m) */
    uint32_t target;          /* what the voxel size was chosen for (0: --voxel given) */
    uint32_t dims[3];         /* grid */
    int channels;             /* 1 or 3 */
    uint32_t bounces;         /* 1..255 or RADM_BOUNCES_INFINITE */
    uint64_t bytes;           /* peak memory estimate */
    uint64_t bytes_available; /* the limit the guard compares against */
    double seconds[6];        /* voxelise, form factors, transfer, analysis, compress, verify */
    double seconds_total;
    double surface_area;  /* m^2, one side */
    float largest_albedo; /* the largest diffuse albedo any point of the scene can have (radm_scene_albedo_max) */
    uint32_t largest_albedo_material; /* its material (UINT32_MAX: no triangles) */
    char largest_albedo_name[64];     /* that material's name */
    double extent[3];                 /* metres */
    const char *reason;               /* why this default: "default", "memory", "time", "voxel", "bytes" */
    uint64_t file_bytes;              /* the .radm's expected bytes (radm_bake_file_bytes) */
    /* the share of the scene's axis-aligned surface that meets the voxels
     * alike (radm_patch_walk_align) at voxel_size; with aligned_from > 0 the
     * plan took voxel_size over aligned_from, the size for the target, whose
     * share was aligned_from_share (0 when it did not) */
    double aligned_share, aligned_from, aligned_from_share;
} radm_bake_plan;

extern const char *const radm_bake_plan_stages[6];

/* The expected bytes of a .radm with n patches, m of them in the matrix
 * (channels 1 or 3), and fine receivers at `receivers` cells a voxel edge
 * (0: none): the patch list, the permutation, the dense part (BC1: half a
 * byte per entry), the sparse part and the row corrections (0.3 byte per
 * entry: 0.23-0.27 measured on the Real scenes), RCVR (450 bytes a patch
 * at 2 cells: 74-454 measured), and 8 KiB for the header, directory, META,
 * PROV and STAT. Without emitter columns (docs/BENCHMARKS.md "Byte
 * budget"). */
uint64_t radm_bake_file_bytes(uint32_t n, uint32_t m, int channels, uint32_t receivers);

radm_result radm_bake_plan_make(const radm_scene *scene, const radm_bake_options *opts, radm_bake_plan *plan,
                                radm_error *err);

/* Runs (guard on the expected N) -> voxelise -> (guard on the real N) ->
 * form factors -> transfer -> analysis. The first guard uses the
 * target count, or the surface area / voxel_size^2, so a hopeless request is
 * refused at once; the second comes before any N^2 allocation. On failure
 * returns the code and fills err; *out keeps what was made so far (stages
 * that ran, the patches) and must still be released with
 * radm_bake_result_free. scene and opts are only read. */
radm_result radm_bake_run(const radm_scene *scene, const radm_bake_options *opts, radm_bake_result *out,
                          radm_error *err);

void radm_bake_result_free(radm_bake_result *r);

#ifdef __cplusplus
}
#endif
#endif
