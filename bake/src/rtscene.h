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

#endif
