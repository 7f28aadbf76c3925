/* radm info FILE: what a pipeline engineer wants to see of a .radm (header,
 * sections, sizes, the encoding parameters, bytes per matrix entry), or, for
 * a .gltf/.glb, what the importer sees (gltf_cli.h). */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "json.h"
#include "radm/bc1.h"
#include "radm/container.h"
#ifdef RADM_HAVE_GLTF_CLI
#include "cli_scene.h"
#include "gltf_cli.h"
#endif

static const char usage[] = "radm info [--json] FILE";

static const char *feed_name(uint32_t f)
{
    return f == RADM_FEED_EMISSION ? "emission" : f == RADM_FEED_DIRECT ? "direct" : "invalid";
}

static const char *split_name(uint32_t s)
{
    return s == RADM_SPLIT_ZERO ? "zero" : s == RADM_SPLIT_CLAMP ? "clamp" : "invalid";
}

static uint32_t present_tiles(const radm_asset *a)
{
    uint32_t n = 0;
    for (uint64_t t = 0; t < (uint64_t)a->tiles_x * a->tiles_y; t++)
        if (a->tiles[t].flags & RADM_TILE_PRESENT) n++;
    return n;
}

static uint64_t section_bytes(const radm_asset *a, uint32_t type)
{
    const radm_section_info *s = radm_find_section(a, type);
    return s ? s->size : 0;
}

static void print_json(const char *path, const radm_asset *a)
{
    const radm_meta *m = &a->meta;
    double entries = (double)m->matrix_size * m->matrix_size;
    uint64_t dense = section_bytes(a, RADM_SECTION_DENS);
    uint64_t sparse = section_bytes(a, RADM_SECTION_SPRS);
    radm_json j;
    radm_json_begin(&j, stdout);
    radm_json_kstring(&j, "file", path);
    radm_json_kuint(&j, "version", a->version);
    radm_json_kuint(&j, "file_bytes", a->size);
    radm_json_kuint(&j, "patches", m->patch_count);
    radm_json_kuint(&j, "matrix_size", m->matrix_size);
    radm_json_kuint(&j, "channels", m->channel_count);
    if (m->bounces == RADM_BOUNCES_INFINITE)
        radm_json_kstring(&j, "bounces", "inf");
    else
        radm_json_kuint(&j, "bounces", m->bounces);
    radm_json_kstring(&j, "feed", feed_name(m->feed));
    radm_json_kstring(&j, "split", split_name(m->split));
    radm_json_kstring(&j, "dense_codec", "bc1");
    radm_json_kstring(&j, "bc1_decoder", radm_bc1_decoder_name((int)m->bc1_decoder));
    radm_json_kuint(&j, "tile_size", m->tile_size);
    radm_json_key(&j, "tiles");
    radm_json_object(&j);
    radm_json_kuint(&j, "x", a->tiles_x);
    radm_json_kuint(&j, "y", a->tiles_y);
    radm_json_kuint(&j, "present", present_tiles(a));
    radm_json_object_end(&j);
    radm_json_knumber(&j, "voxel_size", m->voxel_size);
    radm_json_kvec3(&j, "grid_origin", m->grid_origin);
    radm_json_key(&j, "grid_dims");
    radm_json_array(&j);
    for (int i = 0; i < 3; i++) radm_json_uint(&j, m->grid_dims[i]);
    radm_json_array_end(&j);
    radm_json_key(&j, "bounds");
    radm_json_object(&j);
    radm_json_kvec3(&j, "min", m->bounds_min);
    radm_json_kvec3(&j, "max", m->bounds_max);
    radm_json_object_end(&j);
    radm_json_key(&j, "channel_params");
    radm_json_array(&j);
    for (uint32_t c = 0; c < m->channel_count; c++) {
        radm_json_object(&j);
        radm_json_knumber(&j, "vmax", m->channel[c].vmax);
        radm_json_knumber(&j, "log_range", m->channel[c].log_range);
        radm_json_knumber(&j, "threshold", m->channel[c].threshold);
        radm_json_object_end(&j);
    }
    radm_json_array_end(&j);
    radm_json_kuint(&j, "sparse_nnz", a->sparse_nnz);
    radm_json_kuint(&j, "emitters", a->emitter_count);
    radm_json_kuint(&j, "receivers", a->receiver_count);
    radm_json_kuint(&j, "receiver_subdiv", a->receiver_subdiv);
    radm_json_kuint(&j, "receiver_entries", a->receiver_entries);
    radm_json_key(&j, "bytes_per_entry");
    radm_json_object(&j);
    radm_json_knumber(&j, "dense", entries > 0 ? (double)dense / entries : 0);
    radm_json_knumber(&j, "sparse", entries > 0 ? (double)sparse / entries : 0);
    radm_json_knumber(&j, "file", entries > 0 ? (double)a->size / entries : 0);
    radm_json_object_end(&j);
    radm_json_key(&j, "sections");
    radm_json_array(&j);
    for (uint32_t i = 0; i < a->section_count; i++) {
        char name[5];
        radm_json_object(&j);
        radm_json_kstring(&j, "name", radm_fourcc_string(a->sections[i].type, name));
        radm_json_kuint(&j, "offset", a->sections[i].offset);
        radm_json_kuint(&j, "bytes", a->sections[i].size);
        radm_json_kbool(&j, "required", a->sections[i].flags & RADM_SECTION_FLAG_REQUIRED);
        char crc[9];
        snprintf(crc, sizeof crc, "%08x", a->sections[i].crc);
        radm_json_kstring(&j, "crc32", crc);
        radm_json_object_end(&j);
    }
    radm_json_array_end(&j);
    if (a->has_provenance) {
        char tool[512], opts[2048], hash[65];
        snprintf(tool, sizeof tool, "%.*s", (int)(a->tool_version_len < 511 ? a->tool_version_len : 511),
                 a->tool_version);
        snprintf(opts, sizeof opts, "%.*s", (int)(a->options_len < 2047 ? a->options_len : 2047), a->options);
        for (int i = 0; i < 32; i++) snprintf(hash + 2 * i, 3, "%02x", a->scene_hash[i]);
        radm_json_key(&j, "provenance");
        radm_json_object(&j);
        radm_json_kstring(&j, "tool_version", tool);
        radm_json_kstring(&j, "options", opts);
        radm_json_kstring(&j, "scene_hash", hash);
        radm_json_object_end(&j);
    }
    if (a->stat_count) {
        radm_json_key(&j, "stats");
        radm_json_object(&j);
        for (uint32_t i = 0; i < a->stat_count; i++) radm_json_knumber(&j, a->stats[i].name, a->stats[i].value);
        radm_json_object_end(&j);
    }
    radm_json_end(&j);
}

static void print_text(const char *path, const radm_asset *a)
{
    const radm_meta *m = &a->meta;
    double entries = (double)m->matrix_size * m->matrix_size;
    printf("%s: .radm version %u, %llu bytes\n", path, a->version, (unsigned long long)a->size);
    printf("  patches N        %u (matrix M %u: %u patches neither send nor receive)\n", m->patch_count, m->matrix_size,
           m->patch_count - m->matrix_size);
    printf("  channels         %u%s\n", m->channel_count, m->channel_count == 1 ? " (grey)" : " (RGB)");
    if (m->bounces == RADM_BOUNCES_INFINITE)
        printf("  bounces          infinite ((I - M)^-1 - I)\n");
    else
        printf("  bounces          %u\n", m->bounces);
    printf("  feed             %s (%s)\n", feed_name(m->feed),
           m->feed == RADM_FEED_DIRECT ? "B = E + D + T D, D = albedo * direct light" : "B = D + T D, D = emission");
    printf("  split            %s\n", split_name(m->split));
    printf("  dense            BC1, decoder rule %s, tiles %ux%u of %u texels (%u present)\n",
           radm_bc1_decoder_name((int)m->bc1_decoder), a->tiles_x, a->tiles_y, m->tile_size, present_tiles(a));
    for (uint32_t c = 0; c < m->channel_count; c++)
        printf("  channel %u        vmax %.6g, log range %.6g, threshold %.6g\n", c, (double)m->channel[c].vmax,
               (double)m->channel[c].log_range, (double)m->channel[c].threshold);
    printf("  sparse           %u entries above threshold\n", a->sparse_nnz);
    printf("  emitters         %u columns\n", a->emitter_count);
    if (a->receiver_count)
        printf("  receivers        %u at 1/%u voxel, %u weights (%.1f each), %u rays each\n", a->receiver_count,
               a->receiver_subdiv, a->receiver_entries, (double)a->receiver_entries / a->receiver_count,
               a->receiver_rays);
    printf("  grid             origin (%g, %g, %g) m, %u x %u x %u voxels of %g m\n", (double)m->grid_origin[0],
           (double)m->grid_origin[1], (double)m->grid_origin[2], m->grid_dims[0], m->grid_dims[1], m->grid_dims[2],
           (double)m->voxel_size);
    printf("  bounds           (%g, %g, %g) .. (%g, %g, %g) m\n", (double)m->bounds_min[0], (double)m->bounds_min[1],
           (double)m->bounds_min[2], (double)m->bounds_max[0], (double)m->bounds_max[1], (double)m->bounds_max[2]);
    if (entries > 0)
        printf("  bytes per entry  dense %.4f, sparse %.4f, whole file %.4f (all channels)\n",
               (double)section_bytes(a, RADM_SECTION_DENS) / entries,
               (double)section_bytes(a, RADM_SECTION_SPRS) / entries, (double)a->size / entries);
    printf("  sections:\n");
    for (uint32_t i = 0; i < a->section_count; i++) {
        char name[5];
        printf("    %s  offset %10llu  bytes %10llu  crc32 %08x%s\n", radm_fourcc_string(a->sections[i].type, name),
               (unsigned long long)a->sections[i].offset, (unsigned long long)a->sections[i].size, a->sections[i].crc,
               a->sections[i].flags & 1 ? "  required" : "");
    }
    if (a->has_provenance)
        printf("  provenance       %.*s; options: %.*s\n", (int)a->tool_version_len, a->tool_version,
               (int)a->options_len, a->options);
    for (uint32_t i = 0; i < a->stat_count; i++)
        printf("  stat             %s = %.6g\n", a->stats[i].name, a->stats[i].value);
}

static const char help[] =
    "For a .radm: header, sections (offset, bytes, checksum), patch and matrix size,\n"
    "channels, bounces, feed, the encoding parameters and bytes per matrix entry.\n"
    "For a .gltf/.glb: what the importer sees and the .radm it references.\n\n"
    "  --json    one JSON object on stdout (keys: patches, channels, bounces,\n"
    "            file_bytes, sections [{name, offset, bytes}], ...)\n\n"
    "exit status: 0 shown, 1 the file is rejected, 2 usage error\n";

static int run(int argc, char **argv)
{
    int json = 0;
    const char *path = NULL;
    const radm_cli_option options[] = {{"--json", .flag = &json}};
    radm_cli_input input = {0};
    const radm_cli_spec spec = {.cmd = "info",
                                .usage = usage,
                                .help = help,
                                .options = options,
                                .option_count = RADM_CLI_COUNT(options),
                                .input = &input,
                                .operand = &path,
                                .operand_name = "FILE"};
    int status = radm_cli_parse(&spec, argc, argv);
    if (status != RADM_EXIT_OK) return status == RADM_CLI_HELP ? RADM_EXIT_OK : status;
#ifdef RADM_HAVE_GLTF_CLI
    status = radm_cli_apply_input("info", &input);
    if (status != RADM_EXIT_OK) return status;
#endif
    if (radm_cli_has_ext(path, ".gltf") || radm_cli_has_ext(path, ".glb")) {
#ifdef RADM_HAVE_GLTF_CLI
        return radm_info_gltf(path, json);
#else
        radm_cli_errorf("info", "%s: glTF support not built into this radm", path);
        return RADM_EXIT_REJECTED;
#endif
    }
    radm_file_bytes fb;
    radm_error err = {0};
    if (radm_file_map(path, &fb, &err) != RADM_OK) return radm_cli_report("info", &err);
    radm_asset a;
    if (radm_parse(fb.data, fb.size, &a, &err) != RADM_OK) {
        snprintf(err.file, sizeof err.file, "%s", path);
        status = radm_cli_report("info", &err);
        radm_file_release(&fb);
        return status;
    }
    if (json)
        print_json(path, &a);
    else
        print_text(path, &a);
    radm_file_release(&fb);
    return RADM_EXIT_OK;
}

const radm_command radm_cmd_info = {"info", "header, sections, sizes and parameters of a .radm (or a glTF scene)", run};
