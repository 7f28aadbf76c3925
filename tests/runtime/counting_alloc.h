/* counting_alloc.h: a radm_allocator for the tests that counts what it
 * hands out and can fail its k-th call (fail_at >= 0), so that a test can
 * check every block comes back and that each allocation failing in turn
 * leaks nothing. Header-only, for the runtime tests. */
#ifndef RADM_TEST_COUNTING_ALLOC_H
#define RADM_TEST_COUNTING_ALLOC_H

#include <stdlib.h>

typedef struct counting {
    long live, calls, fail_at; /* fail_at < 0: never fail */
} counting;

static void *count_alloc(void *user, size_t size)
{
    counting *c = user;
    if (c->fail_at >= 0 && c->calls++ == c->fail_at) return NULL;
    if (c->fail_at < 0) c->calls++;
    c->live++;
    return malloc(size);
}

static void count_release(void *user, void *ptr)
{
    counting *c = user;
    c->live--;
    free(ptr);
}

#endif
