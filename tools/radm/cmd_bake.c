/* radm bake: IN.gltf|glb -> OUT.gltf|glb + OUT-stem.radm beside it, through
 * the bake library (radm_pipeline.h). Here: the options, the plan printed
 * before any work, the files, the warnings and the --json object. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cli.h"
#include "cli_scene.h"
#include "json.h"
#include "progress.h"
#include "radm_gltf_import.h"
#include "radm_gltf_write.h"
#include "radm_pipeline.h"
#include "radm_sha256.h"
#include "radm/version.h"
#ifdef RADM_WITH_MPI
#include "radm_distributed.h"
#endif

#define USAGE "radm bake IN.(gltf|glb) -o OUT.(gltf|glb) [options]"

static void print_help(void)
{
    printf("usage: " USAGE
           "\n"
           "\n"
           "Bakes the scene's precomputed radiosity transfer: writes OUT (the scene as it\n"
           "was, plus the RADM_radiosity_transfer extension) and OUT-stem.radm beside it\n"
           "(OUT's folder is created). Same input and options give the same bytes,\n"
           "whatever --threads. Before any work it prints the plan: voxel size, patches,\n"
           "peak memory and the estimated seconds of each stage.\n"
           "\n"
           "patches (the exposed faces of the voxels the surface passes through):\n"
           "  --voxel SIZE        voxel edge in metres\n"
           "  --patches N         about N patches (ignored with --voxel). Default: about\n"
           "                      %u, fewer when the memory available or a %.0f s\n"
           "                      estimated bake do not allow that many\n"
           "  --plan              print the plan and stop (with --json: as JSON)\n"
           "transfer:\n"
           "  --bounces N|inf     bounces folded into the matrix (default inf: all of them,\n"
           "                      at the same run-time cost and bytes; 3 is the paper's)\n"
           "  --feed direct|emission  what the runtime feeds the matrix (default direct:\n"
           "                      the direct light of every light incl. emissive surfaces,\n"
           "                      exactly, outside the matrix; emission: the paper's)\n"
           "compression:\n"
           "  --threshold auto|none|VALUE  entries above go to the sparse part (default auto:\n"
           "                      chosen by measured error per byte)\n"
           "  --split zero|clamp  dense part zeroed above the threshold (the paper) or\n"
           "                      keeps min(T, threshold) (default: the library's measured best)\n"
           "  --order none|spatial|similarity  row/column order before BC1 (default spatial)\n"
           "  --log-range fit|paper  log range fitted to the data (default) or the paper's 25\n"
           "  --encoder radm|stb|squish  BC1 encoder (default radm: matrix-aware)\n"
           "  --decoder d3d10|nvidia|amd|mesa  the GPU BC1 decoding rule to encode for\n"
           "                      (default d3d10; mesa for Mesa llvmpipe)\n"
           "  --tile N            tile edge in texels (multiple of 4, <= 16384)\n"
           "resources and output:\n"
           "  --threads N         worker threads (default: all cores)\n"
           "  --max-memory SIZE   refuse (exit 3) above SIZE bytes (K, M, G suffixes)\n"
           "  --max-bytes SIZE    the .radm at most SIZE bytes: fewer patches and a smaller\n"
           "                      sparse part as needed; refuse (exit 3) when it cannot fit\n"
           "  --no-exact          skip the float64 exact solution used for the error figures\n"
           "  --json              one JSON object on stdout (docs/CLI.md lists its keys)\n"
           "  --distributed       under mpirun: the bake across the job's ranks on MPI +\n"
           "                      ScaLAPACK (runs radm-mpi; docs/DISTRIBUTED.md)\n"
           "  --quiet             no plan, progress or warnings on stderr\n"
           "glTF input (docs/CLI.md, \"Limits on glTF input\"):\n"
           "%s"
           "\n"
           "exit status: 0 baked, 1 input rejected, 2 usage error, 3 refused for resources\n",
           RADM_BAKE_DEFAULT_PATCHES, RADM_BAKE_TIME_BUDGET, radm_cli_input_help);
}

/* ---- options ------------------------------------------------------------------ */

typedef struct bake_args {
    const char *in, *out;
    int json, quiet, plan_only, distributed;
    radm_pipeline_options po;
    radm_cli_input input;
    char options_text[1024];
} bake_args;

/* Which rank this process is; the identity outside the distributed bake. */
typedef struct bake_ranks {
    int on, rank, ranks;
} bake_ranks;

static void json_ranks(radm_json *j, const bake_ranks *rk, const radm_bake_plan *pl, const radm_bake_options *o,
                       const void *info);

typedef struct enum_opt {
    const char *flag;
    const char *names[5];
    int values[5];
} enum_opt;

/* The options whose value is one of a few names; each sets one int field. */
static const enum_opt ENUMS[] = {
    {"--order", {"none", "spatial", "similarity"}, {RADM_ORDER_NONE, RADM_ORDER_SPATIAL, RADM_ORDER_SIMILARITY}},
    {"--split", {"zero", "clamp"}, {RADM_SPLIT_ZERO, RADM_SPLIT_CLAMP}},
    {"--log-range", {"fit", "paper"}, {RADM_LOG_RANGE_FITTED, RADM_LOG_RANGE_PAPER}},
    {"--encoder", {"radm", "stb", "squish"}, {RADM_BC1_ENCODER_RADM, RADM_BC1_ENCODER_STB, RADM_BC1_ENCODER_SQUISH}},
    {"--decoder",
     {"d3d10", "nvidia", "amd", "mesa"},
     {RADM_BC1_DECODER_D3D10, RADM_BC1_DECODER_NVIDIA, RADM_BC1_DECODER_AMD, RADM_BC1_DECODER_MESA}},
    {"--feed", {"direct", "emission"}, {RADM_FEED_DIRECT, RADM_FEED_EMISSION}},
};

static void set_enum(bake_args *a, int which, int value)
{
    radm_pipeline_options *po = &a->po;
    switch (which) {
    case 0: po->order = (radm_order)value; break;
    case 1: po->compress.split = (radm_split)value; break;
    case 2: po->compress.log_range = value; break;
    case 3: po->compress.encoder = value; break;
    case 4: po->compress.decoder = value; break;
    default: po->feed = (radm_feed)value; break;
    }
}

static int parse_size(const char *v, uint64_t *out)
{
    char *end = NULL;
    double x = strtod(v, &end);
    if (end == v || !isfinite(x) || x <= 0) return 0;
    double mul = 1;
    if (*end == 'K' || *end == 'k')
        mul = 1024.0, end++;
    else if (*end == 'M' || *end == 'm')
        mul = 1024.0 * 1024.0, end++;
    else if (*end == 'G' || *end == 'g')
        mul = 1024.0 * 1024.0 * 1024.0, end++;
    if (*end == 'B' || *end == 'b') end++;
    if (*end) return 0;
    *out = (uint64_t)(x * mul);
    return 1;
}

/* The options that shape the output go into PROV; --threads, --json,
 * --quiet and --plan do not (the bytes must not depend on them). */
static void record_option(bake_args *a, int argc, char **argv, int i)
{
    const char *o = argv[i];
    if (o[0] != '-' || o[1] != '-' || !strcmp(o, "--json") || !strcmp(o, "--quiet") || !strcmp(o, "--plan") ||
        !strncmp(o, "--threads", 9))
        return;
    size_t used = strlen(a->options_text);
    snprintf(a->options_text + used, sizeof a->options_text - used, "%s%s", used ? " " : "", o);
    if (!strchr(o, '=') && i + 1 < argc && strcmp(o, "--no-exact") && strcmp(o, "--distributed")) {
        used = strlen(a->options_text);
        snprintf(a->options_text + used, sizeof a->options_text - used, " %s", argv[i + 1]);
    }
}

/* The options with a value of their own syntax. 1 taken, 0 not this one,
 * -1 usage error (printed). */
static int parse_special(bake_args *a, int argc, char **argv, int *i)
{
    const char *v = NULL;
    int r;
    radm_pipeline_options *po = &a->po;
    if ((r = radm_cli_string(argc, argv, i, "--bounces", &v)) != 0) {
        if (r < 0) return radm_cli_usage("bake", USAGE, "--bounces needs a value"), -1;
        if (!strcmp(v, "inf") || !strcmp(v, "infinite")) {
            po->bake.bounces = RADM_BOUNCES_INFINITE;
            return 1;
        }
        char *end = NULL;
        long b = strtol(v, &end, 10);
        if (end == v || *end || b < 1 || b > 255)
            return radm_cli_usage("bake", USAGE, "--bounces wants 1..255 or inf, got '%s'", v), -1;
        po->bake.bounces = (int)b;
        return 1;
    }
    if ((r = radm_cli_string(argc, argv, i, "--threshold", &v)) != 0) {
        if (r < 0) return radm_cli_usage("bake", USAGE, "--threshold needs a value"), -1;
        if (!strcmp(v, "auto"))
            po->compress.threshold = 0;
        else if (!strcmp(v, "none"))
            po->compress.threshold = INFINITY;
        else {
            char *end = NULL;
            double t = strtod(v, &end);
            if (end == v || *end || !isfinite(t) || t <= 0)
                return radm_cli_usage("bake", USAGE, "--threshold wants auto, none or a positive number, got '%s'", v),
                       -1;
            po->compress.threshold = t;
        }
        return 1;
    }
    if ((r = radm_cli_string(argc, argv, i, "--max-memory", &v)) != 0) {
        if (r < 0 || !parse_size(v, &po->bake.max_memory))
            return radm_cli_usage("bake", USAGE, "--max-memory wants a size such as 2G"), -1;
        return 1;
    }
    if ((r = radm_cli_string(argc, argv, i, "--max-bytes", &v)) != 0) {
        if (r < 0 || !parse_size(v, &po->bake.max_bytes) || po->bake.max_bytes < 65536)
            return radm_cli_usage("bake", USAGE, "--max-bytes wants a size of 64K or more, such as 16M"), -1;
        return 1;
    }
    for (size_t k = 0; k < sizeof ENUMS / sizeof ENUMS[0]; k++) {
        if ((r = radm_cli_string(argc, argv, i, ENUMS[k].flag, &v)) == 0) continue;
        if (r < 0) return radm_cli_usage("bake", USAGE, "%s needs a value", ENUMS[k].flag), -1;
        char list[96] = "";
        for (int n = 0; n < 5 && ENUMS[k].names[n]; n++) {
            if (!strcmp(v, ENUMS[k].names[n])) {
                set_enum(a, (int)k, ENUMS[k].values[n]);
                return 1;
            }
            snprintf(list + strlen(list), sizeof list - strlen(list), "%s%s", n ? ", " : "", ENUMS[k].names[n]);
        }
        return radm_cli_usage("bake", USAGE, "%s wants one of %s, got '%s'", ENUMS[k].flag, list, v), -1;
    }
    return 0;
}

/* 0 parsed, 1 --help printed, or the exit status of a usage error (2). */
static int parse_args(int argc, char **argv, bake_args *a)
{
    memset(a, 0, sizeof *a);
    static const char tile_bad[] = "--tile wants a multiple of 4 in 4..16384";
    long patches = 0, threads = 0, tile = 0, receivers = 0, receiver_rays = 0;
    /* bake's own usage error follows the value's message (bad) */
    const radm_cli_option options[] = {
        {"--json", .flag = &a->json},
        {"--quiet", .flag = &a->quiet},
        {"--plan", .flag = &a->plan_only},
        {"--no-exact", .flag = &a->po.skip_exact},
        {"--distributed", .flag = &a->distributed},
        {"-o", .string = &a->out, .bad = "-o needs a file"},
        {"--voxel", .number = &a->po.bake.voxel_size, .min = 1e-12, .max = 1e12},
        {"--patches", .integer = &patches, .min = 1, .max = 1L << 22},
        {"--threads", .integer = &threads, .min = 1, .max = 1024},
        {"--tile", .integer = &tile, .min = 4, .max = 16384, .bad = tile_bad},
        {"--receivers", .integer = &receivers, .min = 2, .max = 8},
        {"--receiver-rays", .integer = &receiver_rays, .min = 1, .max = 65536},
    };
    const radm_cli_spec spec = {
        .cmd = "bake", .usage = USAGE, .options = options, .option_count = RADM_CLI_COUNT(options), .input = &a->input};
    for (int i = 1; i < argc; i++) {
        const char *o = argv[i];
        if (!strcmp(o, "--help") || !strcmp(o, "-h")) {
            print_help();
            return 1;
        }
        record_option(a, argc, argv, i);
        int r = radm_cli_parse_option(&spec, argc, argv, &i);
        if (r == 0) r = parse_special(a, argc, argv, &i);
        if (r < 0) return RADM_EXIT_USAGE;
        /* only --tile changes tile: one that is no multiple of 4 is refused
         * where it is read, so the first bad argument is the one reported */
        if (r > 0 && tile % 4) return radm_cli_usage("bake", USAGE, "%s", tile_bad);
        if (r > 0) continue;
        if (o[0] == '-' && o[1] != '\0') return radm_cli_usage("bake", USAGE, "unknown option '%s'", o);
        if (a->in) return radm_cli_usage("bake", USAGE, "one input scene only ('%s' and '%s')", a->in, o);
        a->in = o;
    }
    a->po.bake.target_patches = (uint32_t)patches;
    a->po.bake.receivers = (uint32_t)receivers;
    a->po.bake.receiver_rays = (uint32_t)receiver_rays;
    if (receivers && a->distributed)
        return radm_cli_usage("bake", USAGE,
                              "--receivers is not in the distributed bake yet: bake without --distributed");
    if (receiver_rays && !receivers) return radm_cli_usage("bake", USAGE, "--receiver-rays needs --receivers N");
    a->po.bake.threads = (uint32_t)threads;
    a->po.compress.tile_size = (uint32_t)tile;
    if (!a->in) return radm_cli_usage("bake", USAGE, "no input scene");
    if (!radm_cli_has_ext(a->in, ".gltf") && !radm_cli_has_ext(a->in, ".glb"))
        return radm_cli_usage("bake", USAGE, "the input must be .gltf or .glb: '%s'", a->in);
    if (a->plan_only) return 0;
    if (!a->out) return radm_cli_usage("bake", USAGE, "no output (-o OUT.gltf or OUT.glb)");
    if (!radm_cli_has_ext(a->out, ".gltf") && !radm_cli_has_ext(a->out, ".glb"))
        return radm_cli_usage("bake", USAGE, "the output must be .gltf or .glb: '%s'", a->out);
    return 0;
}

/* ---- progress, plan and files ----------------------------------------------------- */

typedef struct progress_state {
    radm_progress p;
    char stage[32];
    int quiet;
} progress_state;

static void on_progress(void *user, const char *stage, double fraction)
{
    progress_state *s = user;
    if (strcmp(s->stage, stage) != 0) {
        if (s->stage[0]) radm_progress_end(&s->p);
        snprintf(s->stage, sizeof s->stage, "%s", stage);
        radm_progress_begin(&s->p, s->stage, 1000, s->quiet);
        s->p.prefix = "radm bake";
    }
    radm_progress_update(&s->p, (uint64_t)(fraction * 1000.0));
}

/* OUT-stem.radm beside OUT; uri is its name relative to OUT's folder. */
static int radm_path_for(const char *out, char *path, size_t size, const char **uri)
{
    size_t n = strlen(out);
    const char *dot = strrchr(out, '.');
    const char *slash = strrchr(out, '/');
    if (!dot || (slash && dot < slash)) dot = out + n;
    size_t stem = (size_t)(dot - out);
    if (stem + 6 > size) return 0;
    memcpy(path, out, stem);
    memcpy(path + stem, ".radm", 6);
    *uri = strrchr(path, '/') ? strrchr(path, '/') + 1 : path;
    return 1;
}

static const char *stage_key(const char *name, char *buf, size_t size)
{
    size_t i = 0;
    for (; name[i] && i + 1 < size; i++) buf[i] = name[i] == ' ' ? '_' : name[i];
    buf[i] = '\0';
    return buf;
}

static const char *mib(uint64_t bytes, char *buf, size_t size)
{
    if (bytes >= (uint64_t)1 << 30)
        snprintf(buf, size, "%.1f GiB", (double)bytes / (1u << 30));
    else
        snprintf(buf, size, "%.0f MiB", (double)bytes / (1u << 20));
    return buf;
}

static void print_plan(const char *in, const radm_bake_plan *pl)
{
    char a[32], b[32];
    static const char *why[] = {"default", "the default, fewer for the memory available",
                                "the default, fewer for the time budget", "fewer for --max-bytes"};
    const char *reason = !strcmp(pl->reason, "voxel")     ? "--voxel"
                         : !strcmp(pl->reason, "patches") ? "--patches"
                         : !strcmp(pl->reason, "memory")  ? why[1]
                         : !strcmp(pl->reason, "time")    ? why[2]
                         : !strcmp(pl->reason, "bytes")   ? why[3]
                                                          : why[0];
    fprintf(stderr,
            "radm bake: %s: voxel %.3g m (%s; surface %.0f m^2, extent %.3g x %.3g x %.3g m): %u patches "
            "(about %u exchanging light), grid %u x %u x %u\n",
            in, pl->voxel_size, reason, pl->surface_area, pl->extent[0], pl->extent[1], pl->extent[2], pl->patches,
            pl->matrix_patches, pl->dims[0], pl->dims[1], pl->dims[2]);
    if (!strcmp(pl->reason, "patches") && pl->target && pl->patches > 2 * (uint64_t)pl->target)
        fprintf(
            stderr,
            "radm bake: %s: %u patches asked for, %u planned: at coarser voxels they see little or none of each other\n",
            in, pl->target, pl->patches);
    if (pl->aligned_from > 0)
        fprintf(stderr,
                "radm bake: %s: voxel %.4g m in place of %.4g m, on the scene's grid: %.0f%% of its axis-aligned "
                "surface meets the voxels alike (%.0f%% at %.4g m)\n",
                in, pl->voxel_size, pl->aligned_from, 100.0 * pl->aligned_share, 100.0 * pl->aligned_from_share,
                pl->aligned_from);
    if (!strcmp(pl->reason, "bytes") && pl->patches < 512)
        fprintf(stderr,
                "radm bake: warning: %s: --max-bytes leaves %u patches (voxel %.3g m): the light will be that coarse\n",
                in, pl->patches, pl->voxel_size);
    if (pl->largest_albedo_material != UINT32_MAX)
        fprintf(stderr, "radm bake: %s: largest diffuse albedo %.3f (/materials/%u \"%s\")\n", in,
                (double)pl->largest_albedo, pl->largest_albedo_material, pl->largest_albedo_name);
    fprintf(stderr, "radm bake: plan: a file of about %.1f MiB; peak memory about %s of %s; about %.0f s (",
            (double)pl->file_bytes / 1048576.0, mib(pl->bytes, a, sizeof a), mib(pl->bytes_available, b, sizeof b),
            pl->seconds_total);
    for (int k = 0; k < 6; k++) fprintf(stderr, "%s%s %.2g s", k ? ", " : "", radm_bake_plan_stages[k], pl->seconds[k]);
    fprintf(stderr, ")\n");
}

static void json_plan(radm_json *j, const radm_bake_plan *pl)
{
    char key[40];
    radm_json_knumber(j, "voxel_size", pl->voxel_size);
    radm_json_kuint(j, "patches", pl->patches);
    radm_json_kuint(j, "matrix_patches", pl->matrix_patches);
    radm_json_kuint(j, "target", pl->target);
    radm_json_kstring(j, "chosen_by", pl->reason);
    radm_json_kuint(j, "channels", (uint64_t)pl->channels);
    radm_json_key(j, "grid");
    radm_json_array(j);
    for (int d = 0; d < 3; d++) radm_json_uint(j, pl->dims[d]);
    radm_json_array_end(j);
    radm_json_knumber(j, "surface_area", pl->surface_area);
    radm_json_knumber(j, "largest_albedo", pl->largest_albedo_material != UINT32_MAX ? pl->largest_albedo : NAN);
    if (pl->largest_albedo_material != UINT32_MAX) {
        radm_json_kuint(j, "largest_albedo_material", pl->largest_albedo_material);
        radm_json_kstring(j, "largest_albedo_name", pl->largest_albedo_name);
    }
    radm_json_kuint(j, "bytes", pl->bytes);
    radm_json_kuint(j, "bytes_available", pl->bytes_available);
    radm_json_kuint(j, "file_bytes", pl->file_bytes);
    radm_json_knumber(j, "aligned_share", pl->aligned_share);
    if (pl->aligned_from > 0) {
        radm_json_knumber(j, "aligned_from", pl->aligned_from);
        radm_json_knumber(j, "aligned_from_share", pl->aligned_from_share);
    }
    radm_json_key(j, "seconds");
    radm_json_object(j);
    radm_json_knumber(j, "total", pl->seconds_total);
    for (int k = 0; k < 6; k++)
        radm_json_knumber(j, stage_key(radm_bake_plan_stages[k], key, sizeof key), pl->seconds[k]);
    radm_json_object_end(j);
}

/* The bake's outputs against every file its input reads or names (the glTF,
 * its buffers and images, the .radm of an earlier bake): writing one of
 * them would destroy the input (an input whose buffer was called out.radm
 * was replaced by the bake and both failed to load). Same file = same
 * device and inode, so links and other spellings of a path count. */
typedef struct clash_ctx {
    const char *out[2];
    struct stat st[2];
    int have[2];
    int hit; /* 1 + index of the output that clashes */
    char input[1024];
} clash_ctx;

static void clash_check(void *user, const char *file)
{
    clash_ctx *c = user;
    struct stat st;
    if (c->hit || stat(file, &st) != 0) return;
    for (int k = 0; k < 2; k++)
        if (c->have[k] && c->st[k].st_dev == st.st_dev && c->st[k].st_ino == st.st_ino) {
            c->hit = k + 1;
            snprintf(c->input, sizeof c->input, "%s", file);
            return;
        }
}

static int outputs_clash(const char *in, const char *out, const char *radm_path)
{
    clash_ctx c;
    memset(&c, 0, sizeof c);
    c.out[0] = out;
    c.out[1] = radm_path;
    for (int k = 0; k < 2; k++) c.have[k] = stat(c.out[k], &c.st[k]) == 0;
    if (!c.have[0] && !c.have[1]) return 0;
    radm_error err = {0};
    if (radm_gltf_files(in, clash_check, &c, &err) != RADM_OK) return 0; /* the load reports it */
    if (!c.hit) return 0;
    if (strcmp(c.input, in) == 0)
        radm_cli_errorf("bake", "%s: the output would replace the input %s; choose another -o", c.out[c.hit - 1], in);
    else
        radm_cli_errorf("bake", "%s: the output would replace %s, which the input %s reads; choose another -o",
                        c.out[c.hit - 1], c.input, in);
    return 1;
}

/* True when path is a regular file holding exactly size bytes equal to data. */
static int same_bytes(const char *path, const void *data, size_t size)
{
    struct stat st;
    if (stat(path, &st) != 0 || !S_ISREG(st.st_mode) || (uint64_t)st.st_size != size) return 0;
    radm_file_bytes fb;
    radm_error e = {0};
    if (radm_file_map(path, &fb, &e) != RADM_OK) return 0;
    const int same = fb.size == size && memcmp(fb.data, data, size) == 0;
    radm_file_release(&fb);
    return same;
}

/* Replaces the pair OUT + OUT-stem.radm so that at every instant the pair on
 * disk validates (docs/CLI.md, "radm bake"), an earlier bake's pair
 * included:
 * - no .radm of that name yet, or one with the same bytes: the .radm, then
 *   the glTF (a failure of the glTF takes a new .radm away again);
 * - another .radm there: the new one first under a name of its own,
 *   STEM.<16 hex of its SHA-256>.radm, and a glTF naming it; only then the
 *   .radm under its usual name, the glTF naming that, and the side copy
 *   removed. A bake killed at any step leaves the old pair or a new one.
 * *written names the .radm the glTF on disk names when it returns. */
static radm_result write_outputs(const bake_args *a, const radm_scene *scene, const radm_pipeline_result *res,
                                 const char *radm_path, const char *uri, char *written, size_t written_size,
                                 radm_error *err)
{
    snprintf(written, written_size, "%s", radm_path);
    radm_gltf_transfer_ref ref;
    memset(&ref, 0, sizeof ref);
    ref.byte_length = res->file_size;
    radm_sha256_digest(res->file, res->file_size, ref.sha256);
    const radm_patch_set *set = &res->bake.patches;
    for (int d = 0; d < 3; d++) {
        ref.grid_origin[d] = (float)set->origin[d];
        ref.grid_dims[d] = set->dims[d];
    }
    ref.voxel_size = (float)set->voxel_size;
    ref.patch_count = res->n;
    /* the nodes whose triangles took part: every node that gave triangles */
    uint32_t *nodes = calloc(scene->triangle_count ? scene->triangle_count : 1, sizeof *nodes);
    if (!nodes) return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, a->out, "", UINT64_MAX, "out of memory");
    uint32_t nn = 0;
    for (uint32_t t = 0; t < scene->triangle_count; t++) {
        uint32_t nd = scene->node[t], j = 0;
        while (j < nn && nodes[j] < nd) j++;
        if (j < nn && nodes[j] == nd) continue;
        memmove(nodes + j + 1, nodes + j, (nn - j) * sizeof *nodes);
        nodes[j] = nd;
        nn++;
    }
    ref.nodes = nodes;
    ref.node_count = nn;
    struct stat st;
    radm_result rc;
    const int kept = same_bytes(radm_path, res->file, res->file_size);
    if (kept || stat(radm_path, &st) != 0) {
        rc = kept ? RADM_OK : radm_write_file_atomic(radm_path, res->file, res->file_size, err);
        ref.uri = uri;
        if (rc == RADM_OK) rc = radm_gltf_write_baked(a->in, a->out, &ref, err);
        if (rc != RADM_OK && !kept) unlink(radm_path);
        free(nodes);
        return rc;
    }
    /* STEM.<hex>.radm beside STEM.radm */
    char side[4096], hex[65];
    radm_sha256_hex(ref.sha256, hex);
    const size_t stem = strlen(radm_path) - 5;
    if (snprintf(side, sizeof side, "%.*s.%.16s.radm", (int)stem, radm_path, hex) >= (int)sizeof side) {
        free(nodes);
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, radm_path, "", UINT64_MAX, "output path too long");
    }
    const char *side_uri = strrchr(side, '/') ? strrchr(side, '/') + 1 : side;
    rc = radm_write_file_atomic(side, res->file, res->file_size, err);
    ref.uri = side_uri;
    if (rc == RADM_OK) {
        rc = radm_gltf_write_baked(a->in, a->out, &ref, err);
        if (rc != RADM_OK) unlink(side);
    }
    if (rc != RADM_OK) {
        free(nodes);
        return rc;
    }
    snprintf(written, written_size, "%s", side);
    /* the new pair (OUT, side) is in place: the usual name may now change */
    rc = radm_write_file_atomic(radm_path, res->file, res->file_size, err);
    ref.uri = uri;
    if (rc == RADM_OK) rc = radm_gltf_write_baked(a->in, a->out, &ref, err);
    free(nodes);
    if (rc != RADM_OK) {
        /* the pair on disk is OUT and the side copy, whole and valid */
        fprintf(stderr, "radm bake: warning: %s names %s (the final rename failed: %s)\n", a->out, side, err->message);
        return RADM_OK;
    }
    snprintf(written, written_size, "%s", radm_path);
    unlink(side);
    return RADM_OK;
}

/* The side copy (STEM.<16 hex>.radm beside STEM.radm) an earlier bake killed
 * between its renames left OUT naming, or "" when OUT names none. Removed
 * once the new pair is in place. */
static void stale_side(const char *out, const char *radm_path, char *side, size_t size)
{
    side[0] = '\0';
    radm_gltf_transfer_info info;
    struct stat st;
    if (stat(out, &st) != 0 || radm_gltf_check(out, &info, NULL, NULL) != 0 || !info.present || info.buffer_view >= 0)
        return;
    /* in OUT's own folder (a URI without '/'), named STEM.<16 hex>.radm */
    const char *name = strrchr(radm_path, '/') ? strrchr(radm_path, '/') + 1 : radm_path;
    const char *old = strrchr(info.radm_path, '/') ? strrchr(info.radm_path, '/') + 1 : info.radm_path;
    const size_t stem = strlen(name) - 5;
    if (strchr(info.uri, '/') || strlen(old) != stem + 22 || strncmp(old, name, stem) != 0 || old[stem] != '.' ||
        strcmp(old + stem + 17, ".radm") != 0)
        return;
    for (size_t k = stem + 1; k < stem + 17; k++)
        if (!strchr("0123456789abcdef", old[k])) return;
    snprintf(side, size, "%s", info.radm_path);
}

/* ---- after the bake: warnings and figures ------------------------------------------- */

static void warnings(const radm_scene *scene, const radm_pipeline_result *res)
{
    const radm_transfer *tr = &res->bake.transfer;
    const radm_ff_stats *ff = &res->bake.ff;
    if (tr->bounces != RADM_BOUNCES_INFINITE && tr->truncation > RADM_TRUNCATION_WARN)
        fprintf(stderr,
                "radm bake: warning: %u bounces leave out %.1f%% of the indirect light "
                "(spectral radius %.3f); --bounces inf includes all of it at the same cost\n",
                tr->bounces, 100.0 * tr->truncation, tr->spectral_radius);
    if (ff->rows_over_tolerance)
        fprintf(stderr,
                "radm bake: warning: %u form-factor rows summed to more than 1 + %.2g after balancing "
                "(largest %.4f): they were scaled back to 1\n",
                ff->rows_over_tolerance, RADM_FF_ROWSUM_TOLERANCE, ff->rowsum_max);
    if (res->bake.patches.dark_cameras)
        fprintf(stderr,
                "radm bake: warning: %u camera%s stand%s where no light of the scene reaches (inside a "
                "closed box?): what %s see%s stays dark\n",
                res->bake.patches.dark_cameras, res->bake.patches.dark_cameras == 1 ? "" : "s",
                res->bake.patches.dark_cameras == 1 ? "s" : "", res->bake.patches.dark_cameras == 1 ? "it" : "they",
                res->bake.patches.dark_cameras == 1 ? "s" : "");
    int lit = 0;
    for (size_t i = 0; res->direct && i < (size_t)res->n * 3 && !lit; i++) lit = res->direct[i] > 0;
    if (!lit && (scene->light_count || res->bake.patches.has_emission))
        fprintf(stderr,
                "radm bake: warning: the scene's lights reach no surface: every patch's direct "
                "light is 0 (a light outside the model, or facing away?)\n");
}

/* "bytes" (the file's sections) and "memory" (estimate, peak per stage). */
static void json_sizes(radm_json *j, const radm_pipeline_result *res)
{
    radm_asset asset;
    radm_error perr;
    memset(&perr, 0, sizeof perr);
    int parsed = radm_parse(res->file, res->file_size, &asset, &perr) == RADM_OK;
    char key[40], fourcc[5];
    radm_json_key(j, "bytes");
    radm_json_object(j);
    radm_json_kuint(j, "total", res->file_size);
    for (uint32_t s = 0; parsed && s < asset.section_count; s++)
        radm_json_kuint(j, radm_fourcc_string(asset.sections[s].type, fourcc), asset.sections[s].size);
    radm_json_knumber(j, "per_entry", res->m ? (double)res->file_size / ((double)res->m * res->m) : 0.0);
    radm_json_kuint(j, "float32_F", (uint64_t)4 * res->n * res->n);
    radm_json_object_end(j);
    radm_json_key(j, "memory");
    radm_json_object(j);
    radm_json_kuint(j, "estimate", res->bake.bytes_needed);
    radm_json_kuint(j, "available", res->bake.bytes_available);
    radm_json_kuint(j, "peak_rss", radm_peak_rss());
    radm_json_key(j, "stages");
    radm_json_object(j);
    for (int s = 0; s < res->bake.stage_count; s++)
        radm_json_kuint(j, stage_key(res->bake.stages[s].name, key, sizeof key), res->bake.stages[s].peak_rss);
    radm_json_object_end(j);
    radm_json_object_end(j);
}

static void json_seconds(radm_json *j, const radm_pipeline_result *res, double total, double load, double write)
{
    char key[40];
    radm_json_key(j, "seconds");
    radm_json_object(j);
    radm_json_knumber(j, "total", total);
    radm_json_knumber(j, "load", load);
    for (int s = 0; s < res->bake.stage_count; s++)
        radm_json_knumber(j, stage_key(res->bake.stages[s].name, key, sizeof key), res->bake.stages[s].seconds);
    radm_json_knumber(j, "matrix", res->seconds_matrix);
    radm_json_knumber(j, "order", res->seconds_order);
    radm_json_knumber(j, "compress", res->seconds_compress);
    radm_json_knumber(j, "verify", res->seconds_verify);
    radm_json_knumber(j, "write", res->seconds_write + write);
    radm_json_object_end(j);
}

/* "error", the transfer's spectral radius and truncation, "form_factors". */
static void json_accuracy(radm_json *j, const radm_pipeline_result *res)
{
    const radm_transfer *tr = &res->bake.transfer;
    const radm_ff_stats *ff = &res->bake.ff;
    radm_json_key(j, "error");
    radm_json_object(j);
    radm_json_knumber(j, "transfer_rel_fro", res->error.transfer_rel_fro);
    radm_json_knumber(j, "radiosity_rel_rms", res->error.radiosity_rel_rms);
    radm_json_knumber(j, "radiosity_max_rel", res->error.radiosity_max_rel);
    radm_json_knumber(j, "radiosity_max_rel_lit", res->error.radiosity_max_rel_lit);
    radm_json_knumber(j, "exact_rel_rms", res->error.exact_rel_rms);
    radm_json_knumber(j, "exact_max_rel", res->error.exact_max_rel);
    radm_json_knumber(j, "uncompressed_exact_rel_rms", res->error.uncompressed_exact_rel_rms);
    radm_json_knumber(j, "exact_residual", res->error.exact_residual);
    radm_json_object_end(j);
    radm_json_knumber(j, "spectral_radius", tr->spectral_radius);
    radm_json_knumber(j, "truncation", tr->truncation);
    radm_json_key(j, "form_factors");
    radm_json_object(j);
    radm_json_knumber(j, "rowsum_min", ff->rowsum_min);
    radm_json_knumber(j, "rowsum_mean", ff->rowsum_mean);
    radm_json_knumber(j, "rowsum_max", ff->rowsum_max);
    radm_json_kuint(j, "rows_clamped", ff->rows_clamped);
    radm_json_knumber(j, "raw_rowsum_min", ff->raw_rowsum_min);
    radm_json_knumber(j, "raw_rowsum_mean", ff->raw_rowsum_mean);
    radm_json_knumber(j, "raw_rowsum_max", ff->raw_rowsum_max);
    radm_json_kuint(j, "raw_rows_over_tolerance", ff->raw_rows_over_tolerance);
    radm_json_knumber(j, "tolerance", RADM_FF_ROWSUM_TOLERANCE);
    radm_json_knumber(j, "coverage_mean", ff->coverage_mean);
    radm_json_knumber(j, "balance_max", ff->balance_max);
    radm_json_knumber(j, "max_asymmetry", ff->max_asymmetry);
    radm_json_kuint(j, "rays", ff->rays);
    radm_json_kuint(j, "rays_lost", ff->rays_lost);
    radm_json_object_end(j);
}

/* "compression": the encoding parameters (none for an empty matrix). */
static void json_compression(radm_json *j, const radm_pipeline_result *res)
{
    radm_json_key(j, "compression");
    radm_json_object(j);
    if (res->m) {
        radm_json_kstring(j, "encoder", radm_bc1_encoder_name(res->comp.encoder));
        radm_json_kstring(j, "split", res->comp.split == RADM_SPLIT_CLAMP ? "clamp" : "zero");
        radm_json_knumber(j, "threshold", res->comp.threshold);
        radm_json_kuint(j, "sparse_entries", res->comp.nnz);
        radm_json_kuint(j, "row_corrections", res->comp.corrections);
        uint32_t present = 0, tiles = res->comp.tiles_per_side * res->comp.tiles_per_side;
        for (uint32_t t = 0; t < tiles; t++) present += res->comp.tile_present[t];
        radm_json_kuint(j, "tiles", tiles);
        radm_json_kuint(j, "tiles_present", present);
        radm_json_key(j, "vmax");
        radm_json_array(j);
        for (uint32_t c = 0; c < res->channels; c++) radm_json_number(j, res->comp.vmax[c]);
        radm_json_array_end(j);
        radm_json_key(j, "log_range");
        radm_json_array(j);
        for (uint32_t c = 0; c < res->channels; c++) radm_json_number(j, res->comp.log_range[c]);
        radm_json_array_end(j);
    }
    radm_json_kuint(j, "emitter_columns", res->emitters);
    radm_json_object_end(j);
}

static void json_result(const bake_args *a, const radm_pipeline_result *res, const char *radm_path,
                        const radm_bake_plan *pl, double total, double load, double write, const bake_ranks *rk,
                        const void *info)
{
    const radm_transfer *tr = &res->bake.transfer;
    const radm_patch_set *set = &res->bake.patches;
    radm_json j;
    radm_json_begin(&j, stdout);
    radm_json_kstring(&j, "input", a->in);
    radm_json_kstring(&j, "output", a->out);
    radm_json_kstring(&j, "radm", radm_path);
    radm_json_kuint(&j, "patches", res->n);
    radm_json_kuint(&j, "matrix_size", res->m);
    radm_json_kuint(&j, "channels", res->channels);
    if (tr->bounces == RADM_BOUNCES_INFINITE)
        radm_json_kstring(&j, "bounces", "inf");
    else
        radm_json_kuint(&j, "bounces", tr->bounces);
    const radm_feed feed = a->po.feed ? a->po.feed : RADM_FEED_DIRECT;
    radm_json_kstring(&j, "feed", feed == RADM_FEED_DIRECT ? "direct" : "emission");
    radm_json_kstring(&j, "transfer_form", "irradiance");
    radm_json_knumber(&j, "voxel_size", set->voxel_size);
    radm_json_key(&j, "plan");
    radm_json_object(&j);
    json_plan(&j, pl);
    radm_json_object_end(&j);
    radm_json_key(&j, "voxels");
    radm_json_object(&j);
    radm_json_kuint(&j, "occupied", set->occupied);
    radm_json_kuint(&j, "cavity_faces", set->cavity_faces);
    radm_json_kuint(&j, "pieces", set->pieces);
    radm_json_kuint(&j, "dark_cameras", set->dark_cameras);
    radm_json_object_end(&j);
    json_sizes(&j, res);
    json_seconds(&j, res, total, load, write);
    json_accuracy(&j, res);
    json_compression(&j, res);
    if (rk->on) json_ranks(&j, rk, pl, &a->po.bake, info);
    radm_json_end(&j);
}

static void print_summary(const bake_args *a, const radm_pipeline_result *res, const char *radm_path, double total)
{
    fprintf(stderr, "radm bake: %s -> %s + %s: %u patches (%u in the matrix), %u channel%s, %.3g s\n", a->in, a->out,
            radm_path, res->n, res->m, res->channels, res->channels == 1 ? "" : "s", total);
    char exact[64] = "no exact solution (--no-exact, or --distributed)";
    if (isfinite(res->error.exact_rel_rms))
        snprintf(exact, sizeof exact, "%.3g%% vs the exact solution", 100.0 * res->error.exact_rel_rms);
    fprintf(stderr,
            "  %zu bytes (%.3f per matrix entry); radiosity error %.3g%% RMS vs the "
            "uncompressed transfer (worst lit patch %.3g%%), %s; form-factor rows %.4f..%.4f\n",
            res->file_size, res->m ? (double)res->file_size / ((double)res->m * res->m) : 0.0,
            100.0 * res->error.radiosity_rel_rms, 100.0 * res->error.radiosity_max_rel_lit, exact,
            res->bake.ff.rowsum_min, res->bake.ff.rowsum_max);
    if (a->po.bake.max_bytes)
        fprintf(stderr,
                "  within --max-bytes %llu (%.1f%% of it): %u patches, the sparse part %u entries (threshold %.3g); "
                "the error to expect from the file is the radiosity error above, on top of the patches' own\n",
                (unsigned long long)a->po.bake.max_bytes, 100.0 * (double)res->file_size / (double)a->po.bake.max_bytes,
                res->n, res->comp.nnz, (double)res->comp.threshold);
}

/* ---- the distributed bake: radm runs radm-mpi in its place ---------------------- */

/* The plain radm links no MPI: `radm bake --distributed` becomes radm-mpi
 * (beside this executable) with the same arguments, in the same process,
 * before MPI starts, so mpirun's ranks each run it. */
#ifndef RADM_WITH_MPI
static int exec_mpi(int argc, char **argv)
{
    return radm_cli_exec_helper("bake", "radm-mpi", argc, argv,
                                "this radm was built without MPI: install libopenmpi-dev, openmpi-bin and "
                                "libscalapack-openmpi-dev and rebuild (cmake -DRADM_MPI=ON)");
}
#endif

/* A result every rank returns alike (a no-op outside the distributed bake). */
static radm_result agree(const bake_ranks *rk, radm_result rc, radm_error *err)
{
#ifdef RADM_WITH_MPI
    if (rk->on) return radm_distributed_agree(rc, err);
#else
    (void)rk;
    (void)err;
#endif
    return rc;
}

/* Rank 0 prints the error; the others exit with the same status quietly. */
static int report(const bake_ranks *rk, const radm_error *err)
{
    return rk->rank == 0 ? radm_cli_report("bake", err) : radm_cli_exit_status(err->code);
}

static void print_plan_ranks(const bake_ranks *rk, const radm_bake_plan *pl, const radm_bake_options *o)
{
#ifdef RADM_WITH_MPI
    uint64_t per, root;
    int r, c;
    char x[32], y[32];
    radm_distributed_grid(rk->ranks, &r, &c);
    radm_distributed_bytes(pl->patches, pl->matrix_patches, 0, pl->channels, rk->ranks, o, &per, &root);
    per += radm_peak_rss(); /* + what each process holds already, as the guard counts */
    root += radm_peak_rss();
    fprintf(stderr, "radm bake: distributed over %d rank%s (grid %d x %d): about %s per rank, %s on rank 0\n",
            rk->ranks, rk->ranks == 1 ? "" : "s", r, c, mib(per, x, sizeof x), mib(root, y, sizeof y));
#else
    (void)rk;
    (void)pl;
    (void)o;
#endif
}

static void json_ranks(radm_json *j, const bake_ranks *rk, const radm_bake_plan *pl, const radm_bake_options *o,
                       const void *info_ptr)
{
#ifdef RADM_WITH_MPI
    const radm_distributed_info *info = info_ptr;
    uint64_t per, root;
    int r, c;
    radm_distributed_grid(rk->ranks, &r, &c);
    radm_distributed_bytes(pl->patches, pl->matrix_patches, 0, pl->channels, rk->ranks, o, &per, &root);
    per += radm_peak_rss();
    root += radm_peak_rss();
    radm_json_key(j, "distributed");
    radm_json_object(j);
    radm_json_kuint(j, "ranks", (uint64_t)rk->ranks);
    radm_json_key(j, "grid");
    radm_json_array(j);
    radm_json_uint(j, (uint64_t)r);
    radm_json_uint(j, (uint64_t)c);
    radm_json_array_end(j);
    radm_json_kuint(j, "block", RADM_DISTRIBUTED_BLOCK);
    radm_json_kuint(j, "bytes_per_rank", info ? info->bytes_rank : per);
    radm_json_kuint(j, "bytes_rank0", info ? info->bytes_root : root);
    if (info) {
        radm_json_kuint(j, "threads_per_rank", (uint64_t)info->threads);
        radm_json_key(j, "peak_rss");
        radm_json_array(j);
        for (int k = 0; k < info->ranks && info->peak_rss; k++) radm_json_uint(j, info->peak_rss[k]);
        radm_json_array_end(j);
    }
    radm_json_object_end(j);
#else
    (void)j;
    (void)rk;
    (void)pl;
    (void)o;
    (void)info_ptr;
#endif
}

/* ---- the command ----------------------------------------------------------------- */

/* --plan: printed (before), and as JSON. */
static int plan_only(const bake_args *a, const bake_ranks *rk, const radm_bake_plan *plan)
{
    if (a->json && rk->rank == 0) {
        radm_json j;
        radm_json_begin(&j, stdout);
        radm_json_kstring(&j, "input", a->in);
        json_plan(&j, plan);
        if (rk->on) json_ranks(&j, rk, plan, &a->po.bake, NULL);
        radm_json_end(&j);
    }
    return RADM_EXIT_OK;
}

/* The bake itself: one process, or this rank's part of the distributed one. */
static radm_result bake(const bake_args *a, const bake_ranks *rk, const radm_scene *scene, radm_pipeline_result *res,
                        void **info, radm_error *err)
{
    *info = NULL;
#ifdef RADM_WITH_MPI
    if (rk->on) {
        radm_distributed_info *di = calloc(1, sizeof *di);
        if (!di) return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "bake", UINT64_MAX, "out of memory");
        *info = di;
        return radm_distributed_bake(scene, &a->po, res, di, err);
    }
#else
    (void)rk;
#endif
    return radm_pipeline_run(scene, &a->po, res, err);
}

static void info_free(void *info)
{
#ifdef RADM_WITH_MPI
    radm_distributed_info_free(info);
#endif
    free(info);
}

static int run(int argc, char **argv)
{
    bake_args a;
    int status = parse_args(argc, argv, &a);
    if (status == 1) return RADM_EXIT_OK;
    if (status) return status;
    status = radm_cli_apply_input("bake", &a.input);
    if (status) return status;
    bake_ranks rk = {0, 0, 1};
    if (a.distributed) {
#ifndef RADM_WITH_MPI
        return exec_mpi(argc, argv);
#else
        rk.on = 1;
        radm_distributed_rank(&rk.rank, &rk.ranks);
        if (rk.rank) a.quiet = 1, a.json = 0;
#endif
    }
    char radm_path[4096] = "";
    const char *uri = NULL;
    if (!a.plan_only) {
        if (!radm_path_for(a.out, radm_path, sizeof radm_path, &uri))
            return radm_cli_usage("bake", USAGE, "output path too long");
        /* The output folder, before any work: a bake must not fail at its end. */
        if (radm_cli_make_parent_dirs(a.out) != 0) {
            radm_cli_errorf("bake", "%s: cannot create the output folder (%s)", a.out, strerror(errno));
            return RADM_EXIT_REJECTED;
        }
        /* after the folders exist: "sub/../in.bin" names the input's file only then */
        if (outputs_clash(a.in, a.out, radm_path)) return RADM_EXIT_REJECTED;
    }
    double t_start = radm_monotonic_seconds();
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_scene_load_options lo = {.quiet = a.quiet, .warning = radm_cli_warning};
    radm_scene *scene = NULL;
    radm_result rc = agree(&rk, radm_scene_load(a.in, &lo, &scene, &err), &err);
    if (rc != RADM_OK) {
        radm_scene_free(scene);
        return report(&rk, &err);
    }
    /* what the glTF write would refuse at the end (a copy's place taken by
     * another file), before the work */
    if (!a.plan_only) rc = agree(&rk, radm_gltf_check_output(a.in, a.out, &err), &err);
    if (rc != RADM_OK) {
        radm_scene_free(scene);
        return report(&rk, &err);
    }
    double t_load = radm_monotonic_seconds() - t_start;
    if (scene->triangle_count == 0) {
        radm_scene_free(scene);
        if (rk.rank == 0) radm_cli_errorf("bake", "%s: the scene has no triangles to bake", a.in);
        return RADM_EXIT_REJECTED;
    }
    /* the scene voxelised once per size: the plan's search and estimate,
     * then the bake's build from the size chosen */
    radm_patch_walk *walk = NULL;
    rc = agree(&rk, radm_patch_walk_open(scene, NULL, &walk, &err), &err);
    a.po.bake.walk = walk;
    radm_bake_plan plan;
    memset(&plan, 0, sizeof plan);
    if (rc == RADM_OK) rc = agree(&rk, radm_bake_plan_make(scene, &a.po.bake, &plan, &err), &err);
    if (rc == RADM_OK && !a.quiet) print_plan(a.in, &plan);
    if (rc == RADM_OK && !a.quiet && rk.on) print_plan_ranks(&rk, &plan, &a.po.bake);
    if (rc == RADM_OK && a.plan_only) {
        radm_patch_walk_close(walk);
        radm_scene_free(scene);
        return plan_only(&a, &rk, &plan);
    }
    if (rc == RADM_OK) rc = agree(&rk, radm_sha256_file(a.in, a.po.scene_hash, NULL, &err), &err);
    if (rc != RADM_OK) {
        if (!err.file[0]) snprintf(err.file, sizeof err.file, "%s", a.in);
        radm_patch_walk_close(walk);
        radm_scene_free(scene);
        return report(&rk, &err);
    }
    /* the plan's voxel size, so the bake does not search again */
    if (!(a.po.bake.voxel_size > 0)) a.po.bake.voxel_size = plan.voxel_size;
    a.po.tool_version = "radm " RADM_VERSION_STRING; /* the version built with */
    a.po.options_text = a.options_text;
    progress_state ps;
    memset(&ps, 0, sizeof ps);
    ps.quiet = a.quiet;
    a.po.bake.progress = on_progress;
    a.po.bake.progress_user = &ps;
    radm_pipeline_result res;
    void *info = NULL;
    rc = bake(&a, &rk, scene, &res, &info, &err);
    radm_patch_walk_close(walk);
    a.po.bake.walk = NULL;
    if (ps.stage[0]) radm_progress_end(&ps.p);
    double t_write = radm_monotonic_seconds();
    /* the libraries know no path: a failure while baking is this input's */
    if (rc != RADM_OK && !err.file[0]) snprintf(err.file, sizeof err.file, "%s", a.in);
    char written[4096] = "", stale[4096] = "";
    if (rc == RADM_OK && rk.rank == 0) {
        stale_side(a.out, radm_path, stale, sizeof stale);
        rc = write_outputs(&a, scene, &res, radm_path, uri, written, sizeof written, &err);
        if (rc == RADM_OK && stale[0] && strcmp(stale, written) != 0) unlink(stale);
    }
    rc = agree(&rk, rc, &err);
    double t_end = radm_monotonic_seconds();
    if (rc == RADM_OK && rk.rank == 0) {
        if (!a.quiet) warnings(scene, &res);
        if (a.json)
            json_result(&a, &res, written, &plan, t_end - t_start, t_load, t_end - t_write, &rk, info);
        else if (!a.quiet)
            print_summary(&a, &res, written, t_end - t_start);
    }
    status = rc == RADM_OK ? RADM_EXIT_OK : report(&rk, &err);
    radm_pipeline_result_free(&res);
    info_free(info);
    radm_scene_free(scene);
    return status;
}

const radm_command radm_cmd_bake = {"bake", "bake a glTF scene's radiosity transfer into a .radm", run};
