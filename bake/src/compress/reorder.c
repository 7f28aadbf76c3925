/* reorder.c: the symmetric permutation that makes neighbouring rows and
 * columns of T alike before BC1 (spatial: axis then Morton; similarity:
 * greedy nearest-neighbour chain on random projections of the rows, 2-opt). */
#include "radm_compress.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

const char *radm_order_name(radm_order order)
{
    switch (order) {
    case RADM_ORDER_NONE: return "none";
    case RADM_ORDER_SPATIAL:
    case RADM_ORDER_DEFAULT: return "spatial";
    case RADM_ORDER_SIMILARITY: return "similarity";
    default: return "invalid";
    }
}

typedef struct key_item {
    uint64_t key;
    uint32_t index;
} key_item;

static int key_cmp(const void *a, const void *b)
{
    const key_item *x = a, *y = b;
    if (x->key != y->key) return x->key < y->key ? -1 : 1;
    return x->index < y->index ? -1 : (x->index > y->index);
}

/* Spreads the low 20 bits of v to every third bit. */
static uint64_t spread3(uint64_t v)
{
    v &= 0xfffffu;
    v = (v | (v << 32)) & 0x1f00000000ffffull;
    v = (v | (v << 16)) & 0x1f0000ff0000ffull;
    v = (v | (v << 8)) & 0x100f00f00f00f00full;
    v = (v | (v << 4)) & 0x10c30c30c30c30c3ull;
    v = (v | (v << 2)) & 0x1249249249249249ull;
    return v;
}

static radm_result spatial(uint32_t m, const float (*centre)[3], const uint8_t *axis, uint32_t *perm, radm_error *err)
{
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (uint32_t i = 0; i < m; i++)
        for (int k = 0; k < 3; k++) {
            float v = centre[i][k];
            if (!isfinite(v))
                return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "reorder", UINT64_MAX,
                                      "patch %u centre is not finite", i);
            if (v < lo[k]) lo[k] = v;
            if (v > hi[k]) hi[k] = v;
        }
    double ext = 0.0;
    for (int k = 0; k < 3; k++) ext = fmax(ext, (double)hi[k] - (double)lo[k]);
    if (!(ext > 0.0)) ext = 1.0;
    key_item *items = malloc((size_t)m * sizeof *items);
    if (!items)
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "reorder", UINT64_MAX, "no memory for %u patches", m);
    const double scale = 1048575.0 / ext; /* one cube for all axes: keeps distances */
    for (uint32_t i = 0; i < m; i++) {
        uint64_t q[3];
        for (int k = 0; k < 3; k++) {
            double t = ((double)centre[i][k] - (double)lo[k]) * scale;
            if (t < 0) t = 0;
            if (t > 1048575.0) t = 1048575.0;
            q[k] = (uint64_t)t;
        }
        uint64_t morton = spread3(q[0]) | (spread3(q[1]) << 1) | (spread3(q[2]) << 2);
        uint64_t ax = axis ? (uint64_t)(axis[i] % 6u) : 0u;
        items[i].key = (ax << 60) | morton;
        items[i].index = i;
    }
    qsort(items, m, sizeof *items, key_cmp);
    for (uint32_t s = 0; s < m; s++) perm[s] = items[s].index;
    free(items);
    return RADM_OK;
}

/* Deterministic +-1 for (k, j): a hash, so no state and no RNG. */
static float sign_hash(uint32_t k, uint32_t j)
{
    uint32_t h = k * 0x9e3779b1u ^ (j + 0x7f4a7c15u) * 0x85ebca6bu;
    h ^= h >> 13;
    h *= 0xc2b2ae35u;
    h ^= h >> 16;
    return (h & 1u) ? 1.0f : -1.0f;
}

#define RADM_SIM_DIMS 32

static double feat_dist(const float *a, const float *b)
{
    double s = 0.0;
    for (int k = 0; k < RADM_SIM_DIMS; k++) {
        double d = (double)a[k] - b[k];
        s += d * d;
    }
    return sqrt(s);
}

static radm_result similarity(uint32_t m, const float (*centre)[3], const uint8_t *axis, const float *const *T,
                              uint32_t channels, uint32_t *perm, radm_error *err)
{
    /* Features: random projections of log(1 + T/s) of each row (rows and
     * columns move together; rows carry the receiver's albedo, columns the
     * same geometry, so rows are enough). The log keeps the large entries
     * from drowning the structure BC1 sees in log codes. */
    float *feat = calloc((size_t)m * RADM_SIM_DIMS, sizeof *feat);
    float *sj = malloc((size_t)m * RADM_SIM_DIMS * sizeof *sj);
    uint8_t *used = calloc(m, 1);
    if (!feat || !sj || !used) {
        free(feat);
        free(sj);
        free(used);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "reorder", UINT64_MAX,
                              "no memory for the similarity order of %u patches", m);
    }
    for (uint32_t j = 0; j < m; j++)
        for (int k = 0; k < RADM_SIM_DIMS; k++) sj[(size_t)j * RADM_SIM_DIMS + k] = sign_hash((uint32_t)k, j);
    double mean = 0.0;
    for (uint32_t c = 0; c < channels; c++)
        for (size_t e = 0; e < (size_t)m * m; e += 97) mean += fabs((double)T[c][e]);
    mean = mean / ((double)channels * (double)(((size_t)m * m + 96) / 97)) + 1e-30;
    for (uint32_t i = 0; i < m; i++) {
        float *f = feat + (size_t)i * RADM_SIM_DIMS;
        for (uint32_t j = 0; j < m; j++) {
            double v = 0.0;
            for (uint32_t c = 0; c < channels; c++) v += fabs((double)T[c][(size_t)i * m + j]);
            if (v == 0.0) continue;
            float lv = (float)log1p(v / (mean * channels));
            const float *s = sj + (size_t)j * RADM_SIM_DIMS;
            for (int k = 0; k < RADM_SIM_DIMS; k++) f[k] += lv * s[k];
        }
    }
    free(sj);
    /* Seed: the first patch of the spatial order; then always the nearest
     * unused patch (ties to the lower index). */
    radm_result r = spatial(m, centre, axis, perm, err);
    if (r != RADM_OK) {
        free(feat);
        free(used);
        return r;
    }
    uint32_t cur = perm[0];
    used[cur] = 1;
    perm[0] = cur;
    for (uint32_t s = 1; s < m; s++) {
        double bd = INFINITY;
        uint32_t bj = 0;
        const float *a = feat + (size_t)cur * RADM_SIM_DIMS;
        for (uint32_t j = 0; j < m; j++) {
            if (used[j]) continue;
            double d = feat_dist(a, feat + (size_t)j * RADM_SIM_DIMS);
            if (d < bd) {
                bd = d;
                bj = j;
            }
        }
        used[bj] = 1;
        perm[s] = bj;
        cur = bj;
    }
    /* 2-opt within a window: reverse perm[i+1..j] when that shortens the
     * chain; two passes. */
    const uint32_t W = 64;
    for (int pass = 0; pass < 2; pass++) {
        for (uint32_t i = 0; i + 2 < m; i++) {
            for (uint32_t j = i + 2; j + 1 < m && j <= i + W; j++) {
                const float *a = feat + (size_t)perm[i] * RADM_SIM_DIMS;
                const float *b = feat + (size_t)perm[i + 1] * RADM_SIM_DIMS;
                const float *c = feat + (size_t)perm[j] * RADM_SIM_DIMS;
                const float *d = feat + (size_t)perm[j + 1] * RADM_SIM_DIMS;
                double gain = feat_dist(a, b) + feat_dist(c, d) - feat_dist(a, c) - feat_dist(b, d);
                if (gain > 1e-9) {
                    for (uint32_t x = i + 1, y = j; x < y; x++, y--) {
                        uint32_t t = perm[x];
                        perm[x] = perm[y];
                        perm[y] = t;
                    }
                }
            }
        }
    }
    free(feat);
    free(used);
    return RADM_OK;
}

radm_result radm_reorder(radm_order order, uint32_t m, const float (*centre)[3], const uint8_t *axis,
                         const float *const *T, uint32_t channels, uint32_t *perm, radm_error *err)
{
    if (m == 0 || !perm)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "reorder", UINT64_MAX, "no patches or no output");
    switch (order) {
    case RADM_ORDER_NONE:
        for (uint32_t i = 0; i < m; i++) perm[i] = i;
        return RADM_OK;
    case RADM_ORDER_DEFAULT:
    case RADM_ORDER_SPATIAL:
        if (!centre)
            return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "reorder", UINT64_MAX,
                                  "the spatial order needs patch centres");
        return spatial(m, centre, axis, perm, err);
    case RADM_ORDER_SIMILARITY:
        if (!centre || !T || (channels != 1 && channels != 3))
            return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "reorder", UINT64_MAX,
                                  "the similarity order needs centres and T");
        return similarity(m, centre, axis, T, channels, perm, err);
    default:
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "reorder", UINT64_MAX, "unknown order %d",
                              (int)order);
    }
}
