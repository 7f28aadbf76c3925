/* test_volume_gather.c: the receivers' per-frame gather of radm_volume
 * (volume.c: E = sum w (D + albedo x irradiance) per receiver slot) on
 * random receivers of 0 to 70 entries, against float64 written out here,
 * for the plain C loop and, where the processor runs it, the AVX2 and FMA
 * one (radm_volume_portable_ switches, so the test program compiles the
 * runtime's sources in); and the two against each other. Grids of up to
 * 65536 patches take 16-bit patch indices, larger ones the 32-bit lists:
 * both are run. A sparse volume (RADM_VOLUME_SPARSE) holds the same cells,
 * bit for bit, and samples to the same bits as the dense one. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "radm/container.h"
#include "radm/runtime.h"
#include "runtime_internal.h" /* radm_volume_portable_ */

static uint64_t rng_next(uint64_t *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    return *s;
}
static double u01(uint64_t *s) { return (double)(rng_next(s) >> 11) * (1.0 / 9007199254740992.0); }

typedef struct rig {
    radm_asset asset;
    radm_patch *patches;
    uint64_t *slot;
    uint32_t *first, *patch;
    float *weight;
    uint8_t *stream;
    float *irr, *direct;
} rig;

static void rig_free(rig *g)
{
    free(g->patches);
    free(g->slot);
    free(g->first);
    free(g->patch);
    free(g->weight);
    free(g->stream);
    free(g->irr);
    free(g->direct);
}

/* count receivers on a grid of 8 x 6 x 5 voxels (subdivision 2), every
 * third fine slot from a random start, over n patches; weights of codes of
 * 1 / scale summing to at most 1 */
static int rig_make(rig *g, uint32_t n, uint32_t count, uint64_t seed)
{
    memset(g, 0, sizeof *g);
    uint64_t s = seed;
    const uint32_t scale = 4096, max_entries = 70;
    g->patches = calloc(n, sizeof *g->patches);
    g->slot = calloc(count, sizeof *g->slot);
    g->first = calloc(count + 1, sizeof *g->first);
    g->patch = calloc((size_t)count * max_entries, sizeof *g->patch);
    g->weight = calloc((size_t)count * max_entries, sizeof *g->weight);
    g->irr = calloc((size_t)n * 3, sizeof(float));
    g->direct = calloc((size_t)n * 3, sizeof(float));
    if (!g->patches || !g->slot || !g->first || !g->patch || !g->weight || !g->irr || !g->direct) return 0;
    for (uint32_t p = 0; p < n; p++) {
        g->patches[p].flags = RADM_PATCH_IN_MATRIX;
        for (int c = 0; c < 3; c++) {
            g->patches[p].albedo[c] = (float)(0.1 + 0.85 * u01(&s));
            g->irr[(size_t)p * 3 + c] = (float)(10.0 * u01(&s));
            g->direct[(size_t)p * 3 + c] = (float)(u01(&s) < 0.5 ? 0.0 : 20.0 * u01(&s));
        }
    }
    uint32_t e = 0;
    uint64_t at = rng_next(&s) % 3;
    for (uint32_t r = 0; r < count; r++, at += 3) {
        g->slot[r] = at;
        g->first[r] = e;
        const uint32_t k = (uint32_t)(rng_next(&s) % (max_entries + 1));
        uint32_t p = (uint32_t)(rng_next(&s) % (n / 2 + 1)), left = scale;
        for (uint32_t q = 0; q < k && p < n && left > 0; q++) {
            const uint32_t code = 1 + (uint32_t)(rng_next(&s) % (2 * scale / max_entries));
            if (code > left) break;
            left -= code;
            g->patch[e] = p;
            g->weight[e++] = (float)((double)code / scale);
            p += 1 + (uint32_t)(rng_next(&s) % (2 * n / max_entries + 1));
        }
    }
    g->first[count] = e;
    const uint64_t bytes = radm_encode_receivers(count, g->slot, g->first, g->patch, g->weight, scale, NULL);
    if (!bytes) return 0;
    g->stream = malloc(bytes);
    if (!g->stream) return 0;
    radm_encode_receivers(count, g->slot, g->first, g->patch, g->weight, scale, g->stream);
    radm_asset *a = &g->asset;
    a->meta.patch_count = n;
    a->meta.grid_dims[0] = 8;
    a->meta.grid_dims[1] = 6;
    a->meta.grid_dims[2] = 5;
    a->meta.voxel_size = 0.5;
    a->patches = g->patches;
    a->receiver_count = count;
    a->receiver_subdiv = 2;
    a->receiver_rays = 128;
    a->receiver_entries = e;
    a->receiver_scale = scale;
    a->receiver_stream = g->stream;
    a->receiver_stream_size = bytes;
    return 1;
}

/* the volume's value at a listed slot, from the per-axis arrays */
static const float *slot_value(const radm_volume *v, uint64_t slot)
{
    const float *axis = radm_volume_values(v, (uint32_t)(slot % 6));
    return axis ? axis + (size_t)(slot / 6) * 4 : NULL;
}

/* The sparse volume sp against the dense one: the same cells (the
 * receivers first, in order, then the ring) with the same bits, the dense
 * array's coverage 1 exactly there, and the same samples, bit for bit. */
static void check_sparse(const radm_volume *dense, const radm_volume *sp, const uint64_t *slot, uint32_t count,
                         uint64_t seed)
{
    CHECK(radm_volume_values(sp, 0) == NULL && radm_volume_values(dense, 0) != NULL);
    const uint64_t *kd = NULL, *ks = NULL;
    const float *rd = NULL, *rs = NULL;
    const uint32_t nd = radm_volume_cells(dense, &kd, &rd), ns = radm_volume_cells(sp, &ks, &rs);
    CHECK_EQ_INT(nd, ns);
    CHECK(nd > count); /* the ring adds cells */
    if (nd != ns || !kd || !ks) return;
    CHECK(memcmp(kd, ks, nd * sizeof *kd) == 0);
    CHECK(memcmp(rd, rs, (size_t)nd * 3 * sizeof *rd) == 0);
    CHECK(memcmp(kd, slot, count * sizeof *kd) == 0);
    uint32_t mismatch = 0, covered = 0;
    for (uint32_t i = 0; i < nd; i++) {
        const float *d = slot_value(dense, kd[i]);
        mismatch += !d || d[3] != 1.0f || memcmp(d, &rd[(size_t)i * 3], 3 * sizeof *d) != 0;
    }
    uint32_t dims[3];
    radm_volume_dims(dense, dims);
    for (uint64_t s = 0; s < (uint64_t)dims[0] * dims[1] * dims[2] * 6; s++) covered += slot_value(dense, s)[3] != 0.0f;
    CHECK_EQ_INT(mismatch, 0);
    CHECK_EQ_INT(covered, nd);
    const double cell = radm_volume_cell(dense);
    uint64_t r = seed ^ 0x1234567ull;
    uint32_t differ = 0, nonzero = 0;
    for (int t = 0; t < 4000; t++) {
        float pos[3], nrm[3], a[3], b[3];
        for (int k = 0; k < 3; k++) {
            pos[k] = (float)((u01(&r) * 1.1 - 0.05) * dims[k] * cell);
            nrm[k] = (float)(u01(&r) * 2.0 - 1.0);
        }
        radm_volume_sample(dense, pos, nrm, a);
        radm_volume_sample(sp, pos, nrm, b);
        differ += memcmp(a, b, sizeof a) != 0;
        nonzero += a[0] != 0.0f;
    }
    CHECK_EQ_INT(differ, 0);
    CHECK(nonzero > 500); /* not a comparison of zeros */
    printf("  sparse: %u cells (%u receivers, %u of the ring), 4000 samples the same bits (%u lit)\n", nd, count,
           nd - count, nonzero);
}

static void run(uint32_t n, uint64_t seed)
{
    rig g;
    const uint32_t count = 600; /* 8 x 6 x 5 x 8 cells x 6 directions / 3 = 2880 slots at most */
    CHECK(rig_make(&g, n, count, seed));
    if (!g.stream) {
        rig_free(&g);
        return;
    }
    radm_volume *v[3] = {NULL, NULL, NULL};
    radm_error err;
    memset(&err, 0, sizeof err);
    for (int k = 0; k < 3; k++) {
        CHECK_EQ_INT(radm_volume_create_with(&g.asset, NULL, k == 2 ? RADM_VOLUME_SPARSE : 0, &v[k], &err), RADM_OK);
        if (!v[k]) {
            for (int j = 0; j < k; j++) radm_volume_destroy(v[j]);
            rig_free(&g);
            return;
        }
        radm_volume_portable_(v[k], k == 1);
        CHECK_EQ_INT(radm_volume_update_with(v[k], g.irr, g.direct, &err), RADM_OK);
    }
    double worst = 0.0, apart = 0.0;
    uint32_t long_ones = 0;
    for (uint32_t r = 0; r < count; r++) {
        long_ones += g.first[r + 1] - g.first[r] >= 9;
        for (int c = 0; c < 3; c++) {
            double want = 0.0, scale = 0.0;
            for (uint32_t e = g.first[r]; e < g.first[r + 1]; e++) {
                const uint32_t p = g.patch[e];
                const double light =
                    (double)g.direct[p * 3 + c] + (double)g.patches[p].albedo[c] * (double)g.irr[p * 3 + c];
                want += (double)g.weight[e] * light;
                scale += (double)g.weight[e] * fabs(light);
            }
            const float *a = slot_value(v[0], g.slot[r]), *b = slot_value(v[1], g.slot[r]);
            CHECK(a && b);
            if (!a || !b) continue;
            const double tol = 1e-6 * (1.0 + scale);
            worst = fmax(worst, fabs((double)a[c] - want) / (1.0 + scale));
            worst = fmax(worst, fabs((double)b[c] - want) / (1.0 + scale));
            apart = fmax(apart, fabs((double)a[c] - (double)b[c]) / (1.0 + scale));
            CHECK_NEAR(a[c], want, tol);
            CHECK_NEAR(b[c], want, tol);
            CHECK(a[3] == 1.0f && b[3] == 1.0f);
        }
    }
    CHECK(long_ones > count / 2); /* the gathers run several groups of four, and pad the last */
    printf("  %u patches: %u receivers (%u with 9 or more entries), worst %.2e of float64, the two loops %.2e apart\n",
           n, count, long_ones, worst, apart);
    check_sparse(v[0], v[2], g.slot, count, seed);
    radm_volume *bad = NULL;
    CHECK_EQ_INT(radm_volume_create_with(&g.asset, NULL, 2u, &bad, &err), RADM_ERROR_INVALID_ARGUMENT);
    CHECK(bad == NULL && strstr(err.message, "unknown flags") != NULL);
    for (int k = 0; k < 3; k++) radm_volume_destroy(v[k]);
    rig_free(&g);
}

static void test_gather_against_float64(void)
{
    run(3000, 0x9e3779b97f4a7c15ull);
    run(65536, 0x2545f4914f6cdd1dull);
    run(70000, 0x5851f42d4c957f2dull); /* past 16-bit patches: the 32-bit lists */
}

RADM_TESTS(test_gather_against_float64)
