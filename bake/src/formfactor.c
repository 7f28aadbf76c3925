/* Form factors of the patch model by rays against the real triangles (see
 * radm_formfactor.h): each patch's rays from the surface it stands for,
 * each hit given to the patch whose surface it lands on, each row once over
 * pthreads; reciprocity, the balancing to each row's own coverage, the row
 * check. */
#include "radm_formfactor.h"
#include "radm_linalg.h"

#include "radm_common.h"
#include "radm_parallel.h"
#include "rtscene.h"
#include "voxgrid.h"

#include <math.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

#define RADM_PI 3.14159265358979323846

struct radm_ff_context {
    uint32_t n;
    const radm_patch_set *set;
    const radm_scene *scene;
    radm_voxgrid grid; /* borrows the set's occupancy */
    radm_raytrace rt;  /* the scene's triangles in voxel units */
    uint32_t rays;     /* per patch */
};

/* ---- the exact point-to-polygon form factor (the tests' analytic answers) -- */

/* Contour integral of an already-clipped polygon (vertices relative to x). */
static double contour(const double nx[3], const double (*r)[3], int n)
{
    double sum = 0;
    for (int k = 0; k < n; k++) {
        const double *a = r[k], *b = r[(k + 1) % n];
        double c[3];
        radm_cross3(a, b, c);
        double cl = sqrt(radm_dot3(c, c));
        if (!(cl > 0)) continue;
        double th = atan2(cl, radm_dot3(a, b)); /* accurate for small angles, unlike acos */
        sum += th * radm_dot3(nx, c) / cl;
    }
    double f = -sum / (2.0 * RADM_PI);
    return f > 0 ? f : 0.0;
}

/* Clips polygon (relative to x) to the half-space r . nx >= 0. */
static int clip_hemi(const double nx[3], const double (*in)[3], int n, double (*out)[3])
{
    int m = 0;
    for (int k = 0; k < n; k++) {
        const double *a = in[k], *b = in[(k + 1) % n];
        double da = radm_dot3(a, nx), db = radm_dot3(b, nx);
        if (da >= 0) memcpy(out[m++], a, sizeof(double) * 3);
        if ((da >= 0) != (db >= 0)) {
            double t = da / (da - db);
            for (int d = 0; d < 3; d++) out[m][d] = a[d] + t * (b[d] - a[d]);
            m++;
        }
    }
    return m;
}

double radm_ff_point_polygon(const double x[3], const double nx[3], const double (*poly)[3], int n)
{
    if (n < 3 || n > 12) return 0.0;
    double np[3] = {0, 0, 0};
    for (int k = 0; k < n; k++) { /* Newell normal */
        const double *a = poly[k], *b = poly[(k + 1) % n];
        np[0] += (a[1] - b[1]) * (a[2] + b[2]);
        np[1] += (a[2] - b[2]) * (a[0] + b[0]);
        np[2] += (a[0] - b[0]) * (a[1] + b[1]);
    }
    double rel[12][3], cl[16][3];
    for (int k = 0; k < n; k++)
        for (int d = 0; d < 3; d++) rel[k][d] = poly[k][d] - x[d];
    if (!(-radm_dot3(rel[0], np) > 0)) return 0.0; /* x behind or in the polygon's plane */
    int m = clip_hemi(nx, (const double(*)[3])rel, n, cl);
    if (m < 3) return 0.0;
    return contour(nx, (const double(*)[3])cl, m);
}

/* ---- context ------------------------------------------------------------- */

radm_result radm_ff_context_create(const radm_scene *scene, const radm_patch_set *set, const radm_ff_options *opts,
                                   radm_ff_context **out, radm_error *err)
{
    *out = NULL;
    if (!scene || !set)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "form factors", UINT64_MAX,
                              "the form factors need the scene and its patches");
    radm_ff_context *c = calloc(1, sizeof *c);
    if (!c) return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "form factors", UINT64_MAX, "out of memory");
    c->n = set->count;
    c->set = set;
    c->scene = scene;
    c->rays = opts && opts->rays ? opts->rays : RADM_FF_DEFAULT_RAYS;
    if (opts && opts->quality >= 2 && !opts->rays) c->rays *= 4;
    memcpy(c->grid.dims, set->dims, sizeof c->grid.dims);
    c->grid.count = (uint64_t)set->dims[0] * set->dims[1] * set->dims[2];
    c->grid.occ = set->occupancy;
    c->grid.reach = set->reach;
    radm_result r = radm_raytrace_build(&c->rt, scene, set->origin, set->voxel_size, err);
    if (r != RADM_OK) {
        free(c);
        return r;
    }
    *out = c;
    return RADM_OK;
}

void radm_ff_context_destroy(radm_ff_context *ctx)
{
    if (!ctx) return;
    radm_raytrace_release(&ctx->rt);
    free(ctx);
}

uint32_t radm_ff_rays(const radm_ff_context *ctx) { return ctx->rays; }

/* ---- where a ray lands ------------------------------------------------------ */

static int occupied(const radm_ff_context *ctx, const int64_t v[3])
{
    const uint32_t *d = ctx->set->dims;
    for (int k = 0; k < 3; k++)
        if (v[k] < 0 || v[k] >= (int64_t)d[k]) return 0;
    if (!ctx->set->occupancy) return 0;
    return radm_voxgrid_bit(ctx->grid.occ,
                            radm_voxgrid_linear(&ctx->grid, (uint64_t)v[0], (uint64_t)v[1], (uint64_t)v[2]));
}

static int64_t find(const radm_ff_context *ctx, int64_t i, int64_t j, int64_t k, int axis)
{
    if (i < INT32_MIN || i > INT32_MAX || j < INT32_MIN || j > INT32_MAX || k < INT32_MIN || k > INT32_MAX) return -1;
    return radm_patches_find(ctx->set, (int32_t)i, (int32_t)j, (int32_t)k, axis);
}

/* The face the ray o + t d entered the occupied voxels through last before
 * t_hit: the crossing from an empty voxel into an occupied one that is a
 * patch (its empty side reachable). -1 when there is none. */
static int64_t entry_face(const radm_ff_context *ctx, const double o[3], const double d[3], double t_hit)
{
    int64_t v[3], step[3];
    double tmax[3], tdelta[3];
    for (int k = 0; k < 3; k++) {
        v[k] = (int64_t)floor(o[k]);
        step[k] = d[k] > 0 ? 1 : -1;
        const double nb = d[k] > 0 ? (double)(v[k] + 1) : (double)v[k];
        tmax[k] = d[k] != 0 ? (nb - o[k]) / d[k] : INFINITY;
        tdelta[k] = d[k] != 0 ? fabs(1.0 / d[k]) : INFINITY;
    }
    int64_t face = -1;
    int prev = occupied(ctx, v);
    const uint64_t limit = (uint64_t)ctx->set->dims[0] + ctx->set->dims[1] + ctx->set->dims[2] + 3;
    for (uint64_t it = 0; it < limit; it++) {
        const int ax = tmax[0] < tmax[1] ? (tmax[0] < tmax[2] ? 0 : 2) : (tmax[1] < tmax[2] ? 1 : 2);
        if (!(tmax[ax] <= t_hit)) break;
        v[ax] += step[ax];
        tmax[ax] += tdelta[ax];
        const int occ = occupied(ctx, v);
        if (occ && !prev) {
            /* stepping +ax enters through the voxel's -ax face (axis 2 ax + 1) */
            const int64_t f = find(ctx, v[0], v[1], v[2], 2 * ax + (step[ax] > 0 ? 1 : 0));
            if (f >= 0 && (!ctx->set->sample_p || ctx->set->patches[f].samples)) face = f; /* one with a surface */
        }
        prev = occ;
    }
    return face;
}

/* The patch a hit at y (voxel units) on a surface of unit normal n (facing
 * the ray) belongs to, in the order of radm_formfactor.h: the nearest face
 * of its orientation around it that it sees (radm_patches_member), else,
 * buried surface, the face the ray came in through; -1 when none. */
static int64_t landing(const radm_ff_context *ctx, const double o[3], const double d[3], double t, const double y[3],
                       const double n[3], int *rule)
{
    const int64_t f = radm_patches_member(ctx->set, &ctx->rt, y, n, ctx->set->sample_p != NULL);
    if (f >= 0) {
        *rule = RADM_FF_RULE_MEMBER;
        return f;
    }
    const int64_t e = entry_face(ctx, o, d, t);
    *rule = e >= 0 ? RADM_FF_RULE_ENTRY : RADM_FF_RULE_CARRIED;
    return e;
}

/* ---- a patch's rays ------------------------------------------------------- */

static uint64_t mix64(uint64_t z)
{
    z += 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* Patch i's sample point q (voxel units) and normal: its surface's, or for
 * an edge-on patch the face's own Halton points with the face's normal. */
static void sample_point(const radm_ff_context *ctx, uint32_t i, uint32_t q, double p[3], double n[3])
{
    const radm_patch_set *s = ctx->set;
    const radm_bake_patch *P = &s->patches[i];
    if (P->samples && s->sample_p) {
        const float *sp = s->sample_p + ((size_t)i * RADM_PATCH_SAMPLES + q % P->samples) * 3;
        const float *sn = s->sample_n + ((size_t)i * RADM_PATCH_SAMPLES + q % P->samples) * 3;
        for (int k = 0; k < 3; k++) {
            p[k] = sp[k];
            n[k] = sn[k];
        }
        return;
    }
    const int dim = P->axis / 2, t1 = (dim + 1) % 3, t2 = (dim + 2) % 3;
    const double sgn = (P->axis & 1) ? -1.0 : 1.0;
    p[dim] = (double)P->voxel[dim] + (sgn > 0 ? 1.0 : 0.0);
    p[t1] = (double)P->voxel[t1] + radm_halton(q + 1, 2);
    p[t2] = (double)P->voxel[t2] + radm_halton(q + 1, 3);
    n[dim] = sgn;
    n[t1] = n[t2] = 0.0;
}

/* The first hit of the ray o + t d: 1 with y, its unit normal facing the
 * ray and the triangle, 0 for none (or a degenerate triangle). */
static int first_hit(const radm_ff_context *ctx, const double o[3], const double d[3], double *t, double y[3],
                     double n[3], uint32_t *tri, float *b1, float *b2)
{
    if (!radm_rt_first_hit(&ctx->rt, o, d, 1e30, tri, t, b1, b2)) return 0;
    const float *q = ctx->scene->positions + 9 * (size_t)*tri;
    double e1[3], e2[3];
    for (int c = 0; c < 3; c++) {
        e1[c] = (double)q[3 + c] - q[c];
        e2[c] = (double)q[6 + c] - q[c];
        y[c] = o[c] + *t * d[c];
    }
    radm_cross3(e1, e2, n);
    const double hl = sqrt(radm_dot3(n, n));
    if (!(hl > 0)) return 0;
    const double flip = radm_dot3(n, d) > 0 ? -1.0 / hl : 1.0 / hl;
    for (int c = 0; c < 3; c++) n[c] *= flip;
    return 1;
}

/* A cosine-distributed direction about unit n from the pair (u1, u2). */
static void cosine_dir(const double n[3], double u1, double u2, double d[3])
{
    double t1[3], t2[3];
    const double a[3] = {fabs(n[0]) < 0.9 ? 1.0 : 0.0, fabs(n[0]) < 0.9 ? 0.0 : 1.0, 0.0};
    radm_cross3(n, a, t1);
    const double l1 = sqrt(radm_dot3(t1, t1));
    for (int c = 0; c < 3; c++) t1[c] /= l1;
    radm_cross3(n, t1, t2);
    const double r = sqrt(u1), ph = 2.0 * RADM_PI * u2, z = sqrt(fmax(0.0, 1.0 - u1));
    for (int c = 0; c < 3; c++) d[c] = r * cos(ph) * t1[c] + r * sin(ph) * t2[c] + z * n[c];
}

/* Reflections carried through surface no patch stands for, at most. */
#define CARRY_MAX 8

/* The first leg of ray k from p (unit normal n, voxel units; the sequence
 * shifted by sh): 0 when it meets nothing; else 1 with its hit
 * (y, the normal hn facing the ray, the triangle and barycentrics), the
 * patch the hit belongs to in *j (-1: surface no patch stands for) and the
 * rule that said so. o and d are the leg's origin and direction. */
static int first_leg(const radm_ff_context *ctx, const double p[3], const double n[3], uint32_t k, const double *sh,
                     double o[3], double d[3], double y[3], double hn[3], uint32_t *tri, float *b1, float *b2,
                     int64_t *j, int *rule)
{
    double u1 = radm_halton(k + 1, 5) + sh[0], u2 = radm_halton(k + 1, 7) + sh[1], t;
    cosine_dir(n, u1 - floor(u1), u2 - floor(u2), d);
    const double off = radm_rt_lift(p);
    for (int c = 0; c < 3; c++) o[c] = p[c] + off * n[c];
    if (!first_hit(ctx, o, d, &t, y, hn, tri, b1, b2)) return 0;
    *j = landing(ctx, o, d, t, y, hn, rule);
    return 1;
}

/* One ray from p (unit normal n, voxel units) in direction number k of the
 * sequence shifted by sh: the patch it lands on (through at most CARRY_MAX
 * reflections off surface no patch stands for, its albedo carried in *w),
 * RADM_FF_SKY, RADM_FF_LOST, or self when it is still among such surfaces. */
static uint32_t trace_one(const radm_ff_context *ctx, const double p[3], const double n[3], uint32_t k,
                          const double *sh, uint32_t self, float *w)
{
    static const uint32_t carry_base[CARRY_MAX][2] = {{11, 13}, {17, 19}, {23, 29}, {31, 37},
                                                      {41, 43}, {47, 53}, {59, 61}, {67, 71}};
    double o[3], d[3], y[3], hn[3], t;
    uint32_t tri;
    float b1, b2;
    int64_t j;
    int rule;
    *w = 1.0f;
    if (!first_leg(ctx, p, n, k, sh, o, d, y, hn, &tri, &b1, &b2, &j, &rule)) return RADM_FF_SKY;
    for (int carry = 0;; carry++) {
        if (j >= 0) return (uint32_t)j;
        /* surface no patch stands for: its reflection carries the light on */
        float alb[3];
        radm_scene_albedo_at(ctx->scene, tri, b1, b2, alb);
        *w *= (alb[0] + alb[1] + alb[2]) / 3.0f;
        if (!(*w > 0.0f)) return RADM_FF_LOST;
        if (carry == CARRY_MAX) return self; /* still among them */
        const double u1 = radm_halton(k + 1, carry_base[carry][0]) + sh[2 + 2 * carry];
        const double u2 = radm_halton(k + 1, carry_base[carry][1]) + sh[3 + 2 * carry];
        cosine_dir(hn, u1 - floor(u1), u2 - floor(u2), d);
        const double off2 = radm_rt_lift(y);
        for (int c = 0; c < 3; c++) o[c] = y[c] + off2 * hn[c];
        if (!first_hit(ctx, o, d, &t, y, hn, &tri, &b1, &b2)) return RADM_FF_SKY;
        j = landing(ctx, o, d, t, y, hn, &rule);
    }
}

/* The rows' sequences: row i is number ROW_SEED ^ i. */
#define ROW_SEED 0x5851F42D4C957F2Dull

/* The per-ray shifts of a sequence numbered seed (Cranley-Patterson). */
static void ray_shifts(uint64_t seed, double sh[2 + 2 * CARRY_MAX])
{
    const uint64_t h = mix64(seed);
    for (int q = 0; q < 2 + 2 * CARRY_MAX; q++)
        sh[q] = (double)(mix64(h + 0x9E3779B97F4A7C15ull * (uint64_t)q) >> 11) * (1.0 / 9007199254740992.0);
}

void radm_formfactor_trace(const radm_ff_context *ctx, uint32_t i, uint32_t *target, float *weight)
{
    const radm_bake_patch *P = &ctx->set->patches[i];
    if (ctx->set->sample_p && !P->samples) { /* a face that stands for no surface: no row */
        for (uint32_t k = 0; k < ctx->rays; k++) {
            target[k] = RADM_FF_SKY;
            weight[k] = 0.0f;
        }
        return;
    }
    const uint32_t S = P->samples && ctx->set->sample_p ? P->samples : RADM_PATCH_SAMPLES;
    double sh[2 + 2 * CARRY_MAX];
    ray_shifts(ROW_SEED ^ i, sh);
    for (uint32_t k = 0; k < ctx->rays; k++) {
        double p[3], n[3];
        sample_point(ctx, i, k % S, p, n);
        float w;
        const uint32_t out = trace_one(ctx, p, n, k, sh, i, &w);
        target[k] = out;
        weight[k] = out < RADM_FF_LOST ? w : 0.0f;
    }
}

int radm_formfactor_first_hit(const radm_ff_context *ctx, uint32_t i, uint32_t k, radm_ff_hit *hit)
{
    memset(hit, 0, sizeof *hit);
    hit->target = RADM_FF_SKY;
    if (i >= ctx->n) return 0;
    const radm_bake_patch *P = &ctx->set->patches[i];
    if (ctx->set->sample_p && !P->samples) return 0;
    const uint32_t S = P->samples && ctx->set->sample_p ? P->samples : RADM_PATCH_SAMPLES;
    double sh[2 + 2 * CARRY_MAX], p[3], n[3], o[3], d[3];
    ray_shifts(ROW_SEED ^ i, sh);
    sample_point(ctx, i, k % S, p, n);
    int64_t j;
    if (!first_leg(ctx, p, n, k, sh, o, d, hit->y, hit->n, &hit->tri, &hit->b1, &hit->b2, &j, &hit->rule)) return 0;
    hit->target = j >= 0 ? (uint32_t)j : RADM_FF_LOST;
    return 1;
}

int64_t radm_formfactor_member(const radm_ff_context *ctx, const double y[3], const double n[3])
{
    return radm_patches_member(ctx->set, &ctx->rt, y, n, ctx->set->sample_p != NULL);
}

int radm_formfactor_exposed(const radm_ff_context *ctx, const double y[3], const double n[3])
{
    if (radm_formfactor_member(ctx, y, n) >= 0) return 1;
    const double off = radm_rt_lift(y);
    const double o[3] = {y[0] + off * n[0], y[1] + off * n[1], y[2] + off * n[2]};
    static const int step[7][3] = {{0, 0, 0}, {1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    for (int q = 0; q < 7; q++) {
        int64_t v[3];
        int inside = 1;
        for (int d = 0; d < 3; d++) {
            v[d] = (int64_t)floor(o[d]) + step[q][d];
            inside = inside && v[d] >= 0 && v[d] < (int64_t)ctx->grid.dims[d];
        }
        if (!inside || !ctx->grid.reach) continue;
        const uint64_t lin = radm_voxgrid_linear(&ctx->grid, (uint64_t)v[0], (uint64_t)v[1], (uint64_t)v[2]);
        if (!radm_voxgrid_bit(ctx->grid.reach, lin)) continue; /* occupied, or a cavity nothing reaches */
        const double c[3] = {(double)v[0] + 0.5, (double)v[1] + 0.5, (double)v[2] + 0.5};
        if (!radm_rt_blocked(&ctx->rt, o, c)) return 1;
    }
    return 0;
}

void radm_formfactor_gather(const radm_ff_context *ctx, const double p[3], const double n[3], uint64_t seed,
                            uint32_t rays, uint32_t *target, float *weight)
{
    double sh[2 + 2 * CARRY_MAX];
    ray_shifts(0xA0761D6478BD642Full ^ seed, sh);
    for (uint32_t k = 0; k < rays; k++) {
        float w;
        const uint32_t out = trace_one(ctx, p, n, k, sh, RADM_FF_LOST, &w);
        target[k] = out;
        weight[k] = out < RADM_FF_LOST ? w : 0.0f;
    }
}

uint64_t radm_formfactor_rows(const radm_ff_context *ctx, uint32_t r0, uint32_t r1, float *rows)
{
    const uint32_t n = ctx->n, R = ctx->rays;
    uint32_t *target = malloc(sizeof(uint32_t) * (R ? R : 1));
    float *weight = malloc(sizeof(float) * (R ? R : 1));
    if (!target || !weight) {
        free(target);
        free(weight);
        return 0;
    }
    for (uint32_t i = r0; i < r1; i++) {
        float *row = rows + (size_t)(i - r0) * n;
        memset(row, 0, sizeof(float) * n);
        radm_formfactor_trace(ctx, i, target, weight);
        for (uint32_t k = 0; k < R; k++)
            if (target[k] < n) row[target[k]] += weight[k];
        for (uint32_t j = 0; j < n; j++) row[j] /= (float)R;
    }
    free(target);
    free(weight);
    return (uint64_t)(r1 - r0) * R;
}

/* ---- threads ------------------------------------------------------------- */

typedef struct ff_job {
    const radm_ff_context *ctx;
    float *F;
    double *cov;    /* per row: the share of its rays that landed */
    uint64_t *lost; /* per row */
    radm_ff_progress_fn progress;
    void *user;
    atomic_int oom; /* a task could not get its ray buffers */
} ff_job;

#define ROW_BLOCK 16u

/* Rows [r0, r1): each row's rays' weights per patch, as F_ij = landed / R. */
static void run_rows(ff_job *j, uint32_t r0, uint32_t r1, uint32_t *target, float *weight)
{
    const radm_ff_context *ctx = j->ctx;
    const uint32_t n = ctx->n, R = ctx->rays;
    for (uint32_t i = r0; i < r1; i++) {
        float *row = j->F + (size_t)i * n;
        radm_formfactor_trace(ctx, i, target, weight);
        double landed = 0;
        uint32_t lost = 0;
        for (uint32_t k = 0; k < R; k++) {
            if (target[k] < n) {
                row[target[k]] += weight[k];
                landed += weight[k];
            } else if (target[k] == RADM_FF_LOST) {
                lost++;
            }
        }
        for (uint32_t c = 0; c < n; c++) row[c] /= (float)R;
        j->cov[i] = landed / R;
        j->lost[i] = lost;
    }
}

/* Task t: the rows of block t. */
static void ff_task(void *arg, uint32_t t)
{
    ff_job *j = arg;
    const uint32_t n = j->ctx->n, r0 = t * ROW_BLOCK, r1 = n - r0 > ROW_BLOCK ? r0 + ROW_BLOCK : n;
    uint32_t *target = malloc(sizeof(uint32_t) * (j->ctx->rays ? j->ctx->rays : 1));
    float *weight = malloc(sizeof(float) * (j->ctx->rays ? j->ctx->rays : 1));
    if (target && weight)
        run_rows(j, r0, r1, target, weight);
    else
        atomic_store(&j->oom, 1);
    free(target);
    free(weight);
}

/* The caller's progress after each of its blocks; nonzero: cancelled. */
static int ff_tick(void *arg, uint32_t done)
{
    ff_job *j = arg;
    const uint32_t n = j->ctx->n;
    if (atomic_load(&j->oom)) return 1;
    if (!j->progress) return 0;
    const double rows = fmin((double)done * ROW_BLOCK, (double)n);
    return j->progress(j->user, 0.95 * (n ? rows / n : 1.0));
}

/* out[i] = sum_j F_ij d_j (d NULL: the row sums), float64, each row by one
 * thread in column order: the same doubles for any thread count. */
typedef struct rows_job {
    const float *F;
    uint32_t n;
    const double *d;
    double *out;
    float *scale_F; /* not NULL: F_ij <- d_i F_ij d_j instead */
} rows_job;

/* Task t: rows 64 t .. 64 t + 63. */
static void rows_task(void *arg, uint32_t t)
{
    rows_job *j = arg;
    const uint32_t n = j->n;
    for (uint32_t i = t * 64u; i < t * 64u + 64u && i < n; i++) {
        if (j->scale_F) {
            float *row = j->scale_F + (size_t)i * n;
            for (uint32_t c = 0; c < n; c++) row[c] = (float)((double)row[c] * j->d[i] * j->d[c]);
            continue;
        }
        const float *row = j->F + (size_t)i * n;
        double acc = 0;
        if (j->d)
            for (uint32_t c = 0; c < n; c++) acc += (double)row[c] * j->d[c];
        else
            for (uint32_t c = 0; c < n; c++) acc += row[c];
        j->out[i] = acc;
    }
}

static void rows_run(rows_job *j, uint32_t threads) { radm_parallel_for(rows_task, j, (j->n + 63u) / 64u, threads); }

/* The symmetric scaling F_ij <- d_i F_ij d_j that brings each row sum into
 * the band its own coverage allows: c_i +- 2 sigma_i, sigma_i = sqrt(c_i (1 -
 * c_i) / rays) (binomial). A closed room has c_i = 1, sigma_i = 0: its rows
 * become exactly 1. F stays symmetric. */
double radm_formfactor_row_target(double rowsum, double coverage, uint32_t rays)
{
    double sig = rays ? 2.0 * sqrt(fmax(0.0, coverage * (1.0 - coverage)) / rays) : 0.0;
    return fmin(fmin(fmax(rowsum, coverage - sig), coverage + sig), 1.0);
}

static double balance(float *F, uint32_t n, const double *cov, uint32_t rays, uint32_t threads)
{
    double *d = malloc((n ? n : 1) * sizeof *d), *s = malloc((n ? n : 1) * sizeof *s);
    double *t = malloc((n ? n : 1) * sizeof *t);
    double worst = 0;
    if (!d || !s || !t) {
        free(d);
        free(s);
        free(t);
        return NAN;
    }
    rows_job rj;
    memset(&rj, 0, sizeof rj);
    rj.F = F;
    rj.n = n;
    rj.out = s;
    rows_run(&rj, threads); /* s: the row sums */
    for (uint32_t i = 0; i < n; i++) {
        t[i] = radm_formfactor_row_target(s[i], cov[i], rays);
        d[i] = 1.0;
    }
    for (int it = 0; it < 30; it++) {
        double err = 0;
        rj.d = d;
        rows_run(&rj, threads);
        for (uint32_t i = 0; i < n; i++) s[i] *= d[i];
        for (uint32_t i = 0; i < n; i++) {
            if (!(s[i] > 0) || !(t[i] > 0)) continue;
            double r = t[i] / s[i];
            err = fmax(err, fabs(r - 1.0));
            d[i] *= sqrt(r);
        }
        if (err < 1e-5) break;
    }
    for (uint32_t i = 0; i < n; i++) worst = fmax(worst, fabs(d[i] - 1.0));
    rj.d = d;
    rj.scale_F = F;
    rows_run(&rj, threads);
    free(d);
    free(s);
    free(t);
    return worst;
}

static void row_stats(const float *F, uint32_t n, double *mn, double *mean, double *mx, uint32_t *over,
                      uint32_t *over_tol)
{
    *mn = n ? 1e300 : 0;
    *mx = *mean = 0;
    *over = *over_tol = 0;
    for (uint32_t i = 0; i < n; i++) {
        double acc = 0;
        for (uint32_t j = 0; j < n; j++) acc += F[(size_t)i * n + j];
        *mn = fmin(*mn, acc);
        *mx = fmax(*mx, acc);
        *mean += acc;
        if (acc > 1.0 + 1e-6) (*over)++; /* not float rounding of an exact 1 */
        if (acc > 1.0 + RADM_FF_ROWSUM_TOLERANCE) (*over_tol)++;
    }
    if (n) *mean /= n;
}

/* The area of the surface each patch stands for, in faces, from the rays
 * themselves: reciprocity A_i a_ij = A_j a_ji summed over j gives
 * A_i c_i = sum_j A_j a_ji (c_i = sum_j a_ij, the patch's coverage): how
 * much of the others' rays land on it against how much of its own land on
 * them. That says little where a patch's rays mostly meet the sky (c_i of
 * 0.01: 20 rays), so each step weighs it against the geometric estimate
 * A0_i (radm_formfactor_area_prior) counted as AREA_PRIOR_WEIGHT rays:
 * A_i = (sum_j A_j a_ji + w A0_i) / (c_i + w), w = AREA_PRIOR_WEIGHT / R.
 * Two steps from A0 (one row order: the same doubles for any thread count),
 * within [1/64, 16] faces; a patch that sees nothing keeps A0. The strip of
 * a block's top in an edge voxel gets a quarter of a face, a slope more
 * than one. The plain fixed point from one face each (before) made a roof
 * top of coverage 0.03 and the 10 cm riser on it oscillate (1 -> 12 -> 1.2
 * and 0.09 -> 0.93 -> 0.10 faces) and reciprocity then cut the riser's row
 * (Sponza with the sun: the exact patch model 0.83 of the path tracer's
 * light per patch; 0.92 with this); an open roof's faces came out at
 * 0.5-1.4 faces (test_areas_open_kerb). */
#define AREA_STEPS        2
#define AREA_PRIOR_RAYS   64u
#define AREA_PRIOR_DEPTH  3.0   /* voxels: as deep as the patches' samples are looked for */
#define AREA_PRIOR_WEIGHT 128.0 /* rays */

double radm_formfactor_area_prior(const radm_ff_context *ctx, uint32_t i)
{
    if (i >= ctx->n) return 0.0;
    const radm_bake_patch *P = &ctx->set->patches[i];
    if (!P->samples) return 1.0;
    const int dim = P->axis / 2, t1 = (dim + 1) % 3, t2 = (dim + 2) % 3;
    const double sgn = (P->axis & 1) ? -1.0 : 1.0;
    const double plane = (double)P->voxel[dim] + (sgn > 0 ? 1.0 : 0.0);
    double acc = 0;
    for (uint32_t k = 1; k <= AREA_PRIOR_RAYS; k++) {
        double o[3], d[3] = {0, 0, 0};
        o[dim] = plane + sgn * 1e-4;
        o[t1] = (double)P->voxel[t1] + radm_halton(k, 2);
        o[t2] = (double)P->voxel[t2] + radm_halton(k, 3);
        d[dim] = -sgn;
        uint32_t tri;
        double t, y[3], c[3];
        float b1, b2;
        if (!first_hit(ctx, o, d, &t, y, c, &tri, &b1, &b2) || t > AREA_PRIOR_DEPTH + 1e-4) continue;
        if (radm_patches_member(ctx->set, &ctx->rt, y, c, 1) != (int64_t)i) continue;
        acc += fmin(1.0 / fmax(fabs(c[dim]), 1e-9), 8.0);
    }
    return fmin(fmax(acc / AREA_PRIOR_RAYS, 1.0 / 64.0), 16.0);
}

double radm_formfactor_area_step(double incoming, double coverage, double prior, uint32_t rays)
{
    const double w = rays ? AREA_PRIOR_WEIGHT / rays : 1.0;
    return fmin(fmax((incoming + w * prior) / (coverage + w), 1.0 / 64.0), 16.0);
}

typedef struct prior_job {
    const radm_ff_context *ctx;
    double *A0;
} prior_job;

/* Task t: patches 64 t .. 64 t + 63 (each its own rays: the same doubles for any thread count). */
static void prior_task(void *arg, uint32_t t)
{
    prior_job *j = arg;
    for (uint32_t i = t * 64u; i < t * 64u + 64u && i < j->ctx->n; i++)
        j->A0[i] = radm_formfactor_area_prior(j->ctx, i);
}

static int areas_from_rays(const radm_ff_context *ctx, const float *F, uint32_t n, const double *cov, double *A,
                           uint32_t threads)
{
    double *acc = malloc(sizeof(double) * (n ? n : 1)), *A0 = malloc(sizeof(double) * (n ? n : 1));
    if (!acc || !A0) {
        free(acc);
        free(A0);
        return 0;
    }
    prior_job pj = {ctx, A0};
    radm_parallel_for(prior_task, &pj, (n + 63u) / 64u, threads);
    memcpy(A, A0, sizeof(double) * n);
    for (int step = 0; step < AREA_STEPS; step++) {
        memset(acc, 0, sizeof(double) * n);
        for (uint32_t j = 0; j < n; j++) {
            const float *row = F + (size_t)j * n;
            const double aj = A[j];
            for (uint32_t i = 0; i < n; i++)
                if (row[i] != 0.0f) acc[i] += aj * row[i];
        }
        for (uint32_t i = 0; i < n; i++)
            if (cov[i] > 0) A[i] = radm_formfactor_area_step(acc[i], cov[i], A0[i], ctx->rays);
    }
    free(acc);
    free(A0);
    return 1;
}

/* Reciprocity A_i F_ij = A_j F_ji: each pair's exchange the mean of its two
 * directions' estimates, X_ij = (A_i a_ij + A_j a_ji) / 2, and F_ij = X_ij /
 * A_i; the largest disagreement of the pairs that carry light (of more than
 * 8 rays). */
static double symmetrise(const double *A, float *F, uint32_t n, uint32_t rays)
{
    double asym = 0;
    const double floor_v = rays ? 8.0 / rays : 0.0;
    for (uint32_t i = 0; i < n; i++) {
        const double ai = A[i];
        for (uint32_t j = i + 1; j < n; j++) {
            const double aj = A[j];
            const double x = ai * F[(size_t)i * n + j], y = aj * F[(size_t)j * n + i], mx = x > y ? x : y;
            if (mx > floor_v * fmin(ai, aj)) asym = fmax(asym, fabs(x - y) / mx);
            const double e = 0.5 * (x + y);
            F[(size_t)i * n + j] = (float)(e / ai);
            F[(size_t)j * n + i] = (float)(e / aj);
        }
    }
    return asym;
}

radm_result radm_formfactor_compute(const radm_ff_context *ctx, uint32_t threads, float *F, double *areas,
                                    radm_ff_stats *stats, radm_ff_progress_fn progress, void *user, radm_error *err)
{
    radm_ff_stats st;
    memset(&st, 0, sizeof st);
    const uint32_t n = ctx->n;
    threads = radm_threads_resolve(threads);
    ff_job job;
    memset(&job, 0, sizeof job);
    job.ctx = ctx;
    job.F = F;
    job.progress = progress;
    job.user = user;
    atomic_init(&job.oom, 0);
    job.cov = malloc((n ? n : 1) * sizeof *job.cov);
    job.lost = malloc((n ? n : 1) * sizeof *job.lost);
    if (!job.cov || !job.lost) {
        free(job.cov);
        free(job.lost);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "form factors", UINT64_MAX, "out of memory");
    }
    memset(F, 0, sizeof(float) * (size_t)n * n);
    const int stopped = radm_parallel_for_ticked(ff_task, &job, (n + ROW_BLOCK - 1) / ROW_BLOCK, threads, ff_tick);
    if (stopped || atomic_load(&job.oom)) {
        free(job.cov);
        free(job.lost);
        if (atomic_load(&job.oom))
            return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "form factors", UINT64_MAX, "out of memory");
        return radm_error_set(err, RADM_ERROR_CANCELLED, "", "form factors", UINT64_MAX, "cancelled");
    }
    double cm = 0;
    for (uint32_t i = 0; i < n; i++) {
        cm += job.cov[i];
        st.rays_lost += job.lost[i];
    }
    st.coverage_mean = n ? cm / n : 0;
    st.rays = (uint64_t)n * ctx->rays;
    double *A = areas ? areas : malloc(sizeof(double) * (n ? n : 1));
    if (!A || !areas_from_rays(ctx, F, n, job.cov, A, threads)) {
        if (A != areas) free(A);
        free(job.cov);
        free(job.lost);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "form factors", UINT64_MAX, "out of memory");
    }
    st.max_asymmetry = symmetrise(A, F, n, ctx->rays);
    if (A != areas) free(A);
    row_stats(F, n, &st.raw_rowsum_min, &st.raw_rowsum_mean, &st.raw_rowsum_max, &st.raw_rows_over,
              &st.raw_rows_over_tolerance);
    st.balance_max = balance(F, n, job.cov, ctx->rays, threads);
    free(job.cov);
    free(job.lost);
    if (isnan(st.balance_max))
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "form factors", UINT64_MAX,
                              "out of memory balancing %u rows", n);
    for (size_t k = 0; k < (size_t)n * n; k++)
        if (!isfinite(F[k]) || F[k] < 0)
            return radm_error_set(err, RADM_ERROR_NOT_FINITE, "", "form factors", UINT64_MAX, "F(%zu, %zu) = %g", k / n,
                                  k % n, (double)F[k]);
    if (!radm_formfactor_finish(F, n, &st))
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "form factors", UINT64_MAX,
                              "out of memory scaling back rows over 1");
    if (progress) (void)progress(user, 1.0);
    if (stats) *stats = st;
    return RADM_OK;
}

int radm_formfactor_finish(float *F, uint32_t n, radm_ff_stats *stats)
{
    double mn, mean, mx;
    uint32_t over, over_tol;
    row_stats(F, n, &mn, &mean, &mx, &over, &over_tol);
    double *sum = over ? malloc(sizeof(double) * n) : NULL;
    if (over && !sum) return 0;
    if (over) {
        for (uint32_t i = 0; i < n; i++) {
            double acc = 0;
            for (uint32_t j = 0; j < n; j++) acc += F[(size_t)i * n + j];
            sum[i] = (double)(float)acc;
        }
        for (uint32_t i = 0; i < n; i++)
            for (uint32_t j = 0; j < n; j++) {
                const double si = sum[i], sj = sum[j];
                double dv = fmax(1.0, fmax(si > 1.0 + 1e-6 ? si : 1.0, sj > 1.0 + 1e-6 ? sj : 1.0));
                if (dv > 1.0) F[(size_t)i * n + j] = (float)(F[(size_t)i * n + j] / dv);
            }
    }
    free(sum);
    if (stats) {
        stats->rowsum_min = mn;
        stats->rowsum_max = mx;
        stats->rowsum_mean = mean;
        stats->rows_clamped = over;
        stats->rows_over_tolerance = over_tol;
    }
    return 1;
}
