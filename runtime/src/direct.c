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

struct radm_direct {
    const radm_asset *asset;
    radm_allocator al;
    uint32_t *inverse;  /* N: patch -> storage index, UINT32_MAX outside the matrix */
    uint64_t *occupied; /* sorted unique voxel linear indices (i + X*(j + Y*k)) */
    uint32_t occupied_count;
    uint64_t *bits; /* the same as a bit per voxel, when the grid has at most RADM_DIRECT_BITSET_MAX voxels */
    size_t heap_bytes;
};

static int cmp_u64(const void *pa, const void *pb)
{
    uint64_t a = *(const uint64_t *)pa, b = *(const uint64_t *)pb;
    return a < b ? -1 : a > b;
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
    if (!d->inverse || !d->occupied) {
        radm_direct_destroy(d);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "direct light", UINT64_MAX,
                              "out of memory for %u patches", n);
    }
    d->heap_bytes = sizeof *d + (size_t)n * (sizeof *d->inverse + sizeof *d->occupied);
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
    radm_rt_release_(&al, d);
}

const uint32_t *radm_direct_inverse_(const radm_direct *d) { return d->inverse; }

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

static const float axis_normal[RADM_AXIS_COUNT][3] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                                      {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};

/* floor(x) as an integer, without libm's call (x finite, |x| < 2^62). */
static inline int64_t ifloor(double x)
{
    const int64_t i = (int64_t)x;
    return i - (x < (double)i);
}

/* Amanatides-Woo march of the segment a -> b through the grid. Returns 0 at
 * the first opaque voxel, 1 when none is crossed. The voxel holding a (when
 * skip_start) and the voxel holding b (when skip_end) do not count. */
static int march(const radm_direct *dr, const double a[3], const double b[3], int skip_start, int skip_end)
{
    const radm_meta *meta = &dr->asset->meta;
    const double h = meta->voxel_size;
    double ga[3], d[3], t0 = 0.0, t1 = 1.0;
    int64_t dims[3], start[3], end[3], v[3], step[3];
    double tmax[3], tdelta[3];
    for (int k = 0; k < 3; k++) {
        dims[k] = meta->grid_dims[k];
        ga[k] = (a[k] - meta->grid_origin[k]) / h;
        d[k] = (b[k] - meta->grid_origin[k]) / h - ga[k];
        start[k] = ifloor(ga[k]);
        end[k] = ifloor(ga[k] + d[k]);
    }
    /* Clip to the grid box [0, dims]. */
    for (int k = 0; k < 3; k++) {
        if (d[k] == 0.0) {
            if (ga[k] < 0.0 || ga[k] >= (double)dims[k]) return 1;
            continue;
        }
        double ta = (0.0 - ga[k]) / d[k], tb = ((double)dims[k] - ga[k]) / d[k];
        if (ta > tb) {
            double s = ta;
            ta = tb;
            tb = s;
        }
        if (ta > t0) t0 = ta;
        if (tb < t1) t1 = tb;
    }
    if (!(t0 < t1)) return 1;
    for (int k = 0; k < 3; k++) {
        double p = ga[k] + d[k] * t0;
        v[k] = ifloor(p);
        if (v[k] < 0) v[k] = 0;
        if (v[k] >= dims[k]) v[k] = dims[k] - 1;
        if (d[k] > 0.0) {
            step[k] = 1;
            tmax[k] = ((double)(v[k] + 1) - ga[k]) / d[k];
            tdelta[k] = 1.0 / d[k];
        } else if (d[k] < 0.0) {
            step[k] = -1;
            tmax[k] = ((double)v[k] - ga[k]) / d[k];
            tdelta[k] = -1.0 / d[k];
        } else {
            step[k] = 0;
            tmax[k] = INFINITY;
            tdelta[k] = INFINITY;
        }
    }
    const uint64_t dx = (uint64_t)dims[0], dy = (uint64_t)dims[1];
    const int64_t limit = dims[0] + dims[1] + dims[2] + 3;
    /* v moves monotonically along each axis: it is the start voxel at the
     * first step or never, and the end voxel only if that lies in the grid */
    const int end_inside =
        end[0] >= 0 && end[0] < dims[0] && end[1] >= 0 && end[1] < dims[1] && end[2] >= 0 && end[2] < dims[2];
    for (int64_t n = 0; n < limit; n++) {
        const int at_start = n == 0 && v[0] == start[0] && v[1] == start[1] && v[2] == start[2];
        const int at_end = end_inside && v[0] == end[0] && v[1] == end[1] && v[2] == end[2];
        if (!(skip_start && at_start) && !(skip_end && at_end)) {
            const uint64_t linear = (uint64_t)v[0] + dx * ((uint64_t)v[1] + dy * (uint64_t)v[2]);
            if (occupied(dr, linear)) return 0;
        }
        if (at_end) break;
        int k = tmax[0] < tmax[1] ? (tmax[0] < tmax[2] ? 0 : 2) : (tmax[1] < tmax[2] ? 1 : 2);
        if (tmax[k] > t1) break;
        v[k] += step[k];
        if (v[k] < 0 || v[k] >= dims[k]) break;
        tmax[k] += tdelta[k];
    }
    return 1;
}

int radm_direct_visible(const radm_direct *d, const float a[3], const float b[3])
{
    assert(d && a && b);
    const double da[3] = {a[0], a[1], a[2]}, db[3] = {b[0], b[1], b[2]};
    return march(d, da, db, 1, 1);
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
    for (uint32_t p = 0; p < meta->patch_count; p++) {
        const radm_patch *pa = &a->patches[p];
        const float *n = axis_normal[pa->axis < RADM_AXIS_COUNT ? pa->axis : 0];
        float cf[3];
        double c[3], o[3], irr[3] = {0, 0, 0};
        radm_patch_center(meta, pa, cf);
        const int ax = pa->axis / 2; /* the coordinate the normal runs along */
        for (int k = 0; k < 3; k++) {
            /* Lights are evaluated at the surface (the patch's point, the
             * centroid of what it stands for; parts of one face differ),
             * lifted off it a little along the normal. */
            c[k] = (double)pa->point[k] + 1e-3 * meta->voxel_size * n[k];
            /* The shadow ray starts at the same place moved onto the face
             * rectangle and just in front of it, i.e. inside the voxel in
             * front of the face: the point itself may lie inside its own
             * (occupied) voxel or up to half a voxel beside it. */
            const double lo = (double)meta->grid_origin[k] + ((double)pa->voxel[k] + 1e-3) * meta->voxel_size;
            const double hi = lo + (1.0 - 2e-3) * meta->voxel_size;
            const double cl = c[k] > lo ? c[k] : lo; /* fmin(fmax(c, lo), hi) for finite c, without libm */
            o[k] = k == ax ? (double)cf[k] + 1e-3 * meta->voxel_size * n[k] : cl < hi ? cl : hi;
        }
        for (uint32_t i = 0; i < light_count; i++) {
            const radm_light *l = &lights[i];
            double L[3], dist = 0.0, atten = 1.0;
            if (l->type == RADM_LIGHT_DIRECTIONAL) {
                double len =
                    sqrt((double)l->direction[0] * l->direction[0] + (double)l->direction[1] * l->direction[1] +
                         (double)l->direction[2] * l->direction[2]);
                for (int k = 0; k < 3; k++) L[k] = -l->direction[k] / len;
            } else {
                for (int k = 0; k < 3; k++) L[k] = l->position[k] - c[k];
                dist = sqrt(L[0] * L[0] + L[1] * L[1] + L[2] * L[2]);
                if (dist <= 0.0) continue;
                for (int k = 0; k < 3; k++) L[k] /= dist;
                atten = radm_khr_falloff(dist, l->range);
                if (l->type == RADM_LIGHT_SPOT) {
                    double dl =
                        sqrt((double)l->direction[0] * l->direction[0] + (double)l->direction[1] * l->direction[1] +
                             (double)l->direction[2] * l->direction[2]);
                    double cd = -(L[0] * l->direction[0] + L[1] * l->direction[1] + L[2] * l->direction[2]) / dl;
                    atten *= radm_khr_cone(cd, l->inner_cone, l->outer_cone);
                }
            }
            double cosine = L[0] * n[0] + L[1] * n[1] + L[2] * n[2];
            if (cosine <= 0.0 || atten <= 0.0) continue;
            if (shadows) {
                double b[3];
                int skip_end = l->type != RADM_LIGHT_DIRECTIONAL;
                for (int k = 0; k < 3; k++)
                    b[k] = l->type == RADM_LIGHT_DIRECTIONAL ? o[k] + L[k] * reach : l->position[k];
                if (!march(dr, o, b, 0, skip_end)) continue;
            }
            for (int k = 0; k < 3; k++) irr[k] += (double)l->color[k] * l->intensity * cosine * atten;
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
            double v = pa->albedo[k] * irr[k];
            if (!feed_direct) v += pa->emission[k];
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
