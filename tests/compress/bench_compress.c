/* bench_compress.c: the compression benchmark of docs/BENCHMARKS.md
 * ("## Compression"). Usage: radm_bench_compress [--threads K] [--quick] N...
 * --only "default,split zero" runs only the named variants.
 * For each N it builds the synthetic Cornell-like transfer of synth.h
 * (3 channels, T = M + M^2 + M^3), then compresses it with the defaults and
 * with one setting changed at a time, and prints one markdown table row per
 * variant: payload bytes against float32 F (4 N^2) and float32 3-channel T
 * (12 N^2), the transfer and radiosity errors against the uncompressed T,
 * and the times. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "radm_compress.h"
#include "synth.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct variant {
    const char *name;
    radm_order order;
    int shuffled; /* a fixed pseudo-random permutation: an unordered patch list */
    radm_compress_options opt;
} variant;

int main(int argc, char **argv)
{
    unsigned threads = 2;
    int quick = 0;
    const char *only = NULL; /* comma-separated variant names to run */
    int first = 1;
    while (first < argc && argv[first][0] == '-') {
        if (!strcmp(argv[first], "--threads") && first + 1 < argc)
            threads = (unsigned)atoi(argv[++first]);
        else if (!strcmp(argv[first], "--quick"))
            quick = 1;
        else if (!strcmp(argv[first], "--only") && first + 1 < argc)
            only = argv[++first];
        first++;
    }
    printf(
        "| N | variant | order | split | L | encoder | rule | threshold | bytes | / F32 F | / F32 3ch T | B/entry | rel_fro | radiosity RMS | worst patch | reorder s | encode s |\n");
    printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (int a = first; a < argc; a++) {
        uint32_t n = (uint32_t)atoi(argv[a]);
        synth_scene s;
        double tb = now();
        if (synth_build(&s, n, 0) != 0) {
            fprintf(stderr, "scene build failed\n");
            return 1;
        }
        fprintf(stderr, "N %u: scene %.1f s\n", s.m, now() - tb);
        const uint32_t m = s.m;
        float *dec[3];
        for (int c = 0; c < 3; c++) dec[c] = malloc((size_t)m * m * sizeof(float));
        variant v[20];
        int nv = 0;
        memset(v, 0, sizeof v);
        v[nv].name = "default";
        nv++;
        v[nv].name = "order none";
        v[nv].order = RADM_ORDER_NONE;
        nv++;
        v[nv].name = "order similarity";
        v[nv].order = RADM_ORDER_SIMILARITY;
        nv++;
        v[nv].name = "order random";
        v[nv].order = RADM_ORDER_NONE;
        v[nv].shuffled = 1;
        nv++;
        v[nv].name = "encoder stb";
        v[nv].opt.encoder = RADM_BC1_ENCODER_STB;
        nv++;
        if (!quick) {
            v[nv].name = "encoder squish";
            v[nv].opt.encoder = RADM_BC1_ENCODER_SQUISH;
            nv++;
        }
        v[nv].name = "split clamp";
        v[nv].opt.split = RADM_SPLIT_CLAMP;
        nv++;
        v[nv].name = "L = 25";
        v[nv].opt.log_range = RADM_LOG_RANGE_PAPER;
        nv++;
        v[nv].name = "no sparse";
        v[nv].opt.threshold = INFINITY;
        nv++;
        v[nv].name = "no bias fix";
        v[nv].opt.no_bias_correction = 1;
        nv++;
        v[nv].name = "rule mesa";
        v[nv].opt.decoder = RADM_BC1_DECODER_MESA;
        nv++;
        v[nv].name = "rule nvidia";
        v[nv].opt.decoder = RADM_BC1_DECODER_NVIDIA;
        nv++;
        v[nv].name = "paper (none, zero, 25, stb)";
        v[nv].order = RADM_ORDER_NONE;
        v[nv].opt.split = RADM_SPLIT_ZERO;
        v[nv].opt.log_range = RADM_LOG_RANGE_PAPER;
        v[nv].opt.encoder = RADM_BC1_ENCODER_STB;
        nv++;
        v[nv].name = "no sender weight";
        v[nv].opt.sender_weight = NULL;
        nv++;
        float *w = malloc(m * sizeof *w);
        for (uint32_t j = 0; j < m; j++)
            w[j] = sqrtf(s.D[0][j] * s.D[0][j] + s.D[1][j] * s.D[1][j] + s.D[2][j] * s.D[2][j]);
        for (int i = 0; i < nv - 1; i++) v[i].opt.sender_weight = w;
        uint32_t *perm = malloc(m * sizeof *perm);
        for (int i = 0; i < nv; i++) {
            if (only) {
                const char *p = strstr(only, v[i].name);
                size_t l = strlen(v[i].name);
                if (!p || (p != only && p[-1] != ',') || (p[l] != '\0' && p[l] != ',')) continue;
            }
            radm_error err;
            memset(&err, 0, sizeof err);
            double t0 = now();
            if (radm_reorder(v[i].order, m, (const float(*)[3])s.centre, s.axis, (const float *const *)s.T, 3, perm,
                             &err) != RADM_OK) {
                fprintf(stderr, "reorder: %s\n", err.message);
                return 1;
            }
            double t_order = now() - t0;
            if (v[i].shuffled) {
                /* the synthetic patches come wall by wall in raster order,
                 * which is itself a spatial order; a shuffle shows what an
                 * unordered patch list costs */
                uint64_t st = 0x9e3779b97f4a7c15ull;
                for (uint32_t k = m - 1; k > 0; k--) {
                    st = st * 6364136223846793005ull + 1442695040888963407ull;
                    uint32_t r = (uint32_t)((st >> 33) % (k + 1));
                    uint32_t t = perm[k];
                    perm[k] = perm[r];
                    perm[r] = t;
                }
            }
            v[i].opt.threads = threads;
            radm_compressed c;
            if (radm_compress((const float *const *)s.T, m, 3, perm, &v[i].opt, &c, &err) != RADM_OK) {
                fprintf(stderr, "compress: %s\n", err.message);
                return 1;
            }
            radm_compressed_decode(&c, dec);
            double fro = radm_transfer_rel_fro((const float *const *)s.T, (const float *const *)dec, m, 3);
            double rms, worst;
            radm_radiosity_error((const float *const *)s.T, (const float *const *)dec, m, 3, (const float *const *)s.D,
                                 &rms, &worst);
            double bytes = (double)radm_compressed_bytes(&c), nn = (double)m * m;
            printf(
                "| %u | %s | %s | %s | %.1f/%.1f/%.1f | %s | %s | %s%.3g | %.0f | 1/%.2f | 1/%.2f | %.3f | %.4f | %.3f%% | %.2f%% | %.2f | %.2f |\n",
                m, v[i].name, v[i].shuffled ? "random" : radm_order_name(v[i].order),
                c.split == RADM_SPLIT_ZERO ? "zero" : "clamp", c.log_range[0], c.log_range[1], c.log_range[2],
                radm_bc1_encoder_name(c.encoder), radm_bc1_decoder_name(c.decoder), c.nnz ? "" : "none ",
                c.nnz ? (double)c.threshold : 0.0, bytes, 4.0 * nn / bytes, 12.0 * nn / bytes, bytes / nn, fro,
                100.0 * rms, 100.0 * worst, t_order, c.seconds);
            fflush(stdout);
            if (i == 0) {
                /* the same bytes read by a GPU whose rule differs from the one
                 * the encoder assumed */
                static const radm_bc1_decoder other[3] = {RADM_BC1_DECODER_MESA, RADM_BC1_DECODER_NVIDIA,
                                                          RADM_BC1_DECODER_AMD};
                radm_bc1_decoder enc_rule = c.decoder;
                for (int r = 0; r < 3; r++) {
                    c.decoder = other[r];
                    radm_compressed_decode(&c, dec);
                    double f2 = radm_transfer_rel_fro((const float *const *)s.T, (const float *const *)dec, m, 3);
                    double rms2, worst2;
                    radm_radiosity_error((const float *const *)s.T, (const float *const *)dec, m, 3,
                                         (const float *const *)s.D, &rms2, &worst2);
                    printf("| %u | default, read as %s | | | | | %s->%s | | | | | | %.4f | %.3f%% | %.2f%% | | |\n", m,
                           radm_bc1_decoder_name(other[r]), radm_bc1_decoder_name(enc_rule),
                           radm_bc1_decoder_name(other[r]), f2, 100.0 * rms2, 100.0 * worst2);
                }
                c.decoder = enc_rule;
            }
            radm_compressed_free(&c);
        }
        free(perm);
        free(w);
        for (int c = 0; c < 3; c++) free(dec[c]);
        synth_free(&s);
    }
    return 0;
}
