/* The shared Embree scene (see radm_raytrace.h). */
#include "radm_raytrace.h"

#include <string.h>

static void raytrace_error(void *user, enum RTCError code, const char *str)
{
    (void)str;
    int *first = user;
    if (code != RTC_ERROR_NONE && !*first) *first = (int)code;
}

/* RTCHitN's SOA layout (Ng x, y, z, u, v, primID, ...; Embree's own
 * accessors are C++ only). */
#define HIT_U(h, n, i)    (((const float *)(h))[3 * (n) + (i)])
#define HIT_V(h, n, i)    (((const float *)(h))[4 * (n) + (i)])
#define HIT_PRIM(h, n, i) (((const unsigned *)(h))[5 * (n) + (i)])

/* Cut-outs: a hit where the texture's alpha says "no surface" is rejected,
 * so rays look through a leaf's transparent texels. */
static void cutout_filter(const struct RTCFilterFunctionNArguments *args)
{
    const radm_scene *s = args->geometryUserPtr;
    for (unsigned i = 0; i < args->N; i++)
        if (args->valid[i] == -1 && !radm_scene_solid_at(s, HIT_PRIM(args->hit, args->N, i),
                                                         HIT_U(args->hit, args->N, i), HIT_V(args->hit, args->N, i)))
            args->valid[i] = 0;
}

radm_result radm_raytrace_build(radm_raytrace *rt, const radm_scene *s, const double origin[3], double h,
                                radm_error *err)
{
    memset(rt, 0, sizeof *rt);
    const double o[3] = {origin ? origin[0] : 0.0, origin ? origin[1] : 0.0, origin ? origin[2] : 0.0};
    rt->device = rtcNewDevice("threads=1");
    if (!rt->device)
        return radm_error_set(err, RADM_ERROR_UNSUPPORTED, "", "Embree", UINT64_MAX, "rtcNewDevice failed (error %d)",
                              (int)rtcGetDeviceError(NULL));
    int code = 0;
    rtcSetDeviceErrorFunction(rt->device, raytrace_error, &code);
    rt->scene = rtcNewScene(rt->device);
    if (rt->scene) rtcSetSceneBuildQuality(rt->scene, RTC_BUILD_QUALITY_HIGH);
    const uint32_t nt = s->triangle_count;
    if (rt->scene && nt) {
        RTCGeometry g = rtcNewGeometry(rt->device, RTC_GEOMETRY_TYPE_TRIANGLE);
        float *vb = g ? rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                (size_t)nt * 3)
                      : NULL;
        unsigned *ib =
            g ? rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), nt) : NULL;
        if (!vb || !ib) {
            if (g) rtcReleaseGeometry(g);
            radm_raytrace_release(rt);
            return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "Embree", UINT64_MAX,
                                  "cannot make the Embree geometry of %u triangles (error %d)", nt, code);
        }
        for (size_t v = 0; v < (size_t)nt * 3; v++)
            for (int d = 0; d < 3; d++) vb[3 * v + d] = (float)(((double)s->positions[3 * v + d] - o[d]) / h);
        for (size_t i = 0; i < (size_t)nt * 3; i++) ib[i] = (unsigned)i;
        int cutouts = 0;
        for (uint32_t m = 0; m < s->material_count; m++) cutouts |= s->materials[m].alpha_mode != RADM_ALPHA_OPAQUE;
        if (cutouts) {
            rtcSetGeometryUserData(g, (void *)s);
            rtcSetGeometryIntersectFilterFunction(g, cutout_filter);
            rtcSetGeometryOccludedFilterFunction(g, cutout_filter);
        }
        rtcCommitGeometry(g);
        rtcAttachGeometry(rt->scene, g);
        rtcReleaseGeometry(g);
    }
    if (rt->scene) rtcCommitScene(rt->scene);
    if (rt->device) rtcSetDeviceErrorFunction(rt->device, NULL, NULL);
    if (code || !rt->scene) {
        radm_raytrace_release(rt);
        return radm_error_set(err, RADM_ERROR_UNSUPPORTED, "", "Embree", UINT64_MAX,
                              "building the Embree scene failed (error %d)", code);
    }
    return RADM_OK;
}

void radm_raytrace_release(radm_raytrace *rt)
{
    if (rt->scene) rtcReleaseScene(rt->scene);
    if (rt->device) rtcReleaseDevice(rt->device);
    memset(rt, 0, sizeof *rt);
}

int radm_raytrace_first_hit(const radm_raytrace *rt, const float o[3], const float d[3], float tmax,
                            radm_raytrace_hit *hit)
{
    struct RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    struct RTCRayHit rh;
    memset(&rh, 0, sizeof rh);
    rh.ray.org_x = o[0];
    rh.ray.org_y = o[1];
    rh.ray.org_z = o[2];
    rh.ray.dir_x = d[0];
    rh.ray.dir_y = d[1];
    rh.ray.dir_z = d[2];
    rh.ray.tnear = 0.0f;
    rh.ray.tfar = tmax;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(rt->scene, &ctx, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return 0;
    hit->tri = rh.hit.primID;
    hit->t = rh.ray.tfar;
    hit->u = rh.hit.u;
    hit->v = rh.hit.v;
    hit->ng[0] = rh.hit.Ng_x;
    hit->ng[1] = rh.hit.Ng_y;
    hit->ng[2] = rh.hit.Ng_z;
    return 1;
}

int radm_raytrace_occluded(const radm_raytrace *rt, const float o[3], const float d[3], float tmax)
{
    struct RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    struct RTCRay r;
    memset(&r, 0, sizeof r);
    r.org_x = o[0];
    r.org_y = o[1];
    r.org_z = o[2];
    r.dir_x = d[0];
    r.dir_y = d[1];
    r.dir_z = d[2];
    r.tnear = 0.0f;
    r.tfar = tmax;
    r.mask = 0xFFFFFFFFu;
    rtcOccluded1(rt->scene, &ctx, &r);
    return r.tfar < 0.0f;
}
