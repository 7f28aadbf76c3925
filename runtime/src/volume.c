/* volume.c: the irradiance volume (radm/runtime.h, "sampling at a point"):
 * per voxel and face direction the indirect irradiance of the patches on
 * that face, and its sampling at any world position and normal. */
#include <assert.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "radm/runtime.h"
#include "runtime_internal.h"
#include "volume_faces.h"

#if defined(__GNUC__) && defined(__x86_64__)
#include <immintrin.h>
#define RADM_VOLUME_FMA 1
#else
#define RADM_VOLUME_FMA 0
#endif

struct radm_volume {
    const radm_asset *asset;
    radm_allocator al;
    uint32_t dims[3];
    size_t voxels; /* X * Y * Z */
    float *value;  /* [axis][voxel][4]: rgb, coverage (0 or 1); NULL for a sparse volume */
    radm_faces_ faces;
    float *light; /* gather volumes: per patch D + albedo x irradiance, rgb and a pad, each frame */
    /* gather volumes of at most 65536 patches: the entries' patches in 16
     * bits, in place of faces.patch (6 bytes an entry streamed a frame, not
     * 8) */
    uint16_t *patch16;
    /* the cells that hold a value (radm_volume_cells): the listed slots,
     * then the receivers' ring; their keys, and each frame's rgb, written
     * in that order (the ring reads its sources here, from cache, in place
     * of the dense array) */
    uint32_t cells;
    uint64_t *keys;
    float *cell_rgb;
    int portable; /* radm_volume_portable_: the C gather even where AVX2 and FMA run */
    size_t heap_bytes;
};

static size_t face_index(const radm_volume *v, uint32_t axis, uint64_t linear)
{
    return (size_t)axis * v->voxels + (size_t)linear;
}

/* ---- the CPU volume --------------------------------------------------------------- */

static void *faces_zalloc(const void *ctx, size_t count, size_t size)
{
    return radm_rt_alloc_zero_((const radm_allocator *)ctx, count, size);
}

static void faces_release(const void *ctx, void *ptr) { radm_rt_release_((const radm_allocator *)ctx, ptr); }

/* The receivers' patches in 16 bits (radm_volume.patch16) where every
 * index fits, and each slot's entries padded to a multiple of four with
 * weight 0 on patch 0 (0 x a finite light adds nothing), so the gathers'
 * groups of four need no tail loop: one branch a slot the processor cannot
 * foresee in place of two (about a fifth of the pass on slots of 15-30
 * entries). f's first, weight and entries become the padded ones. Else
 * the lists stay as they are. An optimisation: out of memory only keeps the
 * 32-bit lists. */
static void pack_entries(radm_volume *v)
{
    radm_faces_ *f = &v->faces;
    if (v->asset->meta.patch_count > 65536u || !f->entries) return;
    uint64_t padded = 0;
    for (uint32_t i = 0; i < f->slots; i++) padded += ((uint64_t)f->first[i + 1] - f->first[i] + 3u) & ~(uint64_t)3u;
    if (padded > UINT32_MAX) return;
    uint16_t *p = radm_rt_alloc_zero_(&v->al, (size_t)padded, sizeof *p);
    float *w = radm_rt_alloc_zero_(&v->al, (size_t)padded, sizeof *w);
    uint32_t *first = radm_rt_alloc_zero_(&v->al, (size_t)f->slots + 1, sizeof *first);
    if (!p || !w || !first) {
        radm_rt_release_(&v->al, p);
        radm_rt_release_(&v->al, w);
        radm_rt_release_(&v->al, first);
        return;
    }
    uint32_t o = 0;
    for (uint32_t i = 0; i < f->slots; i++) {
        first[i] = o;
        for (uint32_t e = f->first[i]; e < f->first[i + 1]; e++, o++) {
            p[o] = (uint16_t)f->patch[e];
            w[o] = f->weight[e];
        }
        while (o & 3u) o++; /* zero-filled: patch 0, weight 0 */
    }
    first[f->slots] = o;
    radm_rt_release_(&v->al, f->patch);
    radm_rt_release_(&v->al, f->weight);
    radm_rt_release_(&v->al, f->first);
    f->patch = NULL;
    f->weight = w;
    f->first = first;
    f->entries = o;
    v->patch16 = p;
}

static radm_result volume_oom(radm_volume *v, radm_error *err, const char *what, unsigned long long count)
{
    radm_volume_destroy(v);
    return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "irradiance volume", UINT64_MAX,
                          "out of memory for %llu %s", count, what);
}

radm_result radm_volume_create(const radm_asset *asset, const radm_allocator *allocator, radm_volume **out,
                               radm_error *err)
{
    return radm_volume_create_with(asset, allocator, 0, out, err);
}

radm_result radm_volume_create_with(const radm_asset *asset, const radm_allocator *allocator, uint32_t flags,
                                    radm_volume **out, radm_error *err)
{
    if (!asset || !out) return radm_rt_null_(err, "radm_volume_create", !asset ? "the asset" : "out");
    *out = NULL;
    if (flags & ~(uint32_t)RADM_VOLUME_SPARSE)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "radm_volume_create_with", UINT64_MAX,
                              "unknown flags 0x%x", flags & ~(uint32_t)RADM_VOLUME_SPARSE);
    radm_allocator al;
    radm_result ar = radm_rt_allocator_take_(allocator, &al, err);
    if (ar != RADM_OK) return ar;
    const radm_meta *m = &asset->meta;
    const uint64_t sub = asset->receiver_count ? asset->receiver_subdiv : 1;
    const uint64_t voxels = (uint64_t)m->grid_dims[0] * m->grid_dims[1] * m->grid_dims[2] * sub * sub * sub;
    if (voxels == 0 || voxels > RADM_VOLUME_MAX_VOXELS)
        return radm_error_set(err, RADM_ERROR_TOO_LARGE, "", "irradiance volume", UINT64_MAX,
                              "a %llu x %llu x %llu grid: the volume holds at most %llu cells",
                              (unsigned long long)(m->grid_dims[0] * sub), (unsigned long long)(m->grid_dims[1] * sub),
                              (unsigned long long)(m->grid_dims[2] * sub), (unsigned long long)RADM_VOLUME_MAX_VOXELS);
    radm_volume *v = radm_rt_alloc_zero_(&al, 1, sizeof *v);
    if (!v) return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "irradiance volume", UINT64_MAX, "out of memory");
    v->asset = asset;
    v->al = al;
    for (int k = 0; k < 3; k++) v->dims[k] = (uint32_t)(m->grid_dims[k] * sub);
    v->voxels = (size_t)voxels;
    if (!(flags & RADM_VOLUME_SPARSE)) {
        v->value = radm_rt_alloc_zero_(&al, v->voxels * RADM_AXIS_COUNT, 4 * sizeof(float));
        if (!v->value) return volume_oom(v, err, "voxels", (unsigned long long)voxels);
    }
    const radm_faces_mem_ mem = {faces_zalloc, faces_release, &v->al};
    radm_result r = radm_faces_build_(asset, &mem, 1, &v->faces, err);
    if (r != RADM_OK) {
        radm_volume_destroy(v);
        return r;
    }
    const radm_faces_ *f = &v->faces;
    if ((uint64_t)f->slots + f->rings > UINT32_MAX)
        return volume_oom(v, err, "cells", (unsigned long long)f->slots + f->rings);
    v->cells = f->slots + f->rings;
    v->keys = radm_rt_alloc_zero_(&al, v->cells ? v->cells : 1, sizeof *v->keys);
    v->cell_rgb = radm_rt_alloc_zero_(&al, v->cells ? v->cells : 1, 3 * sizeof(float));
    if (!v->keys || !v->cell_rgb) return volume_oom(v, err, "cells", (unsigned long long)v->cells);
    if (f->slots) memcpy(v->keys, f->slot, (size_t)f->slots * sizeof *v->keys);
    if (f->rings) memcpy(v->keys + f->slots, f->ring_slot, (size_t)f->rings * sizeof *v->keys);
    if (f->gather) {
        v->light = radm_rt_alloc_zero_(&al, (size_t)m->patch_count ? (size_t)m->patch_count : 1, 4 * sizeof(float));
        if (!v->light) return volume_oom(v, err, "patches", m->patch_count);
        pack_entries(v);
    }
    v->heap_bytes = (v->light ? (size_t)m->patch_count * 4 * sizeof(float) : 0) + sizeof *v +
                    (v->value ? v->voxels * RADM_AXIS_COUNT * 4 * sizeof(float) : 0) +
                    (size_t)v->cells * (sizeof(uint64_t) + 3 * sizeof(float)) +
                    (size_t)f->slots * (sizeof(uint64_t) + sizeof(uint32_t)) +
                    (size_t)f->rings * (sizeof(uint64_t) + 4 * sizeof(uint32_t)) +
                    (size_t)f->entries * ((v->patch16 ? sizeof(uint16_t) : sizeof(uint32_t)) + sizeof(float));
    *out = v;
    return RADM_OK;
}

void radm_volume_destroy(radm_volume *v)
{
    if (!v) return;
    const radm_allocator al = v->al;
    const radm_faces_mem_ mem = {faces_zalloc, faces_release, &al};
    radm_faces_free_(&mem, &v->faces);
    radm_rt_release_(&al, v->value);
    radm_rt_release_(&al, v->light);
    radm_rt_release_(&al, v->patch16);
    radm_rt_release_(&al, v->keys);
    radm_rt_release_(&al, v->cell_rgb);
    radm_rt_release_(&al, v);
}

/* Cell i (key s) gets rgb a[0..2] (a[3] = 1, its coverage): in the cells'
 * array, and in the dense one unless the volume is sparse; written from the
 * sums, never read back from the volume (a load of a line the store has yet
 * to bring in waits for memory). */
static void cell_value(radm_volume *v, uint64_t s, uint32_t i, const float a[4])
{
    if (v->value) memcpy(&v->value[face_index(v, (uint32_t)(s % 6), s / 6) * 4], a, 4 * sizeof(float));
    memcpy(&v->cell_rgb[(size_t)i * 3], a, 3 * sizeof(float));
}

/* Every listed slot from its entries' weights and src (stride floats a
 * patch; every listed slot is written each frame, the others stay zero from
 * create). */
static void gather_lists(radm_volume *v, const float *src, size_t stride)
{
    const radm_faces_ *f = &v->faces;
    for (uint32_t i = 0; i < f->slots; i++) {
        float acc[4] = {0, 0, 0, 1.0f};
        for (uint32_t e = f->first[i]; e < f->first[i + 1]; e++)
            for (int c = 0; c < 3; c++) acc[c] += f->weight[e] * src[(size_t)f->patch[e] * stride + (size_t)c];
        cell_value(v, f->slot[i], i, acc);
    }
}

/* The same over 16-bit patches and the light as rgb + pad per patch: four
 * sums a slot (entries e, e + 1, e + 2, e + 3 of each four: the lists are
 * padded to fours) so that consecutive entries do not wait on each other's
 * addition; with AVX2 and FMA (checked at run time) as fused multiply-adds
 * of the four lanes. */
/* The volume's cells are written at random over tens of MiB, each a line
 * memory brings in before the store lands: asked for this many slots
 * ahead, so that the wait overlaps the gathers in between. */
#define WRITE_AHEAD 8u

static void write_ahead(const radm_volume *v, const uint64_t *slot, uint32_t i, uint32_t count)
{
    if (v->value && i + WRITE_AHEAD < count) {
        const uint64_t s = slot[i + WRITE_AHEAD];
#if defined(__GNUC__)
        __builtin_prefetch(&v->value[face_index(v, (uint32_t)(s % 6), s / 6) * 4], 1, 3);
#else
        (void)s;
#endif
    }
}

static void slot_value(radm_volume *v, uint32_t i, const float a[4][4])
{
    float sum[4];
    for (int c = 0; c < 3; c++) sum[c] = (a[0][c] + a[1][c]) + (a[2][c] + a[3][c]);
    sum[3] = 1.0f;
    cell_value(v, v->faces.slot[i], i, sum);
}

static void gather16_c(radm_volume *v)
{
    const radm_faces_ *f = &v->faces;
    const uint16_t *pt = v->patch16;
    const float *w = f->weight, *L = v->light;
    for (uint32_t i = 0; i < f->slots; i++) {
        write_ahead(v, f->slot, i, f->slots);
        float a[4][4] = {{0}};
        uint32_t e = f->first[i];
        const uint32_t end = f->first[i + 1];
        for (; e < end; e += 4) /* padded to fours (pack_entries) */
            for (int k = 0; k < 4; k++)
                for (int c = 0; c < 4; c++)
                    a[k][c] += w[e + (uint32_t)k] * L[4 * (size_t)pt[e + (uint32_t)k] + (size_t)c];
        slot_value(v, i, a);
    }
}

#if RADM_VOLUME_FMA
__attribute__((target("avx2,fma"))) static void gather16_fma(radm_volume *v)
{
    const radm_faces_ *f = &v->faces;
    const uint16_t *pt = v->patch16;
    const float *w = f->weight, *L = v->light;
    for (uint32_t i = 0; i < f->slots; i++) {
        write_ahead(v, f->slot, i, f->slots);
        __m128 a0 = _mm_setzero_ps(), a1 = _mm_setzero_ps(), a2 = _mm_setzero_ps(), a3 = _mm_setzero_ps();
        uint32_t e = f->first[i];
        const uint32_t end = f->first[i + 1];
        for (; e < end; e += 4) { /* padded to fours (pack_entries) */
            a0 = _mm_fmadd_ps(_mm_broadcast_ss(w + e), _mm_loadu_ps(L + 4 * (size_t)pt[e]), a0);
            a1 = _mm_fmadd_ps(_mm_broadcast_ss(w + e + 1), _mm_loadu_ps(L + 4 * (size_t)pt[e + 1]), a1);
            a2 = _mm_fmadd_ps(_mm_broadcast_ss(w + e + 2), _mm_loadu_ps(L + 4 * (size_t)pt[e + 2]), a2);
            a3 = _mm_fmadd_ps(_mm_broadcast_ss(w + e + 3), _mm_loadu_ps(L + 4 * (size_t)pt[e + 3]), a3);
        }
        float a[4][4];
        _mm_storeu_ps(a[0], a0);
        _mm_storeu_ps(a[1], a1);
        _mm_storeu_ps(a[2], a2);
        _mm_storeu_ps(a[3], a3);
        slot_value(v, i, a);
    }
}
#endif

void radm_volume_portable_(radm_volume *v, int on)
{
    if (v) v->portable = on;
}

static void gather16(radm_volume *v)
{
#if RADM_VOLUME_FMA
    if (!v->portable && __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) {
        gather16_fma(v);
        return;
    }
#endif
    gather16_c(v);
}

radm_result radm_volume_update(radm_volume *v, const float *irradiance, radm_error *err)
{
    return radm_volume_update_with(v, irradiance, NULL, err);
}

radm_result radm_volume_update_with(radm_volume *v, const float *irradiance, const float *direct, radm_error *err)
{
    if (!v || !irradiance) return radm_rt_null_(err, "radm_volume_update", !v ? "the volume" : "irradiance");
    const radm_faces_ *f = &v->faces;
    if (f->gather && !direct)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "radm_volume_update", UINT64_MAX,
                              "this file's volume gathers from fine receivers: give the frame's direct light too "
                              "(radm_volume_update_with)");
    const uint32_t n = v->asset->meta.patch_count;
    radm_result r = radm_rt_check_finite_(irradiance, n, "irradiance", err);
    if (r == RADM_OK && f->gather) r = radm_rt_check_finite_(direct, n, "direct", err);
    if (r != RADM_OK) return r;
    /* a gather volume's receivers take the patches' light without emission,
     * D + T D (T D = albedo x irradiance), worked out once per patch */
    if (f->gather) {
        const radm_patch *pa = v->asset->patches;
        for (uint32_t p = 0; p < n; p++)
            for (int c = 0; c < 3; c++)
                v->light[(size_t)p * 4 + c] =
                    direct[(size_t)p * 3 + c] + pa[p].albedo[c] * irradiance[(size_t)p * 3 + c];
        if (v->patch16)
            gather16(v);
        else
            gather_lists(v, v->light, 4);
    } else {
        gather_lists(v, irradiance, 3);
    }
    /* the receivers' ring: the mean of its listed neighbours, written above */
    for (uint32_t g = 0; g < f->rings; g++) {
        write_ahead(v, f->ring_slot, g, f->rings);
        float acc[4] = {0, 0, 0, 1.0f};
        uint32_t k = 0;
        for (; k < 4 && f->ring_src[4 * g + k] != UINT32_MAX; k++) {
            const float *src_val = &v->cell_rgb[(size_t)f->ring_src[4 * g + k] * 3];
            for (int c = 0; c < 3; c++) acc[c] += src_val[c];
        }
        for (int c = 0; c < 3; c++) acc[c] /= (float)k;
        cell_value(v, f->ring_slot[g], f->slots + g, acc);
    }
    return RADM_OK;
}

/* The index of key in keys[0..n) (increasing), or n. */
static uint32_t key_find(const uint64_t *keys, uint32_t n, uint64_t key)
{
    uint32_t lo = 0, hi = n;
    while (lo < hi) {
        const uint32_t mid = lo + (hi - lo) / 2;
        if (keys[mid] < key)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo < n && keys[lo] == key ? lo : n;
}

/* Cell s's rgb into val; 0 where it holds none (coverage 0). The dense
 * array where there is one; a sparse volume's cells by their keys (two
 * increasing runs: the listed slots, then the ring). */
static int cell_at(const radm_volume *v, uint64_t s, float val[3])
{
    if (v->value) {
        const float *d = &v->value[face_index(v, (uint32_t)(s % 6), s / 6) * 4];
        if (d[3] == 0.0f) return 0;
        memcpy(val, d, 3 * sizeof(float));
        return 1;
    }
    const uint32_t n = v->faces.slots, rings = v->cells - n;
    uint32_t i = key_find(v->keys, n, s);
    if (i == n) {
        const uint32_t g = key_find(v->keys + n, rings, s);
        if (g == rings) return 0;
        i = n + g;
    }
    memcpy(val, &v->cell_rgb[(size_t)i * 3], 3 * sizeof(float));
    return 1;
}

/* One face direction at p: the trilinear weights of the 8 voxel centres
 * around p, each times its coverage, normalised by their sum; centres past
 * the grid take the edge voxel's (as a GL texture clamped to its edge does:
 * the GL volume is this one). 0 (and *w 0) when none of the 8 has a patch
 * on that face. */
static void sample_axis(const radm_volume *v, uint32_t axis, const double u[3], double out[3], double *w)
{
    int64_t i0[3];
    double f[3];
    for (int k = 0; k < 3; k++) {
        const double x = floor(u[k]);
        i0[k] = (int64_t)x;
        f[k] = u[k] - x;
    }
    double num[3] = {0, 0, 0}, den = 0.0;
    for (int c = 0; c < 8; c++) {
        int64_t q[3];
        double wt = 1.0;
        for (int k = 0; k < 3; k++) {
            const int hi = (c >> k) & 1;
            q[k] = i0[k] + hi;
            wt *= hi ? f[k] : 1.0 - f[k];
            /* past the grid: the edge voxel again (GL's CLAMP_TO_EDGE) */
            q[k] = q[k] < 0 ? 0 : q[k] >= (int64_t)v->dims[k] ? (int64_t)v->dims[k] - 1 : q[k];
        }
        if (wt == 0.0) continue;
        const uint64_t lin =
            (uint64_t)q[0] + (uint64_t)v->dims[0] * ((uint64_t)q[1] + (uint64_t)v->dims[1] * (uint64_t)q[2]);
        float val[3];
        if (!cell_at(v, lin * 6 + axis, val)) continue;
        for (int k = 0; k < 3; k++) num[k] += wt * val[k];
        den += wt;
    }
    *w = den;
    for (int k = 0; k < 3; k++) out[k] = den > 0.0 ? num[k] / den : 0.0;
}

void radm_volume_sample(const radm_volume *v, const float position[3], const float normal[3], float out[3])
{
    if (!out) return;
    if (!v || !position || !normal) { /* a NULL handle or point: nothing to sample */
        out[0] = out[1] = out[2] = 0.0f;
        return;
    }
    const radm_meta *m = &v->asset->meta;
    double u[3], nn = 0.0;
    for (int k = 0; k < 3; k++) {
        u[k] = ((double)position[k] - m->grid_origin[k]) / v->faces.cell - 0.5; /* cell-centre coordinates */
        nn += (double)normal[k] * normal[k];
    }
    double acc[3] = {0, 0, 0}, wsum = 0.0;
    for (int k = 0; nn > 0.0 && k < 3; k++) {
        const double nk = normal[k] / sqrt(nn), wk = nk * nk;
        if (wk == 0.0) continue;
        const uint32_t axis = (uint32_t)(2 * k + (nk < 0.0)); /* +x -x +y -y +z -z */
        double s[3], cover;
        sample_axis(v, axis, u, s, &cover);
        /* no such face near p (or only at far corners: under 1/64, where a
         * texture unit's 8-bit filter weights would decide alone; the
         * include does the same): its weight goes to the others */
        if (cover < 1.0 / 64.0) continue;
        for (int c = 0; c < 3; c++) acc[c] += wk * s[c];
        wsum += wk;
    }
    for (int c = 0; c < 3; c++) out[c] = wsum > 0.0 ? (float)(acc[c] / wsum) : 0.0f;
}

void radm_volume_dims(const radm_volume *v, uint32_t dims[3])
{
    if (!dims) return;
    for (int k = 0; k < 3; k++) dims[k] = v ? v->dims[k] : 0;
}

const float *radm_volume_values(const radm_volume *v, uint32_t axis)
{
    if (!v || !v->value || axis >= RADM_AXIS_COUNT) return NULL;
    return v->value + (size_t)axis * v->voxels * 4;
}

uint32_t radm_volume_cells(const radm_volume *v, const uint64_t **keys, const float **rgb)
{
    if (keys) *keys = v ? v->keys : NULL;
    if (rgb) *rgb = v ? v->cell_rgb : NULL;
    return v ? v->cells : 0;
}

size_t radm_volume_memory_bytes(const radm_volume *v) { return v ? v->heap_bytes : 0; }

double radm_volume_cell(const radm_volume *v) { return v ? v->faces.cell : 0.0; }
