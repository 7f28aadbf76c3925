/* The container library's own allocations through the caller's
 * radm_allocator (NULL, or one with neither function: libc). Internal. */
#ifndef RADM_FORMATS_RADM_ALLOC_H
#define RADM_FORMATS_RADM_ALLOC_H

#include <stdlib.h>

#include "radm/container.h"

/* Both functions or neither (what every *_with entry point checks). */
static inline int radm_c_allocator_ok_(const radm_allocator *al)
{
    return !al || (al->alloc == NULL) == (al->release == NULL);
}

/* size bytes (at least 1, so that 0 is not a failure). */
static inline void *radm_c_alloc_(const radm_allocator *al, size_t size)
{
    if (!size) size = 1;
    return al && al->alloc ? al->alloc(al->user, size) : malloc(size);
}

static inline void radm_c_release_(const radm_allocator *al, void *p)
{
    if (!p) return;
    if (al && al->alloc)
        al->release(al->user, p);
    else
        free(p);
}

#endif
