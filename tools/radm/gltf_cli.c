/* The glTF halves of `radm info` and `radm validate` (gltf_cli.h), on top of
 * the importer (radm_scene.h), the extension reader (radm_gltf_write.h),
 * SHA-256 and the container parser. */
#include "gltf_cli.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "json.h"
#include "radm/container.h"
#include "radm_gltf_write.h"
#include "radm_gltf_import.h"
#include "radm_sha256.h"

#define EXT_WHERE "/extensions/RADM_radiosity_transfer"

/* Emissive materials that at least one triangle uses: they light the scene
 * as area lights, so `lights` counts them with the punctual ones. */
static uint32_t emissive_in_use(const radm_scene *s)
{
    uint32_t n = 0;
    char *used = calloc(s->material_count ? s->material_count : 1, 1);
    if (!used) return 0;
    for (uint32_t t = 0; t < s->triangle_count; t++)
        if (s->material[t] < s->material_count) used[s->material[t]] = 1;
    for (uint32_t m = 0; m < s->material_count; m++) {
        const float *e = s->materials[m].emission;
        if (used[m] && (e[0] > 0 || e[1] > 0 || e[2] > 0)) n++;
    }
    free(used);
    return n;
}

/* What the referenced .radm looks like on disk: present, size, hash. */
typedef struct radm_ref_state {
    int present;
    uint64_t bytes;
    char sha256[65];
} radm_ref_state;

static void ref_state(const radm_gltf_transfer_info *info, const char *gltf, radm_ref_state *st)
{
    memset(st, 0, sizeof *st);
    uint8_t digest[32];
    if (info->buffer_view >= 0) {
        uint8_t *data = NULL;
        uint64_t size = 0;
        radm_error err = {0};
        if (radm_gltf_embedded_radm(gltf, &data, &size, &err) != RADM_OK) return;
        radm_sha256_digest(data, (size_t)size, digest);
        free(data);
        st->bytes = size;
    } else {
        radm_error err = {0};
        if (!info->radm_path[0] || radm_sha256_file(info->radm_path, digest, &st->bytes, &err) != RADM_OK) return;
    }
    st->present = 1;
    radm_sha256_hex(digest, st->sha256);
}

int radm_info_gltf(const char *path, int json)
{
    radm_scene_load_options opts = {0};
    opts.quiet = json;
    opts.warning = radm_cli_warning;
    opts.skip_textures = 1;
    radm_scene *s = NULL;
    radm_error err = {0};
    if (radm_scene_load(path, &opts, &s, &err) != RADM_OK) return radm_cli_report("info", &err);
    radm_gltf_transfer_info info;
    radm_gltf_check(path, &info, NULL, NULL);
    radm_ref_state st;
    if (info.present) ref_state(&info, path, &st);
    uint32_t emissive = emissive_in_use(s);
    if (json) {
        radm_json j;
        radm_json_begin(&j, stdout);
        radm_json_kstring(&j, "file", path);
        radm_json_kuint(&j, "triangles", s->triangle_count);
        radm_json_kuint(&j, "materials", s->material_count);
        radm_json_kuint(&j, "lights", (uint64_t)s->light_count + emissive);
        radm_json_kuint(&j, "punctual_lights", s->light_count);
        radm_json_kuint(&j, "emissive_materials", emissive);
        radm_json_kuint(&j, "cameras", s->camera_count);
        radm_json_key(&j, "bounds");
        radm_json_object(&j);
        radm_json_kvec3(&j, "min", s->bounds_min);
        radm_json_kvec3(&j, "max", s->bounds_max);
        radm_json_object_end(&j);
        radm_json_kuint(&j, "warnings", s->warning_count);
        radm_json_kuint(&j, "degenerate_triangles", s->degenerate_count);
        radm_json_kuint(&j, "skipped_primitives", s->skipped_primitive_count);
        radm_json_key(&j, "radm");
        if (!info.present) {
            radm_json_null(&j);
        } else {
            radm_json_object(&j);
            if (info.buffer_view >= 0)
                radm_json_kint(&j, "bufferView", info.buffer_view);
            else
                radm_json_kstring(&j, "uri", info.uri);
            radm_json_kuint(&j, "bytes", info.byte_length);
            radm_json_kstring(&j, "sha256", info.sha256);
            radm_json_kbool(&j, "present", st.present);
            radm_json_kbool(&j, "matches",
                            st.present && st.bytes == info.byte_length && strcmp(st.sha256, info.sha256) == 0);
            radm_json_kuint(&j, "patches", info.patch_count);
            radm_json_knumber(&j, "voxel_size", info.voxel_size);
            radm_json_kuint(&j, "nodes", info.node_count);
            radm_json_object_end(&j);
        }
        radm_json_end(&j);
    } else {
        printf("%s\n", path);
        printf("  triangles   %u (%u degenerate dropped, %u primitives skipped)\n", s->triangle_count,
               s->degenerate_count, s->skipped_primitive_count);
        printf("  materials   %u\n", s->material_count);
        printf("  lights      %u (%u punctual, %u emissive materials)\n", s->light_count + emissive, s->light_count,
               emissive);
        printf("  cameras     %u\n", s->camera_count);
        printf("  bounds      [%g %g %g] .. [%g %g %g] m\n", s->bounds_min[0], s->bounds_min[1], s->bounds_min[2],
               s->bounds_max[0], s->bounds_max[1], s->bounds_max[2]);
        if (info.present)
            printf("  radm        %s, %llu bytes, sha256 %s, %s\n",
                   info.buffer_view >= 0 ? "(embedded bufferView)" : info.uri, (unsigned long long)info.byte_length,
                   info.sha256,
                   !st.present ? "MISSING"
                   : (st.bytes == info.byte_length && strcmp(st.sha256, info.sha256) == 0)
                       ? "present"
                       : "present but does not match");
        else
            printf("  radm        none (not baked)\n");
    }
    radm_scene_free(s);
    return RADM_EXIT_OK;
}

typedef struct check_ctx {
    const char *path;
    radm_problem_fn report;
    void *user;
    int count;
} check_ctx;

static void on_json_problem(void *user, const char *where, const char *message)
{
    check_ctx *c = user;
    c->count++;
    if (c->report) c->report(c->user, c->path, where, message);
}

static void on_pair_problem(void *user, const char *file, const char *where, const char *message)
{
    check_ctx *c = user;
    c->count++;
    if (c->report) c->report(c->user, file, where, message);
}

int radm_validate_gltf(const char *path, radm_problem_fn report, void *user)
{
    check_ctx c = {path, report, user, 0};
    radm_gltf_transfer_info info;
    radm_gltf_check(path, &info, on_json_problem, &c);
    if (c.count == 0) {
        /* The schema rules hold: the importer's own checks (accessor ranges,
         * indices, node graph, images) come next. */
        radm_scene_load_options opts = {0};
        opts.quiet = 1;
        radm_scene *s = NULL;
        radm_error err = {0};
        if (radm_scene_load(path, &opts, &s, &err) != RADM_OK) on_pair_problem(&c, path, err.where, err.message);
        radm_scene_free(s);
    }
    if (!info.present || (info.buffer_view < 0 && !info.radm_path[0])) return c.count;
    radm_file_bytes bytes;
    uint8_t *embedded = NULL;
    radm_error err = {0};
    if (radm_gltf_read_radm(path, &info, &bytes, &embedded, &err) != RADM_OK)
        on_pair_problem(&c, err.file[0] ? err.file : path, err.where[0] ? err.where : EXT_WHERE "/uri", err.message);
    else
        radm_gltf_check_radm(path, &info, info.buffer_view >= 0 ? path : info.radm_path, bytes.data, bytes.size,
                             on_pair_problem, &c);
    radm_gltf_release_radm(&bytes, embedded);
    return c.count;
}
