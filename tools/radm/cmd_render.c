/* radm render SCENE -o IMAGE: an image of a baked scene, direct light per
 * pixel plus the indirect light the .radm's transfer gives on the CPU or GL
 * runtime (radm_render.h radm_render_baked). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "cli_scene.h"
#include "json.h"
#include "radm/bc1.h"
#include "radm_image.h"
#include "radm_render.h"
#include "radm_scene.h"

static const char usage[] =
    "radm render SCENE -o IMAGE [--backend cpu|gl] [--width W] [--height H] [--camera N]\n"
    "                   [--area-samples K] [--direct-only] [--nearest-patch] [--indirect volume|patches|gather]\n"
    "                   [--exposure X]\n"
    "                   [--threads N] [--json] [--quiet]";

static const char help[] =
    "Draws a baked scene (a glTF with the RADM_radiosity_transfer extension, as\n"
    "`radm bake` writes it) from its camera: per pixel, direct light with shadows\n"
    "(punctual lights by shadow rays, emissive surfaces by a fixed stratified\n"
    "pattern), plus the indirect light of the .radm, times the surface albedo,\n"
    "plus emission. The transfer is fed each patch's direct light measured on the\n"
    "scene's triangles. The indirect light per point comes either from the\n"
    "irradiance volume, exactly as an engine's shader samples it with\n"
    "radm_indirect() (on the GPU with --backend gl, by radm_volume_sample on the\n"
    "CPU), or from the patches, interpolated between neighbouring patches the\n"
    "point sees and gathered over 64 rays so that what is finer than a\n"
    "voxel shades itself (offline quality, CPU shading). Values are in the\n"
    "pipeline's unit (pi x radiance), as `radm pathtrace` writes them. IMAGE:\n"
    ".exr (linear) or .png (sRGB, times --exposure, clamped).\n\n"
    "  -o IMAGE          output image (.exr or .png)\n"
    "  --backend cpu|gl  which runtime evaluates the transfer (default cpu); gl\n"
    "                    uses a headless EGL context\n"
    "  --indirect volume|patches|gather  the indirect light per point (default:\n"
    "                    volume with --backend gl, patches with cpu); gather: a\n"
    "                    final gather over the whole scene, the first bounce computed\n"
    "                    at each ray's hit and the patches' light for the later ones\n"
    "                    (less bias than patches, more grain)\n"
    "  --width W, --height H   image size (default 256 x 256)\n"
    "  --camera N        camera index (default 0)\n"
    "  --area-samples K  K x K fixed points on the emitters (default 8)\n"
    "  --direct-only     leave out the indirect light (to see what the .radm adds)\n"
    "  --nearest-patch   with patches: each point takes its own patch's light, no\n"
    "                    interpolation (shows the voxel blocks it hides)\n"
    "  --exposure X      PNG only: multiply before encoding (default 1)\n"
    "  --threads N       threads of the CPU runtime and the ray casting\n"
    "  --json            one JSON object on stdout\n"
    "  --quiet           no warnings\n\n"
    "exit status: 0 written, 1 not a baked scene / .radm missing or damaged,\n"
    "2 usage error, 3 resources\n";

typedef struct render_args {
    const char *in, *out, *backend, *indirect;
    long width, height, camera, threads, area;
    double exposure;
    int json, quiet, camera_given, direct_only, nearest;
    radm_render_backend be;
} render_args;

/* RADM_EXIT_OK, RADM_CLI_HELP or a usage error's status. */
static int parse_args(int argc, char **argv, render_args *a)
{
    const char *cmd = "render";
    *a = (render_args){.backend = "cpu", .width = 256, .height = 256, .area = 8, .exposure = 1.0};
    const radm_cli_option options[] = {
        {"--json", .flag = &a->json},
        {"--quiet", .flag = &a->quiet},
        {"--direct-only", .flag = &a->direct_only},
        {"--nearest-patch", .flag = &a->nearest},
        {"--indirect", .string = &a->indirect},
        {"-o", .string = &a->out},
        {"--backend", .string = &a->backend},
        {"--width", .integer = &a->width, .min = 1, .max = 16384},
        {"--height", .integer = &a->height, .min = 1, .max = 16384},
        {"--camera", .integer = &a->camera, .min = 0, .max = 1 << 20, .given = &a->camera_given},
        {"--area-samples", .integer = &a->area, .min = 1, .max = 64},
        {"--threads", .integer = &a->threads, .min = 0, .max = 64},
        {"--exposure", .number = &a->exposure, .min = 0.0, .max = 1e30},
    };
    radm_cli_input input = {0};
    const radm_cli_spec spec = {.cmd = cmd,
                                .usage = usage,
                                .help = help,
                                .options = options,
                                .option_count = RADM_CLI_COUNT(options),
                                .input = &input,
                                .operand = &a->in,
                                .operand_name = "SCENE"};
    int status = radm_cli_parse(&spec, argc, argv);
    if (status != RADM_EXIT_OK) return status;
    status = radm_cli_apply_input(cmd, &input);
    if (status != RADM_EXIT_OK) return status;
    if (!a->indirect) a->indirect = strcmp(a->backend, "gl") == 0 ? "volume" : "patches";
    if (strcmp(a->indirect, "volume") != 0 && strcmp(a->indirect, "patches") != 0 && strcmp(a->indirect, "gather") != 0)
        return radm_cli_usage(cmd, usage, "--indirect is 'patches', 'volume' or 'gather', not '%s'", a->indirect);
    if (a->nearest && strcmp(a->indirect, "patches") != 0)
        return radm_cli_usage(cmd, usage, "--nearest-patch needs --indirect patches");
    if (!a->out) return radm_cli_usage(cmd, usage, "no output image given (-o IMAGE)");
    if (radm_image_format_of(a->out) == RADM_IMAGE_UNKNOWN)
        return radm_cli_usage(cmd, usage, "%s: the output must end in .exr or .png", a->out);
    if (strcmp(a->backend, "cpu") == 0)
        a->be = RADM_RENDER_CPU;
    else if (strcmp(a->backend, "gl") == 0)
        a->be = RADM_RENDER_GL;
    else
        return radm_cli_usage(cmd, usage, "--backend must be cpu or gl, not '%s'", a->backend);
    return RADM_EXIT_OK;
}

/* Renders into rgb and writes the image; what the output reports comes back
 * in st and gl_platform. */
static radm_result render_image(const render_args *a, const radm_scene *scene, float *rgb, radm_render_options *ro,
                                radm_render_stats *st, const char **gl_platform, radm_error *err)
{
    memset(ro, 0, sizeof *ro);
    ro->width = (uint32_t)a->width;
    ro->height = (uint32_t)a->height;
    ro->camera = scene->camera_count ? (int32_t)a->camera : -1;
    ro->backend = a->be;
    ro->threads = (uint32_t)a->threads;
    ro->area_samples = (uint32_t)a->area;
    ro->direct_only = a->direct_only;
    ro->nearest_patch = a->nearest;
    ro->indirect_volume = strcmp(a->indirect, "volume") == 0;
    ro->final_gather = strcmp(a->indirect, "gather") == 0;
    radm_result r = RADM_OK;
    void *ctx = NULL;
    if (a->be == RADM_RENDER_GL && !(ctx = radm_cli_gl_begin(ro, gl_platform, err))) r = err->code;
    memset(st, 0, sizeof *st);
    if (r == RADM_OK) r = radm_render_baked(a->in, scene, ro, rgb, st, err);
    radm_cli_gl_end(ctx);
    if (r == RADM_OK) r = radm_image_write(a->out, rgb, ro->width, ro->height, (float)a->exposure, err);
    return r;
}

static void print_json(const render_args *a, const radm_render_options *ro, const radm_render_stats *st,
                       const char *gl_platform)
{
    radm_json j;
    radm_json_begin(&j, stdout);
    radm_json_kstring(&j, "scene", a->in);
    radm_json_kstring(&j, "radm", st->radm_path);
    radm_json_kstring(&j, "output", a->out);
    radm_json_kstring(&j, "backend", a->be == RADM_RENDER_GL ? "gl" : "cpu");
    radm_json_kstring(&j, "indirect", a->indirect);
    if (gl_platform) radm_json_kstring(&j, "gl_platform", gl_platform);
    radm_json_kuint(&j, "width", ro->width);
    radm_json_kuint(&j, "height", ro->height);
    radm_json_kint(&j, "camera", ro->camera);
    radm_json_kuint(&j, "patches", st->patches);
    radm_json_kstring(&j, "feed", st->feed == 2 ? "direct" : "emission");
    radm_json_knumber(&j, "solve_ms", st->solve_ms);
    radm_json_kstring(&j, "decoder", radm_bc1_decoder_name(st->file_rule));
    if (a->be == RADM_RENDER_GL)
        radm_json_kstring(&j, "gl_decoder", st->driver_rule ? radm_bc1_decoder_name(st->driver_rule) : "unknown");
    radm_json_knumber(&j, "seconds", st->seconds);
    float mean[3] = {(float)st->mean[0], (float)st->mean[1], (float)st->mean[2]};
    radm_json_kvec3(&j, "mean", mean);
    radm_json_end(&j);
}

/* The GL decoding-rule note (unless --quiet), then the summary line (unless
 * --json or --quiet), both on stderr. */
static void print_text(const render_args *a, const radm_render_options *ro, const radm_render_stats *st)
{
    if (!a->quiet && a->be == RADM_RENDER_GL && st->driver_rule != st->file_rule)
        fprintf(stderr,
                "radm render: note: this GL driver decodes BC1 by the %s rule, the file was encoded for %s: the "
                "tiles are decoded in the shader by the file's rule (the same light, a slower matrix pass; "
                "docs/ENGINE.md); rebake with --decoder %s for the texture units\n",
                st->driver_rule ? radm_bc1_decoder_name(st->driver_rule) : "an unknown",
                radm_bc1_decoder_name(st->file_rule),
                st->driver_rule ? radm_bc1_decoder_name(st->driver_rule) : "RULE");
    if (a->json || a->quiet) return;
    fprintf(stderr, "radm render: wrote %s (%ux%u, %s backend, indirect by the %s, %u patches, %.2f s)\n", a->out,
            ro->width, ro->height, a->be == RADM_RENDER_GL ? "gl" : "cpu",
            ro->indirect_volume ? "irradiance volume" : "patches", st->patches, st->seconds);
}

static int run(int argc, char **argv)
{
    const char *cmd = "render";
    render_args a;
    int status = parse_args(argc, argv, &a);
    if (status != RADM_EXIT_OK) return status == RADM_CLI_HELP ? RADM_EXIT_OK : status;
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_scene *scene = NULL;
    status = radm_cli_load_scene(cmd, a.in, a.quiet, a.camera_given, a.camera, &scene);
    if (status != RADM_EXIT_OK) return status;
    float *rgb = radm_cli_image_alloc(cmd, a.width, a.height);
    if (!rgb) {
        radm_scene_free(scene);
        return RADM_EXIT_RESOURCES;
    }
    radm_render_options ro;
    radm_render_stats st;
    const char *gl_platform = NULL;
    radm_result r = render_image(&a, scene, rgb, &ro, &st, &gl_platform, &err);
    free(rgb);
    if (r != RADM_OK) {
        radm_scene_free(scene);
        return radm_cli_report(cmd, &err);
    }
    if (a.json) print_json(&a, &ro, &st, gl_platform);
    print_text(&a, &ro, &st);
    radm_scene_free(scene);
    return RADM_EXIT_OK;
}

const radm_command radm_cmd_render = {"render", "image of a baked scene: direct light plus the .radm's indirect light",
                                      run};
