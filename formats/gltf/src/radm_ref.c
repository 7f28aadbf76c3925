/* radm_ref.c: a baked glTF's .radm checked against its extension, one rule
 * for every reader (radm_gltf_write.h radm_gltf_check_radm and
 * radm_gltf_open_radm): `radm validate` reports every problem, render,
 * compare and view stop at the first. Before, only validate checked the
 * pair; render drew a .radm of another bake or a wrong sha256 with exit 0. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "radm/container.h"
#include "radm_gltf_write.h"
#include "radm_sha256.h"

#define EXT_WHERE "/extensions/RADM_radiosity_transfer"

typedef struct pair_ctx {
    radm_gltf_pair_fn report;
    void *user;
    int count;
} pair_ctx;

static void problem(pair_ctx *c, const char *file, const char *where, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
static void problem(pair_ctx *c, const char *file, const char *where, const char *fmt, ...)
{
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    c->count++;
    if (c->report) c->report(c->user, file, where, msg);
}

/* Truncating copy into a record's field (shorter than a path). */
static void copy_str(char *dst, size_t size, const char *src)
{
    size_t n = strlen(src);
    if (n >= size) n = size - 1;
    memcpy(dst, src, n);
    dst[n] = 0;
}

static int close_enough(double a, double b) { return fabs(a - b) <= 1e-6 * (fabs(a) > 1 ? fabs(a) : 1); }

int radm_gltf_check_radm(const char *gltf_path, const radm_gltf_transfer_info *info, const char *radm_name,
                         const uint8_t *data, uint64_t size, radm_gltf_pair_fn report, void *user)
{
    pair_ctx c = {report, user, 0};
    const char *w = info->buffer_view >= 0 ? EXT_WHERE "/bufferView" : EXT_WHERE "/uri";
    if (size != info->byte_length)
        problem(&c, gltf_path, EXT_WHERE "/byteLength", "byteLength is %llu but %s has %llu bytes",
                (unsigned long long)info->byte_length, radm_name, (unsigned long long)size);
    uint8_t digest[32];
    char hex[65];
    radm_sha256_digest(data, (size_t)size, digest);
    radm_sha256_hex(digest, hex);
    if (info->sha256[0] && strcmp(hex, info->sha256) != 0)
        problem(&c, gltf_path, EXT_WHERE "/sha256", "sha256 is %s but %s hashes to %s", info->sha256, radm_name, hex);
    radm_asset asset;
    radm_error err = {0};
    if (radm_parse(data, (size_t)size, &asset, &err) != RADM_OK) {
        problem(&c, radm_name, err.where[0] ? err.where : w, "not a valid .radm: %s", err.message);
        return c.count;
    }
    const radm_meta *m = &asset.meta;
    if (m->patch_count != info->patch_count)
        problem(&c, gltf_path, EXT_WHERE "/patchCount", "patchCount is %u but the .radm has %u patches",
                info->patch_count, m->patch_count);
    for (int k = 0; k < 3; k++) {
        char where[64];
        if (m->grid_dims[k] != info->grid_dims[k]) {
            snprintf(where, sizeof where, EXT_WHERE "/gridDims/%d", k);
            problem(&c, gltf_path, where, "gridDims[%d] is %u but the .radm says %u", k, info->grid_dims[k],
                    m->grid_dims[k]);
        }
        if (!close_enough(m->grid_origin[k], info->grid_origin[k])) {
            snprintf(where, sizeof where, EXT_WHERE "/gridOrigin/%d", k);
            problem(&c, gltf_path, where, "gridOrigin[%d] is %g but the .radm says %g", k, (double)info->grid_origin[k],
                    (double)m->grid_origin[k]);
        }
    }
    if (!close_enough(m->voxel_size, info->voxel_size))
        problem(&c, gltf_path, EXT_WHERE "/voxelSize", "voxelSize is %g but the .radm says %g",
                (double)info->voxel_size, (double)m->voxel_size);
    return c.count;
}

radm_result radm_gltf_read_radm(const char *gltf_path, const radm_gltf_transfer_info *info, radm_file_bytes *bytes,
                                uint8_t **embedded, radm_error *err)
{
    memset(bytes, 0, sizeof *bytes);
    *embedded = NULL;
    if (info->buffer_view >= 0) {
        uint64_t size = 0;
        radm_result r = radm_gltf_embedded_radm(gltf_path, embedded, &size, err);
        if (r != RADM_OK) return r;
        bytes->data = *embedded;
        bytes->size = (size_t)size;
        return RADM_OK;
    }
    /* the size first: a 3 GB file named where byteLength says 4416 was read whole */
    struct stat st;
    if (stat(info->radm_path, &st) != 0)
        return radm_error_set(err, RADM_ERROR_IO, gltf_path, EXT_WHERE "/uri", UINT64_MAX,
                              "the referenced .radm %s cannot be opened", info->radm_path);
    if (!S_ISREG(st.st_mode))
        return radm_error_set(err, RADM_ERROR_MALFORMED, gltf_path, EXT_WHERE "/uri", UINT64_MAX,
                              "the referenced .radm %s is not a regular file", info->radm_path);
    if ((uint64_t)st.st_size != info->byte_length)
        return radm_error_set(err, RADM_ERROR_MALFORMED, gltf_path, EXT_WHERE "/byteLength", UINT64_MAX,
                              "byteLength is %llu but %s has %llu bytes", (unsigned long long)info->byte_length,
                              info->radm_path, (unsigned long long)st.st_size);
    return radm_file_map(info->radm_path, bytes, err);
}

void radm_gltf_release_radm(radm_file_bytes *bytes, uint8_t *embedded)
{
    if (embedded)
        free(embedded); /* bytes views it */
    else
        radm_file_release(bytes);
}

typedef struct first_problem {
    radm_error *err;
    int seen;
} first_problem;

static void keep_first(void *user, const char *file, const char *where, const char *message)
{
    first_problem *f = user;
    if (f->seen++) return;
    radm_error_set(f->err, RADM_ERROR_SCENE, file, where, UINT64_MAX, "%s", message);
}

static void keep_first_json(void *user, const char *where, const char *message)
{
    first_problem *f = user;
    if (f->seen++) return;
    radm_error_set(f->err, RADM_ERROR_SCENE, "", where, UINT64_MAX, "%s", message);
}

radm_result radm_gltf_open_radm(const char *gltf_path, radm_gltf_transfer_info *info, radm_file_bytes *bytes,
                                uint8_t **embedded, radm_asset *asset, radm_error *err)
{
    memset(bytes, 0, sizeof *bytes);
    *embedded = NULL;
    radm_error local = {0};
    first_problem f = {err ? err : &local, 0};
    radm_gltf_check(gltf_path, info, keep_first_json, &f);
    if (f.seen) {
        copy_str(f.err->file, sizeof f.err->file, gltf_path);
        return RADM_ERROR_SCENE;
    }
    if (!info->present)
        return radm_error_set(err, RADM_ERROR_SCENE, gltf_path, "/extensions", UINT64_MAX,
                              "not a baked scene: no RADM_radiosity_transfer extension (run `radm bake` first)");
    radm_result r = radm_gltf_read_radm(gltf_path, info, bytes, embedded, err);
    if (r != RADM_OK) return r;
    const char *name = info->buffer_view >= 0 ? gltf_path : info->radm_path;
    radm_gltf_check_radm(gltf_path, info, name, bytes->data, bytes->size, keep_first, &f);
    if (!f.seen && (r = radm_parse(bytes->data, bytes->size, asset, err)) != RADM_OK && err && !err->file[0])
        copy_str(err->file, sizeof err->file, name);
    if (f.seen) r = RADM_ERROR_SCENE;
    if (r != RADM_OK) {
        radm_gltf_release_radm(bytes, *embedded);
        *embedded = NULL;
        memset(bytes, 0, sizeof *bytes);
    }
    return r;
}
