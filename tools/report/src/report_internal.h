/* report_internal.h: what the report's runner hands its writer (internal to
 * radm_report). */
#ifndef RADM_REPORT_INTERNAL_H
#define RADM_REPORT_INTERNAL_H

#include "radm_report.h"
#include "radm_common.h" /* radm_monotonic_seconds */

typedef struct radm_report_images {
    uint32_t width, height;
    const float *reference; /* path-traced */
    const float *method;    /* the headline compressed row's render (NULL: none) */
    const float *classical; /* the classical K-bounce row's render (NULL: none) */
    const char *method_name, *classical_name;
    double method_error, classical_error;
} radm_report_images;

/* Writes report.md, results.csv, the plots and images.png into out_dir. */
radm_result radm_report_write(const radm_report *rep, const radm_report_options *opts, const radm_report_images *img,
                              const char *out_dir, radm_error *err);

/* The matrix figure: T (channels arrays, m x m row-major over the
 * transfer's rows) drawn in storage order (storage s is T's row
 * row_of_storage[s]), log-scaled over six decades below its largest entry,
 * at most 384 pixels a side (a pixel: the largest entry it covers). stats:
 * the largest entry and the mean |log10| step between horizontally adjacent
 * non-zero entries in storage order (what the reordering lowers). */
typedef struct radm_report_matrix_stats {
    double vmax;
    double neighbour_decades;
} radm_report_matrix_stats;

radm_result radm_report_matrix_figure(const char *path, const char *title, const float *const *T, int channels,
                                      uint32_t m, const uint32_t *row_of_storage, radm_report_matrix_stats *stats,
                                      radm_error *err);

/* Memory and speed side by side: bytes a frame reads and CPU ms per frame
 * per method at three bounces (BC1 once per order), as bars. */
radm_result radm_report_memory_speed_figure(const char *path, const radm_report *rep, radm_error *err);

/* Relative RMS of a against b over count values: sqrt(sum (a-b)^2 / sum b^2). */
double radm_report_rel_rms(const float *a, const double *b, size_t count);

/* Median of v[0..n) (sorts v). */
double radm_report_median(double *v, int n);


#endif
