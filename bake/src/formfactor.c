/* Form factors of the voxel model: Lambert's contour integral from
 * Gauss-Legendre receiver points, visibility by the voxel march, each pair
 * once over pthreads, the row check (see radm/formfactor.h). */
#include "radm/formfactor.h"
#include "radm/linalg.h"

#include "bake_math.h"
#include "voxgrid.h"

#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

typedef struct ff_patch {
    double v[4][3]; /* the face, counterclockwise about its outward normal (voxel units) */
    double c[3];    /* face centre */
    double u0, w0;  /* minimum corner in the tangent axes (the face spans +1 in each) */
    double plane;
    int ax, sgn;      /* axis 0..2, +1/-1 */
    double vis[4][3]; /* quadrant centres, a thousandth of a voxel in front */
    double rep[3];    /* the centre, likewise */
} ff_patch;

struct radm_ff_context {
    uint32_t n;
    ff_patch *p;
    radm_voxgrid grid; /* borrows the set's occupancy */
    int visibility;
    int quality;
};

#define RADM_PI 3.14159265358979323846
#define FRONT   1e-3 /* voxel units: visibility points in front of the face */
#define NEAR    8.0  /* voxel units: pairs closer than this get 16 segments */

/* ---- analytic part ------------------------------------------------------ */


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

/* Gauss-Legendre nodes and weights on [0, 1]. */
typedef struct gl_rule {
    int n;
    double x[8], w[8];
} gl_rule;

static const gl_rule GL[5] = {
    {1, {0.5}, {1.0}},
    {2, {0.2113248654051871, 0.7886751345948129}, {0.5, 0.5}},
    {3, {0.1127016653792583, 0.5, 0.8872983346207417}, {0.2777777777777778, 0.4444444444444444, 0.2777777777777778}},
    {5,
     {0.0469100770306680, 0.2307653449471585, 0.5, 0.7692346550528415, 0.9530899229693320},
     {0.1184634425280945, 0.2393143352496832, 0.2844444444444444, 0.2393143352496832, 0.1184634425280945}},
    {8,
     {0.0198550717512319, 0.1016667612931866, 0.2372337950418355, 0.4082826787521751, 0.5917173212478249,
      0.7627662049581645, 0.8983332387068134, 0.9801449282487681},
     {0.0506142681451881, 0.1111905172266872, 0.1568533229389436, 0.1813418916891810, 0.1813418916891810,
      0.1568533229389436, 0.1111905172266872, 0.0506142681451881}},
};

/* Quadrature order for a pair at centre distance dist (voxel units; the
 * faces have size 1). */
static void pick_rule(double dist, int quality, int *rule, int *split)
{
    if (dist > 8)
        *rule = 0, *split = 1;
    else if (dist > 4)
        *rule = 1, *split = 1;
    else if (dist > 2.5)
        *rule = 2, *split = 1;
    else if (dist > 1.5)
        *rule = 3, *split = 1;
    else
        *rule = 4, *split = 2;
    if (quality >= 2) {
        if (*rule < 4)
            (*rule)++;
        else
            *split *= 2;
    }
}

/* Some of a's corners lie strictly in front of b's plane. */
static int in_front(const ff_patch *a, const ff_patch *b)
{
    for (int k = 0; k < 4; k++)
        if (b->sgn * (a->v[k][b->ax] - b->plane) > 0) return 1;
    return 0;
}

/* The unoccluded F from receiver ri to sender sj by quadrature over ri. */
static double ff_dir(const ff_patch *ri, const ff_patch *sj, int rule, int split)
{
    double nx[3] = {0, 0, 0};
    nx[ri->ax] = ri->sgn;
    int t1 = (ri->ax + 1) % 3, t2 = (ri->ax + 2) % 3;
    const gl_rule *g = &GL[rule];
    double du = 1.0 / split, sum = 0;
    for (int su = 0; su < split; su++)
        for (int sw = 0; sw < split; sw++)
            for (int a = 0; a < g->n; a++)
                for (int b = 0; b < g->n; b++) {
                    double x[3];
                    x[ri->ax] = ri->plane;
                    x[t1] = ri->u0 + du * (su + g->x[a]);
                    x[t2] = ri->w0 + du * (sw + g->x[b]);
                    if (!(sj->sgn * (x[sj->ax] - sj->plane) > 0)) continue;
                    double rel[4][3], cl[8][3];
                    for (int k = 0; k < 4; k++)
                        for (int d = 0; d < 3; d++) rel[k][d] = sj->v[k][d] - x[d];
                    int m = clip_hemi(nx, (const double(*)[3])rel, 4, cl);
                    if (m < 3) continue;
                    sum += g->w[a] * g->w[b] * contour(nx, (const double(*)[3])cl, m);
                }
    return sum / (double)(split * split);
}

/* The visible fraction of pair (a, b), weighted by cos cos / r^2 between
 * 4 x 4 Gauss points of each face (in front of them by FRONT). */
static double kernel_visibility(const radm_ff_context *ctx, const ff_patch *a, const ff_patch *b, uint64_t *rays)
{
    static const double x4[4] = {0.0694318442029737, 0.3300094782075719, 0.6699905217924281, 0.9305681557970263};
    static const double w4[4] = {0.1739274225687269, 0.3260725774312731, 0.3260725774312731, 0.1739274225687269};
    double pa[16][3], pb[16][3], wa[16], wb[16];
    const ff_patch *f[2] = {a, b};
    for (int s = 0; s < 2; s++) {
        const ff_patch *q = f[s];
        int t1 = (q->ax + 1) % 3, t2 = (q->ax + 2) % 3;
        for (int u = 0; u < 4; u++)
            for (int w = 0; w < 4; w++) {
                double *p = s ? pb[4 * u + w] : pa[4 * u + w];
                p[q->ax] = q->plane + q->sgn * FRONT;
                p[t1] = q->u0 + x4[u];
                p[t2] = q->w0 + x4[w];
                (s ? wb : wa)[4 * u + w] = w4[u] * w4[w];
            }
    }
    double num = 0, den = 0;
    for (int i = 0; i < 16; i++)
        for (int j = 0; j < 16; j++) {
            double d[3] = {pb[j][0] - pa[i][0], pb[j][1] - pa[i][1], pb[j][2] - pa[i][2]};
            double ca = a->sgn * d[a->ax], cb = -b->sgn * d[b->ax];
            if (!(ca > 0) || !(cb > 0)) continue;
            double r2 = radm_dot3(d, d);
            double k = wa[i] * wb[j] * ca * cb / (r2 * r2);
            den += k;
            if (radm_voxgrid_visible(&ctx->grid, pa[i], pb[j])) num += k;
        }
    *rays += 256;
    return den > 0 ? num / den : 0.0;
}

/* F_ij = F_ji of the pair (i < j), with the rays it marched and the two
 * directions' disagreement. */
static double ff_pair(const radm_ff_context *ctx, uint32_t i, uint32_t j, uint64_t *rays, double *asym)
{
    const ff_patch *a = &ctx->p[i], *b = &ctx->p[j];
    if (!in_front(a, b) || !in_front(b, a)) return 0.0; /* covers coplanar pairs */
    double dc[3] = {b->c[0] - a->c[0], b->c[1] - a->c[1], b->c[2] - a->c[2]};
    double dist = sqrt(radm_dot3(dc, dc));
    int rule, split;
    pick_rule(dist, ctx->quality, &rule, &split);
    double fab = ff_dir(a, b, rule, split), fba = ff_dir(b, a, rule, split);
    double f = 0.5 * (fab + fba);
    if (!(f > 0)) return 0.0;
    double mx = fab > fba ? fab : fba;
    if (asym && mx > 1e-3) {
        double d = fabs(fab - fba) / mx;
        if (d > *asym) *asym = d;
    }
    if (!ctx->visibility) return f;
    if (dist > NEAR) {
        /* Far: four segments pairing each quadrant of a with the opposite
         * one of b. One centre segment overestimates a face sunk in a
         * concavity, whose centre has the best view of the opening. */
        static const int pairq[4] = {3, 2, 1, 0};
        int open = 0;
        for (int p = 0; p < 4; p++) open += radm_voxgrid_visible(&ctx->grid, a->vis[p], b->vis[pairq[p]]);
        *rays += 4;
        return f * (double)open / 4.0;
    }
    int open = 0;
    for (int p = 0; p < 4; p++)
        for (int q = 0; q < 4; q++) open += radm_voxgrid_visible(&ctx->grid, a->vis[p], b->vis[q]);
    *rays += 16;
    if (open == 0) return 0.0;
    if (open == 16) return f;
    /* Partly hidden: the open fraction weighted by the point-to-point kernel
     * cos cos / r^2 over 4 x 4 Gauss points on each face, which puts the
     * occlusion where the transfer is. */
    return f * kernel_visibility(ctx, a, b, rays);
}

double radm_formfactor_pair(const radm_ff_context *ctx, uint32_t i, uint32_t j, uint64_t *rays, double *asym)
{
    if (i == j) return 0.0;
    return i < j ? ff_pair(ctx, i, j, rays, asym) : ff_pair(ctx, j, i, rays, asym);
}

uint64_t radm_formfactor_rows(const radm_ff_context *ctx, uint32_t r0, uint32_t r1, float *rows)
{
    uint64_t rays = 0;
    uint32_t n = ctx->n;
    for (uint32_t i = r0; i < r1; i++) {
        float *row = rows + (size_t)(i - r0) * n;
        for (uint32_t j = 0; j < n; j++)
            row[j] = j == i ? 0.0f : (float)(i < j ? ff_pair(ctx, i, j, &rays, NULL) : ff_pair(ctx, j, i, &rays, NULL));
    }
    return rays;
}

/* ---- context ------------------------------------------------------------- */

radm_result radm_ff_context_create(const radm_scene *scene, const radm_patch_set *set, const radm_ff_options *opts,
                                   radm_ff_context **out, radm_error *err)
{
    (void)scene;
    *out = NULL;
    radm_ff_context *c = calloc(1, sizeof *c);
    if (c) c->p = calloc(set->count ? set->count : 1, sizeof *c->p);
    if (!c || !c->p) {
        free(c);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "form factors", UINT64_MAX, "out of memory");
    }
    c->n = set->count;
    c->visibility = !(opts && opts->no_visibility) && set->occupancy != NULL;
    c->quality = opts && opts->quality ? opts->quality : 1;
    memcpy(c->grid.dims, set->dims, sizeof c->grid.dims);
    c->grid.count = (uint64_t)set->dims[0] * set->dims[1] * set->dims[2];
    c->grid.occ = set->occupancy;
    static const double quad[4][2] = {{0.25, 0.25}, {0.75, 0.25}, {0.25, 0.75}, {0.75, 0.75}};
    for (uint32_t i = 0; i < set->count; i++) {
        const radm_bake_patch *P = &set->patches[i];
        ff_patch *q = &c->p[i];
        q->ax = P->axis / 2;
        q->sgn = (P->axis & 1) ? -1 : 1;
        int t1 = (q->ax + 1) % 3, t2 = (q->ax + 2) % 3;
        q->plane = (double)P->voxel[q->ax] + (q->sgn > 0 ? 1.0 : 0.0);
        q->u0 = P->voxel[t1];
        q->w0 = P->voxel[t2];
        double uv[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
        for (int k = 0; k < 4; k++) {
            int kk = q->sgn > 0 ? k : 3 - k; /* t1 x t2 = +axis: counterclockwise for +, reversed for - */
            q->v[k][q->ax] = q->plane;
            q->v[k][t1] = q->u0 + uv[kk][0];
            q->v[k][t2] = q->w0 + uv[kk][1];
        }
        q->c[q->ax] = q->plane;
        q->c[t1] = q->u0 + 0.5;
        q->c[t2] = q->w0 + 0.5;
        memcpy(q->rep, q->c, sizeof q->rep);
        q->rep[q->ax] += q->sgn * FRONT;
        for (int k = 0; k < 4; k++) {
            q->vis[k][q->ax] = q->plane + q->sgn * FRONT;
            q->vis[k][t1] = q->u0 + quad[k][0];
            q->vis[k][t2] = q->w0 + quad[k][1];
        }
    }
    *out = c;
    return RADM_OK;
}

void radm_ff_context_destroy(radm_ff_context *ctx)
{
    if (!ctx) return;
    free(ctx->p);
    free(ctx);
}

/* ---- coverage ------------------------------------------------------------ */


#define COVERAGE_RAYS 2048

/* The cosine-weighted fraction of patch i's hemisphere that meets the voxel
 * model (the rest leaves the grid: the sky, an open side): what its row of
 * F must sum to. COVERAGE_RAYS rays from Halton points on the face, in
 * Halton cosine-distributed directions; the same pattern for every patch. */
double radm_formfactor_coverage(const radm_ff_context *ctx, uint32_t i)
{
    const ff_patch *q = &ctx->p[i];
    int t1 = (q->ax + 1) % 3, t2 = (q->ax + 2) % 3;
    uint32_t hit = 0;
    for (uint32_t k = 1; k <= COVERAGE_RAYS; k++) {
        double o[3], d[3];
        o[q->ax] = q->plane + q->sgn * FRONT;
        o[t1] = q->u0 + radm_halton(k, 2);
        o[t2] = q->w0 + radm_halton(k, 3);
        double u1 = radm_halton(k, 5), u2 = radm_halton(k, 7), r = sqrt(u1), ph = 2.0 * RADM_PI * u2;
        d[t1] = r * cos(ph);
        d[t2] = r * sin(ph);
        d[q->ax] = q->sgn * sqrt(fmax(0.0, 1.0 - u1));
        hit += (uint32_t)radm_voxgrid_hit(&ctx->grid, o, d);
    }
    return (double)hit / COVERAGE_RAYS;
}

/* ---- threads ------------------------------------------------------------- */

typedef struct ff_job {
    const radm_ff_context *ctx;
    float *F;
    double *cov;
    int pass; /* 0 pairs (upper triangle), 1 coverage */
    pthread_mutex_t lock;
    uint32_t next, block;
    uint64_t done_pairs, total_pairs;
    uint64_t rays;
    double asym;
    int cancelled;
} ff_job;

/* Pass 0: rows of the upper triangle hold n - 1 - i pairs, blocks of rows
 * are sized to about the same number of pairs. Pass 1: 64 patches a block. */
static int job_take(ff_job *j, uint32_t *r0, uint32_t *r1, uint64_t finished)
{
    pthread_mutex_lock(&j->lock);
    j->done_pairs += finished;
    const uint32_t n = j->ctx->n;
    int ok = j->next < n;
    if (ok) {
        *r0 = j->next;
        uint32_t r = j->next;
        if (j->pass == 0) {
            uint64_t want = (uint64_t)j->block * (n > 64 ? n / 2 : 32), got = 0;
            while (r < n && (got < want || r == j->next)) got += n - 1 - r++;
        } else {
            r = n - r > 64 ? r + 64 : n;
        }
        *r1 = r;
        j->next = r;
    }
    pthread_mutex_unlock(&j->lock);
    return ok;
}

static uint64_t upper_rows(const radm_ff_context *ctx, uint32_t r0, uint32_t r1, float *F, double *asym)
{
    uint64_t rays = 0;
    const uint32_t n = ctx->n;
    for (uint32_t i = r0; i < r1; i++) {
        float *row = F + (size_t)i * n;
        row[i] = 0.0f;
        for (uint32_t j = i + 1; j < n; j++) row[j] = (float)ff_pair(ctx, i, j, &rays, asym);
    }
    return rays;
}

/* One block of the current pass; returns the pairs it finished (progress). */
static uint64_t run_block(ff_job *j, uint32_t r0, uint32_t r1, uint64_t *rays, double *asym)
{
    uint64_t fin = 0;
    if (j->pass == 0) {
        *rays += upper_rows(j->ctx, r0, r1, j->F, asym);
        for (uint32_t r = r0; r < r1; r++) fin += j->ctx->n - 1 - r;
    } else {
        for (uint32_t r = r0; r < r1; r++) j->cov[r] = radm_formfactor_coverage(j->ctx, r);
        *rays += (uint64_t)(r1 - r0) * COVERAGE_RAYS;
    }
    return fin;
}

static void *ff_worker(void *arg)
{
    ff_job *j = arg;
    uint32_t r0, r1;
    uint64_t fin = 0, rays = 0;
    double asym = 0;
    while (job_take(j, &r0, &r1, fin)) fin = run_block(j, r0, r1, &rays, &asym);
    pthread_mutex_lock(&j->lock);
    j->rays += rays;
    if (asym > j->asym) j->asym = asym;
    pthread_mutex_unlock(&j->lock);
    return NULL;
}

/* Runs one pass over `threads` threads, the caller included (it reports
 * progress during the pair pass). */
static void run_pass(ff_job *job, uint32_t threads, radm_ff_progress_fn progress, void *user)
{
    job->next = 0;
    pthread_t tid[256];
    int started = 0;
    for (uint32_t t = 1; t < threads; t++) {
        if (pthread_create(&tid[started], NULL, ff_worker, job) != 0) break;
        started++;
    }
    uint32_t r0, r1;
    uint64_t fin = 0, rays = 0;
    double asym = 0;
    while (job_take(job, &r0, &r1, fin)) {
        if (progress && job->pass == 0) {
            pthread_mutex_lock(&job->lock);
            double frac = job->total_pairs ? (double)job->done_pairs / (double)job->total_pairs : 1.0;
            pthread_mutex_unlock(&job->lock);
            if (progress(user, 0.95 * frac)) {
                pthread_mutex_lock(&job->lock);
                job->next = job->ctx->n; /* the workers take no more */
                job->cancelled = 1;
                pthread_mutex_unlock(&job->lock);
            }
        }
        fin = run_block(job, r0, r1, &rays, &asym);
    }
    for (int t = 0; t < started; t++) pthread_join(tid[t], NULL);
    job->rays += rays;
    if (asym > job->asym) job->asym = asym;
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

/* Symmetric scaling F_ij <- d_i F_ij d_j that brings each row sum into the
 * band its coverage allows: c_i +- 2 sigma_i, sigma_i = sqrt(c_i (1 - c_i) /
 * rays) (binomial, an upper bound for the Halton pattern). A closed room has
 * c_i = 1, sigma_i = 0: its rows become exactly 1. Rows already in their band
 * keep their sum as the target; rows over it (two faces counted where one
 * hides the other within the sampling) or under it are brought to its edge.
 * F stays symmetric. Returns the largest |d_i - 1|. */
double radm_formfactor_row_target(double rowsum, double coverage)
{
    double sig = 2.0 * sqrt(coverage * (1.0 - coverage) / COVERAGE_RAYS);
    return fmin(fmin(fmax(rowsum, coverage - sig), coverage + sig), 1.0);
}

static double balance(float *F, uint32_t n, const double *cov, uint32_t threads)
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
        t[i] = radm_formfactor_row_target(s[i], cov[i]);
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

radm_result radm_formfactor_compute(const radm_ff_context *ctx, uint32_t threads, float *F, radm_ff_stats *stats,
                                    radm_ff_progress_fn progress, void *user, radm_error *err)
{
    radm_ff_stats st;
    memset(&st, 0, sizeof st);
    const uint32_t n = ctx->n;
    threads = radm_threads_resolve(threads);
    if (threads > 256) threads = 256;
    ff_job job;
    memset(&job, 0, sizeof job);
    job.ctx = ctx;
    job.F = F;
    job.block = 8;
    job.total_pairs = n ? (uint64_t)n * (n - 1) / 2 : 0;
    job.cov = malloc((n ? n : 1) * sizeof *job.cov);
    if (!job.cov) return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "form factors", UINT64_MAX, "out of memory");
    pthread_mutex_init(&job.lock, NULL);
    run_pass(&job, threads, progress, user);
    if (job.cancelled) {
        free(job.cov);
        pthread_mutex_destroy(&job.lock);
        return radm_error_set(err, RADM_ERROR_CANCELLED, "", "form factors", UINT64_MAX, "cancelled");
    }
    for (uint32_t i = 0; i < n; i++)
        for (uint32_t j = i + 1; j < n; j++) F[(size_t)j * n + i] = F[(size_t)i * n + j];
    for (size_t k = 0; k < (size_t)n * n; k++)
        if (!isfinite(F[k]) || F[k] < 0) {
            free(job.cov);
            pthread_mutex_destroy(&job.lock);
            return radm_error_set(err, RADM_ERROR_NOT_FINITE, "", "form factors", UINT64_MAX, "F(%zu, %zu) = %g", k / n,
                                  k % n, (double)F[k]);
        }
    row_stats(F, n, &st.raw_rowsum_min, &st.raw_rowsum_mean, &st.raw_rowsum_max, &st.raw_rows_over,
              &st.raw_rows_over_tolerance);
    if (ctx->visibility) {
        job.pass = 1;
        run_pass(&job, threads, NULL, NULL);
        double cm = 0;
        for (uint32_t i = 0; i < n; i++) cm += job.cov[i];
        st.coverage_mean = n ? cm / n : 0;
        st.balance_max = balance(F, n, job.cov, threads);
        if (isnan(st.balance_max)) {
            pthread_mutex_destroy(&job.lock);
            free(job.cov);
            return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "form factors", UINT64_MAX,
                                  "out of memory balancing %u rows", n);
        }
    }
    pthread_mutex_destroy(&job.lock);
    free(job.cov);
    st.rays = job.rays;
    st.max_asymmetry = job.asym;
    radm_formfactor_finish(F, n, &st);
    if (progress) (void)progress(user, 1.0);
    if (stats) *stats = st;
    return RADM_OK;
}

void radm_formfactor_finish(float *F, uint32_t n, radm_ff_stats *stats)
{
    double mn, mean, mx;
    uint32_t over, over_tol;
    row_stats(F, n, &mn, &mean, &mx, &over, &over_tol);
    if (over) {
        /* The row sums wait on the diagonal (always 0 in F): no allocation. */
        for (uint32_t i = 0; i < n; i++) {
            double acc = 0;
            for (uint32_t j = 0; j < n; j++) acc += F[(size_t)i * n + j];
            F[(size_t)i * n + i] = (float)acc;
        }
        for (uint32_t i = 0; i < n; i++) {
            const double si = F[(size_t)i * n + i];
            for (uint32_t j = 0; j < n; j++) {
                if (j == i) continue;
                const double sj = F[(size_t)j * n + j];
                double dv = fmax(1.0, fmax(si > 1.0 + 1e-6 ? si : 1.0, sj > 1.0 + 1e-6 ? sj : 1.0));
                if (dv > 1.0) F[(size_t)i * n + j] = (float)(F[(size_t)i * n + j] / dv);
            }
        }
        for (uint32_t i = 0; i < n; i++) F[(size_t)i * n + i] = 0.0f;
    }
    if (stats) {
        stats->rowsum_min = mn;
        stats->rowsum_max = mx;
        stats->rowsum_mean = mean;
        stats->rows_clamped = over;
        stats->rows_over_tolerance = over_tol;
    }
}
