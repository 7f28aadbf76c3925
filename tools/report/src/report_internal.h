/* report_internal.h: what the report's runner hands its writer (internal to
 * radm_report). */
#ifndef RADM_REPORT_INTERNAL_H
#define RADM_REPORT_INTERNAL_H

#include "radm/report.h"

typedef struct radm_report_images {
    uint32_t width, height;
    const float *reference;   /* path-traced */
    const float *method;      /* the headline compressed row's render (NULL: none) */
    const float *classical;   /* the classical K-bounce row's render (NULL: none) */
    const char *method_name, *classical_name;
    double method_error, classical_error;
} radm_report_images;

/* Writes report.md, results.csv, the plots and images.png into out_dir. */
radm_result radm_report_write(const radm_report *rep, const radm_report_options *opts,
                              const radm_report_images *img, const char *out_dir,
                              radm_error *err);

/* Relative RMS of a against b over count values: sqrt(sum (a-b)^2 / sum b^2). */
double radm_report_rel_rms(const float *a, const double *b, size_t count);

/* Median of v[0..n) (sorts v). */
double radm_report_median(double *v, int n);

/* Monotonic seconds. */
double radm_report_now(void);

#endif
