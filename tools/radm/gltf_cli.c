/* The glTF halves of `radm info` and `radm validate` (gltf_cli.h), on top of
 * the importer (radm/scene.h), the extension reader (radm/gltf_write.h),
 * SHA-256 and the container parser. */
#include "gltf_cli.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "json.h"
#include "radm/container.h"
#include "radm/gltf_write.h"
#include "radm/scene.h"
#include "radm/sha256.h"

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

static void problem(check_ctx *c, const char *file, const char *where, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
static void problem(check_ctx *c, const char *file, const char *where, const char *fmt, ...)
{
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    c->count++;
    if (c->report) c->report(c->user, file, where, msg);
}

static int close_enough(double a, double b) { return fabs(a - b) <= 1e-6 * (fabs(a) > 1 ? fabs(a) : 1); }

/* The .radm's header against what the extension says. */
static void check_radm_bytes(check_ctx *c, const radm_gltf_transfer_info *info, const char *radm_name,
                             const uint8_t *data, uint64_t size)
{
    const char *w = info->buffer_view >= 0 ? EXT_WHERE "/bufferView" : EXT_WHERE "/uri";
    if (size != info->byte_length)
        problem(c, c->path, EXT_WHERE "/byteLength", "byteLength is %llu but %s has %llu bytes",
                (unsigned long long)info->byte_length, radm_name, (unsigned long long)size);
    uint8_t digest[32];
    char hex[65];
    radm_sha256_digest(data, (size_t)size, digest);
    radm_sha256_hex(digest, hex);
    if (info->sha256[0] && strcmp(hex, info->sha256) != 0)
        problem(c, c->path, EXT_WHERE "/sha256", "sha256 is %s but %s hashes to %s", info->sha256, radm_name, hex);
    radm_asset asset;
    radm_error err = {0};
    if (radm_parse(data, (size_t)size, &asset, &err) != RADM_OK) {
        char line[700];
        radm_error_format(&err, line, sizeof line);
        problem(c, radm_name, err.where[0] ? err.where : w, "not a valid .radm: %s", err.message);
        return;
    }
    const radm_meta *m = &asset.meta;
    if (m->patch_count != info->patch_count)
        problem(c, c->path, EXT_WHERE "/patchCount", "patchCount is %u but the .radm has %u patches", info->patch_count,
                m->patch_count);
    for (int k = 0; k < 3; k++) {
        if (m->grid_dims[k] != info->grid_dims[k]) {
            char where[64];
            snprintf(where, sizeof where, EXT_WHERE "/gridDims/%d", k);
            problem(c, c->path, where, "gridDims[%d] is %u but the .radm says %u", k, info->grid_dims[k],
                    m->grid_dims[k]);
        }
        if (!close_enough(m->grid_origin[k], info->grid_origin[k])) {
            char where[64];
            snprintf(where, sizeof where, EXT_WHERE "/gridOrigin/%d", k);
            problem(c, c->path, where, "gridOrigin[%d] is %g but the .radm says %g", k, (double)info->grid_origin[k],
                    (double)m->grid_origin[k]);
        }
    }
    if (!close_enough(m->voxel_size, info->voxel_size))
        problem(c, c->path, EXT_WHERE "/voxelSize", "voxelSize is %g but the .radm says %g", (double)info->voxel_size,
                (double)m->voxel_size);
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
        if (radm_scene_load(path, &opts, &s, &err) != RADM_OK) problem(&c, path, err.where, "%s", err.message);
        radm_scene_free(s);
    }
    if (!info.present) return c.count;
    if (info.buffer_view >= 0) {
        uint8_t *data = NULL;
        uint64_t size = 0;
        radm_error err = {0};
        if (radm_gltf_embedded_radm(path, &data, &size, &err) != RADM_OK) {
            problem(&c, path, err.where[0] ? err.where : EXT_WHERE "/bufferView", "%s", err.message);
        } else {
            /* radm_parse wants 8-byte aligned data: malloc gives that. */
            check_radm_bytes(&c, &info, path, data, size);
        }
        free(data);
    } else if (info.radm_path[0]) {
        radm_file_bytes bytes = {0};
        radm_error err = {0};
        if (radm_file_read(info.radm_path, &bytes, &err) != RADM_OK)
            problem(&c, path, EXT_WHERE "/uri", "the referenced .radm %s cannot be read: %s", info.radm_path,
                    err.message);
        else
            check_radm_bytes(&c, &info, info.radm_path, bytes.data, bytes.size);
        radm_file_unmap(&bytes);
    }
    return c.count;
}
