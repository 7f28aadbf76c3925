/* The bake as a library (radm_pipeline.h): scene in, .radm bytes and the
 * error figures out. */
#include "radm_pipeline.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "radm/logcode.h"
#include "radm_reference.h"
#include "radm/runtime.h"
#include "radm_common.h"

void radm_pipeline_result_free(radm_pipeline_result *r)
{
    if (!r) return;
    radm_bake_result_free(&r->bake);
    radm_compressed_free(&r->comp);
    free(r->file);
    free(r->direct);
    free(r->radiosity);
    memset(r, 0, sizeof *r);
}

radm_patch *radm_pipeline_container_patches(const radm_patch_set *set, const uint8_t *in_matrix)
{
    radm_patch *out = calloc(set->count ? set->count : 1, sizeof *out);
    if (!out) return NULL;
    for (uint32_t i = 0; i < set->count; i++) {
        const radm_bake_patch *p = &set->patches[i];
        radm_patch *q = &out[i];
        for (int a = 0; a < 3; a++) {
            q->voxel[a] = (uint32_t)p->voxel[a];
            q->albedo[a] = p->albedo[a];
            q->emission[a] = p->emission[a];
            q->point[a] = p->point[a];
        }
        q->axis = p->axis;
        q->part = 0; /* one patch per voxel face */
        /* the container's area is at most the face's (SPEC 5.2); the bake's
         * is the surface the patch stands for, which a slope or a rough
         * surface makes larger */
        const double face = set->voxel_size * set->voxel_size;
        q->area = (float)fmin((double)p->area, face);
        q->flags = (uint8_t)((radm_bake_patch_emits(p) ? RADM_PATCH_EMITTER : 0) |
                             (in_matrix && in_matrix[i] ? RADM_PATCH_IN_MATRIX : 0));
    }
    return out;
}

typedef struct writer_state {
    radm_write_desc desc;
    radm_patch *patches;
    uint32_t *perm; /* storage -> patch index */
    const uint8_t **tiles;
    uint32_t *emitter_index;
    float *emitter_ff;
    radm_stat stats[16];
} writer_state;

static void writer_state_free(writer_state *w)
{
    free(w->patches);
    free(w->perm);
    free(w->tiles);
    free(w->emitter_index);
    free(w->emitter_ff);
}

static void add_stat(writer_state *w, const char *name, double value)
{
    if (w->desc.stat_count >= sizeof w->stats / sizeof w->stats[0] || !isfinite(value)) return;
    radm_stat *s = &w->stats[w->desc.stat_count++];
    memset(s, 0, sizeof *s);
    strncpy(s->name, name, sizeof s->name - 1);
    s->value = value;
    w->desc.stats = w->stats;
}

/* Relative RMS of a against b over patches (3 channels each), the worst
 * patch among those above 1e-3 of the brightest (|B|), and the worst among
 * those of at least RADM_LIT_SHARE of the mean |B| (worst_lit: the patches
 * whose light can be seen; a patch at 1e-3 of the brightest in a sunlit
 * scene is thousands of times below what the eye adapts to). */
#define RADM_LIT_SHARE 0.01
static void rel_error(const float *a, const double *b, uint32_t n, double *rms, double *worst, double *worst_lit)
{
    double num = 0, den = 0, bmax = 0, bsum = 0;
    for (uint32_t i = 0; i < n; i++) {
        double nb = 0;
        for (int c = 0; c < 3; c++) nb += b[i * 3 + c] * b[i * 3 + c];
        if (sqrt(nb) > bmax) bmax = sqrt(nb);
        bsum += sqrt(nb);
    }
    const double lit = n ? RADM_LIT_SHARE * bsum / n : 0.0;
    double w = 0, wl = 0;
    for (uint32_t i = 0; i < n; i++) {
        double nd = 0, nb = 0;
        for (int c = 0; c < 3; c++) {
            double d = (double)a[i * 3 + c] - b[i * 3 + c];
            nd += d * d;
            nb += b[i * 3 + c] * b[i * 3 + c];
        }
        num += nd;
        den += nb;
        if (!(nb > 0)) continue;
        const double e = sqrt(nd) / sqrt(nb);
        if (sqrt(nb) > 1e-3 * bmax && e > w) w = e;
        if (sqrt(nb) >= lit && e > wl) wl = e;
    }
    *rms = den > 0 ? sqrt(num / den) : (num > 0 ? INFINITY : 0.0);
    *worst = w;
    *worst_lit = wl;
}

/* The matrix the file stores: G with T = diag(albedo_c) G (META transfer =
 * irradiance). A row with albedo > 0 is T's row over the albedo; a row of
 * albedo 0 in a channel (T's row is 0 there, nothing is reflected) gets
 * G = F (I + T), its irradiance: F for the first bounce and F T for the
 * light that reaches its senders before. sub: matrix index -> patch index;
 * G[c] (m x m) holds Tsub[c] on entry. to_exitance = 1 turns it back. */
static void irradiance_form(float *const *G, uint32_t m, uint32_t channels, const uint32_t *sub,
                            const radm_patch_set *set, const float *F, uint32_t n, int to_exitance)
{
    for (uint32_t c = 0; c < channels; c++) {
        float *Gc = G[c];
        /* rows of albedo 0 first, from T as it is */
        for (uint32_t a = 0; a < m && !to_exitance; a++) {
            if (set->patches[sub[a]].albedo[c] > 0.0f) continue;
            float *row = Gc + (size_t)a * m;
            const float *frow = F + (size_t)sub[a] * n;
            for (uint32_t b = 0; b < m; b++) row[b] = frow[sub[b]];
            for (uint32_t k = 0; k < m; k++) {
                const float f = frow[sub[k]];
                if (f == 0.0f || set->patches[sub[k]].albedo[c] <= 0.0f) continue;
                const float *trow = Gc + (size_t)k * m; /* still T: its albedo is > 0 */
                for (uint32_t b = 0; b < m; b++) row[b] += f * trow[b];
            }
        }
        for (uint32_t a = 0; a < m; a++) {
            const float al = set->patches[sub[a]].albedo[c];
            float *row = Gc + (size_t)a * m;
            if (to_exitance) {
                for (uint32_t b = 0; b < m; b++) row[b] = al > 0.0f ? row[b] * al : 0.0f;
            } else if (al > 0.0f) {
                for (uint32_t b = 0; b < m; b++) row[b] /= al;
            }
        }
    }
}

/* The exact solution x = (I - M)^-1 d (float64) for an infinite-bounce
 * transfer, by iterative refinement on the float32 one: start from
 * x = d + albedo G d, then repeat r = d - (x - albedo F x), x += r + albedo G r
 * (G = F (I - M)^-1 makes I + albedo G the inverse to float32 precision, so
 * each step gains about six digits). O(m^2) per step instead of the O(m^3)
 * float64 LU. Patches outside the matrix see nothing: x = d. Returns the
 * final relative residual ||r|| / ||x||, or -1 when out of memory. */
static double refine_exact(const float *F, uint32_t n, const radm_patch_set *set, float *const *G, uint32_t channels,
                           const uint32_t *sub, uint32_t m, const double *d, double *x)
{
    memcpy(x, d, sizeof(double) * 3 * n);
    double *v = malloc(sizeof(double) * 3 * (m ? m : 1)), *r = malloc(sizeof(double) * 3 * (m ? m : 1));
    if (!v || !r) {
        free(v);
        free(r);
        return -1.0;
    }
    double res = 0;
    for (int it = 0; it < 5; it++) {
        /* r = d - x + albedo F x over the matrix (on the first pass x = 0: r = d) */
        for (uint32_t a = 0; a < m; a++)
            for (int c = 0; c < 3; c++)
                r[3 * a + c] = d[3 * (size_t)sub[a] + c] - (it ? x[3 * (size_t)sub[a] + c] : 0.0);
        if (it) {
            for (uint32_t a = 0; a < m; a++) {
                const float *frow = F + (size_t)sub[a] * n;
                double acc[3] = {0, 0, 0};
                for (uint32_t b = 0; b < m; b++) {
                    const double f = frow[sub[b]];
                    for (int c = 0; c < 3; c++) acc[c] += f * x[3 * (size_t)sub[b] + c];
                }
                for (int c = 0; c < 3; c++) r[3 * a + c] += set->patches[sub[a]].albedo[c] * acc[c];
            }
        }
        /* x += r + albedo G r */
        double rn = 0, xn = 0;
        for (uint32_t a = 0; a < m; a++) {
            for (int c = 0; c < 3; c++) {
                const float *grow = G[channels == 1 ? 0 : c] + (size_t)a * m;
                double acc = 0;
                for (uint32_t b = 0; b < m; b++) acc += (double)grow[b] * r[3 * b + c];
                v[3 * a + c] = r[3 * a + c] + set->patches[sub[a]].albedo[c] * acc;
                rn += r[3 * a + c] * r[3 * a + c];
            }
        }
        for (uint32_t a = 0; a < m; a++)
            for (int c = 0; c < 3; c++) {
                double *xi = &x[3 * (size_t)sub[a] + c];
                *xi = (it ? *xi : 0.0) + v[3 * a + c];
                xn += *xi * *xi;
            }
        res = xn > 0 ? sqrt(rn / xn) : 0.0;
        if (it && res < 1e-13) break;
    }
    free(v);
    free(r);
    return res;
}

radm_result radm_pipeline_run(const radm_scene *scene, const radm_pipeline_options *opts, radm_pipeline_result *r,
                              radm_error *err)
{
    memset(r, 0, sizeof *r);
    radm_result rc = radm_bake_run(scene, &opts->bake, &r->bake, err);
    if (rc != RADM_OK) return rc;
    return radm_pipeline_finish(scene, opts, r, err);
}

radm_result radm_pipeline_order(const radm_patch_set *set, const uint32_t *sub, uint32_t m, radm_order order,
                                const float *const *T, uint32_t channels, uint32_t *perm_sub, radm_error *err)
{
    float(*centre)[3] = malloc((size_t)(m ? m : 1) * sizeof *centre);
    uint8_t *axis = malloc(m ? m : 1);
    if (!centre || !axis) {
        free(centre);
        free(axis);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, NULL, "order", UINT64_MAX, "out of memory");
    }
    for (uint32_t a = 0; a < m; a++) {
        memcpy(centre[a], set->patches[sub[a]].point, sizeof centre[a]);
        axis[a] = set->patches[sub[a]].axis;
    }
    radm_result rc = radm_reorder(order, m, (const float(*)[3])centre, axis, T, channels, perm_sub, err);
    free(centre);
    free(axis);
    return rc;
}

radm_result radm_pipeline_finish(const radm_scene *scene, const radm_pipeline_options *opts, radm_pipeline_result *r,
                                 radm_error *err)
{
    return radm_pipeline_finish_compressed(scene, opts, r, NULL, err);
}

/* What the stages of radm_pipeline_finish_compressed share. */
typedef struct finish_state {
    const radm_scene *scene;
    const radm_pipeline_options *opts;
    const radm_pipeline_matrix *mx;
    radm_pipeline_result *r;
    radm_feed feed;
    const radm_patch_set *set;
    const radm_transfer *tr;
    const float *F;
    const uint32_t *sub; /* matrix index -> patch index (the transfer's) */
    uint32_t n, m;
    uint8_t *in_matrix;
    float *Tsub[3];
    int g_form; /* Tsub holds G */
    writer_state w;
    radm_asset asset;
    radm_runtime *rt;
    double *bref;
    float *dp;
    double budget;          /* > 0: the automatic threshold's bytes per entry (--max-bytes) */
    int no_row_corrections; /* 1: none (--max-bytes) */
} finish_state;

static void finish_state_free(finish_state *f)
{
    radm_runtime_destroy(f->rt);
    if (f->g_form) irradiance_form(f->Tsub, f->m, f->r->channels, f->sub, f->set, f->F, f->n, 1);
    free(f->in_matrix);
    free(f->bref);
    free(f->dp);
    writer_state_free(&f->w);
}

/* RADM_ERROR_CANCELLED when the caller's callback asks the bake to stop. */
static radm_result check_cancel(const radm_bake_options *bo, radm_error *err)
{
    if (bo->cancel && bo->cancel(bo->cancel_user))
        return radm_error_set(err, RADM_ERROR_CANCELLED, NULL, "bake", UINT64_MAX, "cancelled");
    return RADM_OK;
}

static radm_result out_of_memory(radm_error *err)
{
    return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, NULL, "bake", UINT64_MAX, "out of memory");
}

/* Which patches take part: the transfer's (radm_transfer_select). */
static void take_matrix(finish_state *f)
{
    radm_pipeline_result *r = f->r;
    double t0 = radm_monotonic_seconds();
    f->m = f->tr->m;
    for (uint32_t a = 0; a < f->m; a++) f->in_matrix[f->sub[a]] = 1;
    r->m = f->m;
    for (uint32_t c = 0; c < r->channels; c++) f->Tsub[c] = f->tr->T[c];
    /* The irradiance form (in place in T, turned back at the end for the
     * callers that read T). */
    if (f->m > 0 && !f->tr->irradiance) {
        irradiance_form(f->Tsub, f->m, r->channels, f->sub, f->set, f->F, f->n, 0);
        f->g_form = 1;
    }
    r->seconds_matrix = radm_monotonic_seconds() - t0;
}

radm_result radm_pipeline_emitter_irradiance(const radm_patch_set *set, const uint32_t *sub, uint32_t m, const float *F,
                                             uint32_t n, const float *emitter_ff, float **out, radm_error *err)
{
    *out = NULL;
    if (!set->has_emission || (!F && !emitter_ff)) return RADM_OK;
    uint32_t k = 0;
    for (uint32_t b = 0; b < m; b++) k += radm_bake_patch_emits(&set->patches[sub[b]]);
    if (!k) return RADM_OK;
    float *e = calloc((size_t)m * 3, sizeof *e);
    if (!e) return out_of_memory(err);
    for (uint32_t b = 0, ke = 0; b < m; b++) {
        const radm_bake_patch *pe = &set->patches[sub[b]];
        if (!radm_bake_patch_emits(pe)) continue;
        for (uint32_t a = 0; a < m; a++) {
            const float ff = F ? F[(size_t)sub[a] * n + sub[b]] : emitter_ff[(size_t)ke * m + a];
            for (int c = 0; c < 3; c++) e[(size_t)a * 3 + c] += ff * pe->emission[c];
        }
        ke++;
    }
    *out = e;
    return RADM_OK;
}

/* The storage order and the compression of the matrix held here into r->comp. */
static radm_result compress_matrix(finish_state *f, radm_error *err)
{
    const radm_pipeline_options *opts = f->opts;
    radm_pipeline_result *r = f->r;
    const uint32_t m = f->m;
    double t0 = radm_monotonic_seconds();
    uint32_t *perm_sub = malloc((size_t)m * sizeof *perm_sub);
    radm_result rc = perm_sub
                         ? radm_pipeline_order(f->set, f->sub, m, opts->order, (const float *const *)f->Tsub,
                                               r->channels, perm_sub, err)
                         : radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, NULL, "order", UINT64_MAX, "out of memory");
    r->seconds_order = radm_monotonic_seconds() - t0;
    if (rc != RADM_OK) {
        free(perm_sub);
        return rc;
    }
    radm_compress_options co = opts->compress;
    if (!co.threads) co.threads = opts->bake.threads;
    if (f->budget > 0) co.max_bytes_per_entry = f->budget;
    if (f->no_row_corrections) co.no_row_corrections = 1;
    float *w = NULL, *emit = NULL;
    if (f->feed == RADM_FEED_DIRECT)
        rc = radm_pipeline_emitter_irradiance(f->set, f->sub, m, f->F, f->n, NULL, &emit, err);
    if (rc == RADM_OK) rc = radm_pipeline_default_sender_weights(f->scene, f->set, f->sub, m, emit, &co, &w, err);
    free(emit);
    if (rc == RADM_OK) rc = radm_compress((const float *const *)f->Tsub, m, r->channels, perm_sub, &co, &r->comp, err);
    r->seconds_compress = r->comp.seconds;
    free(w);
    free(perm_sub);
    return rc;
}

/* Order and compression (unless the caller has compressed already), and the
 * storage -> patch permutation the container keeps. */
static radm_result order_and_compress(finish_state *f, radm_error *err)
{
    const radm_bake_options *bo = &f->opts->bake;
    if (bo->progress && !f->mx) bo->progress(bo->progress_user, "compress", 0.0);
    f->w.perm = calloc(f->m ? f->m : 1, sizeof *f->w.perm);
    if (!f->w.perm) return out_of_memory(err);
    if (f->m > 0 && !f->mx) {
        radm_result rc = compress_matrix(f, err);
        if (rc != RADM_OK) return rc;
    }
    for (uint32_t s = 0; s < f->m; s++) f->w.perm[s] = f->sub[f->r->comp.perm[s]];

    if (bo->progress && !f->mx) bo->progress(bo->progress_user, "compress", 1.0);
    return RADM_OK;
}

/* META: the grid, the bounds and the compression's parameters (valid ones
 * without a matrix). */
static void fill_meta(const finish_state *f, radm_meta *meta)
{
    const radm_pipeline_result *r = f->r;
    const radm_compressed *comp = &r->comp;
    const radm_patch_set *set = f->set;
    const uint32_t m = f->m;
    meta->patch_count = f->n;
    meta->matrix_size = m;
    meta->channel_count = r->channels;
    meta->bounces = f->tr->bounces == RADM_BOUNCES_INFINITE ? RADM_BOUNCES_INFINITE : (uint32_t)f->tr->bounces;
    meta->feed = (uint32_t)f->feed;
    meta->transfer = RADM_TRANSFER_IRRADIANCE;
    meta->split = m ? (uint32_t)comp->split : (uint32_t)RADM_SPLIT_ZERO;
    meta->dense_codec = RADM_CODEC_BC1;
    meta->bc1_decoder = m ? (uint32_t)comp->decoder
                          : (uint32_t)(f->opts->compress.decoder ? f->opts->compress.decoder : RADM_BC1_DECODER_D3D10);
    meta->tile_size = m ? comp->tile_size : 4;
    meta->voxel_size = (float)set->voxel_size;
    for (int a = 0; a < 3; a++) {
        meta->grid_origin[a] = (float)set->origin[a];
        meta->grid_dims[a] = set->dims[a];
        meta->bounds_min[a] = f->scene->bounds_min[a];
        meta->bounds_max[a] = f->scene->bounds_max[a];
    }
    for (uint32_t c = 0; c < r->channels; c++) {
        if (m && comp->vmax[c] > 0) {
            meta->channel[c].vmax = comp->vmax[c];
            meta->channel[c].log_range = comp->log_range[c];
            /* "nothing sparse" is +inf in the library; the file keeps it finite */
            meta->channel[c].threshold = isfinite(comp->threshold) ? comp->threshold : FLT_MAX;
        } else {
            /* no matrix, or a transfer that is all zero (an all-black scene):
             * every code is 0 and decodes to 0 whatever the scale; the file
             * still needs a valid one */
            meta->channel[c].vmax = 1.0f;
            meta->channel[c].log_range = RADM_LOGCODE_PAPER_RANGE;
            meta->channel[c].threshold = FLT_MAX;
        }
    }
}

/* The dense tiles present and the sparse part, as the writer takes them. */
static radm_result attach_matrix(writer_state *w, const radm_compressed *comp, radm_error *err)
{
    uint32_t tiles = comp->tiles_per_side * comp->tiles_per_side;
    w->tiles = calloc(tiles, sizeof *w->tiles);
    if (!w->tiles) return out_of_memory(err);
    for (uint32_t t = 0; t < tiles; t++)
        if (comp->tile_present[t]) w->tiles[t] = comp->blocks + comp->tile_offset[t];
    w->desc.tile_blocks = w->tiles;
    if (comp->nnz) {
        w->desc.sparse_row_start = comp->row_start;
        w->desc.sparse_col = comp->col;
        w->desc.sparse_value = comp->value;
    }
    return RADM_OK;
}

/* Emitter columns: with feed = direct the runtime computes the direct light
 * of emissive surfaces from these exact form factors, outside the lossy
 * matrix; without emissive patches (or with feed = emission) none. *count:
 * the columns written. */
static radm_result attach_emitter_columns(finish_state *f, uint32_t *count, radm_error *err)
{
    writer_state *w = &f->w;
    const radm_pipeline_result *r = f->r;
    const radm_patch_set *set = f->set;
    const uint32_t m = f->m, n = f->n;
    const float *F = f->F;
    uint32_t k = 0;
    *count = 0;
    if (f->feed != RADM_FEED_DIRECT || !set->has_emission) return RADM_OK;
    for (uint32_t s = 0; s < m; s++) k += radm_bake_patch_emits(&set->patches[w->perm[s]]);
    *count = k;
    if (!k) return RADM_OK;
    w->emitter_index = malloc((size_t)k * sizeof *w->emitter_index);
    w->emitter_ff = malloc((size_t)k * m * sizeof *w->emitter_ff);
    if (!w->emitter_index || !w->emitter_ff)
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, NULL, "bake", UINT64_MAX,
                              "out of memory for %u emitter columns", k);
    /* F's columns, or (distributed: no F here) the bake's emitter
     * columns, row e of which is the e-th emitter in matrix order */
    uint32_t *col_of = NULL;
    if (!F) {
        col_of = malloc((size_t)m * sizeof *col_of);
        if (!col_of || r->bake.emitter_count != k || !r->bake.emitter_ff) {
            free(col_of);
            return radm_error_set(err, col_of ? RADM_ERROR_INVALID_ARGUMENT : RADM_ERROR_OUT_OF_MEMORY, NULL, "bake",
                                  UINT64_MAX, "the emitter columns are missing");
        }
        for (uint32_t a = 0, e = 0; a < m; a++)
            col_of[a] = radm_bake_patch_emits(&set->patches[f->sub[a]]) ? e++ : UINT32_MAX;
    }
    uint32_t e = 0;
    for (uint32_t s = 0; s < m; s++) {
        uint32_t pe = w->perm[s];
        if (!radm_bake_patch_emits(&set->patches[pe])) continue;
        w->emitter_index[e] = s;
        if (F) {
            for (uint32_t row = 0; row < m; row++)
                w->emitter_ff[(size_t)e * m + row] = F[(size_t)w->perm[row] * n + pe];
        } else {
            const float *fe = r->bake.emitter_ff + (size_t)col_of[r->comp.perm[s]] * m;
            for (uint32_t row = 0; row < m; row++) w->emitter_ff[(size_t)e * m + row] = fe[r->comp.perm[row]];
        }
        e++;
    }
    free(col_of);
    w->desc.emitter_count = k;
    w->desc.emitter_index = w->emitter_index;
    w->desc.emitter_ff = w->emitter_ff;
    return RADM_OK;
}

/* The container, first without the error figures: the verify reads it. */
static radm_result write_container(finish_state *f, radm_error *err)
{
    const radm_pipeline_options *opts = f->opts;
    radm_pipeline_result *r = f->r;
    writer_state *w = &f->w;
    double t0 = radm_monotonic_seconds();
    w->patches = radm_pipeline_container_patches(f->set, f->in_matrix);
    if (!w->patches) return out_of_memory(err);
    fill_meta(f, &w->desc.meta);
    w->desc.patches = w->patches;
    w->desc.perm = w->perm;
    radm_result rc = RADM_OK;
    if (f->m && (rc = attach_matrix(w, &r->comp, err)) != RADM_OK) return rc;
    uint32_t k = 0;
    if ((rc = attach_emitter_columns(f, &k, err)) != RADM_OK) return rc;
    r->emitters = k;
    const radm_receivers *rv = &r->bake.receivers;
    if (rv->count) {
        w->desc.receiver_count = rv->count;
        w->desc.receiver_subdiv = rv->subdiv;
        w->desc.receiver_rays = rv->rays;
        w->desc.receiver_scale = rv->scale;
        w->desc.receiver_slot = rv->slot;
        w->desc.receiver_first = rv->first;
        w->desc.receiver_patch = rv->patch;
        w->desc.receiver_weight = rv->weight;
    }
    if (opts->tool_version) {
        w->desc.tool_version = opts->tool_version;
        w->desc.options = opts->options_text;
        memcpy(w->desc.scene_hash, opts->scene_hash, 32);
    }
    rc = radm_write_memory(&w->desc, &r->file, &r->file_size, err);
    r->seconds_write = radm_monotonic_seconds() - t0;
    return rc;
}

/* --max-bytes: the container made again under less for the sparse part
 * until it fits, the row corrections left out first, then the automatic
 * threshold's budget cut to the room left; or RADM_ERROR_TOO_LARGE naming
 * the patches that would fit. STAT, written after, has FIT_RESERVE. */
#define FIT_RESERVE 2048u
static radm_result fit_bytes(finish_state *f, radm_error *err)
{
    const uint64_t limit = f->opts->bake.max_bytes;
    radm_pipeline_result *r = f->r;
    if (!limit) return RADM_OK;
    for (int tries = 0; r->file_size + FIT_RESERVE > limit && f->m > 0 && !f->mx && tries < 3; tries++) {
        const double mm = (double)f->m * f->m;
        const uint64_t sparse =
            r->comp.nnz ? 4ull * (f->m + 1ull) + (uint64_t)r->comp.nnz * 4ull * (1ull + r->channels) : 0;
        const double room = (double)limit - FIT_RESERVE - ((double)r->file_size - (double)sparse);
        f->no_row_corrections = 1;
        if (tries > 0) {
            /* the dense blocks as now, the sparse part in the room left, 2% held back */
            f->budget = ((double)r->comp.blocks_bytes + 0.98 * (room > 0 ? room : 0.0)) / mm;
            if (!(f->budget > 0)) f->budget = 1e-9;
        }
        writer_state_free(&f->w);
        memset(&f->w, 0, sizeof f->w);
        radm_compressed_free(&r->comp);
        free(r->file);
        r->file = NULL;
        r->file_size = 0;
        radm_result rc = order_and_compress(f, err);
        if (rc == RADM_OK) rc = write_container(f, err);
        if (rc != RADM_OK) return rc;
    }
    if (r->file_size + FIT_RESERVE <= limit) return RADM_OK;
    /* the file grows about as the patches' square past its fixed 8 KiB */
    const double over = (double)r->file_size - 8192.0, room = (double)limit - 8192.0;
    const double fit = over > 0.0 && room > 0.0 ? (double)f->n * sqrt(room / over) * 0.95 : 0.0;
    return radm_error_set(err, RADM_ERROR_TOO_LARGE, NULL, "--max-bytes", UINT64_MAX,
                          "the .radm takes %llu bytes with %u patches (%u in the matrix), over the %llu of "
                          "--max-bytes: about %u patches would fit (--patches %u, or more bytes)",
                          (unsigned long long)(r->file_size + FIT_RESERVE), f->n, f->m, (unsigned long long)limit,
                          (unsigned)fit, (unsigned)fit);
}

/* The file through the real runtime: D of the scene's lights and its B. */
static radm_result run_runtime(finish_state *f, radm_error *err)
{
    const radm_scene *scene = f->scene;
    radm_pipeline_result *r = f->r;
    const uint32_t n = f->n;
    radm_result rc = radm_parse(r->file, r->file_size, &f->asset, err);
    if (rc == RADM_OK) {
        radm_runtime_options ro = {0};
        ro.threads = f->opts->bake.threads;
        if (ro.threads > RADM_RUNTIME_MAX_THREADS) ro.threads = RADM_RUNTIME_MAX_THREADS;
        rc = radm_runtime_create(&f->asset, &ro, &f->rt, err);
    }
    if (rc != RADM_OK) return rc;
    r->direct = calloc((size_t)n * 3, sizeof(float));
    r->radiosity = calloc((size_t)n * 3, sizeof(float));
    f->bref = calloc((size_t)n * 3, sizeof(double));
    f->dp = calloc((size_t)n * 3, sizeof(float));
    if (!r->direct || !r->radiosity || !f->bref || !f->dp) return out_of_memory(err);
    rc = radm_direct_light(f->rt, scene->lights, scene->light_count, 0, r->direct, err);
    if (rc != RADM_OK) return rc;
    return radm_runtime_solve(f->rt, r->direct, r->radiosity, err);
}

/* The same frame with the uncompressed transfer, in float64. */
static radm_result error_vs_uncompressed(finish_state *f, radm_error *err)
{
    radm_pipeline_result *r = f->r;
    const radm_patch_set *set = f->set;
    const radm_pipeline_matrix *mx = f->mx;
    const uint32_t n = f->n, m = f->m;
    const uint32_t *sub = f->sub;
    double *bref = f->bref;
    radm_result rc = RADM_OK;
    const int grey = r->channels == 1;
    for (uint32_t i = 0; i < n; i++) {
        for (int c = 0; c < 3; c++) {
            double b = r->direct[i * 3 + c];
            if (f->feed == RADM_FEED_DIRECT) b += set->patches[i].emission[c];
            bref[i * 3 + c] = b;
        }
    }
    double *acc = mx && m ? malloc(sizeof(double) * 3 * m) : NULL;
    if (mx && m && (!acc || (rc = mx->apply(mx->user, r->direct, acc, err)) != RADM_OK)) {
        free(acc);
        return rc == RADM_OK ? out_of_memory(err) : rc;
    }
    for (uint32_t a = 0; a < m; a++) {
        uint32_t i = sub[a];
        for (int c = 0; c < 3; c++) {
            double v = 0;
            if (acc) {
                v = acc[3 * (size_t)a + c];
            } else {
                const float *Grow = f->Tsub[grey ? 0 : c] + (size_t)a * m;
                for (uint32_t b = 0; b < m; b++) v += (double)Grow[b] * r->direct[sub[b] * 3 + c];
            }
            bref[i * 3 + c] += (double)set->patches[i].albedo[c] * v;
        }
    }
    free(acc);
    rel_error(r->radiosity, bref, n, &r->error.radiosity_rel_rms, &r->error.radiosity_max_rel,
              &r->error.radiosity_max_rel_lit);
    r->error.transfer_rel_fro = 0;
    if (m)
        r->error.transfer_rel_fro =
            mx ? r->comp.rows_rel_fro : radm_compressed_rel_fro(&r->comp, (const float *const *)f->Tsub);
    return RADM_OK;
}

/* bexact = (I - M)^-1 dexact: refined on the transfer for infinite bounces,
 * the float64 reference solve otherwise. */
static radm_result solve_exact(finish_state *f, const double *dexact, double *bexact, radm_error *err)
{
    radm_pipeline_result *r = f->r;
    if (f->tr->bounces == RADM_BOUNCES_INFINITE && f->m > 0) {
        double res = refine_exact(f->F, f->n, f->set, f->Tsub, r->channels, f->sub, f->m, dexact, bexact);
        if (res < 0)
            return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, NULL, "exact solution", UINT64_MAX, "out of memory");
        r->error.exact_residual = res;
        return RADM_OK;
    }
    radm_result rc = radm_reference_solve(f->F, f->set, dexact, bexact, err);
    if (rc != RADM_OK) return rc;
    r->error.exact_residual = 0;
    return RADM_OK;
}

/* The exact solution of the same patch model: B = (I - M)^-1 (E + albedo
 * * punctual irradiance), float64, all bounces. */
static radm_result error_vs_exact(finish_state *f, radm_error *err)
{
    radm_pipeline_result *r = f->r;
    const uint32_t n = f->n;
    r->error.exact_rel_rms = r->error.exact_max_rel = r->error.uncompressed_exact_rel_rms = NAN;
    if (f->opts->skip_exact || n == 0 || !f->F) return RADM_OK; /* the distributed bake keeps no F here */
    double *dexact = calloc((size_t)n * 3, sizeof(double));
    double *bexact = calloc((size_t)n * 3, sizeof(double));
    radm_result rc = RADM_OK;
    if (!dexact || !bexact) {
        rc = radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, NULL, "exact solution", UINT64_MAX, "out of memory");
        goto done;
    }
    rc = radm_direct_light(f->rt, f->scene->lights, f->scene->light_count, RADM_DIRECT_NO_EMISSIVE, f->dp, err);
    if (rc != RADM_OK) goto done;
    for (uint32_t i = 0; i < n; i++) {
        for (int c = 0; c < 3; c++) {
            double d = f->dp[i * 3 + c];
            /* feed = emission already includes E in its D */
            if (f->feed == RADM_FEED_DIRECT) d += f->set->patches[i].emission[c];
            dexact[i * 3 + c] = d;
        }
    }
    rc = solve_exact(f, dexact, bexact, err);
    if (rc != RADM_OK) goto done;
    double worst_unused, lit_unused;
    rel_error(r->radiosity, bexact, n, &r->error.exact_rel_rms, &r->error.exact_max_rel, &lit_unused);
    float *bref_f = f->dp; /* reuse: the uncompressed-transfer frame as float */
    for (size_t i = 0; i < (size_t)n * 3; i++) bref_f[i] = (float)f->bref[i];
    rel_error(bref_f, bexact, n, &r->error.uncompressed_exact_rel_rms, &worst_unused, &lit_unused);
done:
    free(dexact);
    free(bexact);
    return rc;
}

/* Verify through the runtime: the error figures. */
static radm_result verify(finish_state *f, radm_error *err)
{
    const radm_bake_options *bo = &f->opts->bake;
    if (bo->progress) bo->progress(bo->progress_user, "verify", 0.0);
    double t0 = radm_monotonic_seconds();
    radm_result rc = run_runtime(f, err);
    if (rc == RADM_OK) rc = error_vs_uncompressed(f, err);
    if (rc == RADM_OK) rc = error_vs_exact(f, err);
    if (rc != RADM_OK) return rc;
    f->r->seconds_verify = radm_monotonic_seconds() - t0;
    if (bo->progress) bo->progress(bo->progress_user, "verify", 1.0);
    return RADM_OK;
}

/* Final bytes, with the figures in STAT. */
static radm_result write_final(finish_state *f, radm_error *err)
{
    radm_pipeline_result *r = f->r;
    const radm_transfer *tr = f->tr;
    writer_state *w = &f->w;
    double t0 = radm_monotonic_seconds();
    add_stat(w, "transfer_rel_fro", r->error.transfer_rel_fro);
    add_stat(w, "radiosity_rel_rms", r->error.radiosity_rel_rms);
    add_stat(w, "radiosity_max_rel", r->error.radiosity_max_rel);
    add_stat(w, "radiosity_max_rel_lit", r->error.radiosity_max_rel_lit);
    add_stat(w, "exact_rel_rms", r->error.exact_rel_rms);
    add_stat(w, "exact_max_rel", r->error.exact_max_rel);
    add_stat(w, "spectral_radius", tr->spectral_radius);
    add_stat(w, "truncation", tr->truncation);
    add_stat(w, "ff_rowsum_min", r->bake.ff.rowsum_min);
    add_stat(w, "ff_rowsum_mean", r->bake.ff.rowsum_mean);
    add_stat(w, "ff_rowsum_max", r->bake.ff.rowsum_max);
    radm_runtime_destroy(f->rt);
    f->rt = NULL;
    free(r->file);
    r->file = NULL;
    radm_result rc = radm_write_memory(&w->desc, &r->file, &r->file_size, err);
    r->seconds_write += radm_monotonic_seconds() - t0;
    return rc;
}

radm_result radm_pipeline_finish_compressed(const radm_scene *scene, const radm_pipeline_options *opts,
                                            radm_pipeline_result *r, const radm_pipeline_matrix *mx, radm_error *err)
{
    const radm_bake_options *bo = &opts->bake;
    finish_state f;
    memset(&f, 0, sizeof f);
    f.scene = scene;
    f.opts = opts;
    f.mx = mx;
    f.r = r;
    f.feed = opts->feed ? opts->feed : RADM_FEED_DIRECT;
    f.set = &r->bake.patches;
    f.tr = &r->bake.transfer;
    f.F = r->bake.F;
    f.sub = f.tr->index;
    f.n = f.set->count;
    r->n = f.n;
    r->channels = (uint32_t)f.tr->channels;

    radm_result rc = RADM_OK;
    f.in_matrix = calloc(f.n ? f.n : 1, 1);
    if (!f.in_matrix) {
        rc = radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, NULL, "bake", UINT64_MAX, "out of memory for %u patches",
                            f.n);
        goto done;
    }
    take_matrix(&f);
    if ((rc = check_cancel(bo, err)) != RADM_OK || (rc = order_and_compress(&f, err)) != RADM_OK) goto done;
    if ((rc = check_cancel(bo, err)) != RADM_OK || (rc = write_container(&f, err)) != RADM_OK) goto done;
    if ((rc = fit_bytes(&f, err)) != RADM_OK) goto done;
    if ((rc = check_cancel(bo, err)) != RADM_OK || (rc = verify(&f, err)) != RADM_OK) goto done;
    rc = write_final(&f, err);
    if (rc == RADM_OK && bo->max_bytes && r->file_size > bo->max_bytes) /* STAT past the reserve: cannot happen */
        rc = radm_error_set(err, RADM_ERROR_TOO_LARGE, NULL, "--max-bytes", UINT64_MAX,
                            "the .radm takes %zu bytes, over the %llu of --max-bytes", r->file_size,
                            (unsigned long long)bo->max_bytes);

done:
    finish_state_free(&f);
    return rc;
}
