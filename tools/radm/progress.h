/* progress.h: what long work says on stderr while it runs (not with
 * --quiet). On a terminal, "stage: 42% (ETA 3 s)" rewritten in place,
 * rate-limited so it costs nothing in hot loops, then "stage: done in 3.1 s";
 * elsewhere (a log, CI) only that last line, one per stage, so a redirected
 * bake still shows where the time went. Stages under a tenth of a second
 * print nothing. */
#ifndef RADM_PROGRESS_H
#define RADM_PROGRESS_H

#include <stdint.h>

typedef struct radm_progress {
    const char *prefix; /* "radm bake" etc.; NULL: none */
    const char *stage;
    int quiet, tty;
    double start, last;
    uint64_t total;
} radm_progress;

void radm_progress_begin(radm_progress *p, const char *stage, uint64_t total, int quiet);
void radm_progress_update(radm_progress *p, uint64_t done);
void radm_progress_end(radm_progress *p);

/* The same for work that reports from several threads (the path tracer's
 * rows): radm_progress_mt_update has the shape of its progress callback. */
typedef struct radm_progress_mt {
    void *lock; /* a pthread_mutex_t, allocated by begin */
    radm_progress p;
} radm_progress_mt;

void radm_progress_mt_begin(radm_progress_mt *m, const char *stage, uint64_t total, int quiet);
void radm_progress_mt_update(void *m, uint64_t done, uint64_t total);
void radm_progress_mt_end(radm_progress_mt *m);

#endif
