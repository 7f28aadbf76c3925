/* patchcmp.c: the error split by stage, per patch (radm_render.h
 * radm_compare_patches).
 *
 * Against the path-traced reference of every patch (patchref.c), three
 * models of the same patches' indirect irradiance under the scene's lights,
 * all fed the same direct light (the display's, measured on the real
 * triangles where the other patches' rays land on each patch: baked.c
 * patch_direct_rt):
 *   exact    the patch model itself: F rebuilt from the scene at the file's
 *            voxel size, B = D + diag(albedo) F B solved in float64
 *            (radm_reference_indirect): what the transfer would give with
 *            no truncation, rounding or compression;
 *   file     the decoded .radm through the CPU runtime (radm_baked_patch_light);
 *   display  what the display (`radm render`, or the engine's volume with
 *            indirect_volume) shows at the reference's surface points.
 * And the direct light fed against the reference's direct irradiance at the
 * patch's surface points (their plain mean), and the exact model fed that
 * instead (exact_reference_feed: what the feed's weighting does), and one
 * gather through the exact model's F of the reference's own radiosity
 * (exact_gather: F alone, no feed and no later bounces: it shows where a
 * patch's light as the others see it differs from its mean, a patch lit
 * unevenly whose darker part is what they see). So exact / reference is the patch model's error
 * (voxels, form factors, coverage, albedo), file / exact the compression's,
 * display / file the spreading of patch light over the surfaces. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "radm/container.h"
#include "radm_formfactor.h"
#include "radm_linalg.h"
#include "radm_patches.h"
#include "radm_reference.h"
#include "radm_render.h"
#include "radm_parallel.h"
#include "rt.h"
#include "radm_scene.h"
#include "radm_common.h"

static double lum(const float *v) { return ((double)v[0] + v[1] + v[2]) / 3.0; }

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* model against ref (n x 3 each) over the measured patches. */
static void figure(const float *model, const float *ref, const uint8_t *use, uint32_t n, radm_patch_figure *f)
{
    double sm = 0, sr = 0, num = 0, den = 0, mean = 0;
    uint32_t cnt = 0;
    for (uint32_t p = 0; p < n; p++) {
        if (!use[p]) continue;
        sm += lum(model + 3 * (size_t)p);
        sr += lum(ref + 3 * (size_t)p);
        for (int c = 0; c < 3; c++) {
            double d = (double)model[3 * (size_t)p + c] - ref[3 * (size_t)p + c];
            num += d * d;
            den += (double)ref[3 * (size_t)p + c] * ref[3 * (size_t)p + c];
        }
        cnt++;
    }
    f->ratio = sr > 0 ? sm / sr : NAN;
    f->rel_rms = den > 0 ? sqrt(num / den) : NAN;
    mean = cnt ? sr / cnt : 0;
    double *v = malloc(sizeof(double) * (n ? n : 1));
    uint32_t m = 0;
    for (uint32_t p = 0; v && p < n; p++) {
        const double r = lum(ref + 3 * (size_t)p);
        if (use[p] && r >= 0.01 * mean && r > 0) v[m++] = lum(model + 3 * (size_t)p) / r;
    }
    f->median_ratio = NAN;
    if (m) {
        qsort(v, m, sizeof *v, cmp_double);
        f->median_ratio = v[m / 2];
    }
    free(v);
}

/* One gather through F of the reference's own radiosity (albedo x its
 * direct + indirect irradiance, emission left out as its indirect light
 * leaves it out): E = F B, into out (n x 3); 0 when out of memory. */
static int reference_gather(const float *F, const radm_patch_set *set, const float *direct_ref,
                            const float *indirect_ref, uint32_t threads, float *out)
{
    const uint32_t n = set->count;
    float *B = malloc(sizeof(float) * 3 * ((size_t)n + 1));
    if (!B) return 0;
    for (uint32_t q = 0; q < n; q++)
        for (int c = 0; c < 3; c++)
            B[3 * (size_t)q + c] =
                set->patches[q].albedo[c] * (direct_ref[3 * (size_t)q + c] + indirect_ref[3 * (size_t)q + c]);
    radm_la_sgemm_nk(n, 3, F, B, out, threads);
    free(B);
    return 1;
}

/* The landing rules weighed (radm_landing_figure): per patch i, the first
 * hits of LANDING_RAYS of its rays, by rule, the light they find and the
 * light the model gives them, summed in patch order: the same doubles for any
 * thread count. The plain mean of a patch's direct light stands for the
 * surface the look rays through its face meet first, but the others' rays
 * also land under ledges and in recesses that straight rays do not meet (on
 * pandora the member hits' plain mean is 1.05 of the light they find), and a
 * hit on buried surface gets the face's whole light (1.8 of its own). */
#define LANDING_RAYS 256u

typedef struct landing_job {
    const radm_ff_context *ctx;
    const radm_patch_set *set;
    const radm_scene *scene;
    const rt_scene *rt;
    const float *direct_ref, *direct_fed;
    uint32_t area_side;
    double *acc; /* per patch: 3 rules x (rays, found, plain, fed) */
} landing_job;

static double lum_d(const double *v) { return (v[0] + v[1] + v[2]) / 3.0; }

static void landing_task(void *user, uint32_t task)
{
    const landing_job *j = user;
    const radm_patch_set *s = j->set;
    const uint32_t rays = radm_ff_rays(j->ctx) < LANDING_RAYS ? radm_ff_rays(j->ctx) : LANDING_RAYS;
    for (uint32_t i = task * 16u; i < s->count && i < task * 16u + 16u; i++) {
        double *acc = j->acc + (size_t)i * 12;
        for (uint32_t k = 0; k < rays; k++) {
            radm_ff_hit h;
            if (!radm_formfactor_first_hit(j->ctx, i, k, &h) || h.rule < 1 || h.rule > 3) continue;
            float p[3], n[3], irr[3], ea[3] = {0, 0, 0}, alb[3];
            for (int c = 0; c < 3; c++) {
                p[c] = (float)(s->origin[c] + h.y[c] * s->voxel_size);
                n[c] = (float)h.n[c];
            }
            rt_punctual_irradiance(j->rt, p, n, irr);
            if (j->rt->emitter_count) rt_emitter_irradiance(j->rt, j->area_side, p, n, ea);
            radm_scene_albedo_at(j->scene, h.tri, h.b1, h.b2, alb);
            double found[3], plain[3] = {0, 0, 0}, fed[3] = {0, 0, 0};
            for (int c = 0; c < 3; c++) found[c] = (double)alb[c] * ((double)irr[c] + ea[c]);
            if (h.target < s->count)
                for (int c = 0; c < 3; c++) {
                    const double a = s->patches[h.target].albedo[c];
                    plain[c] = a * j->direct_ref[3 * (size_t)h.target + c];
                    fed[c] = a * j->direct_fed[3 * (size_t)h.target + c];
                }
            double *r = acc + 4 * (h.rule - 1);
            r[0] += 1.0;
            r[1] += lum_d(found);
            r[2] += lum_d(plain);
            r[3] += lum_d(fed);
        }
    }
}

static radm_result landing_split(const radm_ff_context *ctx, const radm_scene *scene, const radm_patch_set *set,
                                 const float *direct_ref, const float *direct_fed, uint32_t area_side, uint32_t threads,
                                 radm_landing_figure out[3], radm_error *err)
{
    memset(out, 0, sizeof(radm_landing_figure) * 3);
    const uint32_t n = set->count;
    landing_job j = {ctx, set, scene, NULL, direct_ref, direct_fed, area_side ? area_side : 8u, NULL};
    rt_scene rt;
    radm_result r = rt_create(scene, &rt, err);
    if (r != RADM_OK) return r;
    j.rt = &rt;
    j.acc = calloc((size_t)n * 12 + 1, sizeof(double));
    if (!j.acc) {
        rt_destroy(&rt);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "patch reference", UINT64_MAX, "out of memory");
    }
    radm_parallel_for(landing_task, &j, (n + 15u) / 16u, threads);
    double sum[3][4] = {{0}}, all = 0;
    for (uint32_t i = 0; i < n; i++)
        for (int q = 0; q < 3; q++)
            for (int v = 0; v < 4; v++) sum[q][v] += j.acc[(size_t)i * 12 + 4 * (size_t)q + (size_t)v];
    for (int q = 0; q < 3; q++) all += sum[q][1];
    for (int q = 0; q < 3; q++) {
        out[q].rays = (uint64_t)sum[q][0];
        out[q].share = all > 0 ? sum[q][1] / all : 0.0;
        out[q].plain = sum[q][1] > 0 ? sum[q][2] / sum[q][1] : 0.0;
        out[q].fed = sum[q][1] > 0 ? sum[q][3] / sum[q][1] : 0.0;
    }
    free(j.acc);
    rt_destroy(&rt);
    return RADM_OK;
}

/* The patch model's exact indirect irradiance: the patches and F rebuilt
 * from the scene at the file's voxel size (the same grid: checked patch by
 * patch), D = albedo x the direct irradiance fed (plus, for feed emission,
 * the emission), solved in float64; and the same F's one gather of the
 * reference's radiosity (reference_gather) into out_gather. */
static radm_result exact_indirect(const radm_scene *scene, const radm_asset *asset, const float *direct_irr,
                                  const radm_patch_reference *ref, const radm_patch_compare_options *o, float *out,
                                  float *out_ref, float *out_gather, float *rowsum, radm_patch_figures *figs,
                                  radm_error *err)
{
    const float *direct_ref = ref->direct;
    const uint32_t n = asset->meta.patch_count, threads = o->render.threads;
    double *residual = &figs->exact_residual;
    radm_patch_options po;
    memset(&po, 0, sizeof po);
    po.voxel_size = asset->meta.voxel_size;
    radm_patch_set set;
    radm_result r = radm_patches_build(scene, &po, &set, err);
    if (r != RADM_OK) return r;
    int same = set.count == n;
    for (uint32_t p = 0; same && p < n; p++) {
        const radm_bake_patch *b = &set.patches[p];
        const radm_patch *a = &asset->patches[p];
        same = b->axis == a->axis && (uint32_t)b->voxel[0] == a->voxel[0] && (uint32_t)b->voxel[1] == a->voxel[1] &&
               (uint32_t)b->voxel[2] == a->voxel[2];
    }
    if (!same) {
        radm_patches_free(&set);
        return radm_error_set(err, RADM_ERROR_INCONSISTENT, "", "patch reference", UINT64_MAX,
                              "the scene at the file's voxel size gives %u patches, not the file's %u (baked from "
                              "another scene?)",
                              set.count, n);
    }
    float *F = malloc(sizeof(float) * ((size_t)n * n + 1));
    double *D = malloc(sizeof(double) * 3 * ((size_t)n + 1)), *H = malloc(sizeof(double) * 3 * ((size_t)n + 1));
    radm_ff_context *ctx = NULL;
    if (!F || !D || !H)
        r = radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "patch reference", UINT64_MAX,
                           "out of memory for the form factors of %u patches", n);
    if (r == RADM_OK) r = radm_ff_context_create(scene, &set, NULL, &ctx, err);
    double *areas = malloc(sizeof(double) * ((size_t)n + 1));
    if (r == RADM_OK && !areas)
        r = radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "patch reference", UINT64_MAX, "out of memory");
    if (r == RADM_OK) r = radm_formfactor_compute(ctx, threads, F, areas, NULL, NULL, NULL, err);
    if (r == RADM_OK)
        r = landing_split(ctx, scene, &set, direct_ref, direct_irr, o->reference.area_samples, threads, figs->landing,
                          err);
    radm_ff_context_destroy(ctx);
    for (uint32_t p = 0; r == RADM_OK && p < n; p++)
        set.patches[p].area = (float)(areas[p] * set.voxel_size * set.voxel_size);
    free(areas);
    if (r == RADM_OK) {
        for (uint32_t p = 0; p < n; p++)
            for (int c = 0; c < 3; c++) {
                D[3 * (size_t)p + c] = (double)set.patches[p].albedo[c] * direct_irr[3 * (size_t)p + c];
            }
        r = radm_reference_indirect(F, &set, D, H, threads, residual, err);
    }
    for (size_t k = 0; r == RADM_OK && k < (size_t)n * 3; k++) out[k] = (float)H[k];
    /* the same fed the reference's direct light (the same numbers when the
     * reference takes its direct light as the feed does: one solve) */
    const int same_feed = memcmp(direct_irr, direct_ref, sizeof(float) * 3 * (size_t)n) == 0;
    if (r == RADM_OK && same_feed) memcpy(out_ref, out, sizeof(float) * 3 * (size_t)n);
    if (r == RADM_OK && !same_feed) {
        for (uint32_t p = 0; p < n; p++)
            for (int c = 0; c < 3; c++)
                D[3 * (size_t)p + c] = (double)set.patches[p].albedo[c] * direct_ref[3 * (size_t)p + c];
        double res2 = 0;
        r = radm_reference_indirect(F, &set, D, H, threads, &res2, err);
        if (residual && res2 > *residual) *residual = res2;
        for (size_t k = 0; r == RADM_OK && k < (size_t)n * 3; k++) out_ref[k] = (float)H[k];
    }
    for (uint32_t p = 0; r == RADM_OK && p < n; p++) {
        double acc = 0;
        for (uint32_t q = 0; q < n; q++) acc += F[(size_t)p * n + q];
        rowsum[p] = (float)acc;
    }
    if (r == RADM_OK && !reference_gather(F, &set, direct_ref, ref->indirect, threads, out_gather))
        r = radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "patch reference", UINT64_MAX, "out of memory");
    free(F);
    free(D);
    free(H);
    radm_patches_free(&set);
    return r;
}

static int write_csv(const char *path, const radm_asset *asset, const radm_patch_reference *ref,
                     const float *direct_irr, const float *exact, const float *exact_ref, const float *gather,
                     const float *rowsum, const float *file, const float *disp)
{
    FILE *f = fopen(path, "w");
    if (!f) return 0;
    fprintf(f,
            "patch,i,j,k,axis,in_matrix,albedo,point_x,point_y,point_z,surface_points,direct_fed,direct_ref,"
            "noise,coverage,rowsum,ref_r,ref_g,ref_b,exact_r,exact_g,exact_b,file_r,file_g,file_b,display_r,"
            "display_g,display_b,exactref_r,exactref_g,exactref_b,gather_r,gather_g,gather_b\n");
    for (uint32_t p = 0; p < asset->meta.patch_count; p++) {
        const radm_patch *a = &asset->patches[p];
        const size_t i = 3 * (size_t)p;
        fprintf(f, "%u,%u,%u,%u,%u,%d,%.4g,%.6g,%.6g,%.6g,%u,%.5g,%.5g,%.3g,%.4g,%.5g", p, a->voxel[0], a->voxel[1],
                a->voxel[2], a->axis, (a->flags & RADM_PATCH_IN_MATRIX) != 0, lum(a->albedo), a->point[0], a->point[1],
                a->point[2], ref->points[p], lum(direct_irr + i), lum(ref->direct + i), ref->noise[p], ref->coverage[p],
                rowsum ? rowsum[p] : NAN);
        const float *cols[6] = {ref->indirect, exact, file, disp, exact_ref, gather};
        for (int m = 0; m < 6; m++)
            for (int c = 0; c < 3; c++) fprintf(f, ",%.5g", cols[m] ? cols[m][i + (size_t)c] : NAN);
        fputc('\n', f);
    }
    const int ok = !ferror(f);
    return fclose(f) == 0 && ok;
}

radm_result radm_compare_patches(const char *gltf_path, const radm_scene *scene, const radm_patch_compare_options *o,
                                 radm_patch_figures *out, const char *csv_path, radm_error *err)
{
    memset(out, 0, sizeof *out);
    radm_baked *b = NULL;
    radm_result r = radm_baked_open(gltf_path, &b, err);
    if (r != RADM_OK) return r;
    const radm_asset *asset = radm_baked_asset(b);
    const uint32_t n = asset->meta.patch_count;
    const size_t n3 = 3 * ((size_t)n + 1);
    float *exitance = malloc(sizeof(float) * n3), *direct_irr = malloc(sizeof(float) * n3);
    float *file = malloc(sizeof(float) * n3), *exact = o->skip_exact ? NULL : malloc(sizeof(float) * n3);
    float *exact_ref = o->skip_exact ? NULL : malloc(sizeof(float) * n3);
    float *gather = o->skip_exact ? NULL : malloc(sizeof(float) * n3);
    float *rowsum = o->skip_exact ? NULL : malloc(sizeof(float) * (n + 1));
    float *disp = malloc(sizeof(float) * n3);
    uint8_t *use = calloc((size_t)n + 1, 1);
    radm_patch_reference ref;
    memset(&ref, 0, sizeof ref);
    float *pts_ind = NULL;
    if (!exitance || !direct_irr || !file || (!o->skip_exact && (!exact || !exact_ref || !gather || !rowsum)) ||
        !disp || !use)
        r = radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, gltf_path, "compare", UINT64_MAX,
                           "out of memory for %u patches", n);
    /* the reference's indirect light leaves the emitters' own light out,
     * which a feed-emission file's transfer carries (T E) */
    if (r == RADM_OK && asset->meta.feed == RADM_FEED_EMISSION)
        r = radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, gltf_path, "compare", UINT64_MAX,
                           "--per-patch needs a bake with --feed direct (this file feeds emission)");
    if (r == RADM_OK) r = radm_baked_patch_light(b, scene, &o->render, exitance, direct_irr, err);
    /* The file's indirect irradiance: the runtime's exitance over the albedo. */
    for (uint32_t p = 0; r == RADM_OK && p < n; p++)
        for (int c = 0; c < 3; c++) {
            const float al = asset->patches[p].albedo[c];
            file[3 * (size_t)p + c] = al > 1e-4f ? exitance[3 * (size_t)p + c] / al : 0.0f;
        }
    if (r == RADM_OK) r = radm_patch_reference_make(scene, asset, &o->reference, &ref, err);
    out->seconds_reference = ref.seconds;
    if (r == RADM_OK) {
        /* the display at the reference's points */
        const uint32_t sp = ref.samples_per_patch;
        const size_t pts = (size_t)n * sp;
        pts_ind = malloc(sizeof(float) * 3 * (pts ? pts : 1));
        if (!pts_ind)
            r = radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, gltf_path, "compare", UINT64_MAX, "out of memory");
        if (r == RADM_OK)
            r = radm_render_indirect_points(scene, asset, exitance, &o->render, ref.sample_p, ref.sample_n, pts,
                                            pts_ind, err);
        for (uint32_t p = 0; r == RADM_OK && p < n; p++)
            for (int c = 0; c < 3; c++) {
                double acc = 0;
                for (uint32_t k = 0; k < ref.samples_per_patch; k++)
                    acc += pts_ind[3 * ((size_t)p * ref.samples_per_patch + k) + (size_t)c];
                disp[3 * (size_t)p + c] = (float)(acc / ref.samples_per_patch);
            }
    }
    if (r == RADM_OK && exact) {
        const double t0 = radm_monotonic_seconds();
        r = exact_indirect(scene, asset, direct_irr, &ref, o, exact, exact_ref, gather, rowsum, out, err);
        out->seconds_exact = radm_monotonic_seconds() - t0;
        if (r != RADM_OK && err && !err->file[0]) snprintf(err->file, sizeof err->file, "%s", gltf_path);
    }
    if (r == RADM_OK) {
        out->patches = n;
        for (uint32_t p = 0; p < n; p++) {
            const size_t i = 3 * (size_t)p;
            /* a patch that stands for some surface (the reference found it)
             * and that either side gives light */
            use[p] =
                ref.points[p] > 0 && (lum(ref.indirect + i) > 0 || lum(file + i) > 0 || (exact && lum(exact + i) > 0));
            out->measured += use[p];
        }
        if (exact) figure(exact, ref.indirect, use, n, &out->exact);
        if (exact) figure(exact_ref, ref.indirect, use, n, &out->exact_ref_feed);
        if (exact) figure(gather, ref.indirect, use, n, &out->exact_gather);
        figure(file, ref.indirect, use, n, &out->file);
        figure(disp, ref.indirect, use, n, &out->display);
        /* the direct figure: over the patches either side sees lit */
        for (uint32_t p = 0; p < n; p++)
            use[p] = lum(ref.direct + 3 * (size_t)p) > 0 || lum(direct_irr + 3 * (size_t)p) > 0;
        figure(direct_irr, ref.direct, use, n, &out->direct);
        out->paths = ref.paths;
        out->noise = ref.median_noise;
        if (!exact) {
            out->exact.ratio = out->exact.rel_rms = out->exact.median_ratio = NAN;
            out->exact_ref_feed = out->exact;
            out->exact_gather = out->exact;
        }
        if (csv_path && !write_csv(csv_path, asset, &ref, direct_irr, exact, exact_ref, gather, rowsum, file, disp))
            r = radm_error_set(err, RADM_ERROR_IO, csv_path, "compare", UINT64_MAX,
                               "could not write the per-patch table");
    }
    radm_patch_reference_free(&ref);
    free(pts_ind);
    free(exitance);
    free(direct_irr);
    free(file);
    free(exact);
    free(exact_ref);
    free(gather);
    free(rowsum);
    free(disp);
    free(use);
    radm_baked_close(b);
    return r;
}
