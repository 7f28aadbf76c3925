/* Form factors: Lambert's contour integral from Gauss-Legendre receiver
 * points, Embree visibility against the original triangles, row blocks over
 * pthreads, reciprocity and the row-sum clamp. */
#include "radm/formfactor.h"

#include "rtscene.h"

#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

typedef struct ff_patch {
    double v[4][3];    /* rectangle, counterclockwise about the outward normal (voxel units) */
    double c[3];       /* rectangle centre */
    double size;       /* longest side */
    double u0, u1, w0, w1, plane;
    int ax, sgn;       /* axis 0..2, +1/-1 */
    int nvis;
    double vis[4][3];  /* surface points, offset off the surface */
    double rep[3];     /* representative point, offset */
} ff_patch;

struct radm_ff_context {
    uint32_t n;
    ff_patch *p;
    float *area;       /* radm_bake_patch.area of each patch */
    radm_rt rt;
    int visibility;
    int quality;
};

#define RADM_PI 3.14159265358979323846

int radm_cpu_count(void)
{
    long c = sysconf(_SC_NPROCESSORS_ONLN);
    return c > 0 ? (int)c : 1;
}

/* ---- analytic part ------------------------------------------------------ */

static double dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void cross3(const double a[3], const double b[3], double o[3])
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

/* Contour integral of an already-clipped polygon (vertices relative to x). */
static double contour(const double nx[3], const double (*r)[3], int n)
{
    double sum = 0;
    for (int k = 0; k < n; k++) {
        const double *a = r[k], *b = r[(k + 1) % n];
        double c[3];
        cross3(a, b, c);
        double cl = sqrt(dot3(c, c));
        if (!(cl > 0)) continue;
        double th = atan2(cl, dot3(a, b)); /* accurate for small angles, unlike acos */
        sum += th * dot3(nx, c) / cl;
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
        double da = dot3(a, nx), db = dot3(b, nx);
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
    if (!(-dot3(rel[0], np) > 0)) return 0.0; /* x behind or in the polygon's plane */
    int m = clip_hemi(nx, (const double (*)[3])rel, n, cl);
    if (m < 3) return 0.0;
    return contour(nx, (const double (*)[3])cl, m);
}

/* Gauss-Legendre nodes and weights on [0, 1]. */
typedef struct gl_rule {
    int n;
    double x[8], w[8];
} gl_rule;

static const gl_rule GL[5] = {
    {1, {0.5}, {1.0}},
    {2, {0.2113248654051871, 0.7886751345948129}, {0.5, 0.5}},
    {3, {0.1127016653792583, 0.5, 0.8872983346207417}, {0.2777777777777778, 0.4444444444444444, 0.2777777777777778}},
    {5, {0.0469100770306680, 0.2307653449471585, 0.5, 0.7692346550528415, 0.9530899229693320},
     {0.1184634425280945, 0.2393143352496832, 0.2844444444444444, 0.2393143352496832, 0.1184634425280945}},
    {8, {0.0198550717512319, 0.1016667612931866, 0.2372337950418355, 0.4082826787521751,
         0.5917173212478249, 0.7627662049581645, 0.8983332387068134, 0.9801449282487681},
     {0.0506142681451881, 0.1111905172266872, 0.1568533229389436, 0.1813418916891810,
      0.1813418916891810, 0.1568533229389436, 0.1111905172266872, 0.0506142681451881}},
};

/* The unoccluded F from receiver rectangle i to sender rectangle j. */
static double ff_pair(const ff_patch *ri, const ff_patch *sj, int quality, int *nearp)
{
    /* Whole receiver behind the sender plane, or whole sender behind the
     * receiver plane: nothing to see (covers coplanar pairs). */
    double rmax = sj->sgn > 0 ? -1e300 : 1e300;
    for (int k = 0; k < 4; k++) {
        double v = ri->v[k][sj->ax];
        if (sj->sgn > 0 ? v > rmax : v < rmax) rmax = v;
    }
    if (!(sj->sgn * (rmax - sj->plane) > 0)) return 0.0;
    double smax = ri->sgn > 0 ? -1e300 : 1e300;
    for (int k = 0; k < 4; k++) {
        double v = sj->v[k][ri->ax];
        if (ri->sgn > 0 ? v > smax : v < smax) smax = v;
    }
    if (!(ri->sgn * (smax - ri->plane) > 0)) return 0.0;

    double dc[3] = {sj->c[0] - ri->c[0], sj->c[1] - ri->c[1], sj->c[2] - ri->c[2]};
    double dist = sqrt(dot3(dc, dc));
    double size = ri->size > sj->size ? ri->size : sj->size;
    double ratio = size > 0 ? dist / size : 1e9;
    int rule, split;
    if (ratio > 8) rule = 0, split = 1;
    else if (ratio > 4) rule = 1, split = 1;
    else if (ratio > 2.5) rule = 2, split = 1;
    else if (ratio > 1.5) rule = 3, split = 1;
    else rule = 4, split = 2;
    if (quality >= 2) {
        if (rule < 4) rule++;
        else split *= 2;
    }
    *nearp = ratio <= 4;
    double nx[3] = {0, 0, 0};
    nx[ri->ax] = ri->sgn;
    int t1 = (ri->ax + 1) % 3, t2 = (ri->ax + 2) % 3;
    const gl_rule *g = &GL[rule];
    double du = (ri->u1 - ri->u0) / split, dw = (ri->w1 - ri->w0) / split;
    double sum = 0;
    for (int su = 0; su < split; su++)
        for (int sw = 0; sw < split; sw++)
            for (int a = 0; a < g->n; a++)
                for (int b = 0; b < g->n; b++) {
                    double x[3];
                    x[ri->ax] = ri->plane;
                    x[t1] = ri->u0 + du * (su + g->x[a]);
                    x[t2] = ri->w0 + dw * (sw + g->x[b]);
                    if (!(sj->sgn * (x[sj->ax] - sj->plane) > 0)) continue;
                    double rel[4][3], cl[8][3];
                    for (int k = 0; k < 4; k++)
                        for (int d = 0; d < 3; d++) rel[k][d] = sj->v[k][d] - x[d];
                    int m = clip_hemi(nx, (const double (*)[3])rel, 4, cl);
                    if (m < 3) continue;
                    sum += g->w[a] * g->w[b] * contour(nx, (const double (*)[3])cl, m);
                }
    return sum / (double)(split * split);
}

/* ---- visibility ---------------------------------------------------------- */

uint64_t radm_formfactor_rows(const radm_ff_context *ctx, uint32_t r0, uint32_t r1, float *rows)
{
    uint64_t rays = 0;
    uint32_t n = ctx->n;
    for (uint32_t i = r0; i < r1; i++) {
        float *row = rows + (size_t)(i - r0) * n;
        const ff_patch *ri = &ctx->p[i];
        for (uint32_t j = 0; j < n; j++) {
            if (j == i) {
                row[j] = 0.0f;
                continue;
            }
            const ff_patch *sj = &ctx->p[j];
            int nearp = 0;
            double f = ff_pair(ri, sj, ctx->quality, &nearp);
            if (f > 0 && ctx->visibility) {
                if (!nearp) {
                    rays++;
                    if (radm_rt_blocked(&ctx->rt, ri->rep, sj->rep)) f = 0;
                } else {
                    int open = 0, tot = 0;
                    for (int a = 0; a < ri->nvis; a++)
                        for (int b = 0; b < sj->nvis; b++) {
                            tot++;
                            if (!radm_rt_blocked(&ctx->rt, ri->vis[a], sj->vis[b])) open++;
                        }
                    rays += (uint64_t)tot;
                    f *= (double)open / (double)tot;
                }
            }
            row[j] = (float)f;
        }
    }
    return rays;
}

/* ---- context ------------------------------------------------------------- */

radm_result radm_ff_context_create(const radm_scene *scene, const radm_patch_set *set,
                                   const radm_ff_options *opts, radm_ff_context **out,
                                   radm_error *err)
{
    *out = NULL;
    radm_ff_context *c = calloc(1, sizeof *c);
    if (!c) return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "form factors", UINT64_MAX, "out of memory");
    c->n = set->count;
    c->visibility = !(opts && opts->no_visibility);
    c->quality = opts && opts->quality ? opts->quality : 1;
    c->p = calloc(set->count ? set->count : 1, sizeof *c->p);
    c->area = calloc(set->count ? set->count : 1, sizeof *c->area);
    if (!c->p || !c->area) {
        free(c->p);
        free(c->area);
        free(c);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "form factors", UINT64_MAX, "out of memory");
    }
    double h = set->voxel_size;
    const double off = 1e-3; /* voxel units: off the surface, on the patch's side */
    for (uint32_t i = 0; i < set->count; i++) {
        const radm_bake_patch *P = &set->patches[i];
        ff_patch *q = &c->p[i];
        c->area[i] = P->area;
        q->ax = P->axis / 2;
        q->sgn = (P->axis & 1) ? -1 : 1;
        int t1 = (q->ax + 1) % 3, t2 = (q->ax + 2) % 3;
        q->plane = ((double)P->plane - set->origin[q->ax]) / h;
        q->u0 = ((double)P->rect_min[0] - set->origin[t1]) / h;
        q->u1 = ((double)P->rect_max[0] - set->origin[t1]) / h;
        q->w0 = ((double)P->rect_min[1] - set->origin[t2]) / h;
        q->w1 = ((double)P->rect_max[1] - set->origin[t2]) / h;
        double uv[4][2] = {{q->u0, q->w0}, {q->u1, q->w0}, {q->u1, q->w1}, {q->u0, q->w1}};
        for (int k = 0; k < 4; k++) {
            int kk = q->sgn > 0 ? k : 3 - k; /* t1 x t2 = +axis: counterclockwise for +, reversed for - */
            q->v[k][q->ax] = q->plane;
            q->v[k][t1] = uv[kk][0];
            q->v[k][t2] = uv[kk][1];
        }
        q->c[q->ax] = q->plane;
        q->c[t1] = 0.5 * (q->u0 + q->u1);
        q->c[t2] = 0.5 * (q->w0 + q->w1);
        q->size = fmax(q->u1 - q->u0, q->w1 - q->w0);
        q->nvis = P->vis_count ? P->vis_count : 1;
        for (int d = 0; d < 3; d++) {
            q->rep[d] = ((double)P->point[d] - set->origin[d]) / h + off * P->normal[d];
            for (int k = 0; k < q->nvis; k++)
                q->vis[k][d] = ((double)(P->vis_count ? P->vis[k][d] : P->point[d]) - set->origin[d]) / h +
                               off * P->normal[d];
        }
    }
    if (c->visibility) {
        radm_result r = radm_rt_build(&c->rt, scene, set->origin, h, err);
        if (r) {
            radm_ff_context_destroy(c);
            return r;
        }
    }
    *out = c;
    return RADM_OK;
}

void radm_ff_context_destroy(radm_ff_context *ctx)
{
    if (!ctx) return;
    radm_rt_release(&ctx->rt);
    free(ctx->p);
    free(ctx->area);
    free(ctx);
}

/* ---- threads ------------------------------------------------------------- */

typedef struct ff_job {
    const radm_ff_context *ctx;
    float *F;
    pthread_mutex_t lock;
    uint32_t next, done, block;
    uint64_t rays;
} ff_job;

static int job_take(ff_job *j, uint32_t *r0, uint32_t *r1, uint32_t finished)
{
    pthread_mutex_lock(&j->lock);
    j->done += finished;
    int ok = j->next < j->ctx->n;
    if (ok) {
        *r0 = j->next;
        *r1 = j->next + j->block < j->ctx->n ? j->next + j->block : j->ctx->n;
        j->next = *r1;
    }
    pthread_mutex_unlock(&j->lock);
    return ok;
}

static void *ff_worker(void *arg)
{
    ff_job *j = arg;
    uint32_t r0, r1, fin = 0;
    uint64_t rays = 0;
    while (job_take(j, &r0, &r1, fin)) {
        rays += radm_formfactor_rows(j->ctx, r0, r1, j->F + (size_t)r0 * j->ctx->n);
        fin = r1 - r0;
    }
    pthread_mutex_lock(&j->lock);
    j->rays += rays;
    pthread_mutex_unlock(&j->lock);
    return NULL;
}

radm_result radm_formfactor_compute(const radm_ff_context *ctx, int threads, float *F,
                                    radm_ff_stats *stats, radm_ff_progress_fn progress,
                                    void *user, radm_error *err)
{
    radm_ff_stats st;
    memset(&st, 0, sizeof st);
    uint32_t n = ctx->n;
    if (threads <= 0) threads = radm_cpu_count();
    if (threads > 256) threads = 256;
    ff_job job;
    memset(&job, 0, sizeof job);
    job.ctx = ctx;
    job.F = F;
    job.block = 8;
    pthread_mutex_init(&job.lock, NULL);
    pthread_t tid[256];
    int started = 0;
    for (int t = 1; t < threads; t++) {
        if (pthread_create(&tid[started], NULL, ff_worker, &job) != 0) break;
        started++;
    }
    /* The calling thread works too and is the one that reports progress. */
    uint32_t r0, r1, fin = 0;
    uint64_t rays = 0;
    while (job_take(&job, &r0, &r1, fin)) {
        if (progress) {
            pthread_mutex_lock(&job.lock);
            double frac = n ? (double)job.done / n : 1.0;
            pthread_mutex_unlock(&job.lock);
            progress(user, frac);
        }
        rays += radm_formfactor_rows(ctx, r0, r1, F + (size_t)r0 * n);
        fin = r1 - r0;
    }
    for (int t = 0; t < started; t++) pthread_join(tid[t], NULL);
    pthread_mutex_destroy(&job.lock);
    st.rays = rays + job.rays;
    /* The published patch areas: equal areas (all interior patches) then
     * give bit-exact symmetry, and reciprocity holds for the areas callers see. */
    radm_formfactor_finish(F, n, ctx->area, &st);
    for (size_t k = 0; k < (size_t)n * n; k++)
        if (!isfinite(F[k]) || F[k] < 0)
            return radm_error_set(err, RADM_ERROR_NOT_FINITE, "", "form factors", UINT64_MAX,
                                  "F(%zu, %zu) = %g", k / n, k % n, (double)F[k]);
    if (progress) progress(user, 1.0);
    if (stats) *stats = st;
    return RADM_OK;
}

void radm_formfactor_finish(float *F, uint32_t n, const float *areas, radm_ff_stats *stats)
{
    double asym = 0;
    for (uint32_t i = 0; i < n; i++) {
        double ai = areas[i];
        for (uint32_t j = i + 1; j < n; j++) {
            double aj = areas[j];
            double kij = ai * F[(size_t)i * n + j], kji = aj * F[(size_t)j * n + i];
            double mx = kij > kji ? kij : kji;
            if (mx > 0) {
                double d = fabs(kij - kji) / mx;
                if (mx > 1e-6 * (ai > aj ? ai : aj) && d > asym) asym = d;
            }
            double k = 0.5 * (kij + kji);
            F[(size_t)i * n + j] = ai > 0 ? (float)(k / ai) : 0.0f;
            F[(size_t)j * n + i] = aj > 0 ? (float)(k / aj) : 0.0f;
        }
    }
    double *s = malloc((n ? n : 1) * sizeof(double));
    double mn = n ? 1e300 : 0, mx = 0, mean = 0;
    uint32_t over = 0;
    if (s) {
        for (uint32_t i = 0; i < n; i++) {
            double acc = 0;
            for (uint32_t j = 0; j < n; j++) acc += F[(size_t)i * n + j];
            s[i] = acc;
            if (acc < mn) mn = acc;
            if (acc > mx) mx = acc;
            mean += acc;
            if (acc > 1.0) over++;
        }
        if (over) {
            for (uint32_t i = 0; i < n; i++)
                for (uint32_t j = 0; j < n; j++) {
                    double dv = 1.0;
                    if (s[i] > dv) dv = s[i];
                    if (s[j] > dv) dv = s[j];
                    if (dv > 1.0) F[(size_t)i * n + j] = (float)(F[(size_t)i * n + j] / dv);
                }
        }
        free(s);
    }
    if (stats) {
        stats->rowsum_min = mn;
        stats->rowsum_max = mx;
        stats->rowsum_mean = n ? mean / n : 0;
        stats->rows_clamped = over;
        stats->max_asymmetry = asym;
    }
}
