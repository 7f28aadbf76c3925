/* Fine receivers (radm_receivers.h): the surface clipped into a grid subdiv
 * times finer than the voxels, one receiver per fine cell and face
 * direction at the centroid and normal of its largest piece, and its
 * weights to the patches from rays against the real triangles. */
#include "radm_receivers.h"

#include "radm/container.h" /* RADM_MAX_GRID_DIM */

#include "radm_common.h"
#include "radm_parallel.h"
#include "surface.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* One piece's share of a receiver: the slot it lands in and its moments. */
typedef struct piece_acc {
    uint64_t slot;
    uint32_t seq; /* arrival order: the reduction order within a slot */
    double area, c[3], n[3];
} piece_acc;

typedef struct clip_ctx {
    piece_acc *v;
    size_t n, cap;
} clip_ctx;

static int push(clip_ctx *c, uint64_t slot, const radm_piece *p, double sign)
{
    if (c->n == c->cap) {
        size_t cap = c->cap ? 2 * c->cap : 65536;
        piece_acc *v = realloc(c->v, cap * sizeof *v);
        if (!v) return 0;
        c->v = v;
        c->cap = cap;
    }
    piece_acc *a = &c->v[c->n];
    a->slot = slot;
    a->seq = (uint32_t)c->n;
    a->area = p->area * p->solid;
    for (int d = 0; d < 3; d++) {
        a->c[d] = p->centroid[d];
        a->n[d] = sign * p->normal[d];
    }
    c->n++;
    return 1;
}

/* The face direction a unit normal n points along most (ties to the lower axis). */
static int direction_of(const double n[3])
{
    int k = 0;
    for (int d = 1; d < 3; d++)
        if (fabs(n[d]) > fabs(n[k])) k = d;
    return 2 * k + (n[k] < 0.0);
}

static int on_piece(void *user, const radm_piece *p)
{
    clip_ctx *c = user;
    if (!(p->area * p->solid > 0)) return 1; /* all hole */
    if (!push(c, p->voxel * 6u + (uint64_t)direction_of(p->normal), p, 1.0)) return 0;
    if (p->double_sided) {
        const double m[3] = {-p->normal[0], -p->normal[1], -p->normal[2]};
        if (!push(c, p->voxel * 6u + (uint64_t)direction_of(m), p, -1.0)) return 0;
    }
    return 1;
}

static int acc_cmp(const void *a, const void *b)
{
    const piece_acc *x = a, *y = b;
    if (x->slot != y->slot) return x->slot < y->slot ? -1 : 1;
    return x->seq < y->seq ? -1 : x->seq > y->seq;
}

/* ---- the rays ------------------------------------------------------------------ */

typedef struct trace_job {
    const radm_ff_context *ff;
    const radm_receivers *r;
    const double *p, *n; /* count * 3, voxel units */
    uint32_t rays, patches;
    uint32_t *target; /* count * rays: the patches met, sorted, RADM_FF_SKY past the last */
    float *weight;    /* count * rays */
    uint32_t *kept;   /* count: distinct patches met */
} trace_job;

#define TRACE_BLOCK 32u
#define DROPPED     (UINT32_MAX - 1u)

typedef struct hit_rec {
    uint32_t target;
    float weight;
} hit_rec;

static int hit_cmp(const void *a, const void *b)
{
    const hit_rec *x = a, *y = b;
    return x->target < y->target ? -1 : x->target > y->target;
}

/* A receiver's weights (w: the ray weights landed on each patch, n
 * entries) as the file stores them [11a]: multiples of 1 / (SCALE_STEPS
 * rays), at least one step each, the sum at most 1: a sum of codes over
 * the scale (only possible when the rounding of carried rays' weights adds
 * up) takes the excess from the largest codes first, ties to the lower
 * entry. Deterministic: the same codes from the same rays. */
static void quantize(float *w, uint32_t n, uint32_t rays)
{
    const uint32_t scale = RADM_RECEIVERS_SCALE_STEPS * rays;
    uint64_t sum = 0;
    for (uint32_t k = 0; k < n; k++) {
        const double q = nearbyint((double)w[k] * RADM_RECEIVERS_SCALE_STEPS);
        const uint32_t code = q < 1.0 ? 1u : (uint32_t)q;
        w[k] = (float)code; /* the code, for now */
        sum += code;
    }
    while (sum > scale) {
        uint32_t big = 0;
        for (uint32_t k = 1; k < n; k++)
            if (w[k] > w[big]) big = k;
        if (w[big] <= 1.0f) break; /* cannot happen: n codes of 1 are at most rays * SCALE_STEPS */
        w[big] -= 1.0f;
        sum--;
    }
    for (uint32_t k = 0; k < n; k++) w[k] = (float)((double)w[k] / (double)scale);
}

static void trace_task(void *user, uint32_t task)
{
    trace_job *j = user;
    const uint32_t R = j->rays;
    uint32_t *t = malloc(sizeof(uint32_t) * R);
    float *w = malloc(sizeof(float) * R);
    hit_rec *h = malloc(sizeof(hit_rec) * R);
    const uint32_t r0 = task * TRACE_BLOCK, r1 = r0 + TRACE_BLOCK < j->r->count ? r0 + TRACE_BLOCK : j->r->count;
    for (uint32_t r = r0; r < r1; r++) {
        uint32_t *ot = j->target + (size_t)r * R;
        float *ow = j->weight + (size_t)r * R;
        if (!t || !w || !h) { /* out of memory: kept stays UINT32_MAX, the caller refuses */
            j->kept[r] = UINT32_MAX;
            continue;
        }
        /* a surface the empty space does not see (the inside of a solid
         * whose faces are double-sided) is no receiver: nothing samples
         * it, and its dark rays would darken the cells beside it through
         * the filter */
        if (!radm_formfactor_exposed(j->ff, j->p + 3 * (size_t)r, j->n + 3 * (size_t)r)) {
            j->kept[r] = DROPPED;
            continue;
        }
        radm_formfactor_gather(j->ff, j->p + 3 * (size_t)r, j->n + 3 * (size_t)r, j->r->slot[r], R, t, w);
        uint32_t m = 0;
        for (uint32_t k = 0; k < R; k++)
            if (t[k] < j->patches && w[k] > 0.0f) h[m++] = (hit_rec){t[k], w[k]};
        qsort(h, m, sizeof *h, hit_cmp);
        uint32_t kept = 0;
        for (uint32_t k = 0; k < m;) {
            double sum = 0.0; /* in ray order within one patch: qsort is not stable, the sum is exact enough */
            uint32_t e = k;
            while (e < m && h[e].target == h[k].target) sum += (double)h[e++].weight;
            ot[kept] = h[k].target;
            ow[kept] = (float)sum;
            kept++;
            k = e;
        }
        quantize(ow, kept, R);
        j->kept[r] = kept;
    }
    free(t);
    free(w);
    free(h);
}

/* ---- entry points ----------------------------------------------------------------- */

void radm_receivers_free(radm_receivers *r)
{
    if (!r) return;
    free(r->slot);
    free(r->first);
    free(r->patch);
    free(r->weight);
    free(r->point);
    free(r->normal);
    memset(r, 0, sizeof *r);
}

static radm_result oom(radm_error *err, const char *what)
{
    return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "receivers", UINT64_MAX, "out of memory for %s", what);
}

/* The receivers' slots, points and normals (voxel units in p and n) from
 * the clipped fine pieces. */
static radm_result make_slots(clip_ctx *c, const radm_patch_set *set, uint32_t s, radm_receivers *out, double **p,
                              double **n, radm_error *err)
{
    qsort(c->v, c->n, sizeof *c->v, acc_cmp);
    size_t count = 0;
    for (size_t i = 0; i < c->n; i++) count += i == 0 || c->v[i].slot != c->v[i - 1].slot;
    if (count > UINT32_MAX - 1u)
        return radm_error_set(err, RADM_ERROR_TOO_LARGE, "", "receivers", UINT64_MAX, "%zu receivers", count);
    out->slot = malloc((count ? count : 1) * sizeof *out->slot);
    out->point = malloc((count ? count : 1) * 3 * sizeof(float));
    out->normal = malloc((count ? count : 1) * 3 * sizeof(float));
    *p = malloc((count ? count : 1) * 3 * sizeof(double));
    *n = malloc((count ? count : 1) * 3 * sizeof(double));
    if (!out->slot || !out->point || !out->normal || !*p || !*n) return oom(err, "the receivers");
    uint32_t r = 0;
    for (size_t i = 0; i < c->n;) {
        size_t e = i;
        /* the largest piece's centroid and normal (the first of equals, in
         * arrival order): a point of the real surface. The area-weighted
         * centroid of all the cell's pieces of one direction (before) lies
         * between them where two parallel surfaces share a fine cell (a
         * door jamb and the wall behind it), inside the solid, and its rays
         * there found no light: pandora's engine path 17.2% against its
         * voxel faces' 6.1%, 6.1% with this (docs/BENCHMARKS.md, "Fine
         * receivers") */
        const piece_acc *big = &c->v[i];
        while (e < c->n && c->v[e].slot == c->v[i].slot) {
            const piece_acc *a = &c->v[e++];
            if (a->area > big->area) big = a;
        }
        const int axis = (int)(c->v[i].slot % 6u), k = axis / 2;
        const double len = sqrt(radm_dot3(big->n, big->n));
        for (int d = 0; d < 3; d++) {
            /* fine voxel units to the voxels' */
            (*p)[3 * (size_t)r + d] = big->c[d] / (double)s;
            (*n)[3 * (size_t)r + d] = len > 0.0 ? big->n[d] / len : (d == k ? ((axis & 1) ? -1.0 : 1.0) : 0.0);
            out->point[3 * (size_t)r + d] = (float)(set->origin[d] + (*p)[3 * (size_t)r + d] * set->voxel_size);
            out->normal[3 * (size_t)r + d] = (float)(*n)[3 * (size_t)r + d];
        }
        out->slot[r++] = c->v[i].slot;
        i = e;
    }
    out->count = r;
    return RADM_OK;
}

radm_result radm_receivers_build(const radm_scene *scene, const radm_patch_set *set, const radm_ff_context *ctx,
                                 const radm_receivers_options *opts, radm_receivers *out, radm_error *err)
{
    memset(out, 0, sizeof *out);
    radm_receivers_options o = {0};
    if (opts) o = *opts;
    const uint32_t s = o.subdiv ? o.subdiv : RADM_RECEIVERS_DEFAULT_SUBDIV;
    const uint32_t R = o.rays ? o.rays : RADM_RECEIVERS_DEFAULT_RAYS;
    if (s < 2 || s > 8 || R > 65536)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "receivers", UINT64_MAX,
                              "subdivision %u (2..8) or %u rays (at most 65536)", s, R);
    if (!set->count) return RADM_OK;
    for (int d = 0; d < 3; d++)
        if ((uint64_t)set->dims[d] * s > RADM_MAX_GRID_DIM)
            return radm_error_set(err, RADM_ERROR_TOO_LARGE, "", "receivers", UINT64_MAX,
                                  "a fine grid of %llu cells along axis %d (limit %u)",
                                  (unsigned long long)set->dims[d] * s, d, RADM_MAX_GRID_DIM);
    const uint32_t dims[3] = {set->dims[0] * s, set->dims[1] * s, set->dims[2] * s};
    clip_ctx c = {0};
    radm_result rc = radm_surface_clip(scene, set->origin, set->voxel_size / (double)s, dims, 1, on_piece, &c, err);
    double *p = NULL, *n = NULL;
    if (rc == RADM_OK) rc = make_slots(&c, set, s, out, &p, &n, err);
    free(c.v);
    trace_job j = {ctx, out, p, n, R, set->count, NULL, NULL, NULL};
    if (rc == RADM_OK) {
        j.target = malloc(((size_t)out->count * R + 1) * sizeof *j.target);
        j.weight = malloc(((size_t)out->count * R + 1) * sizeof *j.weight);
        j.kept = malloc(((size_t)out->count + 1) * sizeof *j.kept);
        if (!j.target || !j.weight || !j.kept) rc = oom(err, "the receivers' rays");
    }
    if (rc == RADM_OK) radm_parallel_for(trace_task, &j, (out->count + TRACE_BLOCK - 1) / TRACE_BLOCK, o.threads);
    uint64_t entries = 0;
    for (uint32_t r = 0; rc == RADM_OK && r < out->count; r++) {
        if (j.kept[r] == UINT32_MAX) rc = oom(err, "a receiver's rays");
        if (j.kept[r] != DROPPED) entries += j.kept[r];
    }
    if (rc == RADM_OK && entries > UINT32_MAX)
        rc = radm_error_set(err, RADM_ERROR_TOO_LARGE, "", "receivers", UINT64_MAX, "%llu weights",
                            (unsigned long long)entries);
    if (rc == RADM_OK) {
        out->first = malloc(((size_t)out->count + 1) * sizeof *out->first);
        out->patch = malloc((entries ? entries : 1) * sizeof *out->patch);
        out->weight = malloc((entries ? entries : 1) * sizeof *out->weight);
        if (!out->first || !out->patch || !out->weight) rc = oom(err, "the receivers' weights");
    }
    if (rc == RADM_OK) {
        uint32_t e = 0, k = 0;
        for (uint32_t r = 0; r < out->count; r++) {
            if (j.kept[r] == DROPPED) continue;
            out->slot[k] = out->slot[r];
            memmove(out->point + 3 * (size_t)k, out->point + 3 * (size_t)r, 3 * sizeof(float));
            memmove(out->normal + 3 * (size_t)k, out->normal + 3 * (size_t)r, 3 * sizeof(float));
            out->first[k++] = e;
            memcpy(out->patch + e, j.target + (size_t)r * R, j.kept[r] * sizeof *out->patch);
            memcpy(out->weight + e, j.weight + (size_t)r * R, j.kept[r] * sizeof *out->weight);
            e += j.kept[r];
        }
        out->count = k;
        out->first[k] = e;
        out->entries = e;
        out->subdiv = s;
        out->rays = R;
        out->scale = RADM_RECEIVERS_SCALE_STEPS * R;
        memcpy(out->dims, dims, sizeof dims);
    }
    free(j.target);
    free(j.weight);
    free(j.kept);
    free(p);
    free(n);
    if (rc != RADM_OK) radm_receivers_free(out);
    return rc;
}
