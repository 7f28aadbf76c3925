/* radm_parallel.h: the one fan-out of the bake and the tools (header-only,
 * never installed).
 *
 *     radm_parallel_for(fn, ctx, count, threads);
 *
 * runs fn(ctx, t) for every task t in 0 .. count - 1 on `threads` threads
 * (0: one per online processor, radm_threads_resolve; never more than count
 * or RADM_PARALLEL_MAX), the caller's among them, each task handed out once
 * from a shared counter. Tasks write disjoint results, so what they make does
 * not depend on the thread count or the order (the project's determinism
 * rule). A thread that cannot be started leaves its share to the others.
 *
 * radm_parallel_for_ticked also calls tick(ctx, done) on the caller's thread
 * after each task it ran (done: the tasks finished so far, by any thread): a
 * progress report; a nonzero return stops handing out tasks (those running
 * finish) and the call returns 1 (cancelled), else 0.
 *
 * Not for the CPU runtime's pool (runtime/src/runtime.c: workers that live
 * across frames, so a frame does not pay for starting threads) nor the
 * memory-floor benchmark's (tools/radm/cmd_bench.c: workers released
 * together by a barrier, so the timing measures memory, not thread start). */
#ifndef RADM_PARALLEL_H
#define RADM_PARALLEL_H

#include <pthread.h>
#include <stdatomic.h>
#include <stdint.h>

#include "radm_common.h"

#define RADM_PARALLEL_MAX 256u

typedef struct radm_parallel_job_ {
    void (*fn)(void *ctx, uint32_t task);
    void *ctx;
    uint32_t count;
    atomic_uint next, done;
    atomic_int stop;
} radm_parallel_job_;

/* The next task into *task; 0 when none is left or the job was stopped. */
static inline int radm_parallel_take_(radm_parallel_job_ *j, uint32_t *task)
{
    if (atomic_load_explicit(&j->stop, memory_order_relaxed)) return 0;
    const uint32_t t = atomic_fetch_add_explicit(&j->next, 1u, memory_order_relaxed);
    if (t >= j->count) return 0;
    *task = t;
    return 1;
}

static inline void *radm_parallel_worker_(void *arg)
{
    radm_parallel_job_ *j = arg;
    uint32_t t;
    while (radm_parallel_take_(j, &t)) {
        j->fn(j->ctx, t);
        atomic_fetch_add_explicit(&j->done, 1u, memory_order_release);
    }
    return NULL;
}

static inline int radm_parallel_for_ticked(void (*fn)(void *ctx, uint32_t task), void *ctx, uint32_t count,
                                           uint32_t threads, int (*tick)(void *ctx, uint32_t done))
{
    threads = radm_threads_resolve(threads);
    if (threads > count) threads = count;
    if (threads > RADM_PARALLEL_MAX) threads = RADM_PARALLEL_MAX;
    radm_parallel_job_ j;
    j.fn = fn;
    j.ctx = ctx;
    j.count = count;
    atomic_init(&j.next, 0u);
    atomic_init(&j.done, 0u);
    atomic_init(&j.stop, 0);
    pthread_t tid[RADM_PARALLEL_MAX];
    uint32_t started = 0;
    for (uint32_t k = 1; k < threads; k++)
        if (pthread_create(&tid[started], NULL, radm_parallel_worker_, &j) == 0) started++;
    uint32_t t;
    while (radm_parallel_take_(&j, &t)) {
        fn(ctx, t);
        const uint32_t done = atomic_fetch_add_explicit(&j.done, 1u, memory_order_acq_rel) + 1u;
        if (tick && tick(ctx, done)) atomic_store(&j.stop, 1);
    }
    for (uint32_t k = 0; k < started; k++) pthread_join(tid[k], NULL);
    return atomic_load(&j.stop);
}

static inline void radm_parallel_for(void (*fn)(void *ctx, uint32_t task), void *ctx, uint32_t count, uint32_t threads)
{
    (void)radm_parallel_for_ticked(fn, ctx, count, threads, NULL);
}

#endif
