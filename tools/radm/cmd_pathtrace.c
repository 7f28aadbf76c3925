/* radm pathtrace SCENE -o IMAGE: the path-traced reference image of a glTF
 * scene (radm_render.h radm_pathtrace), with its own noise measured from two
 * half-sample images of different seeds. */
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
    "radm pathtrace SCENE -o IMAGE [--spp N] [--width W] [--height H] [--camera N]\n"
    "                      [--seed S] [--threads N] [--max-depth K] [--exposure X] [--json] [--quiet]";

static const char help[] =
    "An unbiased path-traced reference of a glTF scene: Lambertian surfaces with\n"
    "the scene's albedos and textures, its emissive surfaces (next-event estimation\n"
    "by power) and KHR_lights_punctual lights, Russian roulette after 3 bounces.\n"
    "Pixel values are in the radiosity pipeline's unit (pi x radiance), as\n"
    "`radm render` writes them. IMAGE: .exr (linear float) or .png (sRGB, times\n"
    "--exposure, clamped). The same --seed gives the same bytes for any --threads.\n"
    "The image is the average of two halves of the samples rendered with different\n"
    "seeds; their difference gives the noise (--json: noise.rel_rms).\n\n"
    "  -o IMAGE       output image (.exr or .png)\n"
    "  --spp N        samples per pixel (default 64)\n"
    "  --width W, --height H   image size (default 256 x 256)\n"
    "  --camera N     camera index (default 0; a default view without cameras)\n"
    "  --seed S       random seed (default 1)\n"
    "  --threads N    worker threads (default: all cores)\n"
    "  --max-depth K  gather light at the first K surface points only (biased on\n"
    "                 purpose: 1 = direct light, 1 + B = B indirect bounces, to\n"
    "                 compare with a B-bounce transfer); default 0 = unlimited\n"
    "  --exposure X   PNG only: multiply before encoding (default 1)\n"
    "  --json         one JSON object on stdout\n"
    "  --quiet        no progress or warnings\n\n"
    "exit status: 0 written, 1 scene rejected, 2 usage error, 3 resources\n";

typedef struct pathtrace_args {
    const char *in, *out;
    long spp, width, height, camera, threads, max_depth;
    double seed, exposure;
    int json, quiet, camera_given;
} pathtrace_args;

/* RADM_EXIT_OK, RADM_CLI_HELP or a usage error's status. */
static int parse_args(int argc, char **argv, pathtrace_args *a)
{
    const char *cmd = "pathtrace";
    *a = (pathtrace_args){.spp = 64, .width = 256, .height = 256, .seed = 1.0, .exposure = 1.0};
    const radm_cli_option options[] = {
        {"--json", .flag = &a->json},
        {"--quiet", .flag = &a->quiet},
        {"-o", .string = &a->out},
        {"--spp", .integer = &a->spp, .min = 1, .max = 1 << 20},
        {"--width", .integer = &a->width, .min = 1, .max = 16384},
        {"--height", .integer = &a->height, .min = 1, .max = 16384},
        {"--camera", .integer = &a->camera, .min = 0, .max = 1 << 20, .given = &a->camera_given},
        {"--threads", .integer = &a->threads, .min = 0, .max = 64},
        {"--max-depth", .integer = &a->max_depth, .min = 0, .max = 1 << 16},
        {"--seed", .number = &a->seed, .min = 0.0, .max = 9007199254740992.0},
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
    if (!a->out) return radm_cli_usage(cmd, usage, "no output image given (-o IMAGE)");
    if (radm_image_format_of(a->out) == RADM_IMAGE_UNKNOWN)
        return radm_cli_usage(cmd, usage, "%s: the output must end in .exr or .png", a->out);
    return RADM_EXIT_OK;
}

/* Traces into rgb (progress on stderr) and writes the image. */
static radm_result trace_image(const pathtrace_args *a, const radm_scene *scene, float *rgb, radm_pathtrace_options *po,
                               radm_pathtrace_stats *st, radm_error *err)
{
    memset(po, 0, sizeof *po);
    po->width = (uint32_t)a->width;
    po->height = (uint32_t)a->height;
    po->camera = scene->camera_count ? (int32_t)a->camera : -1;
    po->spp = (uint32_t)a->spp;
    po->seed = (uint64_t)a->seed;
    po->threads = (uint32_t)a->threads;
    po->max_depth = (uint32_t)a->max_depth;
    radm_progress_mt pp;
    radm_progress_mt_begin(&pp, "pathtrace", (uint64_t)a->height, a->quiet);
    po->progress = radm_progress_mt_update;
    po->progress_user = &pp;
    radm_result r = radm_pathtrace(scene, po, rgb, st, err);
    radm_progress_mt_end(&pp);
    /* the progress lived on this stack */
    po->progress = NULL;
    po->progress_user = NULL;
    if (r == RADM_OK) r = radm_image_write(a->out, rgb, po->width, po->height, (float)a->exposure, err);
    return r;
}

/* The noise object: null figures when the two halves could not be compared. */
static void json_noise(radm_json *j, const radm_pathtrace_stats *st)
{
    radm_json_key(j, "noise");
    radm_json_object(j);
    radm_json_kuint(j, "spp_a", st->spp_a);
    radm_json_kuint(j, "spp_b", st->spp_b);
    if (st->noise_rel >= 0.0) {
        radm_json_knumber(j, "rel_rms", st->noise_rel);
        radm_json_knumber(j, "half_rel_rms", st->noise_half_rel);
    } else {
        radm_json_key(j, "surface_rel_rms");
        radm_json_null(j);
        radm_json_key(j, "rel_rms");
        radm_json_null(j);
        radm_json_key(j, "half_rel_rms");
        radm_json_null(j);
    }
    if (st->noise_rel >= 0.0 && st->noise_surface_rel >= 0.0)
        radm_json_knumber(j, "surface_rel_rms", st->noise_surface_rel);
    radm_json_kuint(j, "emitter_pixels", st->emitter_pixels);
    radm_json_object_end(j);
}

static void print_json(const pathtrace_args *a, const radm_scene *scene, const radm_pathtrace_options *po,
                       const radm_pathtrace_stats *st)
{
    radm_json j;
    radm_json_begin(&j, stdout);
    radm_json_kstring(&j, "scene", a->in);
    radm_json_kstring(&j, "output", a->out);
    radm_json_kuint(&j, "width", po->width);
    radm_json_kuint(&j, "height", po->height);
    radm_json_kuint(&j, "spp", po->spp);
    radm_json_kuint(&j, "seed", po->seed);
    radm_json_kuint(&j, "max_depth", po->max_depth);
    radm_json_kint(&j, "camera", po->camera);
    radm_json_kuint(&j, "triangles", scene->triangle_count);
    radm_json_kuint(&j, "rays", st->rays);
    radm_json_knumber(&j, "seconds", st->seconds);
    json_noise(&j, st);
    float mean[3] = {(float)st->mean[0], (float)st->mean[1], (float)st->mean[2]};
    radm_json_kvec3(&j, "mean", mean);
    radm_json_end(&j);
}

static int run(int argc, char **argv)
{
    const char *cmd = "pathtrace";
    pathtrace_args a;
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
    radm_pathtrace_options po;
    radm_pathtrace_stats st;
    radm_result r = trace_image(&a, scene, rgb, &po, &st, &err);
    free(rgb);
    if (r != RADM_OK) {
        if (!err.file[0]) snprintf(err.file, sizeof err.file, "%s", a.in);
        radm_scene_free(scene);
        return radm_cli_report(cmd, &err);
    }
    if (a.json) {
        print_json(&a, scene, &po, &st);
    } else if (!a.quiet) {
        fprintf(stderr, "radm pathtrace: wrote %s (%ux%u, %u spp, %.2f s", a.out, po.width, po.height, po.spp,
                st.seconds);
        if (st.noise_rel >= 0.0)
            fprintf(stderr, ", noise %.3g%% relative RMS, %.3g%% on the surfaces", 100.0 * st.noise_rel,
                    100.0 * st.noise_surface_rel);
        fprintf(stderr, ")\n");
    }
    radm_scene_free(scene);
    return RADM_EXIT_OK;
}

const radm_command radm_cmd_pathtrace = {"pathtrace", "path-traced reference image of a glTF scene (Embree)", run};
