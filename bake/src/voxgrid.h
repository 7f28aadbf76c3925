/* voxgrid.h (internal to radm_bake): the voxel model's occupancy.
 *
 * One bit per voxel of the patch grid for "surface passes through it"
 * (occupied, opaque) and one for "empty and reachable" (the space a light, a
 * camera or the outside of the scene can be in). The patches are the faces
 * between an occupied voxel and a reachable one, so the occupied voxels are
 * exactly the opaque volume the patches enclose, and a segment between two
 * points in reachable voxels is visible exactly when it crosses no occupied
 * voxel (radm_voxgrid_visible, a 6-connected march). All coordinates are in
 * voxel units relative to the grid origin. */
#ifndef RADM_VOXGRID_H
#define RADM_VOXGRID_H

#include <stddef.h>
#include <stdint.h>

typedef struct radm_voxgrid {
    uint32_t dims[3];
    uint64_t count;  /* dims[0] * dims[1] * dims[2] */
    uint64_t *occ;   /* bit per voxel: surface passes through it */
    uint64_t *reach; /* bit per voxel: empty and reachable from a seed */
} radm_voxgrid;

static inline uint64_t radm_voxgrid_linear(const radm_voxgrid *g, uint64_t i, uint64_t j, uint64_t k)
{
    return i + (uint64_t)g->dims[0] * (j + (uint64_t)g->dims[1] * k);
}

static inline int radm_voxgrid_bit(const uint64_t *bits, uint64_t lin)
{
    return (int)((bits[lin >> 6] >> (lin & 63u)) & 1u);
}

static inline void radm_voxgrid_set(uint64_t *bits, uint64_t lin) { bits[lin >> 6] |= (uint64_t)1 << (lin & 63u); }

/* Bytes the two bit arrays of a grid of `voxels` voxels take. */
uint64_t radm_voxgrid_bytes(uint64_t voxels);

/* Allocates both bit arrays, cleared. 0 when out of memory (g zeroed). */
int radm_voxgrid_init(radm_voxgrid *g, const uint32_t dims[3]);
void radm_voxgrid_free(radm_voxgrid *g);

/* Marks every empty voxel 6-connected to a seed as reachable. Seeds are
 * voxel linear indices of empty voxels (occupied ones are skipped). With
 * outside, every empty voxel of the grid's outer layer is a seed too (the
 * space around the scene). Scanline fill, memory proportional to the runs,
 * not the voxels. Returns 0 when out of memory. */
int radm_voxgrid_flood(radm_voxgrid *g, const uint64_t *seeds, size_t seed_count, int outside);

/* 1 when the segment a -> b (voxel units) crosses no occupied voxel; the
 * voxels holding a and b are tested too (callers start and end in empty
 * voxels in front of faces); the part outside the grid blocks nothing.
 * Amanatides-Woo order, deterministic; a segment through a voxel edge or
 * corner is blocked by any occupied voxel there. */
int radm_voxgrid_visible(const radm_voxgrid *g, const double a[3], const double b[3]);

/* 1 when the ray from a along d (any length > 0) meets an occupied voxel
 * before it leaves the grid; the voxel holding a is not tested. */
int radm_voxgrid_hit(const radm_voxgrid *g, const double a[3], const double d[3]);

#endif
