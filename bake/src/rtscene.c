/* The shared Embree scene (see rtscene.h). */
#include "rtscene.h"

#include <string.h>

static void rt_error(void *user, enum RTCError code, const char *str)
{
    (void)str;
    int *flag = user;
    if (code != RTC_ERROR_NONE) *flag = (int)code;
}

/* Cut-outs (alphaMode MASK or BLEND): hits where alpha says "no surface"
 * are passed through, so a face looks through a leaf's transparent texels. */
/* RTCHitN's SOA layout (Ng x, y, z, u, v, primID, ...; Embree's own
 * accessors are C++ only). */
#define HIT_U(h, n, i)    (((const float *)(h))[3 * (n) + (i)])
#define HIT_V(h, n, i)    (((const float *)(h))[4 * (n) + (i)])
#define HIT_PRIM(h, n, i) (((const unsigned *)(h))[5 * (n) + (i)])

static void cutout_filter(const struct RTCFilterFunctionNArguments *args)
{
    const radm_scene *s = args->geometryUserPtr;
    for (unsigned i = 0; i < args->N; i++)
        if (args->valid[i] == -1 && !radm_scene_solid_at(s, HIT_PRIM(args->hit, args->N, i),
                                                         HIT_U(args->hit, args->N, i), HIT_V(args->hit, args->N, i)))
            args->valid[i] = 0;
}

radm_result radm_rt_build(radm_rt *rt, const radm_scene *scene, const double origin[3], double h, radm_error *err)
{
    memset(rt, 0, sizeof *rt);
    rt->device = rtcNewDevice("threads=1");
    if (!rt->device)
        return radm_error_set(err, RADM_ERROR_UNSUPPORTED, "", "embree", UINT64_MAX, "rtcNewDevice failed (error %d)",
                              (int)rtcGetDeviceError(NULL));
    rtcSetDeviceErrorFunction(rt->device, rt_error, &rt->error);
    rt->scene = rtcNewScene(rt->device);
    rtcSetSceneBuildQuality(rt->scene, RTC_BUILD_QUALITY_HIGH);
    uint32_t nt = scene->triangle_count;
    if (nt) {
        RTCGeometry g = rtcNewGeometry(rt->device, RTC_GEOMETRY_TYPE_TRIANGLE);
        float *vb =
            rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), (size_t)nt * 3);
        unsigned *ib = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), nt);
        if (!vb || !ib) {
            rtcReleaseGeometry(g);
            radm_rt_release(rt);
            return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "embree", UINT64_MAX,
                                  "embree buffers for %u triangles", nt);
        }
        for (size_t v = 0; v < (size_t)nt * 3; v++)
            for (int d = 0; d < 3; d++) vb[3 * v + d] = (float)(((double)scene->positions[3 * v + d] - origin[d]) / h);
        for (size_t t = 0; t < nt; t++) {
            ib[3 * t] = (unsigned)(3 * t);
            ib[3 * t + 1] = (unsigned)(3 * t + 1);
            ib[3 * t + 2] = (unsigned)(3 * t + 2);
        }
        int cutouts = 0;
        for (uint32_t m = 0; m < scene->material_count; m++)
            cutouts |= scene->materials[m].alpha_mode != RADM_ALPHA_OPAQUE;
        if (cutouts) {
            rtcSetGeometryUserData(g, (void *)scene);
            rtcSetGeometryIntersectFilterFunction(g, cutout_filter);
            rtcSetGeometryOccludedFilterFunction(g, cutout_filter);
        }
        rtcCommitGeometry(g);
        rtcAttachGeometry(rt->scene, g);
        rtcReleaseGeometry(g);
    }
    rtcCommitScene(rt->scene);
    if (rt->error) {
        int code = rt->error;
        radm_rt_release(rt);
        return radm_error_set(err, RADM_ERROR_UNSUPPORTED, "", "embree", UINT64_MAX,
                              "embree error %d while building the scene", code);
    }
    rtcSetDeviceErrorFunction(rt->device, NULL, NULL);
    return RADM_OK;
}

void radm_rt_release(radm_rt *rt)
{
    if (rt->scene) rtcReleaseScene(rt->scene);
    if (rt->device) rtcReleaseDevice(rt->device);
    memset(rt, 0, sizeof *rt);
}

int radm_rt_blocked(const radm_rt *rt, const double a[3], const double b[3])
{
    struct RTCIntersectContext ictx;
    rtcInitIntersectContext(&ictx);
    struct RTCRay ray;
    ray.org_x = (float)a[0];
    ray.org_y = (float)a[1];
    ray.org_z = (float)a[2];
    ray.dir_x = (float)(b[0] - a[0]);
    ray.dir_y = (float)(b[1] - a[1]);
    ray.dir_z = (float)(b[2] - a[2]);
    ray.tnear = 0.0f;
    ray.tfar = 1.0f;
    ray.time = 0.0f;
    ray.mask = 0xFFFFFFFFu;
    ray.id = 0;
    ray.flags = 0;
    rtcOccluded1(rt->scene, &ictx, &ray);
    return ray.tfar < 0.0f;
}

int radm_rt_first_hit(const radm_rt *rt, const double o[3], const double d[3], double tmax, uint32_t *tri, double *t,
                      float *b1, float *b2)
{
    struct RTCIntersectContext ictx;
    rtcInitIntersectContext(&ictx);
    struct RTCRayHit rh;
    memset(&rh, 0, sizeof rh);
    rh.ray.org_x = (float)o[0];
    rh.ray.org_y = (float)o[1];
    rh.ray.org_z = (float)o[2];
    rh.ray.dir_x = (float)d[0];
    rh.ray.dir_y = (float)d[1];
    rh.ray.dir_z = (float)d[2];
    rh.ray.tnear = 0.0f;
    rh.ray.tfar = (float)tmax;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(rt->scene, &ictx, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return 0;
    *tri = rh.hit.primID;
    *t = rh.ray.tfar;
    *b1 = rh.hit.u;
    *b2 = rh.hit.v;
    return 1;
}
