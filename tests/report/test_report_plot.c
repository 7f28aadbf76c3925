/* The plotter (radm_plot.h) writes a PNG of the asked size that OpenImageIO
 * reads back, with the background, the frame and each series' colour where
 * they belong; on crowded plots no text it places overlaps another text or a
 * marker, or crosses the frame. */
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "radm_image.h"
#include "radm_plot.h"

static int has_color(const float *rgb, uint32_t w, uint32_t h, uint32_t color)
{
    const float r = (float)(color >> 16 & 255) / 255.0f, g = (float)(color >> 8 & 255) / 255.0f,
                b = (float)(color & 255) / 255.0f;
    for (size_t i = 0; i < (size_t)w * h; i++)
        if (fabsf(rgb[i * 3] - r) < 0.01f && fabsf(rgb[i * 3 + 1] - g) < 0.01f && fabsf(rgb[i * 3 + 2] - b) < 0.01f)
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
    radm_plot_point pts[4] = {
        {0.5, 0.1, "k=1", 0}, {1.5, 0.02, "k=3", 0}, {0.2, 0.004, "spatial", 1}, {-1.0, 0.1, "dropped", 1}};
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

static int boxes_meet(const radm_plot_box *a, const radm_plot_box *b)
{
    return a->x < b->x + b->w && b->x < a->x + a->w && a->y < b->y + b->h && b->y < a->y + a->h;
}

/* The layout of p: texts apart from each other and from the markers, each
 * inside the canvas and inside the frame or clear of it; with all_shown,
 * every labelled point has a text (beside it, or its number and the list's). */
static void check_layout(const radm_plot *p, const radm_plot_point *pts, uint32_t n, int all_shown)
{
    const uint32_t cap = 8192;
    radm_plot_box *box = malloc(cap * sizeof *box);
    uint32_t count = 0;
    radm_error err;
    memset(&err, 0, sizeof err);
    CHECK(box != NULL);
    if (!box) return;
    CHECK_EQ_INT(radm_plot_scatter_layout(p, pts, n, box, cap, &count, &err), RADM_OK);
    CHECK(count > 1 && count <= cap);
    if (count < 2 || count > cap) {
        free(box);
        return;
    }
    CHECK_EQ_INT(box[0].kind, RADM_PLOT_BOX_FRAME);
    const radm_plot_box *frame = &box[0];
    const radm_plot_box inner = {frame->x + 1, frame->y + 1, frame->w - 2, frame->h - 2, 0, -1};
    int overlaps = 0, crossings = 0, off_canvas = 0;
    for (uint32_t i = 1; i < count; i++) {
        const radm_plot_box *t = &box[i];
        if (t->kind != RADM_PLOT_BOX_TEXT) continue;
        for (uint32_t j = 1; j < count; j++)
            if (j != i && (j > i || box[j].kind != RADM_PLOT_BOX_TEXT) && boxes_meet(t, &box[j])) {
                if (overlaps++ < 5)
                    fprintf(stderr, "text %d,%d %dx%d meets box %d,%d %dx%d\n", t->x, t->y, t->w, t->h, box[j].x,
                            box[j].y, box[j].w, box[j].h);
            }
        const int inside =
            t->x >= inner.x && t->y >= inner.y && t->x + t->w <= inner.x + inner.w && t->y + t->h <= inner.y + inner.h;
        crossings += !inside && boxes_meet(t, frame);
        off_canvas += t->x < 0 || t->y < 0 || t->x + t->w > (int)p->width || t->y + t->h > (int)p->height;
    }
    CHECK_EQ_INT(overlaps, 0);
    CHECK_EQ_INT(crossings, 0);
    CHECK_EQ_INT(off_canvas, 0);
    for (uint32_t k = 0; all_shown && k < n; k++) {
        int shown = !pts[k].label;
        for (uint32_t i = 1; i < count && !shown; i++)
            shown = box[i].kind == RADM_PLOT_BOX_TEXT && box[i].point == (int)k;
        CHECK_MSG(shown, "point %u (%s) has no label", k, pts[k].label);
    }
    free(box);
}

static void crowded_plot(radm_plot *p)
{
    static const char *const names[6] = {"classical CPU",   "classical GL",  "float32 T CPU",
                                         "8-bit log T CPU", "BC1 .radm CPU", "BC1 .radm GL"};
    memset(p, 0, sizeof *p);
    p->width = 1200;
    p->height = 700;
    p->title = "radiosity error against the exact solution vs time per frame";
    p->x_label = "ms per frame (median)";
    p->y_label = "rel. RMS error vs exact";
    p->log_x = p->log_y = 1;
    p->series_count = 6;
    for (int s = 0; s < 6; s++) {
        p->series[s] = names[s];
        p->series_color[s] = 0x202020u * (uint32_t)(s + 1);
    }
    p->hline_count = 2;
    p->hline[0] = 0.0104;
    p->hline[1] = 0.0109;
    p->hline_label[0] = "floor: the exact patch solution rendered";
    p->hline_label[1] = "the reference's own noise (surfaces)";
}

/* The error against time of a whole report (300 patches, every order, GL):
 * two clusters of a dozen markers, several on top of each other. */
static const radm_plot_point report_rows[] = {
    {0.068018, 0.0243134, "sp+s 3", 4},
    {0.708881, 0.0249355, "sp+s 3", 5},
    {0.002364, 0.0237978, "float32 3", 2},
    {0.011272, 0.0239791, "log8 3", 3},
    {0.036229, 0.0744341, "k=1", 0},
    {0.075343, 0.0420926, "k=2", 0},
    {0.107874, 0.0237978, "k=3", 0},
    {0.945858, 0.0744341, "k=1", 1},
    {1.88131, 0.0420926, "k=2", 1},
    {3.32729, 0.0237978, "k=3", 1},
    {0.016511, 0.0243134, "sp 3", 4},
    {0.747714, 0.0249355, "sp 3", 5},
    {0.016712, 0.0290201, "no+s 3", 4},
    {0.833642, 0.0292683, "no+s 3", 5},
    {0.01618, 0.0290201, "no 3", 4},
    {0.757582, 0.0292683, "no 3", 5},
    {0.01626, 0.0237395, "si+s 3", 4},
    {0.901024, 0.0246229, "si+s 3", 5},
    {0.019597, 0.0237395, "si 3", 4},
    {0.99902, 0.0246229, "si 3", 5},
    {0.02059, 0.0128584, "sp+s inf", 4},
    {0.926753, 0.012675, "sp+s inf", 5},
    {0.002695, 2.50222e-08, "float32 inf", 2},
    {0.013616, 0.000676219, "log8 inf", 3},
    {0.02065, 0.0128584, "sp inf", 4},
    {0.984743, 0.012675, "sp inf", 5},
    {0.020508, 0.0170237, "no+s inf", 4},
    {0.688312, 0.0171022, "no+s inf", 5},
    {0.016431, 0.0170237, "no inf", 4},
    {0.93619, 0.0171022, "no inf", 5},
    {0.019588, 0.00742664, "si+s inf", 4},
    {1.02811, 0.00741481, "si+s inf", 5},
    {0.016422, 0.00742664, "si inf", 4},
    {0.848304, 0.00741481, "si inf", 5},
};

/* Crowded plots: a whole report's points with reference lines through a
 * cluster (every label shown); markers a few pixels apart in a grid, and on
 * the frame's edges; hundreds of markers on top of each other; a small canvas
 * without a legend (no room for the numbered list). Where room runs out,
 * labels are left out, never overlapped. */
static void test_labels_apart(void)
{
    static const char *const labels[12] = {"sp+s 3",   "sp 3",   "no+s 3",   "no 3",   "si+s 3",   "si 3",
                                           "sp+s inf", "sp inf", "no+s inf", "no inf", "si+s inf", "si inf"};
    radm_plot p;
    crowded_plot(&p);
    check_layout(&p, report_rows, sizeof report_rows / sizeof report_rows[0], 1);
    enum { N = 60 };
    radm_plot_point pts[N];
    for (int i = 0; i < N; i++) {
        /* two grids of 24 (the CPU and GL rows), and 12 on the left and right edges */
        const int c = i / 24, k = i % 24;
        pts[i].x = c < 2 ? (c ? 1.0 : 0.015) * (1.0 + 0.1 * (k % 6)) : (k % 2 ? 0.001 : 10.0);
        pts[i].y = c < 2 ? 0.01 * (1.0 + 0.15 * (k / 6)) : pow(10.0, -8.0 + k / 2);
        pts[i].label = labels[k % 12];
        pts[i].series = c < 2 ? 4 + c : k % 4;
    }
    check_layout(&p, pts, N, 0);
    enum { M = 120 };
    radm_plot_point *many = malloc(M * sizeof *many);
    CHECK(many != NULL);
    for (int i = 0; many && i < M; i++) {
        many[i].x = 0.5 * (1.0 + 0.001 * i);
        many[i].y = 0.01 * (1.0 + 0.0005 * (i % 7));
        many[i].label = labels[i % 12];
        many[i].series = i % 6;
    }
    if (many) check_layout(&p, many, M, 0);
    free(many);
    p.width = 320;
    p.height = 240;
    p.series_count = 0;
    p.title = "error vs time";
    check_layout(&p, pts, N, 0);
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

RADM_TESTS(test_scatter_png, test_labels_apart, test_text_and_image)
