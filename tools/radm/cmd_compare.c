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
#include "radm/image.h"
#include "radm/render.h"
#include "radm/scene.h"

static const char usage[] =
    "radm compare BAKED.gltf|.glb -o DIR [--spp N] [--width W] [--height H] [--camera N]\n"
    "                    [--block B] [--seed S] [--threads N] [--reference IMAGE.exr]\n"
    "                    [--backend cpu|gl] [--indirect volume|patches] [--json] [--quiet]";

static void help(void)
{
    printf("usage: %s\n\n"
           "Renders a baked scene (`radm render`) with and without its baked\n"
           "indirect light and path-traces the same view (`radm pathtrace`), then measures:\n"
           "  mean indirect ratio   mean of (render - direct) over mean of (reference - direct)\n"
           "  indirect share        the reference's indirect light over its whole image\n"
           "  block RMS with/without  relative RMS over B x B pixel block means of the render\n"
           "                        with the baked indirect light, and of the direct-only one,\n"
           "                        against the reference; error removed = 1 - with / without\n"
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
           "  --indirect volume|patches  the render's indirect light per point, as radm render\n"
           "                  (default: volume with --backend gl, patches with cpu)\n"
           "  --json          one JSON object on stdout\n"
           "  --quiet         no progress\n\n"
           "exit status: 0 done, 1 scene rejected, 2 usage error, 3 resources\n",
           usage);
}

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
 * reference's 95th percentile, the indirect ones by the reference indirect's. */
static radm_result write_panels(const char *path, const float *render, const float *direct, const float *ref,
                                const uint8_t *mask, uint32_t w, uint32_t h, radm_error *err)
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
                float v[4] = {(float)(render[q] * sf), (float)(ref[q] * sf),
                              (float)((render[q] - direct[q]) * si), (float)((ref[q] - direct[q]) * si)};
                for (int c = 0; c < 4; c++) out[3 * ((size_t)y * 4 * w + (size_t)c * w + x) + (size_t)k] = v[c];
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

static int parse(int argc, char **argv, const char **in, const char **out, const char **refpath, long *v, double *seed,
                 int *json, int *quiet, int *camera_given, int *volume, int *gl)
{
    const char *cmd = "compare", *indirect = NULL, *backend = NULL;
    for (int i = 1; i < argc; i++) {
        int r;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            help();
            return -1;
        }
        if (radm_cli_flag(argv, &i, "--json")) { *json = 1; continue; }
        if (radm_cli_flag(argv, &i, "--quiet")) { *quiet = 1; continue; }
        if ((r = radm_cli_string(argc, argv, &i, "-o", out)) != 0) { if (r < 0) return RADM_EXIT_USAGE; continue; }
        if ((r = radm_cli_string(argc, argv, &i, "--reference", refpath)) != 0) { if (r < 0) return RADM_EXIT_USAGE; continue; }
        if ((r = radm_cli_string(argc, argv, &i, "--indirect", &indirect)) != 0) {
            if (r < 0) return RADM_EXIT_USAGE;
            if (strcmp(indirect, "volume") != 0 && strcmp(indirect, "patches") != 0)
                return radm_cli_usage(cmd, usage, "--indirect is 'patches' or 'volume', not '%s'", indirect);
            continue;
        }
        if ((r = radm_cli_string(argc, argv, &i, "--backend", &backend)) != 0) {
            if (r < 0) return RADM_EXIT_USAGE;
            if (strcmp(backend, "cpu") != 0 && strcmp(backend, "gl") != 0)
                return radm_cli_usage(cmd, usage, "--backend must be cpu or gl, not '%s'", backend);
            *gl = strcmp(backend, "gl") == 0;
            continue;
        }
        static const struct { const char *name; long min, max; } ints[] = {
            {"--spp", 1, 1 << 20}, {"--width", 8, 16384}, {"--height", 8, 16384},
            {"--camera", 0, 1 << 20}, {"--block", 1, 1024}, {"--threads", 0, 64}};
        int matched = 0;
        for (int k = 0; k < 6 && !matched; k++) {
            if ((r = radm_cli_int(argc, argv, &i, ints[k].name, ints[k].min, ints[k].max, &v[k])) != 0) {
                if (r < 0) return RADM_EXIT_USAGE;
                if (k == 3) *camera_given = 1;
                matched = 1;
            }
        }
        if (matched) continue;
        if ((r = radm_cli_double(argc, argv, &i, "--seed", 0.0, 9007199254740992.0, seed)) != 0) { if (r < 0) return RADM_EXIT_USAGE; continue; }
        if (argv[i][0] == '-' && argv[i][1] != '\0') return radm_cli_usage(cmd, usage, "unknown option '%s'", argv[i]);
        if (*in) return radm_cli_usage(cmd, usage, "one SCENE only");
        *in = argv[i];
    }
    if (!*in) return radm_cli_usage(cmd, usage, "no SCENE given");
    if (!*out) return radm_cli_usage(cmd, usage, "no output folder given (-o DIR)");
    *volume = indirect ? strcmp(indirect, "volume") == 0 : *gl;
    return 0;
}

static void print_json(FILE *to, const char *in, const char *out, const radm_compare_figures *f, long spp,
                       int gl, int volume, double seconds)
{
    radm_json j;
    radm_json_begin(&j, to);
    radm_json_kstring(&j, "scene", in);
    radm_json_kstring(&j, "output", out);
    radm_json_kstring(&j, "backend", gl ? "gl" : "cpu");
    radm_json_kstring(&j, "indirect", volume ? "volume" : "patches");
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
    radm_json_knumber(&j, "seconds", seconds);
    radm_json_end(&j);
}

static int run(int argc, char **argv)
{
    const char *cmd = "compare", *in = NULL, *out = NULL, *refpath = NULL;
    long v[6] = {256, 256, 256, 0, 8, 0}; /* spp width height camera block threads */
    double seed = 1.0;
    int json = 0, quiet = 0, camera_given = 0, volume = 0, gl = 0;
    int pr = parse(argc, argv, &in, &out, &refpath, v, &seed, &json, &quiet, &camera_given, &volume, &gl);
    if (pr == -1) return RADM_EXIT_OK;
    if (pr) return pr;
    const double t0 = radm_cli_now();
    radm_scene *scene = NULL;
    int status = radm_cli_load_scene(cmd, in, quiet, camera_given, v[3], &scene);
    if (status != RADM_EXIT_OK) return status;
    if (radm_cli_make_dirs(out) != 0) {
        radm_cli_errorf(cmd, "%s: cannot create the output folder (%s)", out, strerror(errno));
        radm_scene_free(scene);
        return RADM_EXIT_REJECTED;
    }
    const uint32_t w = (uint32_t)v[1], h = (uint32_t)v[2];
    float *render = radm_cli_image_alloc(cmd, w, h), *direct = radm_cli_image_alloc(cmd, w, h), *ref = NULL;
    uint8_t *mask = calloc((size_t)w * h, 1);
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_result r = RADM_OK;
    if (!render || !direct || !mask) {
        status = RADM_EXIT_RESOURCES;
        goto done;
    }
    radm_render_options ro;
    memset(&ro, 0, sizeof ro);
    ro.width = w;
    ro.height = h;
    ro.camera = scene->camera_count ? (int32_t)v[3] : -1;
    ro.threads = (uint32_t)v[5];
    ro.indirect_volume = volume;
    ro.backend = gl ? RADM_RENDER_GL : RADM_RENDER_CPU;
    void *ctx = NULL;
    if (gl && !(ctx = radm_cli_gl_begin(&ro, NULL, &err))) r = err.code;
    if (!quiet) fprintf(stderr, "radm compare: rendering %s (%ux%u), with and without its indirect light\n", in, w, h);
    if (r == RADM_OK) r = radm_render_baked(in, scene, &ro, render, NULL, &err);
    ro.direct_only = 1;
    if (r == RADM_OK) r = radm_render_baked(in, scene, &ro, direct, NULL, &err);
    radm_cli_gl_end(ctx);
    /* The reference: path-traced (its emitter mask with it), or given. */
    radm_pathtrace_options po;
    memset(&po, 0, sizeof po);
    po.width = w;
    po.height = h;
    po.camera = ro.camera;
    po.spp = (uint32_t)v[0];
    po.seed = (uint64_t)seed;
    po.threads = (uint32_t)v[5];
    po.emitter_mask = mask;
    if (r == RADM_OK && refpath) {
        uint32_t rw, rh;
        r = radm_image_read(refpath, &ref, &rw, &rh, &err);
        if (r == RADM_OK && (rw != w || rh != h))
            r = radm_error_set(&err, RADM_ERROR_INVALID_ARGUMENT, refpath, "reference", UINT64_MAX,
                               "the reference is %ux%u, the comparison %ux%u", rw, rh, w, h);
        /* the emitter mask still comes from the scene: 16 samples per pixel */
        float *tmp = r == RADM_OK ? radm_cli_image_alloc(cmd, w, h) : NULL;
        po.spp = 16;
        if (tmp) r = radm_pathtrace(scene, &po, tmp, NULL, &err);
        free(tmp);
        po.spp = (uint32_t)v[0];
    } else if (r == RADM_OK) {
        ref = radm_cli_image_alloc(cmd, w, h);
        if (!ref) {
            status = RADM_EXIT_RESOURCES;
            goto done;
        }
        radm_progress_mt pp;
        radm_progress_mt_begin(&pp, "compare: path tracing", (uint64_t)h, quiet);
        po.progress = radm_progress_mt_update;
        po.progress_user = &pp;
        r = radm_pathtrace(scene, &po, ref, NULL, &err);
        radm_progress_mt_end(&pp);
    }
    /* Edge pixels of an emitter are antialiased differently by the two
     * renderers (fixed 2 x 2 against random subpixels) and dwarf everything
     * else: the mask grows by one pixel. */
    if (r == RADM_OK) dilate(mask, w, h);
    radm_compare_figures f;
    if (r == RADM_OK) r = radm_compare_images(render, direct, ref, mask, w, h, (uint32_t)v[4], &f, &err);
    char path[4200];
    static const char *names[3] = {"render.exr", "direct.exr", "reference.exr"};
    const float *imgs[3] = {render, direct, ref};
    for (int k = 0; k < 3 && r == RADM_OK; k++) {
        snprintf(path, sizeof path, "%s/%s", out, names[k]);
        r = radm_image_write_exr(path, imgs[k], w, h, &err);
    }
    if (r == RADM_OK) {
        snprintf(path, sizeof path, "%s/compare.png", out);
        r = write_panels(path, render, direct, ref, mask, w, h, &err);
    }
    if (r != RADM_OK) {
        if (!err.file[0]) snprintf(err.file, sizeof err.file, "%s", in);
        status = radm_cli_report(cmd, &err);
        goto done;
    }
    const double seconds = radm_cli_now() - t0;
    snprintf(path, sizeof path, "%s/compare.json", out);
    FILE *jf = fopen(path, "w");
    if (jf) {
        print_json(jf, in, out, &f, v[0], gl, volume, seconds);
        fclose(jf);
    }
    if (json) print_json(stdout, in, out, &f, v[0], gl, volume, seconds);
    else if (!quiet)
        fprintf(stderr,
                "radm compare: mean indirect ratio %.3f (indirect %.1f%% of the image); %ux%u-block RMS "
                "%.2f%% with the baked indirect light, %.2f%% without (%.0f%% of the error removed); "
                "wrote %s/compare.png (%.1f s)\n",
                f.mean_indirect_ratio, 100.0 * f.indirect_share, f.block, f.block, 100.0 * f.block_rel_rms_with,
                100.0 * f.block_rel_rms_without, 100.0 * f.error_removed, out, seconds);
done:
    free(render);
    free(direct);
    free(ref);
    free(mask);
    radm_scene_free(scene);
    return status;
}

const radm_command radm_cmd_compare = {"compare", "a baked render against a path-traced reference: indirect ratio, block RMS", run};
