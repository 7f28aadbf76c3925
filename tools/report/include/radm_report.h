/* radm_report.h: the error-against-run-time report (internal to the tools;
 * not installed): every method and variant on one scene, each with its bytes,
 * bake seconds, milliseconds per frame and errors, written as DIR/report.md,
 * DIR/results.csv and PNG figures.
 *
 * Methods (rows):
 *   classical  float32 F, k = 1..K Jacobi bounces per frame (radm_classical.h),
 *              on the CPU (OpenBLAS) and on GL;
 *   float32    the uncompressed transfer T (3 bounces and infinite), B = E + D + T D
 *              by OpenBLAS sgemv per channel;
 *   log8       the 8-bit log code of each dense entry (no BC1), decoded through
 *              the file's 256-entry table, plus the sparse part (CPU kernel);
 *   bc1        the .radm as `radm bake` writes it, for each order (none, spatial,
 *              similarity), with and without the sparse part, 3 bounces and
 *              infinite, through the CPU runtime and the GL runtime.
 * Errors: against the exact float64 patch solution (relative RMS over patches
 * and channels, radiosity including emission), and the image error of a render
 * of each row's radiosity against the path-traced reference (relative RMS over
 * pixels), with the reference's own noise from its two-seed estimate.
 *
 * Every bake goes through radm_pipeline_run (tools/radm_pipeline.h), once per
 * (bounces, order, sparse) variant; float32, log8 and classical reuse the
 * first bake of their bounce count. The library writes files, never prints;
 * progress goes through the callback. */
#ifndef RADM_REPORT_H
#define RADM_REPORT_H

#include <stdint.h>
#include "radm/result.h"

#ifdef __cplusplus
extern "C" {
#endif

struct radm_scene;

typedef struct radm_report_options {
    uint32_t patches;       /* target patch count; 0: 1000 */
    uint32_t spp;           /* path-traced reference samples per pixel; 0: 2048 */
    uint32_t width, height; /* image size; 0: 160 x 160 */
    int frames;             /* timed frames per row (median); 0: 9 */
    int classical_max;      /* classical at 1..K bounces; 0: 3 */
    int quick;              /* spatial order only (with and without sparse) */
    int no_gl;              /* skip the GL rows even when a context can be made */
    uint32_t threads;       /* 0: one per online processor (at most 64) */
    const char *scene_path; /* for the report text */
    const char *command;    /* the command line that made it, for the report text */
    void (*progress)(void *user, const char *what);
    void *progress_user;
} radm_report_options;

typedef struct radm_report_row {
    char method[16];     /* classical, float32, log8, bc1 */
    char backend[8];     /* cpu, gl */
    int bounces;         /* k, or -1 for infinite */
    char order[16];      /* none, spatial, similarity, or "-" */
    char sparse[8];      /* auto, none, or "-" */
    char label[32];      /* short name for the plots */
    uint64_t bytes;      /* the matrix data a frame reads */
    double bake_seconds; /* wall seconds to make that data */
    double ms_per_frame; /* median */
    double rel_rms_vs_exact;
    double max_rel_vs_exact;         /* worst patch with |B| > 1e-3 max |B| */
    double rel_rms_vs_reference;     /* image, over the pixels that see no emitter; NaN: no image */
    double rel_rms_vs_reference_all; /* image, over all pixels (emitter edges included) */
    double transfer_rel_fro;         /* decoded vs uncompressed T (bc1, log8); NaN otherwise */
} radm_report_row;

typedef struct radm_report {
    radm_report_row *rows;
    uint32_t row_count;
    uint32_t n, m; /* patches, patches in the matrix */
    uint32_t channels;
    double spectral_radius, truncation3;
    uint32_t spp, width, height;
    double reference_noise;         /* rel. RMS noise of the reference image */
    double reference_noise_surface; /* over pixels that see no emitter */
    double reference_seconds;
    double image_floor;      /* image error of the exact patch solution (surfaces) */
    uint32_t emitter_pixels; /* pixels left out of the surface image errors */
    double gl_cpu_max_diff;  /* largest rel. difference GL vs CPU runtime */
    char gl_renderer[128];   /* "" when no GL */
    char machine[256];
    double seconds;
    /* The matrix figures (matrix_ORDER.png): mean |log10| step between
     * horizontally adjacent non-zero entries in storage order, by order
     * (patch order, spatial, similarity); NaN where not drawn. */
    double neighbour_decades[3];
} radm_report;

/* Runs every row on scene (loaded from opts->scene_path) and writes
 * out_dir/report.md, results.csv, error_vs_time.png, error_vs_bytes.png,
 * image_error_vs_time.png, images.png, memory_speed.png, matrix_none.png,
 * matrix_spatial.png (and matrix_similarity.png without quick),
 * reference.exr and the row images' PNGs. out_dir must exist. *rep is filled (free with radm_report_free,
 * also after a failure). */
radm_result radm_report_run(const struct radm_scene *scene, const radm_report_options *opts, const char *out_dir,
                            radm_report *rep, radm_error *err);

void radm_report_free(radm_report *rep);

#ifdef __cplusplus
}
#endif
#endif
