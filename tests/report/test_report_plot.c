/* The plotter (radm/plot.h) writes a PNG of the asked size that OpenImageIO
 * reads back, with the background, the frame and each series' colour where
 * they belong. */
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "radm/image.h"
#include "radm/plot.h"

static int has_color(const float *rgb, uint32_t w, uint32_t h, uint32_t color)
{
    const float r = (float)(color >> 16 & 255) / 255.0f, g = (float)(color >> 8 & 255) / 255.0f,
                b = (float)(color & 255) / 255.0f;
    for (size_t i = 0; i < (size_t)w * h; i++)
        if (fabsf(rgb[i * 3] - r) < 0.01f && fabsf(rgb[i * 3 + 1] - g) < 0.01f &&
            fabsf(rgb[i * 3 + 2] - b) < 0.01f)
            return 1;
    return 0;
}

static void test_scatter_png(void)
{
    const char *path = "report_plot_test.png";
    radm_plot p;
    memset(&p, 0, sizeof p);
    p.width = 640;
    p.height = 480;
    p.title = "error against time";
    p.x_label = "ms per frame";
    p.y_label = "rel. RMS error";
    p.log_x = p.log_y = 1;
    p.series_count = 2;
    p.series[0] = "classical";
    p.series[1] = "bc1";
    p.series_color[0] = 0xD62728;
    p.series_color[1] = 0x1F77B4;
    radm_plot_point pts[4] = {{0.5, 0.1, "k=1", 0}, {1.5, 0.02, "k=3", 0},
                              {0.2, 0.004, "spatial", 1}, {-1.0, 0.1, "dropped", 1}};
    radm_error err;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_plot_scatter(path, &p, pts, 4, &err), RADM_OK);
    float *rgb = NULL;
    uint32_t w = 0, h = 0;
    CHECK_EQ_INT(radm_image_read(path, &rgb, &w, &h, &err), RADM_OK);
    CHECK_EQ_INT(w, 640);
    CHECK_EQ_INT(h, 480);
    if (rgb) {
        /* Corner: background white (PNG bytes / 255, no sRGB decoding). */
        CHECK_NEAR(rgb[0], 1.0, 1e-6);
        CHECK(has_color(rgb, w, h, 0xD62728));
        CHECK(has_color(rgb, w, h, 0x1F77B4));
        CHECK(has_color(rgb, w, h, 0x000000));
    }
    free(rgb);
    unlink(path);
    /* Nothing plottable on log axes: refused, no file. */
    radm_plot_point bad[1] = {{0.0, 1.0, NULL, 0}};
    CHECK_EQ_INT(radm_plot_scatter(path, &p, bad, 1, &err), RADM_ERROR_INVALID_ARGUMENT);
    CHECK(access(path, F_OK) != 0);
}

static void test_text_and_image(void)
{
    radm_canvas c;
    radm_error err;
    CHECK_EQ_INT(radm_canvas_create(&c, 64, 32, 0x000000, &err), RADM_OK);
    int w = radm_canvas_text(&c, 1, 1, "A1", 2, 0xFFFFFF, 0);
    CHECK_EQ_INT(w, radm_canvas_text_width("A1", 2));
    CHECK_EQ_INT(w, 24);
    /* 'A' row 0 is .###. : pixel (1 + 2*1, 1) lit at scale 2, (1, 1) not. */
    CHECK_EQ_INT(c.rgb[(1 * 64 + 3) * 3], 255);
    CHECK_EQ_INT(c.rgb[(1 * 64 + 1) * 3], 0);
    float img[4 * 3] = {1, 1, 1, 0, 0, 0, 0.5f, 0.5f, 0.5f, 2, 2, 2};
    radm_canvas_image(&c, 40, 20, img, 2, 2, 1.0f);
    CHECK_EQ_INT(c.rgb[(20 * 64 + 40) * 3], 255);
    CHECK_EQ_INT(c.rgb[(20 * 64 + 41) * 3], 0);
    CHECK_EQ_INT(c.rgb[(21 * 64 + 40) * 3], 188); /* sRGB of 0.5 */
    CHECK_EQ_INT(c.rgb[(21 * 64 + 41) * 3], 255); /* clamped */
    radm_canvas_free(&c);
    CHECK_EQ_INT(radm_canvas_create(&c, 0, 10, 0, &err), RADM_ERROR_INVALID_ARGUMENT);
}

RADM_TESTS(test_scatter_png, test_text_and_image)
