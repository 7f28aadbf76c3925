/* radm report SCENE -o DIR: the error-against-run-time report
 * (radm_report.h): every method and variant with bytes, bake seconds, ms per
 * frame and errors, as DIR/report.md, DIR/results.csv and PNG figures. */
#define _XOPEN_SOURCE 700 /* nftw */
#include <errno.h>
#include <ftw.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cli.h"
#include "cli_scene.h"
#include "json.h"
#include "radm_report.h"
#include "radm_gltf_import.h"

static const char usage[] =
    "radm report SCENE -o DIR|- [--patches N] [--spp N] [--width W] [--height H] [--frames K]\n"
    "                   [--classical-max K] [--threads N] [--quick] [--no-gl] [--json] [--quiet]";

static const char help[] =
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
    "  -o DIR            output folder (made if missing); -o -: report.md on stdout,\n"
    "                    the rest made in a temporary folder and removed\n"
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
    "3 resources\n";

typedef struct report_args {
    const char *in, *out;
    const char *shown; /* -o as given, for the report's command line */
    long patches, spp, width, height, frames, kmax, threads;
    int json, quiet, quick, no_gl;
} report_args;

/* RADM_EXIT_OK, RADM_CLI_HELP or a usage error's status; --quick's sizes
 * for what was not given. */
static int parse_args(int argc, char **argv, report_args *a)
{
    const char *cmd = "report";
    *a = (report_args){.patches = 1000, .spp = 2048, .width = 160, .height = 160, .frames = 9, .kmax = 3};
    int spp_given = 0, size_given = 0, patches_given = 0;
    const radm_cli_option options[] = {
        {"--json", .flag = &a->json},
        {"--quiet", .flag = &a->quiet},
        {"--quick", .flag = &a->quick},
        {"--no-gl", .flag = &a->no_gl},
        {"-o", .string = &a->out},
        {"--patches", .integer = &a->patches, .min = 1, .max = 1 << 20, .given = &patches_given},
        {"--spp", .integer = &a->spp, .min = 2, .max = 1 << 20, .given = &spp_given},
        {"--width", .integer = &a->width, .min = 8, .max = 4096, .given = &size_given},
        {"--height", .integer = &a->height, .min = 8, .max = 4096, .given = &size_given},
        {"--frames", .integer = &a->frames, .min = 1, .max = 1000},
        {"--classical-max", .integer = &a->kmax, .min = 1, .max = 64},
        {"--threads", .integer = &a->threads, .min = 0, .max = 64},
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
    if (!a->out) return radm_cli_usage(cmd, usage, "no output folder given (-o DIR)");
    if (!strcmp(a->out, "-") && a->json)
        return radm_cli_usage(cmd, usage, "-o - puts report.md on stdout, where --json would go too: one of them");
    if (a->quick) {
        if (!spp_given) a->spp = 64;
        if (!size_given) a->width = a->height = 64;
        if (!patches_given) a->patches = 300;
    }
    return RADM_EXIT_OK;
}

static void on_progress(void *user, const char *what)
{
    (void)user;
    fprintf(stderr, "radm report: %s\n", what);
}

static void print_json(const report_args *a, const radm_report *rep)
{
    radm_json j;
    radm_json_begin(&j, stdout);
    radm_json_kstring(&j, "scene", a->in);
    radm_json_kstring(&j, "output", a->out);
    radm_json_kuint(&j, "patches", rep->n);
    radm_json_kuint(&j, "matrix_patches", rep->m);
    radm_json_kuint(&j, "rows", rep->row_count);
    radm_json_kuint(&j, "spp", rep->spp);
    radm_json_knumber(&j, "reference_noise", rep->reference_noise);
    radm_json_knumber(&j, "image_floor", rep->image_floor);
    radm_json_kstring(&j, "gl", rep->gl_renderer);
    radm_json_knumber(&j, "seconds", rep->seconds);
    radm_json_key(&j, "results");
    radm_json_array(&j);
    for (uint32_t i = 0; i < rep->row_count; i++) {
        const radm_report_row *w = &rep->rows[i];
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
}

/* Loads the scene, makes the folder and runs the report into rep. */
static int make_report(const report_args *a, radm_report *rep)
{
    const char *cmd = "report";
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_scene *scene = NULL;
    radm_scene_load_options lo = {.quiet = a->quiet, .warning = radm_cli_warning};
    if (radm_scene_load(a->in, &lo, &scene, &err) != RADM_OK) return radm_cli_report(cmd, &err);
    /* The folder only once the scene loaded: a rejected scene leaves nothing behind. */
    if (radm_cli_make_dirs(a->out) != 0) {
        radm_cli_errorf(cmd, "%s: cannot create the output folder (%s)", a->out, strerror(errno));
        radm_scene_free(scene);
        return RADM_EXIT_REJECTED;
    }
    char command[1400];
    snprintf(command, sizeof command, "radm report %s -o %s --patches %ld --spp %ld --width %ld --height %ld%s%s",
             a->in, a->shown ? a->shown : a->out, a->patches, a->spp, a->width, a->height, a->quick ? " --quick" : "",
             a->no_gl ? " --no-gl" : "");
    radm_report_options o;
    memset(&o, 0, sizeof o);
    o.patches = (uint32_t)a->patches;
    o.spp = (uint32_t)a->spp;
    o.width = (uint32_t)a->width;
    o.height = (uint32_t)a->height;
    o.frames = (int)a->frames;
    o.classical_max = (int)a->kmax;
    o.quick = a->quick;
    o.no_gl = a->no_gl;
    o.threads = (uint32_t)a->threads;
    o.scene_path = a->in;
    o.command = command;
    if (!a->quiet && isatty(2)) o.progress = on_progress;
    radm_result r = radm_report_run(scene, &o, a->out, rep, &err);
    radm_scene_free(scene);
    if (r != RADM_OK) {
        radm_report_free(rep);
        return radm_cli_report(cmd, &err);
    }
    return RADM_EXIT_OK;
}

static int remove_entry(const char *path, const struct stat *st, int flag, struct FTW *ftw)
{
    (void)st;
    (void)flag;
    (void)ftw;
    return remove(path);
}

/* -o -: the report is made in a folder of its own under TMPDIR, report.md
 * goes to stdout and the folder is removed. */
static int report_to_stdout(report_args *a, radm_report *rep)
{
    const char *tmp = getenv("TMPDIR");
    char dir[1024];
    snprintf(dir, sizeof dir, "%s/radm-report-XXXXXX", tmp && *tmp ? tmp : "/tmp");
    if (!mkdtemp(dir)) {
        radm_cli_errorf("report", "%s: cannot make a temporary folder for -o - (%s)", dir, strerror(errno));
        return RADM_EXIT_REJECTED;
    }
    a->out = dir;
    a->shown = "-";
    int status = make_report(a, rep);
    const int made = status == RADM_EXIT_OK;
    char md[1100];
    snprintf(md, sizeof md, "%s/report.md", dir);
    FILE *f = status == RADM_EXIT_OK ? fopen(md, "rb") : NULL;
    if (status == RADM_EXIT_OK && !f) {
        radm_cli_errorf("report", "%s: cannot read it back (%s)", md, strerror(errno));
        status = RADM_EXIT_REJECTED;
    }
    if (f) {
        char buf[65536];
        size_t n;
        while ((n = fread(buf, 1, sizeof buf, f)) > 0) fwrite(buf, 1, n, stdout);
        fclose(f);
        if (fflush(stdout) != 0) {
            radm_cli_errorf("report", "stdout: write failed (%s)", strerror(errno));
            status = RADM_EXIT_REJECTED;
        }
    }
    nftw(dir, remove_entry, 16, FTW_DEPTH | FTW_PHYS);
    a->out = "-";
    if (made && status != RADM_EXIT_OK) radm_report_free(rep);
    return status;
}

static int run(int argc, char **argv)
{
    report_args a;
    int status = parse_args(argc, argv, &a);
    if (status != RADM_EXIT_OK) return status == RADM_CLI_HELP ? RADM_EXIT_OK : status;
    radm_report rep;
    const int to_stdout = !strcmp(a.out, "-");
    status = to_stdout ? report_to_stdout(&a, &rep) : make_report(&a, &rep);
    if (status != RADM_EXIT_OK) return status;
    if (to_stdout) {
        if (!a.quiet)
            fprintf(stderr, "radm report: %u rows in %.1f s: report.md on stdout\n", rep.row_count, rep.seconds);
        radm_report_free(&rep);
        return RADM_EXIT_OK;
    }
    if (a.json)
        print_json(&a, &rep);
    else if (!a.quiet)
        fprintf(stderr, "radm report: %u rows in %.1f s: %s/report.md, %s/results.csv, %s/*.png\n", rep.row_count,
                rep.seconds, a.out, a.out, a.out);
    radm_report_free(&rep);
    return RADM_EXIT_OK;
}

const radm_command radm_cmd_report = {"report", "error-against-run-time report: report.md, results.csv, PNG plots",
                                      run};
