/* test_view.c: `radm view` as a user runs it, under a virtual X server
 * (xvfb-run) with Mesa's llvmpipe: screenshots of the baked Cornell box
 * (size, not blank, the red wall on the left and the green one on the
 * right), the light moving along its path changes the image, the GL and CPU
 * runtimes give the same picture, and the errors a user can meet (no display,
 * an unbaked scene, usage) exit with the documented status. Without xvfb-run:
 * a failure under CI=true, exit 77 (ctest "Skipped") elsewhere. */
#include <sys/wait.h>
#include <unistd.h>

#include "check.h"
#include "radm_image.h"

#ifndef RADM_VIEW_TOOL
#error "RADM_VIEW_TOOL (the radm executable) must be defined"
#endif

static const char *xvfb(void) { return RADM_VIEW_XVFB_RUN; }

/* Runs a shell command line; its exit status (-1 when it did not exit). */
/* The exit status of a shell line. xvfb-run exits 5 when it cannot remove
 * its temporary directory after the command has run, whatever the command
 * returned (a race in Debian 12's xvfb-run, seen once in CI: "problem while
 * cleaning up temporary directory"); radm never exits 5 (docs/CLI.md), so
 * such a run says nothing of radm and is run again, a second later, at most
 * four times (on a loaded machine it came three times in a row). */
static int run_status(const char *line)
{
    int code = -1;
    for (int attempt = 0; attempt < 5; attempt++) {
        if (attempt) sleep(1);
        fflush(stdout);
        fflush(stderr);
        int st = system(line);
        if (st == -1 || !WIFEXITED(st)) return -1;
        code = WEXITSTATUS(st);
        if (code != 5) break;
        fprintf(stderr, "exit 5 (xvfb-run's clean-up), running again: %s\n", line);
    }
    return code;
}

/* radm view SCENE --screenshot OUT under xvfb-run with extra options. */
static int shot(const char *out, const char *extra)
{
    char line[4096];
    snprintf(line, sizeof line, "'%s' -a '%s' view '%s' --screenshot '%s' --width 160 --height 120 --quiet %s", xvfb(),
             RADM_VIEW_TOOL, RADM_VIEW_SCENE, out, extra);
    return run_status(line);
}

typedef struct image {
    float *rgb;
    uint32_t w, h;
} image;

static int load(const char *path, image *im)
{
    radm_error err;
    memset(&err, 0, sizeof err);
    im->rgb = NULL;
    if (radm_image_read(path, &im->rgb, &im->w, &im->h, &err) != RADM_OK) {
        fprintf(stderr, "cannot read %s: %s\n", path, err.message);
        return 0;
    }
    return 1;
}

/* Mean of channel c over columns [x0, x1) of the whole height. */
static double mean_cols(const image *im, uint32_t x0, uint32_t x1, int c)
{
    double s = 0.0;
    for (uint32_t y = 0; y < im->h; y++)
        for (uint32_t x = x0; x < x1; x++) s += im->rgb[((size_t)y * im->w + x) * 3 + (size_t)c];
    return s / ((double)im->h * (double)(x1 - x0));
}

static double mean_abs_diff(const image *a, const image *b)
{
    double s = 0.0;
    const size_t n = (size_t)a->w * a->h * 3;
    for (size_t i = 0; i < n; i++) s += fabs((double)a->rgb[i] - (double)b->rgb[i]);
    return s / (double)n;
}

static void test_skip_without_xvfb(void)
{
    if (!REQUIRE(xvfb()[0] != 0 && access(xvfb(), X_OK) == 0, "xvfb-run",
                 "apt-get install xvfb xauth, or run bash scripts/setup.sh"))
        exit(radm_check_failures_ ? 1 : 77);
}

static void test_screenshot_shows_the_box(void)
{
    CHECK_EQ_INT(shot("gl5.png", "--frames 5"), 0);
    image im;
    if (!load("gl5.png", &im)) {
        CHECK_MSG(0, "no screenshot");
        return;
    }
    CHECK_EQ_INT(im.w, 160);
    CHECK_EQ_INT(im.h, 120);
    double mean = 0.0, var = 0.0;
    const size_t n = (size_t)im.w * im.h * 3;
    for (size_t i = 0; i < n; i++) mean += im.rgb[i];
    mean /= (double)n;
    for (size_t i = 0; i < n; i++) var += (im.rgb[i] - mean) * (im.rgb[i] - mean);
    var /= (double)n;
    printf("screenshot mean %.3f, standard deviation %.3f\n", mean, sqrt(var));
    CHECK_MSG(mean > 0.08 && mean < 0.9, "mean %.3f: blank or saturated", mean);
    CHECK_MSG(sqrt(var) > 0.05, "standard deviation %.3f: a flat image", sqrt(var));
    /* The Cornell camera sees the red wall on the left, the green on the
     * right: the orientation, the colours and the lookup all have to be right. */
    const uint32_t q = im.w / 5;
    double lr = mean_cols(&im, 0, q, 0), lg = mean_cols(&im, 0, q, 1);
    double rr = mean_cols(&im, im.w - q, im.w, 0), rg = mean_cols(&im, im.w - q, im.w, 1);
    printf("left fifth r %.3f g %.3f, right fifth r %.3f g %.3f\n", lr, lg, rr, rg);
    CHECK_MSG(lr > 1.3 * lg, "left side not red: r %.3f g %.3f", lr, lg);
    CHECK_MSG(rg > 1.3 * rr, "right side not green: r %.3f g %.3f", rr, rg);
    free(im.rgb);
}

static void test_moving_light_changes_the_image(void)
{
    CHECK_EQ_INT(shot("gl8.png", "--frames 8"), 0);
    image a, b;
    if (!load("gl5.png", &a) || !load("gl8.png", &b)) {
        CHECK_MSG(0, "no screenshots");
        return;
    }
    CHECK_EQ_INT(a.w, b.w);
    CHECK_EQ_INT(a.h, b.h);
    if (a.w == b.w && a.h == b.h) {
        double d = mean_abs_diff(&a, &b);
        printf("frames 5 vs 8: mean |difference| %.4f\n", d);
        CHECK_MSG(d > 0.01, "the light moved but the image changed by %.4f only", d);
    }
    free(a.rgb);
    free(b.rgb);
    /* Same light position: the same image again (the path is fixed). */
    CHECK_EQ_INT(shot("gl5b.png", "--frames 5"), 0);
    if (load("gl5.png", &a) && load("gl5b.png", &b)) {
        double d = mean_abs_diff(&a, &b);
        CHECK_MSG(d < 1e-3, "the same frame twice differs by %.4f", d);
        free(a.rgb);
        free(b.rgb);
    }
}

static void test_cpu_backend_agrees(void)
{
    /* Linear float screenshots: the two runtimes must agree to float
     * rounding (radm/runtime_gl.h), far below what 8 bits would show. */
    CHECK_EQ_INT(shot("gl5.exr", "--frames 5"), 0);
    CHECK_EQ_INT(shot("cpu5.exr", "--frames 5 --backend cpu"), 0);
    image a, b;
    if (!load("gl5.exr", &a) || !load("cpu5.exr", &b)) {
        CHECK_MSG(0, "no screenshots");
        return;
    }
    CHECK_EQ_INT(a.w, b.w);
    CHECK_EQ_INT(a.h, b.h);
    if (a.w == b.w && a.h == b.h) {
        double d = mean_abs_diff(&a, &b), m = 0.0, worst = 0.0;
        const size_t n = (size_t)a.w * a.h * 3;
        for (size_t i = 0; i < n; i++) {
            m += a.rgb[i];
            double e = fabs((double)a.rgb[i] - (double)b.rgb[i]) / (fabs((double)b.rgb[i]) + 1e-3);
            if (e > worst) worst = e;
        }
        m /= (double)n;
        printf("gl vs cpu runtime (linear): mean |difference| %.3g of mean %.3f, worst relative %.3g\n", d, m, worst);
        CHECK_MSG(m > 0.05, "a dark EXR screenshot (mean %.3f)", m);
        CHECK_MSG(d < 1e-3 * m, "gl and cpu screenshots differ by %.3g (mean %.3f)", d, m);
        CHECK_MSG(worst < 1e-2, "gl and cpu differ by %.3g relative at worst", worst);
    }
    free(a.rgb);
    free(b.rgb);
}

/* The indirect light follows the light: (full - direct-only) screenshots,
 * linear, at two light positions differ, and each holds real light. */
static void test_indirect_follows(void)
{
    CHECK_EQ_INT(shot("gl8.exr", "--frames 8"), 0);
    CHECK_EQ_INT(shot("d5.exr", "--frames 5 --direct-only"), 0);
    CHECK_EQ_INT(shot("d8.exr", "--frames 8 --direct-only"), 0);
    image f5, f8, d5, d8;
    if (!load("gl5.exr", &f5) || !load("gl8.exr", &f8) || !load("d5.exr", &d5) || !load("d8.exr", &d8)) {
        CHECK_MSG(0, "no screenshots");
        return;
    }
    const size_t n = (size_t)f5.w * f5.h * 3;
    double i5 = 0.0, i8 = 0.0, change = 0.0, neg = 0.0;
    for (size_t i = 0; i < n; i++) {
        const double a = (double)f5.rgb[i] - d5.rgb[i], b = (double)f8.rgb[i] - d8.rgb[i];
        i5 += a;
        i8 += b;
        change += fabs(a - b);
        neg += (a < -1e-4 ? -a : 0.0) + (b < -1e-4 ? -b : 0.0);
    }
    i5 /= (double)n;
    i8 /= (double)n;
    change /= (double)n;
    neg /= (double)n;
    printf("indirect mean: frame 5 %.4f, frame 8 %.4f; mean |change| %.4f; negative part %.2g\n", i5, i8, change, neg);
    CHECK_MSG(i5 > 0.02 && i8 > 0.02, "the transfer adds little: %.4f, %.4f", i5, i8);
    CHECK_MSG(change > 0.1 * fmax(i5, i8), "the indirect light hardly changed (%.4f)", change);
    CHECK_MSG(neg < 1e-3, "the transfer took light away (%.3g)", neg);
    free(f5.rgb);
    free(f8.rgb);
    free(d5.rgb);
    free(d8.rgb);
}

static void test_emissive_light(void)
{
    CHECK_EQ_INT(shot("emissive.png", "--frames 3 --light emissive"), 0);
    CHECK_EQ_INT(shot("point3.png", "--frames 3"), 0);
    image a, b;
    if (load("emissive.png", &a) && load("point3.png", &b)) {
        /* The ceiling lamp adds light: brighter than the point light alone. */
        double ma = mean_cols(&a, 0, a.w, 1), mb = mean_cols(&b, 0, b.w, 1);
        printf("green mean: emissive + point %.3f, point %.3f\n", ma, mb);
        CHECK_MSG(ma > mb + 0.01, "emissive %.3f not brighter than point %.3f", ma, mb);
        free(a.rgb);
        free(b.rgb);
    }
}

/* --light scene lights the box as `radm render` does (the ceiling lamp):
 * same camera, same units, the same indirect light (radm_indirect() in both:
 * the viewer's shader, render's --indirect volume). The viewer's direct
 * light is per patch (voxel shadows) where render's is per pixel, so the
 * match is close but not exact: relative RMS under 0.2 (measured 0.099). */
static void test_matches_radm_render(void)
{
    char line[4096];
    CHECK_EQ_INT(shot("scene.exr", "--frames 2 --light scene"), 0);
    snprintf(line, sizeof line, "'%s' render '%s' -o render.exr --width 160 --height 120 --indirect volume --quiet",
             RADM_VIEW_TOOL, RADM_VIEW_SCENE);
    CHECK_EQ_INT(run_status(line), 0);
    image a, b;
    if (!load("scene.exr", &a) || !load("render.exr", &b)) {
        CHECK_MSG(0, "no images");
        return;
    }
    CHECK_EQ_INT(a.w, b.w);
    CHECK_EQ_INT(a.h, b.h);
    if (a.w == b.w && a.h == b.h) {
        double num = 0.0, den = 0.0, ma = 0.0, mb = 0.0;
        const size_t n = (size_t)a.w * a.h * 3;
        for (size_t i = 0; i < n; i++) {
            num += ((double)a.rgb[i] - b.rgb[i]) * ((double)a.rgb[i] - b.rgb[i]);
            den += (double)b.rgb[i] * b.rgb[i];
            ma += a.rgb[i];
            mb += b.rgb[i];
        }
        const double rel = sqrt(num / (den > 0.0 ? den : 1.0));
        printf("view --light scene vs radm render: relative RMS %.4f, means %.4f vs %.4f\n", rel, ma / (double)n,
               mb / (double)n);
        CHECK_MSG(mb > 0.0 && rel < 0.2, "relative RMS %.4f against radm render", rel);
        CHECK_MSG(fabs(ma - mb) < 0.05 * mb, "means %.4f vs %.4f", ma / (double)n, mb / (double)n);
    }
    free(a.rgb);
    free(b.rgb);
}

/* The window without --screenshot (keys, mouse, marker, title), closed
 * after --frames; --json reports the frames it drew. */
static void test_interactive_loop(void)
{
    char line[4096];
    snprintf(line, sizeof line, "'%s' -a '%s' view '%s' --frames 12 --width 160 --height 120 --json >loop.json", xvfb(),
             RADM_VIEW_TOOL, RADM_VIEW_SCENE);
    CHECK_EQ_INT(run_status(line), 0);
    FILE *f = fopen("loop.json", "r");
    char buf[2048] = "";
    if (f) {
        size_t got = fread(buf, 1, sizeof buf - 1, f);
        buf[got] = 0;
        fclose(f);
    }
    CHECK_MSG(buf[0] == '{' && strstr(buf, "\"frames\":12") != NULL, "json: %s", buf);
    CHECK_MSG(strstr(buf, "\"frame_ms\":") != NULL, "json: %s", buf);
}

static void test_errors(void)
{
    char line[4096];
    /* No display: exit 1 with a message, no crash. */
    snprintf(line, sizeof line,
             "env -u DISPLAY -u WAYLAND_DISPLAY '%s' view '%s' --screenshot nodisplay.png "
             "2>nodisplay.txt",
             RADM_VIEW_TOOL, RADM_VIEW_SCENE);
    CHECK_EQ_INT(run_status(line), 1);
    FILE *f = fopen("nodisplay.txt", "r");
    char msg[512] = "";
    if (f) {
        if (!fgets(msg, sizeof msg, f)) msg[0] = 0;
        fclose(f);
    }
    CHECK_MSG(strstr(msg, "radm view: no display") != NULL, "message: %s", msg);
    CHECK(access("nodisplay.png", F_OK) != 0);
    /* A GL older than 3.3 core: exit 1 naming what is missing. */
    snprintf(line, sizeof line,
             "MESA_GL_VERSION_OVERRIDE=3.1 '%s' -a '%s' view '%s' --screenshot old.png "
             "--frames 1 2>old.txt",
             xvfb(), RADM_VIEW_TOOL, RADM_VIEW_SCENE);
    CHECK_EQ_INT(run_status(line), 1);
    f = fopen("old.txt", "r");
    msg[0] = 0;
    if (f) {
        if (!fgets(msg, sizeof msg, f)) msg[0] = 0;
        fclose(f);
    }
    CHECK_MSG(strstr(msg, "OpenGL 3.3 core") != NULL, "message: %s", msg);
    CHECK(access("old.png", F_OK) != 0);
    /* An unbaked scene: exit 1, before any window. */
    snprintf(line, sizeof line, "'%s' view '%s/examples/cornell/cornell.gltf' 2>unbaked.txt", RADM_VIEW_TOOL,
             RADM_SOURCE_ROOT);
    CHECK_EQ_INT(run_status(line), 1);
    f = fopen("unbaked.txt", "r");
    msg[0] = 0;
    if (f) {
        if (!fgets(msg, sizeof msg, f)) msg[0] = 0;
        fclose(f);
    }
    CHECK_MSG(strstr(msg, "not a baked scene") != NULL, "message: %s", msg);
    /* Usage errors exit 2. */
    snprintf(line, sizeof line, "'%s' view '%s' --backend vulkan 2>/dev/null", RADM_VIEW_TOOL, RADM_VIEW_SCENE);
    CHECK_EQ_INT(run_status(line), 2);
    snprintf(line, sizeof line, "'%s' view '%s' --screenshot x.jpg 2>/dev/null", RADM_VIEW_TOOL, RADM_VIEW_SCENE);
    CHECK_EQ_INT(run_status(line), 2);
}

RADM_TESTS(test_skip_without_xvfb, test_screenshot_shows_the_box, test_moving_light_changes_the_image,
           test_cpu_backend_agrees, test_indirect_follows, test_emissive_light, test_matches_radm_render,
           test_interactive_loop, test_errors)
