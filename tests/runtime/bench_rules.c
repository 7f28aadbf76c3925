/* bench_rules.c: what a GPU whose BC1 rule is not the file's does to a frame.
 * For each .radm given (each encoded for its own rule), the CPU runtime's
 * frame under the scene's lights (radm_direct_light) is computed once as the
 * file says and once with the dense codes decoded by each other rule (the
 * asset's rule swapped), and the indirect light of the two is compared:
 * relative RMS over all patches and channels, and the worst patch relative
 * to the mean. A driver rule = the file's rule gives exactly 0.
 *
 *     radm_bench_rules [--check] FILE.radm ...
 *
 * --check: exit 1 unless the file's own rule gives 0 and every other gives
 * more than 0 (the ctest run on the fixture). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "radm/bc1.h"
#include "radm/container.h"
#include "radm/runtime.h"

static int frame(const radm_asset *a, const float *direct, float *out)
{
    radm_runtime *rt = NULL;
    radm_error err = {0};
    if (radm_runtime_create(a, NULL, &rt, &err) != RADM_OK || radm_runtime_transfer(rt, direct, out, &err) != RADM_OK) {
        fprintf(stderr, "radm_bench_rules: %s\n", err.message);
        radm_runtime_destroy(rt);
        return 0;
    }
    radm_runtime_destroy(rt);
    return 1;
}

int main(int argc, char **argv)
{
    int check = 0, bad = 0, files = 0;
    printf("| file rule | driver rule | indirect RMS | worst patch |\n| --- | --- | ---: | ---: |\n");
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--check") == 0) {
            check = 1;
            continue;
        }
        radm_file_bytes bytes;
        radm_asset asset;
        radm_error err = {0};
        if (radm_file_map(argv[i], &bytes, &err) != RADM_OK ||
            radm_parse(bytes.data, bytes.size, &asset, &err) != RADM_OK) {
            fprintf(stderr, "radm_bench_rules: %s: %s\n", argv[i], err.message);
            return 1;
        }
        files++;
        const uint32_t n = asset.meta.patch_count;
        float *direct = calloc((size_t)n * 3, sizeof(float)), *want = calloc((size_t)n * 3, sizeof(float)),
              *got = calloc((size_t)n * 3, sizeof(float));
        /* a light from above the scene's box: a directional sun, no shadows
         * (the comparison is of the matrix, not of the light) */
        radm_runtime *rt = NULL;
        radm_light sun = {
            .type = RADM_LIGHT_DIRECTIONAL, .direction = {0.3f, -1.0f, 0.2f}, .color = {1, 1, 1}, .intensity = 1.0f};
        if (!direct || !want || !got || radm_runtime_create(&asset, NULL, &rt, &err) != RADM_OK ||
            radm_direct_light(rt, &sun, 1, RADM_DIRECT_NO_SHADOWS | RADM_DIRECT_NO_EMISSIVE, direct, &err) != RADM_OK) {
            fprintf(stderr, "radm_bench_rules: %s: %s\n", argv[i], err.message);
            return 1;
        }
        radm_runtime_destroy(rt);
        const uint32_t file_rule = asset.meta.bc1_decoder;
        if (!frame(&asset, direct, want)) return 1;
        double ref2 = 0.0, mean = 0.0;
        for (size_t k = 0; k < (size_t)n * 3; k++) {
            ref2 += (double)want[k] * want[k];
            mean += fabs(want[k]);
        }
        mean /= (double)n * 3;
        for (uint32_t rule = RADM_BC1_DECODER_D3D10; rule < RADM_BC1_DECODER_MAX_ENUM; rule++) {
            radm_asset other = asset;
            other.meta.bc1_decoder = rule;
            if (!frame(&other, direct, got)) return 1;
            double e2 = 0.0, worst = 0.0;
            for (uint32_t p = 0; p < n; p++) {
                double pe = 0.0;
                for (int c = 0; c < 3; c++) {
                    double d = (double)got[(size_t)p * 3 + c] - want[(size_t)p * 3 + c];
                    e2 += d * d;
                    pe = fmax(pe, fabs(d));
                }
                worst = fmax(worst, pe);
            }
            const double rms = ref2 > 0 ? sqrt(e2 / ref2) : 0.0, wr = mean > 0 ? worst / mean : 0.0;
            printf("| %s | %s | %.3f%% | %.2f%% |\n", radm_bc1_decoder_name((int)file_rule),
                   radm_bc1_decoder_name((int)rule), 100.0 * rms, 100.0 * wr);
            if (rule == file_rule ? rms != 0.0 : !(rms > 0.0)) bad = 1;
        }
        free(direct);
        free(want);
        free(got);
        radm_file_release(&bytes);
    }
    if (!files) {
        fprintf(stderr, "usage: radm_bench_rules [--check] FILE.radm ...\n");
        return 2;
    }
    return check && bad ? 1 : 0;
}
