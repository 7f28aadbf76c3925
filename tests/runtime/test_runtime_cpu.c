/* test_runtime_cpu.c: the CPU runtime against the container library's own
 * entry decode (radm_decode_entry, which follows the spec's rule), exactly
 * per entry and to float rounding for whole frames; the direct-light helper
 * against closed-form values with and without shadows. */
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "counting_alloc.h"
#include "volume_faces.h" /* the volume's face lists (internal, header-only) */
#include "radm/container.h"
#include "radm/runtime.h"
#include "radm_synth.h"
#include "synth_load.h"


/* Every entry of T, one column at a time: with x = e_c the transfer returns
 * column c, and 1 * T + 0 + ... is exact, so the runtime's palette tables
 * must give exactly radm_decode_entry's value under every decoder rule. */
/* The runtime every test here makes: the kernel ctest picks for this run
 * (the program runs twice, once with RADM_TEST_PORTABLE=1; the library
 * itself reads no environment). */
static radm_result create_rt(const radm_asset *a, uint32_t threads, radm_runtime **rt, radm_error *err)
{
    radm_runtime_options o;
    memset(&o, 0, sizeof o);
    o.threads = threads;
    const char *e = getenv("RADM_TEST_PORTABLE");
    o.kernel = e && e[0] == '1' ? RADM_RUNTIME_KERNEL_PORTABLE : RADM_RUNTIME_KERNEL_AUTO;
    return radm_runtime_create(a, &o, rt, err);
}

static void check_entries_exact(uint32_t decoder, uint32_t channels, uint32_t tile_size)
{
    radm_synth_options o = {.n = 45,
                            .m = 37,
                            .channels = channels,
                            .tile_size = tile_size,
                            .decoder = decoder,
                            .feed = RADM_FEED_DIRECT,
                            .absent = tile_size < 37 ? 0.2 : 0.0,
                            .sparse = 1,
                            .seed = decoder * 10 + channels};
    loaded l;
    if (!load_synth(&o, &l)) return;
    radm_runtime *rt = NULL;
    radm_error err;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(create_rt(&l.asset, 2, &rt, &err), RADM_OK);
    if (!rt) {
        free(l.bytes);
        return;
    }
    float *direct = calloc((size_t)o.n * 3, sizeof(float));
    float *out = calloc((size_t)o.n * 3, sizeof(float));
    int mismatches = 0, nonzero = 0;
    for (uint32_t c = 0; c < o.m; c++) {
        const uint32_t pc = l.asset.perm[c];
        for (int k = 0; k < 3; k++) direct[pc * 3 + k] = 1.0f;
        CHECK_EQ_INT(radm_runtime_transfer(rt, direct, out, &err), RADM_OK);
        for (int k = 0; k < 3; k++) direct[pc * 3 + k] = 0.0f;
        for (uint32_t r = 0; r < o.m; r++) {
            const uint32_t pr = l.asset.perm[r];
            for (uint32_t k = 0; k < 3; k++) {
                float want = radm_decode_entry(&l.asset, r, c, channels == 3 ? k : 0);
                if (want != 0.0f) nonzero++;
                if (out[pr * 3 + k] != want && mismatches++ < 5)
                    CHECK_FAIL_("decoder %u ch %u: T[%u][%u][%u] = %.9g, runtime %.9g", decoder, channels, r, c, k,
                                (double)want, (double)out[pr * 3 + k]);
            }
        }
        for (uint32_t p = 0; p < o.n; p++)
            if (l.asset.patches[p].flags & RADM_PATCH_IN_MATRIX)
                continue;
            else
                for (int k = 0; k < 3; k++) CHECK(out[p * 3 + k] == 0.0f);
    }
    CHECK_EQ_INT(mismatches, 0);
    CHECK_MSG(nonzero > (int)(o.m * o.m), "decoder %u ch %u ts %u: only %d nonzero entries", decoder, channels,
              tile_size, nonzero); /* the matrix is not trivially empty */
    free(direct);
    free(out);
    radm_runtime_destroy(rt);
    free(l.bytes);
}

static void test_entries_exact_every_rule(void)
{
    for (uint32_t rule = 1; rule <= 4; rule++) {
        check_entries_exact(rule, 3, 8);
        check_entries_exact(rule, 1, 12);
    }
    check_entries_exact(4, 3, 64); /* one tile larger than the matrix */
}

/* A whole frame against a float64 evaluation of the same entries. */
static void check_frame(uint32_t channels, uint32_t feed, uint32_t threads)
{
    radm_synth_options o = {.n = 300,
                            .m = 261,
                            .channels = channels,
                            .tile_size = 32,
                            .decoder = 4,
                            .feed = feed,
                            .absent = 0.3,
                            .sparse = 1,
                            .emitters = 3,
                            .seed = 77 + channels + feed};
    loaded l;
    if (!load_synth(&o, &l)) return;
    radm_runtime *rt = NULL;
    radm_error err;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(create_rt(&l.asset, threads, &rt, &err), RADM_OK);
    if (!rt) {
        free(l.bytes);
        return;
    }
    CHECK(radm_runtime_threads(rt) == threads);
    uint64_t rng = 5;
    float *direct = malloc((size_t)o.n * 3 * sizeof(float));
    float *out = malloc((size_t)o.n * 3 * sizeof(float));
    double *want = calloc((size_t)o.n * 3, sizeof(double));
    for (size_t i = 0; i < (size_t)o.n * 3; i++) direct[i] = (float)(10.0 * radm_synth_uniform(&rng));
    for (uint32_t p = 0; p < o.n; p++)
        for (int k = 0; k < 3; k++) {
            want[p * 3 + k] = direct[p * 3 + k];
            if (feed == RADM_FEED_DIRECT) want[p * 3 + k] += l.asset.patches[p].emission[k];
        }
    for (uint32_t r = 0; r < o.m; r++)
        for (uint32_t c = 0; c < o.m; c++)
            for (uint32_t k = 0; k < 3; k++)
                want[l.asset.perm[r] * 3 + k] +=
                    (double)radm_decode_entry(&l.asset, r, c, channels == 3 ? k : 0) * direct[l.asset.perm[c] * 3 + k];
    CHECK_EQ_INT(radm_runtime_solve(rt, direct, out, &err), RADM_OK);
    double worst = 0.0;
    for (size_t i = 0; i < (size_t)o.n * 3; i++) {
        double e = fabs(out[i] - want[i]) / fmax(fabs(want[i]), 1e-30);
        if (e > worst) worst = e;
    }
    /* float32 sums of a few hundred non-negative terms. */
    CHECK_LE(worst, 2e-6);
    /* The same frame again: the pool reruns with the same result. */
    float *again = malloc((size_t)o.n * 3 * sizeof(float));
    CHECK_EQ_INT(radm_runtime_solve(rt, direct, again, &err), RADM_OK);
    CHECK(memcmp(out, again, (size_t)o.n * 3 * sizeof(float)) == 0);
    CHECK(radm_runtime_memory_bytes(rt) > 0);
    free(again);
    free(direct);
    free(out);
    free(want);
    radm_runtime_destroy(rt);
    free(l.bytes);
}

/* The frame check on an asset, against float64 sums of radm_decode_entry. */
static void check_asset_frame(const radm_asset *a, const char *name)
{
    const uint32_t n = a->meta.patch_count, m = a->meta.matrix_size, ch = a->meta.channel_count;
    radm_runtime *rt = NULL;
    radm_error err;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(create_rt(a, 0, &rt, &err), RADM_OK);
    if (!rt) return;
    float *direct = malloc((size_t)n * 12), *out = malloc((size_t)n * 12);
    double *want = calloc((size_t)n * 3, sizeof(double));
    uint64_t rng = 17;
    for (size_t i = 0; i < (size_t)n * 3; i++) direct[i] = (float)radm_synth_uniform(&rng);
    for (uint32_t p = 0; p < n; p++)
        for (int k = 0; k < 3; k++)
            want[p * 3 + k] = direct[p * 3 + k] + (a->meta.feed == RADM_FEED_DIRECT ? a->patches[p].emission[k] : 0.0f);
    /* An irradiance-form file stores G: T = diag(albedo) G. */
    const int irr = a->meta.transfer == RADM_TRANSFER_IRRADIANCE;
    for (uint32_t r = 0; r < m; r++)
        for (uint32_t k = 0; k < 3; k++) {
            double acc = 0;
            for (uint32_t c = 0; c < m; c++)
                acc += (double)radm_decode_entry(a, r, c, ch == 3 ? k : 0) * direct[a->perm[c] * 3 + k];
            want[a->perm[r] * 3 + k] += irr ? (double)a->patches[a->perm[r]].albedo[k] * acc : acc;
        }
    CHECK_EQ_INT(radm_runtime_solve(rt, direct, out, &err), RADM_OK);
    double worst = 0.0;
    for (size_t i = 0; i < (size_t)n * 3; i++) worst = fmax(worst, fabs(out[i] - want[i]) / fmax(fabs(want[i]), 1e-30));
    /* float32 sums over M terms: M * 2^-24 bounds the relative error. */
    CHECK_MSG(worst <= fmax(2e-6, 1.2e-7 * m), "%s: CPU runtime vs float64 %.3g", name, worst);
    free(direct);
    free(out);
    free(want);
    radm_runtime_destroy(rt);
}

/* Baked files too: RADM_RUNTIME_TEST_FILES="a.radm:b.radm". */
static void test_frame_on_files(void)
{
    const char *list = getenv("RADM_RUNTIME_TEST_FILES");
    if (!REQUIRE(list && *list, "RADM_RUNTIME_TEST_FILES (baked .radm files)",
                 "run through ctest, which sets it to the baked Cornell fixture"))
        return;
    char buf[4096];
    snprintf(buf, sizeof buf, "%s", list);
    for (char *path = strtok(buf, ":"); path; path = strtok(NULL, ":")) {
        radm_file_bytes bytes;
        radm_asset asset;
        radm_error err;
        memset(&bytes, 0, sizeof bytes);
        memset(&err, 0, sizeof err);
        radm_result r = radm_file_map(path, &bytes, &err);
        if (r == RADM_OK) r = radm_parse(bytes.data, bytes.size, &asset, &err);
        CHECK_MSG(r == RADM_OK, "%s: %s", path, err.message);
        if (r == RADM_OK) check_asset_frame(&asset, path);
        radm_file_release(&bytes);
    }
}

static void test_frame_vs_float64(void)
{
    check_frame(3, RADM_FEED_DIRECT, 1);
    check_frame(3, RADM_FEED_EMISSION, 2);
    check_frame(1, RADM_FEED_DIRECT, 3);
}

/* The thread count changes nothing, bit for bit. */
static void test_threads_deterministic(void)
{
    radm_synth_options o = {.n = 500,
                            .m = 500,
                            .channels = 3,
                            .tile_size = 64,
                            .decoder = 1,
                            .feed = RADM_FEED_DIRECT,
                            .absent = 0.1,
                            .sparse = 1,
                            .seed = 9};
    loaded l;
    if (!load_synth(&o, &l)) return;
    radm_runtime *a = NULL, *b = NULL;
    radm_error err;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(create_rt(&l.asset, 1, &a, &err), RADM_OK);
    CHECK_EQ_INT(create_rt(&l.asset, 4, &b, &err), RADM_OK);
    if (a && b) {
        uint64_t rng = 1;
        float *direct = malloc((size_t)o.n * 12), *ra = malloc((size_t)o.n * 12), *rb = malloc((size_t)o.n * 12);
        for (size_t i = 0; i < (size_t)o.n * 3; i++) direct[i] = (float)radm_synth_uniform(&rng);
        CHECK_EQ_INT(radm_runtime_solve(a, direct, ra, &err), RADM_OK);
        CHECK_EQ_INT(radm_runtime_solve(b, direct, rb, &err), RADM_OK);
        CHECK(memcmp(ra, rb, (size_t)o.n * 12) == 0);
        free(direct);
        free(ra);
        free(rb);
    }
    radm_runtime_destroy(a);
    radm_runtime_destroy(b);
    free(l.bytes);
}

/* The AVX2 kernel (where the processor has it) and the portable one give the
 * same frame to float rounding, and each alone passes the tests above
 * (ctest runs this program twice, once with RADM_TEST_PORTABLE=1). */
static void test_simd_matches_portable(void)
{
    radm_synth_options o = {.n = 400,
                            .m = 397,
                            .channels = 3,
                            .tile_size = 64,
                            .decoder = 2,
                            .feed = RADM_FEED_DIRECT,
                            .absent = 0.1,
                            .sparse = 1,
                            .seed = 19};
    for (uint32_t ch = 1; ch <= 3; ch += 2) {
        o.channels = ch;
        loaded l;
        if (!load_synth(&o, &l)) return;
        radm_runtime *a = NULL, *b = NULL;
        radm_error err;
        memset(&err, 0, sizeof err);
        radm_runtime_options po = {.threads = 2, .kernel = RADM_RUNTIME_KERNEL_PORTABLE};
        radm_runtime_options ao = {.threads = 2, .kernel = RADM_RUNTIME_KERNEL_AUTO};
        CHECK_EQ_INT(radm_runtime_create(&l.asset, &po, &a, &err), RADM_OK);
        CHECK_EQ_INT(radm_runtime_create(&l.asset, &ao, &b, &err), RADM_OK);
        if (a) CHECK_EQ_INT(radm_runtime_kernel_used(a), RADM_RUNTIME_KERNEL_PORTABLE);
        if (a && b) {
            uint64_t rng = 8;
            float *direct = malloc((size_t)o.n * 12), *ra = malloc((size_t)o.n * 12), *rb = malloc((size_t)o.n * 12);
            for (size_t i = 0; i < (size_t)o.n * 3; i++) direct[i] = (float)radm_synth_uniform(&rng);
            CHECK_EQ_INT(radm_runtime_solve(a, direct, ra, &err), RADM_OK);
            CHECK_EQ_INT(radm_runtime_solve(b, direct, rb, &err), RADM_OK);
            double worst = 0;
            for (size_t i = 0; i < (size_t)o.n * 3; i++)
                worst = fmax(worst, fabs(ra[i] - rb[i]) / fmax(fabs(ra[i]), 1e-30));
            CHECK_LE(worst, 1e-6);
            free(direct);
            free(ra);
            free(rb);
        }
        radm_runtime_destroy(a);
        radm_runtime_destroy(b);
        free(l.bytes);
    }
}

/* The AVX-512 kernel gives the AVX2 kernel's bits (the same FMAs per entry
 * in the same order), for 1 and 3 channels, tiles with odd block rows in
 * a thread's range (groups of 1 to 4 block rows), tiles of several groups,
 * absent tiles, mostly zero blocks, any thread count; a kernel the processor
 * lacks is refused. */
static void test_avx512_matches_avx2(void)
{
    if (!__builtin_cpu_supports("avx512f") || !__builtin_cpu_supports("avx2")) {
        radm_runtime *rt = NULL;
        radm_error err;
        radm_synth_options o = {
            .n = 40, .m = 40, .channels = 3, .tile_size = 8, .decoder = 4, .feed = RADM_FEED_DIRECT, .seed = 3};
        loaded l;
        if (!load_synth(&o, &l)) return;
        radm_runtime_options ko = {.threads = 1, .kernel = RADM_RUNTIME_KERNEL_AVX512};
        CHECK_EQ_INT(radm_runtime_create(&l.asset, &ko, &rt, &err), RADM_ERROR_UNSUPPORTED);
        CHECK(rt == NULL);
        free(l.bytes);
        printf("no AVX-512 here: only its refusal is tested\n");
        return;
    }
    /* 256: several 16-block groups per tile row; zero: columns whose four
     * block rows are all zero, which the AVX-512 kernel skips */
    static const uint32_t ns[5] = {400, 1000, 77, 1100, 600}, ts[5] = {64, 32, 8, 256, 64};
    static const double zero[5] = {0, 0, 0, 0, 0.9};
    for (int k = 0; k < 5; k++)
        for (uint32_t ch = 1; ch <= 3; ch += 2) {
            radm_synth_options o = {.n = ns[k],
                                    .m = ns[k] - 3,
                                    .channels = ch,
                                    .tile_size = ts[k],
                                    .decoder = 1 + k % 4,
                                    .zero = zero[k],
                                    .feed = RADM_FEED_DIRECT,
                                    .absent = 0.2,
                                    .sparse = 1,
                                    .seed = 90 + (uint64_t)k};
            loaded l;
            if (!load_synth(&o, &l)) return;
            radm_runtime *a = NULL, *b = NULL, *c = NULL;
            radm_error err;
            memset(&err, 0, sizeof err);
            radm_runtime_options o2 = {.threads = 1, .kernel = RADM_RUNTIME_KERNEL_AVX2};
            radm_runtime_options o5 = {.threads = 3, .kernel = RADM_RUNTIME_KERNEL_AVX512};
            radm_runtime_options oa = {.threads = 2, .kernel = RADM_RUNTIME_KERNEL_AUTO};
            CHECK_EQ_INT(radm_runtime_create(&l.asset, &o2, &a, &err), RADM_OK);
            CHECK_EQ_INT(radm_runtime_create(&l.asset, &o5, &b, &err), RADM_OK);
            CHECK_EQ_INT(radm_runtime_create(&l.asset, &oa, &c, &err), RADM_OK);
            if (a && b && c) {
                CHECK_EQ_INT(radm_runtime_kernel_used(a), RADM_RUNTIME_KERNEL_AVX2);
                CHECK_EQ_INT(radm_runtime_kernel_used(b), RADM_RUNTIME_KERNEL_AVX512);
                CHECK_EQ_INT(radm_runtime_kernel_used(c), RADM_RUNTIME_KERNEL_AVX512);
                uint64_t rng = 12 + (uint64_t)k;
                const size_t n3 = (size_t)o.n * 3;
                float *direct = malloc(n3 * 4), *ra = malloc(n3 * 4), *rb = malloc(n3 * 4), *rc = malloc(n3 * 4);
                for (size_t i = 0; i < n3; i++) direct[i] = (float)radm_synth_uniform(&rng);
                CHECK_EQ_INT(radm_runtime_solve(a, direct, ra, &err), RADM_OK);
                CHECK_EQ_INT(radm_runtime_solve(b, direct, rb, &err), RADM_OK);
                CHECK_EQ_INT(radm_runtime_solve(c, direct, rc, &err), RADM_OK);
                CHECK(memcmp(ra, rb, n3 * 4) == 0);
                CHECK(memcmp(ra, rc, n3 * 4) == 0);
                free(direct);
                free(ra);
                free(rb);
                free(rc);
            }
            radm_runtime_destroy(a);
            radm_runtime_destroy(b);
            radm_runtime_destroy(c);
            free(l.bytes);
        }
}

/* Every patch outside the matrix (M = 0) or a single patch: B = (E +) D. */
static void test_degenerate_sizes(void)
{
    const uint32_t ns[2] = {10, 1}, ms[2] = {0, 1};
    for (int k = 0; k < 2; k++) {
        radm_synth_options o = {.n = ns[k],
                                .m = ms[k],
                                .channels = 3,
                                .tile_size = 4,
                                .decoder = 4,
                                .feed = RADM_FEED_DIRECT,
                                .seed = 40 + (uint64_t)k};
        loaded l;
        if (!load_synth(&o, &l)) return;
        radm_runtime *rt = NULL;
        radm_error err;
        memset(&err, 0, sizeof err);
        CHECK_EQ_INT(create_rt(&l.asset, 0, &rt, &err), RADM_OK);
        if (rt) {
            float direct[30], out[30];
            for (int i = 0; i < 30; i++) direct[i] = (float)i;
            CHECK_EQ_INT(radm_runtime_solve(rt, direct, out, &err), RADM_OK);
            for (uint32_t p = 0; p < o.n; p++)
                for (int c = 0; c < 3; c++) {
                    double want = direct[p * 3 + c] + l.asset.patches[p].emission[c];
                    if (o.m == 1) want += (double)radm_decode_entry(&l.asset, 0, 0, (uint32_t)c) * direct[p * 3 + c];
                    CHECK_NEAR(out[p * 3 + c], want, 1e-5 * (1 + fabs(want)));
                }
        }
        radm_runtime_destroy(rt);
        free(l.bytes);
    }
}

/* ---- direct light --------------------------------------------------------------- */

/* A 10 x 10 floor (voxels y = 0, faces +Y) under a 2 x 2 slab at y = 3
 * (faces -Y), voxel 0.1 m; no transfer (every tile absent). */
typedef struct room {
    radm_patch patches[104];
    uint32_t perm[104];
    uint8_t *bytes;
    size_t size;
    radm_asset asset;
} room;

/* point_dx moves the point of floor patch (1, 1) along x (0: face centre). */
static int build_room_ex(room *rm, uint32_t feed, int with_emitter, float point_dx)
{
    radm_write_desc d;
    memset(&d, 0, sizeof d);
    memset(rm, 0, sizeof *rm);
    uint32_t n = 0;
    for (uint32_t k = 0; k < 10; k++)
        for (uint32_t i = 0; i < 10; i++) {
            radm_patch *p = &rm->patches[n++];
            p->voxel[0] = i;
            p->voxel[2] = k;
            p->axis = RADM_AXIS_POS_Y;
            p->albedo[0] = 0.5f;
            p->albedo[1] = 0.25f;
            p->albedo[2] = 1.0f;
        }
    /* Sorted by (voxel index, axis): the slab (y = 3) comes after the floor
     * in k-major order only if its k rows are later; build it in order. */
    radm_patch slab[4];
    memset(slab, 0, sizeof slab);
    for (uint32_t q = 0; q < 4; q++) {
        slab[q].voxel[0] = 4 + q % 2;
        slab[q].voxel[1] = 3;
        slab[q].voxel[2] = 4 + q / 2;
        slab[q].axis = RADM_AXIS_NEG_Y;
        slab[q].albedo[0] = slab[q].albedo[1] = slab[q].albedo[2] = 0.5f;
        if (with_emitter) {
            slab[q].emission[0] = slab[q].emission[1] = slab[q].emission[2] = 2.0f;
            slab[q].flags |= RADM_PATCH_EMITTER;
        }
    }
    /* Linear index = i + 10*(j + 10*k): floor (j = 0) then the slab, per k. */
    radm_patch sorted[104];
    uint32_t at = 0;
    for (uint32_t k = 0; k < 10; k++) {
        for (uint32_t i = 0; i < 10; i++) sorted[at++] = rm->patches[k * 10 + i];
        for (uint32_t q = 0; q < 4; q++)
            if (slab[q].voxel[2] == k) sorted[at++] = slab[q];
    }
    memcpy(rm->patches, sorted, sizeof sorted);
    for (uint32_t p = 0; p < 104; p++) {
        rm->patches[p].flags |= RADM_PATCH_IN_MATRIX;
        rm->perm[p] = p;
    }
    d.meta.patch_count = 104;
    d.meta.matrix_size = 104;
    d.meta.channel_count = 1;
    d.meta.bounces = 3;
    d.meta.feed = feed;
    d.meta.split = RADM_SPLIT_CLAMP;
    d.meta.dense_codec = RADM_CODEC_BC1;
    d.meta.bc1_decoder = 4;
    d.meta.tile_size = 64;
    d.meta.voxel_size = 0.1f;
    d.meta.grid_dims[0] = d.meta.grid_dims[1] = d.meta.grid_dims[2] = 10;
    d.meta.bounds_max[0] = d.meta.bounds_max[1] = d.meta.bounds_max[2] = 1.0f;
    d.meta.channel[0].vmax = 0.1f;
    d.meta.channel[0].log_range = 25.0f;
    /* Whole faces: the point is the face centre, the area the face's. */
    for (uint32_t p = 0; p < 104; p++) {
        radm_patch_center(&d.meta, &rm->patches[p], rm->patches[p].point);
        rm->patches[p].area = d.meta.voxel_size * d.meta.voxel_size;
        if (rm->patches[p].voxel[0] == 1 && rm->patches[p].voxel[1] == 0 && rm->patches[p].voxel[2] == 1)
            rm->patches[p].point[0] += point_dx;
    }
    const uint8_t *tiles[4] = {NULL, NULL, NULL, NULL};
    d.tile_blocks = tiles;
    d.patches = rm->patches;
    d.perm = rm->perm;
    uint32_t emit_index[4];
    static float ff[4 * 104];
    if (with_emitter) {
        uint32_t e = 0;
        for (uint32_t s = 0; s < 104; s++)
            if (rm->patches[s].flags & RADM_PATCH_EMITTER) emit_index[e++] = s;
        for (uint32_t q = 0; q < 4 * 104; q++) ff[q] = 0.001f * (float)(q % 7);
        for (uint32_t q = 0; q < 4; q++) ff[q * 104 + emit_index[q]] = 0.0f;
        d.emitter_count = 4;
        d.emitter_index = emit_index;
        d.emitter_ff = ff;
    }
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_result r = radm_write_memory(&d, &rm->bytes, &rm->size, &err);
    CHECK_MSG(r == RADM_OK, "write: %s", err.message);
    if (r != RADM_OK) return 0;
    r = radm_parse(rm->bytes, rm->size, &rm->asset, &err);
    CHECK_MSG(r == RADM_OK, "parse: %s", err.message);
    return r == RADM_OK;
}

static int build_room(room *rm, uint32_t feed, int with_emitter) { return build_room_ex(rm, feed, with_emitter, 0.0f); }

static int64_t floor_patch(const room *rm, uint32_t i, uint32_t k)
{
    return radm_find_patch(&rm->asset, i, 0, k, RADM_AXIS_POS_Y);
}

static void test_direct_light_shadows(void)
{
    room rm;
    if (!build_room(&rm, RADM_FEED_DIRECT, 0)) return;
    radm_runtime *rt = NULL;
    radm_error err;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(create_rt(&rm.asset, 1, &rt, &err), RADM_OK);
    if (!rt) return;
    float direct[104 * 3];
    /* Sun straight down, 1000 lux, white. */
    radm_light sun = {
        .type = RADM_LIGHT_DIRECTIONAL, .direction = {0, -1, 0}, .color = {1, 1, 1}, .intensity = 1000.0f};
    CHECK_EQ_INT(radm_direct_light(rt, &sun, 1, 0, direct, &err), RADM_OK);
    int64_t lit = floor_patch(&rm, 1, 1), shaded = floor_patch(&rm, 4, 5);
    CHECK(lit >= 0 && shaded >= 0);
    if (lit >= 0 && shaded >= 0) {
        CHECK_NEAR(direct[lit * 3 + 0], 500.0, 1e-3);
        CHECK_NEAR(direct[lit * 3 + 1], 250.0, 1e-3);
        CHECK_NEAR(direct[lit * 3 + 2], 1000.0, 1e-3);
        CHECK_EQ_INT(direct[shaded * 3 + 0] == 0.0f, 1);
        /* Without shadows the shaded patch is lit like any other. */
        CHECK_EQ_INT(radm_direct_light(rt, &sun, 1, RADM_DIRECT_NO_SHADOWS, direct, &err), RADM_OK);
        CHECK_NEAR(direct[shaded * 3 + 0], 500.0, 1e-3);
    }
    /* The slab faces down: the sun never reaches its faces. */
    int64_t slab = radm_find_patch(&rm.asset, 4, 3, 4, RADM_AXIS_NEG_Y);
    CHECK(slab >= 0);
    if (slab >= 0) {
        CHECK_EQ_INT(radm_direct_light(rt, &sun, 1, 0, direct, &err), RADM_OK);
        CHECK(direct[slab * 3] == 0.0f);
    }
    /* A point light of 10 cd at (0.15, 0.5, 0.15): patch (1, 1) has its
     * point at (0.15, 0.1, 0.15); lights are evaluated 1e-3 voxel above it,
     * straight below the bulb at 0.4 - 1e-4 m. */
    const double hy = 0.4 - 1e-4;
    radm_light bulb = {
        .type = RADM_LIGHT_POINT, .position = {0.15f, 0.5f, 0.15f}, .color = {1, 1, 1}, .intensity = 10.0f};
    CHECK_EQ_INT(radm_direct_light(rt, &bulb, 1, 0, direct, &err), RADM_OK);
    if (lit >= 0) CHECK_REL(direct[lit * 3], 0.5 * 10.0 / (hy * hy), 1e-5);
    /* Patch (3, 1): point (0.35, 0.1, 0.15): d = (0.2, hy, 0), cos = hy/|d|. */
    int64_t side = floor_patch(&rm, 3, 1);
    if (side >= 0) {
        double d2 = 0.2 * 0.2 + hy * hy;
        CHECK_REL(direct[side * 3], 0.5 * 10.0 * (hy / sqrt(d2)) / d2, 1e-5);
    }
    /* With a range of 0.5 m the KHR window (1 - (d/r)^4)^2 applies. */
    bulb.range = 0.5f;
    CHECK_EQ_INT(radm_direct_light(rt, &bulb, 1, 0, direct, &err), RADM_OK);
    if (lit >= 0) {
        double q = hy / 0.5, w = 1 - q * q * q * q;
        CHECK_REL(direct[lit * 3], 0.5 * 10.0 / (hy * hy) * w * w, 1e-5);
    }
    /* A bulb above the slab: the floor right below the slab is in its shadow. */
    radm_light above = {
        .type = RADM_LIGHT_POINT, .position = {0.5f, 0.75f, 0.5f}, .color = {1, 1, 1}, .intensity = 10.0f};
    CHECK_EQ_INT(radm_direct_light(rt, &above, 1, 0, direct, &err), RADM_OK);
    if (shaded >= 0 && lit >= 0) {
        CHECK(direct[shaded * 3] == 0.0f);
        CHECK(direct[lit * 3] > 0.0f);
    }
    /* A spot pointing down with a 10 degree cone lights (1, 1) only. */
    radm_light spot = {.type = RADM_LIGHT_SPOT,
                       .position = {0.15f, 0.5f, 0.15f},
                       .direction = {0, -1, 0},
                       .color = {1, 1, 1},
                       .intensity = 10.0f,
                       .inner_cone = 0.1f,
                       .outer_cone = 0.17f};
    CHECK_EQ_INT(radm_direct_light(rt, &spot, 1, 0, direct, &err), RADM_OK);
    if (lit >= 0 && side >= 0) {
        CHECK_REL(direct[lit * 3], 0.5 * 10.0 / (hy * hy), 1e-5);
        CHECK(direct[side * 3] == 0.0f);
    }
    /* Light past float's range (colour 1e38 x intensity 3e38): refused, not
     * 362 infinite values with RADM_OK. */
    radm_light huge = sun;
    huge.color[0] = 1e38f;
    huge.intensity = 3e38f;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_direct_light(rt, &huge, 1, 0, direct, &err), RADM_ERROR_NOT_FINITE);
    CHECK_MSG(strstr(err.message, "past float's range") != NULL, "said: %s", err.message);
    CHECK_EQ_INT(radm_direct_light(NULL, &sun, 1, 0, direct, &err), RADM_ERROR_INVALID_ARGUMENT);
    CHECK_EQ_INT(radm_direct_light(rt, NULL, 1, 0, direct, &err), RADM_ERROR_INVALID_ARGUMENT);
    /* Bad lights are refused with the light's number. */
    radm_light bad = spot;
    bad.outer_cone = 0.05f;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_direct_light(rt, &bad, 1, 0, direct, &err), RADM_ERROR_INVALID_ARGUMENT);
    CHECK(strstr(err.message, "cone") != NULL);
    bad = sun;
    bad.intensity = NAN;
    CHECK_EQ_INT(radm_direct_light(rt, &bad, 1, 0, direct, &err), RADM_ERROR_INVALID_ARGUMENT);
    /* The march itself: across the slab is blocked, beside it is not. */
    const float a0[3] = {0.45f, 0.15f, 0.45f}, b0[3] = {0.45f, 0.65f, 0.45f};
    const float a1[3] = {0.15f, 0.15f, 0.15f}, b1[3] = {0.15f, 0.65f, 0.15f};
    CHECK_EQ_INT(radm_runtime_visible(rt, a0, b0), 0);
    CHECK_EQ_INT(radm_runtime_visible(rt, a1, b1), 1);
    radm_runtime_destroy(rt);
    free(rm.bytes);
}

/* Emissive patches light the others through the emitter columns (feed
 * direct), or are the D themselves (feed emission). */
static void test_direct_light_emitters(void)
{
    room rm;
    if (!build_room(&rm, RADM_FEED_DIRECT, 1)) return;
    radm_runtime *rt = NULL;
    radm_error err;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(create_rt(&rm.asset, 1, &rt, &err), RADM_OK);
    if (!rt) return;
    float direct[104 * 3], out[104 * 3];
    CHECK_EQ_INT(radm_direct_light(rt, NULL, 0, 0, direct, &err), RADM_OK);
    const radm_asset *a = &rm.asset;
    for (uint32_t p = 0; p < 104; p++) {
        double irr = 0.0;
        for (uint32_t e = 0; e < a->emitter_count; e++)
            irr += (double)a->emitter_ff[e * 104 + p] * a->patches[a->perm[a->emitter_index[e]]].emission[0];
        CHECK_NEAR(direct[p * 3 + 1], a->patches[p].albedo[1] * irr, 1e-6);
    }
    /* With no transfer, B = E + D. */
    CHECK_EQ_INT(radm_runtime_solve(rt, direct, out, &err), RADM_OK);
    for (uint32_t p = 0; p < 104; p++) CHECK_NEAR(out[p * 3], a->patches[p].emission[0] + direct[p * 3], 1e-6);
    radm_runtime_destroy(rt);
    free(rm.bytes);

    /* Feed emission: D = E (+ albedo * lights). */
    if (!build_room(&rm, RADM_FEED_EMISSION, 1)) return;
    CHECK_EQ_INT(create_rt(&rm.asset, 1, &rt, &err), RADM_OK);
    if (!rt) return;
    CHECK_EQ_INT(radm_direct_light(rt, NULL, 0, 0, direct, &err), RADM_OK);
    for (uint32_t p = 0; p < 104; p++) CHECK(direct[p * 3] == rm.asset.patches[p].emission[0]);
    radm_runtime_destroy(rt);
    free(rm.bytes);
}

/* Lights are evaluated at the patch's point, not at its face centre: a patch
 * whose point is 0.04 m off the centre, under a bulb above that point, gets
 * the straight-down value, also when the point lies beside its face (up to
 * half a voxel is allowed), where the shadow ray still starts in front of
 * the patch's own face. */
static void test_direct_light_at_point(void)
{
    const float dxs[2] = {0.04f, -0.09f};
    for (int t = 0; t < 2; t++) {
        room rm;
        if (!build_room_ex(&rm, RADM_FEED_DIRECT, 0, dxs[t])) return;
        radm_runtime *rt = NULL;
        radm_error err;
        memset(&err, 0, sizeof err);
        CHECK_EQ_INT(create_rt(&rm.asset, 1, &rt, &err), RADM_OK);
        if (!rt) {
            free(rm.bytes);
            return;
        }
        float direct[104 * 3];
        radm_light bulb = {.type = RADM_LIGHT_POINT,
                           .position = {0.15f + dxs[t], 0.5f, 0.15f},
                           .color = {1, 1, 1},
                           .intensity = 10.0f};
        CHECK_EQ_INT(radm_direct_light(rt, &bulb, 1, 0, direct, &err), RADM_OK);
        int64_t p = floor_patch(&rm, 1, 1);
        CHECK(p >= 0);
        const double hy = 0.4 - 1e-4;
        if (p >= 0) CHECK_REL(direct[p * 3], 0.5 * 10.0 / (hy * hy), 1e-5);
        /* The lookup by point finds it while the point is inside its voxel
         * (only that voxel is searched). */
        if (p >= 0 && t == 0) {
            const float up[3] = {0, 1, 0}, q[3] = {rm.asset.patches[p].point[0], 0.05f, 0.15f};
            CHECK_EQ_INT(radm_lookup_patch(&rm.asset, q, up), p);
        }
        radm_runtime_destroy(rt);
        free(rm.bytes);
    }
}

/* An engine's jobs: begin, rows in any split over any threads, end give
 * exactly the pool's frame (bit for bit), for every output kind. */
typedef struct rows_job {
    radm_runtime *rt;
    uint32_t first, count;
} rows_job;

static void *rows_thread(void *arg)
{
    rows_job *j = arg;
    radm_runtime_solve_rows(j->rt, j->first, j->count);
    return NULL;
}

static void test_solve_rows_any_split(void)
{
    radm_synth_options o = {.n = 300,
                            .m = 277,
                            .channels = 3,
                            .tile_size = 32,
                            .decoder = 3,
                            .feed = RADM_FEED_DIRECT,
                            .absent = 0.2,
                            .sparse = 1,
                            .seed = 77};
    loaded l;
    if (!load_synth(&o, &l)) return;
    radm_runtime *pool = NULL, *jobs = NULL;
    radm_error err;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(create_rt(&l.asset, 3, &pool, &err), RADM_OK);
    CHECK_EQ_INT(create_rt(&l.asset, 1, &jobs, &err), RADM_OK);
    if (pool && jobs) {
        CHECK_EQ_INT(radm_runtime_threads(jobs), 1);
        const size_t bytes = (size_t)o.n * 12;
        float *direct = malloc(bytes), *want = malloc(bytes), *got = malloc(bytes);
        uint64_t rng = 5;
        for (size_t i = 0; i < (size_t)o.n * 3; i++) direct[i] = (float)radm_synth_uniform(&rng);
        const uint32_t rows = radm_runtime_row_count(jobs);
        CHECK_EQ_INT(rows, (o.m + 3) / 4);
        for (int what = RADM_OUTPUT_RADIOSITY; what <= RADM_OUTPUT_IRRADIANCE; what++) {
            radm_result r = what == RADM_OUTPUT_RADIOSITY  ? radm_runtime_solve(pool, direct, want, &err)
                            : what == RADM_OUTPUT_TRANSFER ? radm_runtime_transfer(pool, direct, want, &err)
                                                           : radm_runtime_irradiance(pool, direct, want, &err);
            CHECK_EQ_INT(r, RADM_OK);
            /* uneven ranges on four threads of the test's own, then one row
             * at a time backwards on this one */
            memset(got, 0xff, bytes);
            CHECK_EQ_INT(radm_runtime_begin(jobs, (radm_runtime_output)what, direct, got, &err), RADM_OK);
            const uint32_t cut[5] = {0, 1, rows / 3, rows / 3 + 7, rows};
            pthread_t th[4];
            rows_job rj[4];
            for (int t = 0; t < 4; t++) {
                rj[t] = (rows_job){jobs, cut[t], cut[t + 1] - cut[t]};
                CHECK_EQ_INT(pthread_create(&th[t], NULL, rows_thread, &rj[t]), 0);
            }
            for (int t = 0; t < 4; t++) pthread_join(th[t], NULL);
            CHECK_EQ_INT(radm_runtime_end(jobs, &err), RADM_OK);
            CHECK_MSG(memcmp(got, want, bytes) == 0, "output %d: rows on 4 threads differ from the pool's frame", what);
            memset(got, 0xff, bytes);
            CHECK_EQ_INT(radm_runtime_begin(jobs, (radm_runtime_output)what, direct, got, &err), RADM_OK);
            for (uint32_t r1 = rows; r1-- > 0;) radm_runtime_solve_rows(jobs, r1, 1);
            radm_runtime_solve_rows(jobs, rows, 5); /* past the end: nothing */
            CHECK_EQ_INT(radm_runtime_end(jobs, &err), RADM_OK);
            CHECK_MSG(memcmp(got, want, bytes) == 0, "output %d: one row at a time differs", what);
        }
        /* a bad output kind opens no frame */
        memset(&err, 0, sizeof err);
        CHECK_EQ_INT(radm_runtime_begin(jobs, (radm_runtime_output)7, direct, got, &err), RADM_ERROR_INVALID_ARGUMENT);
        /* the frame's order (issue 28): each misuse refused, none crashes */
        memset(&err, 0, sizeof err);
        CHECK_EQ_INT(radm_runtime_end(jobs, &err), RADM_ERROR_STATE);
        CHECK_MSG(strstr(err.message, "no frame is open") != NULL, "said: %s", err.message);
        radm_runtime_solve_rows(jobs, 0, rows); /* outside a frame: nothing */
        direct[0] = NAN;
        CHECK_EQ_INT(radm_runtime_begin(jobs, RADM_OUTPUT_RADIOSITY, direct, got, &err), RADM_ERROR_INVALID_ARGUMENT);
        radm_runtime_solve_rows(jobs, 0, rows);
        CHECK_EQ_INT(radm_runtime_end(jobs, &err), RADM_ERROR_STATE); /* the begin failed: no frame */
        direct[0] = 0.5f;
        CHECK_EQ_INT(radm_runtime_begin(jobs, RADM_OUTPUT_RADIOSITY, direct, got, &err), RADM_OK);
        memset(&err, 0, sizeof err);
        CHECK_EQ_INT(radm_runtime_begin(jobs, RADM_OUTPUT_RADIOSITY, direct, got, &err), RADM_ERROR_STATE);
        CHECK_MSG(strstr(err.message, "a frame is open") != NULL, "said: %s", err.message);
        CHECK_EQ_INT(radm_runtime_solve(jobs, direct, got, &err), RADM_ERROR_STATE);
        if (rows > 1) {
            radm_runtime_solve_rows(jobs, 1, rows - 1); /* row 0 never */
            memset(&err, 0, sizeof err);
            CHECK_EQ_INT(radm_runtime_end(jobs, &err), RADM_ERROR_STATE);
            CHECK_MSG(strstr(err.message, "row 0 of") != NULL, "said: %s", err.message);
        } else {
            CHECK_EQ_INT(radm_runtime_end(jobs, &err), RADM_ERROR_STATE);
        }
        CHECK_EQ_INT(radm_runtime_solve(jobs, direct, got, &err), RADM_OK); /* closed: frames work again */
        CHECK_EQ_INT(radm_runtime_begin(jobs, RADM_OUTPUT_RADIOSITY, direct, direct, &err),
                     RADM_ERROR_INVALID_ARGUMENT);
        /* NULL handles and pointers, in a Release build too */
        CHECK_EQ_INT(radm_runtime_solve(NULL, direct, got, &err), RADM_ERROR_INVALID_ARGUMENT);
        CHECK_EQ_INT(radm_runtime_solve(jobs, NULL, got, &err), RADM_ERROR_INVALID_ARGUMENT);
        CHECK_EQ_INT(radm_runtime_solve(jobs, direct, NULL, &err), RADM_ERROR_INVALID_ARGUMENT);
        radm_runtime *none = NULL;
        CHECK_EQ_INT(radm_runtime_create(NULL, NULL, &none, &err), RADM_ERROR_INVALID_ARGUMENT);
        CHECK_EQ_INT(radm_runtime_end(NULL, &err), RADM_ERROR_INVALID_ARGUMENT);
        CHECK_EQ_INT(radm_runtime_row_count(NULL), 0);
        float vp[3] = {0, 0, 0}, vn[3] = {0, 1, 0}, vo[3] = {1, 1, 1};
        radm_volume_sample(NULL, vp, vn, vo);
        CHECK(vo[0] == 0.0f && vo[1] == 0.0f && vo[2] == 0.0f);
        free(direct);
        free(want);
        free(got);
    }
    radm_runtime_destroy(pool);
    radm_runtime_destroy(jobs);
    free(l.bytes);
}

/* Bad options and bad light: refused with a message, never a silent
 * change or a NaN frame. */
static void test_misuse_refused(void)
{
    radm_synth_options o = {.n = 40,
                            .m = 33,
                            .channels = 3,
                            .tile_size = 16,
                            .decoder = 1,
                            .feed = RADM_FEED_DIRECT,
                            .sparse = 1,
                            .seed = 3};
    loaded l;
    if (!load_synth(&o, &l)) return;
    radm_runtime *rt = NULL;
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_runtime_options opt = {.threads = RADM_RUNTIME_MAX_THREADS + 1};
    CHECK_EQ_INT(radm_runtime_create(&l.asset, &opt, &rt, &err), RADM_ERROR_INVALID_ARGUMENT);
    CHECK(rt == NULL && strstr(err.message, "threads 65") != NULL);
    opt = (radm_runtime_options){.threads = 1000};
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_runtime_create(&l.asset, &opt, &rt, &err), RADM_ERROR_INVALID_ARGUMENT);
    opt = (radm_runtime_options){.kernel = (radm_runtime_kernel)9};
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_runtime_create(&l.asset, &opt, &rt, &err), RADM_ERROR_INVALID_ARGUMENT);
    opt = (radm_runtime_options){.allocator = {.alloc = NULL, .release = NULL, .user = &opt}};
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_runtime_create(&l.asset, &opt, &rt, &err), RADM_OK);
    if (rt) {
        float direct[40 * 3], out[40 * 3], keep[40 * 3];
        for (int i = 0; i < 120; i++) direct[i] = 0.5f, out[i] = keep[i] = -7.0f;
        const float bad[3] = {NAN, INFINITY, -INFINITY};
        for (int k = 0; k < 3; k++) {
            direct[17 * 3 + 1] = bad[k];
            memset(&err, 0, sizeof err);
            CHECK_EQ_INT(radm_runtime_solve(rt, direct, out, &err), RADM_ERROR_INVALID_ARGUMENT);
            CHECK_MSG(strstr(err.message, "patch 17 channel G") != NULL, "said: %s", err.message);
            CHECK(memcmp(out, keep, sizeof out) == 0); /* untouched */
            memset(&err, 0, sizeof err);
            CHECK_EQ_INT(radm_runtime_begin(rt, RADM_OUTPUT_TRANSFER, direct, out, &err), RADM_ERROR_INVALID_ARGUMENT);
        }
        direct[17 * 3 + 1] = 0.5f;
        CHECK_EQ_INT(radm_runtime_solve(rt, direct, out, &err), RADM_OK);
        for (int i = 0; i < 120; i++) CHECK(isfinite(out[i]));
    }
    radm_runtime_destroy(rt);
    free(l.bytes);
}

/* Allocator callbacks: every allocation of the runtime and its direct-light
 * helper goes through them and is given back; a failing one gives
 * RADM_ERROR_OUT_OF_MEMORY with nothing leaked. */
static void test_allocator_callbacks(void)
{
    radm_synth_options o = {.n = 60,
                            .m = 50,
                            .channels = 3,
                            .tile_size = 16,
                            .decoder = 2,
                            .feed = RADM_FEED_DIRECT,
                            .sparse = 1,
                            .seed = 8};
    loaded l;
    if (!load_synth(&o, &l)) return;
    counting c = {0, 0, -1};
    radm_runtime_options opt = {.threads = 2, .allocator = {count_alloc, count_release, &c}};
    radm_runtime *rt = NULL;
    radm_error err;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_runtime_create(&l.asset, &opt, &rt, &err), RADM_OK);
    const long total = c.calls;
    CHECK(total >= 8 && c.live == total);
    radm_runtime_destroy(rt);
    CHECK_EQ_INT(c.live, 0);
    /* each allocation failing in turn */
    for (long k = 0; k < total; k++) {
        c = (counting){0, 0, k};
        opt.allocator.user = &c;
        rt = NULL;
        memset(&err, 0, sizeof err);
        CHECK_EQ_INT(radm_runtime_create(&l.asset, &opt, &rt, &err), RADM_ERROR_OUT_OF_MEMORY);
        CHECK(rt == NULL);
        CHECK_MSG(c.live == 0, "allocation %ld failing leaks %ld blocks", k, c.live);
    }
    /* only one of the two callbacks */
    opt.allocator.release = NULL;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_runtime_create(&l.asset, &opt, &rt, &err), RADM_ERROR_INVALID_ARGUMENT);
    /* the parse through the allocator: its bitmap taken and given back; a
     * half allocator refused there too */
    c = (counting){0, 0, -1};
    const radm_allocator al = {count_alloc, count_release, &c};
    radm_asset parsed;
    CHECK_EQ_INT(radm_parse_with(l.bytes, l.size, &al, &parsed, &err), RADM_OK);
    CHECK(c.calls >= 1 && c.live == 0);
    c = (counting){0, 0, 0}; /* the bitmap's allocation fails */
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_parse_with(l.bytes, l.size, &al, &parsed, &err), RADM_ERROR_OUT_OF_MEMORY);
    CHECK(c.live == 0);
    const radm_allocator half = {count_alloc, NULL, &c};
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_parse_with(l.bytes, l.size, &half, &parsed, &err), RADM_ERROR_INVALID_ARGUMENT);
    free(l.bytes);
}

/* The direct-light helper from the asset alone (no runtime, no pool) gives
 * the runtime's numbers. */
static void test_direct_from_asset(void)
{
    room rm;
    if (!build_room(&rm, RADM_FEED_DIRECT, 1)) return;
    radm_runtime *rt = NULL;
    radm_direct *d = NULL;
    radm_error err;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(create_rt(&rm.asset, 2, &rt, &err), RADM_OK);
    CHECK_EQ_INT(radm_direct_create(&rm.asset, NULL, &d, &err), RADM_OK);
    if (rt && d) {
        const uint32_t n = rm.asset.meta.patch_count;
        float *a = calloc((size_t)n * 3, sizeof *a), *b = calloc((size_t)n * 3, sizeof *b);
        radm_light ls[2] = {
            {.type = RADM_LIGHT_DIRECTIONAL,
             .direction = {0.3f, -1, 0.2f},
             .color = {1, 0.5f, 0.2f},
             .intensity = 800.0f},
            {.type = RADM_LIGHT_POINT, .position = {0.25f, 0.45f, 0.3f}, .color = {1, 1, 1}, .intensity = 5.0f}};
        CHECK_EQ_INT(radm_direct_light(rt, ls, 2, 0, a, &err), RADM_OK);
        CHECK_EQ_INT(radm_direct_compute(d, ls, 2, 0, b, &err), RADM_OK);
        CHECK(memcmp(a, b, (size_t)n * 12) == 0);
        const float p0[3] = {0.15f, 0.2f, 0.15f}, p1[3] = {0.45f, 0.2f, 0.45f};
        CHECK_EQ_INT(radm_direct_visible(d, p0, p1), radm_runtime_visible(rt, p0, p1));
        free(a);
        free(b);
    }
    radm_direct_destroy(d);
    radm_direct_destroy(NULL);
    radm_runtime_destroy(rt);
    free(rm.bytes);
}

/* The irradiance volume against values worked out by hand on the room (a
 * 10 x 10 floor of +y faces at y = 0, voxel 0.1 m, origin 0, and a 2 x 2
 * slab of -y faces at voxel height 3): constants stay constant up to the
 * edges (coverage), a linear ramp is reproduced exactly between centres, the
 * normal picks the faces, the ring of listed faces around the slab lends it
 * one voxel further, and a direction with no faces nearby drops out. */
static void test_volume_sampling(void)
{
    room rm;
    if (!build_room(&rm, RADM_FEED_DIRECT, 0)) return;
    radm_volume *v = NULL;
    radm_error err;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_volume_create(&rm.asset, NULL, &v, &err), RADM_OK);
    if (!v) return;
    const uint32_t n = rm.asset.meta.patch_count;
    float irr[104 * 3];
    /* 1: every patch 1 (the slab 5) */
    for (uint32_t p = 0; p < n; p++)
        for (int c = 0; c < 3; c++) irr[p * 3 + c] = rm.asset.patches[p].axis == RADM_AXIS_POS_Y ? 1.0f : 5.0f;
    CHECK_EQ_INT(radm_volume_update(v, irr, &err), RADM_OK);
    const float up[3] = {0, 1, 0}, down[3] = {0, -1, 0}, slanted[3] = {0.6f, 0.8f, 0};
    float out[3];
    const float corner[3] = {0.01f, 0.05f, 0.01f}, mid[3] = {0.47f, 0.05f, 0.52f};
    radm_volume_sample(v, corner, up, out);
    CHECK_NEAR(out[0], 1.0, 1e-6); /* the corner: 1 of 8 centres has a face, not 1/8 */
    radm_volume_sample(v, mid, up, out);
    CHECK_NEAR(out[1], 1.0, 1e-6);
    radm_volume_sample(v, mid, slanted, out); /* no +x faces anywhere: +y alone */
    CHECK_NEAR(out[2], 1.0, 1e-6);
    radm_volume_sample(v, mid, down, out); /* the floor has no -y faces; the slab is 3 voxels up */
    CHECK_NEAR(out[0], 0.0, 1e-9);
    const float under_slab[3] = {0.5f, 0.33f, 0.5f};
    radm_volume_sample(v, under_slab, down, out);
    CHECK_NEAR(out[0], 5.0, 1e-6);
    /* the ring: the -y slot of the voxel beside the slab (3, 3, 4), which
     * has no patch, takes its in-plane neighbours' mean (the slab: 5), so a
     * surface there facing down reads the slab's light; two voxels past the
     * slab (2, 3, 4) nothing is listed and the sample is 0 */
    const float beside[3] = {0.35f, 0.35f, 0.45f}, past[3] = {0.25f, 0.35f, 0.45f};
    radm_volume_sample(v, beside, down, out);
    CHECK_NEAR(out[0], 5.0, 1e-6);
    radm_volume_sample(v, past, down, out);
    CHECK_NEAR(out[0], 0.0, 1e-9);
    /* 2: a ramp along x on the floor, irr = i: trilinear between the centres
     * (i + 0.5) h reproduces it; z and the height do not matter */
    for (uint32_t p = 0; p < n; p++)
        for (int c = 0; c < 3; c++) irr[p * 3 + c] = (float)rm.asset.patches[p].voxel[0];
    CHECK_EQ_INT(radm_volume_update(v, irr, &err), RADM_OK);
    for (float x = 0.05f; x <= 0.95f; x += 0.0625f) {
        const float q[3] = {x, 0.07f, 0.33f};
        radm_volume_sample(v, q, up, out);
        CHECK_NEAR(out[0], x / 0.1 - 0.5, 1e-4);
    }
    /* a patch's own point in a flat neighbourhood gives its value */
    const int64_t fp = radm_find_patch(&rm.asset, 6, 0, 2, RADM_AXIS_POS_Y);
    CHECK(fp >= 0);
    if (fp >= 0) {
        float c[3];
        radm_patch_center(&rm.asset.meta, &rm.asset.patches[fp], c);
        radm_volume_sample(v, c, up, out);
        CHECK_NEAR(out[0], 6.0, 1e-4);
    }
    /* non-finite irradiance is refused */
    irr[7] = NAN;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_volume_update(v, irr, &err), RADM_ERROR_INVALID_ARGUMENT);
    radm_volume_destroy(v);
    /* a grid past RADM_VOLUME_MAX_VOXELS is refused before anything is
     * allocated (the same patches in a 1024 x 1024 x 128 grid: 2^27) */
    radm_asset big = rm.asset;
    big.meta.grid_dims[0] = big.meta.grid_dims[1] = 1024;
    big.meta.grid_dims[2] = 128;
    v = (radm_volume *)&big; /* must come back NULL */
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_volume_create(&big, NULL, &v, &err), RADM_ERROR_TOO_LARGE);
    CHECK(v == NULL);
    CHECK(strstr(err.message, "1024 x 1024 x 128") != NULL);
    free(rm.bytes);
}

/* The face lists on hand-made patch sets (only the grid and the patches are
 * read): a face's parts average by area; an empty slot beside faces on one
 * side takes their mean; one with faces on both sides along a direction (a
 * wall one voxel thick between two floors) stays empty. */
static void *test_zalloc(const void *ctx, size_t count, size_t size)
{
    (void)ctx;
    return calloc(count ? count : 1, size ? size : 1);
}
static void test_release(const void *ctx, void *ptr)
{
    (void)ctx;
    free(ptr);
}

static void test_face_lists_ring(void)
{
    const radm_faces_mem_ mem = {test_zalloc, test_release, NULL};
    radm_patch p[3];
    memset(p, 0, sizeof p);
    radm_asset a;
    memset(&a, 0, sizeof a);
    a.patches = p;
    /* +y faces at x = 0 (two parts, areas 1 and 3) and x = 2 of a 4 x 1 x 1 grid */
    p[0].voxel[0] = 0, p[0].axis = RADM_AXIS_POS_Y, p[0].area = 1.0f;
    p[1].voxel[0] = 0, p[1].axis = RADM_AXIS_POS_Y, p[1].part = 1, p[1].area = 3.0f;
    p[2].voxel[0] = 2, p[2].axis = RADM_AXIS_POS_Y, p[2].area = 2.0f;
    for (int k = 0; k < 3; k++) p[k].flags = RADM_PATCH_IN_MATRIX;
    a.meta.patch_count = 3;
    a.meta.grid_dims[0] = 4;
    a.meta.grid_dims[1] = a.meta.grid_dims[2] = 1;
    radm_faces_ f;
    radm_error err;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_faces_build_(&a, &mem, 0, &f, &err), RADM_OK);
    /* listed: x = 0 (own), x = 2 (own), x = 3 (beside x = 2 only); x = 1 has
     * faces on both sides along x and stays empty */
    CHECK_EQ_INT(f.slots, 3);
    if (f.slots == 3) {
        const uint64_t want[3] = {0 * 6 + RADM_AXIS_POS_Y, 2 * 6 + RADM_AXIS_POS_Y, 3 * 6 + RADM_AXIS_POS_Y};
        for (int i = 0; i < 3; i++) CHECK(f.slot[i] == want[i]);
        CHECK_EQ_INT(f.first[1] - f.first[0], 2);
        CHECK_NEAR(f.weight[f.first[0]], 0.25, 1e-7);
        CHECK_NEAR(f.weight[f.first[0] + 1], 0.75, 1e-7);
        CHECK_EQ_INT(f.first[3] - f.first[2], 1);
        CHECK_EQ_INT(f.patch[f.first[2]], 2);
        CHECK_NEAR(f.weight[f.first[2]], 1.0, 1e-7);
    }
    radm_faces_free_(&mem, &f);
    /* a patch out of the matrix (it stands for no surface) is as if it were
     * not there: x = 2 out, so x = 1 takes x = 0's light and x = 3 none */
    p[2].flags = 0;
    CHECK_EQ_INT(radm_faces_build_(&a, &mem, 0, &f, &err), RADM_OK);
    CHECK_EQ_INT(f.slots, 2);
    if (f.slots == 2) {
        CHECK(f.slot[0] == 0 * 6 + RADM_AXIS_POS_Y);
        CHECK(f.slot[1] == 1 * 6 + RADM_AXIS_POS_Y);
        for (uint32_t e = f.first[0]; e < f.first[2]; e++) CHECK(f.patch[e] != 2);
    }
    radm_faces_free_(&mem, &f);
}

/* A volume of fine receivers (RCVR): the receivers' grid, subdiv times
 * finer; each listed cell and direction is sum w (D + albedo x irradiance)
 * of its patches, worked out here, and an empty cell beside one in its
 * plane (the ring) its mean; radm_volume_update without the direct light
 * is refused for it. */
static void test_volume_receivers(void)
{
    room rm;
    if (!build_room(&rm, RADM_FEED_DIRECT, 0)) return;
    radm_asset a = rm.asset;
    const uint32_t X = a.meta.grid_dims[0] * 2, Y = a.meta.grid_dims[1] * 2;
    const uint64_t cell0 = 2 + (uint64_t)X * (0 + (uint64_t)Y * 2), cell1 = 7 + (uint64_t)X * (1 + (uint64_t)Y * 9);
    const uint64_t slot[2] = {cell0 * 6 + RADM_AXIS_POS_Y, cell1 * 6 + RADM_AXIS_POS_Y};
    const uint32_t first[3] = {0, 2, 3}, patch[3] = {0, 5, 9};
    const float weight[3] = {0.25f, 0.5f, 0.875f};
    uint8_t stream[32];
    a.receiver_count = 2;
    a.receiver_subdiv = 2;
    a.receiver_rays = 8;
    a.receiver_entries = 3;
    a.receiver_scale = 8;
    a.receiver_stream = stream;
    a.receiver_stream_size = radm_encode_receivers(2, slot, first, patch, weight, 8, NULL);
    CHECK(a.receiver_stream_size > 0 && a.receiver_stream_size <= sizeof stream);
    if (!(a.receiver_stream_size > 0 && a.receiver_stream_size <= sizeof stream)) return;
    radm_encode_receivers(2, slot, first, patch, weight, 8, stream);
    radm_volume *v = NULL;
    radm_error err;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_volume_create(&a, NULL, &v, &err), RADM_OK);
    if (!v) return;
    uint32_t dims[3];
    radm_volume_dims(v, dims);
    CHECK(dims[0] == X && dims[1] == Y && dims[2] == a.meta.grid_dims[2] * 2);
    CHECK_NEAR(radm_volume_cell(v), a.meta.voxel_size / 2, 1e-12);
    const uint32_t n = a.meta.patch_count;
    float irr[104 * 3], direct[104 * 3];
    for (uint32_t p = 0; p < n; p++)
        for (int c = 0; c < 3; c++) {
            irr[p * 3 + c] = 0.1f * (float)(p + 1) + 0.01f * (float)c;
            direct[p * 3 + c] = 0.5f + 0.03f * (float)p - 0.1f * (float)c;
        }
    CHECK_EQ_INT(radm_volume_update(v, irr, &err), RADM_ERROR_INVALID_ARGUMENT);
    CHECK(strstr(err.message, "direct") != NULL);
    CHECK_EQ_INT(radm_volume_update_with(v, irr, direct, &err), RADM_OK);
    const float up[3] = {0, 1, 0};
    const double h = radm_volume_cell(v);
    for (int r = 0; r < 2; r++) {
        const uint64_t cell = slot[r] / 6;
        const float q[3] = {(float)(a.meta.grid_origin[0] + h * ((double)(cell % X) + 0.5)),
                            (float)(a.meta.grid_origin[1] + h * ((double)(cell / X % Y) + 0.5)),
                            (float)(a.meta.grid_origin[2] + h * ((double)(cell / X / Y) + 0.5))};
        float out[3];
        radm_volume_sample(v, q, up, out);
        for (int c = 0; c < 3; c++) {
            double want = 0;
            for (uint32_t e = first[r]; e < first[r + 1]; e++) {
                const uint32_t p = patch[e];
                want += weight[e] * (direct[p * 3 + c] + a.patches[p].albedo[c] * irr[p * 3 + c]);
            }
            CHECK_NEAR(out[c], want, 1e-5 * (1 + want));
        }
    }
    /* the ring: the empty cell beside receiver 0 in its plane (x + 1) reads
     * receiver 0's light; the one two cells away, outside the ring, none */
    for (int d = 1; d <= 2; d++) {
        const float q[3] = {(float)(a.meta.grid_origin[0] + h * (2.0 + d + 0.5)),
                            (float)(a.meta.grid_origin[1] + h * 0.5), (float)(a.meta.grid_origin[2] + h * 2.5)};
        float out[3];
        radm_volume_sample(v, q, up, out);
        for (int c = 0; c < 3; c++) {
            double want = 0;
            for (uint32_t e = first[0]; d == 1 && e < first[1]; e++) {
                const uint32_t p = patch[e];
                want += weight[e] * (direct[p * 3 + c] + a.patches[p].albedo[c] * irr[p * 3 + c]);
            }
            CHECK_NEAR(out[c], want, 1e-5 * (1 + want));
        }
    }
    radm_volume_destroy(v);
    free(rm.bytes);
}

RADM_TESTS(test_entries_exact_every_rule, test_frame_vs_float64, test_frame_on_files, test_threads_deterministic,
           test_simd_matches_portable, test_avx512_matches_avx2, test_degenerate_sizes, test_direct_light_shadows,
           test_direct_light_emitters, test_direct_light_at_point, test_solve_rows_any_split, test_misuse_refused,
           test_allocator_callbacks, test_direct_from_asset, test_volume_sampling, test_face_lists_ring,
           test_volume_receivers)
