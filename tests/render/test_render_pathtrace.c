/* Path tracer: known answers (furnace, one point light), determinism over
 * thread counts, and whether its own noise estimate matches its real error. */
#include "check.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "radm_render.h"
#include "radm_scene.h"
#include "scenes.h"

/* A camera at (x, y, z) looking along -Z. */
static void set_camera(radm_scene *s, float x, float y, float z, float yfov)
{
    s->cameras = calloc(1, sizeof(radm_camera));
    s->camera_count = 1;
    radm_camera *c = &s->cameras[0];
    c->perspective = 1;
    c->yfov = yfov;
    c->znear = 0.01f;
    for (int k = 0; k < 16; k++) c->world[k] = (k % 5 == 0) ? 1.0f : 0.0f;
    c->world[12] = x;
    c->world[13] = y;
    c->world[14] = z;
}

static void free_scene(radm_scene *s)
{
    free(s->cameras);
    s->cameras = NULL;
    free(s->lights);
    s->lights = NULL;
    ts_free(s);
}

/* Closed room, every wall emitting e and reflecting a: B = e / (1 - a)
 * everywhere, exactly. a = 0.5, e = 0.5 -> 1. */
static radm_scene *furnace(float a, float e)
{
    radm_scene *s = ts_new();
    uint32_t m = ts_material(s, a, a, a, e, e, e, 0);
    const double mn[3] = {0, 0, 0}, mx[3] = {1, 1, 1};
    ts_box(s, mn, mx, m, 1);
    set_camera(s, 0.5f, 0.5f, 0.9f, 1.2f);
    return s;
}

static double rel_rms_to(const float *img, size_t n, double want)
{
    double s = 0.0;
    for (size_t i = 0; i < n; i++) s += ((double)img[i] - want) * ((double)img[i] - want);
    return sqrt(s / (double)n) / want;
}

static void test_furnace_converges(void)
{
    radm_scene *s = furnace(0.5f, 0.5f);
    const uint32_t w = 32, h = 32;
    float *img = malloc(sizeof(float) * w * h * 3);
    radm_pathtrace_options o;
    memset(&o, 0, sizeof o);
    o.width = w;
    o.height = h;
    o.camera = 0;
    o.spp = 256;
    o.seed = 7;
    o.threads = 2;
    radm_pathtrace_stats st;
    radm_error err;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_pathtrace(s, &o, img, &st, &err), RADM_OK);
    const size_t n = (size_t)w * h * 3;
    double mean = 0.0;
    for (size_t i = 0; i < n; i++) mean += img[i];
    mean /= (double)n;
    double err_rel = rel_rms_to(img, n, 1.0);
    fprintf(stderr,
            "furnace a=0.5 e=0.5: mean %.5f (exact 1), pixel rel RMS error %.4f, "
            "estimated noise %.4f, %llu rays, %.2f s\n",
            mean, err_rel, st.noise_rel, (unsigned long long)st.rays, st.seconds);
    /* The mean over 3072 values has noise err_rel / sqrt(n): 5 sigma. */
    CHECK_NEAR(mean, 1.0, 5.0 * err_rel / sqrt((double)n) + 1e-4);
    CHECK(err_rel < 0.05);
    /* The two-seed estimate must measure the real error (both are RMS over
     * many pixels: within 25%). */
    CHECK_MSG(st.noise_rel > 0.75 * err_rel && st.noise_rel < 1.25 * err_rel, "noise estimate %.4f vs real error %.4f",
              st.noise_rel, err_rel);
    CHECK_EQ_INT(st.spp_a, 128);
    CHECK_EQ_INT(st.spp_b, 128);
    free(img);
    free_scene(s);

    /* Stiffer: a = 0.8, e = 0.2 -> 1 as well (paths of ~5 bounces). */
    s = furnace(0.8f, 0.2f);
    img = malloc(sizeof(float) * w * h * 3);
    o.spp = 128;
    CHECK_EQ_INT(radm_pathtrace(s, &o, img, &st, &err), RADM_OK);
    mean = 0.0;
    for (size_t i = 0; i < n; i++) mean += img[i];
    mean /= (double)n;
    err_rel = rel_rms_to(img, n, 1.0);
    fprintf(stderr,
            "furnace a=0.8 e=0.2: mean %.5f (exact 1), pixel rel RMS error %.4f, "
            "estimated noise %.4f\n",
            mean, err_rel, st.noise_rel);
    CHECK_NEAR(mean, 1.0, 5.0 * err_rel / sqrt((double)n) + 1e-4);
    CHECK_MSG(st.noise_rel > 0.75 * err_rel && st.noise_rel < 1.25 * err_rel, "noise estimate %.4f vs real error %.4f",
              st.noise_rel, err_rel);
    free(img);
    free_scene(s);
}

/* One floor quad, a point light above it, nothing else: the pixel at the
 * image centre sees the point under the light: a * I / h^2 (KHR units,
 * as radm_direct_light feeds the transfer). No noise: no emitters, and the
 * bounce finds nothing. */
static void test_point_light_units(void)
{
    radm_scene *s = ts_new();
    uint32_t m = ts_material(s, 0.6f, 0.4f, 0.2f, 0, 0, 0, 0);
    const double p0[3] = {-5, 0, -5}, p1[3] = {5, 0, -5}, p2[3] = {5, 0, 5}, p3[3] = {-5, 0, 5};
    const double up[3] = {0, 10, 0};
    ts_quad(s, p0, p1, p2, p3, m, up);
    s->lights = calloc(1, sizeof(radm_light));
    s->light_count = 1;
    radm_light *l = &s->lights[0];
    l->type = RADM_LIGHT_POINT;
    l->color[0] = l->color[1] = l->color[2] = 1.0f;
    l->intensity = 8.0f;
    l->position[1] = 2.0f;
    /* Camera above the light looking down (-Z of the camera = -Y world). */
    set_camera(s, 0, 3.0f, 0, 0.5f);
    float *w = s->cameras[0].world;
    memset(w, 0, 16 * sizeof(float));
    w[0] = 1;  /* right = +X */
    w[6] = -1; /* up (column 1) = -Z */
    w[9] = 1;  /* back (column 2) = +Y, so it looks along -Y */
    w[13] = 3.0f;
    w[15] = 1;
    /* The light itself is a point: it hides nothing. */
    enum { W = 64 };
    float *img = malloc(sizeof(float) * W * W * 3);
    radm_pathtrace_options o;
    memset(&o, 0, sizeof o);
    o.width = W;
    o.height = W;
    o.spp = 4;
    o.threads = 1;
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_pathtrace_stats st;
    CHECK_EQ_INT(radm_pathtrace(s, &o, img, &st, &err), RADM_OK);
    /* The four centre pixels see points at most 0.05 m off the axis, where
     * I cos / d^2 is within 0.1% of the on-axis I / h^2. */
    double want[3] = {0.6 * 8 / 4, 0.4 * 8 / 4, 0.2 * 8 / 4};
    const int c = W / 2;
    for (int k = 0; k < 3; k++) {
        double v = 0.25 * (img[((c - 1) * W + c - 1) * 3 + k] + img[((c - 1) * W + c) * 3 + k] +
                           img[(c * W + c - 1) * 3 + k] + img[(c * W + c) * 3 + k]);
        CHECK_MSG(fabs(v - want[k]) < 2e-3 * want[k], "channel %d: %.5f, want %.5f", k, v, want[k]);
    }
    free(img);
    free_scene(s);
}

static void test_deterministic_over_threads(void)
{
    radm_scene *s = ts_cornell(0.001);
    /* The box opens toward -Z: the camera stands in front of it, turned
     * around Y to look along +Z (as examples/cornell/cornell.gltf's). */
    set_camera(s, 0.278f, 0.273f, -0.8f, 0.686f);
    float *cw = s->cameras[0].world;
    cw[0] = -1.0f;
    cw[10] = -1.0f;
    const uint32_t w = 24, h = 20;
    const size_t n = (size_t)w * h * 3;
    float *a = malloc(sizeof(float) * n), *b = malloc(sizeof(float) * n), *c = malloc(sizeof(float) * n);
    radm_pathtrace_options o;
    memset(&o, 0, sizeof o);
    o.width = w;
    o.height = h;
    o.spp = 4;
    o.seed = 42;
    radm_error err;
    memset(&err, 0, sizeof err);
    o.threads = 1;
    CHECK_EQ_INT(radm_pathtrace(s, &o, a, NULL, &err), RADM_OK);
    o.threads = 2;
    CHECK_EQ_INT(radm_pathtrace(s, &o, b, NULL, &err), RADM_OK);
    o.threads = 7;
    CHECK_EQ_INT(radm_pathtrace(s, &o, c, NULL, &err), RADM_OK);
    CHECK(memcmp(a, b, sizeof(float) * n) == 0);
    CHECK(memcmp(a, c, sizeof(float) * n) == 0);
    /* Another seed gives another image (the seed is really used). */
    o.seed = 43;
    CHECK_EQ_INT(radm_pathtrace(s, &o, c, NULL, &err), RADM_OK);
    CHECK(memcmp(a, c, sizeof(float) * n) != 0);
    double lit = 0.0;
    for (size_t i = 0; i < n; i++) lit += a[i];
    CHECK(lit > 0.0);
    free(a);
    free(b);
    free(c);
    free_scene(s);
}

static void test_bad_camera(void)
{
    radm_scene *s = furnace(0.5f, 0.5f);
    float img[12];
    radm_pathtrace_options o;
    memset(&o, 0, sizeof o);
    o.width = 2;
    o.height = 2;
    o.camera = 3;
    radm_error err;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_pathtrace(s, &o, img, NULL, &err), RADM_ERROR_INVALID_ARGUMENT);
    CHECK(strstr(err.message, "camera 3") != NULL);
    free_scene(s);
}

RADM_TESTS(test_furnace_converges, test_point_light_units, test_deterministic_over_threads, test_bad_camera)
