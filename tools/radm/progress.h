/* progress.h: "stage: 42% (ETA 3 s)" on stderr, only when stderr is a
 * terminal and not --quiet; rate-limited so it costs nothing in hot loops. */
#ifndef RADM_PROGRESS_H
#define RADM_PROGRESS_H

#include <stdint.h>

typedef struct radm_progress {
    const char *stage;
    int enabled;
    double start, last;
    uint64_t total;
} radm_progress;

void radm_progress_begin(radm_progress *p, const char *stage, uint64_t total, int quiet);
void radm_progress_update(radm_progress *p, uint64_t done);
void radm_progress_end(radm_progress *p);

#endif
