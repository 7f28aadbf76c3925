/* The classical baseline (radm_classical.h) computes what a k-bounce
 * transfer computes: B = E + D + (M + ... + M^k) D. Checked on the built-in
 * Cornell box at about 200 patches against T from radm_transfer_compute for
 * k = 1, 2, 3 (within 1e-4 relative RMS), and the GL solver against the CPU
 * one when a GL context can be made (Mesa llvmpipe here). */
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "gl_context.h"
#include "radm_bake.h"
#include "radm_classical.h"
#include "radm_gltf_import.h"

static radm_scene *scene;
static radm_bake_result bake;
static float *albedo, *emission, *direct;

static double rel_rms(const float *a, const double *b, size_t n)
{
    double num = 0, den = 0;
    for (size_t i = 0; i < n; i++) {
        num += ((double)a[i] - b[i]) * ((double)a[i] - b[i]);
        den += b[i] * b[i];
    }
    return den > 0 ? sqrt(num / den) : sqrt(num);
}

static int setup(void)
{
    if (bake.F) return 1;
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_scene_load_options lo = {.quiet = 1};
    if (radm_scene_load(RADM_SOURCE_ROOT "/examples/cornell/cornell.gltf", &lo, &scene, &err) != RADM_OK) {
        fprintf(stderr, "load: %s\n", err.message);
        return 0;
    }
    radm_bake_options bo;
    memset(&bo, 0, sizeof bo);
    bo.target_patches = 200;
    bo.bounces = 3;
    bo.threads = 2;
    bo.force_rgb = 1;
    if (radm_bake_run(scene, &bo, &bake, &err) != RADM_OK) {
        fprintf(stderr, "bake: %s\n", err.message);
        return 0;
    }
    const uint32_t n = bake.patches.count;
    albedo = malloc(sizeof(float) * 3 * n);
    emission = malloc(sizeof(float) * 3 * n);
    direct = malloc(sizeof(float) * 3 * n);
    double *d = malloc(sizeof(double) * 3 * n);
    radm_transfer_direct_emission(bake.F, &bake.patches, d);
    for (uint32_t p = 0; p < n; p++)
        for (int c = 0; c < 3; c++) {
            albedo[p * 3 + c] = bake.patches.patches[p].albedo[c];
            emission[p * 3 + c] = bake.patches.patches[p].emission[c];
            direct[p * 3 + c] = (float)d[p * 3 + c];
        }
    free(d);
    return 1;
}

static void test_classical_equals_transfer(void)
{
    CHECK(setup());
    if (!bake.F) return;
    const uint32_t n = bake.patches.count;
    radm_error err;
    radm_classical *cl = NULL;
    CHECK_EQ_INT(radm_classical_create(bake.F, n, albedo, 2, &cl, &err), RADM_OK);
    float *b = malloc(sizeof(float) * 3 * n);
    double *bt = malloc(sizeof(double) * 3 * n);
    for (int k = 1; k <= 3; k++) {
        radm_transfer t;
        radm_transfer_options to;
        memset(&to, 0, sizeof to);
        to.bounces = k;
        to.threads = 2;
        to.force_rgb = 1;
        to.no_analysis = 1;
        CHECK_EQ_INT(radm_transfer_compute(bake.F, &bake.patches, &to, &t, &err), RADM_OK);
        radm_transfer_apply(&t, direct, bt);
        for (size_t i = 0; i < (size_t)n * 3; i++) bt[i] += emission[i];
        radm_classical_solve(cl, direct, emission, k, b);
        double e = rel_rms(b, bt, (size_t)n * 3);
        fprintf(stderr, "k = %d: classical vs transfer rel RMS %.3g\n", k, e);
        CHECK_LE(e, 1e-4);
        radm_transfer_free(&t);
    }
    /* 0 bounces: B = E + D; more bounces add light. */
    radm_classical_solve(cl, direct, emission, 0, b);
    for (size_t i = 0; i < (size_t)n * 3; i++) CHECK_NEAR(b[i], direct[i] + emission[i], 1e-6);
    CHECK(radm_classical_bytes(cl) >= (size_t)n * n * 4);
    radm_classical_destroy(cl);
    CHECK_EQ_INT(radm_classical_create(NULL, n, albedo, 0, &cl, &err), RADM_ERROR_INVALID_ARGUMENT);
    CHECK(cl == NULL);
    free(b);
    free(bt);
}

static void test_classical_gl_matches_cpu(void)
{
    CHECK(setup());
    if (!bake.F) return;
    radm_gl_context *ctx = NULL;
    radm_error err;
    memset(&err, 0, sizeof err);
    if (!REQUIRE(radm_gl_context_create(&ctx, &err) == RADM_OK, "a headless GL context",
                 "Mesa's EGL and llvmpipe: apt-get install libegl-mesa0 libgl1-mesa-dri"))
        return;
    const uint32_t n = bake.patches.count;
    radm_classical_gl *g = NULL;
    CHECK_EQ_INT(radm_classical_gl_create(bake.F, n, albedo, &g, &err), RADM_OK);
    radm_classical *cl = NULL;
    CHECK_EQ_INT(radm_classical_create(bake.F, n, albedo, 2, &cl, &err), RADM_OK);
    float *a = malloc(sizeof(float) * 3 * n), *b = malloc(sizeof(float) * 3 * n);
    double *ad = malloc(sizeof(double) * 3 * n);
    for (int k = 1; k <= 3 && g; k++) {
        CHECK_EQ_INT(radm_classical_gl_solve(g, direct, emission, k, &err), RADM_OK);
        CHECK_EQ_INT(radm_classical_gl_read(g, b, &err), RADM_OK);
        radm_classical_solve(cl, direct, emission, k, a);
        for (size_t i = 0; i < (size_t)n * 3; i++) ad[i] = a[i];
        double e = rel_rms(b, ad, (size_t)n * 3);
        fprintf(stderr, "k = %d: GL vs CPU classical rel RMS %.3g\n", k, e);
        CHECK_LE(e, 1e-5);
    }
    radm_classical_gl_destroy(g);
    radm_classical_destroy(cl);
    radm_gl_context_destroy(ctx);
    free(a);
    free(b);
    free(ad);
}

RADM_TESTS(test_classical_equals_transfer, test_classical_gl_matches_cpu)
