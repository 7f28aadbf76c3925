/* plot.c: the report's raster plotter (radm_plot.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "font.h"
#include "radm_image.h"
#include "radm_plot.h"

radm_result radm_canvas_create(radm_canvas *c, uint32_t width, uint32_t height, uint32_t bg, radm_error *err)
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
    if (x < 0 || y < 0 || (uint32_t)x >= c->width || (uint32_t)y >= c->height) return;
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
        if (x0 == x1 && y0 == y1) break;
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
        for (int i = x; i < x + w; i++) radm_canvas_pixel(c, i, j, color);
}

int radm_canvas_text_width(const char *s, int scale) { return (int)strlen(s) * (RADM_FONT_W + 1) * scale; }

int radm_canvas_text(radm_canvas *c, int x, int y, const char *s, int scale, uint32_t color, int vertical)
{
    int pen = 0;
    for (const char *q = s; *q; q++) {
        const unsigned char *g = radm_font_glyph((unsigned char)*q);
        for (int row = 0; row < RADM_FONT_H; row++)
            for (int col = 0; col < RADM_FONT_W; col++) {
                if (!(g[row] & (0x10 >> col))) continue;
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

void radm_canvas_image(radm_canvas *c, int x, int y, const float *rgb, uint32_t w, uint32_t h, float exposure)
{
    for (uint32_t j = 0; j < h; j++)
        for (uint32_t i = 0; i < w; i++) {
            uint32_t col = 0;
            for (int k = 0; k < 3; k++) {
                float v = rgb[((size_t)j * w + i) * 3 + (size_t)k] * exposure;
                if (!(v > 0.0f)) v = 0.0f;
                if (v > 1.0f) v = 1.0f;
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
    if (!lin) return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, path, "plot", UINT64_MAX, "out of memory");
    float table[256];
    for (int i = 0; i < 256; i++) table[i] = radm_srgb_decode((float)i / 255.0f);
    for (size_t i = 0; i < n; i++) lin[i] = table[c->rgb[i]];
    radm_result r = radm_image_write_png(path, lin, c->width, c->height, 1.0f, err);
    free(lin);
    return r;
}

/* ---- scatter plot --------------------------------------------------------- */

typedef struct axis {
    double lo, hi; /* in plot units (log10 of the value on a log axis) */
    int log;
} axis;

static double to_unit(const axis *a, double v) { return a->log ? log10(v) : v; }

static int usable(const axis *a, double v) { return isfinite(v) && (!a->log || v > 0.0); }

/* Range of the data, padded; log axes snap outward to whole decades. */
static void fit_axis(axis *a, double lo, double hi)
{
    if (a->log) {
        lo = floor(log10(lo) + 1e-9);
        hi = ceil(log10(hi) - 1e-9);
        if (hi <= lo) hi = lo + 1.0;
    } else {
        double pad = (hi - lo) * 0.08;
        if (!(pad > 0.0)) pad = fabs(hi) > 0.0 ? fabs(hi) * 0.1 : 1.0;
        lo -= pad;
        hi += pad;
        if (lo > 0.0 && lo < pad * 3.0) lo = 0.0;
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
                if (n < max) t[n++] = 2.0 * pow(10.0, e);
                if (n < max) t[n++] = 5.0 * pow(10.0, e);
            }
        }
        return n;
    }
    double span = a->hi - a->lo, raw = span / 6.0, mag = pow(10.0, floor(log10(raw)));
    double step = raw / mag < 1.5 ? mag : raw / mag < 3.5 ? 2.0 * mag : raw / mag < 7.5 ? 5.0 * mag : 10.0 * mag;
    for (double v = ceil(a->lo / step) * step; v <= a->hi + 1e-9 * span && n < max; v += step)
        t[n++] = fabs(v) < 1e-12 * span ? 0.0 : v;
    return n;
}

static void marker(radm_canvas *c, int x, int y, int series, uint32_t color)
{
    /* Shape by series (colour-blind friendly with the colour): square,
     * diamond, triangle, cross, repeating. */
    switch (series % 4) {
    case 0: radm_canvas_rect(c, x - 4, y - 4, 9, 9, color); break;
    case 1:
        for (int j = -5; j <= 5; j++)
            for (int i = -5 + abs(j); i <= 5 - abs(j); i++) radm_canvas_pixel(c, x + i, y + j, color);
        break;
    case 2:
        for (int j = 0; j <= 9; j++)
            for (int i = -j / 2; i <= j / 2; i++) radm_canvas_pixel(c, x + i, y - 5 + j, color);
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

/* ---- scatter layout: where each text and marker goes ----------------------- */

/* Every text is placed only where it touches nothing already placed (texts,
 * markers, the reference lines, leader lines) and stays on its side of the
 * frame, so no two labels can overlap. A point label goes to the nearest free
 * spot beside its marker that is nearer to it than to any other marker (so
 * it names the right one); failing that, anywhere within LABEL_FAR with a
 * leader line back to the point that crosses no text, leader or other
 * marker; failing that, the point gets a number the same way, and its label
 * a line in a numbered list under the legend; with no room for that either,
 * the label is left out. The most crowded points choose first. */
#define MARK_RX     5 /* a marker's reach around its point (the cross, the largest shape) */
#define MARK_RY     6
#define TEXT_PAD    2   /* free pixels kept around every text */
#define LABEL_NEAR  4.0 /* a label this close to its marker needs no leader */
#define LABEL_FAR   64  /* how far a label may go from its marker */
#define LABEL_STEP  2   /* the grid of candidate positions, in pixels */
#define LABEL_CROWD 40  /* markers this close count as a point's crowd */
#define MAX_TICKS   64
#define TEXT_FIXED  (3 + RADM_PLOT_MAX_SERIES + 2 * MAX_TICKS + 2) /* texts besides the points' */

typedef struct text_item {
    radm_plot_box box; /* the pixels it covers */
    const char *s;     /* NULL: own */
    char own[32];
    int scale, vertical;
    uint32_t color;
    int leader; /* a line (x0, y0) - (x1, y1) from near the point to the label */
    int x0, y0, x1, y1;
} text_item;

typedef struct mark_item {
    radm_plot_box box;
    int x, y, series;
    uint32_t color;
    int crowd; /* markers within LABEL_CROWD, itself included */
    int labelled;
} mark_item;

typedef struct spot {
    int x, y;
    double score;
} spot;

typedef struct layout {
    uint32_t W, H;
    int left, top, pw, ph;
    axis ax, ay;
    double xt[MAX_TICKS], yt[MAX_TICKS];
    int nxt, nyt;
    radm_plot_box rule[2]; /* the reference lines drawn (obstacles for labels) */
    const char *rule_label[2];
    uint32_t rule_count;
    text_item *text;
    uint32_t text_count, text_cap;
    mark_item *mark;
    uint32_t mark_count;
    mark_item **order; /* the labelled points' markers, in the order they are labelled */
    uint32_t order_count;
    int list_x, list_y; /* the numbered list's next entry */
    uint32_t listed;
} layout;

static int px_of(const layout *L, double v)
{
    return L->left + (int)lround((to_unit(&L->ax, v) - L->ax.lo) / (L->ax.hi - L->ax.lo) * L->pw);
}

static int py_of(const layout *L, double v)
{
    return L->top + L->ph - (int)lround((to_unit(&L->ay, v) - L->ay.lo) / (L->ay.hi - L->ay.lo) * L->ph);
}

static const char *text_of(const text_item *t) { return t->s ? t->s : t->own; }

/* The pixels a horizontal text covers with its top-left at (x, y) (the
 * advance's trailing blank column left out). */
static radm_plot_box text_box(int x, int y, const char *s, int scale)
{
    radm_plot_box b = {x, y, radm_canvas_text_width(s, scale) - scale, RADM_FONT_H * scale, RADM_PLOT_BOX_TEXT, -1};
    return b;
}

static int boxes_meet(const radm_plot_box *a, const radm_plot_box *b, int pad)
{
    return a->x - pad < b->x + b->w && b->x - pad < a->x + a->w && a->y - pad < b->y + b->h && b->y - pad < a->y + a->h;
}

static int box_within(const radm_plot_box *b, int x0, int y0, int x1, int y1)
{
    return b->x >= x0 && b->y >= y0 && b->x + b->w <= x1 && b->y + b->h <= y1;
}

static int in_canvas(const layout *L, const radm_plot_box *b) { return box_within(b, 0, 0, (int)L->W, (int)L->H); }

/* The empty pixels between two boxes, diagonally by Pythagoras (0 where
 * they meet or touch). */
static double box_gap(const radm_plot_box *a, const radm_plot_box *b)
{
    const int dx = a->x >= b->x + b->w ? a->x - b->x - b->w : b->x >= a->x + a->w ? b->x - a->x - a->w : 0;
    const int dy = a->y >= b->y + b->h ? a->y - b->y - b->h : b->y >= a->y + a->h ? b->y - a->y - a->h : 0;
    return sqrt((double)dx * dx + (double)dy * dy);
}

/* Strictly inside the frame, clear of its lines. */
static int in_frame(const layout *L, const radm_plot_box *b)
{
    return box_within(b, L->left + 1 + TEXT_PAD, L->top + 1 + TEXT_PAD, L->left + L->pw - TEXT_PAD,
                      L->top + L->ph - TEXT_PAD);
}

/* Whether the segment's pixels come within pad of the box. */
static int segment_meets_box(int x0, int y0, int x1, int y1, const radm_plot_box *b, int pad)
{
    const radm_plot_box span = {x0 < x1 ? x0 : x1, y0 < y1 ? y0 : y1, abs(x1 - x0) + 1, abs(y1 - y0) + 1, 0, -1};
    if (!boxes_meet(&span, b, pad)) return 0;
    const int n = abs(x1 - x0) > abs(y1 - y0) ? abs(x1 - x0) : abs(y1 - y0);
    for (int i = 0; i <= n; i++) {
        const radm_plot_box p = {n ? x0 + (int)lround((double)(x1 - x0) * i / n) : x0,
                                 n ? y0 + (int)lround((double)(y1 - y0) * i / n) : y0,
                                 1,
                                 1,
                                 0,
                                 -1};
        if (boxes_meet(&p, b, pad)) return 1;
    }
    return 0;
}

/* Which side of a -> b the point c is on (the sign; 0 on the line). */
static long cross(int ax, int ay, int bx, int by, int cx, int cy)
{
    return (long)(bx - ax) * (cy - ay) - (long)(by - ay) * (cx - ax);
}

/* Whether segment s (x0, y0, x1, y1) and t's leader cross (touching ends do not). */
static int segments_cross(const int *s, const text_item *t)
{
    const long d1 = cross(s[0], s[1], s[2], s[3], t->x0, t->y0), d2 = cross(s[0], s[1], s[2], s[3], t->x1, t->y1);
    const long d3 = cross(t->x0, t->y0, t->x1, t->y1, s[0], s[1]), d4 = cross(t->x0, t->y0, t->x1, t->y1, s[2], s[3]);
    return ((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0));
}

/* Whether a text may go at b: it meets no text, marker, reference line or
 * leader placed so far. */
static int text_free(const layout *L, const radm_plot_box *b)
{
    for (uint32_t i = 0; i < L->text_count; i++) {
        const text_item *t = &L->text[i];
        if (boxes_meet(b, &t->box, TEXT_PAD) || (t->leader && segment_meets_box(t->x0, t->y0, t->x1, t->y1, b, 1)))
            return 0;
    }
    for (uint32_t i = 0; i < L->mark_count; i++)
        if (boxes_meet(b, &L->mark[i].box, TEXT_PAD)) return 0;
    for (uint32_t i = 0; i < L->rule_count; i++)
        if (boxes_meet(b, &L->rule[i], TEXT_PAD)) return 0;
    return 1;
}

/* Whether a leader (x0, y0, x1, y1) from the marker own may be drawn: it
 * crosses no text, leader or other marker (but those on top of its own, which
 * it cannot help starting in). */
static int leader_free(const layout *L, const int *s, const mark_item *own)
{
    for (uint32_t i = 0; i < L->text_count; i++) {
        const text_item *t = &L->text[i];
        if (segment_meets_box(s[0], s[1], s[2], s[3], &t->box, 1) || (t->leader && segments_cross(s, t))) return 0;
    }
    for (uint32_t i = 0; i < L->mark_count; i++)
        if (!boxes_meet(&L->mark[i].box, &own->box, 0) && segment_meets_box(s[0], s[1], s[2], s[3], &L->mark[i].box, 1))
            return 0;
    return 1;
}

static text_item *push_text(layout *L, radm_plot_box b, const char *s, int scale, uint32_t color)
{
    if (L->text_count == L->text_cap || !*s) return NULL;
    text_item *t = &L->text[L->text_count++];
    memset(t, 0, sizeof *t);
    t->box = b;
    t->s = s;
    t->scale = scale;
    t->color = color;
    return t;
}

/* A text whose string is the caller's scratch: kept in the item. */
static text_item *push_copy(layout *L, radm_plot_box b, const char *s, int scale, uint32_t color)
{
    text_item *t = push_text(L, b, s, scale, color);
    if (t) {
        snprintf(t->own, sizeof t->own, "%s", s);
        t->s = NULL;
    }
    return t;
}

static void push_mark(layout *L, int x, int y, int series, uint32_t color, int point)
{
    mark_item *m = &L->mark[L->mark_count++];
    memset(m, 0, sizeof *m);
    m->box = (radm_plot_box){x - MARK_RX, y - MARK_RY, 2 * MARK_RX + 1, 2 * MARK_RY + 1, RADM_PLOT_BOX_MARKER, point};
    m->x = x;
    m->y = y;
    m->series = series;
    m->color = color;
}

/* The axis ranges from the plottable points and the reference lines. */
static radm_result layout_axes(layout *L, const char *path, const radm_plot *plot, const radm_plot_point *points,
                               uint32_t count, radm_error *err)
{
    memset(L, 0, sizeof *L);
    L->W = plot->width ? plot->width : 900;
    L->H = plot->height ? plot->height : 640;
    L->ax.log = plot->log_x;
    L->ay.log = plot->log_y;
    double xlo = INFINITY, xhi = -INFINITY, ylo = INFINITY, yhi = -INFINITY;
    uint32_t shown = 0;
    for (uint32_t i = 0; i < count; i++) {
        if (!usable(&L->ax, points[i].x) || !usable(&L->ay, points[i].y)) continue;
        xlo = fmin(xlo, points[i].x);
        xhi = fmax(xhi, points[i].x);
        ylo = fmin(ylo, points[i].y);
        yhi = fmax(yhi, points[i].y);
        shown++;
    }
    if (shown == 0)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, path, "plot", UINT64_MAX, "no plottable point among %u",
                              count);
    for (uint32_t h = 0; h < plot->hline_count && h < 2; h++)
        if (usable(&L->ay, plot->hline[h])) {
            ylo = fmin(ylo, plot->hline[h]);
            yhi = fmax(yhi, plot->hline[h]);
        }
    fit_axis(&L->ax, xlo, xhi);
    fit_axis(&L->ay, ylo, yhi);
    return RADM_OK;
}

/* The frame inside the canvas; the legend sits right of it, so it never
 * hides a point. */
static radm_result layout_frame(layout *L, const char *path, const radm_plot *plot, radm_error *err)
{
    int legend_w = 0;
    for (uint32_t s = 0; s < plot->series_count; s++) {
        int w = radm_canvas_text_width(plot->series[s], 2);
        legend_w = w > legend_w ? w : legend_w;
    }
    const int right = plot->series_count ? legend_w + 56 : 30, bottom = 84;
    L->left = 110;
    L->top = 56;
    L->pw = (int)L->W - L->left - right;
    L->ph = (int)L->H - L->top - bottom;
    if (L->pw < 50 || L->ph < 50)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, path, "plot", UINT64_MAX, "plot size %u x %u too small",
                              L->W, L->H);
    return RADM_OK;
}

/* Where a title along the frame starts: centred on [start, start + span), at
 * scale 2 or, where that is wider than room, 1; kept within [lo, hi). */
static int title_start(const char *s, int start, int span, int room, int lo, int hi, int *scale)
{
    *scale = radm_canvas_text_width(s, 2) <= room ? 2 : 1;
    const int w = radm_canvas_text_width(s, *scale);
    int at = start + (span - w) / 2;
    at = at + w > hi ? hi - w : at;
    return at < lo ? lo : at;
}

static void place_titles(layout *L, const radm_plot *plot)
{
    const int W = (int)L->W;
    int scale;
    if (plot->title) {
        const int x = title_start(plot->title, L->left, L->pw, W - 16, 8, W - 8, &scale);
        push_text(L, text_box(x, 18, plot->title, scale), plot->title, scale, 0x000000);
    }
    if (plot->x_label) {
        const int x = title_start(plot->x_label, L->left, L->pw, W - 16, 8, W - 8, &scale);
        push_text(L, text_box(x, (int)L->H - 34, plot->x_label, scale), plot->x_label, scale, 0x000000);
    }
    if (plot->y_label) {
        /* Bottom to top: the box turned a quarter, no higher than the frame's top. */
        const int y = title_start(plot->y_label, L->top, L->ph, L->ph, L->top, INT32_MAX, &scale);
        const radm_plot_box h = text_box(0, 0, plot->y_label, scale);
        const radm_plot_box b = {14, y + scale + 1, h.h, h.w, RADM_PLOT_BOX_TEXT, -1};
        text_item *t = push_text(L, b, plot->y_label, scale, 0x000000);
        if (t) t->vertical = 1;
    }
}

static void place_legend(layout *L, const radm_plot *plot)
{
    L->list_x = L->left + L->pw + 16;
    for (uint32_t s = 0; s < plot->series_count; s++) {
        const int ly = L->top + 4 + (int)s * 22;
        push_mark(L, L->list_x + 6, ly + 7, (int)s, plot->series_color[s], -1);
        push_text(L, text_box(L->list_x + 20, ly, plot->series[s], 2), plot->series[s], 2, 0x000000);
    }
    L->list_y = L->top + 4 + (int)plot->series_count * 22 + 8;
}

static int major_tick(const axis *a, double v) { return !a->log || fabs(log10(v) - round(log10(v))) < 1e-6; }

/* One axis's tick labels, the decades first: a label that would touch one
 * already placed is left out (its grid line stays), so crowded 2 and 5 ticks
 * give way to the decades. */
static void place_ticks(layout *L, int y_axis)
{
    const axis *a = y_axis ? &L->ay : &L->ax;
    const double *t = y_axis ? L->yt : L->xt;
    const int n = y_axis ? L->nyt : L->nxt;
    for (int major = 1; major >= 0; major--)
        for (int i = 0; i < n; i++) {
            if (major_tick(a, t[i]) != major) continue;
            char buf[32];
            tick_label(buf, sizeof buf, t[i]);
            const int tw = radm_canvas_text_width(buf, 2);
            const radm_plot_box b = y_axis ? text_box(L->left - 10 - tw, py_of(L, t[i]) - 7, buf, 2)
                                           : text_box(px_of(L, t[i]) - tw / 2, L->top + L->ph + 12, buf, 2);
            if (in_canvas(L, &b) && text_free(L, &b)) push_copy(L, b, buf, 2, 0x000000);
        }
}

static void place_marks(layout *L, const radm_plot *plot, const radm_plot_point *points, uint32_t count)
{
    for (uint32_t i = 0; i < count; i++) {
        const radm_plot_point *p = &points[i];
        if (!usable(&L->ax, p->x) || !usable(&L->ay, p->y)) continue;
        const uint32_t col =
            p->series >= 0 && (uint32_t)p->series < plot->series_count ? plot->series_color[p->series] : 0x000000;
        push_mark(L, px_of(L, p->x), py_of(L, p->y), p->series, col, (int)i);
    }
}

/* The reference lines, then their labels: above the line near its left end
 * where free, else further along, else below it. */
static void place_rules(layout *L, const radm_plot *plot)
{
    for (uint32_t h = 0; h < plot->hline_count && h < 2; h++)
        if (usable(&L->ay, plot->hline[h])) {
            L->rule[L->rule_count] = (radm_plot_box){L->left, py_of(L, plot->hline[h]), L->pw, 1, 0, -1};
            L->rule_label[L->rule_count++] = plot->hline_label[h];
        }
    for (uint32_t h = 0; h < L->rule_count; h++) {
        const char *s = L->rule_label[h];
        int placed = !s;
        for (int side = 0; side < 2 && !placed; side++)
            for (int x = L->left + 6; x < L->left + L->pw && !placed; x += 8) {
                const radm_plot_box b = text_box(x, side ? L->rule[h].y + 4 : L->rule[h].y - 10, s, 1);
                placed = in_frame(L, &b) && text_free(L, &b) && push_text(L, b, s, 1, 0x606060);
            }
    }
}

static int cmp_spot(const void *a, const void *b)
{
    const spot *p = a, *q = b;
    if (p->score != q->score) return p->score < q->score ? -1 : 1;
    return p->y != q->y ? (p->y < q->y ? -1 : 1) : (p->x > q->x) - (p->x < q->x);
}

/* Candidate top-left corners of a w x h label of marker m within LABEL_FAR,
 * nearest first: by the gap between label and marker, right of the point
 * before left of it, level with it before above or below. */
static uint32_t candidate_spots(const mark_item *m, int w, int h, spot **out)
{
    const int x0 = m->box.x - LABEL_FAR - w, x1 = m->box.x + m->box.w + LABEL_FAR;
    const int y0 = m->box.y - LABEL_FAR - h, y1 = m->box.y + m->box.h + LABEL_FAR;
    const size_t cap = (size_t)((x1 - x0) / LABEL_STEP + 1) * (size_t)((y1 - y0) / LABEL_STEP + 1);
    spot *s = malloc(cap * sizeof *s);
    uint32_t n = 0;
    for (int y = y0; s && y <= y1; y += LABEL_STEP)
        for (int x = x0; x <= x1; x += LABEL_STEP) {
            const radm_plot_box b = {x, y, w, h, 0, -1};
            const double gap = box_gap(&b, &m->box);
            if (boxes_meet(&b, &m->box, TEXT_PAD) || gap > LABEL_FAR) continue;
            const double off = fabs(y + h / 2.0 - m->y);
            s[n++] = (spot){x, y, gap + (x + w / 2.0 < m->x ? 1.5 : 0.0) + 0.05 * off};
        }
    if (s) qsort(s, n, sizeof *s, cmp_spot);
    *out = s;
    return n;
}

/* The leader from just outside marker m to the nearest point of box b. */
static void leader_of(const mark_item *m, const radm_plot_box *b, int *seg)
{
    const double tx = m->x < b->x ? b->x : m->x > b->x + b->w - 1 ? b->x + b->w - 1 : m->x;
    const double ty = m->y < b->y ? b->y : m->y > b->y + b->h - 1 ? b->y + b->h - 1 : m->y;
    const double vx = tx - m->x, vy = ty - m->y, len = sqrt(vx * vx + vy * vy);
    const double start = (MARK_RY + 2) / len; /* a leader is longer than that: its label is not beside */
    seg[0] = m->x + (int)lround(vx * start);
    seg[1] = m->y + (int)lround(vy * start);
    seg[2] = (int)lround(tx - vx * 2.0 / len);
    seg[3] = (int)lround(ty - vy * 2.0 / len);
}

/* Whether a label at b beside marker m is nearer to m than to any other
 * marker (but those on top of m), so that it names the right point. */
static int nearest_to(const layout *L, const radm_plot_box *b, const mark_item *m)
{
    const double own = box_gap(b, &m->box);
    for (uint32_t i = 0; i < L->mark_count; i++)
        if (!boxes_meet(&L->mark[i].box, &m->box, 0) && box_gap(b, &L->mark[i].box) <= own) return 0;
    return 1;
}

/* The nearest free spot for a w x h label of marker m (see candidate_spots):
 * 0 none, 1 beside the marker, 2 further out, with the leader in seg. */
static int find_spot(const layout *L, const mark_item *m, int w, int h, radm_plot_box *out, int *seg)
{
    spot *s = NULL;
    const uint32_t n = candidate_spots(m, w, h, &s);
    int found = 0;
    for (uint32_t i = 0; i < n && !found; i++) {
        const radm_plot_box b = {s[i].x, s[i].y, w, h, RADM_PLOT_BOX_TEXT, m->box.point};
        if (!in_frame(L, &b) || !text_free(L, &b)) continue;
        if (box_gap(&b, &m->box) <= LABEL_NEAR) {
            found = nearest_to(L, &b, m);
        } else {
            leader_of(m, &b, seg);
            found = leader_free(L, seg, m) ? 2 : 0;
        }
        if (found) *out = b;
    }
    free(s);
    return found;
}

static int place_label(layout *L, const mark_item *m, const char *s, int copy)
{
    const radm_plot_box size = text_box(0, 0, s, 1);
    radm_plot_box b;
    int seg[4] = {0, 0, 0, 0};
    const int found = find_spot(L, m, size.w, size.h, &b, seg);
    text_item *t = found ? (copy ? push_copy : push_text)(L, b, s, 1, 0x303030) : NULL;
    if (t && found == 2) {
        t->leader = 1;
        t->x0 = seg[0];
        t->y0 = seg[1];
        t->x1 = seg[2];
        t->y1 = seg[3];
    }
    return t != NULL;
}

/* The last resort: the point gets the next number, its label a line "N label"
 * in the list under the legend; nothing when neither has room. */
static int place_numbered(layout *L, const mark_item *m, const char *s)
{
    char num[16];
    snprintf(num, sizeof num, "%u", L->listed + 1);
    radm_plot_box nb = text_box(L->list_x, L->list_y, num, 1);
    radm_plot_box lb = text_box(L->list_x + radm_canvas_text_width(num, 1) + 6, L->list_y, s, 1);
    nb.point = lb.point = m->box.point;
    if (!in_canvas(L, &nb) || !in_canvas(L, &lb) || !text_free(L, &nb) || !text_free(L, &lb)) return 0;
    if (!place_label(L, m, num, 1)) return 0;
    push_copy(L, nb, num, 1, 0x303030);
    push_text(L, lb, s, 1, 0x303030);
    L->list_y += RADM_FONT_H + 5;
    L->listed++;
    return 1;
}

static int cmp_crowd(const void *a, const void *b)
{
    const mark_item *p = *(const mark_item *const *)a, *q = *(const mark_item *const *)b;
    if (p->crowd != q->crowd) return p->crowd > q->crowd ? -1 : 1;
    return (p->box.point > q->box.point) - (p->box.point < q->box.point);
}

/* The most crowded points first: they have the fewest places left, and a
 * leader from inside a cluster needs its way out before the labels beside
 * the cluster's edge close it. The numbered list last, for all that found no
 * place. */
static void place_point_labels(layout *L, const radm_plot_point *points)
{
    for (uint32_t k = 0; k < L->mark_count; k++) {
        mark_item *m = &L->mark[k];
        const char *s = m->box.point >= 0 ? points[m->box.point].label : NULL;
        if (!s || !*s) continue;
        for (uint32_t i = 0; i < L->mark_count; i++) m->crowd += box_gap(&L->mark[i].box, &m->box) <= LABEL_CROWD;
        L->order[L->order_count++] = m;
    }
    qsort(L->order, L->order_count, sizeof *L->order, cmp_crowd);
    for (int pass = 0; pass < 2; pass++)
        for (uint32_t k = 0; k < L->order_count; k++) {
            mark_item *m = L->order[k];
            const char *s = points[m->box.point].label;
            if (!m->labelled) m->labelled = pass == 0 ? place_label(L, m, s, 0) : place_numbered(L, m, s);
        }
}

static radm_result layout_place(layout *L, const char *path, const radm_plot *plot, const radm_plot_point *points,
                                uint32_t count, radm_error *err)
{
    L->text_cap = TEXT_FIXED + 4 * (size_t)count;
    L->text = malloc(L->text_cap * sizeof *L->text);
    L->mark = malloc(((size_t)count + plot->series_count) * sizeof *L->mark);
    L->order = malloc(((size_t)count + 1) * sizeof *L->order);
    if (!L->text || !L->mark || !L->order)
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, path, "plot", UINT64_MAX, "out of memory");
    L->nxt = ticks(&L->ax, L->xt, MAX_TICKS);
    L->nyt = ticks(&L->ay, L->yt, MAX_TICKS);
    place_titles(L, plot);
    place_legend(L, plot);
    place_ticks(L, 0);
    place_ticks(L, 1);
    place_marks(L, plot, points, count);
    place_rules(L, plot);
    place_point_labels(L, points);
    return RADM_OK;
}

static void layout_free(layout *L)
{
    free(L->text);
    free(L->mark);
    free(L->order);
    L->text = NULL;
    L->mark = NULL;
    L->order = NULL;
}

/* ---- scatter drawing ------------------------------------------------------- */

static void draw_grid(radm_canvas *c, const layout *L)
{
    const int left = L->left, top = L->top, pw = L->pw, ph = L->ph;
    for (int i = 0; i < L->nxt; i++) {
        const int x = px_of(L, L->xt[i]);
        radm_canvas_line(c, x, top, x, top + ph, 0xE4E4E4);
        radm_canvas_line(c, x, top + ph, x, top + ph + 6, 0x000000);
    }
    for (int i = 0; i < L->nyt; i++) {
        const int y = py_of(L, L->yt[i]);
        radm_canvas_line(c, left, y, left + pw, y, 0xE4E4E4);
        radm_canvas_line(c, left - 6, y, left, y, 0x000000);
    }
    radm_canvas_line(c, left, top, left + pw, top, 0x000000);
    radm_canvas_line(c, left, top + ph, left + pw, top + ph, 0x000000);
    radm_canvas_line(c, left, top, left, top + ph, 0x000000);
    radm_canvas_line(c, left + pw, top, left + pw, top + ph, 0x000000);
}

static void draw_layout(radm_canvas *c, const layout *L)
{
    draw_grid(c, L);
    /* Reference lines: dashed grey. */
    for (uint32_t h = 0; h < L->rule_count; h++) {
        const int y = L->rule[h].y, end = L->left + L->pw;
        for (int x = L->left; x < end; x += 10) radm_canvas_line(c, x, y, x + 5 < end ? x + 5 : end, y, 0x808080);
    }
    for (uint32_t i = 0; i < L->mark_count; i++)
        marker(c, L->mark[i].x, L->mark[i].y, L->mark[i].series, L->mark[i].color);
    for (uint32_t i = 0; i < L->text_count; i++) {
        const text_item *t = &L->text[i];
        if (t->leader) radm_canvas_line(c, t->x0, t->y0, t->x1, t->y1, 0x808080);
        radm_canvas_text(c, t->box.x, t->vertical ? t->box.y + t->box.h - 1 : t->box.y, text_of(t), t->scale, t->color,
                         t->vertical);
    }
}

radm_result radm_plot_scatter(const char *path, const radm_plot *plot, const radm_plot_point *points, uint32_t count,
                              radm_error *err)
{
    layout L;
    radm_result r = layout_axes(&L, path, plot, points, count, err);
    if (r != RADM_OK) return r;
    radm_canvas c;
    r = radm_canvas_create(&c, L.W, L.H, 0xFFFFFF, err);
    if (r != RADM_OK) return r;
    r = layout_frame(&L, path, plot, err);
    if (r == RADM_OK) r = layout_place(&L, path, plot, points, count, err);
    if (r == RADM_OK) {
        draw_layout(&c, &L);
        r = radm_canvas_write_png(&c, path, err);
    }
    layout_free(&L);
    radm_canvas_free(&c);
    return r;
}

radm_result radm_plot_scatter_layout(const radm_plot *plot, const radm_plot_point *points, uint32_t count,
                                     radm_plot_box *boxes, uint32_t capacity, uint32_t *box_count, radm_error *err)
{
    layout L;
    *box_count = 0;
    radm_result r = layout_axes(&L, "", plot, points, count, err);
    if (r == RADM_OK) r = layout_frame(&L, "", plot, err);
    if (r == RADM_OK) r = layout_place(&L, "", plot, points, count, err);
    if (r == RADM_OK) {
        const radm_plot_box frame = {L.left, L.top, L.pw + 1, L.ph + 1, RADM_PLOT_BOX_FRAME, -1};
        uint32_t n = 0;
        if (n < capacity) boxes[n] = frame;
        n++;
        for (uint32_t i = 0; i < L.text_count; i++, n++)
            if (n < capacity) boxes[n] = L.text[i].box;
        for (uint32_t i = 0; i < L.mark_count; i++, n++)
            if (n < capacity) boxes[n] = L.mark[i].box;
        *box_count = n;
    }
    layout_free(&L);
    return r;
}
