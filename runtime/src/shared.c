/* shared.c: what the CPU and the GL runtime share (runtime_internal.h): the
 * allocator's calls and the finite check of a frame's input. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "runtime_internal.h"

void *radm_rt_alloc_zero_(const radm_allocator *al, size_t count, size_t size)
{
    if (count && size > SIZE_MAX / count) return NULL;
    size_t bytes = count * size;
    if (bytes == 0) bytes = 1;
    void *p = al && al->alloc ? al->alloc(al->user, bytes) : malloc(bytes);
    if (p) memset(p, 0, bytes);
    return p;
}

radm_result radm_rt_allocator_take_(const radm_allocator *given, radm_allocator *out, radm_error *err)
{
    radm_allocator al;
    memset(&al, 0, sizeof al);
    if (given) al = *given; /* given may be out itself */
    *out = al;
    if ((out->alloc == NULL) != (out->release == NULL))
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "allocator", UINT64_MAX,
                              "give both alloc and release, or neither");
    return RADM_OK;
}

void radm_rt_release_(const radm_allocator *al, void *ptr)
{
    if (!ptr) return;
    if (al && al->alloc) {
        if (al->release) al->release(al->user, ptr);
    } else {
        free(ptr);
    }
}

radm_result radm_rt_check_finite_(const float *values, uint32_t count, const char *what, radm_error *err)
{
    for (size_t i = 0; i < (size_t)count * 3; i++)
        if (!isfinite(values[i]))
            return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", what, UINT64_MAX,
                                  "patch %zu channel %c is %s: every %s value must be finite", i / 3, "RGB"[i % 3],
                                  isnan(values[i]) ? "NaN" : "infinite", what);
    return RADM_OK;
}

radm_result radm_rt_null_(radm_error *err, const char *where, const char *what)
{
    return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", where, UINT64_MAX, "%s is NULL", what);
}
