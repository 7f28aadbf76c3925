/* volume_faces.h: the irradiance volume's face lists, which the CPU
 * radm_volume (volume.c) and the GL runtime's volume pass (runtime_gl.c)
 * both read, so that the two volumes are one design: every face slot
 * (voxel linear index * 6 + axis) that gets a value, in increasing slot
 * order, with the patches whose indirect irradiance it averages and their
 * weights. Only patches of the matrix count (RADM_PATCH_IN_MATRIX): a face
 * out of it carries no light of its own (it sees nothing, or it stands for
 * no surface: the riser of a voxel staircase drawn for a slope, whose
 * surface belongs to the tread) and is as if it were not there. A face with
 * patches averages them by area. A face without any
 * whose in-plane neighbours (the 4 voxels beside it across the face's
 * plane) have some takes the mean of theirs, one ring wide: a surface whose
 * own voxel holds no face of its orientation (where a box meets the floor,
 * where a wall ends in a voxel another surface fills) then reads its
 * neighbours' light instead of none. The ring stays in one orientation, so
 * the far side of a thin wall (the other orientation) never lends it light,
 * and a slot with faces on both of its sides along one direction (a wall
 * one voxel thick between two floors) is left empty, so the two floors do
 * not mix. What it can still carry: one voxel of a surface's light along
 * itself past a wall's end.
 * Defined in volume_faces.c, part of the runtimes' private object library
 * (radm_runtime_shared): compiled into both, exported by neither. */
#ifndef RADM_VOLUME_FACES_H
#define RADM_VOLUME_FACES_H

#include <stdint.h>
#include <string.h>

#include "radm/container.h"
#include "radm/result.h"

typedef struct radm_faces_ {
    uint32_t dims[3]; /* the volume's grid: the voxels', or the receivers' finer one */
    double cell;      /* its cell edge, metres */
    int gather;       /* 1: the file's fine receivers (SPEC.md 11a): a slot is sum w (D + albedo irradiance)
                         of its patches; 0: the patch faces: sum w irradiance */
    uint32_t slots;   /* listed slots */
    uint64_t *slot;   /* slots: voxel linear * 6 + axis, increasing */
    uint32_t *first;  /* slots + 1: entries of slot i are first[i] .. first[i + 1] - 1 */
    uint32_t *patch;  /* entries */
    float *weight;    /* entries: they sum to 1 per slot */
    uint32_t entries;
    /* with receivers, the ring: each empty slot next (in its plane) to
     * listed slots of its direction takes their mean, as the faces' ring
     * does (without it a surface whose receivers were left out, or whose
     * cell holds none of its direction, reads no light) */
    uint32_t rings;
    uint64_t *ring_slot; /* rings, increasing */
    uint32_t *ring_src;  /* rings * 4: indices of listed slots, UINT32_MAX past the last */
} radm_faces_;

/* How the lists are allocated: zalloc returns zeroed memory or NULL. */
typedef struct radm_faces_mem_ {
    void *(*zalloc)(const void *ctx, size_t count, size_t size);
    void (*release)(const void *ctx, void *ptr);
    const void *ctx;
} radm_faces_mem_;


/* Frees the lists (zeroed after). */
void radm_faces_free_(const radm_faces_mem_ *mem, radm_faces_ *l);

/* The lists with the ring written out as lists of their own (a ring slot:
 * its sources' entries, each weight over their count), in slot order: what
 * a runtime that gathers per slot in one pass (the GL volume) uploads.
 * Without a ring, a copy. RADM_ERROR_OUT_OF_MEMORY or TOO_LARGE (past 2^32
 * entries) with out zeroed. */
radm_result radm_faces_with_ring_(const radm_faces_ *in, const radm_faces_mem_ *mem, radm_faces_ *out, radm_error *err);

/* The in-plane neighbours of slot s that have patches: their slots in out
 * (at most 4, in a fixed order); returns how many (0 for a slot with faces
 * on both of its sides along one direction). */
uint32_t radm_faces_ring_(size_t s, const uint32_t dims[3], const uint32_t *own, size_t out[4]);

/* The lists of the asset's patches (the rules above), allocated by mem;
 * with receivers and a file that has them (RCVR), the receivers' lists
 * instead, over their finer grid. RADM_ERROR_OUT_OF_MEMORY or a too-large
 * grid as errors. */
radm_result radm_faces_build_(const radm_asset *asset, const radm_faces_mem_ *mem, int receivers, radm_faces_ *out,
                              radm_error *err);

#endif
