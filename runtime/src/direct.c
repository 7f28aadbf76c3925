/* direct.c: the direct light per patch for KHR_lights_punctual lights and
 * emissive patches, with shadows by a voxel DDA (radm/runtime.h). */
#include <assert.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "radm/runtime.h"
#include "radm_common.h" /* radm_khr_falloff, radm_khr_cone */
#include "runtime_internal.h"

/* Grids up to 2^27 voxels (16 MiB of bits) get the occupancy bitset. */
#define RADM_DIRECT_BITSET_MAX (1ull << 27)
/* Grids up to 2^18 voxels (2 MiB for the eight) get a field per octant of
 * the march's direction: each voxel's side, up to RADM_DIRECT_REACH, of the
 * largest empty cube that has the voxel as its corner and lies towards that
 * octant (a ray moves along each axis one way, so what lies behind it does
 * not matter: beside a wall the Chebyshev distance is 1). Larger grids up to
 * 2^21 voxels (2 MiB) get one distance field, each voxel's Chebyshev
 * distance in voxels to the nearest occupied one, up to RADM_DIRECT_REACH
 * (which stands for that or more). A cap of 6 measured faster than 12 on
 * the 2048-patch box and Sponza (skip's arrays are smaller and it is then
 * inlined in walk); walk skips from 3 on. */
#define RADM_DIRECT_OCTANT_MAX (1ull << 18)
#define RADM_DIRECT_DIST_MAX   (1ull << 21)
#define RADM_DIRECT_REACH      6
#define RADM_DIRECT_SKIP_FROM  3

/* What radm_direct_compute needs of a patch whatever the lights: worked out
 * once at creation (it was a third of the helper's time, every frame). */
typedef struct direct_patch {
    double c[3];       /* the lit point: the patch's point lifted off the face */
    double g[3];       /* o in grid units, (o - grid_origin) / voxel_size: the march's start */
    float albedo[3];   /* the patch's, here so that the loop over patches reads one array */
    float emission[3]; /* the same */
    int64_t linear;    /* the start voxel's linear index (when inside) */
    int32_t start[3];  /* the voxel holding g (when inside) */
    uint16_t axis;     /* the normal's RADM_AXIS_* (0 for a bad one, as axis_normal) */
    uint16_t inside;   /* 1 when g lies in the grid box, 0 <= g < grid_dims */
} direct_patch;

struct radm_direct {
    const radm_asset *asset;
    radm_allocator al;
    uint32_t *inverse;  /* N: patch -> storage index, UINT32_MAX outside the matrix */
    uint64_t *occupied; /* sorted unique voxel linear indices (i + X*(j + Y*k)) */
    uint32_t occupied_count;
    uint64_t *bits;    /* the same as a bit per voxel, when the grid has at most RADM_DIRECT_BITSET_MAX voxels */
    direct_patch *pre; /* N: what the lights need of each patch, worked out at creation */
    double (*o)[3];    /* N: the shadow ray's start in metres, inside the voxel in front of the face (a sun
                        * away from march_sun's reach, or a start outside the grid) */
    uint8_t *dist;     /* the distance field (past RADM_DIRECT_OCTANT_MAX, up to RADM_DIRECT_DIST_MAX), or NULL */
    uint8_t *octant;   /* 8 x voxels: the octant fields (RADM_DIRECT_OCTANT_MAX), or NULL; octant o has
                        * bit k set where the march steps down along axis k */
    uint64_t voxels;   /* X * Y * Z */
    unsigned plain;    /* radm_direct_plain_: RADM_DIRECT_PLAIN_* (tests) */
    int64_t dims[3];   /* grid_dims */
    size_t heap_bytes;
};

static int cmp_u64(const void *pa, const void *pb)
{
    uint64_t a = *(const uint64_t *)pa, b = *(const uint64_t *)pb;
    return a < b ? -1 : a > b;
}

static const float axis_normal[RADM_AXIS_COUNT][3] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                                      {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};

/* floor(x) as an integer, without libm's call (x finite, |x| < 2^62). */
static inline int64_t ifloor(double x)
{
    const int64_t i = (int64_t)x;
    return i - (x < (double)i);
}

static void patch_setup(const radm_meta *meta, const radm_patch *pa, direct_patch *q, double o[3])
{
    q->axis = pa->axis < RADM_AXIS_COUNT ? pa->axis : 0;
    const float *n = axis_normal[q->axis];
    float cf[3];
    radm_patch_center(meta, pa, cf);
    const int ax = pa->axis / 2; /* the coordinate the normal runs along */
    for (int k = 0; k < 3; k++) {
        /* Lights are evaluated at the surface (the patch's point, the
         * centroid of what it stands for; parts of one face differ),
         * lifted off it a little along the normal. */
        q->c[k] = (double)pa->point[k] + 1e-3 * meta->voxel_size * n[k];
        /* The shadow ray starts at the same place moved onto the face
         * rectangle and just in front of it, i.e. inside the voxel in
         * front of the face: the point itself may lie inside its own
         * (occupied) voxel or up to half a voxel beside it. */
        const double lo = (double)meta->grid_origin[k] + ((double)pa->voxel[k] + 1e-3) * meta->voxel_size;
        const double hi = lo + (1.0 - 2e-3) * meta->voxel_size;
        const double cl = q->c[k] > lo ? q->c[k] : lo; /* fmin(fmax(c, lo), hi) for finite c, without libm */
        o[k] = k == ax ? (double)cf[k] + 1e-3 * meta->voxel_size * n[k] : cl < hi ? cl : hi;
        q->g[k] = (o[k] - meta->grid_origin[k]) / meta->voxel_size;
        q->albedo[k] = pa->albedo[k];
        q->emission[k] = pa->emission[k];
    }
    q->inside = 1;
    for (int k = 0; k < 3; k++) {
        if (!(q->g[k] >= 0.0 && q->g[k] < (double)meta->grid_dims[k])) q->inside = 0;
        q->start[k] = q->inside ? (int32_t)ifloor(q->g[k]) : 0;
    }
    q->linear = q->inside ? q->start[0] +
                                (int64_t)meta->grid_dims[0] * (q->start[1] + (int64_t)meta->grid_dims[1] * q->start[2])
                          : 0;
}

/* One axis of the separable Chebyshev distance: each voxel's value becomes
 * the least over the voxels j away along axis a of max(their value, j), so
 * after the three axes it is min(RADM_DIRECT_REACH, the distance to the
 * nearest occupied voxel) exactly (max(a, min b) = min max(a, b)). line
 * holds one line of the grid. */
static void distance_pass(uint8_t *dist, const uint32_t dims[3], int a, uint8_t *line)
{
    const size_t stride[3] = {1, dims[0], (size_t)dims[0] * dims[1]};
    const uint32_t n = dims[a], u = a == 0 ? 1 : 0, w = a == 2 ? 1 : 2;
    for (uint32_t j = 0; j < dims[w]; j++)
        for (uint32_t i = 0; i < dims[u]; i++) {
            uint8_t *base = dist + i * stride[u] + j * stride[w];
            for (uint32_t x = 0; x < n; x++) line[x] = base[x * stride[a]];
            for (uint32_t x = 0; x < n; x++) {
                uint32_t best = line[x];
                for (uint32_t t = 1; t < best; t++) {
                    if (x >= t && line[x - t] < best) best = line[x - t] > t ? line[x - t] : t;
                    if (x + t < n && line[x + t] < best) best = line[x + t] > t ? line[x + t] : t;
                }
                base[x * stride[a]] = (uint8_t)best;
            }
        }
}

/* The octant field of octant o: a voxel's value is 0 when occupied, else 1
 * plus the least over its seven neighbours towards the octant (past the
 * grid: RADM_DIRECT_REACH, the ray leaves there), capped: the cube of side s
 * at v is v and the cubes of side s - 1 at those neighbours. */
static void octant_pass(const uint64_t *bits, const uint32_t dims[3], int o, uint8_t *f)
{
    const int64_t X = dims[0], Y = dims[1], Z = dims[2];
    const int sx = o & 1 ? -1 : 1, sy = o & 2 ? -1 : 1, sz = o & 4 ? -1 : 1;
    for (int64_t kk = 0; kk < Z; kk++) {
        const int64_t k = sz > 0 ? Z - 1 - kk : kk;
        for (int64_t jj = 0; jj < Y; jj++) {
            const int64_t j = sy > 0 ? Y - 1 - jj : jj;
            for (int64_t ii = 0; ii < X; ii++) {
                const int64_t i = sx > 0 ? X - 1 - ii : ii;
                const int64_t at = i + X * (j + Y * k);
                if ((bits[at >> 6] >> (at & 63)) & 1u) {
                    f[at] = 0;
                    continue;
                }
                int least = RADM_DIRECT_REACH;
                for (int c = 1; c < 8; c++) {
                    const int64_t ni = i + (c & 1 ? sx : 0), nj = j + (c & 2 ? sy : 0), nk = k + (c & 4 ? sz : 0);
                    if (ni < 0 || ni >= X || nj < 0 || nj >= Y || nk < 0 || nk >= Z) continue;
                    const int nv = f[ni + X * (nj + Y * nk)];
                    if (nv < least) least = nv;
                }
                f[at] = (uint8_t)(least + 1 < RADM_DIRECT_REACH ? least + 1 : RADM_DIRECT_REACH);
            }
        }
    }
}

radm_result radm_direct_create(const radm_asset *asset, const radm_allocator *allocator, radm_direct **out,
                               radm_error *err)
{
    assert(asset && out);
    *out = NULL;
    radm_allocator al;
    radm_result ar = radm_rt_allocator_take_(allocator, &al, err);
    if (ar != RADM_OK) return ar;
    const radm_meta *meta = &asset->meta;
    const uint32_t n = meta->patch_count;
    radm_direct *d = radm_rt_alloc_zero_(&al, 1, sizeof *d);
    if (!d) return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "direct light", UINT64_MAX, "out of memory");
    d->asset = asset;
    d->al = al;
    d->inverse = radm_rt_alloc_zero_(&al, n, sizeof *d->inverse);
    d->occupied = radm_rt_alloc_zero_(&al, n, sizeof *d->occupied);
    d->pre = radm_rt_alloc_zero_(&al, n ? n : 1, sizeof *d->pre);
    d->o = radm_rt_alloc_zero_(&al, n ? n : 1, sizeof *d->o);
    if (!d->inverse || !d->occupied || !d->pre || !d->o) {
        radm_direct_destroy(d);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "direct light", UINT64_MAX,
                              "out of memory for %u patches", n);
    }
    d->heap_bytes = sizeof *d + (size_t)n * (sizeof *d->inverse + sizeof *d->occupied) +
                    (size_t)(n ? n : 1) * (sizeof *d->pre + sizeof *d->o);
    for (int k = 0; k < 3; k++) d->dims[k] = meta->grid_dims[k];
    for (uint32_t p = 0; p < n; p++) patch_setup(meta, &asset->patches[p], &d->pre[p], d->o[p]);
    for (uint32_t p = 0; p < n; p++) d->inverse[p] = UINT32_MAX;
    for (uint32_t s = 0; s < meta->matrix_size; s++) d->inverse[asset->perm[s]] = s;
    /* Occupancy for the shadow march. */
    const uint64_t dx = meta->grid_dims[0], dy = meta->grid_dims[1];
    for (uint32_t p = 0; p < n; p++) {
        const radm_patch *pa = &asset->patches[p];
        d->occupied[p] = pa->voxel[0] + dx * (pa->voxel[1] + dy * (uint64_t)pa->voxel[2]);
    }
    qsort(d->occupied, n, sizeof *d->occupied, cmp_u64);
    uint32_t k = 0;
    for (uint32_t p = 0; p < n; p++)
        if (k == 0 || d->occupied[k - 1] != d->occupied[p]) d->occupied[k++] = d->occupied[p];
    d->occupied_count = k;
    /* A bit per voxel: the march's test is then one load instead of a binary
     * search over the occupied voxels (the helper cost 3x the patch solve on
     * the 2048-patch Cornell box with two lights). Grids past the cap keep
     * the search alone (no allocation in proportion to an empty grid). */
    const uint64_t voxels = dx * dy * (uint64_t)meta->grid_dims[2];
    if (voxels <= RADM_DIRECT_BITSET_MAX) {
        const size_t words = (size_t)((voxels + 63) / 64);
        d->bits = radm_rt_alloc_zero_(&al, words ? words : 1, sizeof *d->bits);
        if (!d->bits) {
            radm_direct_destroy(d);
            return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "direct light", UINT64_MAX,
                                  "out of memory for the occupancy of %llu voxels", (unsigned long long)voxels);
        }
        d->heap_bytes += (words ? words : 1) * sizeof *d->bits;
        for (uint32_t i = 0; i < k; i++) d->bits[d->occupied[i] >> 6] |= 1ull << (d->occupied[i] & 63);
    }
    /* The distance field: the march crosses the voxels within distance r - 1
     * of one at distance r without looking at them (see walk). */
    d->voxels = voxels;
    if (voxels <= RADM_DIRECT_OCTANT_MAX && voxels > 0 && d->bits) {
        d->octant = radm_rt_alloc_zero_(&al, (size_t)voxels * 8, 1);
        if (!d->octant) {
            radm_direct_destroy(d);
            return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "direct light", UINT64_MAX,
                                  "out of memory for the octant fields of %llu voxels", (unsigned long long)voxels);
        }
        d->heap_bytes += (size_t)voxels * 8;
        for (int o = 0; o < 8; o++) octant_pass(d->bits, meta->grid_dims, o, d->octant + (size_t)o * voxels);
    } else if (voxels <= RADM_DIRECT_DIST_MAX && voxels > 0) {
        uint32_t longest = meta->grid_dims[0];
        for (int a = 1; a < 3; a++)
            if (meta->grid_dims[a] > longest) longest = meta->grid_dims[a];
        /* one block: the field, then one line of the grid for its passes */
        d->dist = radm_rt_alloc_zero_(&al, (size_t)voxels + longest, 1);
        if (!d->dist) {
            radm_direct_destroy(d);
            return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "direct light", UINT64_MAX,
                                  "out of memory for the distance field of %llu voxels", (unsigned long long)voxels);
        }
        d->heap_bytes += (size_t)voxels + longest;
        memset(d->dist, RADM_DIRECT_REACH, (size_t)voxels);
        for (uint32_t i = 0; i < k; i++) d->dist[d->occupied[i]] = 0;
        for (int a = 0; a < 3; a++) distance_pass(d->dist, meta->grid_dims, a, d->dist + voxels);
    }
    *out = d;
    return RADM_OK;
}

void radm_direct_destroy(radm_direct *d)
{
    if (!d) return;
    radm_allocator al = d->al;
    radm_rt_release_(&al, d->inverse);
    radm_rt_release_(&al, d->occupied);
    radm_rt_release_(&al, d->bits);
    radm_rt_release_(&al, d->pre);
    radm_rt_release_(&al, d->o);
    radm_rt_release_(&al, d->dist);
    radm_rt_release_(&al, d->octant);
    radm_rt_release_(&al, d);
}

const uint32_t *radm_direct_inverse_(const radm_direct *d) { return d->inverse; }

void radm_direct_plain_(radm_direct *d, unsigned plain) { d->plain = plain; }

size_t radm_direct_heap_bytes_(const radm_direct *d) { return d->heap_bytes; }

/* 1 when some patch lies on the voxel with linear index i + X*(j + Y*k). */
static int occupied(const radm_direct *d, uint64_t linear)
{
    if (d->bits) return (int)((d->bits[linear >> 6] >> (linear & 63)) & 1u);
    uint32_t lo = 0, hi = d->occupied_count;
    while (lo < hi) {
        uint32_t mid = lo + (hi - lo) / 2;
        if (d->occupied[mid] < linear)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo < d->occupied_count && d->occupied[lo] == linear;
}

/* The state of a march: the voxel v (and its linear index), the ray
 * parameter of the next crossing along each axis, the parameter's step per
 * voxel, t1 where the segment (clipped to the grid) ends and end_linear the
 * voxel holding its end (-1 outside the grid). */
typedef struct march_state {
    int64_t v[3], step[3], stride[3], dims[3], end[3], linear, end_linear;
    double tmax[3], tdelta[3], t1;
} march_state;

/* The march at a voxel whose field value is more than r (every voxel at most
 * r away along each axis is empty: for the octant field, those that lie
 * along the directions the march moves): the crossings it meets along each
 * axis while it stays within r voxels of it, worked out axis by axis (each a chain of the same
 * additions as the step by step march: the same bits), without the step by
 * step choice of the axis. Every crossing before T, the least of the
 * crossings r + 1 along each axis (and t1), is taken: the voxels between
 * are empty, since the march takes the crossings in the order of their
 * parameters. Returns the crossings taken, or -1 when the march leaves the
 * grid there (nothing met: visible). The end's voxel must not be among the
 * voxels crossed. */
static inline int64_t skip(march_state *m, int r)
{
    if (m->end_linear >= 0) {
        int64_t far = 0;
        for (int k = 0; k < 3; k++) {
            const int64_t e = m->end[k] - m->v[k], a = e < 0 ? -e : e;
            if (a > far) far = a;
        }
        if (far <= r) return 0;
    }
    /* T = min(t1, the r-th crossing along each axis). The crossings along an
     * axis only grow, so one is worked out only while below T as it stands:
     * one at or past it is not taken, nor are those after it, nor can its r-th
     * lower T. The axis with the shortest step goes first (its r-th is T
     * most often, and the others then stop after a few). */
    double h[3][RADM_DIRECT_REACH + 1];
    int len[3];
    const int first =
        m->tdelta[0] < m->tdelta[1] ? (m->tdelta[0] < m->tdelta[2] ? 0 : 2) : (m->tdelta[1] < m->tdelta[2] ? 1 : 2);
    double T = m->t1;
    for (int kk = 0; kk < 3; kk++) {
        const int k = kk == 0 ? first : kk == first ? 0 : kk;
        const double td = m->tdelta[k];
        double x = m->tmax[k];
        int i = 0;
        h[k][0] = x;
        while (x < T && i < r) {
            x += td;
            h[k][++i] = x;
        }
        if (i == r && x < T) T = x;
        len[k] = i; /* h[k][0..len] are set, and h[k][len] >= T or len = r */
    }
    int64_t taken = 0;
    int j[3];
    for (int k = 0; k < 3; k++) {
        j[k] = 0;
        const int top = len[k] < r ? len[k] : r;
        for (int i = 0; i < top; i++) j[k] += h[k][i] < T;
        taken += j[k];
    }
    if (taken == 0) return 0;
    for (int k = 0; k < 3; k++) {
        m->v[k] += m->step[k] * j[k];
        if ((uint64_t)m->v[k] >= (uint64_t)m->dims[k]) return -1;
        m->tmax[k] = h[k][j[k]];
        m->linear += m->stride[k] * j[k];
    }
    return taken;
}

#if defined(__GNUC__)
#define RADM_DIRECT_NOINLINE __attribute__((noinline))
#else
#define RADM_DIRECT_NOINLINE
#endif

/* Amanatides-Woo: steps from voxel to voxel until an occupied one (0) or
 * the end (1). test: whether the first voxel counts; skip_end: whether the
 * end's voxel does. One function for every caller (inlined at each, the
 * helper ran slower), its state in locals: the choice of the axis is masks,
 * not an index into an array of the state (each step waited on the store of
 * the one before). With the distance fields (not radm_direct_plain_), a voxel
 * at distance r >= RADM_DIRECT_SKIP_FROM goes to skip. */
static RADM_DIRECT_NOINLINE int walk(const radm_direct *dr, march_state *m, int test, int skip_end)
{
    const int64_t limit = m->dims[0] + m->dims[1] + m->dims[2] + 3;
    const uint64_t X = (uint64_t)m->dims[0], Y = (uint64_t)m->dims[1], Z = (uint64_t)m->dims[2];
    const int64_t s0 = m->step[0], s1 = m->step[1], s2 = m->step[2];
    const int64_t l0 = m->stride[0], l1 = m->stride[1], l2 = m->stride[2];
    const double d0 = m->tdelta[0], d1 = m->tdelta[1], d2 = m->tdelta[2], t1 = m->t1;
    const int64_t end = m->end_linear;
    const int fields = !(dr->plain & RADM_DIRECT_PLAIN_FIELDS);
    const uint8_t *dist = fields ? dr->dist : NULL;
    if (dr->octant && fields) /* the field of the ray's octant (an axis it does not move along: either) */
        dist = dr->octant + (size_t)((s0 < 0) | (s1 < 0) << 1 | (s2 < 0) << 2) * dr->voxels;
    double x0 = m->tmax[0], x1 = m->tmax[1], x2 = m->tmax[2];
    int64_t v0 = m->v[0], v1 = m->v[1], v2 = m->v[2], linear = m->linear;
    for (int64_t n = 0; n < limit; n++) {
        if (linear == end) {
            if (test && !skip_end && occupied(dr, (uint64_t)linear)) return 0;
            break;
        }
        if (test && dist) {
            const int r = dist[linear];
            if (r == 0) return 0;
            if (r >= RADM_DIRECT_SKIP_FROM) {
                m->v[0] = v0, m->v[1] = v1, m->v[2] = v2, m->linear = linear;
                m->tmax[0] = x0, m->tmax[1] = x1, m->tmax[2] = x2;
                const int64_t skipped = skip(m, r - 1);
                if (skipped < 0) return 1;
                if (skipped > 0) {
                    v0 = m->v[0], v1 = m->v[1], v2 = m->v[2], linear = m->linear;
                    x0 = m->tmax[0], x1 = m->tmax[1], x2 = m->tmax[2];
                    n += skipped - 1;
                    continue;
                }
            }
        } else if (test && occupied(dr, (uint64_t)linear))
            return 0;
        test = 1;
        /* the axis of the nearest crossing (ties: the later axis) */
        const int c01 = x0 < x1, c02 = x0 < x2, c12 = x1 < x2;
        const int64_t k0 = -(int64_t)(c01 & c02), k1 = -(int64_t)((!c01) & c12), k2 = ~(k0 | k1);
        const double xk = k0 ? x0 : k1 ? x1 : x2;
        if (xk > t1) break;
        v0 += s0 & k0, v1 += s1 & k1, v2 += s2 & k2;
        if (((uint64_t)v0 >= X) | ((uint64_t)v1 >= Y) | ((uint64_t)v2 >= Z)) break;
        linear += (l0 & k0) + (l1 & k1) + (l2 & k2);
        x0 = k0 ? x0 + d0 : x0, x1 = k1 ? x1 + d1 : x1, x2 = k2 ? x2 + d2 : x2;
    }
    return 1;
}

/* v moves monotonically along each axis: it is the start voxel at the first
 * step or never, and the end voxel only if that lies in the grid (then at
 * most once: the march stops there). */
static inline int64_t end_linear(const int64_t end[3], const int64_t dims[3])
{
    const int inside =
        end[0] >= 0 && end[0] < dims[0] && end[1] >= 0 && end[1] < dims[1] && end[2] >= 0 && end[2] < dims[2];
    return inside ? end[0] + dims[0] * (end[1] + dims[1] * end[2]) : -1;
}

/* The march of the segment ga -> gb through the grid, both in grid units
 * ((x - grid_origin) / voxel_size). Returns 0 at the first opaque voxel, 1
 * when none is crossed. The voxel holding ga (when skip_start) and the
 * voxel holding gb (when skip_end) do not count. */
static int march(const radm_direct *dr, const double ga[3], const double gb[3], int skip_start, int skip_end)
{
    const radm_meta *meta = &dr->asset->meta;
    march_state m;
    double d[3], t0 = 0.0, t1 = 1.0;
    int64_t start[3], end[3];
    for (int k = 0; k < 3; k++) {
        m.dims[k] = meta->grid_dims[k];
        d[k] = gb[k] - ga[k];
        start[k] = ifloor(ga[k]);
        end[k] = ifloor(ga[k] + d[k]);
    }
    /* Clip to the grid box [0, dims]. */
    for (int k = 0; k < 3; k++) {
        if (d[k] == 0.0) {
            if (ga[k] < 0.0 || ga[k] >= (double)m.dims[k]) return 1;
            continue;
        }
        double ta = (0.0 - ga[k]) / d[k], tb = ((double)m.dims[k] - ga[k]) / d[k];
        if (ta > tb) {
            double s = ta;
            ta = tb;
            tb = s;
        }
        if (ta > t0) t0 = ta;
        if (tb < t1) t1 = tb;
    }
    if (!(t0 < t1)) return 1;
    m.t1 = t1;
    m.stride[0] = 1;
    m.stride[1] = m.dims[0];
    m.stride[2] = m.dims[0] * m.dims[1];
    for (int k = 0; k < 3; k++) {
        double p = ga[k] + d[k] * t0;
        int64_t v = ifloor(p);
        if (v < 0) v = 0;
        if (v >= m.dims[k]) v = m.dims[k] - 1;
        m.v[k] = v;
        if (d[k] > 0.0) {
            m.step[k] = 1;
            m.tmax[k] = ((double)(v + 1) - ga[k]) / d[k];
            m.tdelta[k] = 1.0 / d[k];
        } else if (d[k] < 0.0) {
            m.step[k] = -1;
            m.stride[k] = -m.stride[k];
            m.tmax[k] = ((double)v - ga[k]) / d[k];
            m.tdelta[k] = -1.0 / d[k];
        } else {
            m.step[k] = 0;
            m.tmax[k] = INFINITY;
            m.tdelta[k] = INFINITY;
        }
    }
    m.linear = m.v[0] + m.dims[0] * (m.v[1] + m.dims[1] * m.v[2]);
    m.end_linear = end_linear(end, m.dims);
    for (int k = 0; k < 3; k++) m.end[k] = end[k];
    const int at_start = m.v[0] == start[0] && m.v[1] == start[1] && m.v[2] == start[2];
    return walk(dr, &m, !(skip_start && at_start), skip_end);
}

/* The rest of march_patch and march_sun once the axes are set up: the
 * march from the patch's start voxel up to t1, to the end voxel end (NULL:
 * none in the grid, a sun's ray). */
static inline int march_from_start(const radm_direct *dr, march_state *m, const direct_patch *q, double t1,
                                   const int64_t end[3], int skip_end)
{
    if (!(0.0 < t1)) return 1;
    m->t1 = t1;
    m->stride[0] = m->step[0];
    m->stride[1] = m->step[1] * m->dims[0];
    m->stride[2] = m->step[2] * m->dims[0] * m->dims[1];
    m->linear = q->linear;
    m->end_linear = end ? end_linear(end, m->dims) : -1;
    for (int k = 0; k < 3; k++) m->end[k] = end ? end[k] : -1;
    return walk(dr, m, 1, skip_end);
}

/* march(dr, q->g, gb, 0, skip_end) for a patch whose ray starts inside the
 * grid, the same bits with less work: there the clip leaves t0 = 0 (each
 * entry parameter is <= 0), so only the exit bounds t1, and the first
 * voxel is the start voxel, worked out at creation. clip 0: gb lies in the
 * closed grid box [0, dims], where every exit bound is >= 1 (d = gb - ga
 * rounded is at most dims - ga rounded, or -d at most ga), so t1 = 1
 * exactly without its three divisions. */
static inline int march_patch(const radm_direct *dr, const direct_patch *q, const double gb[3], int skip_end, int clip)
{
    if (!q->inside) return march(dr, q->g, gb, 0, skip_end);
    march_state m;
    int64_t end[3];
    double t1 = 1.0;
    for (int k = 0; k < 3; k++) {
        const double ga = q->g[k], d = gb[k] - ga;
        const int64_t v = q->start[k];
        m.dims[k] = dr->dims[k];
        m.v[k] = v;
        end[k] = ifloor(ga + d);
        if (d > 0.0) {
            if (clip) {
                const double tb = ((double)m.dims[k] - ga) / d;
                if (tb < t1) t1 = tb;
            }
            m.step[k] = 1;
            m.tmax[k] = ((double)(v + 1) - ga) / d;
            m.tdelta[k] = 1.0 / d;
        } else if (d < 0.0) {
            if (clip) {
                const double tb = (0.0 - ga) / d;
                if (tb < t1) t1 = tb;
            }
            m.step[k] = -1;
            m.tmax[k] = ((double)v - ga) / d;
            m.tdelta[k] = -1.0 / d;
        } else {
            m.step[k] = 0;
            m.tmax[k] = INFINITY;
            m.tdelta[k] = INFINITY;
        }
    }
    return march_from_start(dr, &m, q, t1, end, skip_end);
}

/* The shadow ray of a sun from a patch whose ray starts inside the grid:
 * the rays of one sun are parallel, so the direction in grid units (D), its
 * reciprocal and the steps are the light's (light_setup), and the ray's
 * parameters are products instead of quotients (D is Lr / voxel_size, where
 * march_patch has the difference of the two ends in grid units: the t values
 * can differ in their last bits, a voxel only where the ray passes through
 * an edge or corner of voxels). The end lies outside the grid (sun_fast). */
static inline int march_sun(const radm_direct *dr, const direct_patch *q, const double D[3], const double inv[3])
{
    march_state m;
    double t1 = 1.0;
    for (int k = 0; k < 3; k++) {
        const double ga = q->g[k];
        const int64_t v = q->start[k];
        m.dims[k] = dr->dims[k];
        m.v[k] = v;
        if (D[k] > 0.0) {
            const double tb = ((double)m.dims[k] - ga) * inv[k];
            if (tb < t1) t1 = tb;
            m.step[k] = 1;
            m.tmax[k] = ((double)(v + 1) - ga) * inv[k];
            m.tdelta[k] = inv[k];
        } else if (D[k] < 0.0) {
            const double tb = (0.0 - ga) * inv[k];
            if (tb < t1) t1 = tb;
            m.step[k] = -1;
            m.tmax[k] = ((double)v - ga) * inv[k];
            m.tdelta[k] = -inv[k];
        } else {
            m.step[k] = 0;
            m.tmax[k] = INFINITY;
            m.tdelta[k] = INFINITY;
        }
    }
    return march_from_start(dr, &m, q, t1, NULL, 0);
}

int radm_direct_visible(const radm_direct *d, const float a[3], const float b[3])
{
    assert(d && a && b);
    const radm_meta *m = &d->asset->meta;
    double ga[3], gb[3];
    for (int k = 0; k < 3; k++) {
        ga[k] = ((double)a[k] - m->grid_origin[k]) / m->voxel_size;
        gb[k] = ((double)b[k] - m->grid_origin[k]) / m->voxel_size;
    }
    return march(d, ga, gb, 1, 1);
}

int radm_runtime_visible(const radm_runtime *rt, const float a[3], const float b[3])
{
    assert(rt);
    return radm_direct_visible(radm_runtime_direct(rt), a, b);
}

static int finite3(const float v[3]) { return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]); }

static radm_result check_light(const radm_light *l, uint32_t i, radm_error *err)
{
    const char *bad = NULL;
    if (l->type <= RADM_LIGHT_INVALID || l->type >= RADM_LIGHT_MAX_ENUM)
        bad = "type";
    else if (!finite3(l->color) || l->color[0] < 0 || l->color[1] < 0 || l->color[2] < 0)
        bad = "color";
    else if (!isfinite(l->intensity) || l->intensity < 0)
        bad = "intensity";
    else if (l->type != RADM_LIGHT_DIRECTIONAL && !finite3(l->position))
        bad = "position";
    else if (l->type != RADM_LIGHT_POINT &&
             (!finite3(l->direction) || l->direction[0] * l->direction[0] + l->direction[1] * l->direction[1] +
                                                l->direction[2] * l->direction[2] <=
                                            0.0f))
        bad = "direction";
    else if (l->type != RADM_LIGHT_DIRECTIONAL && (!isfinite(l->range) || l->range < 0))
        bad = "range";
    else if (l->type == RADM_LIGHT_SPOT && (!isfinite(l->inner_cone) || !isfinite(l->outer_cone) || l->inner_cone < 0 ||
                                            l->outer_cone <= l->inner_cone || l->outer_cone > 1.5707964f))
        bad = "cone angles";
    if (bad)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "light", UINT64_MAX, "light %u: invalid %s", i,
                              bad);
    return RADM_OK;
}

/* What the direct light needs of a light whatever the patch. */
#define RADM_DIRECT_PREP 16
typedef struct light_prep {
    double ci[3];              /* colour x intensity */
    double cos_axis[6];        /* directional: L . n for each axis_normal */
    double Lr[3];              /* directional: L x reach, the shadow ray */
    double pos[3];             /* point, spot: the position */
    double gpos[3];            /* the same in grid units: where the shadow ray ends */
    double dl;                 /* spot: |direction| */
    double cone_co, cone_span; /* spot: radm_khr_cone_span */
    double D[3], inv[3];       /* directional: Lr in grid units and its reciprocal (0 where D is 0) */
    int sun_fast;              /* directional: march_sun serves its rays (see light_setup) */
    int in_box;                /* point, spot: gpos in the closed grid box, so march_patch needs no exit clip */
} light_prep;

static void light_setup(const radm_meta *meta, const radm_light *l, double reach, light_prep *lp)
{
    memset(lp, 0, sizeof *lp);
    for (int k = 0; k < 3; k++) lp->ci[k] = (double)l->color[k] * l->intensity;
    if (l->type == RADM_LIGHT_DIRECTIONAL) {
        double len = sqrt((double)l->direction[0] * l->direction[0] + (double)l->direction[1] * l->direction[1] +
                          (double)l->direction[2] * l->direction[2]);
        double L[3];
        for (int k = 0; k < 3; k++) L[k] = -l->direction[k] / len;
        for (int x = 0; x < RADM_AXIS_COUNT; x++) {
            const float *n = axis_normal[x];
            lp->cos_axis[x] = L[0] * n[0] + L[1] * n[1] + L[2] * n[2];
        }
        for (int k = 0; k < 3; k++) lp->Lr[k] = L[k] * reach;
        /* march_sun: the end of every ray from inside the grid lies outside
         * it along some axis (|D| > dims there: reach makes |D| at least
         * 4 (X + Y + Z + 1) / sqrt(3) along the largest), and a component of
         * D is 0 or large enough that o + Lr differs from o at every patch,
         * as march_patch has it (a sun within 2^-20 of an axis plane keeps
         * march_patch). */
        int outside = 0, fast = 1;
        for (int k = 0; k < 3; k++) {
            lp->D[k] = lp->Lr[k] / meta->voxel_size;
            lp->inv[k] = lp->D[k] != 0.0 ? 1.0 / lp->D[k] : 0.0;
            if (fabs(lp->D[k]) > (double)meta->grid_dims[k]) outside = 1;
            const double extent = fabs((double)meta->grid_origin[k]) + meta->voxel_size * (meta->grid_dims[k] + 1.0);
            if (lp->Lr[k] != 0.0 && !(fabs(lp->Lr[k]) >= 0x1p-20 * extent)) fast = 0;
        }
        lp->sun_fast = outside && fast;
    } else {
        for (int k = 0; k < 3; k++) {
            lp->pos[k] = l->position[k];
            lp->gpos[k] = (lp->pos[k] - meta->grid_origin[k]) / meta->voxel_size;
        }
        lp->in_box = 1;
        for (int k = 0; k < 3; k++)
            if (!(lp->gpos[k] >= 0.0 && lp->gpos[k] <= (double)meta->grid_dims[k])) lp->in_box = 0;
        if (l->type == RADM_LIGHT_SPOT) {
            lp->dl = sqrt((double)l->direction[0] * l->direction[0] + (double)l->direction[1] * l->direction[1] +
                          (double)l->direction[2] * l->direction[2]);
            lp->cone_span = radm_khr_cone_span(l->inner_cone, l->outer_cone, &lp->cone_co);
        }
    }
}

radm_result radm_direct_light(const radm_runtime *rt, const radm_light *lights, uint32_t light_count, uint32_t flags,
                              float *direct, radm_error *err)
{
    if (!rt) return radm_rt_null_(err, "radm_direct_light", "the runtime");
    return radm_direct_compute(radm_runtime_direct(rt), lights, light_count, flags, direct, err);
}

radm_result radm_direct_compute(const radm_direct *dr, const radm_light *lights, uint32_t light_count, uint32_t flags,
                                float *direct, radm_error *err)
{
    if (!dr || !direct || (!lights && light_count))
        return radm_rt_null_(err, "radm_direct_compute",
                             !dr       ? "the direct-light helper"
                             : !direct ? "direct"
                                       : "lights");
    const radm_asset *a = dr->asset;
    const radm_meta *meta = &a->meta;
    const int feed_direct = meta->feed == RADM_FEED_DIRECT;
    const int emissive = feed_direct && !(flags & RADM_DIRECT_NO_EMISSIVE);
    const int shadows = !(flags & RADM_DIRECT_NO_SHADOWS);
    for (uint32_t i = 0; i < light_count; i++) {
        radm_result r = check_light(&lights[i], i, err);
        if (r != RADM_OK) return r;
    }
    /* Only emitters in the matrix have columns (SPEC 11); one outside it sees
     * no surface, so it lights nothing and needs none. */
    if (emissive && a->emitter_count == 0) {
        for (uint32_t p = 0; p < meta->patch_count; p++)
            if ((a->patches[p].flags & RADM_PATCH_EMITTER) && (a->patches[p].flags & RADM_PATCH_IN_MATRIX))
                return radm_error_set(err, RADM_ERROR_UNSUPPORTED, "", "section EMIT", UINT64_MAX,
                                      "feed 'direct' needs the emitter columns to light from emissive "
                                      "patches (patch %u is emissive); pass RADM_DIRECT_NO_EMISSIVE "
                                      "or the engine's own direct light",
                                      p);
    }
    /* A shadow ray to a directional light runs to beyond the grid. */
    const double reach =
        4.0 * meta->voxel_size * ((double)meta->grid_dims[0] + meta->grid_dims[1] + meta->grid_dims[2] + 1);
    /* What does not depend on the patch, worked out once per light (up to
     * RADM_DIRECT_PREP lights; past that, per patch and light: the same
     * bits, more time). */
    light_prep prep[RADM_DIRECT_PREP], spill;
    const int prepped = light_count <= RADM_DIRECT_PREP;
    if (prepped)
        for (uint32_t i = 0; i < light_count; i++) light_setup(meta, &lights[i], reach, &prep[i]);
    for (uint32_t p = 0; p < meta->patch_count; p++) {
        const direct_patch *q = &dr->pre[p];
        const int ax = (int)(q->axis >> 1);
        const double sign = q->axis & 1 ? -1.0 : 1.0;
        double irr[3] = {0, 0, 0};
        for (uint32_t i = 0; i < light_count; i++) {
            const radm_light *l = &lights[i];
            const light_prep *lp = &prep[i];
            if (!prepped) {
                light_setup(meta, l, reach, &spill);
                lp = &spill;
            }
            /* cosine = L . n with n = axis_normal[axis]: the two products
             * by 0 add zeros, the one by +-1 is exact, so cosine is
             * sign * L[ax] (a zero of either sign when that is 0) */
            double cosine, atten = 1.0;
            if (l->type == RADM_LIGHT_DIRECTIONAL) {
                cosine = lp->cos_axis[q->axis];
                if (!(cosine > 0.0)) continue;
                if (shadows) {
                    double gb[3];
                    if (q->inside && lp->sun_fast && !(dr->plain & RADM_DIRECT_PLAIN_RAYS)) {
                        if (!march_sun(dr, q, lp->D, lp->inv)) continue;
                    } else {
                        for (int k = 0; k < 3; k++)
                            gb[k] = ((dr->o[p][k] + lp->Lr[k]) - meta->grid_origin[k]) / meta->voxel_size;
                        if (!march_patch(dr, q, gb, 0, 1)) continue;
                    }
                }
            } else {
                double L[3];
                for (int k = 0; k < 3; k++) L[k] = lp->pos[k] - q->c[k];
                /* L[ax] / dist has L[ax]'s sign: a patch facing away is out
                 * before the square root */
                if (!(sign * L[ax] > 0.0)) continue;
                const double dist = sqrt(L[0] * L[0] + L[1] * L[1] + L[2] * L[2]);
                if (dist <= 0.0) continue;
                cosine = sign * (L[ax] / dist);
                if (!(cosine > 0.0)) continue;
                atten = radm_khr_falloff(dist, l->range);
                if (l->type == RADM_LIGHT_SPOT) {
                    for (int k = 0; k < 3; k++) L[k] /= dist;
                    double cd = -(L[0] * l->direction[0] + L[1] * l->direction[1] + L[2] * l->direction[2]) / lp->dl;
                    atten *= radm_khr_cone_at(cd, lp->cone_co, lp->cone_span);
                }
                if (atten <= 0.0) continue;
                if (shadows && !march_patch(dr, q, lp->gpos, 1, !lp->in_box || (dr->plain & RADM_DIRECT_PLAIN_RAYS)))
                    continue;
            }
            for (int k = 0; k < 3; k++) irr[k] += lp->ci[k] * cosine * atten;
        }
        if (emissive) {
            uint32_t s = dr->inverse[p];
            if (s != UINT32_MAX) {
                for (uint32_t e = 0; e < a->emitter_count; e++) {
                    const double f = a->emitter_ff[(size_t)e * meta->matrix_size + s];
                    const radm_patch *em = &a->patches[a->perm[a->emitter_index[e]]];
                    for (int k = 0; k < 3; k++) irr[k] += f * em->emission[k];
                }
            }
        }
        for (int k = 0; k < 3; k++) {
            double v = q->albedo[k] * irr[k];
            if (!feed_direct) v += q->emission[k];
            /* colour 1e38 x intensity 3e38 gave 362 infinite values with RADM_OK */
            if (!isfinite((float)v))
                return radm_error_set(err, RADM_ERROR_NOT_FINITE, "", "light", UINT64_MAX,
                                      "patch %u channel %c: the lights give %g, past float's range (a light's colour "
                                      "x intensity is too large)",
                                      p, "RGB"[k], v);
            direct[(size_t)p * 3 + k] = (float)v;
        }
    }
    return RADM_OK;
}
