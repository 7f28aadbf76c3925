/* figures.c: the paper's two figures in the report: the transfer matrix in
 * storage order, once per ordering (log-scaled: what the reordering does to
 * the blocks BC1 sees), and memory beside speed per method. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "radm_plot.h"
#include "report_internal.h"

#define MATRIX_SIDE    384 /* pixels of the matrix picture */
#define MATRIX_DECADES 6   /* the log scale's span below the largest entry */

/* Black through purple and orange to pale yellow, u in [0, 1]. */
static uint32_t ramp(double u)
{
    static const double stops[5][3] = {{0, 0, 0}, {60, 15, 110}, {190, 50, 90}, {250, 150, 40}, {252, 250, 190}};
    u = u < 0 ? 0 : u > 1 ? 1 : u;
    const double f = u * 4.0;
    const int i = f >= 4.0 ? 3 : (int)f;
    const double t = f - i;
    uint32_t col = 0;
    for (int k = 0; k < 3; k++) col = (col << 8) | (uint32_t)lrint(stops[i][k] + t * (stops[i + 1][k] - stops[i][k]));
    return col;
}

radm_result radm_report_matrix_figure(const char *path, const char *title, const float *const *T, int channels,
                                      uint32_t m, const uint32_t *row_of_storage, radm_report_matrix_stats *stats,
                                      radm_error *err)
{
    memset(stats, 0, sizeof *stats);
    if (m == 0) return RADM_OK;
    const uint32_t side = m < MATRIX_SIDE ? m : MATRIX_SIDE;
    float *cell = calloc((size_t)side * side, sizeof *cell);
    if (!cell) return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, path, "report", UINT64_MAX, "out of memory");
    /* each pixel: the largest channel mean of the entries it covers; the
     * neighbour measure: mean |log10 a - log10 b| of horizontally adjacent
     * non-zero entries, in storage order (what a 4 x 4 block shares) */
    double vmax = 0.0, jump = 0.0;
    uint64_t pairs = 0;
    for (uint32_t s = 0; s < m; s++) {
        const size_t row = (size_t)row_of_storage[s] * m;
        const uint32_t py = (uint32_t)((uint64_t)s * side / m);
        double prev = 0.0;
        for (uint32_t u = 0; u < m; u++) {
            double v = 0.0;
            for (int c = 0; c < channels; c++) v += T[c][row + row_of_storage[u]];
            v /= channels;
            const uint32_t px = (uint32_t)((uint64_t)u * side / m);
            float *p = &cell[(size_t)py * side + px];
            if (v > *p) *p = (float)v;
            if (v > vmax) vmax = v;
            if (v > 0.0 && prev > 0.0) {
                jump += fabs(log10(v) - log10(prev));
                pairs++;
            }
            prev = v;
        }
    }
    stats->neighbour_decades = pairs ? jump / (double)pairs : 0.0;
    stats->vmax = vmax;
    /* a small matrix is drawn with square cells of several pixels */
    const uint32_t scale = MATRIX_SIDE / side ? MATRIX_SIDE / side : 1, px_side = side * scale;
    const int tw = radm_canvas_text_width(title, 1), margin = 24;
    const int w = (int)px_side > tw ? (int)px_side + 16 : tw + 16, h = (int)px_side + margin + 8;
    radm_canvas c;
    radm_result r = radm_canvas_create(&c, (uint32_t)w, (uint32_t)h, 0xFFFFFF, err);
    if (r != RADM_OK) {
        free(cell);
        return r;
    }
    radm_canvas_text(&c, 8, 6, title, 1, 0x202020, 0);
    const double lmax = vmax > 0.0 ? log10(vmax) : 0.0;
    for (uint32_t y = 0; y < side; y++)
        for (uint32_t x = 0; x < side; x++) {
            const double v = cell[(size_t)y * side + x];
            const double u = v > 0.0 ? 1.0 + (log10(v) - lmax) / MATRIX_DECADES : 0.0;
            radm_canvas_rect(&c, 8 + (int)(x * scale), margin + (int)(y * scale), (int)scale, (int)scale,
                             v > 0.0 ? ramp(0.05 + 0.95 * u) : 0x000000);
        }
    r = radm_canvas_write_png(&c, path, err);
    radm_canvas_free(&c);
    free(cell);
    return r;
}

/* One panel of horizontal bars: value per row, the longest bar the largest
 * value; the numbers written at the bars' ends. */
static void bar_panel(radm_canvas *c, int x0, int y0, int width, const char *title, const char *const *labels,
                      const double *values, int count, const char *unit, uint32_t color)
{
    double vmax = 0.0;
    for (int i = 0; i < count; i++) vmax = values[i] > vmax ? values[i] : vmax;
    radm_canvas_text(c, x0, y0, title, 1, 0x202020, 0);
    const int label_w = 8 * 20, bar_h = 14, gap = 8, room = width - label_w - 90;
    for (int i = 0; i < count; i++) {
        const int y = y0 + 20 + i * (bar_h + gap);
        radm_canvas_text(c, x0, y + 3, labels[i], 1, 0x202020, 0);
        const int len = vmax > 0.0 ? (int)lrint(room * values[i] / vmax) : 0;
        radm_canvas_rect(c, x0 + label_w, y, len > 1 ? len : 1, bar_h, color);
        char num[48];
        snprintf(num, sizeof num,
                 values[i] >= 100 ? "%.0f %s"
                 : values[i] >= 1 ? "%.2f %s"
                                  : "%.3f %s",
                 values[i], unit);
        radm_canvas_text(c, x0 + label_w + (len > 1 ? len : 1) + 6, y + 3, num, 1, 0x202020, 0);
    }
}

radm_result radm_report_memory_speed_figure(const char *path, const radm_report *rep, radm_error *err)
{
    /* the CPU rows of one of each method at three bounces, BC1 in every order */
    const char *labels[16];
    double mib[16], ms[16];
    char names[16][40];
    int count = 0;
    for (size_t i = 0; i < rep->row_count && count < 16; i++) {
        const radm_report_row *r = &rep->rows[i];
        if (strcmp(r->backend, "cpu") != 0 || r->bounces != 3) continue;
        if (strcmp(r->method, "bc1") == 0 && strcmp(r->sparse, "auto") != 0) continue;
        if (strcmp(r->method, "bc1") == 0)
            snprintf(names[count], sizeof names[count], "BC1, %s order", r->order);
        else
            snprintf(names[count], sizeof names[count], "%s", r->method);
        labels[count] = names[count];
        mib[count] = (double)r->bytes / 1048576.0;
        ms[count] = r->ms_per_frame;
        count++;
    }
    const int bar_rows = count ? count : 1, panel_w = 480;
    const int h = 20 + 20 + bar_rows * 22 + 16;
    radm_canvas c;
    radm_result r = radm_canvas_create(&c, 2 * panel_w + 24, (uint32_t)h, 0xFFFFFF, err);
    if (r != RADM_OK) return r;
    bar_panel(&c, 8, 8, panel_w, "matrix data a frame reads (3 bounces)", labels, mib, count, "MiB", 0x4878C0);
    bar_panel(&c, panel_w + 16, 8, panel_w, "CPU time per frame (3 bounces)", labels, ms, count, "ms", 0xD07030);
    r = radm_canvas_write_png(&c, path, err);
    radm_canvas_free(&c);
    return r;
}
