#include "progress.h"
#include "cli.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>
#include "radm_common.h" /* radm_monotonic_seconds */

void radm_progress_begin(radm_progress *p, const char *stage, uint64_t total, int quiet)
{
    p->prefix = NULL; /* callers may set it after begin */
    p->stage = stage;
    p->quiet = quiet;
    p->tty = isatty(2);
    p->start = p->last = radm_monotonic_seconds();
    p->total = total ? total : 1;
}

void radm_progress_update(radm_progress *p, uint64_t done)
{
    if (p->quiet || !p->tty) return;
    double now = radm_monotonic_seconds();
    if (now - p->last < 0.25) return;
    p->last = now;
    double frac = (double)done / (double)p->total;
    double elapsed = now - p->start;
    if (elapsed < 1.0) return; /* stages under a second stay silent */
    double eta = frac > 0 ? elapsed * (1.0 - frac) / frac : 0.0;
    fprintf(stderr, "\r%s%s%s: %3.0f%% (ETA %.0f s)   ", p->prefix ? p->prefix : "", p->prefix ? ": " : "", p->stage,
            100.0 * frac, eta);
}

void radm_progress_end(radm_progress *p)
{
    if (p->quiet) return;
    double elapsed = radm_monotonic_seconds() - p->start;
    if (elapsed < 0.1) {
        if (p->tty && elapsed >= 1.0) fputc('\n', stderr);
        return;
    }
    fprintf(stderr, "%s%s%s%s: done in %.1f s%s\n", p->tty ? "\r" : "", p->prefix ? p->prefix : "",
            p->prefix ? ": " : "", p->stage, elapsed, p->tty ? "          " : "");
}

void radm_progress_mt_begin(radm_progress_mt *m, const char *stage, uint64_t total, int quiet)
{
    pthread_mutex_t *lock = malloc(sizeof *lock);
    if (lock) pthread_mutex_init(lock, NULL);
    m->lock = lock;
    radm_progress_begin(&m->p, stage, total, quiet);
}

void radm_progress_mt_update(void *user, uint64_t done, uint64_t total)
{
    (void)total;
    radm_progress_mt *m = user;
    if (!m->lock) return; /* no lock, no reports from threads */
    pthread_mutex_lock(m->lock);
    radm_progress_update(&m->p, done);
    pthread_mutex_unlock(m->lock);
}

void radm_progress_mt_end(radm_progress_mt *m)
{
    radm_progress_end(&m->p);
    if (m->lock) {
        pthread_mutex_destroy(m->lock);
        free(m->lock);
        m->lock = NULL;
    }
}
