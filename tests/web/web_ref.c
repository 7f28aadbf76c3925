/* radm_test_web_ref: what the C library computes, for the browser runtime's tests
 * (tests/web) to compare against, written as plain files.
 *
 *   radm_test_web_ref dump FILE.radm ENTRIES.f32
 *       radm_parse's verdict; for a file it accepts, every entry radm_decode_entry gives
 *       (storage order, index (r * M + c) * C + ch, float32 little-endian) into ENTRIES.f32
 *       and one JSON line on stdout with the header fields, the permutation and the section
 *       sizes the JavaScript reader must agree with. A rejected file: one line "rejected CODE
 *       WHERE: MESSAGE" on stdout, exit status 1.
 *   radm_test_web_ref light BAKED.gltf DIR
 *       the direct light `radm render` feeds the transfer under the scene's own lights
 *       (radm_baked_patch_light: albedo x the direct irradiance measured on the triangles) as
 *       DIR/direct.f32 (N x 3, patch order), and the CPU runtime's radiosity for it
 *       (radm_runtime_solve, B = E + D + T D) as DIR/radiosity.f32; a JSON line on stdout.
 *   radm_test_web_ref compare RENDER.exr DIRECT.exr SHOT.png EXPOSURE
 *       the browser's indirect light against `radm render`'s: the reference is RENDER - DIRECT
 *       (`radm render` and `radm render --direct-only` of the same view, linear), times
 *       EXPOSURE; the shot is the page's 8-bit sRGB screenshot, decoded to linear. Pixels where
 *       the reference reaches the PNG's white (1, clamped in the shot) or the direct-only image
 *       sees an emitter are left out and counted. One JSON line: rel_l1 (sum |shot - ref| over
 *       sum ref), rel_rms, mean_ratio (mean shot over mean ref), pixels, left_out. */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <math.h>

#include "radm/container.h"
#include "radm/runtime.h"
#include "radm_gltf_import.h"
#include "radm_image.h"
#include "radm_render.h"
#include "radm_scene.h"

static int write_floats(const char *path, const float *v, size_t count)
{
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(v, sizeof *v, count, f) != count || fclose(f) != 0) {
        fprintf(stderr, "radm_test_web_ref: cannot write %s\n", path);
        return 0;
    }
    return 1;
}

static int dump(const char *path, const char *out)
{
    radm_file_bytes fb;
    radm_error err;
    memset(&err, 0, sizeof err);
    if (radm_file_read(path, &fb, &err) != RADM_OK) {
        fprintf(stderr, "radm_test_web_ref: %s: %s\n", path, err.message);
        return 2;
    }
    radm_asset *a = calloc(1, sizeof *a);
    if (!a) return 2;
    if (radm_parse(fb.data, fb.size, a, &err) != RADM_OK) {
        printf("rejected %d %s: %s\n", (int)err.code, err.where, err.message);
        free(a);
        radm_file_release(&fb);
        return 1;
    }
    const radm_meta *m = &a->meta;
    const size_t M = m->matrix_size, C = m->channel_count, count = M * M * C;
    float *e = malloc((count ? count : 1) * sizeof *e);
    if (!e) return 2;
    for (size_t r = 0; r < M; r++)
        for (size_t c = 0; c < M; c++)
            for (size_t ch = 0; ch < C; ch++)
                e[(r * M + c) * C + ch] = radm_decode_entry(a, (uint32_t)r, (uint32_t)c, (uint32_t)ch);
    int ok = write_floats(out, e, count);
    free(e);
    printf(
        "{\"N\":%u,\"M\":%u,\"C\":%u,\"bounces\":%u,\"feed\":%u,\"transfer\":%u,\"bc1\":%u,\"tile\":%u,"
        "\"tiles\":%u,\"voxel\":%.9g,\"dims\":[%u,%u,%u],\"nnz\":%u,\"emitters\":%u,\"receivers\":%u,"
        "\"receiver_entries\":%u,\"stats\":%u,\"sections\":%u,\"perm\":[",
        m->patch_count, m->matrix_size, m->channel_count, m->bounces, (unsigned)m->feed, m->transfer,
        (unsigned)m->bc1_decoder, m->tile_size, a->tiles_x, (double)m->voxel_size, m->grid_dims[0], m->grid_dims[1],
        m->grid_dims[2], a->has_sparse ? a->sparse_nnz : 0, a->emitter_count, a->receiver_count, a->receiver_entries,
        a->stat_count, a->section_count);
    for (size_t s = 0; s < M; s++) printf("%s%u", s ? "," : "", a->perm[s]);
    printf("]}\n");
    free(a);
    radm_file_release(&fb);
    return ok ? 0 : 2;
}

static int light(const char *gltf, const char *dir)
{
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_scene_load_options lo = {.quiet = 1};
    radm_scene *scene = NULL;
    radm_baked *b = NULL;
    radm_runtime *rt = NULL;
    float *exitance = NULL, *irr = NULL, *direct = NULL, *rad = NULL;
    int status = 1;
    if (radm_scene_load(gltf, &lo, &scene, &err) != RADM_OK || radm_baked_open(gltf, &b, &err) != RADM_OK) goto done;
    const radm_asset *a = radm_baked_asset(b);
    const size_t n = a->meta.patch_count;
    exitance = malloc(n * 3 * sizeof *exitance);
    irr = malloc(n * 3 * sizeof *irr);
    direct = malloc(n * 3 * sizeof *direct);
    rad = malloc(n * 3 * sizeof *rad);
    if (!exitance || !irr || !direct || !rad) goto done;
    radm_render_options ro;
    memset(&ro, 0, sizeof ro);
    ro.camera = -1;
    ro.threads = 1;
    if (radm_baked_patch_light(b, scene, &ro, exitance, irr, &err) != RADM_OK) goto done;
    for (size_t p = 0; p < n; p++)
        for (int c = 0; c < 3; c++) direct[p * 3 + c] = a->patches[p].albedo[c] * irr[p * 3 + c];
    radm_runtime_options opts;
    memset(&opts, 0, sizeof opts);
    opts.threads = 1;
    if (radm_runtime_create(a, &opts, &rt, &err) != RADM_OK) goto done;
    if (radm_runtime_solve(rt, direct, rad, &err) != RADM_OK) goto done;
    char path[4096];
    snprintf(path, sizeof path, "%s/direct.f32", dir);
    if (!write_floats(path, direct, n * 3)) goto done;
    snprintf(path, sizeof path, "%s/radiosity.f32", dir);
    if (!write_floats(path, rad, n * 3)) goto done;
    double sum = 0;
    for (size_t i = 0; i < n * 3; i++) sum += rad[i];
    printf("{\"patches\":%zu,\"feed\":%u,\"mean_radiosity\":%.9g}\n", n, (unsigned)a->meta.feed, sum / (3.0 * n));
    status = 0;
done:
    if (status) fprintf(stderr, "radm_test_web_ref: %s: %s: %s\n", gltf, err.where, err.message);
    radm_runtime_destroy(rt);
    radm_baked_close(b);
    radm_scene_free(scene);
    free(exitance);
    free(irr);
    free(direct);
    free(rad);
    return status;
}

static int compare(const char *render, const char *direct, const char *shot, double exposure)
{
    radm_error err;
    memset(&err, 0, sizeof err);
    float *r = NULL, *d = NULL, *s = NULL;
    uint32_t w[3], h[3];
    int status = 1;
    if (radm_image_read(render, &r, &w[0], &h[0], &err) != RADM_OK ||
        radm_image_read(direct, &d, &w[1], &h[1], &err) != RADM_OK ||
        radm_image_read(shot, &s, &w[2], &h[2], &err) != RADM_OK) {
        fprintf(stderr, "radm_test_web_ref: %s: %s\n", err.file, err.message);
        goto done;
    }
    if (w[0] != w[1] || w[0] != w[2] || h[0] != h[1] || h[0] != h[2]) {
        fprintf(stderr, "radm_test_web_ref: sizes differ: %ux%u, %ux%u, %ux%u\n", w[0], h[0], w[1], h[1], w[2], h[2]);
        goto done;
    }
    double l1 = 0, sum = 0, sq = 0, sq_ref = 0, sum_shot = 0;
    size_t used = 0, left = 0;
    for (size_t i = 0; i < (size_t)w[0] * h[0]; i++) {
        double ref[3], got[3];
        int out = 0;
        for (int c = 0; c < 3; c++) {
            ref[c] = ((double)r[i * 3 + c] - d[i * 3 + c]) * exposure;
            got[c] = radm_srgb_decode(s[i * 3 + c]);
            if (ref[c] >= 1.0 || (double)d[i * 3 + c] * exposure >= 1.0) out = 1;
        }
        if (out) {
            left++;
            continue;
        }
        for (int c = 0; c < 3; c++) {
            l1 += fabs(got[c] - ref[c]);
            sum += ref[c];
            sq += (got[c] - ref[c]) * (got[c] - ref[c]);
            sq_ref += ref[c] * ref[c];
            sum_shot += got[c];
        }
        used++;
    }
    printf("{\"rel_l1\":%.6g,\"rel_rms\":%.6g,\"mean_ratio\":%.6g,\"pixels\":%zu,\"left_out\":%zu}\n",
           sum > 0 ? l1 / sum : INFINITY, sq_ref > 0 ? sqrt(sq / sq_ref) : INFINITY, sum > 0 ? sum_shot / sum : 0.0,
           used, left);
    status = used ? 0 : 1;
done:
    free(r);
    free(d);
    free(s);
    return status;
}

int main(int argc, char **argv)
{
    if (argc == 6 && strcmp(argv[1], "compare") == 0) return compare(argv[2], argv[3], argv[4], atof(argv[5]));
    if (argc == 4 && strcmp(argv[1], "dump") == 0) return dump(argv[2], argv[3]);
    if (argc == 4 && strcmp(argv[1], "light") == 0) return light(argv[2], argv[3]);
    fprintf(
        stderr,
        "usage: radm_test_web_ref dump FILE.radm ENTRIES.f32 | light BAKED.gltf DIR | compare RENDER.exr DIRECT.exr SHOT.png EXPOSURE\n");
    return 2;
}
