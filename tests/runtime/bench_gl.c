/* bench_gl.c: per-frame time and GPU memory of the GL runtime (BC1 tiles,
 * radm/runtime_gl.h) against a classical GL radiosity solver (float32 F in a
 * GL_R32F texture, three Jacobi bounces B <- D + rho F B, one fragment per
 * patch and pass), in the same run and context, on synthetic .radm files with
 * the real layout (synth.h). Also the largest relative difference between the
 * GL runtime and the CPU runtime on the same frame.
 *
 *     radm_bench_gl [--frames K] [--absent F] [--decoder R] [--no-classical] [N ...]
 *
 * --decoder: the BC1 rule the synthetic files name (radm_bc1_decoder: 1 d3d10,
 * 2 nvidia, 3 amd, 4 mesa; default 4). The CPU runtime decodes by it; the GL
 * runtime by the texture units when the driver's rule is the file's, else in
 * the shader by the file's rule (so the last column stays float rounding and
 * the time column shows the shader decode's cost).
 *
 * Headless EGL (gl_context.h: RADM_EGL_PLATFORM=device picks a GPU).
 * Times are wall-clock per frame with glFinish, median of K. Not run by ctest. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <epoxy/gl.h>

#include "gl_context.h"
#include "radm/bc1.h"
#include "radm/container.h"
#include "radm/runtime.h"
#include "radm/runtime_gl.h"
#include "radm_classical.h"
#include "radm_synth.h"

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

/* The classical solver's median frame time (ms), or a negative number when
 * F does not fit. *bytes: its GPU memory. The solver is the report's
 * (tools/report: radm_classical_gl), the one `radm report` times. */
static double classical(uint32_t n, const float *direct, int frames, size_t *bytes)
{
    GLint max_tex = 0;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max_tex);
    if ((GLint)n > max_tex) return -1.0;
    float *F = malloc((size_t)n * n * 4), *rho = malloc((size_t)n * 3 * 4);
    if (!F || !rho) {
        free(F);
        free(rho);
        return -1.0;
    }
    uint32_t lcg = 1;
    const float scale = 1.6f / (float)n;
    for (size_t i = 0; i < (size_t)n * n; i++) {
        lcg = lcg * 1664525u + 1013904223u;
        F[i] = (float)(lcg >> 8) * (1.0f / 16777216.0f) * scale;
    }
    for (uint32_t p = 0; p < n; p++)
        for (int c = 0; c < 3; c++) rho[p * 3 + c] = 0.2f + 0.7f * (float)((p * 7 + (uint32_t)c * 3) % 10) / 10.0f;
    radm_classical_gl *cl = NULL;
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_result r = radm_classical_gl_create(F, n, rho, &cl, &err);
    free(F);
    free(rho);
    if (r != RADM_OK) {
        fprintf(stderr, "N %u: classical GL solver: %s\n", n, err.message);
        return -1.0;
    }
    double *t = malloc(sizeof(double) * (size_t)(frames + 1));
    for (int f = 0; t && f <= frames; f++) {
        double t0 = now_s();
        if (radm_classical_gl_solve(cl, direct, NULL, 3, &err) != RADM_OK) break;
        t[f] = now_s() - t0;
    }
    double ms = t ? median(t + 1, frames) * 1e3 : -1.0;
    *bytes = radm_classical_gl_bytes(cl);
    radm_classical_gl_destroy(cl);
    free(t);
    return ms;
}

int main(int argc, char **argv)
{
    uint32_t sizes[16], size_count = 0;
    int frames = 5, with_classical = 1;
    uint32_t decoder = 4;
    double absent = 0.0;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--frames") == 0 && i + 1 < argc)
            frames = atoi(argv[++i]);
        else if (strcmp(argv[i], "--absent") == 0 && i + 1 < argc)
            absent = atof(argv[++i]);
        else if (strcmp(argv[i], "--no-classical") == 0)
            with_classical = 0;
        else if (strcmp(argv[i], "--decoder") == 0 && i + 1 < argc)
            decoder = (uint32_t)atoi(argv[++i]);
        else if (size_count < 16 && atoi(argv[i]) > 0)
            sizes[size_count++] = (uint32_t)atoi(argv[i]);
        else {
            fprintf(stderr, "usage: radm_bench_gl [--frames K] [--absent F] [--decoder R] [--no-classical] [N ...]\n");
            return 2;
        }
    }
    if (size_count == 0) {
        sizes[0] = 1024;
        sizes[1] = 2048;
        size_count = 2;
    }
    if (frames < 1 || frames > 1000) frames = 5;
    radm_gl_context *ctx = NULL;
    radm_error err;
    memset(&err, 0, sizeof err);
    if (radm_gl_context_create(&ctx, &err) != RADM_OK) {
        fprintf(stderr, "radm_bench_gl: %s\n", err.message);
        return 1;
    }
    printf("GL: %s | %s | EGL platform %s\n", (const char *)glGetString(GL_RENDERER),
           (const char *)glGetString(GL_VERSION), radm_gl_context_platform(ctx));
    printf("frames %d (median, glFinish), absent tile fraction %.2f, 3 channels, tile 256, BC1 rule %s\n\n", frames,
           absent, radm_bc1_decoder_name((int)decoder));
    printf(
        "| N | GL runtime ms | classical GL ms (3 bounces) | speed-up | runtime GPU MiB | classical GPU MiB | memory ratio | max rel. diff GL vs CPU runtime |\n");
    printf("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
    for (uint32_t si = 0; si < size_count; si++) {
        const uint32_t n = sizes[si];
        radm_synth_options o = {.n = n,
                                .m = n,
                                .channels = 3,
                                .tile_size = 256,
                                .decoder = decoder,
                                .feed = RADM_FEED_DIRECT,
                                .absent = absent,
                                .sparse = 1,
                                .seed = n};
        uint8_t *bytes = NULL;
        size_t size = 0;
        radm_asset asset;
        radm_gl *gl = NULL;
        radm_runtime *rt = NULL;
        if (radm_synth_write(&o, &bytes, &size, &err) != RADM_OK || radm_parse(bytes, size, &asset, &err) != RADM_OK ||
            radm_gl_create(&asset, radm_gl_context_get_proc, NULL, &gl, &err) != RADM_OK ||
            radm_runtime_create(&asset, NULL, &rt, &err) != RADM_OK) {
            fprintf(stderr, "N %u: %s\n", n, err.message);
            return 1;
        }
        const size_t vec = (size_t)n * 3;
        float *direct = malloc(vec * 4), *cpu = malloc(vec * 4), *gpu = malloc(vec * 4);
        uint64_t rng = 3;
        for (size_t i = 0; i < vec; i++) direct[i] = (float)radm_synth_uniform(&rng);
        radm_gl_set_direct(gl, direct, &err);
        double *t = malloc(sizeof(double) * (size_t)(frames + 1));
        for (int f = 0; f <= frames; f++) {
            glFinish();
            double t0 = now_s();
            radm_gl_solve(gl, 0, NULL, &err);
            glFinish();
            t[f] = now_s() - t0;
        }
        double ms = median(t + 1, frames) * 1e3;
        radm_gl_read_radiosity(gl, gpu, &err);
        radm_runtime_solve(rt, direct, cpu, &err);
        double worst = 0.0, scale = 0.0;
        for (size_t i = 0; i < vec; i++) scale = fmax(scale, fabs(cpu[i]));
        for (size_t i = 0; i < vec; i++)
            worst = fmax(worst, fabs(cpu[i] - gpu[i]) / fmax(fmax(fabs(cpu[i]), 1e-6 * scale), 1e-30));
        size_t gl_bytes = radm_gl_memory_bytes(gl);
        radm_gl_destroy(gl);
        radm_runtime_destroy(rt);
        free(bytes);
        size_t cl_bytes = 0;
        double cms = with_classical ? classical(n, direct, frames, &cl_bytes) : -1.0;
        if (cms > 0)
            printf("| %u | %.3f | %.3f | %.1fx | %.1f | %.1f | 1/%.1f | %.1e |\n", n, ms, cms, cms / ms,
                   (double)gl_bytes / 1048576.0, (double)cl_bytes / 1048576.0, (double)cl_bytes / (double)gl_bytes,
                   worst);
        else
            printf("| %u | %.3f | (not run) | | %.1f | | | %.1e |\n", n, ms, (double)gl_bytes / 1048576.0, worst);
        fflush(stdout);
        free(direct);
        free(cpu);
        free(gpu);
        free(t);
    }
    radm_gl_context_destroy(ctx);
    return 0;
}
