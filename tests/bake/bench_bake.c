/* bench_bake: time and peak memory per bake stage on the in-memory Cornell
 * box (not a ctest test; docs/BENCHMARKS.md "Bake" runs it).
 *
 *   bench_bake [--patches N] [--bounces N|inf] [--threads N] [--precision 32|64] [--reference]
 *
 * One bake per process, so the peak RSS (getrusage) belongs to that N. With
 * --reference the float64 exact solution of the same patch model is solved
 * too (not timed as a bake stage) and the radiosity error of D + T D against
 * it is printed: every time comes with the error it buys. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "radm_bake.h"
#include "radm_reference.h"
#include "scenes.h"
#include "radm_common.h"

int main(int argc, char **argv)
{
    radm_bake_options o = {0};
    o.target_patches = 1024;
    int reference = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--patches") && i + 1 < argc)
            o.target_patches = (uint32_t)atoi(argv[++i]);
        else if (!strcmp(argv[i], "--bounces") && i + 1 < argc) {
            i++;
            o.bounces = !strcmp(argv[i], "inf") ? RADM_BOUNCES_INFINITE : (uint32_t)atoi(argv[i]);
        } else if (!strcmp(argv[i], "--threads") && i + 1 < argc)
            o.threads = (uint32_t)atoi(argv[++i]);
        else if (!strcmp(argv[i], "--precision") && i + 1 < argc)
            o.precision = atoi(argv[++i]) == 64 ? RADM_PRECISION_FLOAT64 : RADM_PRECISION_FLOAT32;
        else if (!strcmp(argv[i], "--reference"))
            reference = 1;
        else {
            fprintf(stderr,
                    "usage: bench_bake [--patches N] [--bounces N|inf] [--threads N] "
                    "[--precision 32|64] [--reference]\n");
            return 2;
        }
    }
    radm_scene *s = ts_cornell(1e-3);
    radm_bake_result r;
    radm_error err = {0};
    radm_result rc = radm_bake_run(s, &o, &r, &err);
    if (rc) {
        fprintf(stderr, "bench_bake: %s: %s\n", radm_result_string(rc), err.message);
        return 3;
    }
    uint32_t n = r.patches.count;
    printf("N=%u voxel=%.4f m channels=%d bounces=%s(%u) threads=%u precision=%s\n", n, r.patches.voxel_size,
           r.transfer.channels, o.bounces == RADM_BOUNCES_INFINITE ? "inf" : "finite", r.transfer.bounces,
           radm_threads_resolve(o.threads), o.precision == RADM_PRECISION_FLOAT64 ? "float64" : "float32");
    for (int k = 0; k < r.stage_count; k++)
        printf("  %-13s %8.3f s wall %8.3f s cpu   peak RSS %7.1f MiB\n", r.stages[k].name, r.stages[k].seconds,
               r.stages[k].cpu_seconds, (double)r.stages[k].peak_rss / 1048576.0);
    printf("  %-13s %8.3f s   (guard estimate %.1f MiB)\n", "total", r.seconds_total,
           (double)r.bytes_needed / 1048576.0);
    printf("  F row sums min %.4f mean %.4f max %.4f, rows clamped %u, rays %llu\n", r.ff.rowsum_min, r.ff.rowsum_mean,
           r.ff.rowsum_max, r.ff.rows_clamped, (unsigned long long)r.ff.rays);
    printf("  spectral radius %.4f, truncation %.4f%s\n", r.transfer.spectral_radius, r.transfer.truncation,
           r.transfer.truncation_estimated ? " (extrapolated)" : "");
    if (reference) {
        double *D = malloc(sizeof(double) * 3 * n), *B = malloc(sizeof(double) * 3 * n),
               *Bref = malloc(sizeof(double) * 3 * n);
        float *Df = malloc(sizeof(float) * 3 * n);
        for (uint32_t i = 0; i < n; i++)
            for (int c = 0; c < 3; c++) Df[3 * i + c] = (float)(D[3 * i + c] = r.patches.patches[i].emission[c]);
        struct timespec t0, t1;
        clock_gettime(CLOCK_MONOTONIC, &t0);
        rc = radm_reference_solve(r.F, &r.patches, D, Bref, &err);
        clock_gettime(CLOCK_MONOTONIC, &t1);
        if (rc) {
            fprintf(stderr, "bench_bake: reference: %s\n", err.message);
            return 3;
        }
        radm_transfer_apply(&r.transfer, Df, B);
        double num = 0, den = 0, inum = 0, iden = 0;
        for (uint32_t k = 0; k < 3 * n; k++) {
            num += (B[k] - Bref[k]) * (B[k] - Bref[k]);
            den += Bref[k] * Bref[k];
            double ib = B[k] - D[k], ir = Bref[k] - D[k];
            inum += (ib - ir) * (ib - ir);
            iden += ir * ir;
        }
        printf("  reference (float64 LU) %.3f s; radiosity rel RMS vs reference %.3e (indirect only %.3e)\n",
               (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec), sqrt(num / den),
               sqrt(inum / iden));
        free(D);
        free(B);
        free(Bref);
        free(Df);
    }
    radm_bake_result_free(&r);
    ts_free(s);
    return 0;
}
