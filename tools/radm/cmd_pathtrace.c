/* radm pathtrace SCENE -o IMAGE: the path-traced reference image of a glTF
 * scene (radm/render.h radm_pathtrace), with its own noise measured from two
 * half-sample images of different seeds. */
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
    "radm pathtrace SCENE -o IMAGE [--spp N] [--width W] [--height H] [--camera N]\n"
    "                      [--seed S] [--threads N] [--max-depth K] [--exposure X] [--json] [--quiet]";

static int run(int argc, char **argv)
{
    const char *cmd = "pathtrace", *in = NULL, *out = NULL;
    long spp = 64, width = 256, height = 256, camera = 0, threads = 0, max_depth = 0;
    double seed = 1.0, exposure = 1.0;
    int json = 0, quiet = 0, camera_given = 0;
    for (int i = 1; i < argc; i++) {
        int r;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            printf("usage: %s\n\n"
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
                   "exit status: 0 written, 1 scene rejected, 2 usage error, 3 resources\n",
                   usage);
            return RADM_EXIT_OK;
        }
        if (radm_cli_flag(argv, &i, "--json")) { json = 1; continue; }
        if (radm_cli_flag(argv, &i, "--quiet")) { quiet = 1; continue; }
        if ((r = radm_cli_string(argc, argv, &i, "-o", &out)) != 0) { if (r < 0) return RADM_EXIT_USAGE; continue; }
        if ((r = radm_cli_int(argc, argv, &i, "--spp", 1, 1 << 20, &spp)) != 0) { if (r < 0) return RADM_EXIT_USAGE; continue; }
        if ((r = radm_cli_int(argc, argv, &i, "--width", 1, 16384, &width)) != 0) { if (r < 0) return RADM_EXIT_USAGE; continue; }
        if ((r = radm_cli_int(argc, argv, &i, "--height", 1, 16384, &height)) != 0) { if (r < 0) return RADM_EXIT_USAGE; continue; }
        if ((r = radm_cli_int(argc, argv, &i, "--camera", 0, 1 << 20, &camera)) != 0) { if (r < 0) return RADM_EXIT_USAGE; camera_given = 1; continue; }
        if ((r = radm_cli_int(argc, argv, &i, "--threads", 0, 64, &threads)) != 0) { if (r < 0) return RADM_EXIT_USAGE; continue; }
        if ((r = radm_cli_int(argc, argv, &i, "--max-depth", 0, 1 << 16, &max_depth)) != 0) { if (r < 0) return RADM_EXIT_USAGE; continue; }
        if ((r = radm_cli_double(argc, argv, &i, "--seed", 0.0, 9007199254740992.0, &seed)) != 0) { if (r < 0) return RADM_EXIT_USAGE; continue; }
        if ((r = radm_cli_double(argc, argv, &i, "--exposure", 0.0, 1e30, &exposure)) != 0) { if (r < 0) return RADM_EXIT_USAGE; continue; }
        if (argv[i][0] == '-' && argv[i][1] != '\0')
            return radm_cli_usage(cmd, usage, "unknown option '%s'", argv[i]);
        if (in)
            return radm_cli_usage(cmd, usage, "one SCENE only");
        in = argv[i];
    }
    if (!in)
        return radm_cli_usage(cmd, usage, "no SCENE given");
    if (!out)
        return radm_cli_usage(cmd, usage, "no output image given (-o IMAGE)");
    if (radm_image_format_of(out) == RADM_IMAGE_UNKNOWN)
        return radm_cli_usage(cmd, usage, "%s: the output must end in .exr or .png", out);

    radm_error err;
    memset(&err, 0, sizeof err);
    radm_scene *scene = NULL;
    int status = radm_cli_load_scene(cmd, in, quiet, camera_given, camera, &scene);
    if (status != RADM_EXIT_OK) return status;
    float *rgb = radm_cli_image_alloc(cmd, width, height);
    if (!rgb) {
        radm_scene_free(scene);
        return RADM_EXIT_RESOURCES;
    }
    radm_pathtrace_options po;
    memset(&po, 0, sizeof po);
    po.width = (uint32_t)width;
    po.height = (uint32_t)height;
    po.camera = scene->camera_count ? (int32_t)camera : -1;
    po.spp = (uint32_t)spp;
    po.seed = (uint64_t)seed;
    po.threads = (uint32_t)threads;
    po.max_depth = (uint32_t)max_depth;
    radm_progress_mt pp;
    radm_progress_mt_begin(&pp, "pathtrace", (uint64_t)height, quiet);
    po.progress = radm_progress_mt_update;
    po.progress_user = &pp;
    radm_pathtrace_stats st;
    radm_result r = radm_pathtrace(scene, &po, rgb, &st, &err);
    radm_progress_mt_end(&pp);
    if (r == RADM_OK)
        r = radm_image_write(out, rgb, po.width, po.height, (float)exposure, &err);
    free(rgb);
    if (r != RADM_OK) {
        if (!err.file[0])
            snprintf(err.file, sizeof err.file, "%s", in);
        radm_scene_free(scene);
        return radm_cli_report(cmd, &err);
    }
    if (json) {
        radm_json j;
        radm_json_begin(&j, stdout);
        radm_json_kstring(&j, "scene", in);
        radm_json_kstring(&j, "output", out);
        radm_json_kuint(&j, "width", po.width);
        radm_json_kuint(&j, "height", po.height);
        radm_json_kuint(&j, "spp", po.spp);
        radm_json_kuint(&j, "seed", po.seed);
        radm_json_kuint(&j, "max_depth", po.max_depth);
        radm_json_kint(&j, "camera", po.camera);
        radm_json_kuint(&j, "triangles", scene->triangle_count);
        radm_json_kuint(&j, "rays", st.rays);
        radm_json_knumber(&j, "seconds", st.seconds);
        radm_json_key(&j, "noise");
        radm_json_object(&j);
        radm_json_kuint(&j, "spp_a", st.spp_a);
        radm_json_kuint(&j, "spp_b", st.spp_b);
        if (st.noise_rel >= 0.0) {
            radm_json_knumber(&j, "rel_rms", st.noise_rel);
            radm_json_knumber(&j, "half_rel_rms", st.noise_half_rel);
        } else {
            radm_json_key(&j, "surface_rel_rms");
            radm_json_null(&j);
            radm_json_key(&j, "rel_rms");
            radm_json_null(&j);
            radm_json_key(&j, "half_rel_rms");
            radm_json_null(&j);
        }
        if (st.noise_rel >= 0.0 && st.noise_surface_rel >= 0.0)
            radm_json_knumber(&j, "surface_rel_rms", st.noise_surface_rel);
        radm_json_kuint(&j, "emitter_pixels", st.emitter_pixels);
        radm_json_object_end(&j);
        float mean[3] = {(float)st.mean[0], (float)st.mean[1], (float)st.mean[2]};
        radm_json_kvec3(&j, "mean", mean);
        radm_json_end(&j);
    } else if (!quiet) {
        fprintf(stderr, "radm pathtrace: wrote %s (%ux%u, %u spp, %.2f s", out, po.width, po.height,
                po.spp, st.seconds);
        if (st.noise_rel >= 0.0)
            fprintf(stderr, ", noise %.3g%% relative RMS, %.3g%% on the surfaces", 100.0 * st.noise_rel,
                    100.0 * st.noise_surface_rel);
        fprintf(stderr, ")\n");
    }
    radm_scene_free(scene);
    return RADM_EXIT_OK;
}

const radm_command radm_cmd_pathtrace = {"pathtrace", "path-traced reference image of a glTF scene (Embree)", run};
