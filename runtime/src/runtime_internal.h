/* runtime_internal.h: what the runtime's source files share (not installed). */
#ifndef RADM_RUNTIME_INTERNAL_H
#define RADM_RUNTIME_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "radm/runtime.h"

/* The allocator's calls, with malloc/free where it has none; alloc_zero
 * clears what it returns and refuses count * size overflows. */
void *radm_rt_alloc_zero_(const radm_allocator *al, size_t count, size_t size);
void radm_rt_release_(const radm_allocator *al, void *ptr);

/* The storage index of every patch (UINT32_MAX outside the matrix), and the
 * heap bytes the radm_direct holds. */
const uint32_t *radm_direct_inverse_(const radm_direct *d);
size_t radm_direct_heap_bytes_(const radm_direct *d);

#endif
