/* patchref.c: the path-traced reference of every patch (radm_render.h
 * radm_patch_reference_make).
 *
 * A patch stands for the real surface seen through its voxel face; its
 * reference is measured on that surface, at the points the bake samples it
 * by (rt_patch_surface: the look rays' hits, their normals turned toward the
 * face). At every point, cosine-weighted gathers, each continued by one path
 * of the path tracer (the same lights, materials and estimator as `radm
 * pathtrace`), give the indirect irradiance: the light that reached the
 * point after at least one bounce (the gather's first hit gives its reflected
 * light, never its emission). The direct irradiance at the same points
 * (punctual lights by shadow rays, emitters by the display's fixed pattern)
 * comes with it.
 *
 * The gathers are stratified: at each point the directions follow the 2-D
 * Halton sequence, randomly shifted (Cranley-Patterson), in two streams of
 * independent shifts. Each stream is an unbiased estimate and their
 * difference measures the noise: stratified, the paths are not independent
 * and their own spread would overstate it (1.25% against the 0.92% two
 * seeds showed, on the living room).
 *
 * Paths per patch: a first pass of min_paths for every patch measures the
 * noise; the count that brings the patch of median indirect light to the
 * target (the relative standard error of the luminance: the RMS of
 * |A - B| / (A + B) over the patches between the 40th and 60th percentile of
 * brightness) is then run for every patch, capped at max_paths. Every patch
 * draws from its own random streams (patch index, seed): the same numbers
 * for any thread count. */
#include <math.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

#include "radm_render.h"
#include "radm_scene.h"
#include "radm_common.h"
#include "rt.h"

#define SITE_POINTS 16u
#define PATCH_BLOCK 16u                /* patches per parallel task */
#define UNIT        (2u * SITE_POINTS) /* paths per round: both streams at every point */

typedef struct pr_job {
    const rt_scene *rt;
    const radm_asset *asset;
    const radm_patch_reference_options *o;
    radm_patch_reference *out;
    double *sum[2];                /* [stream], per patch: luminance sums (noise) */
    double *acc;                   /* per patch x 3: sums of the indirect values */
    uint32_t *hits;                /* per patch: gathers that met a surface */
    uint32_t paths_from, paths_to; /* this pass: path indices [from, to) */
    uint64_t *rays;                /* per task */
    rt_light_mis lights;           /* the point and spot lights, for the light-side strategy */
    atomic_uint done;              /* tasks finished, both passes */
    uint32_t total;                /* tasks of both passes */
} pr_job;

static double lum3(const double *v) { return (v[0] + v[1] + v[2]) / 3.0; }

static float *pts_p(const pr_job *j, uint32_t p) { return j->out->sample_p + (size_t)p * SITE_POINTS * 3; }
static float *pts_n(const pr_job *j, uint32_t p) { return j->out->sample_n + (size_t)p * SITE_POINTS * 3; }

/* The direct irradiance at patch p's points, their mean. */
static void patch_direct(const pr_job *j, uint32_t p)
{
    const float *sp = pts_p(j, p), *sn = pts_n(j, p);
    double acc[3] = {0, 0, 0};
    for (uint32_t k = 0; k < SITE_POINTS; k++) {
        float irr[3], ea[3] = {0, 0, 0};
        rt_punctual_irradiance(j->rt, sp + 3 * k, sn + 3 * k, irr);
        if (j->rt->emitter_count) rt_emitter_irradiance(j->rt, j->o->area_samples, sp + 3 * k, sn + 3 * k, ea);
        for (int c = 0; c < 3; c++) acc[c] += (double)irr[c] + ea[c];
    }
    for (int c = 0; c < 3; c++) j->out->direct[(size_t)p * 3 + c] = (float)(acc[c] / SITE_POINTS);
}

/* Paths [from, to) of patch p: path k is at point k mod SITE_POINTS, in
 * stream (k / SITE_POINTS) mod 2, the k / (2 SITE_POINTS)-th direction of
 * that point's sequence. Each is a cosine-weighted gather continued by one
 * path of the path tracer with the punctual lights' reflected light found by
 * two strategies at every vertex, combined by multiple importance sampling
 * (rt_path_radiance_mis): the next vertex's shadow ray, and a direction from
 * the light connected back (the hot spot a point light makes on a nearby
 * ceiling is found by the second: by gathering alone it is a rare huge
 * sample; the median patch of a lamp-lit room needed 4x the paths). */
static void gather(const pr_job *j, uint32_t p, uint64_t *rays)
{
    const rt_scene *rt = j->rt;
    double shift[2][SITE_POINTS][2];
    rt_rng rng;
    rt_rng_seed(&rng, p, j->o->seed ^ 0xA24BAED4963EE407ull);
    for (int b = 0; b < 2; b++)
        for (uint32_t q = 0; q < SITE_POINTS; q++) {
            shift[b][q][0] = rt_rng_next(&rng);
            shift[b][q][1] = rt_rng_next(&rng);
        }
    rt_rng_seed(&rng, p, j->o->seed + 0x51ED270B2A9F4C63ull * j->paths_from);
    double sum[2] = {0, 0}, acc[3] = {0, 0, 0};
    uint32_t hits = 0;
    for (uint32_t k = j->paths_from; k < j->paths_to; k++) {
        const uint32_t q = k % SITE_POINTS, b = (k / SITE_POINTS) & 1u, i = k / (2 * SITE_POINTS) + 1;
        const float *x = pts_p(j, p) + 3 * q, *n = pts_n(j, p) + 3 * q;
        float o[3], t[3], bt[3], d[3];
        rt_offset(rt, x, n, o);
        rt_onb(n, t, bt);
        double r1 = radm_halton(i, 2) + shift[b][q][0], r2 = radm_halton(i, 3) + shift[b][q][1];
        r1 -= floor(r1);
        r2 -= floor(r2);
        double rr = sqrt(r1), phi = 2.0 * RT_PI * r2;
        float lx = (float)(rr * cos(phi)), ly = (float)(rr * sin(phi)), lz = (float)sqrt(fmax(0.0, 1.0 - r1));
        for (int c = 0; c < 3; c++) d[c] = lx * t[c] + ly * bt[c] + lz * n[c];
        double L[3] = {0, 0, 0};
        rt_hit hit;
        (*rays)++;
        if (rt_intersect(rt, o, d, INFINITY, &hit)) {
            hits++;
            rt_path_radiance_mis(rt, &rng, &hit, d, j->o->bounces, 3, &j->lights, x, n, L, rays);
        }
        rt_light_connect(rt, &j->lights, &rng, x, n, L, rays);
        for (int c = 0; c < 3; c++) acc[c] += L[c];
        sum[b] += lum3(L);
    }
    for (int c = 0; c < 3; c++) j->acc[(size_t)p * 3 + c] += acc[c];
    j->sum[0][p] += sum[0];
    j->sum[1][p] += sum[1];
    j->hits[p] += hits;
}

static void pr_task(void *user, uint32_t task)
{
    pr_job *j = user;
    const uint32_t n = j->asset->meta.patch_count;
    uint64_t rays = 0;
    for (uint32_t p = task * PATCH_BLOCK; p < n && p < (task + 1) * PATCH_BLOCK; p++) {
        if (j->paths_from == 0) {
            j->out->points[p] = rt_patch_surface(j->rt, j->asset, p, SITE_POINTS, pts_p(j, p), pts_n(j, p));
            patch_direct(j, p);
        }
        /* a face that stands for no surface (none found behind it) has
         * nothing to measure: its points would be the face's own */
        if (j->out->points[p]) gather(j, p, &rays);
    }
    j->rays[task] += rays;
    const unsigned done = atomic_fetch_add(&j->done, 1u) + 1u;
    if (j->o->progress) j->o->progress(j->o->progress_user, (uint64_t)done * 1000u / j->total, 1000u);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Per patch: the relative standard error of the mean luminance from the
 * two streams' difference, |A - B| / (A + B) (one degree of freedom: a
 * rough figure per patch, a sound one over many); -1 where both are 0. */
static void patch_noise(const pr_job *j, uint32_t n, float *noise)
{
    for (uint32_t p = 0; p < n; p++) {
        const double a = j->sum[0][p], b = j->sum[1][p];
        noise[p] = a + b > 0 ? (float)(fabs(a - b) / (a + b)) : -1.0f;
    }
}

/* The noise of the patch of median indirect light: the RMS of the patches'
 * noise between the 40th and 60th percentile of brightness (of the lit
 * ones: a patch the light never reaches has no noise to measure). */
static double median_noise(const pr_job *j, uint32_t n, const float *noise)
{
    double *key = malloc(sizeof(double) * 2 * (n ? n : 1));
    if (!key) return -1.0;
    uint32_t m = 0;
    for (uint32_t p = 0; p < n; p++)
        if (noise[p] >= 0) {
            key[2 * m] = j->sum[0][p] + j->sum[1][p];
            key[2 * m + 1] = noise[p];
            m++;
        }
    double r = 0.0;
    if (m) {
        qsort(key, m, 2 * sizeof(double), cmp_double); /* by brightness (the first of each pair) */
        uint32_t a = (uint32_t)(0.4 * m), b = (uint32_t)(0.6 * m) + 1;
        if (b > m) b = m;
        double ss = 0;
        for (uint32_t k = a; k < b; k++) ss += key[2 * k + 1] * key[2 * k + 1];
        r = sqrt(ss / (b - a));
    }
    free(key);
    return r;
}

void radm_patch_reference_free(radm_patch_reference *r)
{
    if (!r) return;
    free(r->indirect);
    free(r->direct);
    free(r->noise);
    free(r->coverage);
    free(r->points);
    free(r->sample_p);
    free(r->sample_n);
    memset(r, 0, sizeof *r);
}

static void run_pass(pr_job *j, uint32_t from, uint32_t to, uint32_t threads)
{
    const uint32_t n = j->asset->meta.patch_count, tasks = (n + PATCH_BLOCK - 1) / PATCH_BLOCK;
    j->paths_from = from;
    j->paths_to = to;
    rt_parallel_rows(tasks, threads, pr_task, j);
}

static int alloc_out(radm_patch_reference *out, uint32_t n)
{
    const size_t n3 = (size_t)n * 3 + 1, pts = (size_t)n * SITE_POINTS * 3 + 1;
    out->indirect = calloc(n3, sizeof(float));
    out->direct = calloc(n3, sizeof(float));
    out->noise = calloc((size_t)n + 1, sizeof(float));
    out->coverage = calloc((size_t)n + 1, sizeof(float));
    out->points = calloc((size_t)n + 1, sizeof(uint32_t));
    out->sample_p = calloc(pts, sizeof(float));
    out->sample_n = calloc(pts, sizeof(float));
    return out->indirect && out->direct && out->noise && out->coverage && out->points && out->sample_p && out->sample_n;
}

radm_result radm_patch_reference_make(const struct radm_scene *scene, const struct radm_asset *asset,
                                      const radm_patch_reference_options *opts, radm_patch_reference *out,
                                      radm_error *err)
{
    const double t0 = radm_monotonic_seconds();
    memset(out, 0, sizeof *out);
    if (!scene || !asset || !opts)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "patch reference", UINT64_MAX, "NULL argument");
    radm_patch_reference_options o = *opts;
    if (!o.noise) o.noise = 0.01;
    if (!o.min_paths) o.min_paths = 256;
    if (!o.max_paths) o.max_paths = 16384;
    if (!o.area_samples) o.area_samples = 8;
    if (!o.seed) o.seed = 1;
    if (!(o.noise > 0.0 && o.noise <= 1.0) || o.min_paths > (1u << 24) || o.max_paths > (1u << 24))
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "patch reference", UINT64_MAX,
                              "noise %g outside (0, 1] or more than 2^24 paths a patch", o.noise);
    const uint32_t unit = UNIT;
    o.min_paths = (o.min_paths + unit - 1) / unit * unit;
    o.max_paths = o.max_paths / unit * unit;
    if (o.max_paths < o.min_paths) o.max_paths = o.min_paths;
    const uint32_t n = asset->meta.patch_count, tasks = (n + PATCH_BLOCK - 1) / PATCH_BLOCK;
    out->count = n;
    out->samples_per_patch = SITE_POINTS;
    pr_job j;
    memset(&j, 0, sizeof j);
    int ok = alloc_out(out, n);
    j.acc = calloc((size_t)n * 3 + 1, sizeof(double));
    j.hits = calloc((size_t)n + 1, sizeof(uint32_t));
    j.sum[0] = calloc((size_t)n + 1, sizeof(double));
    j.sum[1] = calloc((size_t)n + 1, sizeof(double));
    ok = ok && j.acc && j.hits && j.sum[0] && j.sum[1];
    j.rays = calloc((size_t)tasks + 1, sizeof(uint64_t));
    rt_scene rt;
    memset(&rt, 0, sizeof rt);
    radm_result r = RADM_OK;
    if (!ok || !j.rays)
        r = radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "patch reference", UINT64_MAX,
                           "out of memory for %u patches", n);
    if (r == RADM_OK) r = rt_create(scene, &rt, err);
    if (r == RADM_OK) {
        j.rt = &rt;
        j.asset = asset;
        j.o = &o;
        j.out = out;
        rt_light_mis_init(scene, &j.lights);
        const uint32_t threads = o.threads ? o.threads : rt_default_threads();
        atomic_init(&j.done, 0u);
        j.total = 2 * tasks;
        run_pass(&j, 0, o.min_paths, threads);
        patch_noise(&j, n, out->noise);
        const double med = median_noise(&j, n, out->noise);
        uint32_t paths = o.min_paths;
        if (med > o.noise) {
            const double want = fmin(ceil((double)o.min_paths * (med / o.noise) * (med / o.noise)), o.max_paths);
            paths = (uint32_t)(ceil(want / unit) * unit);
            if (paths > o.max_paths) paths = o.max_paths;
            if (paths > o.min_paths) run_pass(&j, o.min_paths, paths, threads);
        }
        if (o.progress) o.progress(o.progress_user, 1000u, 1000u);
        patch_noise(&j, n, out->noise);
        out->median_noise = median_noise(&j, n, out->noise);
        out->paths = paths;
        for (size_t i = 0; i < (size_t)n * 3; i++) out->indirect[i] = (float)(j.acc[i] / paths);
        for (uint32_t p = 0; p < n; p++) out->coverage[p] = (float)j.hits[p] / (float)paths;
        for (uint32_t t = 0; t < tasks; t++) out->rays += j.rays[t];
        rt_destroy(&rt);
    }
    free(j.acc);
    free(j.hits);
    free(j.sum[0]);
    free(j.sum[1]);
    free(j.rays);
    if (r != RADM_OK) radm_patch_reference_free(out);
    out->seconds = radm_monotonic_seconds() - t0;
    return r;
}
