/* radm_plot.h: a small raster plotter for the report's figures (internal
 * to the tools; not installed): an 8-bit RGB canvas with lines, rectangles,
 * text in a built-in 5 x 7 bitmap font (scaled by an integer factor),
 * float images blitted in (sRGB-encoded, with exposure), and a scatter plot
 * with linear or log axes, ticks, labelled points and a legend, its texts
 * laid out so that none overlaps another or a marker. Saved as
 * PNG through radm_image.h (the canvas's sRGB bytes come out unchanged). */
#ifndef RADM_PLOT_H
#define RADM_PLOT_H

#include <stdint.h>
#include "radm/result.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct radm_canvas {
    uint32_t width, height;
    uint8_t *rgb; /* width * height * 3, row 0 at the top */
} radm_canvas;

/* Allocates a canvas filled with colour bg (0xRRGGBB). */
radm_result radm_canvas_create(radm_canvas *c, uint32_t width, uint32_t height, uint32_t bg, radm_error *err);
void radm_canvas_free(radm_canvas *c);

/* Drawing; everything is clipped to the canvas. Colours are 0xRRGGBB. */
void radm_canvas_pixel(radm_canvas *c, int x, int y, uint32_t color);
void radm_canvas_line(radm_canvas *c, int x0, int y0, int x1, int y1, uint32_t color);
void radm_canvas_rect(radm_canvas *c, int x, int y, int w, int h, uint32_t color); /* filled */
/* Text with its top-left corner at (x, y); scale >= 1; returns its width in
 * pixels. vertical != 0 writes bottom to top (a y-axis label), (x, y) then
 * being the bottom-left. */
int radm_canvas_text(radm_canvas *c, int x, int y, const char *s, int scale, uint32_t color, int vertical);
int radm_canvas_text_width(const char *s, int scale);
/* A linear float RGB image (w x h, row 0 at the top), times exposure,
 * clamped and sRGB-encoded, with its top-left at (x, y). */
void radm_canvas_image(radm_canvas *c, int x, int y, const float *rgb, uint32_t w, uint32_t h, float exposure);
/* Writes the canvas as a PNG (atomic). */
radm_result radm_canvas_write_png(const radm_canvas *c, const char *path, radm_error *err);

typedef struct radm_plot_point {
    double x, y;       /* points with a non-finite or (on a log axis) non-positive
                            coordinate are left out */
    const char *label; /* drawn beside the point; NULL: none */
    int series;        /* index into radm_plot.series */
} radm_plot_point;

#define RADM_PLOT_MAX_SERIES 8

typedef struct radm_plot {
    uint32_t width, height; /* 0: 900 x 640 */
    const char *title;
    const char *x_label, *y_label;
    int log_x, log_y;
    uint32_t series_count;
    const char *series[RADM_PLOT_MAX_SERIES];    /* legend names */
    uint32_t series_color[RADM_PLOT_MAX_SERIES]; /* 0xRRGGBB */
    uint32_t hline_count;                        /* dashed horizontal reference lines (at most 2) */
    double hline[2];                             /* y values, included in the axis range */
    const char *hline_label[2];
} radm_plot;

/* Draws a scatter plot of the points onto a new canvas and writes it to
 * path as PNG. Axis ranges come from the data (log axes snap to decades,
 * with ticks at 1, 2, 5 times each power of ten when few decades are shown).
 * RADM_ERROR_INVALID_ARGUMENT when no point is plottable. */
radm_result radm_plot_scatter(const char *path, const radm_plot *plot, const radm_plot_point *points, uint32_t count,
                              radm_error *err);

/* Where radm_plot_scatter puts things, in canvas pixels (row 0 at the top).
 * Every text (title, axis and tick labels, legend, reference-line labels,
 * point labels, the numbers of points whose label went to the numbered list
 * under the legend, and that list) is placed only where it meets no other
 * text, no marker and no line, inside the frame or wholly outside it: a
 * point label beside its marker where there is room, else up to 64 pixels
 * away with a leader line, else numbered. */
enum { RADM_PLOT_BOX_FRAME, RADM_PLOT_BOX_TEXT, RADM_PLOT_BOX_MARKER };

typedef struct radm_plot_box {
    int x, y, w, h;
    int kind;  /* RADM_PLOT_BOX_* (the frame: its lines' outer edge) */
    int point; /* the point a marker or a text is of; -1: none (legend, axes, titles) */
} radm_plot_box;

/* The layout radm_plot_scatter would draw, without drawing it: the frame
 * first, then the texts, then the markers (legend ones included). Fills
 * boxes[0 .. min(capacity, *box_count)); *box_count: how many there are.
 * Errors as radm_plot_scatter's (no file named). */
radm_result radm_plot_scatter_layout(const radm_plot *plot, const radm_plot_point *points, uint32_t count,
                                     radm_plot_box *boxes, uint32_t capacity, uint32_t *box_count, radm_error *err);

#ifdef __cplusplus
}
#endif
#endif
