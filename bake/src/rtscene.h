/* rtscene.h (internal to radm_bake): the bake's view of the shared scene
 * ray tracer (radm_raytrace.h), built in voxel units: radm_raytrace_build
 * with the grid's origin and voxel size h maps each position to
 * (p - origin) / h, through which each voxel face looks into its voxel to
 * find the surface it stands for (patches.c). The queries take their points
 * and directions in double, voxel units, and hand Embree their floats. */
#ifndef RADM_RTSCENE_H
#define RADM_RTSCENE_H

#include "radm_raytrace.h"

/* 1 when the segment a -> b (voxel units, b excluded) hits a triangle. */
static inline int radm_rt_blocked(const radm_raytrace *rt, const double a[3], const double b[3])
{
    const float o[3] = {(float)a[0], (float)a[1], (float)a[2]};
    const float d[3] = {(float)(b[0] - a[0]), (float)(b[1] - a[1]), (float)(b[2] - a[2])};
    return radm_raytrace_occluded(rt, o, d, 1.0f);
}

/* The first triangle the ray o + t d (voxel units, 0 < t < tmax) meets: 1
 * with *tri, *t and the barycentrics (b1, b2) of the hit, 0 when none. */
static inline int radm_rt_first_hit(const radm_raytrace *rt, const double o[3], const double d[3], double tmax,
                                    uint32_t *tri, double *t, float *b1, float *b2)
{
    const float of[3] = {(float)o[0], (float)o[1], (float)o[2]}, df[3] = {(float)d[0], (float)d[1], (float)d[2]};
    radm_raytrace_hit h;
    if (!radm_raytrace_first_hit(rt, of, df, (float)tmax, &h)) return 0;
    *tri = h.tri;
    *t = h.t;
    *b1 = h.u;
    *b2 = h.v;
    return 1;
}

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
int64_t radm_patches_member(const struct radm_patch_set *set, const radm_raytrace *rt, const double y[3],
                            const double n[3], int sampled);

/* Off a surface point p (voxel units) by more than float rounding at the
 * grid's far side. */
static inline double radm_rt_lift(const double p[3])
{
    const double a = 5e-7 * ((p[0] < 0 ? -p[0] : p[0]) + (p[1] < 0 ? -p[1] : p[1]) + (p[2] < 0 ? -p[2] : p[2]));
    return a > 1e-3 ? a : 1e-3;
}

#endif
