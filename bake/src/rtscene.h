/* rtscene.h (internal to radm_bake): the Embree 3 scene of the original
 * triangles in voxel units, through which each voxel face looks into its
 * voxel to find the surface it stands for (patches.c). */
#ifndef RADM_RTSCENE_H
#define RADM_RTSCENE_H

#include <embree3/rtcore.h>

#include "radm/result.h"
#include "radm/scene.h"

typedef struct radm_rt {
    RTCDevice device;
    RTCScene scene;
    int error; /* set by Embree's error callback while building */
} radm_rt;

/* Builds the scene with positions mapped to (p - origin) / h. */
radm_result radm_rt_build(radm_rt *rt, const radm_scene *scene, const double origin[3], double h, radm_error *err);
void radm_rt_release(radm_rt *rt);

/* 1 when the segment a -> b (voxel units, b excluded) hits a triangle. */
int radm_rt_blocked(const radm_rt *rt, const double a[3], const double b[3]);

/* The first triangle the ray o + t d (voxel units, 0 < t < tmax) meets: 1
 * with *tri, *t and the barycentrics (b1, b2) of the hit, 0 when none. */
int radm_rt_first_hit(const radm_rt *rt, const double o[3], const double d[3], double tmax, uint32_t *tri, double *t,
                      float *b1, float *b2);

struct radm_patch_set;

/* The patch a surface point y (voxel units) with unit normal n (facing the
 * side the point is seen from) belongs to: among the faces of the
 * orientation nearest n in the voxels around y (one voxel to either side,
 * up to two along the axis) with y behind their plane, the nearest to y
 * (distance to the face's square) whose empty voxel in front y sees past
 * the real triangles; -1 when none. The one rule for both a patch's own
 * surface samples (patches.c) and where a form factor ray lands
 * (formfactor.c). sampled: only faces with surface samples (a face without
 * stands for no surface, so no light lands on it). Needs set->occupancy. */
int64_t radm_patches_member(const struct radm_patch_set *set, const radm_rt *rt, const double y[3], const double n[3],
                            int sampled);

/* Off a surface point p (voxel units) by more than float rounding at the
 * grid's far side. */
static inline double radm_rt_lift(const double p[3])
{
    const double a = 5e-7 * ((p[0] < 0 ? -p[0] : p[0]) + (p[1] < 0 ? -p[1] : p[1]) + (p[2] < 0 ? -p[2] : p[2]));
    return a > 1e-3 ? a : 1e-3;
}

#endif
