/* pathtrace.c: the unbiased reference (radm_render.h radm_pathtrace).
 *
 * Estimator, in the pipeline's unit (pi times radiance): at each diffuse
 * vertex of albedo a,
 *   punctual lights:  a * I cos / d^2 with a shadow ray (a delta light:
 *                     only this strategy can find it);
 *   emitters, two strategies combined by multiple importance sampling
 *   (power heuristic), each unbiased for the same integral, so the weighted
 *   sum is too:
 *     light sampling: one point chosen by power, a * e * cos_x cos_y /
 *                     (pi d^2 pdf_area) * w_light;
 *     BSDF sampling:  the cosine-sampled continuation ray, when it hits an
 *                     emitter's front, adds throughput * e * w_bsdf;
 *   with pdf_light = pdf_area d^2 / cos_y and pdf_bsdf = cos_x / pi in solid
 *   angle. BSDF sampling carries the light of emitters close to the point
 *   (corners of a glowing room), where light sampling's 1/d^2 is noisy.
 * The path continues with throughput *= a. Camera rays count emission
 * with weight 1. */
#include <math.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

#include "rt.h"
#include "radm_common.h"

typedef struct pt_job {
    const rt_scene *rt;
    const radm_pathtrace_options *o;
    rt_camera cam;
    uint32_t width, height, spp_a, spp_b, rr_depth, max_depth;
    uint8_t *sees_emitter; /* per pixel: some camera ray hit emission */
    uint64_t seed_a, seed_b;
    float *a, *b;
    uint64_t *rays; /* per row */
    atomic_uint rows_done;
} pt_job;

/* ---- the punctual lights by two strategies --------------------------------- */

static double light_solid_angle(const radm_light *l)
{
    return l->type == RADM_LIGHT_SPOT ? 2.0 * RT_PI * (1.0 - cos((double)l->outer_cone)) : 4.0 * RT_PI;
}

void rt_light_mis_init(const radm_scene *s, rt_light_mis *m)
{
    memset(m, 0, sizeof *m);
    double total = 0;
    for (uint32_t i = 0; i < s->light_count && m->count < RT_LIGHT_MIS_MAX; i++) {
        const radm_light *l = &s->lights[i];
        if (l->type == RADM_LIGHT_DIRECTIONAL) continue;
        double w = (double)l->intensity * (0.2126 * l->color[0] + 0.7152 * l->color[1] + 0.0722 * l->color[2]) *
                   light_solid_angle(l);
        if (!(w > 0)) continue;
        m->index[m->count] = i;
        m->prob[m->count] = w;
        total += w;
        m->cdf[m->count++] = total;
    }
    for (uint32_t k = 0; k < m->count; k++) {
        m->prob[k] /= total;
        m->cdf[k] /= total;
    }
    if (m->count) m->cdf[m->count - 1] = 1.0;
}

/* pdf per unit area at z (normal nz) of reaching it from light slot k
 * (a direction uniform over its sphere or cone): prob cos_l / (d^2 solid angle). */
static double light_area_pdf(const rt_scene *rt, const rt_light_mis *m, uint32_t k, const float z[3], const float nz[3])
{
    const radm_light *l = &rt->s->lights[m->index[k]];
    double w[3], d2 = 0;
    for (int c = 0; c < 3; c++) {
        w[c] = (double)z[c] - l->position[c];
        d2 += w[c] * w[c];
    }
    if (!(d2 > 0)) return 0;
    const double d = sqrt(d2), cz = fabs((w[0] * nz[0] + w[1] * nz[1] + w[2] * nz[2]) / d);
    if (l->type == RADM_LIGHT_SPOT &&
        (w[0] * l->direction[0] + w[1] * l->direction[1] + w[2] * l->direction[2]) / d < cos((double)l->outer_cone))
        return 0;
    return m->prob[k] * cz / (d2 * light_solid_angle(l));
}

/* pdf per unit area at z (normal nz, facing x) of a cosine-sampled ray from x
 * (normal nx) ending there. */
static double gather_area_pdf(const float x[3], const float nx[3], const float z[3], const float nz[3])
{
    float w[3] = {z[0] - x[0], z[1] - x[1], z[2] - x[2]};
    const float r2 = rt_dot(w, w), r = sqrtf(r2);
    if (!(r > 0.0f)) return 0;
    const float cx = rt_dot(nx, w) / r, cz = -rt_dot(nz, w) / r;
    return cx > 0.0f && cz > 0.0f ? (double)cx * cz / (RT_PI * r2) : 0.0;
}

void rt_light_connect(const rt_scene *rt, const rt_light_mis *m, rt_rng *rng, const float x[3], const float n[3],
                      double E[3], uint64_t *rays)
{
    if (!m->count) return;
    const double u = rt_rng_next(rng), u1 = rt_rng_next(rng), u2 = rt_rng_next(rng);
    uint32_t k = 0;
    while (k + 1 < m->count && u >= m->cdf[k]) k++;
    const radm_light *l = &rt->s->lights[m->index[k]];
    /* uniform over the sphere, or the cone about the spot's direction */
    const double cmin = l->type == RADM_LIGHT_SPOT ? cos((double)l->outer_cone) : -1.0;
    const double ct = 1.0 - u1 * (1.0 - cmin), st = sqrt(fmax(0.0, 1.0 - ct * ct)), ph = 2.0 * RT_PI * u2;
    float ax[3] = {0, 0, 1}, t[3], bt[3], d[3];
    if (l->type == RADM_LIGHT_SPOT) memcpy(ax, l->direction, sizeof ax);
    rt_onb(ax, t, bt);
    for (int c = 0; c < 3; c++) d[c] = (float)(st * cos(ph) * t[c] + st * sin(ph) * bt[c] + ct * ax[c]);
    rt_hit z;
    (*rays)++;
    if (!rt_intersect(rt, l->position, d, INFINITY, &z)) return;
    /* x on z's lit side (z.ng faces the light), z in front of x */
    const double pg = gather_area_pdf(x, n, z.p, z.ng);
    if (!(pg > 0)) return;
    double e[3];
    (*rays)++;
    if (!rt_light_irradiance(rt, m->index[k], z.p, z.ng, e)) return;
    /* the shadow ray between the two points, each lifted off its surface */
    float o[3], zo[3], v[3];
    rt_offset(rt, x, n, o);
    rt_offset(rt, z.p, z.ng, zo);
    for (int c = 0; c < 3; c++) v[c] = zo[c] - o[c];
    const float vl = sqrtf(rt_dot(v, v));
    if (!(vl > 0.0f)) return;
    for (int c = 0; c < 3; c++) v[c] /= vl;
    (*rays)++;
    if (!rt_visible(rt, o, v, vl * (1.0f - 1e-4f))) return;
    const double pl = light_area_pdf(rt, m, k, z.p, z.ng);
    if (!(pl > 0)) return;
    float alb[3];
    radm_scene_albedo_at(rt->s, z.tri, z.b1, z.b2, alb);
    /* f / pl x pl^2 / (pl^2 + pg^2) with f = albedo e pg (pg = cos_x cos_z / (pi r^2)) */
    const double g = pg * pl / (pl * pl + pg * pg);
    for (int c = 0; c < 3; c++) E[c] += alb[c] * e[c] * g;
}

/* The punctual lights' direct light at vertex h (albedo alb) times thr into
 * L: each light's, weighted against the connection from the previous vertex
 * (prev, prev_n: NULL when there is none, the camera) when mis is given. */
static void punctual_at(const rt_scene *rt, const rt_light_mis *mis, const rt_hit *h, const float *prev,
                        const float *prev_n, const float alb[3], const double thr[3], double L[3], uint64_t *rays)
{
    *rays += rt->s->light_count;
    if (!mis) {
        float irr[3];
        rt_punctual_irradiance(rt, h->p, h->ng, irr);
        for (int k = 0; k < 3; k++) L[k] += thr[k] * alb[k] * irr[k];
        return;
    }
    const double pg = prev ? gather_area_pdf(prev, prev_n, h->p, h->ng) : 0.0;
    for (uint32_t i = 0, k = 0; i < rt->s->light_count; i++) {
        const int slot = k < mis->count && mis->index[k] == i;
        double e[3], w = 1.0;
        if (slot) {
            if (prev) {
                const double pl = light_area_pdf(rt, mis, k, h->p, h->ng);
                w = pg > 0 ? pg * pg / (pg * pg + pl * pl) : 0.0;
            }
            k++;
        }
        if (!(w > 0) || !rt_light_irradiance(rt, i, h->p, h->ng, e)) continue;
        for (int c = 0; c < 3; c++) L[c] += w * thr[c] * alb[c] * e[c];
    }
}

/* Adds to L the radiance (pipeline unit) that leaves the surface hit `first`
 * back along -dir, without that surface's own emission, by one path from it
 * on (rt.h). */
void rt_path_radiance_mis(const rt_scene *rt, rt_rng *rng, const rt_hit *first, const float dir[3], uint32_t max_depth,
                          uint32_t rr_depth, const rt_light_mis *mis, const float *prev, const float *prev_n,
                          double L[3], uint64_t *rays)
{
    double thr[3] = {1, 1, 1};
    rt_hit h = *first;
    float d[3] = {dir[0], dir[1], dir[2]}, e[3], pp[3], pn[3];
    const float *vp = prev, *vn = prev_n; /* the previous vertex (NULL: none) */
    for (uint32_t depth = 0; depth < 4096; depth++) {
        /* At the last vertex of a depth-limited path light sampling carries
         * the emitters alone (weight 1): no BSDF-sampled ray follows. */
        const int last = max_depth && depth + 1 >= max_depth;
        float alb[3], p[3];
        radm_scene_albedo_at(rt->s, h.tri, h.b1, h.b2, alb);
        float n[3] = {h.ng[0], h.ng[1], h.ng[2]};
        rt_offset(rt, h.p, n, p);
        if (rt->s->light_count) punctual_at(rt, mis, &h, vp, vn, alb, thr, L, rays);
        rt_light_sample ls;
        double u1 = rt_rng_next(rng), u2 = rt_rng_next(rng);
        if (rt_sample_emitter(rt, u1, u2, &ls)) {
            float w[3];
            for (int k = 0; k < 3; k++) w[k] = ls.p[k] - p[k];
            float d2 = rt_dot(w, w), dist = sqrtf(d2);
            if (dist > 0.0f) {
                for (int k = 0; k < 3; k++) w[k] /= dist;
                float cx = rt_dot(n, w), cy = -rt_dot(ls.n, w);
                const radm_material *lm = &rt->s->materials[rt->s->material[ls.tri]];
                if (lm->double_sided) cy = fabsf(cy);
                if (cx > 0.0f && cy > 0.0f) {
                    (*rays)++;
                    if (rt_visible(rt, p, w, dist * (1.0f - 1e-4f))) {
                        float le[3];
                        radm_scene_emission_at(rt->s, ls.tri, ls.b1, ls.b2, le);
                        double g = (double)cx * cy / (RT_PI * d2 * ls.pdf_area);
                        double pl = ls.pdf_area * d2 / cy, pb = cx / RT_PI;
                        if (!last) g *= pl * pl / (pl * pl + pb * pb);
                        for (int k = 0; k < 3; k++) L[k] += thr[k] * alb[k] * le[k] * g;
                    }
                }
            }
        }
        if (last) break;
        for (int k = 0; k < 3; k++) thr[k] *= alb[k];
        if (mis && mis->count) {
            /* the punctual lights' light reflected once more, reached from here */
            double ec[3] = {0, 0, 0};
            rt_light_connect(rt, mis, rng, h.p, n, ec, rays);
            for (int k = 0; k < 3; k++) L[k] += thr[k] * ec[k];
        }
        if (depth + 1 >= rr_depth) {
            double q = fmax(thr[0], fmax(thr[1], thr[2]));
            q = q > 0.95 ? 0.95 : q;
            if (!(rt_rng_next(rng) < q)) break;
            for (int k = 0; k < 3; k++) thr[k] /= q;
        }
        double r1 = rt_rng_next(rng), r2 = rt_rng_next(rng);
        double rr = sqrt(r1), phi = 2.0 * RT_PI * r2;
        float lx = (float)(rr * cos(phi)), ly = (float)(rr * sin(phi));
        float lz = (float)sqrt(fmax(0.0, 1.0 - r1));
        float t[3], bt[3];
        rt_onb(n, t, bt);
        for (int k = 0; k < 3; k++) d[k] = lx * t[k] + ly * bt[k] + lz * n[k];
        (*rays)++;
        memcpy(pp, h.p, sizeof pp);
        memcpy(pn, n, sizeof pn);
        vp = pp;
        vn = pn;
        if (!rt_intersect(rt, p, d, INFINITY, &h)) break;
        if (rt->emit_pdf_area[h.tri] > 0.0) {
            rt_emission_seen(rt, &h, d, e);
            if (e[0] > 0.0f || e[1] > 0.0f || e[2] > 0.0f) {
                double cy = fabs((double)rt_dot(h.ng, d)), cx = rt_dot(n, d);
                double pl = rt->emit_pdf_area[h.tri] * (double)h.t * h.t / fmax(cy, 1e-12);
                double pb = cx / RT_PI, wb = pb * pb / (pb * pb + pl * pl);
                for (int k = 0; k < 3; k++) L[k] += thr[k] * e[k] * wb;
            }
        }
    }
}


void rt_path_radiance(const rt_scene *rt, rt_rng *rng, const rt_hit *first, const float dir[3], uint32_t max_depth,
                      uint32_t rr_depth, double L[3], uint64_t *rays)
{
    rt_path_radiance_mis(rt, rng, first, dir, max_depth, rr_depth, NULL, NULL, NULL, L, rays);
}

static void trace_sample(const pt_job *j, rt_rng *rng, double px, double py, float out[3], uint64_t *rays,
                         int *saw_emitter)
{
    const rt_scene *rt = j->rt;
    float o[3], d[3];
    rt_camera_ray(&j->cam, j->width, j->height, px, py, o, d);
    rt_hit h;
    (*rays)++;
    if (!rt_intersect(rt, o, d, INFINITY, &h)) {
        out[0] = out[1] = out[2] = 0.0f;
        return;
    }
    float e[3];
    rt_emission_seen(rt, &h, d, e);
    if (e[0] > 0.0f || e[1] > 0.0f || e[2] > 0.0f) *saw_emitter = 1;
    double L[3] = {e[0], e[1], e[2]};
    rt_path_radiance(rt, rng, &h, d, j->max_depth, j->rr_depth, L, rays);
    for (int k = 0; k < 3; k++) out[k] = (float)L[k];
}

static void render_half(const pt_job *j, uint32_t row, uint32_t spp, uint64_t seed, float *img, uint64_t *rays)
{
    for (uint32_t x = 0; x < j->width; x++) {
        const uint64_t pixel = (uint64_t)row * j->width + x;
        rt_rng rng;
        rt_rng_seed(&rng, pixel, seed);
        double acc[3] = {0, 0, 0};
        int saw = 0;
        for (uint32_t s = 0; s < spp; s++) {
            double jx = rt_rng_next(&rng), jy = rt_rng_next(&rng);
            float v[3];
            trace_sample(j, &rng, x + jx, row + jy, v, rays, &saw);
            for (int k = 0; k < 3; k++) acc[k] += v[k];
        }
        for (int k = 0; k < 3; k++) img[pixel * 3 + (uint64_t)k] = spp ? (float)(acc[k] / spp) : 0.0f;
        if (saw) j->sees_emitter[pixel] = 1;
    }
}

static void pt_row(void *user, uint32_t row)
{
    pt_job *j = user;
    uint64_t rays = 0;
    render_half(j, row, j->spp_a, j->seed_a, j->a, &rays);
    if (j->spp_b) render_half(j, row, j->spp_b, j->seed_b, j->b, &rays);
    j->rays[row] = rays;
    unsigned done = atomic_fetch_add(&j->rows_done, 1u) + 1u;
    if (j->o->progress) j->o->progress(j->o->progress_user, done, j->height);
}

radm_result radm_pathtrace(const radm_scene *scene, const radm_pathtrace_options *opts, float *rgb,
                           radm_pathtrace_stats *stats, radm_error *err)
{
    const double t0 = radm_monotonic_seconds();
    radm_pathtrace_options o = *opts;
    if (!o.width) o.width = 256;
    if (!o.height) o.height = 256;
    if (!o.spp) o.spp = 64;
    if (!o.rr_depth) o.rr_depth = 3;
    if (o.camera >= 0 && (uint32_t)o.camera >= scene->camera_count && scene->camera_count)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "camera", UINT64_MAX,
                              "camera %d does not exist (the scene has %u)", o.camera, scene->camera_count);
    rt_scene rt;
    radm_result r = rt_create(scene, &rt, err);
    if (r != RADM_OK) return r;
    const size_t n = (size_t)o.width * o.height * 3;
    pt_job j;
    memset(&j, 0, sizeof j);
    j.rt = &rt;
    j.o = &o;
    j.width = o.width;
    j.height = o.height;
    j.rr_depth = o.rr_depth;
    j.max_depth = o.max_depth;
    j.spp_a = (o.spp + 1) / 2;
    j.spp_b = o.spp / 2;
    j.seed_a = o.seed;
    j.seed_b = o.seed * 0x9E3779B97F4A7C15ull + 0xD1B54A32D192ED03ull;
    j.a = malloc(sizeof(float) * n);
    j.b = calloc(n, sizeof(float));
    j.rays = calloc(o.height, sizeof(uint64_t));
    j.sees_emitter = calloc((size_t)o.width * o.height, 1);
    if (!j.a || !j.b || !j.rays || !j.sees_emitter) {
        free(j.sees_emitter);
        free(j.a);
        free(j.b);
        free(j.rays);
        rt_destroy(&rt);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "pathtrace", UINT64_MAX,
                              "out of memory for a %ux%u image", o.width, o.height);
    }
    atomic_init(&j.rows_done, 0u);
    rt_camera_setup(scene, o.camera, o.width, o.height, &j.cam);
    rt_parallel_rows(o.height, o.threads, pt_row, &j);

    double sd = 0.0, si = 0.0, sd_s = 0.0, si_s = 0.0, mean[3] = {0, 0, 0};
    uint32_t emitter_pixels = 0;
    for (size_t i = 0; i < n; i++) {
        double v = ((double)j.a[i] * j.spp_a + (double)j.b[i] * j.spp_b) / o.spp;
        rgb[i] = (float)v;
        double diff = (double)j.a[i] - j.b[i];
        sd += diff * diff;
        si += v * v;
        if (!j.sees_emitter[i / 3]) {
            sd_s += diff * diff;
            si_s += v * v;
        } else if (i % 3 == 0) {
            emitter_pixels++;
        }
        mean[i % 3] += v;
    }
    if (stats) {
        memset(stats, 0, sizeof *stats);
        stats->spp_a = j.spp_a;
        stats->spp_b = j.spp_b;
        if (j.spp_b && si > 0.0) {
            double rel = sqrt(sd / si);
            /* Each half's noise is rms(A - B) / sqrt(2); when the halves
             * have equal counts the average of both has half the variance
             * of one, so the output's noise is rms(A - B) / 2. */
            stats->noise_half_rel = rel / sqrt(2.0);
            stats->noise_rel = rel / 2.0;
        } else {
            stats->noise_half_rel = stats->noise_rel = -1.0;
        }
        /* The emitters are the brightest pixels by far (17 against 0.2 in
         * the Cornell box) and would hide the noise on the surfaces. */
        stats->noise_surface_rel = j.spp_b && si_s > 0.0 ? sqrt(sd_s / si_s) / 2.0 : -1.0;
        stats->emitter_pixels = emitter_pixels;
        for (int k = 0; k < 3; k++) stats->mean[k] = mean[k] / ((double)o.width * o.height);
        for (uint32_t y = 0; y < o.height; y++) stats->rays += j.rays[y];
        stats->seconds = radm_monotonic_seconds() - t0;
    }
    if (o.emitter_mask) memcpy(o.emitter_mask, j.sees_emitter, (size_t)o.width * o.height);
    free(j.a);
    free(j.b);
    free(j.rays);
    free(j.sees_emitter);
    rt_destroy(&rt);
    return RADM_OK;
}
