/* test_compress.c: the compression pipeline on a small synthetic Cornell-like
 * transfer: decoded error within the benchmark's bounds, bytes identical for
 * any thread count, the leave-out rules, the split rules, NaN refused, the
 * orders are permutations. */
#include <math.h>
#include <string.h>

#include "check.h"
#include "radm_compress.h"
#include "synth.h"

static synth_scene scene;      /* colour */
static synth_scene grey_scene; /* grey albedo */

static void ensure_scenes(void)
{
    if (scene.m == 0) CHECK(synth_build(&scene, 420, 0) == 0);
    if (grey_scene.m == 0) CHECK(synth_build(&grey_scene, 300, 1) == 0);
}

static radm_result run(const synth_scene *s, uint32_t channels, const radm_compress_options *o, radm_compressed *c,
                       double *fro, double *rms, double *worst)
{
    uint32_t m = s->m;
    uint32_t *perm = malloc(m * sizeof *perm);
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_result r = radm_reorder(RADM_ORDER_SPATIAL, m, (const float(*)[3])s->centre, s->axis, NULL, 0, perm, &err);
    /* the scene's own direct light as the sender weight, as radm bake has it */
    radm_compress_options oo;
    memset(&oo, 0, sizeof oo);
    if (o) oo = *o;
    float *w = malloc(m * sizeof *w);
    for (uint32_t j = 0; j < m; j++)
        w[j] = sqrtf(s->D[0][j] * s->D[0][j] + s->D[1][j] * s->D[1][j] + s->D[2][j] * s->D[2][j]);
    if (!oo.sender_weight) oo.sender_weight = w;
    if (r == RADM_OK) r = radm_compress((const float *const *)s->T, m, channels, perm, &oo, c, &err);
    free(w);
    free(perm);
    if (r != RADM_OK) return r;
    float *dec[3] = {NULL, NULL, NULL};
    for (uint32_t k = 0; k < channels; k++) dec[k] = malloc((size_t)m * m * sizeof(float));
    radm_compressed_decode(c, dec);
    if (fro) *fro = radm_transfer_rel_fro((const float *const *)s->T, (const float *const *)dec, m, channels);
    radm_radiosity_error((const float *const *)s->T, (const float *const *)dec, m, channels, (const float *const *)s->D,
                         rms, worst);
    for (uint32_t k = 0; k < channels; k++) free(dec[k]);
    return RADM_OK;
}

/* The defaults on the small box (about 400 patches): radiosity RMS under the
 * benchmark's 0.6% target and, without the row corrections, at most 0.53
 * byte per entry (plus a little for the padding of a small N, hence 0.56);
 * the corrections (at most m / 16 entries a row, 1 byte per entry if every row
 * took them all) add under 1/8 byte per entry here and lower the worst patch.
 * The worst patch gets 15% here, not the 10% of the 4k target: at this size
 * one ceiling patch next to the lamp sends over half of all direct light, so
 * one entry's BC1 error sets a dim patch's whole indirect light (measured
 * 12.4% without corrections; 2.7% at N = 980). */
static void test_default_error_bounds(void)
{
    ensure_scenes();
    radm_compressed c, u;
    double fro, rms, worst, rms_u, worst_u;
    CHECK_EQ_INT(run(&scene, 3, NULL, &c, &fro, &rms, &worst), RADM_OK);
    double bpe = (double)radm_compressed_bytes(&c) / ((double)scene.m * scene.m);
    CHECK_MSG(rms < 0.006, "radiosity RMS %g >= 0.6%%", rms);
    CHECK_MSG(worst < 0.15, "worst patch %g >= 15%%", worst);
    CHECK_MSG(fro < 0.2, "transfer rel fro %g >= 0.2", fro);
    CHECK_MSG(bpe <= 0.56 + 0.125, "bytes per entry %g > 0.56 + 1/8", bpe);
    CHECK_EQ_INT(c.channels, 3);
    CHECK_EQ_INT(c.padded % 4, 0);
    CHECK_EQ_INT(c.split, RADM_SPLIT_ZERO);
    CHECK_EQ_INT(c.decoder, RADM_BC1_DECODER_D3D10);
    CHECK(c.log_range[0] > 0.0f && c.log_range[0] < 25.0f);
    radm_compress_options o;
    memset(&o, 0, sizeof o);
    o.no_row_corrections = 1;
    CHECK_EQ_INT(run(&scene, 3, &o, &u, NULL, &rms_u, &worst_u), RADM_OK);
    const double bpe_u = (double)radm_compressed_bytes(&u) / ((double)scene.m * scene.m);
    printf(
        "defaults: radiosity RMS %.3g%%, worst patch %.3g%%, %.3f bytes per entry; without row corrections "
        "%.3g%%, %.3g%%, %.3f\n",
        100 * rms, 100 * worst, bpe, 100 * rms_u, 100 * worst_u, bpe_u);
    CHECK_MSG(bpe_u <= 0.56, "bytes per entry without corrections %g > 0.56", bpe_u);
    CHECK_MSG(worst <= worst_u, "row corrections raised the worst patch: %g > %g", worst, worst_u);
    CHECK_MSG(rms <= rms_u, "row corrections raised the RMS: %g > %g", rms, rms_u);
    CHECK(bpe > bpe_u);
    /* the fitted range beats the paper's 25 (both without corrections) */
    o.log_range = RADM_LOG_RANGE_PAPER;
    radm_compressed p;
    double rms25;
    CHECK_EQ_INT(run(&scene, 3, &o, &p, NULL, &rms25, NULL), RADM_OK);
    CHECK(p.log_range[1] == 25.0f);
    CHECK_MSG(rms_u < rms25, "fitted %g not better than L=25 %g", rms_u, rms25);
    radm_compressed_free(&p);
    radm_compressed_free(&u);
    radm_compressed_free(&c);
}

/* A second feed of direct light the row corrections hold the rows to (the
 * runtime helper's, in the bake): a lamp low in a corner the sender weights
 * (the ceiling lamp) know nothing of. With it as row_feed[1], the worst
 * patch under that lamp's light falls, and the ceiling lamp's stays as
 * good as with its own feed alone. */
static void test_row_feed(void)
{
    ensure_scenes();
    const uint32_t m = scene.m;
    const double lamp[3] = {40.0, 30.0, 40.0}, power = 4.0e6;
    float *D2[3], *w1 = malloc(m * sizeof(float)), *w2 = malloc(m * sizeof(float));
    for (int c = 0; c < 3; c++) D2[c] = malloc(m * sizeof(float));
    for (uint32_t i = 0; i < m; i++) {
        double d[3], r2 = 0, ci = 0;
        for (int k = 0; k < 3; k++) {
            d[k] = lamp[k] - scene.centre[i][k];
            r2 += d[k] * d[k];
        }
        for (int k = 0; k < 3; k++) ci += scene.normal[i][k] * d[k];
        const double e = ci > 0 ? power * (ci / sqrt(r2)) / (4.0 * 3.14159265358979 * r2) : 0.0;
        double n1 = 0, n2 = 0;
        for (int c = 0; c < 3; c++) {
            D2[c][i] = (float)(scene.albedo[i][c] * e);
            n1 += (double)scene.D[c][i] * scene.D[c][i];
            n2 += (double)D2[c][i] * D2[c][i];
        }
        w1[i] = (float)sqrt(n1);
        w2[i] = (float)sqrt(n2);
    }
    double worst[2][2]; /* [without, with row_feed[1]][lamp: ceiling, corner] */
    for (int v = 0; v < 2; v++) {
        radm_compress_options o;
        memset(&o, 0, sizeof o);
        o.sender_weight = w1;
        o.row_feed[0] = w1;
        o.row_feed[1] = v ? w2 : NULL;
        radm_compressed c;
        CHECK_EQ_INT(run(&scene, 3, &o, &c, NULL, NULL, &worst[v][0]), RADM_OK);
        float *dec[3];
        for (int k = 0; k < 3; k++) dec[k] = malloc((size_t)m * m * sizeof(float));
        radm_compressed_decode(&c, dec);
        radm_radiosity_error((const float *const *)scene.T, (const float *const *)dec, m, 3, (const float *const *)D2,
                             NULL, &worst[v][1]);
        for (int k = 0; k < 3; k++) free(dec[k]);
        radm_compressed_free(&c);
    }
    printf("row feed: worst patch under the corner lamp %.3g%% -> %.3g%%, under the ceiling lamp %.3g%% -> %.3g%%\n",
           100 * worst[0][1], 100 * worst[1][1], 100 * worst[0][0], 100 * worst[1][0]);
    CHECK_MSG(worst[1][1] < worst[0][1], "the corner lamp's worst patch did not fall: %g -> %g", worst[0][1],
              worst[1][1]);
    CHECK_MSG(worst[1][1] < 0.05, "the corner lamp's worst patch %g >= 5%%", worst[1][1]);
    CHECK_MSG(worst[1][0] <= 1.05 * worst[0][0] + 1e-3, "the ceiling lamp's worst patch rose: %g -> %g", worst[0][0],
              worst[1][0]);
    for (int c = 0; c < 3; c++) free(D2[c]);
    free(w1);
    free(w2);
}

static void test_threads_same_bytes(void)
{
    ensure_scenes();
    radm_compress_options o;
    memset(&o, 0, sizeof o);
    radm_compressed a, b;
    o.threads = 1;
    CHECK_EQ_INT(run(&scene, 3, &o, &a, NULL, NULL, NULL), RADM_OK);
    o.threads = 3;
    CHECK_EQ_INT(run(&scene, 3, &o, &b, NULL, NULL, NULL), RADM_OK);
    CHECK_EQ_INT(a.blocks_bytes, b.blocks_bytes);
    CHECK(memcmp(a.blocks, b.blocks, a.blocks_bytes) == 0);
    CHECK_EQ_INT(a.nnz, b.nnz);
    CHECK(a.nnz == 0 || memcmp(a.value, b.value, (size_t)a.nnz * 3 * sizeof(float)) == 0);
    CHECK(memcmp(a.vmax, b.vmax, sizeof a.vmax) == 0);
    radm_compressed_free(&a);
    radm_compressed_free(&b);
}

/* A grey scene stores one channel (its codes in G) and decodes as well. */
static void test_grey_one_channel(void)
{
    ensure_scenes();
    CHECK(radm_transfer_is_grey((const float *const *)grey_scene.T, grey_scene.m));
    CHECK(!radm_transfer_is_grey((const float *const *)scene.T, scene.m));
    radm_compressed c;
    double rms, worst;
    CHECK_EQ_INT(run(&grey_scene, 1, NULL, &c, NULL, &rms, &worst), RADM_OK);
    CHECK_EQ_INT(c.channels, 1);
    CHECK_MSG(rms < 0.006, "grey radiosity RMS %g", rms);
    CHECK_MSG(worst < 0.15, "grey worst %g", worst);
    if (c.nnz) CHECK(c.value[c.nnz - 1] >= 0.0f);
    radm_compressed_free(&c);
}

/* No sparse part when nothing is above the threshold. */
static void test_no_sparse_above_max(void)
{
    ensure_scenes();
    float mx = 0;
    for (int k = 0; k < 3; k++)
        for (size_t e = 0; e < (size_t)scene.m * scene.m; e++) mx = scene.T[k][e] > mx ? scene.T[k][e] : mx;
    radm_compress_options o;
    memset(&o, 0, sizeof o);
    o.threshold = (double)mx * 1.01;
    radm_compressed c;
    CHECK_EQ_INT(run(&scene, 3, &o, &c, NULL, NULL, NULL), RADM_OK);
    CHECK_EQ_INT(c.nnz, 0);
    CHECK(c.row_start == NULL && c.col == NULL && c.value == NULL);
    CHECK(isinf(c.threshold));
    CHECK_EQ_INT(radm_compressed_bytes(&c), c.blocks_bytes);
    radm_compressed_free(&c);
}

/* Tiles without transfer are left out: a block-diagonal T (two rooms that
 * do not see each other) with 16-texel tiles leaves the off-diagonal tiles
 * out and decodes them as exact zeros. */
static void test_empty_tiles_absent(void)
{
    const uint32_t m = 64;
    float *T = calloc((size_t)m * m, sizeof *T);
    for (uint32_t i = 0; i < m; i++)
        for (uint32_t j = 0; j < m; j++)
            if ((i < 32) == (j < 32) && i != j) T[(size_t)i * m + j] = 0.01f / (1.0f + (float)abs((int)i - (int)j));
    const float *Tp[1] = {T};
    radm_compress_options o;
    memset(&o, 0, sizeof o);
    o.tile_size = 16;
    radm_compressed c;
    radm_error err;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_compress(Tp, m, 1, NULL, &o, &c, &err), RADM_OK);
    CHECK_EQ_INT(c.tiles_per_side, 4);
    int present = 0;
    for (int t = 0; t < 16; t++) {
        int ty = t / 4, tx = t % 4;
        int diag = (ty < 2) == (tx < 2);
        present += c.tile_present[t];
        CHECK_MSG(c.tile_present[t] == diag, "tile %d,%d present %d", tx, ty, c.tile_present[t]);
        if (!c.tile_present[t]) CHECK(c.tile_offset[t] == UINT64_MAX);
    }
    CHECK_EQ_INT(c.blocks_bytes, (uint64_t)present * 16 * 8);
    float *D = calloc((size_t)m * m, sizeof *D);
    float *Dp[1] = {D};
    radm_compressed_decode(&c, Dp);
    for (uint32_t i = 0; i < 32; i++)
        for (uint32_t j = 32; j < m; j++) CHECK(D[(size_t)i * m + j] == 0.0f && D[(size_t)j * m + i] == 0.0f);
    CHECK(radm_transfer_rel_fro(Tp, (const float *const *)Dp, m, 1) < 0.1);
    free(D);
    free(T);
    radm_compressed_free(&c);
}

/* Both split rules: clamp aims the dense part at min(T, thr), zero at 0,
 * and either way the sparse part stores what the dense decode leaves, so
 * dense + sparse is T at every stored entry (to binary32 rounding, SPEC 9.4);
 * before, the stored value was T (zero) or T - thr (clamp) and the dense
 * decode there (BC1 cannot always reach the encoder's aim) was counted on
 * top. Both decode within bounds. */
static void test_split_rules(void)
{
    ensure_scenes();
    const uint32_t m = scene.m;
    radm_compress_options o;
    memset(&o, 0, sizeof o);
    /* an explicit threshold with some entries above it */
    float mx = 0;
    for (size_t e = 0; e < (size_t)m * m; e++) mx = scene.T[0][e] > mx ? scene.T[0][e] : mx;
    o.threshold = 0.3 * mx;
    float *D[3];
    for (int k = 0; k < 3; k++) D[k] = malloc((size_t)m * m * sizeof(float));
    for (int rule = RADM_SPLIT_ZERO; rule <= RADM_SPLIT_CLAMP; rule++) {
        o.split = (radm_split)rule;
        radm_compressed c;
        double rms;
        CHECK_EQ_INT(run(&scene, 3, &o, &c, NULL, &rms, NULL), RADM_OK);
        CHECK(c.nnz > 0);
        CHECK(c.threshold == (float)o.threshold);
        CHECK_MSG(rms < 0.01, "split %d rms %g", rule, rms);
        for (uint32_t k = 0; k < 3; k++) CHECK(c.vmax[k] <= (float)o.threshold * 1.25f);
        CHECK_EQ_INT(radm_compressed_decode(&c, D), RADM_OK);
        double worst = 0.0, old_worst = 0.0;
        int negative = 0;
        for (uint32_t r = 0; r < m; r++)
            for (uint32_t k = c.row_start[r]; k < c.row_start[r + 1]; k++) {
                const size_t off = (size_t)c.perm[r] * m + c.perm[c.col[k]];
                for (uint32_t ch = 0; ch < 3; ch++) {
                    const double t = scene.T[ch][off], d = D[ch][off], v = c.value[(size_t)k * 3 + ch];
                    worst = fmax(worst, fabs(d - t) / fmax(t, 1e-30));
                    /* the old file held T (zero) or T - thr (clamp): off by the
                     * dense decode there less what it aimed at */
                    const double dense = d - v, aim = rule == RADM_SPLIT_ZERO ? 0.0 : fmin(t, o.threshold);
                    old_worst = fmax(old_worst, fabs(dense - aim) / o.threshold);
                    negative += v < 0.0;
                }
            }
        printf(
            "split %s: %u sparse entries, dense + sparse vs T at them: worst %.3g relative (the old rule: %.3g "
            "of the threshold); %d negative residuals\n",
            rule == RADM_SPLIT_ZERO ? "zero" : "clamp", c.nnz, worst, old_worst, negative);
        CHECK_MSG(worst <= 2.5e-7, "split %d: dense + sparse off T by %.3g at a stored entry", rule, worst);
        /* CSR columns strictly increasing within rows */
        for (uint32_t rr = 0; rr < m; rr++)
            for (uint32_t k = c.row_start[rr] + 1; k < c.row_start[rr + 1]; k++) CHECK(c.col[k] > c.col[k - 1]);
        radm_compressed_free(&c);
    }
    for (int k = 0; k < 3; k++) free(D[k]);
}

static void test_not_finite_refused(void)
{
    const uint32_t m = 8;
    float T[64];
    for (int i = 0; i < 64; i++) T[i] = 0.01f;
    T[8 * 3 + 5] = NAN;
    const float *Tp[1] = {T};
    radm_compressed c;
    radm_error err;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_compress(Tp, m, 1, NULL, NULL, &c, &err), RADM_ERROR_NOT_FINITE);
    CHECK(strstr(err.message, "row 3 column 5") != NULL);
    CHECK(c.blocks == NULL);
    radm_compressed_free(&c);
    T[8 * 3 + 5] = INFINITY;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_compress(Tp, m, 1, NULL, NULL, &c, &err), RADM_ERROR_NOT_FINITE);
    radm_compressed_free(&c);
    /* bad arguments */
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_compress(Tp, m, 2, NULL, NULL, &c, &err), RADM_ERROR_INVALID_ARGUMENT);
    radm_compress_options o;
    memset(&o, 0, sizeof o);
    o.threshold = -1.0;
    T[8 * 3 + 5] = 0.0f;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_compress(Tp, m, 1, NULL, &o, &c, &err), RADM_ERROR_INVALID_ARGUMENT);
    uint32_t bad[8] = {0, 1, 2, 3, 4, 5, 6, 6};
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_compress(Tp, m, 1, bad, NULL, &c, &err), RADM_ERROR_INVALID_ARGUMENT);
    radm_compressed_free(&c);
}

/* N not a multiple of 4: the padding decodes away and zeros stay zero. */
static void test_odd_size(void)
{
    const uint32_t m = 13;
    float T[169];
    for (uint32_t i = 0; i < m; i++)
        for (uint32_t j = 0; j < m; j++) T[i * m + j] = (i == j) ? 0.0f : 0.02f * (float)(1 + (i + j) % 5);
    const float *Tp[1] = {T};
    radm_compressed c;
    radm_error err;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_compress(Tp, m, 1, NULL, NULL, &c, &err), RADM_OK);
    CHECK_EQ_INT(c.padded, 16);
    float D[169];
    float *Dp[1] = {D};
    radm_compressed_decode(&c, Dp);
    for (uint32_t i = 0; i < m; i++) CHECK(D[i * m + i] == 0.0f);
    double fro = radm_transfer_rel_fro(Tp, (const float *const *)Dp, m, 1);
    /* five distinct levels and zeros in 4x4 blocks: more than BC1's four
     * palette entries, measured 0.116 */
    CHECK_MSG(fro < 0.15, "rel fro %g", fro);
    radm_compressed_free(&c);
}

/* Edge tiles are clipped to the padded size; the cut into tiles changes
 * nothing in the decoded transfer. */
static void test_clipped_tiles(void)
{
    const uint32_t m = 18; /* padded 20: tiles of 8 give 8, 8, 4 */
    float T[18 * 18], A[18 * 18], B[18 * 18];
    for (uint32_t i = 0; i < m; i++)
        for (uint32_t j = 0; j < m; j++) T[i * m + j] = i == j ? 0.0f : 0.01f / (1.0f + (float)((i * 7 + j * 3) % 11));
    const float *Tp[1] = {T};
    float *Ap[1] = {A}, *Bp[1] = {B};
    radm_compress_options o;
    memset(&o, 0, sizeof o);
    o.threshold = INFINITY;
    radm_compressed a, b;
    radm_error err;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_compress(Tp, m, 1, NULL, &o, &a, &err), RADM_OK);
    o.tile_size = 8;
    CHECK_EQ_INT(radm_compress(Tp, m, 1, NULL, &o, &b, &err), RADM_OK);
    CHECK_EQ_INT(a.tiles_per_side, 1);
    CHECK_EQ_INT(b.tiles_per_side, 3);
    CHECK_EQ_INT(b.blocks_bytes, a.blocks_bytes); /* every tile has transfer */
    /* tile (2, 0) is 4 wide and 8 high: 2 blocks; tile (2, 2) one block */
    CHECK_EQ_INT(b.tile_offset[2 * 3 + 2], b.blocks_bytes - 8);
    radm_compressed_decode(&a, Ap);
    radm_compressed_decode(&b, Bp);
    CHECK(memcmp(A, B, sizeof A) == 0);
    radm_compressed_free(&a);
    radm_compressed_free(&b);
}

static void test_orders_are_permutations(void)
{
    ensure_scenes();
    const uint32_t m = scene.m;
    uint32_t *perm = malloc(m * sizeof *perm);
    uint8_t *seen = malloc(m);
    for (int o = RADM_ORDER_NONE; o <= RADM_ORDER_SIMILARITY; o++) {
        radm_error err;
        memset(&err, 0, sizeof err);
        CHECK_EQ_INT(radm_reorder((radm_order)o, m, (const float(*)[3])scene.centre, scene.axis,
                                  (const float *const *)scene.T, 3, perm, &err),
                     RADM_OK);
        memset(seen, 0, m);
        int ok = 1;
        for (uint32_t s = 0; s < m; s++) {
            if (perm[s] >= m || seen[perm[s]])
                ok = 0;
            else
                seen[perm[s]] = 1;
        }
        CHECK_MSG(ok, "order %s is not a permutation", radm_order_name((radm_order)o));
    }
    /* spatial: patches of one axis are contiguous */
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_reorder(RADM_ORDER_SPATIAL, m, (const float(*)[3])scene.centre, scene.axis, NULL, 0, perm, &err);
    int changes = 0;
    for (uint32_t s = 1; s < m; s++) changes += scene.axis[perm[s]] != scene.axis[perm[s - 1]];
    CHECK_EQ_INT(changes, 4);
    free(perm);
    free(seen);
    synth_free(&scene);
    synth_free(&grey_scene);
}

RADM_TESTS(test_default_error_bounds, test_row_feed, test_threads_same_bytes, test_grey_one_channel,
           test_no_sparse_above_max, test_empty_tiles_absent, test_split_rules, test_not_finite_refused, test_odd_size,
           test_clipped_tiles, test_orders_are_permutations)
