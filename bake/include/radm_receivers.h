/* radm_receivers.h (internal to radm_bake): fine receivers, the engine's
 * output at a fraction of the voxel (issue 29). The patches are voxel faces,
 * so the transfer's resolution is the voxel's; a receiver is a point of the
 * real surface in a cell of a grid `subdiv` times finer than the voxels
 * (the same origin), one per cell and face direction that holds surface of
 * that orientation, with the weights W of the patches it sees: its indirect
 * irradiance each frame is
 *
 *     E_r = sum_j W_rj (D_j + (T D)_j)
 *
 * (the patches' radiosity without their emission under feed direct, all of
 * it under feed emission: the feed D plus the transfer's light), traced
 * with Embree against the real triangles from the surface's own point, so
 * contact shadows, corners and thin parts resolve at the cell, not the
 * voxel. Stored as the .radm's optional RCVR section (SPEC.md 11a); the
 * runtimes' irradiance volume takes its slots in place of the patch faces'
 * (radm/runtime.h, "sampling at a point"). */
#ifndef RADM_RECEIVERS_H
#define RADM_RECEIVERS_H

#include <stdint.h>

#include "radm/result.h"
#include "radm_formfactor.h"
#include "radm_patches.h"
#include "radm_scene.h"

/* Rays per receiver by default (issue 29's measurements: docs/BENCHMARKS.md). */
#define RADM_RECEIVERS_DEFAULT_RAYS   128u
#define RADM_RECEIVERS_DEFAULT_SUBDIV 2u
/* Weight codes per ray (SPEC.md 11a's scale is this times the rays): a ray
 * that lands whole is 32 codes, one byte in the file's varint up to three
 * rays; carried rays' fractions round to a 32nd of a ray. */
#define RADM_RECEIVERS_SCALE_STEPS 32u

typedef struct radm_receivers_options {
    uint32_t subdiv;  /* fine cells per voxel edge, 2..8; 0 = RADM_RECEIVERS_DEFAULT_SUBDIV */
    uint32_t rays;    /* per receiver; 0 = RADM_RECEIVERS_DEFAULT_RAYS */
    uint32_t threads; /* 0 = one per online processor */
} radm_receivers_options;

typedef struct radm_receivers {
    uint32_t subdiv;  /* 0: none */
    uint32_t dims[3]; /* the fine grid: the voxel grid's dims * subdiv */
    uint32_t rays;    /* per receiver */
    uint32_t scale;   /* weights are multiples of 1 / scale (RADM_RECEIVERS_SCALE_STEPS * rays) */
    uint32_t count;   /* receivers (slots) */
    uint64_t *slot;   /* count: fine cell linear index * 6 + face direction (RADM_AXIS_*), increasing */
    uint32_t *first;  /* count + 1: receiver r's entries are first[r] .. first[r + 1] - 1 */
    uint32_t entries; /* first[count] */
    uint32_t *patch;  /* entries: patch index (patch-list order), increasing within a receiver */
    float *
        weight; /* entries: multiples of 1 / scale, > 0; a receiver's sum <= 1 (rays that met no patch bring nothing) */
    float *point;  /* count * 3: the receiver's point, metres */
    float *normal; /* count * 3: its unit normal */
} radm_receivers;

/* The receivers of set's scene, tracing through ctx (radm_ff_context_create
 * of the same scene and set). RADM_ERROR_OUT_OF_MEMORY, RADM_ERROR_TOO_LARGE
 * (a fine grid past RADM_MAX_GRID_DIM or 2^32 entries) with err filled and
 * *out zeroed. Deterministic: the same bits whatever the thread count. */
radm_result radm_receivers_build(const radm_scene *scene, const radm_patch_set *set, const radm_ff_context *ctx,
                                 const radm_receivers_options *opts, radm_receivers *out, radm_error *err);

void radm_receivers_free(radm_receivers *r); /* NULL-safe; zeroed after */

#endif
