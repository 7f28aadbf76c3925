/* rt.h: what the path tracer and the baked display share: the scene ray
 * tracer over the imported triangles (radm_raytrace.h, in world units), the
 * camera, the emitter table sampled by power, punctual-light evaluation, a
 * small RNG and a row-parallel loop.
 * Includes radm_scene.h (never radm/runtime.h: both name radm_light). */
#ifndef RADM_RENDER_RT_H
#define RADM_RENDER_RT_H

#include <stdint.h>

#include "radm_render.h"
#include "radm_raytrace.h"
#include "radm_scene.h"

#define RT_PI 3.14159265358979323846

typedef struct rt_scene {
    const radm_scene *s;
    radm_raytrace ray; /* the triangles in world units */
    /* Emissive triangles, sampled by power (luminance of the emission
     * factor times area): cdf[i] = sum of weights up to and including i,
     * normalised to cdf[count-1] = 1. */
    uint32_t emitter_count;
    uint32_t *emitter;
    double *emitter_cdf;
    double emitter_total;  /* sum of weights before normalising */
    float *area;           /* per triangle */
    double *emit_pdf_area; /* per triangle: pdf per unit area of choosing a point on it, 0 if none */
    float scale;           /* scene size, for ray offsets */
} rt_scene;

radm_result rt_create(const radm_scene *s, rt_scene *rt, radm_error *err);
void rt_destroy(rt_scene *rt);

/* A surface hit. */
typedef struct rt_hit {
    uint32_t tri;
    float t, b1, b2;
    float p[3];
    float ng[3];       /* unit geometric normal, facing the incoming ray */
    float ns_front[3]; /* unit interpolated shading normal (the emitting side) */
} rt_hit;

int rt_intersect(const rt_scene *rt, const float o[3], const float d[3], float tmax, rt_hit *h);
/* 1 when the segment o + t d, t in (0, tmax), hits nothing. */
int rt_visible(const rt_scene *rt, const float o[3], const float d[3], float tmax);

/* Emission seen from direction -d (d: from the viewer toward the surface):
 * the material's emission at the hit when d comes from its front side. */
void rt_emission_seen(const rt_scene *rt, const rt_hit *h, const float d[3], float out[3]);

/* A point on an emitter from two uniform numbers (u picks the triangle by
 * power and is rescaled to stay stratified): point, its front normal, the
 * triangle, barycentrics and the pdf per unit area of the whole choice. */
typedef struct rt_light_sample {
    float p[3], n[3];
    uint32_t tri;
    float b1, b2;
    double pdf_area;
} rt_light_sample;
int rt_sample_emitter(const rt_scene *rt, double u, double v, rt_light_sample *ls);

/* Direct irradiance times nothing (no albedo) at point p with normal n from
 * all punctual lights, with shadow rays. The KHR range window and spot cone
 * as radm_direct_light evaluates them. */
void rt_punctual_irradiance(const rt_scene *rt, const float p[3], const float n[3], float out[3]);
/* The same from light i alone; returns 0 when it gives nothing there. */
int rt_light_irradiance(const rt_scene *rt, uint32_t i, const float p[3], const float n[3], double out[3]);

/* Irradiance (no albedo) at p with normal n from the emissive triangles by a
 * fixed stratified pattern of k x k points chosen by power (the same for
 * every point: smooth, no noise), with shadow rays. */
void rt_emitter_irradiance(const rt_scene *rt, uint32_t k, const float p[3], const float n[3], float out[3]);

/* The surface patch p of a baked scene stands for, sampled as the bake
 * samples it (bake/src/patches.c sample_surfaces: rays from Halton points
 * of the face straight into its voxel, then the look's cosine rays' hits
 * behind the face, then any of theirs), their geometric normals turned
 * toward the face, into pts and nrm (count x 3 each). Returns the hits
 * found; fewer repeat, none gives the face's own points and normal. */
struct radm_asset;
uint32_t rt_patch_surface(const rt_scene *rt, const struct radm_asset *asset, uint32_t p, uint32_t count, float *pts,
                          float *nrm);

/* The patch a surface point (world) with unit normal n belongs to, by the
 * bake's rule (bake/src/patches.c radm_patches_member): among the faces of
 * the axis nearest n in the voxels around (one to either side, up to two
 * along the axis) with the point behind their plane, the nearest whose
 * empty voxel in front the point sees; in_matrix: only faces in the matrix.
 * -1 when none. */
int64_t rt_patch_member(const rt_scene *rt, const struct radm_asset *asset, const float pw[3], const float n[3],
                        int in_matrix);

/* Camera ray through (px + jx, py + jy) of a width x height image. */
typedef struct rt_camera {
    int perspective;
    float origin[3], right[3], up[3], fwd[3];
    float tan_half, aspect, xmag, ymag;
} rt_camera;
void rt_camera_setup(const radm_scene *s, int32_t index, uint32_t width, uint32_t height, rt_camera *cam);
void rt_camera_ray(const rt_camera *cam, uint32_t width, uint32_t height, double x, double y, float o[3], float d[3]);

/* Offset of a ray origin off a surface. */
void rt_offset(const rt_scene *rt, const float p[3], const float n[3], float out[3]);

/* PCG32. */
/* An orthonormal basis (t, bt, n) around the unit vector n. */
void rt_onb(const float n[3], float t[3], float bt[3]);

typedef struct rt_rng {
    uint64_t state, inc;
} rt_rng;
void rt_rng_seed(rt_rng *r, uint64_t seq, uint64_t seed);
double rt_rng_next(rt_rng *r); /* [0, 1) */

/* Adds to L the radiance (the pipeline's unit, pi times radiance) leaving
 * the surface hit `first` back along -dir, by one path from it on (the path
 * tracer's estimator: punctual lights by shadow rays, emitters by MIS of
 * light and BSDF sampling, Russian roulette after rr_depth vertices, at most
 * max_depth vertices when not 0), without that surface's own emission. */
void rt_path_radiance(const rt_scene *rt, rt_rng *rng, const rt_hit *first, const float dir[3], uint32_t max_depth,
                      uint32_t rr_depth, double L[3], uint64_t *rays);

/* The point and spot lights for a second strategy: a direction sampled
 * from a light (chosen by power: intensity x luminance x solid angle),
 * its first hit z and z's reflected light connected back to a path vertex.
 * It finds the hot spot a point light makes on a nearby surface, which the
 * shadow ray at a cosine-sampled vertex finds only as a rare huge sample. */
#define RT_LIGHT_MIS_MAX 64
typedef struct rt_light_mis {
    uint32_t count; /* point and spot lights taken (the first RT_LIGHT_MIS_MAX; others: shadow rays only) */
    uint32_t index[RT_LIGHT_MIS_MAX];
    double cdf[RT_LIGHT_MIS_MAX], prob[RT_LIGHT_MIS_MAX];
} rt_light_mis;
void rt_light_mis_init(const radm_scene *s, rt_light_mis *m);

/* Adds to E the irradiance at x (normal n) of the punctual lights' light
 * reflected once, by the light-side strategy, weighted against a cosine
 * gather from x by the power heuristic. */
void rt_light_connect(const rt_scene *rt, const rt_light_mis *m, rt_rng *rng, const float x[3], const float n[3],
                      double E[3], uint64_t *rays);

/* rt_path_radiance with the punctual lights found by both strategies at
 * every vertex (mis): each vertex's shadow rays weighted against the
 * connection from the vertex before it (prev, prev_n for `first`: the
 * caller connects from there with rt_light_connect; NULL: none), and each
 * vertex that continues connecting itself. */
void rt_path_radiance_mis(const rt_scene *rt, rt_rng *rng, const rt_hit *first, const float dir[3], uint32_t max_depth,
                          uint32_t rr_depth, const rt_light_mis *mis, const float *prev, const float *prev_n,
                          double L[3], uint64_t *rays);

/* radm_parallel_for over the rows (threads 0: rt_default_threads). */
void rt_parallel_rows(uint32_t rows, uint32_t threads, void (*fn)(void *user, uint32_t row), void *user);
uint32_t rt_default_threads(void);

static inline float rt_dot(const float a[3], const float b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

#endif
