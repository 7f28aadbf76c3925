/* runtime_internal.h: what the runtime's source files share (not installed). */
#ifndef RADM_RUNTIME_INTERNAL_H
#define RADM_RUNTIME_INTERNAL_H

#include <stdint.h>

#include "radm/runtime.h"

/* 1 when some patch lies on the voxel with linear index i + X*(j + Y*k). */
int radm_runtime_occupied_(const radm_runtime *rt, uint64_t linear);

/* The storage index of a patch, UINT32_MAX when it is outside the matrix. */
uint32_t radm_runtime_storage_index_(const radm_runtime *rt, uint32_t patch);

#endif
