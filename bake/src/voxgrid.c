/* The voxel model's occupancy: bit arrays, the reachability fill, the
 * visibility march (see voxgrid.h). */
#include "voxgrid.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

uint64_t radm_voxgrid_bytes(uint64_t voxels) { return 2u * ((voxels + 63u) / 64u) * sizeof(uint64_t); }

int radm_voxgrid_init(radm_voxgrid *g, const uint32_t dims[3])
{
    memset(g, 0, sizeof *g);
    uint64_t n = (uint64_t)dims[0] * dims[1] * dims[2];
    size_t words = (size_t)((n + 63u) / 64u);
    g->occ = calloc(words ? words : 1, sizeof(uint64_t));
    g->reach = calloc(words ? words : 1, sizeof(uint64_t));
    if (!g->occ || !g->reach) {
        radm_voxgrid_free(g);
        return 0;
    }
    memcpy(g->dims, dims, sizeof g->dims);
    g->count = n;
    return 1;
}

void radm_voxgrid_free(radm_voxgrid *g)
{
    if (!g) return;
    free(g->occ);
    free(g->reach);
    memset(g, 0, sizeof *g);
}

/* ---- reachability: scanline fill along x ---------------------------------- */

typedef struct run_stack {
    uint32_t (*v)[3]; /* (i, j, k): some empty, unvisited voxel of a run to fill */
    size_t n, cap;
} run_stack;

static int push(run_stack *s, uint32_t i, uint32_t j, uint32_t k)
{
    if (s->n == s->cap) {
        size_t cap = s->cap ? 2 * s->cap : 4096;
        uint32_t(*v)[3] = realloc(s->v, cap * sizeof *v);
        if (!v) return 0;
        s->v = v;
        s->cap = cap;
    }
    s->v[s->n][0] = i;
    s->v[s->n][1] = j;
    s->v[s->n][2] = k;
    s->n++;
    return 1;
}

static int open_voxel(const radm_voxgrid *g, uint64_t lin)
{
    return !radm_voxgrid_bit(g->occ, lin) && !radm_voxgrid_bit(g->reach, lin);
}

/* Pushes one seed per maximal open run of row (j, k) within [i0, i1]. */
static int push_runs(const radm_voxgrid *g, run_stack *s, uint32_t i0, uint32_t i1, uint32_t j, uint32_t k)
{
    int in_run = 0;
    for (uint32_t i = i0; i <= i1; i++) {
        int open = open_voxel(g, radm_voxgrid_linear(g, i, j, k));
        if (open && !in_run && !push(s, i, j, k)) return 0;
        in_run = open;
    }
    return 1;
}

static int fill(radm_voxgrid *g, run_stack *s)
{
    const uint32_t X = g->dims[0], Y = g->dims[1], Z = g->dims[2];
    while (s->n) {
        s->n--;
        uint32_t i = s->v[s->n][0], j = s->v[s->n][1], k = s->v[s->n][2];
        if (!open_voxel(g, radm_voxgrid_linear(g, i, j, k))) continue;
        uint32_t a = i, b = i;
        while (a > 0 && open_voxel(g, radm_voxgrid_linear(g, a - 1, j, k))) a--;
        while (b + 1 < X && open_voxel(g, radm_voxgrid_linear(g, b + 1, j, k))) b++;
        for (uint32_t x = a; x <= b; x++) radm_voxgrid_set(g->reach, radm_voxgrid_linear(g, x, j, k));
        if (j > 0 && !push_runs(g, s, a, b, j - 1, k)) return 0;
        if (j + 1 < Y && !push_runs(g, s, a, b, j + 1, k)) return 0;
        if (k > 0 && !push_runs(g, s, a, b, j, k - 1)) return 0;
        if (k + 1 < Z && !push_runs(g, s, a, b, j, k + 1)) return 0;
    }
    return 1;
}

static int seed(const radm_voxgrid *g, run_stack *s, uint64_t lin)
{
    const uint64_t X = g->dims[0], Y = g->dims[1];
    if (radm_voxgrid_bit(g->occ, lin)) return 1; /* callers resolve occupied seeds */
    return push(s, (uint32_t)(lin % X), (uint32_t)((lin / X) % Y), (uint32_t)(lin / (X * Y)));
}

int radm_voxgrid_flood(radm_voxgrid *g, const uint64_t *seeds, size_t seed_count, int outside)
{
    run_stack s = {0};
    int ok = 1;
    const uint32_t X = g->dims[0], Y = g->dims[1], Z = g->dims[2];
    if (!X || !Y || !Z) return 1;
    /* The outer layer: its six sides, as runs (push_runs skips occupied voxels). */
    for (uint32_t k = 0; k < Z && ok && outside; k++)
        for (uint32_t j = 0; j < Y && ok; j++) {
            int side = j == 0 || k == 0 || j + 1 == Y || k + 1 == Z;
            if (side) {
                ok = push_runs(g, &s, 0, X - 1, j, k);
            } else {
                if (open_voxel(g, radm_voxgrid_linear(g, 0, j, k))) ok = push(&s, 0, j, k);
                if (ok && open_voxel(g, radm_voxgrid_linear(g, X - 1, j, k))) ok = push(&s, X - 1, j, k);
            }
            if (ok && s.n > 65536) ok = fill(g, &s);
        }
    for (size_t q = 0; q < seed_count && ok; q++)
        if (seeds[q] < g->count) ok = seed(g, &s, seeds[q]);
    if (ok) ok = fill(g, &s);
    free(s.v);
    return ok;
}

/* ---- visibility ------------------------------------------------------------ */

/* Clips the segment a -> b to the grid box [0, dims]: 0 when it misses. */
static int clip_to_grid(const radm_voxgrid *g, const double a[3], const double b[3], double ca[3], double cb[3])
{
    double t0 = 0.0, t1 = 1.0;
    for (int k = 0; k < 3; k++) {
        double d = b[k] - a[k], hi = (double)g->dims[k];
        if (d == 0.0) {
            if (a[k] < 0.0 || a[k] >= hi) return 0;
            continue;
        }
        double ta = (0.0 - a[k]) / d, tb = (hi - a[k]) / d;
        if (ta > tb) {
            double s = ta;
            ta = tb;
            tb = s;
        }
        t0 = fmax(t0, ta);
        t1 = fmin(t1, tb);
    }
    if (!(t0 <= t1)) return 0;
    for (int k = 0; k < 3; k++) {
        ca[k] = a[k] + t0 * (b[k] - a[k]);
        cb[k] = a[k] + t1 * (b[k] - a[k]);
    }
    return 1;
}

static int64_t cell(double x, uint32_t dim)
{
    int64_t c = (int64_t)floor(x);
    return c < 0 ? 0 : c >= (int64_t)dim ? (int64_t)dim - 1 : c;
}

int radm_voxgrid_visible(const radm_voxgrid *g, const double a0[3], const double b0[3])
{
    int64_t v[3], e[3], step[3];
    double tmax[3], tdelta[3], a[3], b[3];
    if (!clip_to_grid(g, a0, b0, a, b)) return 1; /* outside the grid nothing blocks */
    for (int k = 0; k < 3; k++) {
        v[k] = cell(a[k], g->dims[k]);
        e[k] = cell(b[k], g->dims[k]);
        double d = b[k] - a[k];
        if (d > 0) {
            step[k] = 1;
            tdelta[k] = 1.0 / d;
            tmax[k] = ((double)(v[k] + 1) - a[k]) / d;
        } else if (d < 0) {
            step[k] = -1;
            tdelta[k] = -1.0 / d;
            tmax[k] = ((double)v[k] - a[k]) / d;
        } else {
            step[k] = 0;
            tdelta[k] = INFINITY;
            tmax[k] = INFINITY;
        }
    }
    const uint64_t X = g->dims[0], XY = (uint64_t)g->dims[0] * g->dims[1];
    const int64_t limit = (int64_t)llabs(e[0] - v[0]) + llabs(e[1] - v[1]) + llabs(e[2] - v[2]);
    for (int64_t n = 0; n <= limit; n++) {
        uint64_t lin = (uint64_t)v[0] + X * (uint64_t)v[1] + XY * (uint64_t)v[2];
        if (radm_voxgrid_bit(g->occ, lin)) return 0;
        if (v[0] == e[0] && v[1] == e[1] && v[2] == e[2]) return 1;
        int k = tmax[0] < tmax[1] ? (tmax[0] < tmax[2] ? 0 : 2) : (tmax[1] < tmax[2] ? 1 : 2);
        {
            /* A segment through a voxel edge or corner (a tie) touches every
             * voxel there: blocked if any is occupied, so rays cannot slip
             * between two occupied voxels that meet along an edge. */
            for (int q = 0; q < 3; q++) {
                if (q == k || v[q] == e[q] || !(fabs(tmax[q] - tmax[k]) <= 1e-9)) continue;
                int64_t w[3] = {v[0], v[1], v[2]};
                w[q] += step[q];
                if (radm_voxgrid_bit(g->occ, (uint64_t)w[0] + X * (uint64_t)w[1] + XY * (uint64_t)w[2])) return 0;
            }
        }
        if (v[k] == e[k]) {
            /* Rounding put the crossing past the end on this axis: take the
             * next axis that still has voxels to go. */
            k = -1;
            for (int q = 0; q < 3; q++)
                if (v[q] != e[q] && (k < 0 || tmax[q] < tmax[k])) k = q;
            if (k < 0) return 1;
        }
        v[k] += step[k];
        tmax[k] += tdelta[k];
    }
    return 1;
}

int radm_voxgrid_hit(const radm_voxgrid *g, const double a[3], const double d[3])
{
    int64_t v[3], step[3];
    double tmax[3], tdelta[3];
    for (int k = 0; k < 3; k++) {
        v[k] = (int64_t)floor(a[k]);
        if (v[k] < 0 || v[k] >= (int64_t)g->dims[k]) return 0;
        if (d[k] > 0) {
            step[k] = 1;
            tdelta[k] = 1.0 / d[k];
            tmax[k] = ((double)(v[k] + 1) - a[k]) / d[k];
        } else if (d[k] < 0) {
            step[k] = -1;
            tdelta[k] = -1.0 / d[k];
            tmax[k] = ((double)v[k] - a[k]) / d[k];
        } else {
            step[k] = 0;
            tdelta[k] = INFINITY;
            tmax[k] = INFINITY;
        }
    }
    const uint64_t X = g->dims[0], XY = (uint64_t)g->dims[0] * g->dims[1];
    for (;;) {
        int k = tmax[0] < tmax[1] ? (tmax[0] < tmax[2] ? 0 : 2) : (tmax[1] < tmax[2] ? 1 : 2);
        for (int q = 0; q < 3; q++) { /* ties: as radm_voxgrid_visible */
            if (q == k || !(fabs(tmax[q] - tmax[k]) <= 1e-9)) continue;
            int64_t w[3] = {v[0], v[1], v[2]};
            w[q] += step[q];
            if (w[q] < 0 || w[q] >= (int64_t)g->dims[q]) continue;
            if (radm_voxgrid_bit(g->occ, (uint64_t)w[0] + X * (uint64_t)w[1] + XY * (uint64_t)w[2])) return 1;
        }
        v[k] += step[k];
        if (v[k] < 0 || v[k] >= (int64_t)g->dims[k]) return 0;
        tmax[k] += tdelta[k];
        if (radm_voxgrid_bit(g->occ, (uint64_t)v[0] + X * (uint64_t)v[1] + XY * (uint64_t)v[2])) return 1;
    }
}
