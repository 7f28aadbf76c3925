/* Image files: EXR and PNG written by radm_image, read back with
 * OpenImageIO; sizes, values, atomic replacement, errors that name the file. */
#include "check.h"

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "radm_image.h"

static float *gradient(uint32_t w, uint32_t h)
{
    float *img = malloc(sizeof(float) * w * h * 3);
    for (uint32_t y = 0; y < h; y++)
        for (uint32_t x = 0; x < w; x++) {
            float *p = img + ((size_t)y * w + x) * 3;
            p[0] = (float)x / (float)(w - 1);        /* 0..1 */
            p[1] = 4.0f * (float)y / (float)(h - 1); /* 0..4: beyond the PNG's range */
            p[2] = 1e-3f * (float)(x + y * w);       /* small values: EXR keeps them */
        }
    return img;
}

/* Files in the folder whose name starts with prefix. */
static int count_files(const char *prefix)
{
    DIR *d = opendir(".");
    int n = 0;
    struct dirent *e;
    while (d && (e = readdir(d)) != NULL)
        if (strncmp(e->d_name, prefix, strlen(prefix)) == 0) n++;
    if (d) closedir(d);
    return n;
}

static void test_exr_round_trip(void)
{
    const uint32_t w = 37, h = 19; /* not multiples of the ZIP chunk (16 lines) */
    float *img = gradient(w, h);
    radm_error err;
    memset(&err, 0, sizeof err);
    remove("io_test.exr");
    CHECK_EQ_INT(radm_image_write("io_test.exr", img, w, h, 1.0f, &err), RADM_OK);
    float *back = NULL;
    uint32_t bw = 0, bh = 0;
    CHECK_EQ_INT(radm_image_read("io_test.exr", &back, &bw, &bh, &err), RADM_OK);
    CHECK_EQ_INT(bw, w);
    CHECK_EQ_INT(bh, h);
    if (back && bw == w && bh == h) {
        size_t bad = 0;
        for (size_t i = 0; i < (size_t)w * h * 3; i++)
            if (back[i] != img[i]) bad++;
        CHECK_MSG(bad == 0, "%zu of %u values differ after the EXR round trip", bad, w * h * 3);
    }
    free(back);
    /* Same pixels, same bytes (build caches). */
    FILE *f = fopen("io_test.exr", "rb");
    CHECK(f != NULL);
    if (f) {
        fseek(f, 0, SEEK_END);
        long s1 = ftell(f);
        fclose(f);
        CHECK_EQ_INT(radm_image_write("io_test2.exr", img, w, h, 1.0f, &err), RADM_OK);
        f = fopen("io_test2.exr", "rb");
        CHECK(f != NULL);
        if (f) {
            fseek(f, 0, SEEK_END);
            CHECK_EQ_INT(ftell(f), s1);
            fclose(f);
        }
    }
    /* NaN is refused for EXR, and the old file stays as it was. */
    img[5] = NAN;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_image_write("io_test.exr", img, w, h, 1.0f, &err), RADM_ERROR_NOT_FINITE);
    CHECK_EQ_STR(err.file, "io_test.exr");
    CHECK_EQ_INT(radm_image_read("io_test.exr", &back, &bw, &bh, &err), RADM_OK);
    CHECK_EQ_INT(bw, w);
    free(back);
    free(img);
}

static void test_png_round_trip(void)
{
    const uint32_t w = 33, h = 17;
    float *img = gradient(w, h);
    radm_error err;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_image_write("io_test.png", img, w, h, 0.5f, &err), RADM_OK);
    float *back = NULL;
    uint32_t bw = 0, bh = 0;
    CHECK_EQ_INT(radm_image_read("io_test.png", &back, &bw, &bh, &err), RADM_OK);
    CHECK_EQ_INT(bw, w);
    CHECK_EQ_INT(bh, h);
    if (back && bw == w && bh == h) {
        double worst = 0.0;
        for (size_t i = 0; i < (size_t)w * h * 3; i++) {
            double want = radm_srgb_encode(img[i] * 0.5f);
            worst = fmax(worst, fabs(back[i] - want));
        }
        CHECK_MSG(worst <= 0.5 / 255.0 + 1e-6, "PNG differs by %.5f from sRGB(0.5 x)", worst);
        /* Row 0 at the top: the green ramp grows downwards. */
        CHECK(back[1] < back[((size_t)(h - 1) * w) * 3 + 1]);
        /* Clamped: 4 * 0.5 = 2 -> 1. */
        CHECK_NEAR(back[((size_t)(h - 1) * w) * 3 + 1], 1.0, 1e-6);
    }
    free(back);
    /* sRGB curve: fixed points and inverse. */
    CHECK_NEAR(radm_srgb_encode(0.5f), 0.735357, 1e-5);
    CHECK_NEAR(radm_srgb_decode(radm_srgb_encode(0.2f)), 0.2, 1e-6);
    free(img);
}

static void test_errors_and_atomicity(void)
{
    float px[3 * 4] = {0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f, 0.7f, 0.8f, 0.9f, 1.0f, 0.0f, 0.5f};
    radm_error err;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_image_write("no-such-dir/x.png", px, 2, 2, 1.0f, &err), RADM_ERROR_IO);
    CHECK_EQ_STR(err.file, "no-such-dir/x.png");
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_image_write("no-such-dir/x.exr", px, 2, 2, 1.0f, &err), RADM_ERROR_IO);
    CHECK(strstr(err.file, "no-such-dir/x.exr") != NULL);
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_image_write("x.tiff", px, 2, 2, 1.0f, &err), RADM_ERROR_INVALID_ARGUMENT);
    CHECK_EQ_INT(radm_image_write("x.png", px, 0, 2, 1.0f, &err), RADM_ERROR_INVALID_ARGUMENT);
    CHECK_EQ_INT(radm_image_format_of("A.EXR"), RADM_IMAGE_EXR);
    CHECK_EQ_INT(radm_image_format_of("a.Png"), RADM_IMAGE_PNG);
    CHECK_EQ_INT(radm_image_format_of("a.jpg"), RADM_IMAGE_UNKNOWN);
    /* Overwriting replaces the file whole and leaves no temporary behind. */
    CHECK_EQ_INT(radm_image_write("atomic.png", px, 2, 2, 1.0f, &err), RADM_OK);
    CHECK_EQ_INT(radm_image_write("atomic.png", px, 1, 4, 1.0f, &err), RADM_OK);
    CHECK_EQ_INT(radm_image_write("atomic.exr", px, 4, 1, 1.0f, &err), RADM_OK);
    CHECK_EQ_INT(count_files("atomic."), 2);
    float *back = NULL;
    uint32_t bw = 0, bh = 0;
    CHECK_EQ_INT(radm_image_read("atomic.png", &back, &bw, &bh, &err), RADM_OK);
    CHECK_EQ_INT(bw, 1);
    CHECK_EQ_INT(bh, 4);
    free(back);
    /* Reading something that is not an image names it. */
    FILE *f = fopen("junk.png", "wb");
    if (f) {
        fputs("not a png", f);
        fclose(f);
    }
    memset(&err, 0, sizeof err);
    CHECK(radm_image_read("junk.png", &back, &bw, &bh, &err) != RADM_OK);
    CHECK_EQ_STR(err.file, "junk.png");
    CHECK(back == NULL);
}

RADM_TESTS(test_exr_round_trip, test_png_round_trip, test_errors_and_atomicity)
