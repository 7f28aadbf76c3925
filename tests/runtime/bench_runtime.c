/* bench_runtime.c: per-frame time and memory of the CPU runtime against the
 * classical solver (float32 F, three Jacobi bounces B <- D + rho F B with
 * OpenBLAS sgemm on F x [N x 3], the solver of tools/report), in the same run, on synthetic .radm
 * files with the real layout (random BC1 blocks, tiles, sparse part,
 * permutation: see synth.h).
 *
 *     radm_bench_runtime [--threads T] [--frames K] [--absent F] [N ...]
 *
 * Prints one table row per N (markdown). Not run by ctest. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>



#include "radm/container.h"
#include "radm/runtime.h"
#include "radm/classical.h"
#include "synth.h"

void openblas_set_num_threads(int num_threads);

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int main(int argc, char **argv)
{
    uint32_t threads = 2, sizes[16], size_count = 0;
    int frames = 10;
    double absent = 0.0;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--threads") == 0 && i + 1 < argc) threads = (uint32_t)atoi(argv[++i]);
        else if (strcmp(argv[i], "--frames") == 0 && i + 1 < argc) frames = atoi(argv[++i]);
        else if (strcmp(argv[i], "--absent") == 0 && i + 1 < argc) absent = atof(argv[++i]);
        else if (size_count < 16 && atoi(argv[i]) > 0) sizes[size_count++] = (uint32_t)atoi(argv[i]);
        else {
            fprintf(stderr, "usage: radm_bench_runtime [--threads T] [--frames K] [--absent F] [N ...]\n");
            return 2;
        }
    }
    if (size_count == 0) {
        sizes[0] = 1024; sizes[1] = 2048; sizes[2] = 4096; sizes[3] = 8192;
        size_count = 4;
    }
    if (frames < 1 || frames > 1000) frames = 10;
    openblas_set_num_threads((int)threads);
    printf("threads %u, frames %d (median), absent tile fraction %.2f, 3 channels, tile 256, mesa rule\n\n",
           threads, frames, absent);
    printf("| N | runtime ms | classical ms (3 bounces) | speed-up | runtime MiB | classical MiB | memory ratio |\n");
    printf("| ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
    for (uint32_t si = 0; si < size_count; si++) {
        const uint32_t n = sizes[si];
        synth_options o = {.n = n, .m = n, .channels = 3, .tile_size = 256, .decoder = 4,
                           .feed = RADM_FEED_DIRECT, .absent = absent, .sparse = 1, .seed = n};
        radm_error err;
        memset(&err, 0, sizeof err);
        uint8_t *bytes = NULL;
        size_t size = 0;
        radm_asset asset;
        radm_runtime *rt = NULL;
        if (synth_write(&o, &bytes, &size, &err) != RADM_OK || radm_parse(bytes, size, &asset, &err) != RADM_OK ||
            radm_runtime_create(&asset, &(radm_runtime_options){.threads = threads}, &rt, &err) != RADM_OK) {
            fprintf(stderr, "N %u: %s\n", n, err.message);
            return 1;
        }
        const size_t vec = (size_t)n * 3;
        float *direct = malloc(vec * 4), *out = malloc(vec * 4);
        uint64_t rng = 3;
        for (size_t i = 0; i < vec; i++) direct[i] = (float)synth_uniform(&rng);
        double *t_rt = malloc(sizeof(double) * (size_t)frames), *t_cl = malloc(sizeof(double) * (size_t)frames);
        radm_runtime_solve(rt, direct, out, &err);
        for (int f = 0; f < frames; f++) {
            double t0 = now_s();
            radm_runtime_solve(rt, direct, out, &err);
            t_rt[f] = now_s() - t0;
        }
        double checksum = 0;
        for (size_t i = 0; i < vec; i++) checksum += out[i];
        const size_t rt_bytes = radm_runtime_memory_bytes(rt);
        radm_runtime_destroy(rt);
        free(bytes);

        /* Classical: F row-major N x N, rows summing to about 0.8 (a closed
         * room), albedo per patch and channel. */
        float *F = malloc((size_t)n * n * 4);
        float *rho = malloc(vec * 4), *b = malloc(vec * 4);
        if (!F || !rho || !b) {
            fprintf(stderr, "N %u: out of memory for the classical F\n", n);
            return 3;
        }
        uint32_t lcg = 1;
        const float scale = 1.6f / (float)n;
        for (size_t i = 0; i < (size_t)n * n; i++) {
            lcg = lcg * 1664525u + 1013904223u;
            F[i] = (float)(lcg >> 8) * (1.0f / 16777216.0f) * scale;
        }
        for (size_t i = 0; i < vec; i++) rho[i] = 0.2f + 0.7f * (float)synth_uniform(&rng);
        /* the report's classical solver (tools/report): the same code that
         * radm report times against the runtime */
        radm_classical *cl = NULL;
        radm_error cerr;
        memset(&cerr, 0, sizeof cerr);
        if (radm_classical_create(F, n, rho, 0, &cl, &cerr) != RADM_OK) {
            fprintf(stderr, "N %u: classical solver: %s\n", n, cerr.message);
            return 3;
        }
        const size_t cl_bytes = radm_classical_bytes(cl);
        for (int f = -1; f < frames; f++) {
            double t0 = now_s();
            radm_classical_solve(cl, direct, NULL, 3, b);
            if (f >= 0) t_cl[f] = now_s() - t0;
        }
        radm_classical_destroy(cl);
        for (size_t i = 0; i < vec; i++) checksum += b[i];
        double mr = median(t_rt, frames) * 1e3, mc = median(t_cl, frames) * 1e3;
        printf("| %u | %.2f | %.2f | %.1fx | %.1f | %.1f | 1/%.1f |\n", n, mr, mc, mc / mr,
               (double)rt_bytes / 1048576.0, (double)cl_bytes / 1048576.0, (double)cl_bytes / (double)rt_bytes);
        fprintf(stderr, "N %u checksum %g\n", n, checksum);
        fflush(stdout);
        free(F);
        free(rho);
        free(b);
        free(direct);
        free(out);
        free(t_rt);
        free(t_cl);
    }
    return 0;
}
