/* The bake as a library (radm/pipeline.h): scene in, .radm bytes and the
 * error figures out. */
#include "radm/pipeline.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "radm/logcode.h"
#include "radm/reference.h"
#include "radm/runtime.h"

void radm_pipeline_scene_lights(const radm_scene *scene, radm_light *lights)
{
    for (uint32_t i = 0; i < scene->light_count; i++) {
        const radm_scene_light *s = &scene->lights[i];
        radm_light *l = &lights[i];
        memset(l, 0, sizeof *l);
        switch (s->type) {
        case RADM_SCENE_LIGHT_POINT: l->type = RADM_LIGHT_POINT; break;
        case RADM_SCENE_LIGHT_SPOT: l->type = RADM_LIGHT_SPOT; break;
        case RADM_SCENE_LIGHT_DIRECTIONAL: l->type = RADM_LIGHT_DIRECTIONAL; break;
        }
        memcpy(l->position, s->position, sizeof l->position);
        memcpy(l->direction, s->direction, sizeof l->direction);
        memcpy(l->color, s->color, sizeof l->color);
        l->intensity = s->intensity;
        l->range = s->range;
        l->inner_cone = s->inner_cone;
        l->outer_cone = s->outer_cone;
    }
}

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

/* The container's patch records (patch order) from the bake's patches. */
static radm_patch *container_patches(const radm_patch_set *set, const uint8_t *in_matrix)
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
        q->area = p->area;
        q->flags = (uint8_t)((radm_bake_patch_emits(p) ? RADM_PATCH_EMITTER : 0) |
                             (in_matrix[i] ? RADM_PATCH_IN_MATRIX : 0));
    }
    return out;
}

typedef struct writer_state {
    radm_write_desc desc;
    radm_patch *patches;
    uint32_t *perm;            /* storage -> patch index */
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

/* ||a - b|| / ||b|| over n x 3 (float64), and the worst patch. */
static void rel_error(const float *a, const double *b, uint32_t n, double *rms, double *worst)
{
    double num = 0, den = 0, bmax = 0;
    for (uint32_t i = 0; i < n; i++) {
        double nb = 0;
        for (int c = 0; c < 3; c++) nb += b[i * 3 + c] * b[i * 3 + c];
        if (sqrt(nb) > bmax) bmax = sqrt(nb);
    }
    double w = 0;
    for (uint32_t i = 0; i < n; i++) {
        double nd = 0, nb = 0;
        for (int c = 0; c < 3; c++) {
            double d = (double)a[i * 3 + c] - b[i * 3 + c];
            nd += d * d;
            nb += b[i * 3 + c] * b[i * 3 + c];
        }
        num += nd;
        den += nb;
        if (sqrt(nb) > 1e-3 * bmax && bmax > 0) {
            double e = sqrt(nd) / sqrt(nb);
            if (e > w) w = e;
        }
    }
    *rms = den > 0 ? sqrt(num / den) : (num > 0 ? INFINITY : 0.0);
    *worst = w;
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
static double refine_exact(const float *F, uint32_t n, const radm_patch_set *set, float *const *G,
                           uint32_t channels, const uint32_t *sub, uint32_t m, const double *d, double *x)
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
            for (int c = 0; c < 3; c++) r[3 * a + c] = d[3 * (size_t)sub[a] + c] - (it ? x[3 * (size_t)sub[a] + c] : 0.0);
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

radm_result radm_pipeline_run(const radm_scene *scene, const radm_pipeline_options *opts,
                              radm_pipeline_result *r, radm_error *err)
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

radm_result radm_pipeline_finish(const radm_scene *scene, const radm_pipeline_options *opts,
                                 radm_pipeline_result *r, radm_error *err)
{
    return radm_pipeline_finish_compressed(scene, opts, r, NULL, err);
}

radm_result radm_pipeline_finish_compressed(const radm_scene *scene, const radm_pipeline_options *opts,
                                            radm_pipeline_result *r, const radm_pipeline_matrix *mx,
                                            radm_error *err)
{
    radm_feed feed = opts->feed ? opts->feed : RADM_FEED_DIRECT;
    radm_result rc = RADM_OK;
    const radm_bake_options *bo = &opts->bake;
#define PIPELINE_CANCEL()                                                                            \
    do {                                                                                             \
        if (bo->cancel && bo->cancel(bo->cancel_user)) {                                             \
            rc = radm_error_set(err, RADM_ERROR_CANCELLED, NULL, "bake", UINT64_MAX, "cancelled");   \
            goto done;                                                                               \
        }                                                                                            \
    } while (0)

    const radm_patch_set *set = &r->bake.patches;
    const radm_transfer *tr = &r->bake.transfer;
    const uint32_t n = set->count;
    const float *F = r->bake.F;
    uint32_t m = 0;
    r->n = n;
    r->channels = (uint32_t)tr->channels;

    writer_state w;
    memset(&w, 0, sizeof w);
    uint8_t *in_matrix = calloc(n ? n : 1, 1);
    const uint32_t *sub = tr->index; /* matrix index -> patch index (the transfer's) */
    float *Tsub[3] = {NULL, NULL, NULL};
    int g_form = 0; /* Tsub holds G */
    radm_asset asset;
    radm_runtime *rt = NULL;
    double *bref = NULL, *dexact = NULL, *bexact = NULL;
    float *dp = NULL;
    radm_light *lights = NULL;
    if (!in_matrix) {
        rc = radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, NULL, "bake", UINT64_MAX,
                            "out of memory for %u patches", n);
        goto done;
    }

    /* ---- which patches take part: the transfer's (radm_transfer_select) -- */
    double t0 = radm_bake_clock();
    m = tr->m;
    for (uint32_t a = 0; a < m; a++) in_matrix[sub[a]] = 1;
    r->m = m;
    for (uint32_t c = 0; c < r->channels; c++) Tsub[c] = tr->T[c];
    /* The irradiance form (in place in T, turned back at the end for the
     * callers that read T). */
    if (m > 0 && !tr->irradiance) {
        irradiance_form(Tsub, m, r->channels, sub, set, F, n, 0);
        g_form = 1;
    }
    r->seconds_matrix = radm_bake_clock() - t0;

    /* ---- order and compression -------------------------------------------- */
    PIPELINE_CANCEL();
    if (bo->progress && !mx) bo->progress(bo->progress_user, "compress", 0.0);
    w.perm = calloc(m ? m : 1, sizeof *w.perm);
    if (!w.perm) {
        rc = radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, NULL, "bake", UINT64_MAX, "out of memory");
        goto done;
    }
    if (m > 0 && !mx) {
        t0 = radm_bake_clock();
        uint32_t *perm_sub = malloc((size_t)m * sizeof *perm_sub);
        rc = perm_sub ? radm_pipeline_order(set, sub, m, opts->order, (const float *const *)Tsub, r->channels,
                                            perm_sub, err)
                      : radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, NULL, "order", UINT64_MAX,
                                       "out of memory");
        r->seconds_order = radm_bake_clock() - t0;
        if (rc != RADM_OK) {
            free(perm_sub);
            goto done;
        }
        radm_compress_options co = opts->compress;
        if (!co.threads) co.threads = (unsigned)(opts->bake.threads > 0 ? opts->bake.threads : radm_cpu_count());
        rc = radm_compress((const float *const *)Tsub, m, r->channels, perm_sub, &co, &r->comp, err);
        r->seconds_compress = r->comp.seconds;
        free(perm_sub);
        if (rc != RADM_OK) goto done;
    }
    for (uint32_t s = 0; s < m; s++) w.perm[s] = sub[r->comp.perm[s]];

    if (bo->progress && !mx) bo->progress(bo->progress_user, "compress", 1.0);
    PIPELINE_CANCEL();

    /* ---- the container ------------------------------------------------------ */
    t0 = radm_bake_clock();
    w.patches = container_patches(set, in_matrix);
    if (!w.patches) {
        rc = radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, NULL, "bake", UINT64_MAX, "out of memory");
        goto done;
    }
    radm_meta *meta = &w.desc.meta;
    meta->patch_count = n;
    meta->matrix_size = m;
    meta->channel_count = r->channels;
    meta->bounces = tr->bounces == RADM_BOUNCES_INF ? RADM_BOUNCES_INFINITE : (uint32_t)tr->bounces;
    meta->feed = (uint32_t)feed;
    meta->transfer = RADM_TRANSFER_IRRADIANCE;
    meta->split = m ? (uint32_t)r->comp.split : (uint32_t)RADM_SPLIT_ZERO;
    meta->dense_codec = RADM_CODEC_BC1;
    meta->bc1_decoder = m ? (uint32_t)r->comp.decoder
                          : (uint32_t)(opts->compress.decoder ? opts->compress.decoder : RADM_BC1_DECODER_D3D10);
    meta->tile_size = m ? r->comp.tile_size : 4;
    meta->voxel_size = (float)set->voxel_size;
    for (int a = 0; a < 3; a++) {
        meta->grid_origin[a] = (float)set->origin[a];
        meta->grid_dims[a] = set->dims[a];
        meta->bounds_min[a] = scene->bounds_min[a];
        meta->bounds_max[a] = scene->bounds_max[a];
    }
    for (uint32_t c = 0; c < r->channels; c++) {
        if (m && r->comp.vmax[c] > 0) {
            meta->channel[c].vmax = r->comp.vmax[c];
            meta->channel[c].log_range = r->comp.log_range[c];
            /* "nothing sparse" is +inf in the library; the file keeps it finite */
            meta->channel[c].threshold = isfinite(r->comp.threshold) ? r->comp.threshold : FLT_MAX;
        } else {
            /* no matrix, or a transfer that is all zero (an all-black scene):
             * every code is 0 and decodes to 0 whatever the scale; the file
             * still needs a valid one */
            meta->channel[c].vmax = 1.0f;
            meta->channel[c].log_range = RADM_LOGCODE_PAPER_RANGE;
            meta->channel[c].threshold = FLT_MAX;
        }
    }
    w.desc.patches = w.patches;
    w.desc.perm = w.perm;
    if (m) {
        uint32_t tiles = r->comp.tiles_per_side * r->comp.tiles_per_side;
        w.tiles = calloc(tiles, sizeof *w.tiles);
        if (!w.tiles) {
            rc = radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, NULL, "bake", UINT64_MAX, "out of memory");
            goto done;
        }
        for (uint32_t t = 0; t < tiles; t++)
            if (r->comp.tile_present[t]) w.tiles[t] = r->comp.blocks + r->comp.tile_offset[t];
        w.desc.tile_blocks = w.tiles;
        if (r->comp.nnz) {
            w.desc.sparse_row_start = r->comp.row_start;
            w.desc.sparse_col = r->comp.col;
            w.desc.sparse_value = r->comp.value;
        }
    }
    /* Emitter columns: with feed = direct the runtime computes the direct light
     * of emissive surfaces from these exact form factors, outside the lossy
     * matrix; without emissive patches (or with feed = emission) none. */
    uint32_t k = 0;
    if (feed == RADM_FEED_DIRECT && set->has_emission) {
        for (uint32_t s = 0; s < m; s++) k += radm_bake_patch_emits(&set->patches[w.perm[s]]);
        if (k) {
            w.emitter_index = malloc((size_t)k * sizeof *w.emitter_index);
            w.emitter_ff = malloc((size_t)k * m * sizeof *w.emitter_ff);
            if (!w.emitter_index || !w.emitter_ff) {
                rc = radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, NULL, "bake", UINT64_MAX,
                                    "out of memory for %u emitter columns", k);
                goto done;
            }
            /* F's columns, or (distributed: no F here) the bake's emitter
             * columns, row e of which is the e-th emitter in matrix order */
            uint32_t *col_of = NULL;
            if (!F) {
                col_of = malloc((size_t)m * sizeof *col_of);
                if (!col_of || r->bake.emitter_count != k || !r->bake.emitter_ff) {
                    free(col_of);
                    rc = radm_error_set(err, col_of ? RADM_ERROR_INVALID_ARGUMENT : RADM_ERROR_OUT_OF_MEMORY, NULL,
                                        "bake", UINT64_MAX, "the emitter columns are missing");
                    goto done;
                }
                for (uint32_t a = 0, e = 0; a < m; a++)
                    col_of[a] = radm_bake_patch_emits(&set->patches[sub[a]]) ? e++ : UINT32_MAX;
            }
            uint32_t e = 0;
            for (uint32_t s = 0; s < m; s++) {
                uint32_t pe = w.perm[s];
                if (!radm_bake_patch_emits(&set->patches[pe])) continue;
                w.emitter_index[e] = s;
                if (F) {
                    for (uint32_t row = 0; row < m; row++)
                        w.emitter_ff[(size_t)e * m + row] = F[(size_t)w.perm[row] * n + pe];
                } else {
                    const float *fe = r->bake.emitter_ff + (size_t)col_of[r->comp.perm[s]] * m;
                    for (uint32_t row = 0; row < m; row++) w.emitter_ff[(size_t)e * m + row] = fe[r->comp.perm[row]];
                }
                e++;
            }
            free(col_of);
            w.desc.emitter_count = k;
            w.desc.emitter_index = w.emitter_index;
            w.desc.emitter_ff = w.emitter_ff;
        }
    }
    r->emitters = k;
    if (opts->tool_version) {
        w.desc.tool_version = opts->tool_version;
        w.desc.options = opts->options_text;
        memcpy(w.desc.scene_hash, opts->scene_hash, 32);
    }
    rc = radm_write_memory(&w.desc, &r->file, &r->file_size, err);
    r->seconds_write = radm_bake_clock() - t0;
    if (rc != RADM_OK) goto done;

    /* ---- verify through the runtime: the error figures ---------------------- */
    PIPELINE_CANCEL();
    if (bo->progress) bo->progress(bo->progress_user, "verify", 0.0);
    t0 = radm_bake_clock();
    rc = radm_parse(r->file, r->file_size, &asset, err);
    if (rc == RADM_OK) {
        radm_runtime_options ro = {0};
        ro.threads = opts->bake.threads > 0 ? (uint32_t)opts->bake.threads : 0u;
        if (ro.threads > RADM_RUNTIME_MAX_THREADS) ro.threads = RADM_RUNTIME_MAX_THREADS;
        rc = radm_runtime_create(&asset, &ro, &rt, err);
    }
    if (rc != RADM_OK) goto done;
    r->direct = calloc((size_t)n * 3, sizeof(float));
    r->radiosity = calloc((size_t)n * 3, sizeof(float));
    bref = calloc((size_t)n * 3, sizeof(double));
    dp = calloc((size_t)n * 3, sizeof(float));
    lights = calloc(scene->light_count ? scene->light_count : 1, sizeof *lights);
    if (!r->direct || !r->radiosity || !bref || !dp || !lights) {
        rc = radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, NULL, "bake", UINT64_MAX, "out of memory");
        goto done;
    }
    radm_pipeline_scene_lights(scene, lights);
    rc = radm_direct_light(rt, lights, scene->light_count, 0, r->direct, err);
    if (rc != RADM_OK) goto done;
    rc = radm_runtime_solve(rt, r->direct, r->radiosity, err);
    if (rc != RADM_OK) goto done;

    /* The same frame with the uncompressed transfer, in float64. */
    {
        const int grey = r->channels == 1;
        for (uint32_t i = 0; i < n; i++) {
            for (int c = 0; c < 3; c++) {
                double b = r->direct[i * 3 + c];
                if (feed == RADM_FEED_DIRECT) b += set->patches[i].emission[c];
                bref[i * 3 + c] = b;
            }
        }
        double *acc = mx && m ? malloc(sizeof(double) * 3 * m) : NULL;
        if (mx && m && (!acc || (rc = mx->apply(mx->user, r->direct, acc, err)) != RADM_OK)) {
            free(acc);
            if (rc == RADM_OK)
                rc = radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, NULL, "bake", UINT64_MAX, "out of memory");
            goto done;
        }
        for (uint32_t a = 0; a < m; a++) {
            uint32_t i = sub[a];
            for (int c = 0; c < 3; c++) {
                double v = 0;
                if (acc) {
                    v = acc[3 * (size_t)a + c];
                } else {
                    const float *Grow = Tsub[grey ? 0 : c] + (size_t)a * m;
                    for (uint32_t b = 0; b < m; b++) v += (double)Grow[b] * r->direct[sub[b] * 3 + c];
                }
                bref[i * 3 + c] += (double)set->patches[i].albedo[c] * v;
            }
        }
        free(acc);
        rel_error(r->radiosity, bref, n, &r->error.radiosity_rel_rms, &r->error.radiosity_max_rel);
        r->error.transfer_rel_fro = 0;
        if (m) r->error.transfer_rel_fro = mx ? r->comp.rows_rel_fro
                                              : radm_compressed_rel_fro(&r->comp, (const float *const *)Tsub);
    }

    /* The exact solution of the same patch model: B = (I - M)^-1 (E + albedo
     * * punctual irradiance), float64, all bounces. */
    r->error.exact_rel_rms = r->error.exact_max_rel = r->error.uncompressed_exact_rel_rms = NAN;
    if (!opts->skip_exact && n > 0 && F) { /* the distributed bake keeps no F here */
        dexact = calloc((size_t)n * 3, sizeof(double));
        bexact = calloc((size_t)n * 3, sizeof(double));
        if (!dexact || !bexact) {
            rc = radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, NULL, "exact solution", UINT64_MAX,
                                "out of memory");
            goto done;
        }
        rc = radm_direct_light(rt, lights, scene->light_count, RADM_DIRECT_NO_EMISSIVE, dp, err);
        if (rc != RADM_OK) goto done;
        for (uint32_t i = 0; i < n; i++) {
            for (int c = 0; c < 3; c++) {
                double d = dp[i * 3 + c];
                /* feed = emission already includes E in its D */
                if (feed == RADM_FEED_DIRECT) d += set->patches[i].emission[c];
                dexact[i * 3 + c] = d;
            }
        }
        if (tr->bounces == RADM_BOUNCES_INF && m > 0) {
            double res = refine_exact(F, n, set, Tsub, r->channels, sub, m, dexact, bexact);
            if (res < 0) {
                rc = radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, NULL, "exact solution", UINT64_MAX,
                                    "out of memory");
                goto done;
            }
            r->error.exact_residual = res;
        } else {
            rc = radm_reference_solve(F, set, dexact, bexact, err);
            if (rc != RADM_OK) goto done;
            r->error.exact_residual = 0;
        }
        double worst_unused;
        rel_error(r->radiosity, bexact, n, &r->error.exact_rel_rms, &r->error.exact_max_rel);
        float *bref_f = dp; /* reuse: the uncompressed-transfer frame as float */
        for (size_t i = 0; i < (size_t)n * 3; i++) bref_f[i] = (float)bref[i];
        rel_error(bref_f, bexact, n, &r->error.uncompressed_exact_rel_rms, &worst_unused);
    }
    r->seconds_verify = radm_bake_clock() - t0;
    if (bo->progress) bo->progress(bo->progress_user, "verify", 1.0);

    /* ---- final bytes, with the figures in STAT ------------------------------- */
    t0 = radm_bake_clock();
    add_stat(&w, "transfer_rel_fro", r->error.transfer_rel_fro);
    add_stat(&w, "radiosity_rel_rms", r->error.radiosity_rel_rms);
    add_stat(&w, "radiosity_max_rel", r->error.radiosity_max_rel);
    add_stat(&w, "exact_rel_rms", r->error.exact_rel_rms);
    add_stat(&w, "exact_max_rel", r->error.exact_max_rel);
    add_stat(&w, "spectral_radius", tr->spectral_radius);
    add_stat(&w, "truncation", tr->truncation);
    add_stat(&w, "ff_rowsum_min", r->bake.ff.rowsum_min);
    add_stat(&w, "ff_rowsum_mean", r->bake.ff.rowsum_mean);
    add_stat(&w, "ff_rowsum_max", r->bake.ff.rowsum_max);
    radm_runtime_destroy(rt);
    rt = NULL;
    free(r->file);
    r->file = NULL;
    rc = radm_write_memory(&w.desc, &r->file, &r->file_size, err);
    r->seconds_write += radm_bake_clock() - t0;

done:
    radm_runtime_destroy(rt);
    if (g_form) irradiance_form(Tsub, m, r->channels, sub, set, F, n, 1);
    free(in_matrix);
    free(bref);
    free(dexact);
    free(bexact);
    free(dp);
    free(lights);
    writer_state_free(&w);
    return rc;
}
