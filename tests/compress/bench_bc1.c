/* bench_bc1.c: BC1 encoder micro-benchmark (not a test). Usage:
 *   radm_bench_bc1 [--blocks K] [--rule d3d10|nvidia|amd|mesa] [--only radm|stb|squish|before]
 *                 [--repeat R] [N]
 * Builds the synthetic Cornell transfer of synth.h (about N patches, default
 * 2000), chooses the compression settings as radm_compress does (spatial
 * order, zero split, fitted log range, sender weights from the direct light),
 * cuts the log-encoded dense part into its real 4x4 blocks exactly as
 * compress.c's encode_block_row does, keeps K of them (every k-th, default
 * all), and encodes that same set with stb_dxt (HIGHQUAL), libsquish
 * (iterative cluster fit), the radm encoder as it was at 9a07bf3 (bc1_ref.h)
 * and the radm encoder of this build, on 1 and 2 threads. Prints blocks per
 * second and the errors of each: the radm objective (the weighted squared
 * error plus the per-row bias term that radm_bc1_encode_block minimises,
 * with each block's own indices), its ratio to the old radm encoder's, and
 * the plain relative RMS in the linear domain; and checks that 1 and 2
 * threads give the same bytes. Each time is the best of R runs (default 1):
 * the machine may be shared; "per CPU s" divides by the process CPU time of
 * the 1-thread run instead of the wall time (less sensitive to other jobs). */
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bc1_ref.h"
#include "radm/bc1.h"
#include "radm_compress.h"
#include "radm/logcode.h"
#include "synth.h"

static int sse2_only; /* --sse2 */

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct blockset {
    size_t n;
    uint8_t (*codes)[16][3];
    float (*lin)[16][3];
    float (*cw)[4];
    float tables[3][256];
    float weight[3];
    radm_bc1_decoder rule;
} blockset;

enum { ENC_STB, ENC_SQUISH, ENC_REF, ENC_RADM, ENC_COUNT };
static const char *enc_name[ENC_COUNT] = {"stb (HIGHQUAL)", "squish (iterative cluster fit)", "radm before (9a07bf3)",
                                          "radm (this build)"};

typedef struct job {
    const blockset *s;
    int enc;
    size_t first, last;
    uint8_t *out; /* n * 8 */
    int failed;
} job;

static void *run_job(void *arg)
{
    job *j = arg;
    const blockset *s = j->s;
    for (size_t b = j->first; b < j->last; b++) {
        uint8_t *blk = j->out + b * 8;
        const uint8_t(*codes)[3] = (const uint8_t(*)[3])s->codes[b];
        const float(*lin)[3] = (const float(*)[3])s->lin[b];
        radm_result r = RADM_OK;
        switch (j->enc) {
        case ENC_STB:
            r = radm_bc1_encode_block(RADM_BC1_ENCODER_STB, s->rule, codes, NULL, NULL, NULL, NULL, blk);
            break;
        case ENC_SQUISH:
            r = radm_bc1_encode_block(RADM_BC1_ENCODER_SQUISH, s->rule, codes, NULL, NULL, NULL, NULL, blk);
            break;
        case ENC_REF: {
            /* the old path: all-zero shortcut, stb HIGHQUAL, then refine */
            r = radm_bc1_encode_block(RADM_BC1_ENCODER_STB, s->rule, codes, NULL, NULL, NULL, NULL, blk);
            int allzero = 1;
            for (int t = 0; t < 16 && allzero; t++)
                if (codes[t][0] | codes[t][1] | codes[t][2]) allzero = 0;
            if (!allzero) {
                ref_refine_in in = {s->rule,
                                    lin,
                                    (const float(*)[256])s->tables,
                                    s->weight,
                                    {s->cw[b][0], s->cw[b][1], s->cw[b][2], s->cw[b][3]}};
                ref_refine(&in, codes, blk);
            }
            break;
        }
        default:
            r = radm_bc1_encode_block_paths(RADM_BC1_ENCODER_RADM, s->rule, codes, lin, (const float(*)[256])s->tables,
                                            s->weight, s->cw[b], sse2_only, blk);
            break;
        }
        if (r != RADM_OK) {
            j->failed = 1;
            return NULL;
        }
    }
    return NULL;
}

/* Encodes the whole set with enc on `threads` threads (contiguous halves);
 * returns the wall seconds or a negative number on failure. */
static double encode_set(const blockset *s, int enc, unsigned threads, uint8_t *out)
{
    job jobs[2];
    pthread_t th[2];
    double t0 = now();
    for (unsigned i = 0; i < threads; i++)
        jobs[i] = (job){s, enc, s->n * i / threads, s->n * (i + 1) / threads, out, 0};
    for (unsigned i = 1; i < threads; i++)
        if (pthread_create(&th[i], NULL, run_job, &jobs[i]) != 0) return -1.0;
    run_job(&jobs[0]);
    for (unsigned i = 1; i < threads; i++) pthread_join(th[i], NULL);
    double dt = now() - t0;
    for (unsigned i = 0; i < threads; i++)
        if (jobs[i].failed) return -1.0;
    return dt;
}

/* The radm objective of one block with its own indices (float64):
 * sum_t w_x^2 |P - lin|^2 + sum_rows |sum_x w_x (P - lin)|^2 (channel
 * weights inside), and the plain squared linear error. */
static void block_cost(const blockset *s, size_t b, const uint8_t blk[8], double *obj, double *sq_plain)
{
    uint8_t dec[16][3];
    radm_bc1_decode_block(blk, s->rule, dec);
    double sq = 0.0, bias = 0.0, plain = 0.0;
    for (int y = 0; y < 4; y++) {
        double rowe[3] = {0, 0, 0};
        for (int x = 0; x < 4; x++) {
            int t = 4 * y + x;
            double w = s->cw[b][x];
            for (int k = 0; k < 3; k++) {
                double d = (double)s->tables[k][dec[t][k]] - (double)s->lin[b][t][k];
                sq += w * w * s->weight[k] * d * d;
                plain += s->weight[k] * d * d;
                rowe[k] += w * d;
            }
        }
        for (int k = 0; k < 3; k++) bias += s->weight[k] * rowe[k] * rowe[k];
    }
    *obj = sq + REF_ROW_BIAS_WEIGHT * bias;
    *sq_plain = plain;
}

/* The real blocks of the synthetic transfer, as compress.c cuts them. */
static int build_blocks(uint32_t n_target, radm_bc1_decoder rule, size_t keep, blockset *s)
{
    synth_scene sc;
    if (synth_build(&sc, n_target, 0) != 0) return -1;
    const uint32_t m = sc.m;
    float *w = malloc(m * sizeof *w);
    uint32_t *perm = malloc(m * sizeof *perm);
    if (!w || !perm) return -1;
    for (uint32_t j = 0; j < m; j++)
        w[j] = sqrtf(sc.D[0][j] * sc.D[0][j] + sc.D[1][j] * sc.D[1][j] + sc.D[2][j] * sc.D[2][j]);
    radm_error err;
    memset(&err, 0, sizeof err);
    if (radm_reorder(RADM_ORDER_SPATIAL, m, (const float(*)[3])sc.centre, sc.axis, (const float *const *)sc.T, 3, perm,
                     &err) != RADM_OK)
        return -1;
    /* the settings radm_compress chooses (its trials use stb whatever the
     * final encoder, so stb here gives the same threshold and ranges) */
    radm_compress_options opt;
    memset(&opt, 0, sizeof opt);
    opt.encoder = RADM_BC1_ENCODER_STB;
    opt.decoder = rule;
    opt.sender_weight = w;
    opt.threads = 2;
    radm_compressed c;
    if (radm_compress((const float *const *)sc.T, m, 3, perm, &opt, &c, &err) != RADM_OK) return -1;
    float thr = c.nnz ? c.threshold : INFINITY, vmax[3], L[3];
    for (int k = 0; k < 3; k++) {
        vmax[k] = (float)((double)c.vmax[k] / c.bias_scale[k]); /* before the bias rescale */
        L[k] = c.log_range[k];
        radm_logcode_table(vmax[k], L[k], s->tables[k]);
        s->weight[k] = 1.0f;
    }
    const uint32_t padded = c.padded, bw = padded / 4;
    radm_compressed_free(&c);
    double wsum = 0.0;
    for (uint32_t j = 0; j < m; j++) wsum += w[j];
    float *colw = calloc(padded, sizeof *colw);
    if (!colw) return -1;
    for (uint32_t j = 0; j < m; j++) colw[j] = (float)((double)w[perm[j]] * m / wsum);
    size_t total = (size_t)bw * bw, stride = keep && keep < total ? total / keep : 1;
    s->n = (total + stride - 1) / stride;
    s->rule = rule;
    s->codes = malloc(s->n * sizeof *s->codes);
    s->lin = malloc(s->n * sizeof *s->lin);
    s->cw = malloc(s->n * sizeof *s->cw);
    if (!s->codes || !s->lin || !s->cw) return -1;
    size_t b = 0;
    for (size_t e = 0; e < total && b < s->n; e += stride, b++) {
        uint32_t by = (uint32_t)(e / bw), bx = (uint32_t)(e % bw);
        for (int t = 0; t < 16; t++) {
            uint32_t r = by * 4 + (uint32_t)(t / 4), col = bx * 4 + (uint32_t)(t % 4);
            float dense[3] = {0, 0, 0};
            if (r < m && col < m) {
                float tv[3], mx = 0.0f;
                for (int k = 0; k < 3; k++) {
                    float v = sc.T[k][(size_t)perm[r] * m + perm[col]];
                    tv[k] = v < 0.0f ? 0.0f : v;
                    mx = tv[k] > mx ? tv[k] : mx;
                }
                if (!(mx > thr))
                    for (int k = 0; k < 3; k++) dense[k] = tv[k]; /* zero split */
            }
            for (int k = 0; k < 3; k++) {
                s->codes[b][t][k] = radm_logcode_encode(dense[k], vmax[k], L[k], NULL, NULL, NULL);
                s->lin[b][t][k] = dense[k];
            }
        }
        for (int x = 0; x < 4; x++) s->cw[b][x] = colw[bx * 4 + (uint32_t)x];
    }
    s->n = b;
    fprintf(stderr, "m %u (padded %u): %zu of %zu blocks (every %zu-th), threshold %g, L %.2f/%.2f/%.2f\n", m, padded,
            s->n, total, stride, (double)thr, (double)L[0], (double)L[1], (double)L[2]);
    free(colw);
    free(w);
    free(perm);
    synth_free(&sc);
    return 0;
}

int main(int argc, char **argv)
{
    /* --sse2: the radm encoder on its SSE2 cost path (sse2_only) */
    uint32_t n_target = 2000;
    size_t keep = 0;
    radm_bc1_decoder rule = RADM_BC1_DECODER_D3D10;
    const char *only = NULL; /* run one encoder only (profiling) */
    int repeat = 1;
    for (int a = 1; a < argc; a++) {
        if (!strcmp(argv[a], "--blocks") && a + 1 < argc)
            keep = (size_t)atol(argv[++a]);
        else if (!strcmp(argv[a], "--only") && a + 1 < argc)
            only = argv[++a];
        else if (!strcmp(argv[a], "--sse2"))
            sse2_only = 1;
        else if (!strcmp(argv[a], "--repeat") && a + 1 < argc)
            repeat = atoi(argv[++a]);
        else if (!strcmp(argv[a], "--rule") && a + 1 < argc) {
            const char *r = argv[++a];
            rule = !strcmp(r, "nvidia") ? RADM_BC1_DECODER_NVIDIA
                   : !strcmp(r, "amd")  ? RADM_BC1_DECODER_AMD
                   : !strcmp(r, "mesa") ? RADM_BC1_DECODER_MESA
                                        : RADM_BC1_DECODER_D3D10;
        } else
            n_target = (uint32_t)atoi(argv[a]);
    }
    blockset s;
    memset(&s, 0, sizeof s);
    if (build_blocks(n_target, rule, keep, &s) != 0) {
        fprintf(stderr, "building the blocks failed\n");
        return 1;
    }
    size_t zero = 0;
    double ref_sq = 0.0;
    for (size_t b = 0; b < s.n; b++) {
        int z = 1;
        for (int t = 0; t < 16; t++) {
            if (s.codes[b][t][0] | s.codes[b][t][1] | s.codes[b][t][2]) z = 0;
            for (int k = 0; k < 3; k++) ref_sq += (double)s.lin[b][t][k] * s.lin[b][t][k];
        }
        zero += (size_t)z;
    }
    printf("%zu blocks (%zu all zero), rule %s\n\n", s.n, zero, radm_bc1_decoder_name(rule));
    printf(
        "| encoder | blocks/s, 1 thread | per CPU s, 1 thread | blocks/s, 2 threads | objective | / before | linear rel RMS | 1 = 2 threads | bytes digest |\n");
    printf("|---|---|---|---|---|---|---|---|---|\n");
    uint8_t *out1 = malloc(s.n * 8), *out2 = malloc(s.n * 8);
    if (!out1 || !out2) return 1;
    double obj_ref = 0.0;
    static const int order[ENC_COUNT] = {ENC_REF, ENC_STB, ENC_SQUISH, ENC_RADM}; /* before first: the ratios */
    for (int e = 0; e < ENC_COUNT; e++) {
        int enc = order[e];
        static const char *short_name[ENC_COUNT] = {"stb", "squish", "before", "radm"};
        if (only && strcmp(only, short_name[enc]) != 0) continue;
        double t1 = INFINITY, t2 = INFINITY, c1 = INFINITY;
        for (int r = 0; r < repeat || r < 1; r++) {
            double u0 = cpu_now();
            double a1 = encode_set(&s, enc, 1, out1);
            double u1 = cpu_now() - u0;
            double a2 = encode_set(&s, enc, 2, out2);
            if (a1 < 0 || a2 < 0) {
                t1 = t2 = -1.0;
                break;
            }
            t1 = a1 < t1 ? a1 : t1;
            t2 = a2 < t2 ? a2 : t2;
            c1 = u1 < c1 ? u1 : c1;
        }
        if (t1 < 0 || t2 < 0) {
            printf("| %s | failed or not in this build | | | | | |\n", enc_name[enc]);
            continue;
        }
        double obj = 0.0, plain = 0.0;
        for (size_t b = 0; b < s.n; b++) {
            double o, p;
            block_cost(&s, b, out1 + b * 8, &o, &p);
            obj += o;
            plain += p;
        }
        if (enc == ENC_REF) obj_ref = obj;
        char ratio[32] = "";
        if (obj_ref > 0.0) snprintf(ratio, sizeof ratio, "%.4f", obj / obj_ref);
        uint64_t digest = 1469598103934665603ull; /* FNV-1a of the blocks: compare runs */
        for (size_t i = 0; i < s.n * 8; i++) digest = (digest ^ out1[i]) * 1099511628211ull;
        printf("| %s | %.0f | %.0f | %.0f | %.6g | %s | %.5f | %s | %016llx |\n", enc_name[enc], (double)s.n / t1,
               (double)s.n / c1, (double)s.n / t2, obj, ratio, sqrt(plain / ref_sq),
               memcmp(out1, out2, s.n * 8) == 0 ? "yes" : "NO", (unsigned long long)digest);
        fflush(stdout);
    }
    free(out1);
    free(out2);
    free(s.codes);
    free(s.lin);
    free(s.cw);
    return 0;
}
