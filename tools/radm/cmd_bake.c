/* radm bake: IN.gltf|glb -> OUT.gltf|glb + OUT-stem.radm beside it. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "json.h"
#include "pipeline.h"
#include "progress.h"
#include "radm/gltf_write.h"
#include "radm/sha256.h"

#define USAGE "radm bake IN.(gltf|glb) -o OUT.(gltf|glb) [options]"

static void print_help(void)
{
    printf("usage: " USAGE "\n"
           "\n"
           "Bakes the scene's precomputed radiosity transfer: writes OUT (the scene as it\n"
           "was, plus the RADM_radiosity_transfer extension) and OUT-stem.radm beside it.\n"
           "Same input and options give the same bytes, whatever --threads.\n"
           "\n"
           "patches:\n"
           "  --voxel SIZE        patch edge in metres\n"
           "  --patches N         about N patches (default 1024; ignored with --voxel)\n"
           "transfer:\n"
           "  --bounces N|inf     bounces folded into the matrix (default 3, as the paper).\n"
           "                      Use inf for bright closed rooms: when the reported\n"
           "                      truncation (light the series leaves out) is over a few\n"
           "                      percent, e.g. albedos above about 0.8 in a closed room,\n"
           "                      where 3 bounces miss most of the light. inf costs the\n"
           "                      same at run time and the same bytes.\n"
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
           "  --no-exact          skip the float64 exact solution used for the error figures\n"
           "  --json              one JSON object on stdout: patches, channels, bounces,\n"
           "                      bytes, seconds, error, spectral_radius, truncation\n"
           "  --quiet             no progress on stderr\n"
           "\n"
           "exit status: 0 baked, 1 input rejected, 2 usage error, 3 refused for resources\n");
}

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
    }
    radm_progress_update(&s->p, (uint64_t)(fraction * 1000.0));
}

static int parse_size(const char *v, uint64_t *out)
{
    char *end = NULL;
    double x = strtod(v, &end);
    if (end == v || !isfinite(x) || x <= 0) return 0;
    double mul = 1;
    if (*end == 'K' || *end == 'k') mul = 1024.0, end++;
    else if (*end == 'M' || *end == 'm') mul = 1024.0 * 1024.0, end++;
    else if (*end == 'G' || *end == 'g') mul = 1024.0 * 1024.0 * 1024.0, end++;
    if (*end == 'B' || *end == 'b') end++;
    if (*end) return 0;
    *out = (uint64_t)(x * mul);
    return 1;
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


static int run(int argc, char **argv)
{
    const char *in = NULL, *out = NULL, *v = NULL;
    int json = 0, quiet = 0;
    radm_pipeline_options po;
    memset(&po, 0, sizeof po);
    char options_text[1024] = "";
    for (int i = 1; i < argc; i++) {
        int r;
        long lv;
        double dv;
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            print_help();
            return RADM_EXIT_OK;
        }
        /* The options that shape the output go into PROV; --threads, --json
         * and --quiet do not (the bytes must not depend on them). */
        if (a[0] == '-' && a[1] == '-' && strcmp(a, "--json") && strcmp(a, "--quiet") &&
            strncmp(a, "--threads", 9) != 0) {
            size_t used = strlen(options_text);
            snprintf(options_text + used, sizeof options_text - used, "%s%s", used ? " " : "", a);
            if (!strchr(a, '=') && i + 1 < argc && strcmp(a, "--no-exact")) {
                used = strlen(options_text);
                snprintf(options_text + used, sizeof options_text - used, " %s", argv[i + 1]);
            }
        }
        if (strcmp(a, "--json") == 0) { json = 1; continue; }
        if (strcmp(a, "--quiet") == 0) { quiet = 1; continue; }
        if (strcmp(a, "--no-exact") == 0) { po.skip_exact = 1; continue; }
        if ((r = radm_cli_string(argc, argv, &i, "-o", &out)) != 0) {
            if (r < 0) return radm_cli_usage("bake", USAGE, "-o needs a file");
            continue;
        }
        if ((r = radm_cli_double(argc, argv, &i, "--voxel", 1e-12, 1e12, &dv)) != 0) {
            if (r < 0) return radm_cli_usage("bake", USAGE, "bad --voxel");
            po.bake.voxel_size = dv;
            continue;
        }
        if ((r = radm_cli_int(argc, argv, &i, "--patches", 1, 1L << 20, &lv)) != 0) {
            if (r < 0) return radm_cli_usage("bake", USAGE, "bad --patches");
            po.bake.target_patches = (uint32_t)lv;
            continue;
        }
        if ((r = radm_cli_int(argc, argv, &i, "--threads", 1, 1024, &lv)) != 0) {
            if (r < 0) return radm_cli_usage("bake", USAGE, "bad --threads");
            po.bake.threads = (int)lv;
            continue;
        }
        if ((r = radm_cli_int(argc, argv, &i, "--tile", 4, 16384, &lv)) != 0) {
            if (r < 0 || lv % 4) return radm_cli_usage("bake", USAGE, "--tile wants a multiple of 4 in 4..16384");
            po.compress.tile_size = (uint32_t)lv;
            continue;
        }
        if ((r = radm_cli_string(argc, argv, &i, "--bounces", &v)) != 0) {
            if (r < 0) return radm_cli_usage("bake", USAGE, "--bounces needs a value");
            if (strcmp(v, "inf") == 0 || strcmp(v, "infinite") == 0) {
                po.bake.bounces = RADM_BOUNCES_INF;
            } else {
                char *end = NULL;
                long b = strtol(v, &end, 10);
                if (end == v || *end || b < 1 || b > 255)
                    return radm_cli_usage("bake", USAGE, "--bounces wants 1..255 or inf, got '%s'", v);
                po.bake.bounces = (int)b;
            }
            continue;
        }
        if ((r = radm_cli_string(argc, argv, &i, "--threshold", &v)) != 0) {
            if (r < 0) return radm_cli_usage("bake", USAGE, "--threshold needs a value");
            if (strcmp(v, "auto") == 0) {
                po.compress.threshold = 0;
            } else if (strcmp(v, "none") == 0) {
                po.compress.threshold = INFINITY;
            } else {
                char *end = NULL;
                double t = strtod(v, &end);
                if (end == v || *end || !isfinite(t) || t <= 0)
                    return radm_cli_usage("bake", USAGE, "--threshold wants auto, none or a positive number, got '%s'", v);
                po.compress.threshold = t;
            }
            continue;
        }
        if ((r = radm_cli_string(argc, argv, &i, "--order", &v)) != 0) {
            if (r < 0) return radm_cli_usage("bake", USAGE, "--order needs a value");
            if (strcmp(v, "none") == 0) po.order = RADM_ORDER_NONE;
            else if (strcmp(v, "spatial") == 0) po.order = RADM_ORDER_SPATIAL;
            else if (strcmp(v, "similarity") == 0) po.order = RADM_ORDER_SIMILARITY;
            else return radm_cli_usage("bake", USAGE, "--order wants none, spatial or similarity, got '%s'", v);
            continue;
        }
        if ((r = radm_cli_string(argc, argv, &i, "--split", &v)) != 0) {
            if (r < 0) return radm_cli_usage("bake", USAGE, "--split needs a value");
            if (strcmp(v, "zero") == 0) po.compress.split = RADM_SPLIT_ZERO;
            else if (strcmp(v, "clamp") == 0) po.compress.split = RADM_SPLIT_CLAMP;
            else return radm_cli_usage("bake", USAGE, "--split wants zero or clamp, got '%s'", v);
            continue;
        }
        if ((r = radm_cli_string(argc, argv, &i, "--log-range", &v)) != 0) {
            if (r < 0) return radm_cli_usage("bake", USAGE, "--log-range needs a value");
            if (strcmp(v, "fit") == 0) po.compress.log_range = RADM_LOG_RANGE_FITTED;
            else if (strcmp(v, "paper") == 0) po.compress.log_range = RADM_LOG_RANGE_PAPER;
            else return radm_cli_usage("bake", USAGE, "--log-range wants fit or paper, got '%s'", v);
            continue;
        }
        if ((r = radm_cli_string(argc, argv, &i, "--encoder", &v)) != 0) {
            if (r < 0) return radm_cli_usage("bake", USAGE, "--encoder needs a value");
            if (strcmp(v, "radm") == 0) po.compress.encoder = RADM_BC1_ENCODER_RADM;
            else if (strcmp(v, "stb") == 0) po.compress.encoder = RADM_BC1_ENCODER_STB;
            else if (strcmp(v, "squish") == 0) po.compress.encoder = RADM_BC1_ENCODER_SQUISH;
            else return radm_cli_usage("bake", USAGE, "--encoder wants radm, stb or squish, got '%s'", v);
            continue;
        }
        if ((r = radm_cli_string(argc, argv, &i, "--decoder", &v)) != 0) {
            if (r < 0) return radm_cli_usage("bake", USAGE, "--decoder needs a value");
            if (strcmp(v, "d3d10") == 0) po.compress.decoder = RADM_BC1_DECODER_D3D10;
            else if (strcmp(v, "nvidia") == 0) po.compress.decoder = RADM_BC1_DECODER_NVIDIA;
            else if (strcmp(v, "amd") == 0) po.compress.decoder = RADM_BC1_DECODER_AMD;
            else if (strcmp(v, "mesa") == 0) po.compress.decoder = RADM_BC1_DECODER_MESA;
            else return radm_cli_usage("bake", USAGE, "--decoder wants d3d10, nvidia, amd or mesa, got '%s'", v);
            continue;
        }
        if ((r = radm_cli_string(argc, argv, &i, "--feed", &v)) != 0) {
            if (r < 0) return radm_cli_usage("bake", USAGE, "--feed needs a value");
            if (strcmp(v, "direct") == 0) po.feed = RADM_FEED_DIRECT;
            else if (strcmp(v, "emission") == 0) po.feed = RADM_FEED_EMISSION;
            else return radm_cli_usage("bake", USAGE, "--feed wants direct or emission, got '%s'", v);
            continue;
        }
        if ((r = radm_cli_string(argc, argv, &i, "--max-memory", &v)) != 0) {
            if (r < 0 || !parse_size(v, &po.bake.max_memory))
                return radm_cli_usage("bake", USAGE, "--max-memory wants a size such as 2G");
            continue;
        }
        if (a[0] == '-' && a[1] != '\0')
            return radm_cli_usage("bake", USAGE, "unknown option '%s'", a);
        if (in) return radm_cli_usage("bake", USAGE, "one input scene only ('%s' and '%s')", in, a);
        in = a;
    }
    if (!in) return radm_cli_usage("bake", USAGE, "no input scene");
    if (!out) return radm_cli_usage("bake", USAGE, "no output (-o OUT.gltf or OUT.glb)");
    if (!radm_cli_has_ext(in, ".gltf") && !radm_cli_has_ext(in, ".glb"))
        return radm_cli_usage("bake", USAGE, "the input must be .gltf or .glb: '%s'", in);
    if (!radm_cli_has_ext(out, ".gltf") && !radm_cli_has_ext(out, ".glb"))
        return radm_cli_usage("bake", USAGE, "the output must be .gltf or .glb: '%s'", out);
    char radm_path[4096];
    const char *uri = NULL;
    if (!radm_path_for(out, radm_path, sizeof radm_path, &uri))
        return radm_cli_usage("bake", USAGE, "output path too long");

    double t_start = radm_cli_now();
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_scene_load_options lo = {.quiet = quiet};
    radm_scene *scene = NULL;
    radm_result rc = radm_scene_load(in, &lo, &scene, &err);
    if (rc != RADM_OK) return radm_cli_report("bake", &err);
    double t_load = radm_cli_now() - t_start;
    if (scene->triangle_count == 0) {
        radm_scene_free(scene);
        radm_cli_errorf("bake", "%s: the scene has no triangles to bake", in);
        return RADM_EXIT_REJECTED;
    }

    uint64_t in_size = 0;
    rc = radm_sha256_file(in, po.scene_hash, &in_size, &err);
    if (rc != RADM_OK) {
        radm_scene_free(scene);
        return radm_cli_report("bake", &err);
    }
    po.tool_version = "radm " RADM_VERSION_STRING;
    po.options_text = options_text;
    progress_state ps;
    memset(&ps, 0, sizeof ps);
    ps.quiet = quiet;
    po.bake.progress = on_progress;
    po.bake.progress_user = &ps;

    radm_pipeline_result res;
    rc = radm_pipeline_run(scene, &po, &res, &err);
    if (ps.stage[0]) radm_progress_end(&ps.p);
    if (rc != RADM_OK) {
        /* the libraries know no path: a failure while baking is this input's */
        if (!err.file[0]) snprintf(err.file, sizeof err.file, "%s", in);
        int status = radm_cli_report("bake", &err);
        radm_pipeline_result_free(&res);
        radm_scene_free(scene);
        return status;
    }

    /* Write the .radm, then the glTF that references it; a failure of the
     * second takes the first away again, so no half bake stays behind. */
    double t_write = radm_cli_now();
    rc = radm_write_file_atomic(radm_path, res.file, res.file_size, &err);
    if (rc == RADM_OK) {
        radm_gltf_transfer_ref ref;
        memset(&ref, 0, sizeof ref);
        ref.uri = uri;
        ref.byte_length = res.file_size;
        radm_sha256_digest(res.file, res.file_size, ref.sha256);
        const radm_patch_set *set = &res.bake.patches;
        for (int a = 0; a < 3; a++) {
            ref.grid_origin[a] = (float)set->origin[a];
            ref.grid_dims[a] = set->dims[a];
        }
        ref.voxel_size = (float)set->voxel_size;
        ref.patch_count = res.n;
        /* the nodes whose triangles took part: every node that gave triangles */
        uint32_t *nodes = calloc(scene->triangle_count, sizeof *nodes);
        uint32_t nn = 0;
        if (nodes) {
            for (uint32_t t = 0; t < scene->triangle_count; t++) {
                uint32_t nd = scene->node[t];
                uint32_t j = 0;
                while (j < nn && nodes[j] < nd) j++;
                if (j < nn && nodes[j] == nd) continue;
                memmove(nodes + j + 1, nodes + j, (nn - j) * sizeof *nodes);
                nodes[j] = nd;
                nn++;
            }
        }
        ref.nodes = nodes;
        ref.node_count = nn;
        rc = radm_gltf_write_baked(in, out, &ref, &err);
        free(nodes);
        if (rc != RADM_OK) unlink(radm_path);
    }
    double t_end = radm_cli_now();
    if (rc != RADM_OK) {
        int status = radm_cli_report("bake", &err);
        radm_pipeline_result_free(&res);
        radm_scene_free(scene);
        return status;
    }

    const radm_transfer *tr = &res.bake.transfer;
    if (tr->truncation > RADM_TRUNCATION_WARN)
        fprintf(stderr,
                "radm bake: warning: %d bounces leave out %.1f%% of the indirect light "
                "(spectral radius %.3f); --bounces inf includes all of it at the same cost\n",
                tr->bounces, 100.0 * tr->truncation, tr->spectral_radius);

    if (json) {
        radm_asset asset;
        radm_error perr;
        memset(&perr, 0, sizeof perr);
        int parsed = radm_parse(res.file, res.file_size, &asset, &perr) == RADM_OK;
        radm_json j;
        char key[40], fourcc[5];
        radm_json_begin(&j, stdout);
        radm_json_kstring(&j, "input", in);
        radm_json_kstring(&j, "output", out);
        radm_json_kstring(&j, "radm", radm_path);
        radm_json_kuint(&j, "patches", res.n);
        radm_json_kuint(&j, "matrix_size", res.m);
        radm_json_kuint(&j, "channels", res.channels);
        if (tr->bounces == RADM_BOUNCES_INF) radm_json_kstring(&j, "bounces", "inf");
        else radm_json_kint(&j, "bounces", tr->bounces);
        radm_json_kstring(&j, "feed", (po.feed ? po.feed : RADM_FEED_DIRECT) == RADM_FEED_DIRECT ? "direct" : "emission");
        radm_json_knumber(&j, "voxel_size", res.bake.patches.voxel_size);
        radm_json_key(&j, "bytes");
        radm_json_object(&j);
        radm_json_kuint(&j, "total", res.file_size);
        if (parsed)
            for (uint32_t s = 0; s < asset.section_count; s++)
                radm_json_kuint(&j, radm_fourcc_string(asset.sections[s].type, fourcc), asset.sections[s].size);
        radm_json_knumber(&j, "per_entry", res.m ? (double)res.file_size / ((double)res.m * res.m) : 0.0);
        radm_json_kuint(&j, "float32_F", (uint64_t)4 * res.n * res.n);
        radm_json_object_end(&j);
        radm_json_key(&j, "seconds");
        radm_json_object(&j);
        radm_json_knumber(&j, "total", t_end - t_start);
        radm_json_knumber(&j, "load", t_load);
        for (int s = 0; s < res.bake.stage_count; s++)
            radm_json_knumber(&j, stage_key(res.bake.stages[s].name, key, sizeof key), res.bake.stages[s].seconds);
        radm_json_knumber(&j, "matrix", res.seconds_matrix);
        radm_json_knumber(&j, "order", res.seconds_order);
        radm_json_knumber(&j, "compress", res.seconds_compress);
        radm_json_knumber(&j, "verify", res.seconds_verify);
        radm_json_knumber(&j, "write", res.seconds_write + (t_end - t_write));
        radm_json_object_end(&j);
        radm_json_key(&j, "error");
        radm_json_object(&j);
        radm_json_knumber(&j, "transfer_rel_fro", res.error.transfer_rel_fro);
        radm_json_knumber(&j, "radiosity_rel_rms", res.error.radiosity_rel_rms);
        radm_json_knumber(&j, "radiosity_max_rel", res.error.radiosity_max_rel);
        radm_json_knumber(&j, "exact_rel_rms", res.error.exact_rel_rms);
        radm_json_knumber(&j, "exact_max_rel", res.error.exact_max_rel);
        radm_json_knumber(&j, "uncompressed_exact_rel_rms", res.error.uncompressed_exact_rel_rms);
        radm_json_object_end(&j);
        radm_json_knumber(&j, "spectral_radius", tr->spectral_radius);
        radm_json_knumber(&j, "truncation", tr->truncation);
        radm_json_key(&j, "form_factors");
        radm_json_object(&j);
        radm_json_knumber(&j, "rowsum_min", res.bake.ff.rowsum_min);
        radm_json_knumber(&j, "rowsum_mean", res.bake.ff.rowsum_mean);
        radm_json_knumber(&j, "rowsum_max", res.bake.ff.rowsum_max);
        radm_json_kuint(&j, "rays", res.bake.ff.rays);
        radm_json_object_end(&j);
        radm_json_key(&j, "compression");
        radm_json_object(&j);
        if (res.m) {
            radm_json_kstring(&j, "encoder", radm_bc1_encoder_name(res.comp.encoder));
            radm_json_kstring(&j, "split", res.comp.split == RADM_SPLIT_CLAMP ? "clamp" : "zero");
            radm_json_knumber(&j, "threshold", res.comp.threshold);
            radm_json_kuint(&j, "sparse_entries", res.comp.nnz);
            uint32_t present = 0, tiles = res.comp.tiles_per_side * res.comp.tiles_per_side;
            for (uint32_t t = 0; t < tiles; t++) present += res.comp.tile_present[t];
            radm_json_kuint(&j, "tiles", tiles);
            radm_json_kuint(&j, "tiles_present", present);
            radm_json_key(&j, "vmax");
            radm_json_array(&j);
            for (uint32_t c = 0; c < res.channels; c++) radm_json_number(&j, res.comp.vmax[c]);
            radm_json_array_end(&j);
            radm_json_key(&j, "log_range");
            radm_json_array(&j);
            for (uint32_t c = 0; c < res.channels; c++) radm_json_number(&j, res.comp.log_range[c]);
            radm_json_array_end(&j);
        }
        radm_json_kuint(&j, "emitter_columns", res.emitters);
        radm_json_object_end(&j);
        radm_json_end(&j);
    } else if (!quiet) {
        fprintf(stderr, "radm bake: %s -> %s + %s: %u patches (%u in the matrix), %u channel%s, %.3g s\n",
                in, out, radm_path, res.n, res.m, res.channels, res.channels == 1 ? "" : "s",
                t_end - t_start);
        fprintf(stderr, "  %zu bytes (%.3f per matrix entry); radiosity error %.3g%% RMS vs the "
                        "uncompressed transfer, %.3g%% vs the exact solution\n",
                res.file_size, res.m ? (double)res.file_size / ((double)res.m * res.m) : 0.0,
                100.0 * res.error.radiosity_rel_rms, 100.0 * res.error.exact_rel_rms);
    }
    radm_pipeline_result_free(&res);
    radm_scene_free(scene);
    return RADM_EXIT_OK;
}

const radm_command radm_cmd_bake = {"bake", "bake a glTF scene's radiosity transfer into a .radm", run};
