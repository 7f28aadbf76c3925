/* bench_direct.c: the direct-light helper's cost (radm_direct_compute, with
 * shadows) against the patch solve it feeds (radm_runtime_solve, one
 * thread), in one run on the same file: a sun, a point light at the grid's
 * centre, and both. Median of K frames each.
 *
 *     radm_bench_direct [--frames K] FILE.radm ...
 *
 * Not run by ctest (label-free benchmark; docs/BENCHMARKS.md). */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "radm/container.h"
#include "radm/runtime.h"
#include "radm_common.h"

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

int main(int argc, char **argv)
{
    int frames = 21;
    printf("| file | patches | grid | solve ms | sun ms | point ms | sun + point ms | (sun + point) / solve |\n");
    printf("| --- | ---: | --- | ---: | ---: | ---: | ---: | ---: |\n");
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--frames") == 0 && i + 1 < argc) {
            frames = atoi(argv[++i]);
            if (frames < 1) frames = 1;
            continue;
        }
        radm_file_bytes bytes;
        radm_asset asset;
        radm_error err;
        memset(&err, 0, sizeof err);
        if (radm_file_map(argv[i], &bytes, &err) != RADM_OK || radm_parse(bytes.data, bytes.size, &asset, &err)) {
            fprintf(stderr, "radm_bench_direct: %s: %s\n", argv[i], err.message);
            return 1;
        }
        const radm_meta *m = &asset.meta;
        radm_runtime *rt = NULL;
        radm_runtime_options ro = {.threads = 1};
        if (radm_runtime_create(&asset, &ro, &rt, &err) != RADM_OK) {
            fprintf(stderr, "radm_bench_direct: %s\n", err.message);
            return 1;
        }
        const uint32_t n = m->patch_count;
        float *direct = calloc((size_t)n * 3, sizeof(float)), *out = calloc((size_t)n * 3, sizeof(float));
        radm_light lights[2] = {
            {.type = RADM_LIGHT_DIRECTIONAL, .direction = {0.3f, -1.0f, 0.2f}, .color = {1, 1, 1}, .intensity = 3.0f},
            {.type = RADM_LIGHT_POINT, .color = {1, 0.9f, 0.8f}, .intensity = 50.0f}};
        for (int k = 0; k < 3; k++)
            lights[1].position[k] = m->grid_origin[k] + 0.5f * m->voxel_size * (float)m->grid_dims[k];
        /* the four cases in turn every frame, so a change in the machine's
         * load falls on all of them alike */
        double *t = malloc(sizeof(double) * (size_t)frames * 4), med[4];
        for (int f = 0; f < frames; f++)
            for (int c = 0; c < 4; c++) {
                const double t0 = radm_monotonic_seconds();
                radm_result r = RADM_OK;
                if (c == 0)
                    r = radm_runtime_solve(rt, direct, out, &err);
                else
                    r = radm_direct_light(rt, c == 2 ? &lights[1] : lights, c == 3 ? 2u : 1u, RADM_DIRECT_NO_EMISSIVE,
                                          direct, &err);
                t[(size_t)c * frames + f] = radm_monotonic_seconds() - t0;
                if (r != RADM_OK) {
                    fprintf(stderr, "radm_bench_direct: %s\n", err.message);
                    return 1;
                }
            }
        for (int c = 0; c < 4; c++) {
            qsort(t + (size_t)c * frames, (size_t)frames, sizeof *t, cmp_d);
            med[c] = t[(size_t)c * frames + frames / 2] * 1e3;
        }
        /* the helper's output, as bits: an optimisation must not change it */
        uint64_t hash = 1469598103934665603ull;
        if (radm_direct_light(rt, lights, 2, RADM_DIRECT_NO_EMISSIVE, direct, &err) == RADM_OK)
            for (size_t k = 0; k < (size_t)n * 3; k++) {
                uint32_t u;
                memcpy(&u, &direct[k], 4);
                hash = (hash ^ u) * 1099511628211ull;
            }
        fprintf(stderr, "radm_bench_direct: %s: output hash %016llx\n", argv[i], (unsigned long long)hash);
        const char *name = strrchr(argv[i], '/') ? strrchr(argv[i], '/') + 1 : argv[i];
        printf("| %s | %u | %u x %u x %u | %.3f | %.3f | %.3f | %.3f | %.2f |\n", name, n, m->grid_dims[0],
               m->grid_dims[1], m->grid_dims[2], med[0], med[1], med[2], med[3], med[3] / med[0]);
        free(t);
        free(direct);
        free(out);
        radm_runtime_destroy(rt);
        radm_file_release(&bytes);
    }
    return 0;
}
