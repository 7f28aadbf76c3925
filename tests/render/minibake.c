/* minibake.c: `radm_test_minibake IN.gltf OUT.gltf [PATCHES]`: bakes IN with
 * the libraries (minibake_core.c), writes OUT-stem.radm (feed direct, with
 * the emitter columns) and OUT referencing it. A test fixture for the
 * renderer, independent of `radm bake`. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "minibake.h"
#include "radm/container.h"
#include "radm/gltf_write.h"
#include "radm/sha256.h"
#include "radm/scene.h"

static int fail(const radm_error *err)
{
    char buf[1024];
    fprintf(stderr, "minibake: %s\n", radm_error_format(err, buf, sizeof buf));
    return 1;
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: radm_test_minibake IN.gltf OUT.gltf [PATCHES]\n");
        return 2;
    }
    uint32_t target = argc > 3 ? (uint32_t)strtoul(argv[3], NULL, 10) : 600;
    radm_error err;
    memset(&err, 0, sizeof err);
    mb_result b;
    /* The compressor can leave non-black padding texels when M is not a
     * multiple of 4, which the writer rightly refuses: try nearby patch
     * targets until M is one (a workaround for this fixture only). */
    for (int attempt = 0;; attempt++) {
        if (mb_bake(argv[1], target, &b, &err) != RADM_OK)
            return fail(&err);
        if (b.n % 4 == 0 || attempt == 12)
            break;
        mb_free(&b);
        target += 4;
    }
    const uint32_t n = b.n;
    radm_patch *P = calloc(n, sizeof *P);
    for (uint32_t i = 0; i < n; i++) {
        memcpy(P[i].voxel, b.patches[i].voxel, sizeof P[i].voxel);
        P[i].axis = (uint8_t)b.patches[i].axis;
        memcpy(P[i].albedo, b.patches[i].albedo, sizeof P[i].albedo);
        memcpy(P[i].emission, b.patches[i].emission, sizeof P[i].emission);
        memcpy(P[i].point, b.patches[i].point, sizeof P[i].point);
        P[i].part = (uint8_t)b.patches[i].part;
        P[i].area = b.patches[i].area;
        P[i].flags = RADM_PATCH_IN_MATRIX;
        if (P[i].emission[0] > 0 || P[i].emission[1] > 0 || P[i].emission[2] > 0)
            P[i].flags |= RADM_PATCH_EMITTER;
    }
    /* Emitter columns in storage order: F[receiver][emitter]. */
    uint32_t *eidx = malloc(sizeof(uint32_t) * n), ne = 0;
    for (uint32_t s = 0; s < n; s++)
        if (P[b.perm[s]].flags & RADM_PATCH_EMITTER)
            eidx[ne++] = s;
    float *eff = malloc(sizeof(float) * (size_t)(ne ? ne : 1) * n);
    for (uint32_t e = 0; e < ne; e++)
        for (uint32_t s = 0; s < n; s++)
            eff[(size_t)e * n + s] = b.F[(size_t)b.perm[s] * n + b.perm[eidx[e]]];

    radm_write_desc d;
    memset(&d, 0, sizeof d);
    d.meta.patch_count = n;
    d.meta.matrix_size = n;
    d.meta.channel_count = b.channels;
    d.meta.bounces = 3;
    d.meta.feed = RADM_FEED_DIRECT;
    d.meta.split = b.split;
    d.meta.dense_codec = RADM_CODEC_BC1;
    d.meta.bc1_decoder = b.decoder;
    d.meta.tile_size = b.tile_size;
    d.meta.voxel_size = (float)b.voxel_size;
    for (int k = 0; k < 3; k++) {
        d.meta.grid_origin[k] = (float)b.origin[k];
        d.meta.grid_dims[k] = b.dims[k];
        d.meta.bounds_min[k] = b.bounds_min[k];
        d.meta.bounds_max[k] = b.bounds_max[k];
    }
    for (uint32_t c = 0; c < b.channels; c++) {
        d.meta.channel[c].vmax = b.vmax[c];
        d.meta.channel[c].log_range = b.log_range[c];
        d.meta.channel[c].threshold = b.threshold;
    }
    d.patches = P;
    d.perm = b.perm;
    d.tile_blocks = b.tile_blocks;
    if (b.nnz) {
        d.sparse_row_start = b.row_start;
        d.sparse_col = b.col;
        d.sparse_value = b.value;
    }
    d.emitter_count = ne;
    d.emitter_index = eidx;
    d.emitter_ff = eff;

    /* OUT-stem.radm beside OUT. */
    char radm_path[1024], uri[1024];
    const char *out = argv[2];
    size_t len = strlen(out);
    const char *dot = strrchr(out, '.');
    size_t stem = dot ? (size_t)(dot - out) : len;
    snprintf(radm_path, sizeof radm_path, "%.*s.radm", (int)stem, out);
    const char *slash = strrchr(radm_path, '/');
    snprintf(uri, sizeof uri, "%s", slash ? slash + 1 : radm_path);
    if (radm_write_file(radm_path, &d, &err) != RADM_OK)
        return fail(&err);

    radm_gltf_transfer_ref ref;
    memset(&ref, 0, sizeof ref);
    ref.uri = uri;
    if (radm_sha256_file(radm_path, ref.sha256, &ref.byte_length, &err) != RADM_OK)
        return fail(&err);
    memcpy(ref.grid_origin, d.meta.grid_origin, sizeof ref.grid_origin);
    ref.voxel_size = d.meta.voxel_size;
    memcpy(ref.grid_dims, d.meta.grid_dims, sizeof ref.grid_dims);
    ref.patch_count = n;
    /* Every node with triangles took part. */
    radm_scene *scene = NULL;
    radm_scene_load_options lo = {1, 1};
    if (radm_scene_load(argv[1], &lo, &scene, &err) != RADM_OK)
        return fail(&err);
    uint32_t *nodes = malloc(sizeof(uint32_t) * (scene->triangle_count + 1)), nn = 0;
    for (uint32_t t = 0; t < scene->triangle_count; t++) {
        int seen = 0;
        for (uint32_t q = 0; q < nn && !seen; q++)
            seen = nodes[q] == scene->node[t];
        if (!seen)
            nodes[nn++] = scene->node[t];
    }
    ref.nodes = nodes;
    ref.node_count = nn;
    if (radm_gltf_write_baked(argv[1], out, &ref, &err) != RADM_OK)
        return fail(&err);
    printf("%u patches, %u emitters, %u sparse, %s\n", n, ne, b.nnz, radm_path);
    radm_scene_free(scene);
    free(nodes);
    free(P);
    free(eidx);
    free(eff);
    mb_free(&b);
    return 0;
}
