/* radm_raytrace.h (internal, static: radm_raytrace): the Embree 3 scene of a
 * radm_scene's triangles, the one place that makes the device and the scene,
 * registers the cut-out filter (alphaMode MASK or BLEND: a hit where the
 * material's alpha says "no surface" passes, for first hits and occlusion
 * alike) and answers the queries. The bake builds it in voxel units, the
 * renderers in world units (radm_raytrace_build's origin and h). */
#ifndef RADM_RAYTRACE_H
#define RADM_RAYTRACE_H

#include <stdint.h>
#include <embree3/rtcore.h>

#include "radm/result.h"
#include "radm_scene.h"

typedef struct radm_raytrace {
    RTCDevice device;
    RTCScene scene;
} radm_raytrace;

/* Builds the scene of s's triangles with each position p stored as the
 * float of ((double)p - origin) / h (origin NULL: 0, world units with h 1,
 * the positions exactly). A scene with no triangles is an empty scene. */
radm_result radm_raytrace_build(radm_raytrace *rt, const radm_scene *s, const double origin[3], double h,
                                radm_error *err);
void radm_raytrace_release(radm_raytrace *rt);

/* A first hit: the triangle, the ray's t, the barycentrics (u, v) of
 * vertices 1 and 2, Embree's geometric normal (not unit). */
typedef struct radm_raytrace_hit {
    uint32_t tri;
    float t, u, v;
    float ng[3];
} radm_raytrace_hit;

/* The first triangle the ray o + t d (0 < t < tmax) meets: 1 with *hit, 0
 * when none. */
int radm_raytrace_first_hit(const radm_raytrace *rt, const float o[3], const float d[3], float tmax,
                            radm_raytrace_hit *hit);

/* 1 when the segment o + t d, t in (0, tmax), hits a triangle. */
int radm_raytrace_occluded(const radm_raytrace *rt, const float o[3], const float d[3], float tmax);

#endif
