/* radm demo [-o DIR]: the main job on the built-in Cornell box, as a user
 * runs it: `radm bake`, `radm render` and `radm report` (the same command
 * functions, in this process), then where the outputs are.
 *
 * The scene: $RADM_DEMO_SCENE when set; else the installed copy,
 * share/radm/examples/cornell/cornell.gltf of the prefix this executable
 * lies in (bin/ or libexec/radm/: found from the executable's own path, so
 * an installed tree can move); else the source tree's
 * examples/cornell/cornell.gltf (RADM_SOURCE_DIR, compiled in by
 * tools/radm/CMakeLists.txt: the build tree). `radm demo --help` prints the
 * one it would take. */
#define _XOPEN_SOURCE 700 /* realpath */
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cli.h"
#include "json.h"

static const char usage[] = "radm demo [-o DIR] [--patches N] [--spp N] [--quick] [--json] [--quiet]";

extern const radm_command radm_cmd_bake;
extern const radm_command radm_cmd_render;
extern const radm_command radm_cmd_report;

static int exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

/* The built-in scene (see the file comment), or NULL. */
static const char *find_scene(char *buf, size_t size)
{
    const char *env = getenv("RADM_DEMO_SCENE");
    if (env && env[0]) return env;
    char self[4096];
    if (radm_cli_self_dir(self, sizeof self)) {
        /* bin/radm-full or libexec/radm/radm-full of a prefix */
        static const char *const up[] = {"../", "../../"};
        for (int k = 0; k < 2; k++) {
            char at[4200], real[PATH_MAX];
            snprintf(at, sizeof at, "%s%sshare/radm/examples/cornell/cornell.gltf", self, up[k]);
            if (!exists(at)) continue;
            snprintf(buf, size, "%s", realpath(at, real) ? real : at);
            return buf;
        }
    }
#ifdef RADM_SOURCE_DIR
    snprintf(buf, size, "%s/examples/cornell/cornell.gltf", RADM_SOURCE_DIR);
    if (exists(buf)) return buf;
#endif
    return NULL;
}

static int step(const radm_command *c, int argc, char **argv, int quiet)
{
    if (!quiet) fprintf(stderr, "radm demo: radm");
    for (int i = 0; i < argc && !quiet; i++) fprintf(stderr, " %s", argv[i]);
    if (!quiet) fprintf(stderr, "\n");
    return c->run(argc, argv);
}

static const char help[] =
    "The main job on the built-in Cornell box (examples/cornell/cornell.gltf):\n"
    "  1. radm bake --bounces inf -> DIR/cornell-baked.gltf + DIR/cornell-baked.radm\n"
    "  2. radm render  -> DIR/render.png (direct light + the .radm's indirect light)\n"
    "  3. radm report  -> DIR/report/report.md, results.csv, PNG plots and images\n"
    "then prints where the outputs are. About a minute on 2 cores.\n"
    "The scene is $RADM_DEMO_SCENE when set, else the installed\n"
    "share/radm/examples/cornell/cornell.gltf of this executable's prefix, else\n"
    "the source tree's examples/cornell/cornell.gltf.\n\n"
    "  -o DIR         output folder (default demo-out)\n"
    "  --patches N    target patch count (default 1000)\n"
    "  --spp N        path-traced reference samples per pixel (default 2048)\n"
    "  --quick        a small, fast run: small images, 300 patches and 64 spp\n"
    "                 unless --patches or --spp is given\n"
    "  --json         one JSON object on stdout (the output paths)\n"
    "  --quiet        no progress\n\n"
    "exit status: 0 done, 1 a step failed, 2 usage error, 3 resources\n";

typedef struct demo_args {
    const char *out;
    long patches, spp; /* 0 until given: the defaults depend on --quick */
    int json, quiet, quick;
} demo_args;

/* RADM_EXIT_OK, RADM_CLI_HELP or a usage error's status. */
static int parse_args(int argc, char **argv, demo_args *a)
{
    *a = (demo_args){.out = "demo-out"};
    const radm_cli_option options[] = {
        {"--json", .flag = &a->json},
        {"--quiet", .flag = &a->quiet},
        {"--quick", .flag = &a->quick},
        {"-o", .string = &a->out},
        {"--patches", .integer = &a->patches, .min = 1, .max = 1 << 20},
        {"--spp", .integer = &a->spp, .min = 2, .max = 1 << 20},
    };
    const radm_cli_spec spec = {
        .cmd = "demo", .usage = usage, .help = help, .options = options, .option_count = RADM_CLI_COUNT(options)};
    const int status = radm_cli_parse(&spec, argc, argv);
    /* --quick changes the defaults only: a count given is kept, whatever its value */
    if (a->patches == 0) a->patches = a->quick ? 300 : 1000;
    if (a->spp == 0) a->spp = a->quick ? 64 : 2048;
    return status;
}

/* bake, render and report into DIR, each as a user types it. */
static int demo_steps(const demo_args *a, const char *scene, char *baked, char *image, char *report_dir)
{
    char pbuf[32], sbuf[32];
    snprintf(pbuf, sizeof pbuf, "%ld", a->patches);
    snprintf(sbuf, sizeof sbuf, "%ld", a->spp);
    /* Infinite bounces: the same bytes and frame time as 3, none of the light left out. */
    char *bake_argv[] = {"bake", (char *)scene, "-o", baked, "--patches", pbuf, "--bounces", "inf", "--quiet"};
    int rc = step(&radm_cmd_bake, 9, bake_argv, a->quiet);
    if (rc != 0) return rc;
    char *render_argv[] = {"render", baked, "-o", image, "--width", "320", "--height", "320", "--quiet"};
    rc = step(&radm_cmd_render, 9, render_argv, a->quiet);
    if (rc != 0) return rc;
    char *report_argv[12] = {"report", (char *)scene, "-o", report_dir, "--patches", pbuf, "--spp", sbuf};
    int report_argc = 8;
    if (a->quick) report_argv[report_argc++] = "--quick";
    if (a->quiet) report_argv[report_argc++] = "--quiet";
    return step(&radm_cmd_report, report_argc, report_argv, a->quiet);
}

static int run(int argc, char **argv)
{
    const char *cmd = "demo";
    demo_args a;
    int status = parse_args(argc, argv, &a);
    char scene_buf[4200];
    const char *scene = find_scene(scene_buf, sizeof scene_buf);
    if (status == RADM_CLI_HELP) printf("\nthe built-in scene here: %s\n", scene ? scene : "not found");
    if (status != RADM_EXIT_OK) return status == RADM_CLI_HELP ? RADM_EXIT_OK : status;
    if (!scene) {
        radm_cli_errorf(cmd,
                        "the built-in scene examples/cornell/cornell.gltf was not found "
                        "(set RADM_DEMO_SCENE to a glTF file)");
        return RADM_EXIT_REJECTED;
    }
    if (mkdir(a.out, 0777) != 0 && errno != EEXIST) {
        radm_cli_errorf(cmd, "%s: cannot create the output folder (%s)", a.out, strerror(errno));
        return RADM_EXIT_REJECTED;
    }
    const double t0 = radm_monotonic_seconds();
    char baked[1200], image[1200], report_dir[1200];
    snprintf(baked, sizeof baked, "%s/cornell-baked.gltf", a.out);
    snprintf(image, sizeof image, "%s/render.png", a.out);
    snprintf(report_dir, sizeof report_dir, "%s/report", a.out);
    int rc = demo_steps(&a, scene, baked, image, report_dir);
    if (rc != 0) return rc;
    const double secs = radm_monotonic_seconds() - t0;
    if (a.json) {
        radm_json j;
        radm_json_begin(&j, stdout);
        radm_json_kstring(&j, "scene", scene);
        radm_json_kstring(&j, "baked", baked);
        radm_json_kstring(&j, "render", image);
        radm_json_kstring(&j, "report", report_dir);
        radm_json_knumber(&j, "seconds", secs);
        radm_json_end(&j);
    } else {
        printf(
            "radm demo: done in %.0f s. Outputs:\n"
            "  baked scene   %s (+ its .radm beside it)\n"
            "  render        %s\n"
            "  report        %s/report.md (table and conclusions), %s/results.csv\n"
            "  figures       %s/error_vs_time.png, error_vs_bytes.png, image_error_vs_time.png, images.png\n",
            secs, baked, image, report_dir, report_dir, report_dir);
    }
    return RADM_EXIT_OK;
}

const radm_command radm_cmd_demo = {"demo", "the main job on the built-in Cornell box: bake, render, report", run};
