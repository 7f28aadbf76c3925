/* report_write.c: report.md, results.csv and the figures of the report
 * (report_internal.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "radm_plot.h"
#include "report_internal.h"

enum { S_CL_CPU, S_CL_GL, S_F32, S_LOG8, S_BC1_CPU, S_BC1_GL, S_COUNT };

static int series_of(const radm_report_row *r)
{
    const int gl = strcmp(r->backend, "gl") == 0;
    if (strcmp(r->method, "classical") == 0) return gl ? S_CL_GL : S_CL_CPU;
    if (strcmp(r->method, "float32") == 0) return S_F32;
    if (strcmp(r->method, "log8") == 0) return S_LOG8;
    return gl ? S_BC1_GL : S_BC1_CPU;
}

static void bounces_text(char *buf, size_t size, int b)
{
    if (b < 0)
        snprintf(buf, size, "inf");
    else
        snprintf(buf, size, "%d", b);
}

static const radm_report_row *find(const radm_report *rep, const char *method, const char *backend, int bounces,
                                   const char *order, const char *sparse)
{
    for (uint32_t i = 0; i < rep->row_count; i++) {
        const radm_report_row *r = &rep->rows[i];
        if (strcmp(r->method, method) == 0 && strcmp(r->backend, backend) == 0 && r->bounces == bounces &&
            (!order || strcmp(r->order, order) == 0) && (!sparse || strcmp(r->sparse, sparse) == 0))
            return r;
    }
    return NULL;
}

static radm_result write_csv(const radm_report *rep, const char *dir, radm_error *err)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/results.csv", dir);
    FILE *f = fopen(path, "w");
    if (!f) return radm_error_set(err, RADM_ERROR_IO, path, "report", UINT64_MAX, "cannot create the file");
    fprintf(f,
            "method,backend,bounces,order,sparse,label,n,m,bytes,bake_seconds,ms_per_frame,"
            "rel_rms_vs_exact,max_rel_vs_exact,rel_rms_vs_reference,rel_rms_vs_reference_all,transfer_rel_fro\n");
    for (uint32_t i = 0; i < rep->row_count; i++) {
        const radm_report_row *r = &rep->rows[i];
        char b[16];
        bounces_text(b, sizeof b, r->bounces);
        fprintf(f, "%s,%s,%s,%s,%s,%s,%u,%u,%llu,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g\n", r->method, r->backend, b,
                r->order, r->sparse, r->label, rep->n, rep->m, (unsigned long long)r->bytes, r->bake_seconds,
                r->ms_per_frame, r->rel_rms_vs_exact, r->max_rel_vs_exact, r->rel_rms_vs_reference,
                r->rel_rms_vs_reference_all, r->transfer_rel_fro);
    }
    int bad = ferror(f);
    if (fclose(f) != 0 || bad) return radm_error_set(err, RADM_ERROR_IO, path, "report", UINT64_MAX, "write failed");
    return RADM_OK;
}

static void setup_plot(radm_plot *p)
{
    static const char *const names[S_COUNT] = {"classical CPU",   "classical GL",  "float32 T CPU",
                                               "8-bit log T CPU", "BC1 .radm CPU", "BC1 .radm GL"};
    static const uint32_t colors[S_COUNT] = {0xD62728, 0xFF7F0E, 0x2CA02C, 0x9467BD, 0x1F77B4, 0x17BECF};
    memset(p, 0, sizeof *p);
    p->width = 1200;
    p->height = 700;
    p->log_x = p->log_y = 1;
    p->series_count = S_COUNT;
    for (int s = 0; s < S_COUNT; s++) {
        p->series[s] = names[s];
        p->series_color[s] = colors[s];
    }
}

static radm_result write_plots(const radm_report *rep, const char *dir, radm_error *err)
{
    radm_plot_point *pts = calloc(rep->row_count ? rep->row_count : 1, sizeof *pts);
    if (!pts) return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, dir, "report", UINT64_MAX, "out of memory");
    radm_plot p;
    char path[1200];
    radm_result r;
    setup_plot(&p);
    for (uint32_t i = 0; i < rep->row_count; i++) {
        pts[i].x = rep->rows[i].ms_per_frame;
        pts[i].y = rep->rows[i].rel_rms_vs_exact;
        pts[i].label = rep->rows[i].label;
        pts[i].series = series_of(&rep->rows[i]);
    }
    p.title = "radiosity error against the exact solution vs time per frame";
    for (uint32_t i = 0; i < rep->row_count; i++) pts[i].label = rep->rows[i].label;
    p.x_label = "ms per frame (median)";
    p.y_label = "rel. RMS error vs exact";
    snprintf(path, sizeof path, "%s/error_vs_time.png", dir);
    r = radm_plot_scatter(path, &p, pts, rep->row_count, err);
    if (r == RADM_OK) {
        for (uint32_t i = 0; i < rep->row_count; i++) {
            pts[i].x = (double)rep->rows[i].bytes;
            if (strcmp(rep->rows[i].backend, "gl") == 0) pts[i].label = NULL;
        }
        p.title = "radiosity error against the exact solution vs matrix bytes";
        p.x_label = "bytes of matrix data read per frame";
        snprintf(path, sizeof path, "%s/error_vs_bytes.png", dir);
        r = radm_plot_scatter(path, &p, pts, rep->row_count, err);
    }
    if (r == RADM_OK) {
        uint32_t k = 0;
        for (uint32_t i = 0; i < rep->row_count; i++)
            if (isfinite(rep->rows[i].rel_rms_vs_reference)) {
                pts[k] = pts[i];
                pts[k].label = rep->rows[i].label;
                pts[k].x = rep->rows[i].ms_per_frame;
                pts[k].y = rep->rows[i].rel_rms_vs_reference;
                k++;
            }
        p.title = "image error against the path-traced reference vs time per frame";
        p.hline_count = 2;
        p.hline[0] = rep->image_floor;
        p.hline_label[0] = "floor: the exact patch solution rendered";
        p.hline[1] = rep->reference_noise_surface;
        p.hline_label[1] = "the reference's own noise (surfaces)";
        p.x_label = "ms per frame (median)";
        p.y_label = "image rel. RMS vs path-traced";
        snprintf(path, sizeof path, "%s/image_error_vs_time.png", dir);
        if (k) r = radm_plot_scatter(path, &p, pts, k, err);
    }
    free(pts);
    return r;
}

static int cmp_float(const void *a, const void *b)
{
    float x = *(const float *)a, y = *(const float *)b;
    return x < y ? -1 : x > y;
}

/* Exposure that maps the 99th percentile of the reference to 1. */
static float exposure_of(const float *rgb, size_t count)
{
    float *v = malloc(count * sizeof(float));
    if (!v) return 1.0f;
    memcpy(v, rgb, count * sizeof(float));
    qsort(v, count, sizeof(float), cmp_float);
    float p = v[(size_t)((double)(count - 1) * 0.99)];
    free(v);
    return p > 0.0f ? 1.0f / p : 1.0f;
}

static radm_result write_images(const radm_report_images *img, const char *dir, radm_error *err)
{
    const uint32_t w = img->width, h = img->height;
    const uint32_t scale = w < 200 ? (200 + w - 1) / w : 1;
    const uint32_t pw = w * scale, ph = h * scale, gap = 16, top = 40, bottom = 44;
    const float *panel[5] = {img->reference, img->method, img->classical, NULL, NULL};
    const size_t px = (size_t)w * h * 3;
    float *diff[2] = {NULL, NULL};
    for (int k = 0; k < 2; k++) {
        const float *src = k ? img->classical : img->method;
        if (!src) continue;
        diff[k] = malloc(px * sizeof(float));
        if (!diff[k]) continue;
        for (size_t i = 0; i < px; i++) diff[k][i] = fabsf(src[i] - img->reference[i]) * 4.0f;
        panel[3 + k] = diff[k];
    }
    char err_text[2][48];
    snprintf(err_text[0], sizeof err_text[0], "rel. RMS %.2f%%", 100.0 * img->method_error);
    snprintf(err_text[1], sizeof err_text[1], "rel. RMS %.2f%%", 100.0 * img->classical_error);
    const char *titles[5] = {"path-traced reference", img->method_name ? img->method_name : "method",
                             img->classical_name ? img->classical_name : "classical", "|BC1 - reference| x4",
                             "|classical - reference| x4"};
    const char *notes[5] = {"", err_text[0], err_text[1], err_text[0], err_text[1]};
    radm_canvas c;
    const uint32_t W = 5 * pw + 6 * gap, H = top + ph + bottom;
    radm_result r = radm_canvas_create(&c, W, H, 0xFFFFFF, err);
    if (r != RADM_OK) goto out;
    const float exposure = exposure_of(img->reference, px);
    float *big = malloc((size_t)pw * ph * 3 * sizeof(float));
    for (int k = 0; k < 5 && big; k++) {
        const int x0 = (int)(gap + (uint32_t)k * (pw + gap));
        const int ts = radm_canvas_text_width(titles[k], 2) <= (int)pw ? 2 : 1;
        int tw = radm_canvas_text_width(titles[k], ts);
        radm_canvas_text(&c, x0 + ((int)pw - tw) / 2, ts == 2 ? 12 : 16, titles[k], ts, 0x000000, 0);
        if (!panel[k]) {
            radm_canvas_rect(&c, x0, (int)top, (int)pw, (int)ph, 0xDDDDDD);
            radm_canvas_text(&c, x0 + 8, (int)(top + ph / 2), "not rendered", 1, 0x000000, 0);
            continue;
        }
        for (uint32_t y = 0; y < ph; y++)
            for (uint32_t x = 0; x < pw; x++)
                for (int ch = 0; ch < 3; ch++)
                    big[((size_t)y * pw + x) * 3 + (size_t)ch] =
                        panel[k][((size_t)(y / scale) * w + x / scale) * 3 + (size_t)ch];
        radm_canvas_image(&c, x0, (int)top, big, pw, ph, exposure);
        tw = radm_canvas_text_width(notes[k], 2);
        radm_canvas_text(&c, x0 + ((int)pw - tw) / 2, (int)(top + ph + 12), notes[k], 2, 0x000000, 0);
    }
    free(big);
    char path[1200];
    snprintf(path, sizeof path, "%s/images.png", dir);
    r = radm_canvas_write_png(&c, path, err);
    radm_canvas_free(&c);
out:
    free(diff[0]);
    free(diff[1]);
    return r;
}

static void pct(char *buf, size_t size, double v)
{
    if (!isfinite(v))
        snprintf(buf, size, "n/a");
    else if (v != 0.0 && fabs(v) < 1e-4)
        snprintf(buf, size, "%.2e%%", 100.0 * v);
    else
        snprintf(buf, size, "%.3f%%", 100.0 * v);
}

/* report.md's setup section: the scene, the machine, the reference and how
 * each figure is measured. */
static void md_setup(FILE *f, const radm_report *rep, const radm_report_options *o)
{
    char a[32], b[32], cc[32];
    fprintf(f, "# radm report: %s\n\n", o->scene_path ? o->scene_path : "scene");
    fprintf(f, "Regenerate: `%s`. How to read it: docs/REPORT.md.\n\n", o->command ? o->command : "radm report");
    fprintf(f, "## Setup\n\n");
    fprintf(f,
            "- Patches: N = %u (%u in the matrix), %u channel%s; spectral radius of M = diag(albedo) F: "
            "%.4f; a 3-bounce transfer leaves out %.2f%% of the infinite-bounce indirect light.\n",
            rep->n, rep->m, rep->channels, rep->channels == 1 ? "" : "s", rep->spectral_radius,
            100.0 * rep->truncation3);
    fprintf(f, "- Machine: %s.\n", rep->machine);
    fprintf(f, "- GL: %s.\n", rep->gl_renderer[0] ? rep->gl_renderer : "no GL context (GL rows left out)");
    pct(a, sizeof a, rep->reference_noise);
    pct(b, sizeof b, rep->reference_noise_surface);
    pct(cc, sizeof cc, rep->image_floor);
    fprintf(f,
            "- Reference: path-traced %u x %u, %u spp (two seeds), its own noise %s relative RMS "
            "(%s over the pixels that see no emitter), %.1f s.\n",
            rep->width, rep->height, rep->spp, a, b, rep->reference_seconds);
    fprintf(f,
            "- Image floor: the exact patch solution rendered the same way is %s from the reference "
            "(the patch model's own discretisation and the reference's noise; no variant can go much "
            "below it).\n",
            cc);
    fprintf(f,
            "- Image errors are over the %u pixels that see no emitter (%u emitter pixels left out: "
            "they show the emission itself, the same in every variant, and far brighter than the "
            "surfaces: their anti-aliased edges would hide everything else); "
            "the CSV also has the all-pixel figure.\n",
            rep->width * rep->height - rep->emitter_pixels, rep->emitter_pixels);
    fprintf(f,
            "- Timing: median over at least %d frames (more, up to 255, until the row has run 0.25 s) "
            "in one process after one warm-up frame; classical and "
            "float32 by OpenBLAS, BC1 by the radm runtime (CPU: its thread pool; GL: set direct + solve + "
            "glFinish), 8-bit log by a single-threaded C kernel.\n",
            o->frames > 0 ? o->frames : 9);
    fprintf(f,
            "- Bytes: the matrix data a frame reads: classical 4 N^2 (float32 F), float32 T "
            "4 N^2 per channel, 8-bit log M^2 per channel + sparse, BC1 its blocks + sparse.\n");
    fprintf(f,
            "- Errors: radiosity (emission included) relative RMS over patches and channels against "
            "the float64 exact solution; image relative RMS over pixels against the reference. GL rows "
            "reuse the image error of their CPU twin (their radiosity differs by at most %.1e relative: "
            "float rounding, and the GL driver's own BC1 decoding where it is not the file's rule).\n",
            rep->gl_cpu_max_diff);
    fprintf(f, "- Total report time %.1f s.\n\n", rep->seconds);
}

/* report.md's table: one line per row, as results.csv. */
static void md_results(FILE *f, const radm_report *rep)
{
    fprintf(f, "## Results\n\n");
    fprintf(f,
            "| method | backend | bounces | order | sparse | bytes | bake s | ms/frame | rel. RMS vs exact "
            "| worst patch | image vs reference | T rel. Fro |\n");
    fprintf(f, "| --- | --- | ---: | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
    for (uint32_t i = 0; i < rep->row_count; i++) {
        const radm_report_row *r = &rep->rows[i];
        char bt[16], tf[32], a[32], b[32], cc[32];
        bounces_text(bt, sizeof bt, r->bounces);
        pct(a, sizeof a, r->rel_rms_vs_exact);
        pct(b, sizeof b, r->max_rel_vs_exact);
        pct(cc, sizeof cc, r->rel_rms_vs_reference);
        if (isfinite(r->transfer_rel_fro))
            snprintf(tf, sizeof tf, "%.4f", r->transfer_rel_fro);
        else
            snprintf(tf, sizeof tf, "-");
        fprintf(f, "| %s | %s | %s | %s | %s | %llu | %.2f | %.3f | %s | %s | %s | %s |\n", r->method, r->backend, bt,
                r->order, r->sparse, (unsigned long long)r->bytes, r->bake_seconds, r->ms_per_frame, a, b, cc, tf);
    }
}

/* The rows the claims compare: classical at K bounces and at one (CPU and
 * GL), BC1 in spatial order with its sparse part at 3 and infinite bounces,
 * float32 at 3; NULL where the run has none. */
typedef struct claim_rows {
    int K;
    const radm_report_row *cl, *cl1, *clg, *b3, *binf, *b3g, *f3;
} claim_rows;

static claim_rows find_claim_rows(const radm_report *rep, const radm_report_options *o)
{
    claim_rows c;
    c.K = o->classical_max > 0 ? o->classical_max : 3;
    c.cl = find(rep, "classical", "cpu", c.K, NULL, NULL);
    c.cl1 = find(rep, "classical", "cpu", 1, NULL, NULL);
    c.b3 = find(rep, "bc1", "cpu", 3, "spatial", "auto");
    c.binf = find(rep, "bc1", "cpu", -1, "spatial", "auto");
    c.clg = find(rep, "classical", "gl", c.K, NULL, NULL);
    c.b3g = find(rep, "bc1", "gl", 3, "spatial", "auto");
    c.f3 = find(rep, "float32", "cpu", 3, NULL, NULL);
    return c;
}

/* The paper's 6x, on the CPU: BC1 against classical at K bounces and at one. */
static void claim_cpu_speed(FILE *f, const claim_rows *c)
{
    const radm_report_row *cl = c->cl, *cl1 = c->cl1, *b3 = c->b3, *binf = c->binf;
    char d[32];
    const double s = cl->ms_per_frame / b3->ms_per_frame;
    fprintf(f,
            "- **Speed, CPU.** BC1 .radm (3 bounces, spatial order, sparse part) %.3f ms per frame "
            "against classical at %d bounces %.3f ms: **%.1fx %s**. ",
            b3->ms_per_frame, c->K, cl->ms_per_frame, s >= 1.0 ? s : 1.0 / s, s >= 1.0 ? "faster" : "slower");
    if (cl1)
        fprintf(f, "Against a single classical bounce (%.3f ms) it is %.1fx %s. ", cl1->ms_per_frame,
                cl1->ms_per_frame >= b3->ms_per_frame ? cl1->ms_per_frame / b3->ms_per_frame
                                                      : b3->ms_per_frame / cl1->ms_per_frame,
                cl1->ms_per_frame >= b3->ms_per_frame ? "faster" : "slower");
    fprintf(f,
            "The paper's 6x %s on this CPU at this N; the gap grows with the bounce count classical "
            "needs (the transfer costs one pass for any number of bounces, infinite included: %s ms).\n",
            s >= 6.0 ? "holds" : "does not hold",
            binf ? (snprintf(d, sizeof d, "%.3f", binf->ms_per_frame), d) : "n/a");
}

/* BC1 against the uncompressed float32 transfer it was made from. */
static void claim_float32(FILE *f, const claim_rows *c)
{
    const radm_report_row *f3 = c->f3, *b3 = c->b3;
    const double s = f3->ms_per_frame / b3->ms_per_frame;
    fprintf(f,
            "- **Against the uncompressed transfer.** float32 T (3 bounces, %.1fx the BC1 bytes) takes "
            "%.3f ms: BC1 is %.1fx %s. %s\n",
            (double)f3->bytes / (double)b3->bytes, f3->ms_per_frame, s >= 1.0 ? s : 1.0 / s,
            s >= 1.0 ? "faster" : "slower",
            s >= 1.0 ? "Reading 0.5 byte per entry instead of 12 pays for the decoding here."
                     : "At this N the float32 matrices still stream fast enough through OpenBLAS that "
                       "decoding BC1 costs more than the bytes it saves; BC1's gain here is memory, and "
                       "its speed edge over a stored T needs an N whose T outgrows the caches and memory "
                       "bandwidth (or a GPU's texture units doing the decoding).");
}

/* The paper's 6x on GL, with a word where GL is a software rasteriser. */
static void claim_gl_speed(FILE *f, const radm_report *rep, const claim_rows *c)
{
    const double s = c->clg->ms_per_frame / c->b3g->ms_per_frame;
    const int soft = strstr(rep->gl_renderer, "llvmpipe") || strstr(rep->gl_renderer, "softpipe");
    fprintf(f, "- **Speed, GL.** %.3f ms against classical GL at %d bounces %.3f ms: %.1fx %s%s\n",
            c->b3g->ms_per_frame, c->K, c->clg->ms_per_frame, s >= 1.0 ? s : 1.0 / s, s >= 1.0 ? "faster" : "slower",
            soft ? ". This GL is a software rasteriser (Mesa llvmpipe), not a GPU: the texture units "
                   "that decode BC1 for free on a GPU are emulated on the CPU here, so this says nothing "
                   "for or against the paper's GPU figure."
                 : ".");
}

/* The paper's "half the memory". */
static void claim_memory(FILE *f, const claim_rows *c)
{
    const double mr = (double)c->b3->bytes / (double)c->cl->bytes;
    fprintf(f,
            "- **Memory.** The BC1 transfer with its sparse part is %llu bytes for three channels against "
            "%llu bytes of float32 F: %.2f of it (1/%.1f). The paper's \"half the memory\" %s.\n",
            (unsigned long long)c->b3->bytes, (unsigned long long)c->cl->bytes, mr, 1.0 / mr,
            mr <= 0.5 ? "holds (with room to spare)" : "does not hold here");
}

/* The patch errors of BC1 (both bounce counts) and classical at K. */
static void claim_accuracy(FILE *f, const claim_rows *c)
{
    char a[32], b[32], cc[32];
    pct(a, sizeof a, c->binf->rel_rms_vs_exact);
    pct(b, sizeof b, c->cl->rel_rms_vs_exact);
    pct(cc, sizeof cc, c->b3 ? c->b3->rel_rms_vs_exact : NAN);
    fprintf(f,
            "- **Accuracy (patches).** BC1 with infinite bounces is %s from the exact solution, BC1 with "
            "3 bounces %s, classical at %d bounces %s: ",
            a, cc, c->K, b);
    fprintf(f, "%s\n",
            c->binf->rel_rms_vs_exact < c->cl->rel_rms_vs_exact
                ? "the compressed infinite-bounce transfer is more accurate than the classical "
                  "solver at the bounce count it was timed at (its error is the truncation)."
                : "classical is the more accurate here.");
}

/* The paper's "comparable image quality", against the floor and the noise. */
static void claim_image(FILE *f, const radm_report *rep, const radm_report_images *img)
{
    char a[32], b[32], cc[32], d[32];
    pct(a, sizeof a, img->method_error);
    pct(b, sizeof b, img->classical_error);
    pct(cc, sizeof cc, rep->image_floor);
    pct(d, sizeof d, rep->reference_noise_surface);
    const double ratio = img->method_error / img->classical_error;
    fprintf(f,
            "- **Image quality.** Against the path-traced reference (surface noise %s): %s for %s, %s for %s, "
            "%s for the exact patch solution. %s\n",
            d, a, img->method_name, b, img->classical_name, cc,
            ratio < 1.1 ? "Comparable or better image quality: the paper's claim holds; the remaining "
                          "difference is the patch model (the floor), not the compression."
                        : "The compressed transfer's image is visibly further from the reference than "
                          "classical's: the claim does not hold here.");
    if (rep->reference_noise_surface > 0.5 * rep->image_floor)
        fprintf(f, "  The reference's noise is not far below the floor: raise --spp to separate them.\n");
}

/* report.md's claims section: each claim the rows it needs allow. */
static void md_claims(FILE *f, const radm_report *rep, const radm_report_options *o, const radm_report_images *img)
{
    fprintf(f, "\n## Against the paper's claims\n\n");
    fprintf(f,
            "The paper claims the compressed transfer is 6x faster than classical radiosity on the GPU, "
            "takes half the memory, and gives comparable image quality. Here, with the numbers above:\n\n");
    const claim_rows c = find_claim_rows(rep, o);
    if (c.cl && c.b3) claim_cpu_speed(f, &c);
    if (c.f3 && c.b3) claim_float32(f, &c);
    if (c.clg && c.b3g) claim_gl_speed(f, rep, &c);
    if (c.cl && c.b3) claim_memory(f, &c);
    if (c.cl && c.binf) claim_accuracy(f, &c);
    if (isfinite(img->method_error) && isfinite(img->classical_error) && img->method) claim_image(f, rep, img);
}

/* report.md's figures section, with the reordering's measure per order. */
static void md_figures(FILE *f, const radm_report *rep)
{
    fprintf(f, "\n## Figures\n\n");
    fprintf(f,
            "![error against time](error_vs_time.png)\n\n![error against bytes](error_vs_bytes.png)\n\n"
            "![image error against time](image_error_vs_time.png)\n\n![images](images.png)\n\n");
    fprintf(f,
            "### Memory and speed\n\nThe matrix data a frame reads and the CPU time per frame, per method at "
            "three bounces, side by side (the paper's chart; the numbers are the table's):\n\n"
            "![memory and speed](memory_speed.png)\n\n");
    fprintf(f,
            "### The matrix before and after reordering\n\nThe transfer as the file stores it, log-scaled over "
            "six decades below its largest entry (black: zero), in patch order and in each order the bake can "
            "choose. BC1 codes 4 x 4 blocks with one palette each, so the smaller the steps between "
            "neighbouring entries the less it loses. Mean step between horizontally adjacent non-zero entries, "
            "in decades:");
    static const char *const names[3] = {"patch order", "spatial", "similarity"};
    for (int k = 0; k < 3; k++)
        if (isfinite(rep->neighbour_decades[k])) fprintf(f, " %s %.3f;", names[k], rep->neighbour_decades[k]);
    fprintf(f, "\n\n");
    static const char *const files[3] = {"matrix_none.png", "matrix_spatial.png", "matrix_similarity.png"};
    for (int k = 0; k < 3; k++) /* the pictures that were drawn (an empty matrix has none) */
        if (isfinite(rep->neighbour_decades[k])) fprintf(f, "![%s](%s) ", names[k], files[k]);
    fprintf(f, "\n");
}

static radm_result write_md(const radm_report *rep, const radm_report_options *o, const radm_report_images *img,
                            const char *dir, radm_error *err)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/report.md", dir);
    FILE *f = fopen(path, "w");
    if (!f) return radm_error_set(err, RADM_ERROR_IO, path, "report", UINT64_MAX, "cannot create the file");
    md_setup(f, rep, o);
    md_results(f, rep);
    md_claims(f, rep, o, img);
    md_figures(f, rep);
    int bad = ferror(f);
    if (fclose(f) != 0 || bad) return radm_error_set(err, RADM_ERROR_IO, path, "report", UINT64_MAX, "write failed");
    return RADM_OK;
}

radm_result radm_report_write(const radm_report *rep, const radm_report_options *opts, const radm_report_images *img,
                              const char *out_dir, radm_error *err)
{
    radm_result r = write_csv(rep, out_dir, err);
    if (r == RADM_OK && rep->row_count) r = write_plots(rep, out_dir, err);
    if (r == RADM_OK && rep->row_count) {
        char path[4200];
        snprintf(path, sizeof path, "%s/memory_speed.png", out_dir);
        r = radm_report_memory_speed_figure(path, rep, err);
    }
    if (r == RADM_OK && img->reference) r = write_images(img, out_dir, err);
    if (r == RADM_OK) r = write_md(rep, opts, img, out_dir, err);
    return r;
}
