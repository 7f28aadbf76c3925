/* radm report SCENE -o DIR: the error-against-run-time report
 * (radm/report.h): every method and variant with bytes, bake seconds, ms per
 * frame and errors, as DIR/report.md, DIR/results.csv and PNG figures. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cli.h"
#include "json.h"
#include "radm/report.h"
#include "radm/scene.h"

static const char usage[] =
    "radm report SCENE -o DIR [--patches N] [--spp N] [--width W] [--height H] [--frames K]\n"
    "                   [--classical-max K] [--threads N] [--quick] [--no-gl] [--json] [--quiet]";

static void on_progress(void *user, const char *what)
{
    (void)user;
    fprintf(stderr, "radm report: %s\n", what);
}

static int run(int argc, char **argv)
{
    const char *cmd = "report", *in = NULL, *out = NULL;
    long patches = 1000, spp = 2048, width = 160, height = 160, frames = 9, kmax = 3, threads = 0;
    int json = 0, quiet = 0, quick = 0, no_gl = 0;
    int spp_given = 0, size_given = 0, patches_given = 0;
    for (int i = 1; i < argc; i++) {
        int r;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            printf("usage: %s\n\n"
                   "Bakes SCENE once per variant through the same pipeline as `radm bake` and\n"
                   "measures, for each method and variant (classical Jacobi at 1..K bounces on\n"
                   "the CPU and on GL; the uncompressed float32 transfer; the 8-bit log code\n"
                   "without BC1; the BC1 .radm for each order, with and without the sparse part,\n"
                   "3 and infinite bounces, CPU and GL runtime): bytes, bake seconds, ms per\n"
                   "frame (median of K frames), the radiosity error against the exact float64\n"
                   "patch solution, and the image error against a path-traced reference.\n"
                   "Writes DIR/report.md, DIR/results.csv, DIR/error_vs_time.png,\n"
                   "DIR/error_vs_bytes.png, DIR/image_error_vs_time.png, DIR/images.png and\n"
                   "DIR/reference.exr. docs/REPORT.md explains how to read it.\n\n"
                   "  -o DIR            output folder (made if missing)\n"
                   "  --patches N       target patch count (default 1000)\n"
                   "  --spp N           reference samples per pixel (default 2048; --quick 64)\n"
                   "  --width W, --height H   image size (default 160 x 160; --quick 64 x 64)\n"
                   "  --frames K        timed frames per row, median (default 9)\n"
                   "  --classical-max K classical at 1..K bounces (default 3)\n"
                   "  --threads N       threads (default: all cores)\n"
                   "  --quick           spatial order only, small images, 300 patches unless given\n"
                   "  --no-gl           leave out the GL rows\n"
                   "  --json            one JSON object on stdout\n"
                   "  --quiet           no progress\n\n"
                   "exit status: 0 written, 1 scene rejected or a step failed, 2 usage error,\n"
                   "3 resources\n",
                   usage);
            return RADM_EXIT_OK;
        }
        if (radm_cli_flag(argv, &i, "--json")) { json = 1; continue; }
        if (radm_cli_flag(argv, &i, "--quiet")) { quiet = 1; continue; }
        if (radm_cli_flag(argv, &i, "--quick")) { quick = 1; continue; }
        if (radm_cli_flag(argv, &i, "--no-gl")) { no_gl = 1; continue; }
        if ((r = radm_cli_string(argc, argv, &i, "-o", &out)) != 0) { if (r < 0) return RADM_EXIT_USAGE; continue; }
        if ((r = radm_cli_int(argc, argv, &i, "--patches", 1, 1 << 20, &patches)) != 0) { if (r < 0) return RADM_EXIT_USAGE; patches_given = 1; continue; }
        if ((r = radm_cli_int(argc, argv, &i, "--spp", 2, 1 << 20, &spp)) != 0) { if (r < 0) return RADM_EXIT_USAGE; spp_given = 1; continue; }
        if ((r = radm_cli_int(argc, argv, &i, "--width", 8, 4096, &width)) != 0) { if (r < 0) return RADM_EXIT_USAGE; size_given = 1; continue; }
        if ((r = radm_cli_int(argc, argv, &i, "--height", 8, 4096, &height)) != 0) { if (r < 0) return RADM_EXIT_USAGE; size_given = 1; continue; }
        if ((r = radm_cli_int(argc, argv, &i, "--frames", 1, 1000, &frames)) != 0) { if (r < 0) return RADM_EXIT_USAGE; continue; }
        if ((r = radm_cli_int(argc, argv, &i, "--classical-max", 1, 64, &kmax)) != 0) { if (r < 0) return RADM_EXIT_USAGE; continue; }
        if ((r = radm_cli_int(argc, argv, &i, "--threads", 0, 64, &threads)) != 0) { if (r < 0) return RADM_EXIT_USAGE; continue; }
        if (argv[i][0] == '-' && argv[i][1] != '\0')
            return radm_cli_usage(cmd, usage, "unknown option '%s'", argv[i]);
        if (in)
            return radm_cli_usage(cmd, usage, "one SCENE only");
        in = argv[i];
    }
    if (!in)
        return radm_cli_usage(cmd, usage, "no SCENE given");
    if (!out)
        return radm_cli_usage(cmd, usage, "no output folder given (-o DIR)");
    if (quick) {
        if (!spp_given)
            spp = 64;
        if (!size_given)
            width = height = 64;
        if (!patches_given)
            patches = 300;
    }
#ifndef RADM_REPORT_HAVE_RUNNER
    (void)json;
    (void)quiet;
    (void)no_gl;
    radm_cli_errorf(cmd, "this build has no bake pipeline (tools/radm/pipeline.c): no report");
    return RADM_EXIT_REJECTED;
#else
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_scene *scene = NULL;
    radm_scene_load_options lo = {quiet, 0};
    if (radm_scene_load(in, &lo, &scene, &err) != RADM_OK)
        return radm_cli_report(cmd, &err);
    /* The folder only once the scene loaded: a rejected scene leaves nothing behind. */
    if (radm_cli_make_dirs(out) != 0) {
        radm_cli_errorf(cmd, "%s: cannot create the output folder (%s)", out, strerror(errno));
        radm_scene_free(scene);
        return RADM_EXIT_REJECTED;
    }
    char command[1400];
    snprintf(command, sizeof command, "radm report %s -o %s --patches %ld --spp %ld --width %ld --height %ld%s%s",
             in, out, patches, spp, width, height, quick ? " --quick" : "", no_gl ? " --no-gl" : "");
    radm_report_options o;
    memset(&o, 0, sizeof o);
    o.patches = (uint32_t)patches;
    o.spp = (uint32_t)spp;
    o.width = (uint32_t)width;
    o.height = (uint32_t)height;
    o.frames = (int)frames;
    o.classical_max = (int)kmax;
    o.quick = quick;
    o.no_gl = no_gl;
    o.threads = (int)threads;
    o.scene_path = in;
    o.command = command;
    if (!quiet && isatty(2))
        o.progress = on_progress;
    radm_report rep;
    radm_result r = radm_report_run(scene, &o, out, &rep, &err);
    radm_scene_free(scene);
    if (r != RADM_OK) {
        radm_report_free(&rep);
        return radm_cli_report(cmd, &err);
    }
    if (json) {
        radm_json j;
        radm_json_begin(&j, stdout);
        radm_json_kstring(&j, "scene", in);
        radm_json_kstring(&j, "output", out);
        radm_json_kuint(&j, "patches", rep.n);
        radm_json_kuint(&j, "matrix_patches", rep.m);
        radm_json_kuint(&j, "rows", rep.row_count);
        radm_json_kuint(&j, "spp", rep.spp);
        radm_json_knumber(&j, "reference_noise", rep.reference_noise);
        radm_json_knumber(&j, "image_floor", rep.image_floor);
        radm_json_kstring(&j, "gl", rep.gl_renderer);
        radm_json_knumber(&j, "seconds", rep.seconds);
        radm_json_key(&j, "results");
        radm_json_array(&j);
        for (uint32_t i = 0; i < rep.row_count; i++) {
            const radm_report_row *w = &rep.rows[i];
            radm_json_object(&j);
            radm_json_kstring(&j, "method", w->method);
            radm_json_kstring(&j, "backend", w->backend);
            radm_json_kint(&j, "bounces", w->bounces);
            radm_json_kstring(&j, "order", w->order);
            radm_json_kstring(&j, "sparse", w->sparse);
            radm_json_kuint(&j, "bytes", w->bytes);
            radm_json_knumber(&j, "bake_seconds", w->bake_seconds);
            radm_json_knumber(&j, "ms_per_frame", w->ms_per_frame);
            radm_json_knumber(&j, "rel_rms_vs_exact", w->rel_rms_vs_exact);
            radm_json_knumber(&j, "rel_rms_vs_reference", w->rel_rms_vs_reference);
            radm_json_object_end(&j);
        }
        radm_json_array_end(&j);
        radm_json_end(&j);
    } else if (!quiet) {
        fprintf(stderr, "radm report: %u rows in %.1f s: %s/report.md, %s/results.csv, %s/*.png\n",
                rep.row_count, rep.seconds, out, out, out);
    }
    radm_report_free(&rep);
    return RADM_EXIT_OK;
#endif
}

const radm_command radm_cmd_report = {"report", "error-against-run-time report: report.md, results.csv, PNG plots", run};
