/* report_run.c: the report's variant runner (radm_report.h). Built only when
 * the bake pipeline (tools/radm/pipeline.c) is in the tree. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/utsname.h>

#include <cblas.h>

#include "radm_pipeline.h"
#include "radm_classical.h"
#include "radm_image.h"
#include "radm/logcode.h"
#include "radm_reference.h"
#include "radm_render.h"
#include "radm/runtime.h"
#include "radm/runtime_gl.h"
#include "radm_scene.h"
#include "radm_common.h"
#include "report_internal.h"

#if defined(RADM_REPORT_HAVE_GL) || defined(RADM_RENDER_HAVE_GL_CONTEXT)
#include <epoxy/gl.h>
#include "gl_context.h"
#define HAVE_GL 1
#else
#define HAVE_GL 0
#endif

typedef struct run_ctx {
    const radm_scene *scene;
    radm_report_options o;
    radm_report *rep;
    uint32_t row_cap;
    uint32_t n;
    double *exact; /* n x 3, E + exact B */
    float *E;      /* n x 3 emission */
    float *albedo; /* n x 3 */
    float *B;      /* n x 3 scratch */
    float *ref;    /* reference image */
    uint8_t *mask; /* 1: the pixel sees an emitter (left out of the surface error) */
    float *img;    /* scratch image */
    float *img_method, *img_classical;
    int gl_ok;
    int nf; /* frames the last timing loop measured */
    double t_begin;
#if HAVE_GL
    radm_gl_context *gl;
#endif
} run_ctx;

/* "what (detail)" to the progress callback. */
static void progress(run_ctx *c, const char *what, const char *detail)
{
    if (!c->o.progress) return;
    char buf[200];
    snprintf(buf, sizeof buf, "%s (%s)", what, detail);
    c->o.progress(c->o.progress_user, buf);
}

static radm_report_row *new_row(run_ctx *c, const char *method, const char *backend, uint32_t bounces,
                                const char *order, const char *sparse)
{
    radm_report *r = c->rep;
    if (r->row_count == c->row_cap) {
        uint32_t cap = c->row_cap ? c->row_cap * 2 : 32;
        radm_report_row *rows = realloc(r->rows, cap * sizeof *rows);
        if (!rows) return NULL;
        r->rows = rows;
        c->row_cap = cap;
    }
    radm_report_row *row = &r->rows[r->row_count++];
    memset(row, 0, sizeof *row);
    snprintf(row->method, sizeof row->method, "%s", method);
    snprintf(row->backend, sizeof row->backend, "%s", backend);
    row->bounces = bounces == RADM_BOUNCES_INFINITE ? -1 : (int)bounces;
    snprintf(row->order, sizeof row->order, "%s", order);
    snprintf(row->sparse, sizeof row->sparse, "%s", sparse);
    row->rel_rms_vs_reference = NAN;
    row->rel_rms_vs_reference_all = NAN;
    row->transfer_rel_fro = NAN;
    const char *bn = bounces == RADM_BOUNCES_INFINITE ? "inf" : NULL;
    char bb[16];
    if (!bn) {
        snprintf(bb, sizeof bb, "%u", bounces);
        bn = bb;
    }
    if (strcmp(method, "classical") == 0)
        snprintf(row->label, sizeof row->label, "k=%u", bounces);
    else if (strcmp(method, "bc1") == 0)
        snprintf(row->label, sizeof row->label, "%.2s%s %s", order, strcmp(sparse, "none") == 0 ? "" : "+s", bn);
    else
        snprintf(row->label, sizeof row->label, "%s %s", method, bn);
    return row;
}

#define RUN_MIN_SECONDS 0.25
#define RUN_MAX_FRAMES  255

static size_t frame_slots(const run_ctx *c)
{
    return (size_t)(c->o.frames > RUN_MAX_FRAMES ? c->o.frames : RUN_MAX_FRAMES);
}

/* Whether to time frame f (f < 0: a warm-up frame): at least --frames, and
 * more while the row has run under RUN_MIN_SECONDS, so sub-millisecond rows
 * get a steadier median on a shared machine. Sets c->nf when it stops. */
static int timing(run_ctx *c, int f)
{
    if (f < 0) return 1;
    if (f == 0) c->t_begin = radm_monotonic_seconds();
    const int go =
        f < c->o.frames || ((size_t)f < frame_slots(c) && radm_monotonic_seconds() - c->t_begin < RUN_MIN_SECONDS);
    if (!go) c->nf = f;
    return go;
}

/* Error of B (n x 3, float) against the exact solution. */
static void exact_errors(run_ctx *c, const float *B, radm_report_row *row)
{
    const size_t v = (size_t)c->n * 3;
    row->rel_rms_vs_exact = radm_report_rel_rms(B, c->exact, v);
    double top = 0.0, worst = 0.0;
    for (uint32_t p = 0; p < c->n; p++) {
        double s = 0;
        for (int k = 0; k < 3; k++) s += c->exact[p * 3 + k] * c->exact[p * 3 + k];
        top = fmax(top, sqrt(s));
    }
    for (uint32_t p = 0; p < c->n; p++) {
        double s = 0, d = 0;
        for (int k = 0; k < 3; k++) {
            s += c->exact[p * 3 + k] * c->exact[p * 3 + k];
            double e = (double)B[p * 3 + k] - c->exact[p * 3 + k];
            d += e * e;
        }
        if (sqrt(s) > 1e-3 * top) worst = fmax(worst, sqrt(d / s));
    }
    row->max_rel_vs_exact = worst;
}

/* The render of radiosity B (n x 3) against the reference: into c->img. */
static void image_error(run_ctx *c, const radm_asset *asset, const float *B, const float *D, radm_report_row *row,
                        float **keep)
{
    const size_t v = (size_t)c->n * 3;
    float *ind = malloc(v * sizeof(float));
    if (!ind) return;
    for (size_t i = 0; i < v; i++) ind[i] = B[i] - c->E[i] - D[i];
    radm_render_options ro;
    memset(&ro, 0, sizeof ro);
    ro.width = c->o.width;
    ro.height = c->o.height;
    ro.camera = c->scene->camera_count ? 0 : -1;
    ro.threads = c->o.threads;
    radm_error err;
    memset(&err, 0, sizeof err);
    if (radm_render_patches(c->scene, asset, ind, &ro, c->img, NULL, &err) == RADM_OK) {
        const size_t px = (size_t)c->o.width * c->o.height * 3;
        double num = 0, den = 0, num_s = 0, den_s = 0;
        for (size_t i = 0; i < px; i++) {
            double d = (double)c->img[i] - c->ref[i];
            num += d * d;
            den += (double)c->ref[i] * c->ref[i];
            if (!c->mask[i / 3]) {
                num_s += d * d;
                den_s += (double)c->ref[i] * c->ref[i];
            }
        }
        row->rel_rms_vs_reference_all = den > 0 ? sqrt(num / den) : NAN;
        row->rel_rms_vs_reference = den_s > 0 ? sqrt(num_s / den_s) : NAN;
        if (keep && !*keep) {
            *keep = malloc(px * sizeof(float));
            if (*keep) memcpy(*keep, c->img, px * sizeof(float));
        }
    }
    free(ind);
}

/* ---- the rows --------------------------------------------------------------- */

static void run_classical(run_ctx *c, const radm_pipeline_result *pr, const radm_asset *asset, double ff_seconds)
{
    const uint32_t n = c->n;
    radm_classical *cl = NULL;
    radm_error err;
    if (radm_classical_create(pr->bake.F, n, c->albedo, c->o.threads, &cl, &err) != RADM_OK) return;
    double *t = malloc(sizeof(double) * frame_slots(c));
    for (int k = 1; k <= c->o.classical_max && t; k++) {
        radm_report_row *row = new_row(c, "classical", "cpu", k, "-", "-");
        if (!row) break;
        radm_classical_solve(cl, pr->direct, c->E, k, c->B); /* warm-up */
        for (int f = 0; timing(c, f); f++) {
            double t0 = radm_monotonic_seconds();
            radm_classical_solve(cl, pr->direct, c->E, k, c->B);
            t[f] = radm_monotonic_seconds() - t0;
        }
        row->ms_per_frame = radm_report_median(t, c->nf) * 1e3;
        row->bytes = (uint64_t)n * n * 4;
        row->bake_seconds = ff_seconds;
        exact_errors(c, c->B, row);
        image_error(c, asset, c->B, pr->direct, row, k == c->o.classical_max ? &c->img_classical : NULL);
    }
    radm_classical_destroy(cl);
#if HAVE_GL
    if (c->gl_ok) {
        radm_classical_gl *g = NULL;
        if (radm_classical_gl_create(pr->bake.F, n, c->albedo, &g, &err) == RADM_OK) {
            for (int k = 1; k <= c->o.classical_max && t; k++) {
                radm_report_row *row = new_row(c, "classical", "gl", k, "-", "-");
                if (!row) break;
                int ok = radm_classical_gl_solve(g, pr->direct, c->E, k, &err) == RADM_OK;
                for (int f = 0; ok && timing(c, f); f++) {
                    double t0 = radm_monotonic_seconds();
                    ok = radm_classical_gl_solve(g, pr->direct, c->E, k, &err) == RADM_OK;
                    t[f] = radm_monotonic_seconds() - t0;
                }
                if (!ok || radm_classical_gl_read(g, c->B, &err) != RADM_OK) {
                    c->rep->row_count--;
                    break;
                }
                row->ms_per_frame = radm_report_median(t, c->nf) * 1e3;
                row->bytes = (uint64_t)n * n * 4;
                row->bake_seconds = ff_seconds;
                exact_errors(c, c->B, row);
                /* GL's B equals the CPU's to float rounding: same image error. */
                const radm_report_row *twin = &c->rep->rows[c->rep->row_count - 1 - (uint32_t)c->o.classical_max];
                row->rel_rms_vs_reference = twin->rel_rms_vs_reference;
                row->rel_rms_vs_reference_all = twin->rel_rms_vs_reference_all;
            }
            radm_classical_gl_destroy(g);
        }
    }
#endif
    free(t);
}

/* B = E + D + T D with the uncompressed float32 T (n x n per channel). */
static void run_float32(run_ctx *c, const radm_pipeline_result *pr, const radm_asset *asset, double bake_seconds)
{
    const uint32_t n = c->n;
    const radm_transfer *tr = &pr->bake.transfer;
    radm_report_row *row = new_row(c, "float32", "cpu", tr->bounces, "-", "-");
    if (!row) return;
    const uint32_t m = tr->m;
    double *t = malloc(sizeof(double) * frame_slots(c));
    float *x = malloc(sizeof(float) * 3 * (m ? m : 1)), *y = malloc(sizeof(float) * 3 * (m ? m : 1));
    if (!t || !x || !y) {
        free(t);
        free(x);
        free(y);
        c->rep->row_count--;
        return;
    }
    for (int f = -1; timing(c, f); f++) {
        double t0 = radm_monotonic_seconds();
        /* T covers the patches that exchange light (tr->index): gather, multiply, scatter */
        for (uint32_t a = 0; a < m; a++)
            memcpy(x + 3 * (size_t)a, pr->direct + 3 * (size_t)tr->index[a], sizeof(float) * 3);
        if (m && tr->channels == 1) {
            cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, (int)m, 3, (int)m, 1.0f, tr->T[0], (int)m, x, 3,
                        0.0f, y, 3);
        } else if (m) {
            for (int k = 0; k < 3; k++)
                cblas_sgemv(CblasRowMajor, CblasNoTrans, (int)m, (int)m, 1.0f, tr->T[k], (int)m, x + k, 3, 0.0f, y + k,
                            3);
        }
        for (size_t i = 0; i < (size_t)n * 3; i++) c->B[i] = c->E[i] + pr->direct[i];
        for (uint32_t a = 0; a < m; a++)
            for (int k = 0; k < 3; k++) c->B[3 * (size_t)tr->index[a] + k] += y[3 * (size_t)a + k];
        if (f >= 0) t[f] = radm_monotonic_seconds() - t0;
    }
    free(x);
    row->ms_per_frame = radm_report_median(t, c->nf) * 1e3;
    row->bytes = (uint64_t)tr->channels * m * m * 4;
    row->bake_seconds = bake_seconds;
    row->transfer_rel_fro = 0.0;
    exact_errors(c, c->B, row);
    image_error(c, asset, c->B, pr->direct, row, NULL);
    free(t);
    free(y);
}

/* The file's dense part re-coded as one 8-bit log code per entry (no BC1):
 * storage (s, u) holds T[P[s]][P[u]], P the file's permutation. */
typedef struct log8_matrix {
    uint32_t m, ch;
    uint32_t *Q;         /* storage index -> T's row (T's rows are over tr->index) */
    uint8_t *code;       /* m x m x ch */
    float table[3][256]; /* the file's decoding table per channel */
} log8_matrix;

/* Q for the file's permutation; NULL when out of memory or when a stored
 * patch has no row in T (the file's matrix is the transfer's: never). */
static uint32_t *storage_rows(const radm_transfer *tr, const radm_asset *asset, uint32_t n)
{
    const uint32_t m = asset->meta.matrix_size;
    uint32_t *Q = malloc(sizeof *Q * (m ? m : 1)), *row_of = malloc(sizeof *row_of * (n ? n : 1));
    int mapped = Q && row_of;
    if (mapped) {
        for (uint32_t i = 0; i < n; i++) row_of[i] = UINT32_MAX;
        for (uint32_t a = 0; a < tr->m; a++) row_of[tr->index[a]] = a;
        for (uint32_t s = 0; s < m; s++) Q[s] = row_of[asset->perm[s]];
        for (uint32_t s = 0; s < m; s++)
            if (Q[s] == UINT32_MAX) mapped = 0;
    }
    free(row_of);
    if (!mapped) {
        free(Q);
        return NULL;
    }
    return Q;
}

/* The codes of T, the entries the file's sparse part holds split off as the
 * file splits them (clamped to the threshold, or zero). */
static void log8_encode(log8_matrix *L8, const radm_transfer *tr, const radm_asset *asset)
{
    const uint32_t m = L8->m, ch = L8->ch, tm = tr->m;
    for (uint32_t k = 0; k < ch; k++)
        radm_logcode_table(asset->meta.channel[k].vmax, asset->meta.channel[k].log_range, L8->table[k]);
    for (uint32_t s = 0; s < m; s++) {
        uint32_t sp = asset->has_sparse ? asset->sparse_row_start[s] : 0;
        const uint32_t se = asset->has_sparse ? asset->sparse_row_start[s + 1] : 0;
        for (uint32_t u = 0; u < m; u++) {
            int in_sparse = 0;
            while (sp < se && asset->sparse_col[sp] < u) sp++;
            if (sp < se && asset->sparse_col[sp] == u) in_sparse = 1;
            for (uint32_t k = 0; k < ch; k++) {
                float v = tr->T[tr->channels == 1 ? 0 : k][(size_t)L8->Q[s] * tm + L8->Q[u]];
                const float thr = asset->meta.channel[k].threshold;
                if (in_sparse) v = asset->meta.split == RADM_SPLIT_CLAMP ? fminf(v, thr) : 0.0f;
                L8->code[((size_t)s * m + u) * ch + k] = radm_logcode_encode(
                    v, asset->meta.channel[k].vmax, asset->meta.channel[k].log_range, NULL, NULL, NULL);
            }
        }
    }
}

/* Storage row s of the decoded matrix (dense codes plus the file's sparse
 * part) times the gathered direct light xs, into acc. */
static void log8_row(const log8_matrix *L8, const radm_asset *asset, uint32_t s, const float *xs, float *acc)
{
    const uint32_t m = L8->m, ch = L8->ch;
    const uint8_t *q = L8->code + (size_t)s * m * ch;
    acc[0] = acc[1] = acc[2] = 0.0f;
    if (ch == 3) {
        for (uint32_t u = 0; u < m; u++) {
            acc[0] += L8->table[0][q[u * 3]] * xs[u * 3];
            acc[1] += L8->table[1][q[u * 3 + 1]] * xs[u * 3 + 1];
            acc[2] += L8->table[2][q[u * 3 + 2]] * xs[u * 3 + 2];
        }
    } else {
        for (uint32_t u = 0; u < m; u++) {
            const float w = L8->table[0][q[u]];
            acc[0] += w * xs[u * 3];
            acc[1] += w * xs[u * 3 + 1];
            acc[2] += w * xs[u * 3 + 2];
        }
    }
    if (asset->has_sparse)
        for (uint32_t e = asset->sparse_row_start[s]; e < asset->sparse_row_start[s + 1]; e++) {
            const uint32_t u = asset->sparse_col[e];
            for (int k = 0; k < 3; k++)
                acc[k] += asset->sparse_value[(size_t)e * ch + (ch == 3 ? (uint32_t)k : 0)] * xs[u * 3 + k];
        }
}

/* One frame: B = E + D + T D with the decoded T, into c->B (xs, ys: m x 3
 * scratch). */
static void log8_frame(run_ctx *c, const log8_matrix *L8, const radm_pipeline_result *pr, const radm_asset *asset,
                       float *xs, float *ys)
{
    const uint32_t m = L8->m, *P = asset->perm;
    for (uint32_t u = 0; u < m; u++)
        for (int k = 0; k < 3; k++) xs[u * 3 + k] = pr->direct[(size_t)P[u] * 3 + k];
    for (uint32_t s = 0; s < m; s++) {
        float acc[3];
        log8_row(L8, asset, s, xs, acc);
        for (int k = 0; k < 3; k++) ys[s * 3 + k] = acc[k];
    }
    for (size_t i = 0; i < (size_t)c->n * 3; i++) c->B[i] = c->E[i] + pr->direct[i];
    for (uint32_t s = 0; s < m; s++)
        for (int k = 0; k < 3; k++) c->B[(size_t)P[s] * 3 + k] += ys[s * 3 + k];
}

/* Decoded vs uncompressed T (Frobenius over the matrix part). */
static double log8_transfer_error(const log8_matrix *L8, const radm_transfer *tr, const radm_asset *asset)
{
    const uint32_t m = L8->m, ch = L8->ch, tm = tr->m;
    double num = 0, den = 0;
    for (uint32_t s = 0; s < m; s++) {
        const uint32_t sb = asset->has_sparse ? asset->sparse_row_start[s] : 0;
        const uint32_t se = asset->has_sparse ? asset->sparse_row_start[s + 1] : 0;
        uint32_t sp = sb;
        for (uint32_t u = 0; u < m; u++) {
            while (sp < se && asset->sparse_col[sp] < u) sp++;
            for (uint32_t k = 0; k < ch; k++) {
                double v = tr->T[tr->channels == 1 ? 0 : k][(size_t)L8->Q[s] * tm + L8->Q[u]];
                double d = L8->table[k][L8->code[((size_t)s * m + u) * ch + k]];
                if (sp < se && asset->sparse_col[sp] == u) d += asset->sparse_value[(size_t)sp * ch + k];
                num += (d - v) * (d - v);
                den += v * v;
            }
        }
    }
    return den > 0 ? sqrt(num / den) : 0.0;
}

/* The dense part as 8-bit log codes per entry (no BC1), decoded through the
 * file's table each frame, plus the file's sparse part. */
static void run_log8(run_ctx *c, const radm_pipeline_result *pr, const radm_asset *asset, double bake_seconds)
{
    const radm_transfer *tr = &pr->bake.transfer;
    log8_matrix L8;
    L8.m = asset->meta.matrix_size;
    L8.ch = asset->meta.channel_count;
    const uint32_t m = L8.m, ch = L8.ch;
    L8.Q = storage_rows(tr, asset, c->n);
    L8.code = malloc((size_t)m * m * ch);
    float *xs = malloc(sizeof(float) * 3 * (m ? m : 1)), *ys = malloc(sizeof(float) * 3 * (m ? m : 1));
    double *t = malloc(sizeof(double) * frame_slots(c));
    if (!L8.code || !xs || !ys || !t || !L8.Q || m == 0) goto out;
    log8_encode(&L8, tr, asset);
    /* The first bake of each bounce count: spatial order, automatic sparse part. */
    radm_report_row *row = new_row(c, "log8", "cpu", tr->bounces, "spatial", asset->has_sparse ? "auto" : "none");
    if (!row) goto out;
    for (int f = -1; timing(c, f); f++) {
        double t0 = radm_monotonic_seconds();
        log8_frame(c, &L8, pr, asset, xs, ys);
        if (f >= 0) t[f] = radm_monotonic_seconds() - t0;
    }
    row->transfer_rel_fro = log8_transfer_error(&L8, tr, asset);
    row->ms_per_frame = radm_report_median(t, c->nf) * 1e3;
    row->bytes = (uint64_t)m * m * ch +
                 (asset->has_sparse ? (uint64_t)(m + 1) * 4 + (uint64_t)asset->sparse_nnz * (4 + 4 * ch) : 0);
    row->bake_seconds = bake_seconds;
    exact_errors(c, c->B, row);
    image_error(c, asset, c->B, pr->direct, row, NULL);
out:
    free(L8.Q);
    free(L8.code);
    free(xs);
    free(ys);
    free(t);
}

/* The .radm through the CPU runtime and the GL runtime. */
static void run_bc1(run_ctx *c, const radm_pipeline_result *pr, const radm_asset *asset, double bake_seconds,
                    const char *order, const char *sparse, int headline)
{
    const uint32_t bounces = pr->bake.transfer.bounces;
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_runtime *rt = NULL;
    double *t = malloc(sizeof(double) * frame_slots(c));
    radm_runtime_options ro = {0};
    ro.threads = c->o.threads <= RADM_RUNTIME_MAX_THREADS ? c->o.threads : 0u;
    if (!t || radm_runtime_create(asset, &ro, &rt, &err) != RADM_OK) {
        free(t);
        return;
    }
    radm_report_row *row = new_row(c, "bc1", "cpu", bounces, order, sparse);
    if (!row) {
        radm_runtime_destroy(rt);
        free(t);
        return;
    }
    if (radm_runtime_solve(rt, pr->direct, c->B, &err) != RADM_OK) {
        radm_runtime_destroy(rt);
        free(t);
        return;
    }
    for (int f = 0; timing(c, f); f++) {
        double t0 = radm_monotonic_seconds();
        radm_runtime_solve(rt, pr->direct, c->B, &err);
        t[f] = radm_monotonic_seconds() - t0;
    }
    radm_runtime_destroy(rt);
    row->ms_per_frame = radm_report_median(t, c->nf) * 1e3;
    row->bytes = radm_compressed_bytes(&pr->comp);
    row->bake_seconds = bake_seconds;
    row->transfer_rel_fro = pr->error.transfer_rel_fro;
    exact_errors(c, c->B, row);
    image_error(c, asset, c->B, pr->direct, row, headline ? &c->img_method : NULL);
#if HAVE_GL
    const double image_err = row->rel_rms_vs_reference, image_err_all = row->rel_rms_vs_reference_all;
    if (c->gl_ok) {
        radm_gl *gl = NULL;
        if (radm_gl_create(asset, radm_gl_context_get_proc, NULL, &gl, &err) == RADM_OK) {
            int ok = radm_gl_set_direct(gl, pr->direct, &err) == RADM_OK && radm_gl_solve(gl, 0, NULL, &err) == RADM_OK;
            for (int f = 0; ok && timing(c, f); f++) {
                glFinish();
                double t0 = radm_monotonic_seconds();
                ok = radm_gl_set_direct(gl, pr->direct, &err) == RADM_OK && radm_gl_solve(gl, 0, NULL, &err) == RADM_OK;
                glFinish();
                t[f] = radm_monotonic_seconds() - t0;
            }
            float *g = malloc(sizeof(float) * 3 * c->n);
            if (ok && g && radm_gl_read_radiosity(gl, g, &err) == RADM_OK) {
                radm_report_row *gr = new_row(c, "bc1", "gl", bounces, order, sparse);
                if (gr) {
                    gr->ms_per_frame = radm_report_median(t, c->nf) * 1e3;
                    gr->bytes = radm_compressed_bytes(&pr->comp);
                    gr->bake_seconds = bake_seconds;
                    gr->transfer_rel_fro = pr->error.transfer_rel_fro;
                    exact_errors(c, g, gr);
                    gr->rel_rms_vs_reference = image_err;
                    gr->rel_rms_vs_reference_all = image_err_all;
                    double scale = 0, worst = 0;
                    for (size_t i = 0; i < (size_t)c->n * 3; i++) scale = fmax(scale, fabs(c->B[i]));
                    for (size_t i = 0; i < (size_t)c->n * 3; i++)
                        worst = fmax(worst, fabs((double)g[i] - c->B[i]) / fmax(fabs(c->B[i]), 1e-3 * scale));
                    c->rep->gl_cpu_max_diff = fmax(c->rep->gl_cpu_max_diff, worst);
                    if (!c->rep->gl_renderer[0])
                        snprintf(c->rep->gl_renderer, sizeof c->rep->gl_renderer, "%s | %s", radm_gl_renderer(gl),
                                 radm_gl_version(gl));
                }
            }
            free(g);
            radm_gl_destroy(gl);
        }
    }
#endif
    free(t);
}

/* ---- the whole report --------------------------------------------------------- */

static void machine_text(char *buf, size_t size, uint32_t threads)
{
    char cpu[128] = "unknown CPU";
    FILE *f = fopen("/proc/cpuinfo", "r");
    if (f) {
        char line[256];
        while (fgets(line, sizeof line, f))
            if (strncmp(line, "model name", 10) == 0) {
                char *p = strchr(line, ':');
                if (p) {
                    p++;
                    while (*p == ' ') p++;
                    p[strcspn(p, "\n")] = 0;
                    snprintf(cpu, sizeof cpu, "%s", p);
                }
                break;
            }
        fclose(f);
    }
    struct utsname u;
    const uint32_t cores = radm_online_processors();
    if (uname(&u) == 0)
        snprintf(buf, size, "%s, %u cores online, %u threads used, %s %s", cpu, cores, threads, u.sysname, u.release);
    else
        snprintf(buf, size, "%s, %u cores online, %u threads used", cpu, cores, threads);
}

/* The matrix as the file stores it (storage order, by the file's
 * permutation), and for the spatial bake also in patch order (the order
 * before any reordering): matrix_ORDER.png. */
static radm_result matrix_figures(run_ctx *c, const radm_pipeline_result *pr, const radm_asset *asset, radm_order order,
                                  const char *out_dir, radm_report *rep, radm_error *err)
{
    (void)c;
    const radm_transfer *tr = &pr->bake.transfer;
    const uint32_t m = tr->m, n = pr->n;
    /* the identity order is drawn from the spatial bake, as "before" */
    if (m == 0 || asset->meta.matrix_size != m || order == RADM_ORDER_NONE) return RADM_OK;
    uint32_t *row_of = malloc(sizeof *row_of * (n ? n : 1)), *Q = malloc(sizeof *Q * m);
    if (!row_of || !Q) {
        free(row_of);
        free(Q);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, out_dir, "report", UINT64_MAX, "out of memory");
    }
    for (uint32_t i = 0; i < n; i++) row_of[i] = UINT32_MAX;
    for (uint32_t a = 0; a < m; a++) row_of[tr->index[a]] = a;
    int ok = 1;
    for (uint32_t s = 0; s < m; s++) {
        Q[s] = row_of[asset->perm[s]];
        ok &= Q[s] != UINT32_MAX;
    }
    radm_result r = RADM_OK;
    const float *const *T = (const float *const *)tr->T;
    for (int pass = 0; ok && r == RADM_OK && pass < 2; pass++) {
        const int identity = pass == 1;
        if (identity && order != RADM_ORDER_SPATIAL) break;
        if (identity)
            for (uint32_t s = 0; s < m; s++) Q[s] = s;
        const char *name = identity ? "none" : radm_order_name(order);
        const int slot = identity || order == RADM_ORDER_NONE ? 0 : order == RADM_ORDER_SPATIAL ? 1 : 2;
        char path[4200], title[96];
        snprintf(path, sizeof path, "%s/matrix_%s.png", out_dir, name);
        snprintf(title, sizeof title, "%s: %u x %u, log scale, 6 decades",
                 identity ? "patch order (before reordering)" : name, m, m);
        radm_report_matrix_stats st;
        r = radm_report_matrix_figure(path, title, T, tr->channels, m, Q, &st, err);
        if (r == RADM_OK) rep->neighbour_decades[slot] = st.neighbour_decades;
    }
    free(row_of);
    free(Q);
    return r;
}

/* The options with the defaults of radm_report.h where left 0. */
static void fill_defaults(radm_report_options *o)
{
    if (!o->patches) o->patches = 1000;
    if (!o->spp) o->spp = 2048;
    if (!o->width) o->width = 160;
    if (!o->height) o->height = 160;
    if (o->frames <= 0) o->frames = 9;
    if (o->classical_max <= 0) o->classical_max = 3;
    o->threads = radm_threads_resolve(o->threads);
    if (o->threads > 64) o->threads = 64;
}

/* The reference, the scratch render and the emitter mask; none on failure. */
static radm_result alloc_images(run_ctx *c, radm_error *err)
{
    const size_t px = (size_t)c->o.width * c->o.height * 3;
    c->ref = malloc(px * sizeof(float));
    c->img = malloc(px * sizeof(float));
    c->mask = calloc(px / 3, 1);
    if (c->ref && c->img && c->mask) return RADM_OK;
    free(c->ref);
    free(c->img);
    free(c->mask);
    c->ref = c->img = NULL;
    c->mask = NULL;
    return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "report", UINT64_MAX, "out of memory for %u x %u images",
                          c->o.width, c->o.height);
}

/* The path-traced reference into c->ref (and which pixels see an emitter),
 * its figures into the report, and reference.exr. */
static radm_result trace_reference(run_ctx *c, const char *out_dir, radm_error *err)
{
    progress(c, "path-tracing the reference", "two seeds");
    radm_pathtrace_options po;
    memset(&po, 0, sizeof po);
    po.width = c->o.width;
    po.height = c->o.height;
    po.camera = c->scene->camera_count ? 0 : -1;
    po.spp = c->o.spp;
    po.seed = 1;
    po.threads = c->o.threads;
    po.emitter_mask = c->mask;
    radm_pathtrace_stats ps;
    radm_result r = radm_pathtrace(c->scene, &po, c->ref, &ps, err);
    if (r != RADM_OK) return r;
    radm_report *rep = c->rep;
    rep->spp = c->o.spp;
    rep->width = c->o.width;
    rep->height = c->o.height;
    rep->reference_noise = ps.noise_rel;
    rep->reference_noise_surface = ps.noise_surface_rel;
    rep->reference_seconds = ps.seconds;
    rep->emitter_pixels = ps.emitter_pixels;
    char path[1200];
    snprintf(path, sizeof path, "%s/reference.exr", out_dir);
    return radm_image_write_exr(path, c->ref, c->o.width, c->o.height, err);
}

/* The bakes, per bounce count (3, infinite): the first is the headline one,
 * and the one float32, log8 and classical reuse; --quick keeps two. */
typedef struct bake_config {
    radm_order order;
    int sparse;
} bake_config;

static const bake_config bake_configs[6] = {{RADM_ORDER_SPATIAL, 1},    {RADM_ORDER_SPATIAL, 0},
                                            {RADM_ORDER_NONE, 1},       {RADM_ORDER_NONE, 0},
                                            {RADM_ORDER_SIMILARITY, 1}, {RADM_ORDER_SIMILARITY, 0}};
static const uint32_t bake_bounces[2] = {3, RADM_BOUNCES_INFINITE};

/* The image floor: the exact patch solution rendered as every row is. */
static void measure_image_floor(run_ctx *c, const radm_pipeline_result *pr, const radm_asset *asset)
{
    radm_report_row floor_row;
    memset(&floor_row, 0, sizeof floor_row);
    floor_row.rel_rms_vs_reference = NAN;
    float *Bx = malloc(sizeof(float) * 3 * c->n);
    if (Bx) {
        for (size_t i = 0; i < (size_t)c->n * 3; i++) Bx[i] = (float)c->exact[i];
        image_error(c, asset, Bx, pr->direct, &floor_row, NULL);
        free(Bx);
    }
    c->rep->image_floor = floor_row.rel_rms_vs_reference;
}

/* Once, from the first bake (every bake has the same patches): the emission,
 * the albedo, the exact float64 solution and the image floor. */
static radm_result solve_exact(run_ctx *c, const radm_pipeline_result *pr, const radm_asset *asset, radm_error *err)
{
    const uint32_t n = pr->n;
    radm_report *rep = c->rep;
    c->n = n;
    rep->n = n;
    rep->m = pr->m;
    rep->channels = pr->channels;
    c->exact = malloc(sizeof(double) * 3 * n);
    c->E = malloc(sizeof(float) * 3 * n);
    c->albedo = malloc(sizeof(float) * 3 * n);
    c->B = malloc(sizeof(float) * 3 * n);
    double *Dd = malloc(sizeof(double) * 3 * n);
    if (!c->exact || !c->E || !c->albedo || !c->B || !Dd) {
        free(Dd);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "report", UINT64_MAX, "out of memory for %u patches",
                              n);
    }
    for (uint32_t p = 0; p < n; p++)
        for (int k = 0; k < 3; k++) {
            c->E[p * 3 + k] = pr->bake.patches.patches[p].emission[k];
            c->albedo[p * 3 + k] = pr->bake.patches.patches[p].albedo[k];
            Dd[p * 3 + k] = pr->direct[p * 3 + k];
        }
    progress(c, "exact float64 solution", "LU");
    radm_result r = radm_reference_solve(pr->bake.F, &pr->bake.patches, Dd, c->exact, err);
    free(Dd);
    if (r != RADM_OK) return r;
    for (size_t i = 0; i < (size_t)n * 3; i++) c->exact[i] += c->E[i];
    rep->spectral_radius = pr->bake.transfer.spectral_radius;
    measure_image_floor(c, pr, asset);
    return RADM_OK;
}

/* Seconds of the form factors alone: every stage but the transfer and its
 * analysis (what classical needs before its first frame). */
static double form_factor_seconds(const radm_pipeline_result *pr)
{
    double s = 0.0;
    for (int i = 0; i < pr->bake.stage_count; i++)
        if (strcmp(pr->bake.stages[i].name, "transfer") != 0 && strcmp(pr->bake.stages[i].name, "analysis") != 0)
            s += pr->bake.stages[i].seconds;
    return s;
}

/* The rows of one bake: BC1 always; on the first bake of each bounce count
 * also float32 and log8, and classical once. */
static void run_rows(run_ctx *c, const radm_pipeline_result *pr, const radm_asset *asset, double bake_s, int bi, int ci)
{
    const bake_config *cfg = &bake_configs[ci];
    const char *order = radm_order_name(cfg->order);
    const char *sparse = cfg->sparse ? "auto" : "none";
    run_bc1(c, pr, asset, bake_s, order, sparse, bi == 1 && ci == 0);
    if (ci != 0) return;
    run_float32(c, pr, asset, pr->bake.seconds_total);
    run_log8(c, pr, asset, bake_s);
    if (bi == 0) run_classical(c, pr, asset, form_factor_seconds(pr));
}

/* Bake bi, ci (bake_bounces, bake_configs) and time its rows; the first bake
 * also solves the exact solution, the sparse ones of 3 bounces draw the
 * matrix figures. */
static radm_result bake_and_run(run_ctx *c, int bi, int ci, const char *out_dir, radm_error *err)
{
    const bake_config *cfg = &bake_configs[ci];
    radm_pipeline_options pipe;
    memset(&pipe, 0, sizeof pipe);
    pipe.bake.target_patches = c->o.patches;
    pipe.bake.bounces = bake_bounces[bi];
    pipe.bake.threads = c->o.threads;
    pipe.compress.threads = c->o.threads;
    pipe.compress.threshold = cfg->sparse ? 0.0 : INFINITY;
    pipe.order = cfg->order;
    pipe.feed = RADM_FEED_DIRECT;
    pipe.skip_exact = 1;
    char what[96];
    snprintf(what, sizeof what, "%s bounces, order %s, %s", bi ? "inf" : "3", radm_order_name(cfg->order),
             cfg->sparse ? "sparse auto" : "no sparse");
    progress(c, "baking", what);
    radm_pipeline_result pr;
    memset(&pr, 0, sizeof pr);
    const double t0 = radm_monotonic_seconds();
    radm_result r = radm_pipeline_run(c->scene, &pipe, &pr, err);
    const double bake_s = radm_monotonic_seconds() - t0;
    radm_asset asset;
    if (r == RADM_OK) r = radm_parse(pr.file, pr.file_size, &asset, err);
    if (r == RADM_OK && !c->exact)
        r = solve_exact(c, &pr, &asset, err);
    else if (r == RADM_OK && pr.n != c->n)
        r = radm_error_set(err, RADM_ERROR_INCONSISTENT, "", "report", UINT64_MAX,
                           "bakes of the same scene gave %u and %u patches", c->n, pr.n);
    if (r == RADM_OK && bi == 0 && ci == 0) c->rep->truncation3 = pr.bake.transfer.truncation;
    if (r == RADM_OK && bi == 0 && cfg->sparse) r = matrix_figures(c, &pr, &asset, cfg->order, out_dir, c->rep, err);
    if (r == RADM_OK) {
        progress(c, "timing", what);
        run_rows(c, &pr, &asset, bake_s, bi, ci);
    }
    radm_pipeline_result_free(&pr);
    return r;
}

/* report.md, results.csv and the figures, with the renders of the headline
 * BC1 row and of classical at its most bounces. */
static radm_result write_report(run_ctx *c, const char *out_dir, radm_error *err)
{
    const radm_report *rep = c->rep;
    progress(c, "writing the report", out_dir);
    radm_report_images img;
    memset(&img, 0, sizeof img);
    img.width = c->o.width;
    img.height = c->o.height;
    img.reference = c->ref;
    img.method = c->img_method;
    img.classical = c->img_classical;
    img.method_name = "BC1 .radm, inf bounces";
    static char cname[48];
    snprintf(cname, sizeof cname, "classical, %d bounces", c->o.classical_max);
    img.classical_name = cname;
    for (uint32_t i = 0; i < rep->row_count; i++) {
        const radm_report_row *w = &rep->rows[i];
        if (strcmp(w->method, "bc1") == 0 && w->bounces < 0 && strcmp(w->order, "spatial") == 0 &&
            strcmp(w->sparse, "auto") == 0 && strcmp(w->backend, "cpu") == 0)
            img.method_error = w->rel_rms_vs_reference;
        if (strcmp(w->method, "classical") == 0 && w->bounces == c->o.classical_max && strcmp(w->backend, "cpu") == 0)
            img.classical_error = w->rel_rms_vs_reference;
    }
    return radm_report_write(rep, &c->o, &img, out_dir, err);
}

static void free_ctx(run_ctx *c)
{
#if HAVE_GL
    if (c->gl) radm_gl_context_destroy(c->gl);
#endif
    free(c->ref);
    free(c->img);
    free(c->mask);
    free(c->img_method);
    free(c->img_classical);
    free(c->exact);
    free(c->E);
    free(c->albedo);
    free(c->B);
}

radm_result radm_report_run(const radm_scene *scene, const radm_report_options *opts, const char *out_dir,
                            radm_report *rep, radm_error *err)
{
    memset(rep, 0, sizeof *rep);
    for (int k = 0; k < 3; k++) rep->neighbour_decades[k] = NAN;
    const double t_start = radm_monotonic_seconds();
    run_ctx c;
    memset(&c, 0, sizeof c);
    c.scene = scene;
    c.o = *opts;
    c.rep = rep;
    fill_defaults(&c.o);
    machine_text(rep->machine, sizeof rep->machine, c.o.threads);
    radm_result r = alloc_images(&c, err);
    if (r != RADM_OK) return r;
    r = trace_reference(&c, out_dir, err);
#if HAVE_GL
    if (r == RADM_OK && !c.o.no_gl) {
        radm_error gerr;
        memset(&gerr, 0, sizeof gerr);
        c.gl_ok = radm_gl_context_create(&c.gl, &gerr) == RADM_OK;
    }
#endif
    const int config_count = c.o.quick ? 2 : 6;
    for (int bi = 0; r == RADM_OK && bi < 2; bi++)
        for (int ci = 0; r == RADM_OK && ci < config_count; ci++) r = bake_and_run(&c, bi, ci, out_dir, err);
    if (r == RADM_OK) {
        rep->seconds = radm_monotonic_seconds() - t_start;
        r = write_report(&c, out_dir, err);
    }
    free_ctx(&c);
    return r;
}

void radm_report_free(radm_report *rep)
{
    free(rep->rows);
    memset(rep, 0, sizeof *rep);
}
