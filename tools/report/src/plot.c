/* plot.c: the report's raster plotter (radm/plot.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "font.h"
#include "radm/image.h"
#include "radm/plot.h"

radm_result radm_canvas_create(radm_canvas *c, uint32_t width, uint32_t height, uint32_t bg,
                               radm_error *err)
{
    memset(c, 0, sizeof *c);
    if (width == 0 || height == 0 || width > 16384 || height > 16384)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "canvas", UINT64_MAX,
                              "canvas size %u x %u out of range", width, height);
    c->rgb = malloc((size_t)width * height * 3);
    if (!c->rgb)
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "canvas", UINT64_MAX,
                              "out of memory for a %u x %u canvas", width, height);
    c->width = width;
    c->height = height;
    radm_canvas_rect(c, 0, 0, (int)width, (int)height, bg);
    return RADM_OK;
}

void radm_canvas_free(radm_canvas *c)
{
    free(c->rgb);
    memset(c, 0, sizeof *c);
}

void radm_canvas_pixel(radm_canvas *c, int x, int y, uint32_t color)
{
    if (x < 0 || y < 0 || (uint32_t)x >= c->width || (uint32_t)y >= c->height)
        return;
    uint8_t *p = c->rgb + ((size_t)y * c->width + (size_t)x) * 3;
    p[0] = (uint8_t)(color >> 16);
    p[1] = (uint8_t)(color >> 8);
    p[2] = (uint8_t)color;
}

void radm_canvas_line(radm_canvas *c, int x0, int y0, int x1, int y1, uint32_t color)
{
    /* Bresenham. */
    int dx = abs(x1 - x0), sx = x0 < x1 ? 1 : -1;
    int dy = -abs(y1 - y0), sy = y0 < y1 ? 1 : -1;
    int e = dx + dy;
    for (;;) {
        radm_canvas_pixel(c, x0, y0, color);
        if (x0 == x1 && y0 == y1)
            break;
        int e2 = 2 * e;
        if (e2 >= dy) {
            e += dy;
            x0 += sx;
        }
        if (e2 <= dx) {
            e += dx;
            y0 += sy;
        }
    }
}

void radm_canvas_rect(radm_canvas *c, int x, int y, int w, int h, uint32_t color)
{
    for (int j = y; j < y + h; j++)
        for (int i = x; i < x + w; i++)
            radm_canvas_pixel(c, i, j, color);
}

int radm_canvas_text_width(const char *s, int scale)
{
    return (int)strlen(s) * (RADM_FONT_W + 1) * scale;
}

int radm_canvas_text(radm_canvas *c, int x, int y, const char *s, int scale, uint32_t color,
                     int vertical)
{
    int pen = 0;
    for (const char *q = s; *q; q++) {
        const unsigned char *g = radm_font_glyph((unsigned char)*q);
        for (int row = 0; row < RADM_FONT_H; row++)
            for (int col = 0; col < RADM_FONT_W; col++) {
                if (!(g[row] & (0x10 >> col)))
                    continue;
                for (int a = 0; a < scale; a++)
                    for (int b = 0; b < scale; b++) {
                        int u = pen + col * scale + a, v = row * scale + b;
                        if (vertical)
                            radm_canvas_pixel(c, x + v, y - u, color);
                        else
                            radm_canvas_pixel(c, x + u, y + v, color);
                    }
            }
        pen += (RADM_FONT_W + 1) * scale;
    }
    return pen;
}

void radm_canvas_image(radm_canvas *c, int x, int y, const float *rgb, uint32_t w, uint32_t h,
                       float exposure)
{
    for (uint32_t j = 0; j < h; j++)
        for (uint32_t i = 0; i < w; i++) {
            uint32_t col = 0;
            for (int k = 0; k < 3; k++) {
                float v = rgb[((size_t)j * w + i) * 3 + (size_t)k] * exposure;
                if (!(v > 0.0f))
                    v = 0.0f;
                if (v > 1.0f)
                    v = 1.0f;
                uint32_t q = (uint32_t)lrintf(radm_srgb_encode(v) * 255.0f);
                col = (col << 8) | (q > 255 ? 255 : q);
            }
            radm_canvas_pixel(c, x + (int)i, y + (int)j, col);
        }
}

radm_result radm_canvas_write_png(const radm_canvas *c, const char *path, radm_error *err)
{
    /* radm_image_write_png sRGB-encodes linear floats: hand it the linear
     * values of the canvas bytes so they come out as they are. */
    const size_t n = (size_t)c->width * c->height * 3;
    float *lin = malloc(n * sizeof(float));
    if (!lin)
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, path, "plot", UINT64_MAX,
                              "out of memory");
    float table[256];
    for (int i = 0; i < 256; i++)
        table[i] = radm_srgb_decode((float)i / 255.0f);
    for (size_t i = 0; i < n; i++)
        lin[i] = table[c->rgb[i]];
    radm_result r = radm_image_write_png(path, lin, c->width, c->height, 1.0f, err);
    free(lin);
    return r;
}

/* ---- scatter plot --------------------------------------------------------- */

typedef struct axis {
    double lo, hi; /* in plot units (log10 of the value on a log axis) */
    int log;
} axis;

static double to_unit(const axis *a, double v)
{
    return a->log ? log10(v) : v;
}

static int usable(const axis *a, double v)
{
    return isfinite(v) && (!a->log || v > 0.0);
}

/* Range of the data, padded; log axes snap outward to whole decades. */
static void fit_axis(axis *a, double lo, double hi)
{
    if (a->log) {
        lo = floor(log10(lo) + 1e-9);
        hi = ceil(log10(hi) - 1e-9);
        if (hi <= lo)
            hi = lo + 1.0;
    } else {
        double pad = (hi - lo) * 0.08;
        if (!(pad > 0.0))
            pad = fabs(hi) > 0.0 ? fabs(hi) * 0.1 : 1.0;
        lo -= pad;
        hi += pad;
        if (lo > 0.0 && lo < pad * 3.0)
            lo = 0.0;
    }
    a->lo = lo;
    a->hi = hi;
}

/* "0.01", "20", "5e5", "1e-6": short tick labels. */
static void tick_label(char *buf, size_t size, double v)
{
    if (v != 0.0 && (fabs(v) < 1e-3 || fabs(v) >= 1e5)) {
        int e = (int)floor(log10(fabs(v)) + 1e-9);
        double mant = v / pow(10.0, e);
        snprintf(buf, size, "%.0fe%d", mant, e);
    } else {
        snprintf(buf, size, "%g", v);
    }
}

/* Tick values (in data units) of an axis into t[], returns the count. */
static int ticks(const axis *a, double *t, int max)
{
    int n = 0;
    if (a->log) {
        const double decades = a->hi - a->lo;
        for (double e = a->lo; e <= a->hi + 1e-9 && n < max; e += 1.0) {
            t[n++] = pow(10.0, e);
            if (decades <= 3.0 && e < a->hi - 1e-9) {
                if (n < max)
                    t[n++] = 2.0 * pow(10.0, e);
                if (n < max)
                    t[n++] = 5.0 * pow(10.0, e);
            }
        }
        return n;
    }
    double span = a->hi - a->lo, raw = span / 6.0, mag = pow(10.0, floor(log10(raw)));
    double step = raw / mag < 1.5 ? mag : raw / mag < 3.5 ? 2.0 * mag : raw / mag < 7.5 ? 5.0 * mag
                                                                                       : 10.0 * mag;
    for (double v = ceil(a->lo / step) * step; v <= a->hi + 1e-9 * span && n < max; v += step)
        t[n++] = fabs(v) < 1e-12 * span ? 0.0 : v;
    return n;
}

static void marker(radm_canvas *c, int x, int y, int series, uint32_t color)
{
    /* Shape by series (colour-blind friendly with the colour): square,
     * diamond, triangle, cross, repeating. */
    switch (series % 4) {
    case 0:
        radm_canvas_rect(c, x - 4, y - 4, 9, 9, color);
        break;
    case 1:
        for (int j = -5; j <= 5; j++)
            for (int i = -5 + abs(j); i <= 5 - abs(j); i++)
                radm_canvas_pixel(c, x + i, y + j, color);
        break;
    case 2:
        for (int j = 0; j <= 9; j++)
            for (int i = -j / 2; i <= j / 2; i++)
                radm_canvas_pixel(c, x + i, y - 5 + j, color);
        break;
    default:
        for (int d = -5; d <= 5; d++)
            for (int w = -1; w <= 1; w++) {
                radm_canvas_pixel(c, x + d, y + d + w, color);
                radm_canvas_pixel(c, x + d, y - d + w, color);
            }
        break;
    }
}

radm_result radm_plot_scatter(const char *path, const radm_plot *plot,
                              const radm_plot_point *points, uint32_t count, radm_error *err)
{
    const uint32_t W = plot->width ? plot->width : 900, H = plot->height ? plot->height : 640;
    axis ax = {0, 0, plot->log_x}, ay = {0, 0, plot->log_y};
    double xlo = INFINITY, xhi = -INFINITY, ylo = INFINITY, yhi = -INFINITY;
    uint32_t shown = 0;
    for (uint32_t i = 0; i < count; i++) {
        if (!usable(&ax, points[i].x) || !usable(&ay, points[i].y))
            continue;
        xlo = fmin(xlo, points[i].x);
        xhi = fmax(xhi, points[i].x);
        ylo = fmin(ylo, points[i].y);
        yhi = fmax(yhi, points[i].y);
        shown++;
    }
    if (shown == 0)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, path, "plot", UINT64_MAX,
                              "no plottable point among %u", count);
    for (uint32_t h = 0; h < plot->hline_count && h < 2; h++)
        if (usable(&ay, plot->hline[h])) {
            ylo = fmin(ylo, plot->hline[h]);
            yhi = fmax(yhi, plot->hline[h]);
        }
    fit_axis(&ax, xlo, xhi);
    fit_axis(&ay, ylo, yhi);

    radm_canvas c;
    radm_result r = radm_canvas_create(&c, W, H, 0xFFFFFF, err);
    if (r != RADM_OK)
        return r;
    /* The legend sits right of the frame, so it never hides a point. */
    int legend_w = 0;
    for (uint32_t s = 0; s < plot->series_count; s++) {
        int w = radm_canvas_text_width(plot->series[s], 2);
        legend_w = w > legend_w ? w : legend_w;
    }
    const int left = 110, right = plot->series_count ? legend_w + 56 : 30, top = 56, bottom = 84;
    const int pw = (int)W - left - right, ph = (int)H - top - bottom;
    if (pw < 50 || ph < 50) {
        radm_canvas_free(&c);
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, path, "plot", UINT64_MAX,
                              "plot size %u x %u too small", W, H);
    }
#define PX(v) (left + (int)lround((to_unit(&ax, (v)) - ax.lo) / (ax.hi - ax.lo) * pw))
#define PY(v) (top + ph - (int)lround((to_unit(&ay, (v)) - ay.lo) / (ay.hi - ay.lo) * ph))
    /* Grid and ticks. */
    double t[64];
    char buf[32];
    int nt = ticks(&ax, t, 64);
    for (int i = 0; i < nt; i++) {
        int x = PX(t[i]);
        radm_canvas_line(&c, x, top, x, top + ph, 0xE4E4E4);
        radm_canvas_line(&c, x, top + ph, x, top + ph + 6, 0x000000);
        tick_label(buf, sizeof buf, t[i]);
        radm_canvas_text(&c, x - radm_canvas_text_width(buf, 2) / 2, top + ph + 12, buf, 2, 0x000000, 0);
    }
    nt = ticks(&ay, t, 64);
    for (int i = 0; i < nt; i++) {
        int y = PY(t[i]);
        radm_canvas_line(&c, left, y, left + pw, y, 0xE4E4E4);
        radm_canvas_line(&c, left - 6, y, left, y, 0x000000);
        tick_label(buf, sizeof buf, t[i]);
        radm_canvas_text(&c, left - 10 - radm_canvas_text_width(buf, 2), y - 7, buf, 2, 0x000000, 0);
    }
    /* Frame. */
    radm_canvas_line(&c, left, top, left + pw, top, 0x000000);
    radm_canvas_line(&c, left, top + ph, left + pw, top + ph, 0x000000);
    radm_canvas_line(&c, left, top, left, top + ph, 0x000000);
    radm_canvas_line(&c, left + pw, top, left + pw, top + ph, 0x000000);
    /* Titles. */
    if (plot->title)
        radm_canvas_text(&c, left + (pw - radm_canvas_text_width(plot->title, 2)) / 2, 18,
                         plot->title, 2, 0x000000, 0);
    if (plot->x_label)
        radm_canvas_text(&c, left + (pw - radm_canvas_text_width(plot->x_label, 2)) / 2,
                         (int)H - 34, plot->x_label, 2, 0x000000, 0);
    if (plot->y_label)
        radm_canvas_text(&c, 14, top + (ph + radm_canvas_text_width(plot->y_label, 2)) / 2,
                         plot->y_label, 2, 0x000000, 1);
    /* Reference lines (part of the y range): dashed grey, labelled at the left end. */
    for (uint32_t h = 0; h < plot->hline_count && h < 2; h++) {
        const double v = plot->hline[h];
        if (!usable(&ay, v))
            continue;
        const int y = PY(v);
        for (int x = left; x < left + pw; x += 10)
            radm_canvas_line(&c, x, y, x + 5 < left + pw ? x + 5 : left + pw, y, 0x808080);
        if (plot->hline_label[h])
            radm_canvas_text(&c, left + 6, y - 10, plot->hline_label[h], 1, 0x606060, 0);
    }
    /* Points, then their labels (so a label is never hidden by a marker). */
    for (uint32_t i = 0; i < count; i++) {
        const radm_plot_point *p = &points[i];
        if (!usable(&ax, p->x) || !usable(&ay, p->y))
            continue;
        uint32_t col = p->series >= 0 && (uint32_t)p->series < plot->series_count
                           ? plot->series_color[p->series] : 0x000000;
        marker(&c, PX(p->x), PY(p->y), p->series, col);
    }
    /* Labels step down past the ones already placed, so close points stay readable. */
    int(*boxes)[4] = malloc(sizeof *boxes * (count ? count : 1));
    uint32_t placed = 0;
    for (uint32_t i = 0; i < count && boxes; i++) {
        const radm_plot_point *p = &points[i];
        if (!p->label || !usable(&ax, p->x) || !usable(&ay, p->y))
            continue;
        const int tw = radm_canvas_text_width(p->label, 1), th = RADM_FONT_H + 2;
        int x = PX(p->x) + 8, y = PY(p->y) - 3;
        if (x + tw > left + pw)
            x = PX(p->x) - 8 - tw;
        for (int tries = 0; tries < 12; tries++) {
            int hit = 0;
            for (uint32_t b = 0; b < placed && !hit; b++)
                hit = x < boxes[b][0] + boxes[b][2] && boxes[b][0] < x + tw && y < boxes[b][1] + boxes[b][3] &&
                      boxes[b][1] < y + th;
            if (!hit)
                break;
            y += th;
        }
        boxes[placed][0] = x;
        boxes[placed][1] = y;
        boxes[placed][2] = tw;
        boxes[placed][3] = th;
        placed++;
        radm_canvas_text(&c, x, y, p->label, 1, 0x303030, 0);
    }
    free(boxes);
    /* Legend, right of the frame. */
    for (uint32_t s = 0; s < plot->series_count; s++) {
        const int lx = left + pw + 16, ly = top + 4 + (int)s * 22;
        marker(&c, lx + 6, ly + 7, (int)s, plot->series_color[s]);
        radm_canvas_text(&c, lx + 20, ly, plot->series[s], 2, 0x000000, 0);
    }
#undef PX
#undef PY
    r = radm_canvas_write_png(&c, path, err);
    radm_canvas_free(&c);
    return r;
}
