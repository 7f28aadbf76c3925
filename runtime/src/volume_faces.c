/* volume_faces.c: the irradiance volume's face lists (volume_faces.h). */
#include "volume_faces.h"

#include <stdlib.h>

void radm_faces_free_(const radm_faces_mem_ *mem, radm_faces_ *l)
{
    mem->release(mem->ctx, l->slot);
    mem->release(mem->ctx, l->first);
    mem->release(mem->ctx, l->patch);
    mem->release(mem->ctx, l->weight);
    mem->release(mem->ctx, l->ring_slot);
    mem->release(mem->ctx, l->ring_src);
    memset(l, 0, sizeof *l);
}

/* The in-plane neighbours of slot s that have patches: their slots in out
 * (at most 4, in a fixed order); returns how many. */
uint32_t radm_faces_ring_(size_t s, const uint32_t dims[3], const uint32_t *own, size_t out[4])
{
    static const int step[4][2] = {{-1, 0}, {1, 0}, {0, -1}, {0, 1}};
    const uint32_t axis = (uint32_t)(s % 6), d = axis / 2, u = (d + 1) % 3, w = (d + 2) % 3;
    const size_t lin = s / 6;
    const int64_t v[3] = {(int64_t)(lin % dims[0]), (int64_t)(lin / dims[0] % dims[1]),
                          (int64_t)(lin / dims[0] / dims[1])};
    uint32_t k = 0, sides = 0;
    for (int q = 0; q < 4; q++) {
        int64_t c[3] = {v[0], v[1], v[2]};
        c[u] += step[q][0];
        c[w] += step[q][1];
        if (c[u] < 0 || c[w] < 0 || c[u] >= (int64_t)dims[u] || c[w] >= (int64_t)dims[w]) continue;
        const size_t t = ((size_t)c[0] + (size_t)dims[0] * ((size_t)c[1] + (size_t)dims[1] * (size_t)c[2])) * 6 + axis;
        if (own[t]) {
            out[k++] = t;
            sides |= 1u << q;
        }
    }
    /* faces on both sides along one direction: the slot is most likely a
     * wall one voxel thick between two surfaces (two rooms' floors), whose
     * light must not mix; left empty */
    if ((sides & 3u) == 3u || (sides & 12u) == 12u) return 0;
    return k;
}

/* The receivers' lists, decoded from the file's stream (the faces own theirs). */
static radm_result receivers_build(const radm_asset *a, const radm_faces_mem_ *mem, radm_faces_ *out, radm_error *err)
{
    const uint32_t n = a->receiver_count, e = a->receiver_entries, s = a->receiver_subdiv;
    out->slot = mem->zalloc(mem->ctx, n, sizeof *out->slot);
    out->first = mem->zalloc(mem->ctx, (size_t)n + 1, sizeof *out->first);
    out->patch = mem->zalloc(mem->ctx, e ? e : 1, sizeof *out->patch);
    out->weight = mem->zalloc(mem->ctx, e ? e : 1, sizeof *out->weight);
    if (!out->slot || !out->first || !out->patch || !out->weight) {
        radm_faces_free_(mem, out);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "irradiance volume", UINT64_MAX,
                              "out of memory for %u receivers", n);
    }
    radm_decode_receivers(a, out->slot, out->first, out->patch, out->weight);
    for (int k = 0; k < 3; k++) out->dims[k] = a->meta.grid_dims[k] * s;
    out->cell = a->meta.voxel_size / (double)s;
    out->gather = 1;
    out->slots = n;
    out->entries = e;
    /* the ring: per fine slot its receiver + 1, then the empty slots with
     * neighbours, counted and then filled */
    const size_t all = (size_t)out->dims[0] * out->dims[1] * out->dims[2] * RADM_AXIS_COUNT;
    uint32_t *own = mem->zalloc(mem->ctx, all ? all : 1, sizeof *own);
    if (!own) {
        radm_faces_free_(mem, out);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "irradiance volume", UINT64_MAX,
                              "out of memory for the receivers' ring");
    }
    for (uint32_t r = 0; r < n; r++) own[out->slot[r]] = r + 1;
    uint64_t rings = 0;
    for (int pass = 0; pass < 2; pass++) {
        if (pass == 1) {
            out->ring_slot = mem->zalloc(mem->ctx, rings ? rings : 1, sizeof *out->ring_slot);
            out->ring_src = mem->zalloc(mem->ctx, rings ? 4 * rings : 1, sizeof *out->ring_src);
            if (!out->ring_slot || !out->ring_src) break;
        }
        uint64_t k = 0;
        for (size_t t = 0; t < all; t++) {
            size_t src[4];
            uint32_t srcs;
            if (own[t] || (srcs = radm_faces_ring_(t, out->dims, own, src)) == 0) continue;
            if (pass == 1) {
                out->ring_slot[k] = t;
                for (uint32_t i = 0; i < 4; i++) out->ring_src[4 * k + i] = i < srcs ? own[src[i]] - 1 : UINT32_MAX;
            }
            k++;
        }
        rings = k;
    }
    mem->release(mem->ctx, own);
    if (!out->ring_slot || !out->ring_src || rings > UINT32_MAX) {
        radm_faces_free_(mem, out);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "irradiance volume", UINT64_MAX,
                              "out of memory for the receivers' ring");
    }
    out->rings = (uint32_t)rings;
    return RADM_OK;
}

radm_result radm_faces_with_ring_(const radm_faces_ *in, const radm_faces_mem_ *mem, radm_faces_ *out, radm_error *err)
{
    *out = *in; /* the grid and the kind; the lists are its own */
    out->slot = NULL;
    out->first = NULL;
    out->patch = NULL;
    out->weight = NULL;
    out->ring_slot = NULL;
    out->ring_src = NULL;
    out->rings = 0;
    uint64_t slots = (uint64_t)in->slots + in->rings, entries = in->entries;
    for (uint32_t g = 0; g < in->rings; g++)
        for (uint32_t i = 0; i < 4 && in->ring_src[4 * g + i] != UINT32_MAX; i++) {
            const uint32_t r = in->ring_src[4 * g + i];
            entries += in->first[r + 1] - in->first[r];
        }
    if (entries > UINT32_MAX)
        return radm_error_set(err, RADM_ERROR_TOO_LARGE, "", "irradiance volume", UINT64_MAX,
                              "%llu entries with the ring", (unsigned long long)entries);
    out->slot = mem->zalloc(mem->ctx, slots ? slots : 1, sizeof *out->slot);
    out->first = mem->zalloc(mem->ctx, slots + 1, sizeof *out->first);
    out->patch = mem->zalloc(mem->ctx, entries ? entries : 1, sizeof *out->patch);
    out->weight = mem->zalloc(mem->ctx, entries ? entries : 1, sizeof *out->weight);
    if (!out->slot || !out->first || !out->patch || !out->weight) {
        radm_faces_free_(mem, out);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "irradiance volume", UINT64_MAX,
                              "out of memory for the volume's lists");
    }
    uint32_t a = 0, g = 0, k = 0, e = 0;
    while (a < in->slots || g < in->rings) {
        out->first[k] = e;
        if (g >= in->rings || (a < in->slots && in->slot[a] < in->ring_slot[g])) {
            out->slot[k++] = in->slot[a];
            for (uint32_t x = in->first[a]; x < in->first[a + 1]; x++, e++) {
                out->patch[e] = in->patch[x];
                out->weight[e] = in->weight[x];
            }
            a++;
        } else {
            uint32_t srcs = 0;
            while (srcs < 4 && in->ring_src[4 * g + srcs] != UINT32_MAX) srcs++;
            out->slot[k++] = in->ring_slot[g];
            for (uint32_t i = 0; i < srcs; i++) {
                const uint32_t r = in->ring_src[4 * g + i];
                for (uint32_t x = in->first[r]; x < in->first[r + 1]; x++, e++) {
                    out->patch[e] = in->patch[x];
                    out->weight[e] = in->weight[x] / (float)srcs;
                }
            }
            g++;
        }
    }
    out->first[k] = e;
    out->slots = k;
    out->entries = e;
    return RADM_OK;
}

radm_result radm_faces_build_(const radm_asset *asset, const radm_faces_mem_ *mem, int receivers, radm_faces_ *out,
                              radm_error *err)
{
    memset(out, 0, sizeof *out);
    if (receivers && asset->receiver_count) return receivers_build(asset, mem, out, err);
    const radm_meta *m = &asset->meta;
    const uint32_t n = m->patch_count, dims[3] = {m->grid_dims[0], m->grid_dims[1], m->grid_dims[2]};
    const size_t slots_all = (size_t)dims[0] * dims[1] * dims[2] * RADM_AXIS_COUNT;
    /* per slot: its face's first patch + 1 (0: none; patches are sorted by
     * voxel, axis and part, so a face's parts are adjacent), their count and
     * their area */
    uint32_t *own = mem->zalloc(mem->ctx, slots_all, sizeof *own);
    uint32_t *own_count = mem->zalloc(mem->ctx, slots_all, sizeof *own_count);
    float *area = mem->zalloc(mem->ctx, slots_all, sizeof *area);
    radm_result r = own && own_count && area ? RADM_OK : RADM_ERROR_OUT_OF_MEMORY;
    for (uint32_t p = 0; r == RADM_OK && p < n; p++) {
        const radm_patch *pa = &asset->patches[p];
        if (!(pa->flags & RADM_PATCH_IN_MATRIX)) continue;
        const size_t s =
            ((size_t)pa->voxel[0] + (size_t)dims[0] * (pa->voxel[1] + (size_t)dims[1] * pa->voxel[2])) * 6 + pa->axis;
        if (!own[s]) own[s] = p + 1;
        own_count[s]++;
        area[s] += pa->area;
    }
    /* pass 0 counts the slots and entries, pass 1 fills them */
    uint64_t count = 0, entries = 0;
    for (int pass = 0; r == RADM_OK && pass < 2; pass++) {
        if (pass == 1) {
            out->slot = mem->zalloc(mem->ctx, count ? count : 1, sizeof *out->slot);
            out->first = mem->zalloc(mem->ctx, count + 1, sizeof *out->first);
            out->patch = mem->zalloc(mem->ctx, entries ? entries : 1, sizeof *out->patch);
            out->weight = mem->zalloc(mem->ctx, entries ? entries : 1, sizeof *out->weight);
            if (!out->slot || !out->first || !out->patch || !out->weight) {
                r = RADM_ERROR_OUT_OF_MEMORY;
                break;
            }
        }
        uint64_t k = 0, e = 0;
        for (size_t s = 0; s < slots_all; s++) {
            size_t src[4] = {s, 0, 0, 0};
            uint32_t srcs = 1;
            if (!own[s] && (srcs = radm_faces_ring_(s, dims, own, src)) == 0) continue;
            if (pass == 1) {
                out->slot[k] = s;
                out->first[k] = (uint32_t)e;
            }
            for (uint32_t i = 0; i < srcs; i++)
                for (uint32_t j = 0; j < own_count[src[i]]; j++, e++)
                    if (pass == 1) {
                        const uint32_t p = own[src[i]] - 1 + j;
                        out->patch[e] = p;
                        out->weight[e] = asset->patches[p].area / area[src[i]] / (float)srcs;
                    }
            k++;
        }
        count = k;
        entries = e;
        if (pass == 1) out->first[k] = (uint32_t)e;
        if (count > UINT32_MAX || entries > UINT32_MAX) r = RADM_ERROR_TOO_LARGE;
    }
    mem->release(mem->ctx, own);
    mem->release(mem->ctx, own_count);
    mem->release(mem->ctx, area);
    if (r != RADM_OK) {
        radm_faces_free_(mem, out);
        return radm_error_set(err, r, "", "irradiance volume", UINT64_MAX, "%s for the faces of a %u x %u x %u grid",
                              r == RADM_ERROR_TOO_LARGE ? "too many entries" : "out of memory", dims[0], dims[1],
                              dims[2]);
    }
    out->slots = (uint32_t)count;
    out->entries = (uint32_t)entries;
    memcpy(out->dims, dims, sizeof dims);
    out->cell = m->voxel_size;
    return RADM_OK;
}
