/* radm render SCENE -o IMAGE: an image of a baked scene, direct light per
 * pixel plus the indirect light the .radm's transfer gives on the CPU or GL
 * runtime (radm/render.h radm_render_baked). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "cli_scene.h"
#include "json.h"
#include "radm/bc1.h"
#include "radm/image.h"
#include "radm/render.h"
#include "radm/scene.h"

static const char usage[] =
    "radm render SCENE -o IMAGE [--backend cpu|gl] [--width W] [--height H] [--camera N]\n"
    "                   [--area-samples K] [--direct-only] [--nearest-patch] [--indirect volume|patches]\n"
    "                   [--exposure X]\n"
    "                   [--threads N] [--json] [--quiet]";

static int run(int argc, char **argv)
{
    const char *cmd = "render", *in = NULL, *out = NULL, *backend = "cpu", *indirect = NULL;
    long width = 256, height = 256, camera = 0, threads = 0, area = 8;
    double exposure = 1.0;
    int json = 0, quiet = 0, camera_given = 0, direct_only = 0, nearest = 0;
    for (int i = 1; i < argc; i++) {
        int r;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            printf("usage: %s\n\n"
                   "Draws a baked scene (a glTF with the RADM_radiosity_transfer extension, as\n"
                   "`radm bake` writes it) from its camera: per pixel, direct light with shadows\n"
                   "(punctual lights by shadow rays, emissive surfaces by a fixed stratified\n"
                   "pattern), plus the indirect light of the .radm, times the surface albedo,\n"
                   "plus emission. The transfer is fed each patch's direct light measured on the\n"
                   "scene's triangles. The indirect light per point comes either from the\n"
                   "irradiance volume, exactly as an engine's shader samples it with\n"
                   "radm_indirect() (on the GPU with --backend gl, by radm_volume_sample on the\n"
                   "CPU), or from the patches, interpolated between neighbouring patches the\n"
                   "point sees and gathered over 32 fixed rays so that what is finer than a\n"
                   "voxel shades itself (offline quality, CPU shading). Values are in the\n"
                   "pipeline's unit (pi x radiance), as `radm pathtrace` writes them. IMAGE:\n"
                   ".exr (linear) or .png (sRGB, times --exposure, clamped).\n\n"
                   "  -o IMAGE          output image (.exr or .png)\n"
                   "  --backend cpu|gl  which runtime evaluates the transfer (default cpu); gl\n"
                   "                    uses a headless EGL context\n"
                   "  --indirect volume|patches  the indirect light per point (default: volume\n"
                   "                    with --backend gl, patches with cpu)\n"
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
                   "2 usage error, 3 resources\n",
                   usage);
            return RADM_EXIT_OK;
        }
        if (radm_cli_flag(argv, &i, "--json")) { json = 1; continue; }
        if (radm_cli_flag(argv, &i, "--quiet")) { quiet = 1; continue; }
        if (radm_cli_flag(argv, &i, "--direct-only")) { direct_only = 1; continue; }
        if (radm_cli_flag(argv, &i, "--nearest-patch")) { nearest = 1; continue; }
        if ((r = radm_cli_string(argc, argv, &i, "--indirect", &indirect)) != 0) { if (r < 0) return RADM_EXIT_USAGE; continue; }
        if ((r = radm_cli_string(argc, argv, &i, "-o", &out)) != 0) { if (r < 0) return RADM_EXIT_USAGE; continue; }
        if ((r = radm_cli_string(argc, argv, &i, "--backend", &backend)) != 0) { if (r < 0) return RADM_EXIT_USAGE; continue; }
        if ((r = radm_cli_int(argc, argv, &i, "--width", 1, 16384, &width)) != 0) { if (r < 0) return RADM_EXIT_USAGE; continue; }
        if ((r = radm_cli_int(argc, argv, &i, "--height", 1, 16384, &height)) != 0) { if (r < 0) return RADM_EXIT_USAGE; continue; }
        if ((r = radm_cli_int(argc, argv, &i, "--camera", 0, 1 << 20, &camera)) != 0) { if (r < 0) return RADM_EXIT_USAGE; camera_given = 1; continue; }
        if ((r = radm_cli_int(argc, argv, &i, "--area-samples", 1, 64, &area)) != 0) { if (r < 0) return RADM_EXIT_USAGE; continue; }
        if ((r = radm_cli_int(argc, argv, &i, "--threads", 0, 64, &threads)) != 0) { if (r < 0) return RADM_EXIT_USAGE; continue; }
        if ((r = radm_cli_double(argc, argv, &i, "--exposure", 0.0, 1e30, &exposure)) != 0) { if (r < 0) return RADM_EXIT_USAGE; continue; }
        if (argv[i][0] == '-' && argv[i][1] != '\0')
            return radm_cli_usage(cmd, usage, "unknown option '%s'", argv[i]);
        if (in)
            return radm_cli_usage(cmd, usage, "one SCENE only");
        in = argv[i];
    }
    if (!in)
        return radm_cli_usage(cmd, usage, "no SCENE given");
    if (!indirect)
        indirect = strcmp(backend, "gl") == 0 ? "volume" : "patches";
    if (strcmp(indirect, "volume") != 0 && strcmp(indirect, "patches") != 0)
        return radm_cli_usage(cmd, usage, "--indirect is 'patches' or 'volume', not '%s'", indirect);
    if (nearest && strcmp(indirect, "volume") == 0)
        return radm_cli_usage(cmd, usage, "--nearest-patch needs --indirect patches");
    if (!out)
        return radm_cli_usage(cmd, usage, "no output image given (-o IMAGE)");
    if (radm_image_format_of(out) == RADM_IMAGE_UNKNOWN)
        return radm_cli_usage(cmd, usage, "%s: the output must end in .exr or .png", out);
    radm_render_backend be;
    if (strcmp(backend, "cpu") == 0)
        be = RADM_RENDER_CPU;
    else if (strcmp(backend, "gl") == 0)
        be = RADM_RENDER_GL;
    else
        return radm_cli_usage(cmd, usage, "--backend must be cpu or gl, not '%s'", backend);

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
    radm_render_options ro;
    memset(&ro, 0, sizeof ro);
    ro.width = (uint32_t)width;
    ro.height = (uint32_t)height;
    ro.camera = scene->camera_count ? (int32_t)camera : -1;
    ro.backend = be;
    ro.threads = (uint32_t)threads;
    ro.area_samples = (uint32_t)area;
    ro.direct_only = direct_only;
    ro.nearest_patch = nearest;
    ro.indirect_volume = strcmp(indirect, "volume") == 0;
    radm_result r = RADM_OK;
    const char *gl_platform = NULL;
    void *ctx = NULL;
    if (be == RADM_RENDER_GL && !(ctx = radm_cli_gl_begin(&ro, &gl_platform, &err)))
        r = err.code;
    radm_render_stats st;
    memset(&st, 0, sizeof st);
    if (r == RADM_OK)
        r = radm_render_baked(in, scene, &ro, rgb, &st, &err);
    radm_cli_gl_end(ctx);
    if (r == RADM_OK)
        r = radm_image_write(out, rgb, ro.width, ro.height, (float)exposure, &err);
    free(rgb);
    if (r != RADM_OK) {
        radm_scene_free(scene);
        return radm_cli_report(cmd, &err);
    }
    if (json) {
        radm_json j;
        radm_json_begin(&j, stdout);
        radm_json_kstring(&j, "scene", in);
        radm_json_kstring(&j, "radm", st.radm_path);
        radm_json_kstring(&j, "output", out);
        radm_json_kstring(&j, "backend", be == RADM_RENDER_GL ? "gl" : "cpu");
        radm_json_kstring(&j, "indirect", indirect);
        if (gl_platform)
            radm_json_kstring(&j, "gl_platform", gl_platform);
        radm_json_kuint(&j, "width", ro.width);
        radm_json_kuint(&j, "height", ro.height);
        radm_json_kint(&j, "camera", ro.camera);
        radm_json_kuint(&j, "patches", st.patches);
        radm_json_kstring(&j, "feed", st.feed == 2 ? "direct" : "emission");
        radm_json_knumber(&j, "solve_ms", st.solve_ms);
        radm_json_kstring(&j, "decoder", radm_bc1_decoder_name((int)st.file_rule));
        if (be == RADM_RENDER_GL)
            radm_json_kstring(&j, "gl_decoder", st.driver_rule ? radm_bc1_decoder_name((int)st.driver_rule) : "unknown");
        radm_json_knumber(&j, "seconds", st.seconds);
        float mean[3] = {(float)st.mean[0], (float)st.mean[1], (float)st.mean[2]};
        radm_json_kvec3(&j, "mean", mean);
        radm_json_end(&j);
    }
    if (!quiet && be == RADM_RENDER_GL && st.driver_rule != st.file_rule)
        fprintf(stderr,
                "radm render: note: this GL driver decodes BC1 by the %s rule, the file was encoded for %s: the GL "
                "frame differs from the CPU one by that (docs/BENCHMARKS.md); rebake with --decoder %s to match\n",
                st.driver_rule ? radm_bc1_decoder_name((int)st.driver_rule) : "an unknown",
                radm_bc1_decoder_name((int)st.file_rule), st.driver_rule ? radm_bc1_decoder_name((int)st.driver_rule) : "RULE");
    if (json) {
    } else if (!quiet) {
        fprintf(stderr, "radm render: wrote %s (%ux%u, %s backend, indirect by the %s, %u patches, %.2f s)\n", out,
                ro.width, ro.height, be == RADM_RENDER_GL ? "gl" : "cpu",
                ro.indirect_volume ? "irradiance volume" : "patches", st.patches, st.seconds);
    }
    radm_scene_free(scene);
    return RADM_EXIT_OK;
}

const radm_command radm_cmd_render = {"render", "image of a baked scene: direct light plus the .radm's indirect light", run};
