/* radm compare BAKED -o DIR: a baked scene's render against a path-traced
 * reference of the same view, and what its indirect light adds: the mean
 * indirect ratio, the block-RMS error with and without the baked indirect
 * light, and one picture (render | path traced | baked indirect | path-traced
 * indirect). */
#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "cli_scene.h"
#include "json.h"
#include "progress.h"
#include "radm_image.h"
#include "radm_render.h"
#include "radm_scene.h"

static const char usage[] =
    "radm compare BAKED.gltf|.glb -o DIR [--spp N] [--width W] [--height H] [--camera N]\n"
    "                    [--block B] [--seed S] [--threads N] [--reference IMAGE.exr]\n"
    "                    [--backend cpu|gl] [--indirect volume|patches|gather] [--per-patch [--patch-noise X]\n"
    "                    [--no-exact] [--patch-bounces B]] [--json] [--quiet]";

static const char help[] =
    "Renders a baked scene (`radm render`) with and without its baked\n"
    "indirect light and path-traces the same view (`radm pathtrace`), then measures:\n"
    "  mean indirect ratio   mean of (render - direct) over mean of (reference - direct)\n"
    "  indirect share        the reference's indirect light over its whole image\n"
    "  block RMS with/without  relative RMS over B x B pixel block means of the render\n"
    "                        with the baked indirect light, and of the direct-only one,\n"
    "                        against the reference; error removed = 1 - with / without\n"
    "  artefact share    among the blocks where the reference's indirect light is at\n"
    "                        least a quarter of its light and a twentieth of its mean\n"
    "                        indirect light, those whose baked indirect light is above\n"
    "                        twice or below half the reference's (outlined in the\n"
    "                        picture: red too bright, blue too dark)\n"
    "Pixels that see an emitter directly, and their neighbours, are left out of\n"
    "every figure.\n"
    "Writes DIR/compare.png (render | path traced | baked indirect | path-traced\n"
    "indirect; the indirect halves brightened to the same scale), DIR/render.exr,\n"
    "DIR/direct.exr, DIR/reference.exr and DIR/compare.json. DIR is created.\n\n"
    "  -o DIR          output folder\n"
    "  --spp N         reference samples per pixel (default 256)\n"
    "  --width W, --height H   image size (default 256 x 256)\n"
    "  --camera N      camera index (default 0)\n"
    "  --block B       block edge in pixels (default 8)\n"
    "  --seed S        path tracer seed (default 1)\n"
    "  --threads N     worker threads (default: all cores)\n"
    "  --reference F   use this EXR (same size, same camera) instead of path tracing\n"
    "  --backend cpu|gl  the runtime of the render (default cpu), as radm render\n"
    "  --indirect volume|patches|gather  the render's indirect light per point, as radm render\n"
    "                  (default: volume with --backend gl, patches with cpu)\n"
    "  --per-patch     also the error split by stage on the patches: every patch's\n"
    "                  indirect light path-traced on the surface it stands for, against\n"
    "                  the exact float64 patch model (F rebuilt from the scene), the\n"
    "                  decoded file and the display at the same points (a --feed direct\n"
    "                  bake); DIR/patches.csv, one row a patch\n"
    "  --patch-noise X with --per-patch: the reference's relative noise on the\n"
    "                  patch of median indirect light (default 0.01)\n"
    "  --no-exact      with --per-patch: leave out the float64 model\n"
    "  --patch-bounces B  with --per-patch: the reference's light of at most B bounces\n"
    "                  (default: all; to compare the first bounce alone, or a --bounces B bake)\n"
    "  --json          one JSON object on stdout\n"
    "  --quiet         no progress\n\n"
    "exit status: 0 done, 1 scene rejected, 2 usage error, 3 resources\n";

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* The 95th percentile of the channel means: a scale that shows an image. */
static double p95(const float *rgb, const uint8_t *mask, size_t n)
{
    double *v = malloc(n * sizeof *v);
    if (!v) return 1.0;
    size_t m = 0;
    for (size_t i = 0; i < n; i++)
        if (!mask || !mask[i]) v[m++] = fmax(0.0, ((double)rgb[3 * i] + rgb[3 * i + 1] + rgb[3 * i + 2]) / 3.0);
    double r = 1.0;
    if (m) {
        qsort(v, m, sizeof *v, cmp_double);
        r = v[(size_t)(0.95 * (double)(m - 1))];
    }
    free(v);
    return r > 0 ? r : 1.0;
}

/* The four panels side by side, each scaled to show: the full images by the
 * reference's 95th percentile, the indirect ones by the reference indirect's;
 * on the baked indirect panel the artefact blocks (radm_compare_figures)
 * outlined, red where too bright, blue where too dark. */
static radm_result write_panels(const char *path, const float *render, const float *direct, const float *ref,
                                const uint8_t *mask, uint32_t w, uint32_t h, const uint8_t *flags, uint32_t block,
                                radm_error *err)
{
    const size_t n = (size_t)w * h;
    float *ind = malloc(n * 3 * sizeof(float)), *out = malloc(n * 4 * 3 * sizeof(float));
    if (!ind || !out) {
        free(ind);
        free(out);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, path, "compare", UINT64_MAX, "out of memory");
    }
    for (size_t i = 0; i < n * 3; i++) ind[i] = ref[i] - direct[i];
    const double sf = 0.8 / p95(ref, mask, n), si = 0.8 / p95(ind, mask, n);
    for (uint32_t y = 0; y < h; y++)
        for (uint32_t x = 0; x < w; x++) {
            size_t p = (size_t)y * w + x;
            for (int k = 0; k < 3; k++) {
                size_t q = 3 * p + (size_t)k;
                float v[4] = {(float)(render[q] * sf), (float)(ref[q] * sf), (float)((render[q] - direct[q]) * si),
                              (float)((ref[q] - direct[q]) * si)};
                for (int c = 0; c < 4; c++) out[3 * ((size_t)y * 4 * w + (size_t)c * w + x) + (size_t)k] = v[c];
            }
            const uint8_t f = flags ? flags[(size_t)(y / block) * ((w + block - 1) / block) + x / block] : 0;
            const int edge = x % block == 0 || y % block == 0 || x % block == block - 1 || y % block == block - 1 ||
                             x == w - 1 || y == h - 1;
            if (edge && (f == RADM_COMPARE_BLOCK_BRIGHT || f == RADM_COMPARE_BLOCK_DARK)) {
                float *q = out + 3 * ((size_t)y * 4 * w + 2 * (size_t)w + x);
                q[0] = f == RADM_COMPARE_BLOCK_BRIGHT ? 1.0f : 0.1f;
                q[1] = 0.1f;
                q[2] = f == RADM_COMPARE_BLOCK_DARK ? 1.0f : 0.1f;
            }
        }
    radm_result r = radm_image_write_png(path, out, 4 * w, h, 1.0f, err);
    free(ind);
    free(out);
    return r;
}

static void dilate(uint8_t *mask, uint32_t w, uint32_t h)
{
    uint8_t *m = malloc((size_t)w * h);
    if (!m) return;
    memcpy(m, mask, (size_t)w * h);
    for (uint32_t y = 0; y < h; y++)
        for (uint32_t x = 0; x < w; x++) {
            if (!m[(size_t)y * w + x]) continue;
            for (int dy = -1; dy <= 1; dy++)
                for (int dx = -1; dx <= 1; dx++) {
                    int64_t yy = (int64_t)y + dy, xx = (int64_t)x + dx;
                    if (yy >= 0 && xx >= 0 && yy < h && xx < w) mask[(size_t)yy * w + (size_t)xx] = 1;
                }
        }
    free(m);
}

typedef struct compare_args {
    const char *in, *out, *refpath, *indirect, *backend;
    long spp, width, height, camera, block, threads, patch_bounces;
    double seed, patch_noise;
    int json, quiet, camera_given, volume, gather, gl, per_patch, no_exact, noise_given, bounces_given;
} compare_args;

/* --indirect and --backend, checked where they are read (radm_cli_spec's
 * other): the first bad argument is the one reported. */
static int parse_choice(void *user, int argc, char **argv, int *i)
{
    compare_args *a = user;
    int r;
    if ((r = radm_cli_string(argc, argv, i, "--indirect", &a->indirect)) != 0) {
        if (r < 0) return radm_cli_usage("compare", usage, "%s", radm_cli_option_error()), -1;
        if (strcmp(a->indirect, "volume") != 0 && strcmp(a->indirect, "patches") != 0 &&
            strcmp(a->indirect, "gather") != 0) {
            radm_cli_usage("compare", usage, "--indirect is 'patches', 'volume' or 'gather', not '%s'", a->indirect);
            return -1;
        }
        return 1;
    }
    if ((r = radm_cli_string(argc, argv, i, "--backend", &a->backend)) != 0) {
        if (r < 0) return radm_cli_usage("compare", usage, "%s", radm_cli_option_error()), -1;
        if (strcmp(a->backend, "cpu") != 0 && strcmp(a->backend, "gl") != 0) {
            radm_cli_usage("compare", usage, "--backend must be cpu or gl, not '%s'", a->backend);
            return -1;
        }
        a->gl = strcmp(a->backend, "gl") == 0;
        return 1;
    }
    return 0;
}

/* RADM_EXIT_OK, RADM_CLI_HELP or a usage error's status. */
static int parse_args(int argc, char **argv, compare_args *a)
{
    const char *cmd = "compare";
    *a = (compare_args){.spp = 256, .width = 256, .height = 256, .block = 8, .seed = 1.0, .patch_noise = 0.01};
    const radm_cli_option options[] = {
        {"--json", .flag = &a->json},
        {"--quiet", .flag = &a->quiet},
        {"-o", .string = &a->out},
        {"--reference", .string = &a->refpath},
        {"--spp", .integer = &a->spp, .min = 1, .max = 1 << 20},
        {"--width", .integer = &a->width, .min = 8, .max = 16384},
        {"--height", .integer = &a->height, .min = 8, .max = 16384},
        {"--camera", .integer = &a->camera, .min = 0, .max = 1 << 20, .given = &a->camera_given},
        {"--block", .integer = &a->block, .min = 1, .max = 1024},
        {"--threads", .integer = &a->threads, .min = 0, .max = 64},
        {"--seed", .number = &a->seed, .min = 0.0, .max = 9007199254740992.0},
        {"--per-patch", .flag = &a->per_patch},
        {"--patch-noise", .number = &a->patch_noise, .min = 1e-4, .max = 1.0, .given = &a->noise_given},
        {"--no-exact", .flag = &a->no_exact},
        {"--patch-bounces", .integer = &a->patch_bounces, .min = 1, .max = 255, .given = &a->bounces_given},
    };
    radm_cli_input input = {0};
    const radm_cli_spec spec = {.cmd = cmd,
                                .usage = usage,
                                .help = help,
                                .options = options,
                                .option_count = RADM_CLI_COUNT(options),
                                .other = parse_choice,
                                .user = a,
                                .input = &input,
                                .operand = &a->in,
                                .operand_name = "SCENE"};
    int status = radm_cli_parse(&spec, argc, argv);
    if (status != RADM_EXIT_OK) return status;
    status = radm_cli_apply_input(cmd, &input);
    if (status != RADM_EXIT_OK) return status;
    if (!a->out) return radm_cli_usage(cmd, usage, "no output folder given (-o DIR)");
    if (!a->per_patch && (a->noise_given || a->bounces_given || a->no_exact))
        return radm_cli_usage(cmd, usage, "--patch-noise, --no-exact and --patch-bounces need --per-patch");
    a->volume = a->indirect ? strcmp(a->indirect, "volume") == 0 : a->gl;
    a->gather = a->indirect && strcmp(a->indirect, "gather") == 0;
    return RADM_EXIT_OK;
}

static void patch_figure_json(radm_json *j, const char *key, const radm_patch_figure *f)
{
    radm_json_key(j, key);
    radm_json_object(j);
    radm_json_knumber(j, "ratio", f->ratio);
    radm_json_knumber(j, "rel_rms", f->rel_rms);
    radm_json_knumber(j, "median_ratio", f->median_ratio);
    radm_json_object_end(j);
}

static const char *indirect_name(const compare_args *a)
{
    return a->volume ? "volume" : a->gather ? "gather" : "patches";
}

static void print_json(FILE *to, const char *in, const char *out, const radm_compare_figures *f, long spp, int gl,
                       const char *indirect, const radm_patch_figures *pf, double seconds)
{
    radm_json j;
    radm_json_begin(&j, to);
    radm_json_kstring(&j, "scene", in);
    radm_json_kstring(&j, "output", out);
    radm_json_kstring(&j, "backend", gl ? "gl" : "cpu");
    radm_json_kstring(&j, "indirect", indirect);
    radm_json_kuint(&j, "spp", (uint64_t)spp);
    radm_json_kuint(&j, "block", f->block);
    radm_json_kuint(&j, "blocks", f->blocks);
    radm_json_kuint(&j, "emitter_pixels", f->emitter_pixels);
    radm_json_knumber(&j, "mean_indirect_ratio", f->mean_indirect_ratio);
    radm_json_knumber(&j, "indirect_share", f->indirect_share);
    radm_json_knumber(&j, "block_rel_rms_with", f->block_rel_rms_with);
    radm_json_knumber(&j, "block_rel_rms_without", f->block_rel_rms_without);
    radm_json_knumber(&j, "error_removed", f->error_removed);
    radm_json_knumber(&j, "indirect_block_rel_rms", f->indirect_block_rel_rms);
    radm_json_knumber(&j, "artefact_share", f->artefact_share);
    radm_json_kuint(&j, "artefact_blocks", f->artefact_bright + f->artefact_dark);
    radm_json_kuint(&j, "artefact_bright", f->artefact_bright);
    radm_json_kuint(&j, "artefact_dark", f->artefact_dark);
    radm_json_kuint(&j, "artefact_eligible", f->artefact_eligible);
    if (pf) {
        radm_json_key(&j, "per_patch");
        radm_json_object(&j);
        radm_json_kuint(&j, "patches", pf->patches);
        radm_json_kuint(&j, "measured", pf->measured);
        radm_json_kuint(&j, "paths", pf->paths);
        radm_json_knumber(&j, "noise", pf->noise);
        patch_figure_json(&j, "exact", &pf->exact);
        patch_figure_json(&j, "file", &pf->file);
        patch_figure_json(&j, "display", &pf->display);
        patch_figure_json(&j, "direct", &pf->direct);
        patch_figure_json(&j, "exact_reference_feed", &pf->exact_ref_feed);
        patch_figure_json(&j, "exact_gather", &pf->exact_gather);
        radm_json_key(&j, "landing");
        radm_json_object(&j);
        static const char *const rule[3] = {"member", "entry", "carried"};
        for (int q = 0; q < 3; q++) {
            radm_json_key(&j, rule[q]);
            radm_json_object(&j);
            radm_json_kuint(&j, "rays", pf->landing[q].rays);
            radm_json_knumber(&j, "share", pf->landing[q].share);
            radm_json_knumber(&j, "plain", pf->landing[q].plain);
            radm_json_knumber(&j, "fed", pf->landing[q].fed);
            radm_json_object_end(&j);
        }
        radm_json_object_end(&j);
        radm_json_knumber(&j, "exact_residual", pf->exact_residual);
        radm_json_knumber(&j, "seconds_reference", pf->seconds_reference);
        radm_json_knumber(&j, "seconds_exact", pf->seconds_exact);
        radm_json_object_end(&j);
    }
    radm_json_knumber(&j, "seconds", seconds);
    radm_json_end(&j);
}

/* The images compare works on (NULL until made), all w x h. */
typedef struct compare_images {
    uint32_t w, h;
    float *render, *direct, *ref;
    uint8_t *mask; /* 1: the pixel sees an emitter, left out of every figure */
} compare_images;

/* The baked render with and without its indirect light. */
static radm_result render_both(const compare_args *a, const radm_scene *scene, compare_images *im, radm_error *err)
{
    radm_render_options ro;
    memset(&ro, 0, sizeof ro);
    ro.width = im->w;
    ro.height = im->h;
    ro.camera = scene->camera_count ? (int32_t)a->camera : -1;
    ro.threads = (uint32_t)a->threads;
    ro.indirect_volume = a->volume;
    ro.final_gather = a->gather;
    ro.backend = a->gl ? RADM_RENDER_GL : RADM_RENDER_CPU;
    radm_result r = RADM_OK;
    void *ctx = NULL;
    if (a->gl && !(ctx = radm_cli_gl_begin(&ro, NULL, err))) r = err->code;
    if (!a->quiet)
        fprintf(stderr, "radm compare: rendering %s (%ux%u), with and without its indirect light\n", a->in, im->w,
                im->h);
    if (r == RADM_OK) r = radm_render_baked(a->in, scene, &ro, im->render, NULL, err);
    ro.direct_only = 1;
    if (r == RADM_OK) r = radm_render_baked(a->in, scene, &ro, im->direct, NULL, err);
    radm_cli_gl_end(ctx);
    return r;
}

/* The reference: path-traced into im->ref (its emitter mask with it), or
 * read from --reference into a new im->ref. */
static radm_result make_reference(const compare_args *a, const radm_scene *scene, compare_images *im, radm_error *err)
{
    radm_pathtrace_options po;
    memset(&po, 0, sizeof po);
    po.width = im->w;
    po.height = im->h;
    po.camera = scene->camera_count ? (int32_t)a->camera : -1;
    po.spp = (uint32_t)a->spp;
    po.seed = (uint64_t)a->seed;
    po.threads = (uint32_t)a->threads;
    po.emitter_mask = im->mask;
    radm_result r;
    if (!a->refpath) {
        radm_progress_mt pp;
        radm_progress_mt_begin(&pp, "compare: path tracing", (uint64_t)im->h, a->quiet);
        po.progress = radm_progress_mt_update;
        po.progress_user = &pp;
        r = radm_pathtrace(scene, &po, im->ref, NULL, err);
        radm_progress_mt_end(&pp);
        return r;
    }
    uint32_t rw, rh;
    r = radm_image_read(a->refpath, &im->ref, &rw, &rh, err);
    if (r == RADM_OK && (rw != im->w || rh != im->h))
        r = radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, a->refpath, "reference", UINT64_MAX,
                           "the reference is %ux%u, the comparison %ux%u", rw, rh, im->w, im->h);
    /* the emitter mask still comes from the scene: 16 samples per pixel */
    float *tmp = r == RADM_OK ? radm_cli_image_alloc("compare", im->w, im->h) : NULL;
    po.spp = 16;
    if (tmp) r = radm_pathtrace(scene, &po, tmp, NULL, err);
    free(tmp);
    return r;
}

/* The figures, then DIR's images: render.exr, direct.exr, reference.exr and
 * the panels of compare.png. */
static radm_result measure_and_write(const compare_args *a, compare_images *im, radm_compare_figures *f,
                                     radm_error *err)
{
    /* Edge pixels of an emitter are antialiased differently by the two
     * renderers (fixed 2 x 2 against random subpixels) and dwarf everything
     * else: the mask grows by one pixel. */
    dilate(im->mask, im->w, im->h);
    const uint32_t block = (uint32_t)a->block;
    uint8_t *flags = malloc((size_t)((im->w + block - 1) / block) * ((im->h + block - 1) / block) + 1);
    if (!flags) return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, a->out, "compare", UINT64_MAX, "out of memory");
    radm_result r = radm_compare_images(im->render, im->direct, im->ref, im->mask, im->w, im->h, block, f, flags, err);
    char path[4200];
    static const char *names[3] = {"render.exr", "direct.exr", "reference.exr"};
    const float *imgs[3] = {im->render, im->direct, im->ref};
    for (int k = 0; k < 3 && r == RADM_OK; k++) {
        snprintf(path, sizeof path, "%s/%s", a->out, names[k]);
        r = radm_image_write_exr(path, imgs[k], im->w, im->h, err);
    }
    if (r == RADM_OK) {
        snprintf(path, sizeof path, "%s/compare.png", a->out);
        r = write_panels(path, im->render, im->direct, im->ref, im->mask, im->w, im->h, flags, block, err);
    }
    free(flags);
    return r;
}

/* The error split by stage on the patches (--per-patch), DIR/patches.csv. */
static radm_result measure_patches(const compare_args *a, const radm_scene *scene, radm_patch_figures *pf,
                                   radm_error *err)
{
    radm_patch_compare_options po;
    memset(&po, 0, sizeof po);
    po.render.threads = (uint32_t)a->threads;
    po.render.indirect_volume = a->volume;
    po.render.final_gather = a->gather;
    po.reference.threads = (uint32_t)a->threads;
    po.reference.seed = (uint64_t)a->seed;
    po.reference.noise = a->patch_noise;
    po.reference.bounces = (uint32_t)a->patch_bounces;
    po.skip_exact = a->no_exact;
    radm_progress_mt pp;
    radm_progress_mt_begin(&pp, "compare: patch reference", 1000, a->quiet);
    po.reference.progress = radm_progress_mt_update;
    po.reference.progress_user = &pp;
    char csv[4200];
    snprintf(csv, sizeof csv, "%s/patches.csv", a->out);
    radm_result r = radm_compare_patches(a->in, scene, &po, pf, csv, err);
    radm_progress_mt_end(&pp);
    return r;
}

/* DIR/compare.json, then the same on stdout (--json) or the summary line. */
static void print_results(const compare_args *a, const radm_compare_figures *f, const radm_patch_figures *pf,
                          double seconds)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/compare.json", a->out);
    FILE *jf = fopen(path, "w");
    if (jf) {
        print_json(jf, a->in, a->out, f, a->spp, a->gl, indirect_name(a), pf, seconds);
        fclose(jf);
    }
    if (a->json)
        print_json(stdout, a->in, a->out, f, a->spp, a->gl, indirect_name(a), pf, seconds);
    else if (!a->quiet && pf)
        fprintf(stderr,
                "radm compare: per patch (%u of %u lit, %u paths each, reference noise %.2f%%): indirect ratio "
                "exact model %.3f, file %.3f, display %.3f (rel. RMS %.1f%%, %.1f%%, %.1f%%); direct light fed "
                "%.3f of the reference's\n",
                pf->measured, pf->patches, pf->paths, 100.0 * pf->noise, pf->exact.ratio, pf->file.ratio,
                pf->display.ratio, 100.0 * pf->exact.rel_rms, 100.0 * pf->file.rel_rms, 100.0 * pf->display.rel_rms,
                pf->direct.ratio);
    if (!a->json && !a->quiet)
        fprintf(stderr,
                "radm compare: mean indirect ratio %.3f (indirect %.1f%% of the image); %ux%u-block RMS "
                "%.2f%% with the baked indirect light, %.2f%% without (%.0f%% of the error removed); "
                "artefact blocks %.1f%% (%u too bright, %u too dark of %u where the indirect light shows); "
                "wrote %s/compare.png (%.1f s)\n",
                f->mean_indirect_ratio, 100.0 * f->indirect_share, f->block, f->block, 100.0 * f->block_rel_rms_with,
                100.0 * f->block_rel_rms_without, 100.0 * f->error_removed, 100.0 * f->artefact_share,
                f->artefact_bright, f->artefact_dark, f->artefact_eligible, a->out, seconds);
}

static int run(int argc, char **argv)
{
    const char *cmd = "compare";
    compare_args a;
    int status = parse_args(argc, argv, &a);
    if (status != RADM_EXIT_OK) return status == RADM_CLI_HELP ? RADM_EXIT_OK : status;
    const double t0 = radm_monotonic_seconds();
    radm_scene *scene = NULL;
    status = radm_cli_load_scene(cmd, a.in, a.quiet, a.camera_given, a.camera, &scene);
    if (status != RADM_EXIT_OK) return status;
    if (radm_cli_make_dirs(a.out) != 0) {
        radm_cli_errorf(cmd, "%s: cannot create the output folder (%s)", a.out, strerror(errno));
        radm_scene_free(scene);
        return RADM_EXIT_REJECTED;
    }
    compare_images im = {(uint32_t)a.width, (uint32_t)a.height, NULL, NULL, NULL, NULL};
    im.render = radm_cli_image_alloc(cmd, im.w, im.h);
    im.direct = radm_cli_image_alloc(cmd, im.w, im.h);
    im.mask = calloc((size_t)im.w * im.h, 1);
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_compare_figures f;
    radm_result r = RADM_OK;
    if (!im.render || !im.direct || !im.mask) {
        status = RADM_EXIT_RESOURCES;
        goto done;
    }
    r = render_both(&a, scene, &im, &err);
    if (r == RADM_OK && !a.refpath && !(im.ref = radm_cli_image_alloc(cmd, im.w, im.h))) {
        status = RADM_EXIT_RESOURCES;
        goto done;
    }
    if (r == RADM_OK) r = make_reference(&a, scene, &im, &err);
    if (r == RADM_OK) r = measure_and_write(&a, &im, &f, &err);
    radm_patch_figures pf;
    if (r == RADM_OK && a.per_patch) r = measure_patches(&a, scene, &pf, &err);
    if (r != RADM_OK) {
        if (!err.file[0]) snprintf(err.file, sizeof err.file, "%s", a.in);
        status = radm_cli_report(cmd, &err);
        goto done;
    }
    print_results(&a, &f, a.per_patch ? &pf : NULL, radm_monotonic_seconds() - t0);
done:
    free(im.render);
    free(im.direct);
    free(im.ref);
    free(im.mask);
    radm_scene_free(scene);
    return status;
}

const radm_command radm_cmd_compare = {
    "compare", "a baked render against a path-traced reference: indirect ratio, block RMS", run};
