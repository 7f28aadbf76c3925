/* runtime_internal.h: what the runtime's source files share (not installed).
 * The allocator helpers and the finite check are in shared.c, part of the
 * private object library radm_runtime_shared that both runtime libraries
 * compile in (and neither exports: radm/export.h). */
#ifndef RADM_RUNTIME_INTERNAL_H
#define RADM_RUNTIME_INTERNAL_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "radm/runtime.h"

/* The allocator's calls, with malloc/free where it has none; alloc_zero
 * clears what it returns and refuses count * size overflows. */
void *radm_rt_alloc_zero_(const radm_allocator *al, size_t count, size_t size);
void radm_rt_release_(const radm_allocator *al, void *ptr);

/* *out = the given allocator (or none: malloc); RADM_ERROR_INVALID_ARGUMENT
 * when only one of its two callbacks is set. */
radm_result radm_rt_allocator_take_(const radm_allocator *given, radm_allocator *out, radm_error *err);

/* The first non-finite value of values[count * 3] (per patch R, G, B), as
 * RADM_ERROR_INVALID_ARGUMENT naming the patch and channel; what names the
 * quantity ("direct light"). The CPU and GL runtimes both refuse with it. */
radm_result radm_rt_check_finite_(const float *values, uint32_t count, const char *what, radm_error *err);

/* A NULL handle or pointer, refused in every build (not only by assert):
 * RADM_ERROR_INVALID_ARGUMENT "WHAT is NULL" at where (the entry point). */
radm_result radm_rt_null_(radm_error *err, const char *where, const char *what);

/* The storage index of every patch (UINT32_MAX outside the matrix), and the
 * heap bytes the radm_direct holds. */
const uint32_t *radm_direct_inverse_(const radm_direct *d);
size_t radm_direct_heap_bytes_(const radm_direct *d);
/* The helper's plain march, the reference for tests: PLAIN_FIELDS marches
 * voxel by voxel (no distance fields: the same bits), PLAIN_RAYS marches each
 * ray as radm_direct_visible does, a sun's by its two ends and with the exit
 * clip always (the same bits, except that a sun's ray by its direction,
 * march_sun, can cross other voxels where it passes exactly through an edge
 * or corner of voxels). 0: the helper's own march. */
#define RADM_DIRECT_PLAIN_FIELDS 1u
#define RADM_DIRECT_PLAIN_RAYS   2u
void radm_direct_plain_(radm_direct *d, unsigned plain);

/* Tests: a volume's receivers gathered by the plain C loop (on) even where
 * the processor runs the AVX2 and FMA one (volume.c gather16), so that the
 * two can be compared on one machine. */
void radm_volume_portable_(radm_volume *v, int on);


#endif
