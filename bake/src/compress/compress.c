/* compress.c: threshold split, log encoding, BC1 tiles and the sparse part
 * (radm_compress.h), plus the decode back and the error figures. */
#include "radm_compress.h"

#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include "radm_linalg.h"
#include "radm/logcode.h"

#include "logcode_encode.h"
#include "radm_common.h"
#include "radm_parallel.h"

#define DEFAULT_TILE     4096u
#define DEFAULT_BUDGET   0.53
#define SAMPLE_ENTRIES   2000000u /* entries looked at for quantiles */
#define TRIAL_BLOCK_ROWS 24u      /* block rows encoded per trial */

/* Everything one block needs; read-only while workers run. */
typedef struct enc_ctx {
    const float *const *T;
    uint32_t m, channels, padded, bw; /* bw: blocks per image row */
    const uint32_t *perm;
    radm_split split;
    float thr;
    float vmax[3], L[3];
    float tables[3][256];        /* per IMAGE channel (grey: all three are channel 0's) */
    radm_logcode_coder coder[3]; /* per data channel: vmax[c], L[c] */
    float weight[3];             /* per image channel */
    radm_bc1_encoder encoder;
    int sse2_only; /* radm_compress_options.sse2_only */
    radm_bc1_decoder rule;
    float *colw;    /* per storage column (padded entries 0): sender weight,
                              mean 1 over the m columns; NULL: all 1 */
    float *roww[2]; /* the row corrections' feeds, like colw; NULL: not given */
    /* The rows this process holds: all of them ([0, m), T in patch order),
     * or with dist a slab of storage rows (radm_compress_dist_run) */
    const radm_compress_dist *dist;
    uint32_t r0, r1;   /* storage rows [r0, r1) */
    uint32_t by0, by1; /* block rows [by0, by1) */
    uint32_t *inv;     /* dist: patch -> storage position (the patch-order samples) */
    uint64_t nnz;      /* entries above the chosen threshold (dense_stats' count) */
    uint32_t threads;  /* for radm_parallel_for and encode_all: 1..64 */
    int corrections;   /* row corrections into the sparse part (automatic threshold only) */
} enc_ctx;

/* The same result on every process (one process: rc itself). */
static radm_result agree(const enc_ctx *x, radm_result rc) { return x->dist ? x->dist->agree(x->dist->user, rc) : rc; }

/* Per block-row tallies, reduced in row order so any thread count gives the
 * same doubles. */
typedef struct row_tally {
    double sum_dense[3], sum_dec[3];
    uint64_t above[3], below[3], flushed[3], negative[3];
} row_tally;

static int image_channel_of(uint32_t channels, int c) { return channels == 3 ? c : 1; }

/* Splits one entry: t[c] the original (negatives as 0), dense[c] what the
 * encoder aims the dense part at, sparse[c] what would complete that aim;
 * returns 1 when the entry goes to the sparse part. (The file stores the
 * residual after the dense decode instead, sparse_residual; the threshold
 * trials still estimate with sparse[c].) */
static int split_entry(const enc_ctx *x, const float t[3], float dense[3], float sparse[3])
{
    float e = 0.0f;
    for (uint32_t c = 0; c < x->channels; c++) e = t[c] > e ? t[c] : e;
    int sp = e > x->thr;
    for (uint32_t c = 0; c < x->channels; c++) {
        if (!sp) {
            dense[c] = t[c];
            sparse[c] = 0.0f;
        } else if (x->split == RADM_SPLIT_ZERO) {
            dense[c] = 0.0f;
            sparse[c] = t[c];
        } else {
            dense[c] = t[c] < x->thr ? t[c] : x->thr;
            sparse[c] = t[c] > x->thr ? t[c] - x->thr : 0.0f;
        }
    }
    return sp;
}

static void read_entry(const enc_ctx *x, uint32_t r, uint32_t col, float t[3], uint64_t *neg)
{
    const float *const *T = x->dist ? x->dist->rows : x->T;
    size_t off = x->dist ? (size_t)(r - x->r0) * x->m + col : (size_t)x->perm[r] * x->m + x->perm[col];
    for (uint32_t c = 0; c < x->channels; c++) {
        float v = T[c][off];
        if (v < 0.0f) {
            v = 0.0f;
            if (neg) neg[c]++;
        }
        t[c] = v;
    }
}

/* What the dense part decodes to at storage (r, col) (binary32, per
 * channel), from the block image of this process's block rows (row-major, bw
 * blocks each, from block row by0): the sparse part stores T minus this, so
 * that dense + sparse is T at every stored entry (SPEC 9.4). dec caches the
 * last block decoded (*at its index, SIZE_MAX none): a row's sparse entries
 * often share blocks. */
typedef struct dense_at_cache {
    size_t at;
    uint8_t dec[16][3];
} dense_at_cache;

static void dense_decoded_at(const enc_ctx *x, const uint8_t *image, const float tab[3][256], uint32_t r, uint32_t col,
                             dense_at_cache *cache, float out[3])
{
    const size_t b = (size_t)(r / 4 - x->by0) * x->bw + col / 4;
    if (cache->at != b) {
        radm_bc1_decode_block(image + b * 8, x->rule, cache->dec);
        cache->at = b;
    }
    const uint8_t *code = cache->dec[(r % 4) * 4 + col % 4];
    for (uint32_t c = 0; c < x->channels; c++) out[c] = tab[c][code[image_channel_of(x->channels, (int)c)]];
}

/* The sparse values of entry t at (r, col): the residual after the dense
 * part's decode (any sign; float32 rounding aside, dense + sparse = t). */
static void sparse_residual(const enc_ctx *x, const uint8_t *image, const float tab[3][256], uint32_t r, uint32_t col,
                            const float t[3], dense_at_cache *cache, float *value)
{
    float d[3];
    dense_decoded_at(x, image, tab, r, col, cache, d);
    for (uint32_t c = 0; c < x->channels; c++) value[c] = t[c] - d[c];
}

/* SPEC 8.1: texels past M (the padding of the last block row and column)
 * must decode to exactly black. An encoder minimising the error may put a
 * colour there (their error weight is nothing); then the block goes to the
 * 3-colour mode (c0 <= c1), whose index 3 is black on every rule, with the
 * other texels re-indexed to the nearest of the three colours in the linear
 * domain the radiosity sees. Only edge blocks can need it. */
static void force_padding_black(const enc_ctx *x, uint8_t blk[8], const uint16_t pad, const float lin[16][3])
{
    uint8_t dec[16][3];
    radm_bc1_decode_block(blk, x->rule, dec);
    int bad = 0;
    for (int t = 0; t < 16; t++)
        if ((pad >> t & 1u) && (dec[t][0] | dec[t][1] | dec[t][2])) bad = 1;
    if (!bad) return;
    uint16_t c0 = (uint16_t)(blk[0] | blk[1] << 8), c1 = (uint16_t)(blk[2] | blk[3] << 8);
    if (c0 > c1) {
        uint16_t tmp = c0;
        c0 = c1;
        c1 = tmp;
    }
    uint8_t pal[4][3];
    radm_bc1_palette(c0, c1, x->rule, pal);
    uint32_t idx = 0;
    for (int t = 0; t < 16; t++) {
        uint32_t best = 3;
        if (!(pad >> t & 1u)) {
            double best_e = INFINITY;
            for (uint32_t i = 0; i < 4; i++) {
                double e = 0;
                for (int k = 0; k < 3; k++) {
                    double d = (double)x->tables[k][pal[i][k]] - (double)lin[t][k];
                    e += (double)x->weight[k] * d * d;
                }
                if (e < best_e) {
                    best_e = e;
                    best = i;
                }
            }
        }
        idx |= best << (2 * t);
    }
    blk[0] = (uint8_t)(c0 & 0xff);
    blk[1] = (uint8_t)(c0 >> 8);
    blk[2] = (uint8_t)(c1 & 0xff);
    blk[3] = (uint8_t)(c1 >> 8);
    for (int b = 0; b < 4; b++) blk[4 + b] = (uint8_t)(idx >> (8 * b));
}

/* Encodes block row by (all blocks across) into dst (bw * 8 bytes). */
static radm_result encode_block_row(const enc_ctx *x, uint32_t by, uint8_t *dst, row_tally *tally)
{
    memset(tally, 0, sizeof *tally);
    for (uint32_t bx = 0; bx < x->bw; bx++) {
        uint8_t codes[16][3];
        float lin[16][3];
        uint16_t pad = 0;
        for (int ty = 0; ty < 4; ty++)
            for (int tx = 0; tx < 4; tx++) {
                int t = ty * 4 + tx;
                uint32_t r = by * 4 + (uint32_t)ty, col = bx * 4 + (uint32_t)tx;
                float tv[3] = {0, 0, 0}, dense[3] = {0, 0, 0}, sparse[3];
                if (r < x->m && col < x->m) {
                    read_entry(x, r, col, tv, tally->negative);
                    split_entry(x, tv, dense, sparse);
                } else {
                    pad |= (uint16_t)(1u << t);
                }
                for (uint32_t c = 0; c < x->channels; c++) {
                    int above, below, flushed;
                    uint8_t q = logcode_encode_inline(&x->coder[c], dense[c], &above, &below, &flushed);
                    tally->above[c] += (uint64_t)above;
                    tally->below[c] += (uint64_t)(below && !flushed);
                    tally->flushed[c] += (uint64_t)flushed;
                    tally->sum_dense[c] += dense[c];
                    if (x->channels == 3) {
                        codes[t][c] = q;
                        lin[t][c] = dense[c];
                    } else {
                        codes[t][0] = codes[t][1] = codes[t][2] = q;
                        lin[t][0] = lin[t][1] = lin[t][2] = dense[0];
                    }
                }
            }
        uint8_t *blk = dst + (size_t)bx * 8;
        radm_result res = radm_bc1_encode_block_paths(x->encoder, x->rule, (const uint8_t(*)[3])codes,
                                                      (const float(*)[3])lin, x->tables, x->weight,
                                                      x->colw ? x->colw + (size_t)bx * 4 : NULL, x->sse2_only, blk);
        if (res != RADM_OK) return res;
        if (pad) force_padding_black(x, blk, pad, (const float(*)[3])lin);
        uint8_t dec[16][3];
        radm_bc1_decode_block(blk, x->rule, dec);
        for (int t = 0; t < 16; t++)
            for (uint32_t c = 0; c < x->channels; c++) {
                int k = image_channel_of(x->channels, (int)c);
                tally->sum_dec[c] += x->tables[k][dec[t][k]];
            }
    }
    return RADM_OK;
}

typedef struct enc_job {
    const enc_ctx *x;
    uint8_t *image;      /* bh * bw blocks */
    row_tally *tallies;  /* per block row */
    radm_result *result; /* per block row */
} enc_job;

/* Task t: block row by0 + t. */
static void enc_task(void *arg, uint32_t t)
{
    enc_job *j = arg;
    const uint32_t by = j->x->by0 + t;
    j->result[t] = encode_block_row(j->x, by, j->image + (size_t)t * j->x->bw * 8, &j->tallies[t]);
}

/* Every block row, over threads; the first failing row's result (rows are
 * independent: the same bytes for any thread count). */
static radm_result encode_all(const enc_ctx *x, uint32_t threads, uint8_t *image, row_tally *tallies)
{
    const uint32_t bh = x->by1 > x->by0 ? x->by1 - x->by0 : 0;
    radm_result *result = malloc(sizeof(radm_result) * (bh ? bh : 1));
    if (!result) return RADM_ERROR_OUT_OF_MEMORY;
    enc_job j = {x, image, tallies, result};
    radm_parallel_for(enc_task, &j, bh, threads ? threads : 1);
    radm_result r = RADM_OK;
    for (uint32_t t = 0; t < bh && r == RADM_OK; t++) r = result[t];
    free(result);
    return r;
}

static void set_tables(enc_ctx *x)
{
    float t[3][256];
    for (uint32_t c = 0; c < x->channels; c++) {
        radm_logcode_table(x->vmax[c], x->L[c], t[c]);
        radm_logcode_coder_init(&x->coder[c], x->vmax[c], x->L[c]);
    }
    for (int k = 0; k < 3; k++) {
        int dc = x->channels == 3 ? k : 0;
        memcpy(x->tables[k], t[dc], sizeof t[dc]);
        x->weight[k] = (x->channels == 3 || k == 1) ? 1.0f : 0.0f;
    }
}

/* ---- choosing the threshold and the log range ---------------------------- */

/* The value at position k of s[0..n) sorted in descending order (k < n),
 * by quickselect: the same value a full sort would put there (the samples
 * are finite), in linear time instead of a sort per quantile set (these
 * sorts of up to 2M samples, one per channel and threshold candidate, were
 * most of the compression's serial time once the encoder got fast). s is
 * reordered; its multiset is kept, so further calls on it stay exact. */
static float kth_desc(float *s, size_t n, size_t k)
{
    ptrdiff_t lo = 0, hi = (ptrdiff_t)n - 1, kk = (ptrdiff_t)k;
    while (lo < hi) {
        float a = s[lo], b = s[lo + (hi - lo) / 2], c = s[hi];
        float piv = a > b ? (b > c ? b : (a > c ? c : a)) : (a > c ? a : (b > c ? c : b));
        ptrdiff_t i = lo, j = hi;
        while (i <= j) { /* Hoare: [lo, i) >= piv, (j, hi] <= piv */
            while (s[i] > piv) i++;
            while (s[j] < piv) j--;
            if (i <= j) {
                float t = s[i];
                s[i] = s[j];
                s[j] = t;
                i++;
                j--;
            }
        }
        if (kk <= j)
            hi = j;
        else if (kk >= i)
            lo = i;
        else
            return s[kk]; /* between the parts: equal to the pivot */
    }
    return s[kk];
}

typedef struct trial_result {
    double err;   /* sqrt(rel_fro^2 + rel_rad^2) on the sampled rows */
    double bytes; /* estimated payload bytes */
} trial_result;

/* One sampled block row of a trial: its encode and its four rows' sums. */
typedef struct trial_row {
    uint32_t by;
    double fro_e, fro_r, rad_e, rad_r;
    radm_result result;
} trial_row;

typedef struct trial_job {
    const enc_ctx *x;
    trial_row *rows;
    uint8_t *buf; /* bw * 8 bytes per sampled row */
} trial_job;

static void trial_row_task(void *arg, uint32_t i)
{
    const trial_job *j = arg;
    const enc_ctx *x = j->x;
    trial_row *t = &j->rows[i];
    uint8_t *row = j->buf + (size_t)i * x->bw * 8;
    row_tally tally;
    t->fro_e = t->fro_r = t->rad_e = t->rad_r = 0.0;
    t->result = encode_block_row(x, t->by, row, &tally);
    if (t->result != RADM_OK) return;
    for (int ty = 0; ty < 4; ty++) {
        uint32_t rr = t->by * 4 + (uint32_t)ty;
        if (rr >= x->m) break;
        double be[3] = {0, 0, 0}, br[3] = {1, 1, 1}; /* B = D + T D with D = weight */
        for (uint32_t bx = 0; bx < x->bw; bx++) {
            uint8_t dec[16][3];
            radm_bc1_decode_block(row + (size_t)bx * 8, x->rule, dec);
            for (int tx = 0; tx < 4; tx++) {
                uint32_t col = bx * 4 + (uint32_t)tx;
                if (col >= x->m) break;
                float tv[3], dense[3], sparse[3];
                read_entry(x, rr, col, tv, NULL);
                split_entry(x, tv, dense, sparse);
                for (uint32_t c = 0; c < x->channels; c++) {
                    int k = image_channel_of(x->channels, (int)c);
                    double d = (double)x->tables[k][dec[ty * 4 + tx][k]] + sparse[c];
                    double e = d - tv[c];
                    t->fro_e += e * e;
                    t->fro_r += (double)tv[c] * tv[c];
                    double wj = x->colw ? x->colw[col] : 1.0;
                    be[c] += wj * e;
                    br[c] += wj * tv[c];
                }
            }
        }
        for (uint32_t c = 0; c < x->channels; c++) {
            t->rad_e += be[c] * be[c];
            t->rad_r += br[c] * br[c];
        }
    }
}

/* Encodes the sampled block rows with x and measures the error of dense +
 * sparse against T on their full rows (D = 1 for the radiosity part). The
 * rows run over the threads; their sums are added in row order. */
static radm_result trial(const enc_ctx *x, uint64_t nnz, trial_result *out)
{
    uint32_t bh = x->padded / 4;
    uint32_t step = bh > TRIAL_BLOCK_ROWS ? bh / TRIAL_BLOCK_ROWS : 1;
    uint32_t n = 0;
    for (uint32_t by = step / 2; by < bh; by += step) n += by >= x->by0 && by < x->by1;
    trial_row *rows = calloc(n ? n : 1, sizeof *rows);
    uint8_t *buf = malloc((size_t)(n ? n : 1) * x->bw * 8);
    radm_result st = agree(x, rows && buf ? RADM_OK : RADM_ERROR_OUT_OF_MEMORY);
    if (st != RADM_OK) {
        free(rows);
        free(buf);
        return st;
    }
    n = 0;
    for (uint32_t by = step / 2; by < bh; by += step)
        if (by >= x->by0 && by < x->by1) rows[n++].by = by; /* else another process's rows */
    trial_job job = {x, rows, buf};
    radm_parallel_for(trial_row_task, &job, n, x->threads);
    double fro_e = 0, fro_r = 0, rad_e = 0, rad_r = 0;
    for (uint32_t i = 0; i < n; i++) {
        if (rows[i].result != RADM_OK && st == RADM_OK) st = rows[i].result;
        fro_e += rows[i].fro_e;
        fro_r += rows[i].fro_r;
        rad_e += rows[i].rad_e;
        rad_r += rows[i].rad_r;
    }
    free(rows);
    free(buf);
    if ((st = agree(x, st)) != RADM_OK) return st;
    if (x->dist) {
        double v[4] = {fro_e, fro_r, rad_e, rad_r};
        x->dist->sum(x->dist->user, v, 4);
        fro_e = v[0], fro_r = v[1], rad_e = v[2], rad_r = v[3];
    }
    double rf = fro_r > 0 ? fro_e / fro_r : 0, rr2 = rad_r > 0 ? rad_e / rad_r : 0;
    out->err = sqrt(rf + rr2);
    double dense_bytes = (double)x->padded * x->padded / 2.0;
    out->bytes = dense_bytes + (nnz ? (double)nnz * (4.0 + 4.0 * x->channels) + 4.0 * (x->m + 1.0) : 0.0);
    return RADM_OK;
}

/* Per-channel max of the dense part and the sparse count of every candidate
 * threshold, in one exact pass over T: counts and maxima do not depend on
 * the order, so T is read as it lies (this process's rows, every column),
 * in chunks of rows over the threads. */
#define STATS_ROWS 64u
typedef struct stats_part {
    uint64_t nnz[6];
    float vmax[6][3], tmax[3];
} stats_part;

typedef struct stats_job {
    const enc_ctx *x;
    const float *thr;
    int n_thr;
    stats_part *parts;
} stats_job;

static void stats_task(void *arg, uint32_t task)
{
    const stats_job *j = arg;
    const enc_ctx *x = j->x;
    const float *const *T = x->dist ? x->dist->rows : x->T;
    stats_part *p = &j->parts[task];
    memset(p, 0, sizeof *p);
    const uint32_t rows = x->r1 - x->r0, r0 = task * STATS_ROWS;
    const uint32_t r1 = r0 + STATS_ROWS < rows ? r0 + STATS_ROWS : rows;
    for (size_t e = (size_t)r0 * x->m; e < (size_t)r1 * x->m; e++) {
        float tv[3], m = 0.0f;
        for (uint32_t c = 0; c < x->channels; c++) {
            float v = T[c][e];
            tv[c] = v > 0.0f ? v : 0.0f; /* negatives as 0, as read_entry */
            m = tv[c] > m ? tv[c] : m;
            p->tmax[c] = tv[c] > p->tmax[c] ? tv[c] : p->tmax[c];
        }
        for (int i = 0; i < j->n_thr; i++) {
            if (m > j->thr[i]) {
                p->nnz[i]++;
                continue;
            }
            if (x->split == RADM_SPLIT_ZERO)
                for (uint32_t c = 0; c < x->channels; c++)
                    p->vmax[i][c] = tv[c] > p->vmax[i][c] ? tv[c] : p->vmax[i][c];
        }
    }
}

static radm_result dense_stats(const enc_ctx *x, const float *thr, int n_thr, float (*vmax)[3], uint64_t *nnz)
{
    for (int i = 0; i < n_thr; i++) {
        nnz[i] = 0;
        for (int c = 0; c < 3; c++) vmax[i][c] = 0.0f;
    }
    float tmax[3] = {0, 0, 0};
    const uint32_t tasks = (x->r1 - x->r0 + STATS_ROWS - 1) / STATS_ROWS;
    stats_part *parts = malloc((tasks ? tasks : 1) * sizeof *parts);
    radm_result st = agree(x, parts ? RADM_OK : RADM_ERROR_OUT_OF_MEMORY);
    if (st != RADM_OK) {
        free(parts);
        return st;
    }
    stats_job job = {x, thr, n_thr, parts};
    radm_parallel_for(stats_task, &job, tasks, x->threads);
    for (uint32_t t = 0; t < tasks; t++)
        for (uint32_t c = 0; c < x->channels; c++) {
            tmax[c] = parts[t].tmax[c] > tmax[c] ? parts[t].tmax[c] : tmax[c];
            for (int i = 0; i < n_thr; i++)
                vmax[i][c] = parts[t].vmax[i][c] > vmax[i][c] ? parts[t].vmax[i][c] : vmax[i][c];
        }
    for (uint32_t t = 0; t < tasks; t++)
        for (int i = 0; i < n_thr; i++) nnz[i] += parts[t].nnz[i];
    free(parts);
    if (x->dist) { /* max and counts: exact, in any order */
        x->dist->sum_u64(x->dist->user, nnz, n_thr);
        x->dist->max(x->dist->user, &vmax[0][0], 3 * n_thr);
        x->dist->max(x->dist->user, tmax, 3);
    }
    if (x->split != RADM_SPLIT_ZERO)
        for (int i = 0; i < n_thr; i++)
            for (uint32_t c = 0; c < x->channels; c++) vmax[i][c] = tmax[c] < thr[i] ? tmax[c] : thr[i];
    return RADM_OK;
}

/* Candidate smallest-kept values of each channel: quantiles of the positive
 * dense values (from a deterministic sample). */
#define N_LFRAC 4
static const double lfrac[N_LFRAC] = {0.0, 1e-4, 1e-3, 1e-2};

/* The entries the log-range fit samples (every stride-th in storage order,
 * of this process's rows), read once for all the threshold candidates. */
typedef struct fit_sample {
    float (*tv)[3];
    size_t n;
} fit_sample;

static radm_result fit_sample_make(const enc_ctx *x, fit_sample *fs)
{
    size_t total = (size_t)x->m * x->m;
    size_t stride = total > SAMPLE_ENTRIES ? total / SAMPLE_ENTRIES : 1;
    const size_t e_begin = (size_t)x->r0 * x->m, e_end = (size_t)x->r1 * x->m;
    fs->n = 0;
    fs->tv = malloc((total / stride + 1) * sizeof *fs->tv);
    radm_result st = agree(x, fs->tv ? RADM_OK : RADM_ERROR_OUT_OF_MEMORY);
    if (st != RADM_OK) return st;
    for (size_t e = (e_begin + stride - 1) / stride * stride; e < e_end; e += stride)
        read_entry(x, (uint32_t)(e / x->m), (uint32_t)(e % x->m), fs->tv[fs->n++], NULL);
    return RADM_OK;
}

/* Candidate log ranges for the current threshold and vmax: per channel the
 * quantiles lfrac of the positive dense values of the sample. The
 * quantiles are taken smallest fraction last, each in the part the previous
 * selection left below it (quickselect leaves [k + 1, n) <= s[k]): the same
 * order statistics as separate selections, in a fraction of the work. */
static radm_result fitted_ranges(enc_ctx *x, const fit_sample *fs, float Lc[N_LFRAC][3])
{
    float *s[3] = {NULL, NULL, NULL};
    size_t n[3] = {0, 0, 0};
    radm_result st = RADM_OK;
    for (uint32_t c = 0; c < x->channels; c++)
        if (!(s[c] = malloc((fs->n + 1) * sizeof *s[c]))) st = RADM_ERROR_OUT_OF_MEMORY;
    if ((st = agree(x, st)) != RADM_OK) {
        for (int c = 0; c < 3; c++) free(s[c]);
        return st;
    }
    for (size_t i = 0; i < fs->n; i++) {
        float dense[3], sparse[3];
        split_entry(x, fs->tv[i], dense, sparse);
        for (uint32_t c = 0; c < x->channels; c++)
            if (dense[c] > 0.0f) s[c][n[c]++] = dense[c];
    }
    for (uint32_t c = 0; c < x->channels; c++) {
        if (x->dist) { /* every process's sample: order statistics do not depend on the order */
            size_t all_n = 0;
            float *all = x->dist->all(x->dist->user, s[c], n[c], &all_n);
            free(s[c]);
            s[c] = all;
            n[c] = all_n;
        }
        /* fraction 0: the smallest positive value of the sample */
        float minpos = INFINITY;
        for (size_t i = 0; i < n[c]; i++) minpos = s[c][i] < minpos ? s[c][i] : minpos;
        float vmin_k[N_LFRAC];
        size_t lo = 0; /* s[c][lo..n) holds what is below the last selection */
        for (int k = N_LFRAC - 1; k >= 1; k--) {
            vmin_k[k] = minpos;
            if (n[c] == 0) continue;
            size_t at = (size_t)((1.0 - lfrac[k]) * (double)(n[c] - 1));
            if (at < lo) at = lo; /* cannot happen: lfrac falls with k */
            vmin_k[k] = kth_desc(s[c] + lo, n[c] - lo, at - lo);
            lo = at + 1 < n[c] ? at + 1 : n[c] - 1;
        }
        vmin_k[0] = minpos;
        for (int k = 0; k < N_LFRAC; k++) {
            float vmin = vmin_k[k];
            double L = 25.0;
            if (x->vmax[c] > 0.0f && vmin > 0.0f && vmin < x->vmax[c])
                L = log((double)x->vmax[c] / (double)vmin) * 255.0 / 254.0;
            if (L < 0.5) L = 0.5;
            if (L > 80.0) L = 80.0;
            Lc[k][c] = (float)L;
        }
    }
    for (int c = 0; c < 3; c++) free(s[c]);
    return RADM_OK;
}

/* ---- the whole compression ---------------------------------------------- */

#define FAIL(err, code, ...) radm_error_set(err, code, "", "compress", UINT64_MAX, __VA_ARGS__)

/* The options with their defaults filled in, and the arguments checked. */
static radm_result check_arguments(const float *const *T, uint32_t m, uint32_t channels, size_t entries,
                                   const radm_compress_options *options, radm_compress_options *opt, radm_error *err)
{
    memset(opt, 0, sizeof *opt);
    if (options) *opt = *options;
    if (!T || m == 0 || (channels != 1 && channels != 3))
        return FAIL(err, RADM_ERROR_INVALID_ARGUMENT, "need T, m > 0 and 1 or 3 channels (m %u, channels %u)", m,
                    channels);
    if (m > (1u << 29)) return FAIL(err, RADM_ERROR_TOO_LARGE, "m %u is above the limit %u", m, 1u << 29);
    for (uint32_t c = 0; c < channels; c++)
        if (!T[c]) return FAIL(err, RADM_ERROR_INVALID_ARGUMENT, "channel %u is missing", c);
    if (opt->split == 0) opt->split = RADM_SPLIT_ZERO;
    if (opt->log_range == RADM_LOG_RANGE_DEFAULT) opt->log_range = RADM_LOG_RANGE_FITTED;
    if (opt->encoder == RADM_BC1_ENCODER_DEFAULT) opt->encoder = RADM_BC1_ENCODER_RADM;
    if (opt->decoder == RADM_BC1_DECODER_INVALID) opt->decoder = RADM_BC1_DECODER_D3D10;
    if (opt->max_bytes_per_entry <= 0.0) opt->max_bytes_per_entry = DEFAULT_BUDGET;
    if ((int)opt->split < 0 || opt->split >= RADM_SPLIT_MAX_ENUM || (int)opt->log_range < 0 ||
        opt->log_range >= RADM_LOG_RANGE_MAX_ENUM || (int)opt->encoder < 0 ||
        opt->encoder >= RADM_BC1_ENCODER_MAX_ENUM || !radm_bc1_decoder_valid((int)opt->decoder) ||
        !(opt->threshold >= 0.0) || opt->tile_size % 4 != 0 || opt->tile_size > 16384)
        return FAIL(err, RADM_ERROR_INVALID_ARGUMENT,
                    "bad option (split %u, threshold sign/NaN, tile size %u, or enum %u)", (uint32_t)opt->split,
                    opt->tile_size, (uint32_t)opt->encoder);
    /* NaN or Inf is a bake error, never encoded: say where. */
    for (uint32_t c = 0; c < channels; c++)
        for (size_t e = 0; e < entries; e++)
            if (!isfinite(T[c][e])) {
                radm_error_set(err, RADM_ERROR_NOT_FINITE, "", "transfer", UINT64_MAX,
                               "channel %u row %u column %u is %s", c, (uint32_t)(e / m), (uint32_t)(e % m),
                               isnan(T[c][e]) ? "NaN" : "infinite");
                return RADM_ERROR_NOT_FINITE;
            }
    return RADM_OK;
}

/* out->perm: the caller's permutation (checked) or the identity. */
static radm_result set_permutation(const uint32_t *perm, uint32_t m, radm_compressed *out, radm_error *err)
{
    out->perm = malloc((size_t)m * sizeof *out->perm);
    if (!out->perm) return FAIL(err, RADM_ERROR_OUT_OF_MEMORY, "no memory for %u patches", m);
    if (!perm) {
        for (uint32_t s = 0; s < m; s++) out->perm[s] = s;
        return RADM_OK;
    }
    uint8_t *seen = calloc(m, 1);
    if (!seen) return FAIL(err, RADM_ERROR_OUT_OF_MEMORY, "no memory");
    for (uint32_t s = 0; s < m; s++) {
        if (perm[s] >= m || seen[perm[s]]) {
            free(seen);
            return FAIL(err, RADM_ERROR_INVALID_ARGUMENT, "perm is not a permutation (position %u holds %u, m %u)", s,
                        perm[s], m);
        }
        seen[perm[s]] = 1;
        out->perm[s] = perm[s];
    }
    free(seen);
    return RADM_OK;
}

/* *out: weights in patch order as storage order, normalised to mean 1
 * (NULL when there are none or they sum to 0). */
static radm_result storage_weights(const enc_ctx *x, const float *weight, const char *what, float **out,
                                   radm_error *err)
{
    *out = NULL;
    if (!weight) return RADM_OK;
    double sum = 0.0;
    for (uint32_t j = 0; j < x->m; j++) {
        float w = weight[j];
        if (!isfinite(w) || w < 0.0f)
            return FAIL(err, RADM_ERROR_INVALID_ARGUMENT, "%s of patch %u is not finite and >= 0", what, j);
        sum += w;
    }
    if (sum <= 0.0) return RADM_OK;
    float *o = calloc(x->padded, sizeof *o);
    if (!o) return FAIL(err, RADM_ERROR_OUT_OF_MEMORY, "no memory");
    for (uint32_t sidx = 0; sidx < x->m; sidx++) o[sidx] = (float)((double)weight[x->perm[sidx]] * x->m / sum);
    *out = o;
    return RADM_OK;
}

/* x->colw and x->roww from the options. */
static radm_result set_sender_weights(enc_ctx *x, const radm_compress_options *opt, radm_error *err)
{
    radm_result r = storage_weights(x, opt->sender_weight, "sender weight", &x->colw, err);
    for (int k = 0; k < 2 && r == RADM_OK; k++) r = storage_weights(x, opt->row_feed[k], "row feed", &x->roww[k], err);
    return r;
}

/* Threshold candidates: the caller's, or +INFINITY (nothing sparse) and the
 * values above which a given fraction of the entries lie (max over
 * channels, from a deterministic sample). */
static radm_result threshold_candidates(const enc_ctx *x, double threshold, float thr[6], int *n_thr, radm_error *err)
{
    *n_thr = 0;
    if (threshold > 0.0) {
        thr[(*n_thr)++] = isinf(threshold) ? INFINITY : (float)threshold;
        return RADM_OK;
    }
    static const double frac[3] = {1e-4, 5e-4, 2e-3};
    size_t total = (size_t)x->m * x->m;
    size_t stride = total > SAMPLE_ENTRIES ? total / SAMPLE_ENTRIES : 1;
    size_t n = 0;
    float *s = malloc((total / stride + 1) * sizeof *s);
    if (agree(x, s ? RADM_OK : RADM_ERROR_OUT_OF_MEMORY) != RADM_OK) {
        free(s);
        return FAIL(err, RADM_ERROR_OUT_OF_MEMORY, "no memory");
    }
    if (!x->dist) {
        for (size_t e = 0; e < total; e += stride) {
            float v = 0.0f;
            for (uint32_t c = 0; c < x->channels; c++) v = x->T[c][e] > v ? x->T[c][e] : v;
            s[n++] = v;
        }
    } else {
        /* the same entries (every stride-th in patch order) from this
         * process's storage rows, then every process's */
        for (uint32_t r = x->r0; r < x->r1; r++) {
            const size_t e0 = (size_t)x->perm[r] * x->m;
            for (size_t e = (e0 + stride - 1) / stride * stride; e < e0 + x->m; e += stride) {
                const size_t off = (size_t)(r - x->r0) * x->m + x->inv[e - e0];
                float v = 0.0f;
                for (uint32_t c = 0; c < x->channels; c++) v = x->dist->rows[c][off] > v ? x->dist->rows[c][off] : v;
                s[n++] = v;
            }
        }
        size_t all_n = 0;
        float *all = x->dist->all(x->dist->user, s, n, &all_n);
        memcpy(s, all, all_n * sizeof *s);
        free(all);
        n = all_n;
    }
    thr[(*n_thr)++] = INFINITY;
    for (int k = 0; k < 3; k++) {
        size_t at = (size_t)(frac[k] * (double)n);
        float q = at < n ? kth_desc(s, n, at) : 0.0f;
        /* midway to the next smaller sample: a threshold equal to an entry
         * put that entry on either side by float rounding (the distributed
         * bake's transfer, equal to 1e-7, moved one entry of 0.035 out of
         * the sparse part: 1.2% of the matrix) */
        float below = 0.0f;
        for (size_t e = at + 1; e < n; e++)
            if (s[e] < q && s[e] > below) below = s[e];
        if (below > 0.0f) q = 0.5f * (q + below);
        if (at < n && q > 0.0f && q < thr[*n_thr - 1]) thr[(*n_thr)++] = q;
    }
    free(s);
    return RADM_OK;
}

/* For each threshold the best log range on the trial rows; then the
 * threshold with the least error times bytes within the byte budget. Leaves
 * x->thr, x->L, x->vmax and the tables set to the choice. */
static radm_result choose_settings(enc_ctx *x, const radm_compress_options *opt, const float *thr_cand, int n_thr,
                                   radm_error *err)
{
    const uint32_t m = x->m, channels = x->channels;
    double best_score = INFINITY, best_bytes = INFINITY;
    int have_best = 0, have_in_budget = 0;
    float best_thr = thr_cand[0], best_L[3] = {25, 25, 25}, best_vmax[3] = {0, 0, 0};
    radm_bc1_encoder final_encoder = x->encoder;
    x->encoder = RADM_BC1_ENCODER_STB; /* trials compare settings, fast encoder suffices */
    float cand_vmax[6][3];
    uint64_t cand_nnz[6];
    if (dense_stats(x, thr_cand, n_thr, cand_vmax, cand_nnz) != RADM_OK)
        return FAIL(err, RADM_ERROR_OUT_OF_MEMORY, "no memory");
    fit_sample fs = {NULL, 0};
    if (opt->log_range != RADM_LOG_RANGE_PAPER) {
        radm_result r = fit_sample_make(x, &fs);
        if (r != RADM_OK) {
            free(fs.tv);
            return FAIL(err, r, "no memory");
        }
    }
    uint64_t best_nnz = 0;
    for (int i = 0; i < n_thr; i++) {
        uint64_t nnz = cand_nnz[i];
        /* a candidate over the byte budget once one within it is known can
         * never be taken: no trials for it */
        double bytes0 =
            (double)x->padded * x->padded / 2.0 + (nnz ? (double)nnz * (4.0 + 4.0 * channels) + 4.0 * (m + 1.0) : 0.0);
        if ((have_in_budget && bytes0 > opt->max_bytes_per_entry * (double)m * (double)m) || nnz > UINT32_MAX) continue;
        x->thr = thr_cand[i];
        for (uint32_t c = 0; c < channels; c++) x->vmax[c] = cand_vmax[i][c];
        float Lc[N_LFRAC][3];
        int nL = 1;
        if (opt->log_range == RADM_LOG_RANGE_PAPER) {
            for (uint32_t c = 0; c < channels; c++) Lc[0][c] = RADM_LOGCODE_PAPER_RANGE;
        } else {
            radm_result r = fitted_ranges(x, &fs, Lc);
            if (r != RADM_OK) {
                free(fs.tv);
                return FAIL(err, r, "no memory");
            }
            nL = N_LFRAC;
        }
        double e_best = INFINITY;
        int k_best = 0;
        trial_result tr = {0, 0};
        for (int k = 0; k < nL && (n_thr > 1 || nL > 1); k++) {
            for (uint32_t c = 0; c < channels; c++) x->L[c] = Lc[k][c];
            set_tables(x);
            radm_result r = trial(x, nnz, &tr);
            if (r != RADM_OK) {
                free(fs.tv);
                return FAIL(err, r, "trial encode failed");
            }
            if (tr.err < e_best) {
                e_best = tr.err;
                k_best = k;
            }
        }
        if (n_thr == 1 && nL == 1) e_best = 0.0;
        double bytes =
            (double)x->padded * x->padded / 2.0 + (nnz ? (double)nnz * (4.0 + 4.0 * channels) + 4.0 * (m + 1.0) : 0.0);
        int in_budget = bytes <= opt->max_bytes_per_entry * (double)m * (double)m;
        double score = e_best * bytes;
        int take = 0;
        if (!have_best)
            take = 1;
        else if (in_budget && !have_in_budget)
            take = 1;
        else if (in_budget == have_in_budget) {
            if (in_budget)
                take = score < best_score;
            else
                take = bytes < best_bytes;
        }
        if (nnz > UINT32_MAX) take = 0;
        if (take) {
            have_best = 1;
            have_in_budget = in_budget;
            best_score = score;
            best_bytes = bytes;
            best_thr = x->thr;
            best_nnz = nnz;
            for (uint32_t c = 0; c < channels; c++) {
                best_L[c] = Lc[k_best][c];
                best_vmax[c] = x->vmax[c];
            }
        }
    }
    free(fs.tv);
    if (!have_best) return FAIL(err, RADM_ERROR_TOO_LARGE, "more than 2^32 - 1 sparse entries");
    x->encoder = final_encoder;
    x->thr = best_thr;
    x->nnz = best_nnz;
    for (uint32_t c = 0; c < channels; c++) {
        x->L[c] = best_L[c];
        x->vmax[c] = best_vmax[c];
    }
    set_tables(x);
    return RADM_OK;
}

/* The full encode into *image (block rows over threads), the tallies into
 * out, and vmax rescaled so the decoded dense part keeps each channel's
 * total. */
static radm_result encode_image(const enc_ctx *x, const radm_compress_options *opt, radm_compressed *out,
                                uint8_t **image, radm_error *err)
{
    uint32_t bh = x->by1 - x->by0; /* this process's block rows */
    *image = malloc((size_t)(bh ? bh : 1) * x->bw * 8);
    row_tally *tallies = calloc(bh ? bh : 1, sizeof *tallies);
    radm_result r = agree(x, *image && tallies ? RADM_OK : RADM_ERROR_OUT_OF_MEMORY);
    if (r != RADM_OK) {
        free(tallies);
        return FAIL(err, RADM_ERROR_OUT_OF_MEMORY, "no memory for %u x %u blocks", bh, x->bw);
    }
    r = agree(x, encode_all(x, x->threads, *image, tallies));
    if (r != RADM_OK) {
        free(tallies);
        return FAIL(err, r, "BC1 encoder %u failed or is not in this build", (uint32_t)x->encoder);
    }
    double sd[3] = {0, 0, 0}, sdec[3] = {0, 0, 0};
    for (uint32_t by = 0; by < bh; by++)
        for (uint32_t c = 0; c < x->channels; c++) {
            sd[c] += tallies[by].sum_dense[c];
            sdec[c] += tallies[by].sum_dec[c];
            out->above_vmax[c] += tallies[by].above[c];
            out->below_range[c] += tallies[by].below[c];
            out->flushed_zero[c] += tallies[by].flushed[c];
            out->negative[c] += tallies[by].negative[c];
        }
    free(tallies);
    if (x->dist) { /* the processes' sums, in process order */
        x->dist->sum(x->dist->user, sd, 3);
        x->dist->sum(x->dist->user, sdec, 3);
        x->dist->sum_u64(x->dist->user, out->above_vmax, 3);
        x->dist->sum_u64(x->dist->user, out->below_range, 3);
        x->dist->sum_u64(x->dist->user, out->flushed_zero, 3);
        x->dist->sum_u64(x->dist->user, out->negative, 3);
    }
    /* exp() of a symmetric log-domain error is biased upwards (and the
     * clamps move it too): scale vmax so the decoded dense part keeps the
     * original total per channel. The table is linear in vmax, so this is an
     * exact rescale of every decoded value. */
    for (uint32_t c = 0; c < x->channels; c++) {
        double s = 1.0;
        if (!opt->no_bias_correction && sdec[c] > 0.0 && sd[c] > 0.0) {
            s = sd[c] / sdec[c];
            if (s < 0.8 || s > 1.25) s = 1.0;
        }
        out->bias_scale[c] = s;
        out->vmax[c] = (float)((double)x->vmax[c] * s);
        out->log_range[c] = x->L[c];
    }
    return RADM_OK;
}

/* Tiles: cut the block image; a tile whose blocks all decode to zero in the
 * stored channels is left out. */
static radm_result cut_tiles(const enc_ctx *x, uint32_t tile_size, const uint8_t *image, radm_compressed *out,
                             radm_error *err)
{
    uint32_t bh = out->padded / 4;
    uint32_t ts = tile_size ? tile_size : DEFAULT_TILE;
    if (ts > out->padded) ts = out->padded;
    out->tile_size = ts;
    out->tiles_per_side = (out->padded + ts - 1) / ts;
    size_t ntiles = (size_t)out->tiles_per_side * out->tiles_per_side;
    out->tile_present = calloc(ntiles, 1);
    out->tile_offset = malloc(ntiles * sizeof *out->tile_offset);
    out->blocks = malloc((size_t)bh * x->bw * 8);
    if (!out->tile_present || !out->tile_offset || !out->blocks)
        return FAIL(err, RADM_ERROR_OUT_OF_MEMORY, "no memory for tiles");
    uint64_t off = 0;
    for (uint32_t ty = 0; ty < out->tiles_per_side; ty++)
        for (uint32_t tx = 0; tx < out->tiles_per_side; tx++) {
            size_t ti = (size_t)ty * out->tiles_per_side + tx;
            uint32_t bx0 = tx * ts / 4, by0 = ty * ts / 4;
            uint32_t bx1 = (tx * ts + ts < out->padded ? tx * ts + ts : out->padded) / 4;
            uint32_t by1 = (ty * ts + ts < out->padded ? ty * ts + ts : out->padded) / 4;
            int nonzero = 0;
            for (uint32_t by = by0; by < by1 && !nonzero; by++)
                for (uint32_t bx = bx0; bx < bx1 && !nonzero; bx++) {
                    uint8_t dec[16][3];
                    radm_bc1_decode_block(image + ((size_t)by * x->bw + bx) * 8, x->rule, dec);
                    for (int t = 0; t < 16 && !nonzero; t++)
                        for (uint32_t c = 0; c < x->channels; c++)
                            if (dec[t][image_channel_of(x->channels, (int)c)]) nonzero = 1;
                }
            if (!nonzero) {
                out->tile_offset[ti] = UINT64_MAX;
                continue;
            }
            out->tile_present[ti] = 1;
            out->tile_offset[ti] = off;
            for (uint32_t by = by0; by < by1; by++) {
                size_t n = (size_t)(bx1 - bx0) * 8;
                memcpy(out->blocks + off, image + ((size_t)by * x->bw + bx0) * 8, n);
                off += n;
            }
        }
    out->blocks_bytes = off;
    return RADM_OK;
}

/* The sparse part: CSR over storage rows (nothing when the threshold is
 * infinite or no entry is above it). Chunks of rows over the threads, each
 * into its own lists, joined in row order. */
typedef struct sparse_part {
    uint32_t *col;
    float *value;
    size_t n, cap, corrections;
    radm_result result;
} sparse_part;

typedef struct sparse_job {
    const enc_ctx *x;
    sparse_part *parts;
    uint32_t *count; /* per storage row */
    const uint8_t *image;
    float tab[3][256];
} sparse_job;

/* Row corrections: a storage row whose radiosity error (sum_col w_col
 * (dense decode - T), against sum_col w_col T, over the channels) is above
 * ROW_TARGET under a row feed (or the sender weights when none is given) or
 * under all senders alike gets the residuals of entries into the sparse
 * part (correct_pass), until it is below ROW_TARGET / 2 or row_correct_cap
 * entries were added. BC1 keeps four values per block on a line in the log
 * domain: a dim row beside bright ones in a block, or the tiny entries of
 * the columns next to a lamp (weight 100 times the mean), came out 1.5-2
 * times their light; entries 1e-7 in a block whose smallest palette value
 * is 1e-4 added up to 1.7 times a dim row's light. */
#define ROW_TARGET      0.02
#define ROW_CORRECT_MAX 2048u
/* m / 16 entries a row of 16 bytes (3 channels): at most 1 byte per matrix
 * entry on top of the budget if every row took them all; rows stop at the
 * goal, so few do. Sponza's dimmest visible patch kept 0.46 of its error
 * with m / 128, 0.065 with m / 32 and 0.052 with m / 16 (+11% bytes over
 * m / 128); the Godot living room's 0.15 with m / 32 and 0.063 with m / 16
 * (+14%). */
static uint32_t row_correct_cap(const enc_ctx *x)
{
    const uint32_t k = x->m / 16u;
    return k < 1u ? 1u : k > ROW_CORRECT_MAX ? ROW_CORRECT_MAX : k;
}

typedef struct row_cand {
    float score;
    uint32_t col;
} row_cand;

typedef struct row_scratch {
    float *err;     /* m x channels: dense decode - T of entries not yet sparse */
    row_cand *cand; /* m: candidate columns and their scores */
    uint8_t *take;  /* m: 1 above the threshold, 2 a correction, 0 dense alone */
} row_scratch;

static void row_scratch_free(row_scratch *r)
{
    free(r->err);
    free(r->cand);
    free(r->take);
}

static int row_scratch_init(row_scratch *r, uint32_t m, uint32_t channels)
{
    r->err = malloc(sizeof(float) * ((size_t)m * channels + 1));
    r->cand = malloc(sizeof(row_cand) * ((size_t)m + 1));
    r->take = malloc((size_t)m + 1);
    if (r->err && r->cand && r->take) return 1;
    row_scratch_free(r);
    return 0;
}

/* Descending by score, ties by column. */
static int cmp_cand(const void *pa, const void *pb)
{
    const row_cand *a = pa, *b = pb;
    if (a->score != b->score) return a->score > b->score ? -1 : 1;
    return a->col < b->col ? -1 : a->col > b->col;
}

/* The row corrections' weightings: 0 all senders alike, then each row feed
 * given (or the sender weights when none is). */
#define ROW_WEIGHTINGS 3
typedef struct row_weights {
    const float *w[ROW_WEIGHTINGS]; /* NULL: 1 */
    int n;
} row_weights;

static row_weights row_weights_of(const enc_ctx *x)
{
    row_weights rw = {{NULL, NULL, NULL}, 1};
    for (int k = 0; k < 2; k++)
        if (x->roww[k]) rw.w[rw.n++] = x->roww[k];
    if (rw.n == 1 && x->colw) rw.w[rw.n++] = x->colw;
    return rw;
}

static double weight_at(const row_weights *rw, int k, uint32_t col) { return rw->w[k] ? rw->w[k][col] : 1.0; }

/* A weighting's relative squared error of a row: err[k][c] against tot[k][c]. */
static double row_rel2(const double err[ROW_WEIGHTINGS][3], const double tot[ROW_WEIGHTINGS][3], uint32_t nc, int k)
{
    double e2 = 0, t2 = 0;
    for (uint32_t c = 0; c < nc; c++) {
        e2 += err[k][c] * err[k][c];
        t2 += tot[k][c] * tot[k][c];
    }
    return t2 > 0 ? e2 / t2 : 0.0;
}

typedef struct row_state {
    row_weights rw;
    double err[ROW_WEIGHTINGS][3], tot[ROW_WEIGHTINGS][3], r2[ROW_WEIGHTINGS];
    uint32_t used, cap;
} row_state;

/* One pass of corrections of a row for the weightings in mask together
 * (done: those corrected before, which it must not push back above the
 * target; the rest it must not push above where they were or the target):
 * the entries of largest weighted error first (relative to each
 * weighting's row total, the largest over the mask), until every weighting
 * of the mask is below half the target or the row's cap is used; then back
 * to the prefix that left the least excess. Largest first, not largest
 * projection on the row's error: a row's entry errors have both signs and
 * cancel, so an entry that points the row's way can be larger than the
 * row's error, and taking one sign alone left rows at 0.8 of their light.
 * Together, not one weighting after the other: the first took the whole
 * cap for a little gain and left the next at 11%. */
static void correct_pass(const enc_ctx *x, row_scratch *sc, unsigned mask, unsigned done, row_state *st)
{
    const uint32_t m = x->m, nc = x->channels;
    const double tgt2 = ROW_TARGET * ROW_TARGET, goal = 0.25 * tgt2;
    const int nw = st->rw.n;
    double norm[ROW_WEIGHTINGS] = {0, 0, 0}, start[ROW_WEIGHTINGS];
    memcpy(start, st->r2, sizeof start);
    for (int q = 0; q < nw; q++) {
        for (uint32_t c = 0; c < nc; c++) norm[q] += st->tot[q][c] * st->tot[q][c];
        norm[q] = norm[q] > 0 ? 1.0 / sqrt(norm[q]) : 0.0;
    }
    uint32_t n = 0;
    for (uint32_t col = 0; col < m; col++) {
        if (sc->take[col]) continue;
        double e = 0, score = 0;
        for (uint32_t c = 0; c < nc; c++) e += (double)sc->err[(size_t)col * nc + c] * sc->err[(size_t)col * nc + c];
        e = sqrt(e);
        for (int q = 0; q < nw; q++)
            if (mask >> q & 1u) score = fmax(score, weight_at(&st->rw, q, col) * e * norm[q]);
        if (!(score > 0)) continue;
        sc->cand[n].score = (float)score;
        sc->cand[n++].col = col;
    }
    qsort(sc->cand, n, sizeof *sc->cand, cmp_cand);
    row_state best = *st;
    double best_obj = INFINITY;
    uint32_t taken = 0, best_taken = 0;
    for (uint32_t i = 0; i <= n && st->used <= st->cap; i++) {
        double obj = 0;
        int over = 0;
        for (int q = 0; q < nw; q++) {
            const double bound = (mask >> q & 1u) ? goal : (done >> q & 1u) ? tgt2 : fmax(tgt2, start[q]);
            if (st->r2[q] > bound) obj += st->r2[q] - bound;
            over |= (mask >> q & 1u) && st->r2[q] > goal;
        }
        if (obj < best_obj) {
            best_obj = obj;
            best = *st;
            best_taken = taken;
        }
        if (!over || i == n || st->used == st->cap) break;
        const uint32_t col = sc->cand[i].col;
        sc->take[col] = 2; /* a correction */
        taken++;
        st->used++;
        for (int q = 0; q < nw; q++) {
            const double w = weight_at(&st->rw, q, col);
            for (uint32_t c = 0; c < nc; c++) st->err[q][c] -= w * sc->err[(size_t)col * nc + c];
            st->r2[q] = row_rel2(st->err, st->tot, nc, q);
        }
    }
    for (uint32_t i = best_taken; i < taken; i++) sc->take[sc->cand[i].col] = 0;
    *st = best;
}

/* Marks in sc->take the entries of storage row rr that go to the sparse
 * part: above the threshold, and the row's corrections (the feeds' first,
 * the scene's own light being what is seen; all senders alike last). */
static void row_sparse_columns(const enc_ctx *x, const uint8_t *image, const float tab[3][256], uint32_t rr,
                               dense_at_cache *cache, row_scratch *sc)
{
    const uint32_t m = x->m, nc = x->channels;
    row_state st;
    memset(&st, 0, sizeof st);
    st.rw = row_weights_of(x);
    const int nw = st.rw.n;
    for (uint32_t col = 0; col < m; col++) {
        float tv[3], dense[3], sparse[3], d[3];
        read_entry(x, rr, col, tv, NULL);
        for (int k = 0; k < nw; k++)
            for (uint32_t c = 0; c < nc; c++) st.tot[k][c] += weight_at(&st.rw, k, col) * tv[c];
        sc->take[col] = (uint8_t)split_entry(x, tv, dense, sparse);
        if (sc->take[col] || !x->corrections) continue; /* exact: T - dense is stored; or no corrections */
        dense_decoded_at(x, image, tab, rr, col, cache, d);
        for (uint32_t c = 0; c < nc; c++) {
            const float e = d[c] - tv[c];
            sc->err[(size_t)col * nc + c] = e;
            for (int k = 0; k < nw; k++) st.err[k][c] += weight_at(&st.rw, k, col) * e;
        }
    }
    if (!x->corrections) return;
    const double tgt2 = ROW_TARGET * ROW_TARGET;
    int over = 0;
    for (int k = 0; k < nw; k++) over |= (st.r2[k] = row_rel2(st.err, st.tot, nc, k)) > tgt2;
    if (!over) return;
    st.cap = row_correct_cap(x);
    /* the feeds together first (the scene's own light is what is seen), then all senders alike */
    unsigned feeds = 0;
    for (int k = 1; k < nw; k++) feeds |= (st.r2[k] > tgt2 ? 1u : 0u) << k;
    if (feeds) correct_pass(x, sc, feeds, 0u, &st);
    if (st.r2[0] > tgt2) correct_pass(x, sc, 1u, ((1u << nw) - 1u) & ~1u, &st);
}

static void sparse_task(void *arg, uint32_t task)
{
    const sparse_job *j = arg;
    const enc_ctx *x = j->x;
    sparse_part *p = &j->parts[task];
    const uint32_t r0 = task * STATS_ROWS, r1 = r0 + STATS_ROWS < x->m ? r0 + STATS_ROWS : x->m;
    dense_at_cache cache = {SIZE_MAX, {{0}}};
    row_scratch sc;
    if (!row_scratch_init(&sc, x->m, x->channels)) {
        p->result = RADM_ERROR_OUT_OF_MEMORY;
        return;
    }
    for (uint32_t rr = r0; rr < r1; rr++) {
        uint32_t k = 0;
        row_sparse_columns(x, j->image, j->tab, rr, &cache, &sc);
        for (uint32_t col = 0; col < x->m; col++) {
            if (!sc.take[col]) continue;
            float tv[3];
            read_entry(x, rr, col, tv, NULL);
            if (p->n == p->cap) {
                size_t cap = p->cap ? 2 * p->cap : 256;
                uint32_t *c2 = realloc(p->col, cap * sizeof *c2);
                if (c2) p->col = c2;
                float *v2 = c2 ? realloc(p->value, cap * x->channels * sizeof *v2) : NULL;
                if (v2) p->value = v2;
                if (!c2 || !v2) {
                    p->result = RADM_ERROR_OUT_OF_MEMORY;
                    row_scratch_free(&sc);
                    return;
                }
                p->cap = cap;
            }
            p->col[p->n] = col;
            sparse_residual(x, j->image, j->tab, rr, col, tv, &cache, &p->value[p->n * x->channels]);
            p->n++;
            p->corrections += sc.take[col] == 2;
            k++;
        }
        j->count[rr] = k;
    }
    row_scratch_free(&sc);
}

static radm_result build_sparse(const enc_ctx *x, const uint8_t *image, radm_compressed *out, radm_error *err)
{
    const uint32_t m = x->m;
    const uint32_t tasks = (m + STATS_ROWS - 1) / STATS_ROWS;
    sparse_part *parts = calloc(tasks ? tasks : 1, sizeof *parts);
    out->row_start = malloc(((size_t)m + 1) * sizeof *out->row_start);
    radm_result r = RADM_OK;
    if (!parts || !out->row_start) {
        free(parts);
        return FAIL(err, RADM_ERROR_OUT_OF_MEMORY, "no memory for the sparse part");
    }
    sparse_job job = {x, parts, out->row_start, image, {{0}}};
    for (uint32_t ch = 0; ch < x->channels; ch++) radm_logcode_table(out->vmax[ch], out->log_range[ch], job.tab[ch]);
    radm_parallel_for(sparse_task, &job, tasks, x->threads);
    size_t total = 0, corrections = 0;
    for (uint32_t t = 0; t < tasks; t++) {
        if (parts[t].result != RADM_OK && r == RADM_OK) r = FAIL(err, parts[t].result, "no memory for the sparse part");
        total += parts[t].n;
        corrections += parts[t].corrections;
    }
    if (r == RADM_OK && total > UINT32_MAX)
        r = FAIL(err, RADM_ERROR_TOO_LARGE, "%zu sparse entries (more than 2^32 - 1)", total);
    if (r == RADM_OK && total) {
        out->col = malloc(total * sizeof *out->col);
        out->value = malloc(total * x->channels * sizeof *out->value);
        if (!out->col || !out->value)
            r = FAIL(err, RADM_ERROR_OUT_OF_MEMORY, "no memory for %zu sparse entries", total);
    }
    size_t k = 0;
    for (uint32_t t = 0; t < tasks; t++) {
        if (r == RADM_OK && parts[t].n) { /* an empty part has no arrays (memcpy wants them) */
            memcpy(out->col + k, parts[t].col, parts[t].n * sizeof *out->col);
            memcpy(out->value + k * x->channels, parts[t].value, parts[t].n * x->channels * sizeof *out->value);
            k += parts[t].n;
        }
        free(parts[t].col);
        free(parts[t].value);
    }
    free(parts);
    if (r != RADM_OK) return r;
    /* counts to starts, in place */
    uint32_t acc = 0;
    for (uint32_t rr = 0; rr < m; rr++) {
        uint32_t c = out->row_start[rr];
        out->row_start[rr] = acc;
        acc += c;
    }
    out->row_start[m] = acc;
    out->nnz = (uint32_t)k;
    out->corrections = (uint32_t)corrections;
    if (!k) { /* nothing sparse: no section */
        free(out->row_start);
        out->row_start = NULL;
    }
    return RADM_OK;
}

/* ---- rows spread over processes (radm_compress_dist_run) ------------------ */

/* This process's rows of the sparse part, CSR over [r0, r1). */
typedef struct local_sparse {
    uint32_t *count; /* per row */
    uint32_t *col;
    float *value;
    uint64_t nnz, corrections;
} local_sparse;

static void local_sparse_free(local_sparse *l)
{
    free(l->count);
    free(l->col);
    free(l->value);
}

static radm_result local_sparse_build(const enc_ctx *x, const uint8_t *image, const radm_compressed *out,
                                      local_sparse *l)
{
    memset(l, 0, sizeof *l);
    const uint32_t rows = x->r1 - x->r0;
    l->count = calloc(rows + 1u, sizeof *l->count);
    if (!l->count) return RADM_ERROR_OUT_OF_MEMORY;
    float tab[3][256];
    for (uint32_t ch = 0; ch < x->channels; ch++) radm_logcode_table(out->vmax[ch], out->log_range[ch], tab[ch]);
    dense_at_cache cache = {SIZE_MAX, {{0}}};
    row_scratch sc;
    if (!row_scratch_init(&sc, x->m, x->channels)) return RADM_ERROR_OUT_OF_MEMORY;
    size_t cap = 0;
    for (uint32_t r = x->r0; r < x->r1; r++) {
        row_sparse_columns(x, image, tab, r, &cache, &sc);
        for (uint32_t col = 0; col < x->m; col++) {
            if (!sc.take[col]) continue;
            if (l->nnz == cap) {
                cap = cap ? 2 * cap : 256;
                uint32_t *c2 = realloc(l->col, cap * sizeof *c2);
                if (c2) l->col = c2;
                float *v2 = c2 ? realloc(l->value, cap * x->channels * sizeof *v2) : NULL;
                if (v2) l->value = v2;
                if (!c2 || !v2) {
                    row_scratch_free(&sc);
                    return RADM_ERROR_OUT_OF_MEMORY;
                }
            }
            float tv[3];
            read_entry(x, r, col, tv, NULL);
            l->col[l->nnz] = col;
            sparse_residual(x, image, tab, r, col, tv, &cache, &l->value[l->nnz * x->channels]);
            l->nnz++;
            l->count[r - x->r0]++;
            l->corrections += sc.take[col] == 2;
        }
    }
    row_scratch_free(&sc);
    if (!l->col) { /* none: arrays all the same (the gather takes them) */
        l->col = malloc(sizeof *l->col);
        l->value = malloc(sizeof *l->value * x->channels);
        if (!l->col || !l->value) return RADM_ERROR_OUT_OF_MEMORY;
    }
    return RADM_OK;
}

/* ||decode - T||_F / ||T||_F over every process's rows: this one's block
 * rows of the image (row-major, bw blocks each) and its sparse rows against
 * its rows of T, summed over the processes. */
static double rows_rel_fro(const enc_ctx *x, const radm_compressed *out, const uint8_t *image, const local_sparse *l)
{
    const uint32_t m = x->m, nc = x->channels;
    float tab[3][256];
    for (uint32_t ch = 0; ch < nc; ch++) radm_logcode_table(out->vmax[ch], out->log_range[ch], tab[ch]);
    double v[2] = {0.0, 0.0};
    size_t k = 0;
    for (uint32_t r = x->r0; r < x->r1; r++) {
        const uint32_t by = r / 4, ty = r % 4;
        const uint8_t *blk = image + (size_t)(by - x->by0) * x->bw * 8;
        const uint32_t *cols = l->col ? l->col + k : NULL;
        const uint32_t cnt = l->count[r - x->r0];
        uint32_t next = 0;
        for (uint32_t bx = 0; bx < x->bw; bx++) {
            uint8_t dec[16][3];
            radm_bc1_decode_block(blk + (size_t)bx * 8, x->rule, dec);
            for (uint32_t tx = 0; tx < 4; tx++) {
                const uint32_t col = bx * 4 + tx;
                if (col >= m) break;
                const float *sp = NULL;
                if (next < cnt && cols[next] == col) sp = l->value + (k + next++) * nc;
                for (uint32_t ch = 0; ch < nc; ch++) {
                    double t = x->dist->rows[ch][(size_t)(r - x->r0) * m + col];
                    double d =
                        (double)tab[ch][dec[ty * 4 + tx][image_channel_of(nc, (int)ch)]] + (sp ? sp[ch] : 0.0) - t;
                    v[0] += d * d;
                    v[1] += t * t;
                }
            }
        }
        k += cnt;
    }
    x->dist->sum(x->dist->user, v, 2);
    if (v[1] == 0.0) return v[0] == 0.0 ? 0.0 : INFINITY;
    return sqrt(v[0] / v[1]);
}

/* After the encode: the error where the rows live, then the image and the
 * sparse rows to process 0, which cuts the tiles and assembles the CSR. */
static radm_result dist_finish(const enc_ctx *x, const radm_compress_options *opt, radm_compressed *out, uint8_t *own,
                               radm_error *err)
{
    const radm_compress_dist *d = x->dist;
    local_sparse l;
    radm_result r = agree(x, local_sparse_build(x, own, out, &l));
    uint64_t nnz = l.nnz, sums[2] = {l.nnz, l.corrections};
    if (r == RADM_OK) {
        d->sum_u64(d->user, sums, 2);
        nnz = sums[0];
        if (nnz > UINT32_MAX) r = RADM_ERROR_TOO_LARGE;
    }
    if (r != RADM_OK) {
        local_sparse_free(&l);
        return FAIL(err, r, r == RADM_ERROR_TOO_LARGE ? "more than 2^32 - 1 sparse entries" : "no memory");
    }
    out->rows_rel_fro = rows_rel_fro(x, out, own, &l);
    size_t got = 0;
    uint8_t *image = d->root(d->user, own, (size_t)(x->by1 - x->by0) * x->bw * 8, &got);
    uint32_t *count = d->root(d->user, l.count, (size_t)(x->r1 - x->r0) * sizeof *l.count, &got);
    uint32_t *col = d->root(d->user, l.col, (size_t)l.nnz * sizeof *l.col, &got);
    float *value = d->root(d->user, l.value, (size_t)l.nnz * x->channels * sizeof *l.value, &got);
    local_sparse_free(&l);
    r = RADM_OK;
    if (d->is_root) {
        r = cut_tiles(x, opt->tile_size, image, out, err);
        if (r == RADM_OK && nnz) {
            out->row_start = malloc(((size_t)x->m + 1) * sizeof *out->row_start);
            if (!out->row_start) r = FAIL(err, RADM_ERROR_OUT_OF_MEMORY, "no memory");
            for (uint32_t rr = 0, acc = 0; r == RADM_OK && rr <= x->m; rr++) {
                out->row_start[rr] = acc;
                if (rr < x->m) acc += count[rr];
            }
            out->nnz = (uint32_t)nnz;
            out->corrections = (uint32_t)sums[1];
            out->col = col;
            out->value = value;
            col = NULL;
            value = NULL;
        }
    }
    free(image);
    free(count);
    free(col);
    free(value);
    return agree(x, r);
}

/* ---- the whole compression ---------------------------------------------- */

static radm_result compress_main(const float *const *T, uint32_t m, uint32_t channels, const uint32_t *perm,
                                 const radm_compress_options *options, radm_compressed *out, radm_error *err,
                                 enc_ctx *x)
{
    double t0 = radm_monotonic_seconds();
    if (!out) return FAIL(err, RADM_ERROR_INVALID_ARGUMENT, "no output");
    memset(out, 0, sizeof *out);
    radm_compress_options opt;
    const size_t entries = x->dist ? (size_t)(x->dist->r1 - x->dist->r0) * m : (size_t)m * m;
    radm_result r = agree(x, check_arguments(x->dist ? x->dist->rows : T, m, channels, entries, options, &opt, err));
    if (r != RADM_OK) return r;
    out->m = m;
    out->channels = channels;
    out->padded = (m + 3u) & ~3u;
    out->rows_rel_fro = NAN;
    if ((r = agree(x, set_permutation(perm, m, out, err))) != RADM_OK) return r;

    x->T = T;
    x->m = m;
    x->channels = channels;
    x->padded = out->padded;
    x->bw = out->padded / 4;
    x->perm = out->perm;
    x->split = opt.split;
    x->encoder = opt.encoder;
    x->sse2_only = opt.sse2_only;
    x->rule = opt.decoder;
    x->threads = radm_threads_resolve(opt.threads);
    if (x->threads > 64) x->threads = 64;
    x->r0 = x->dist ? x->dist->r0 : 0;
    x->r1 = x->dist ? x->dist->r1 : m;
    x->by0 = x->r0 / 4;
    x->by1 = (x->r1 + 3u) / 4;
    if (x->dist) {
        x->inv = malloc((size_t)m * sizeof *x->inv);
        if ((r = agree(x, x->inv ? RADM_OK : RADM_ERROR_OUT_OF_MEMORY)) != RADM_OK)
            return FAIL(err, r, "no memory for %u patches", m);
        for (uint32_t s2 = 0; s2 < m; s2++) x->inv[out->perm[s2]] = s2;
    }
    if ((r = agree(x, set_sender_weights(x, &opt, err))) != RADM_OK) return r;
    x->corrections = !(opt.threshold > 0.0) && !opt.no_row_corrections; /* an explicit threshold: its split alone */

    float thr_cand[6] = {0};
    int n_thr = 0;
    if ((r = threshold_candidates(x, opt.threshold, thr_cand, &n_thr, err)) != RADM_OK) return r;
    if ((r = choose_settings(x, &opt, thr_cand, n_thr, err)) != RADM_OK) return r;

    uint8_t *image = NULL;
    r = encode_image(x, &opt, out, &image, err);
    if (r == RADM_OK && x->dist)
        r = dist_finish(x, &opt, out, image, err);
    else if (r == RADM_OK)
        r = cut_tiles(x, opt.tile_size, image, out, err);
    /* the sparse part after the dense one: it stores what the dense decode leaves */
    if (r == RADM_OK && !x->dist) r = build_sparse(x, image, out, err);
    free(image);
    if (r != RADM_OK) return r;
    out->split = x->split;
    out->threshold = out->nnz ? x->thr : INFINITY;
    out->decoder = x->rule;
    out->encoder = x->encoder;
    out->seconds = radm_monotonic_seconds() - t0;
    return RADM_OK;
}

radm_result radm_compress(const float *const *T, uint32_t m, uint32_t channels, const uint32_t *perm,
                          const radm_compress_options *options, radm_compressed *out, radm_error *err)
{
    enc_ctx x;
    memset(&x, 0, sizeof x);
    radm_result r = compress_main(T, m, channels, perm, options, out, err, &x);
    free(x.colw); /* every path: the context owns the sender weights */
    free(x.roww[0]);
    free(x.roww[1]);
    return r;
}

radm_result radm_compress_dist_run(const radm_compress_dist *dist, uint32_t m, uint32_t channels, const uint32_t *perm,
                                   const radm_compress_options *options, radm_compressed *out, radm_error *err)
{
    if (!dist || !dist->rows || dist->r0 > dist->r1 || dist->r1 > m || dist->r0 % 4 || (dist->r1 % 4 && dist->r1 != m))
        return FAIL(err, RADM_ERROR_INVALID_ARGUMENT, "bad row range for the distributed compression");
    enc_ctx x;
    memset(&x, 0, sizeof x);
    x.dist = dist;
    radm_result r = compress_main(NULL, m, channels, perm, options, out, err, &x);
    free(x.colw);
    free(x.roww[0]);
    free(x.roww[1]);
    free(x.inv);
    return r;
}

void radm_compressed_free(radm_compressed *c)
{
    if (!c) return;
    free(c->perm);
    free(c->tile_present);
    free(c->tile_offset);
    free(c->blocks);
    free(c->row_start);
    free(c->col);
    free(c->value);
    memset(c, 0, sizeof *c);
}

uint64_t radm_compressed_bytes(const radm_compressed *c)
{
    uint64_t b = c->blocks_bytes;
    if (c->nnz) b += 4ull * (c->m + 1ull) + 4ull * c->nnz + 4ull * c->nnz * c->channels;
    return b;
}

radm_result radm_compressed_decode(const radm_compressed *c, float *const *out)
{
    if (!c || !out || !c->perm) return RADM_ERROR_INVALID_ARGUMENT;
    for (uint32_t ch = 0; ch < c->channels; ch++) {
        if (!out[ch]) return RADM_ERROR_INVALID_ARGUMENT;
        memset(out[ch], 0, (size_t)c->m * c->m * sizeof(float));
    }
    float tab[3][256];
    for (uint32_t ch = 0; ch < c->channels; ch++) radm_logcode_table(c->vmax[ch], c->log_range[ch], tab[ch]);
    const uint32_t ts = c->tile_size, m = c->m;
    for (uint32_t ty = 0; ty < c->tiles_per_side; ty++)
        for (uint32_t tx = 0; tx < c->tiles_per_side; tx++) {
            size_t ti = (size_t)ty * c->tiles_per_side + tx;
            if (!c->tile_present[ti]) continue;
            uint32_t x0 = tx * ts, y0 = ty * ts;
            uint32_t w = (x0 + ts < c->padded ? ts : c->padded - x0) / 4;
            uint32_t h = (y0 + ts < c->padded ? ts : c->padded - y0) / 4;
            const uint8_t *blk = c->blocks + c->tile_offset[ti];
            for (uint32_t by = 0; by < h; by++)
                for (uint32_t bx = 0; bx < w; bx++, blk += 8) {
                    uint8_t dec[16][3];
                    radm_bc1_decode_block(blk, c->decoder, dec);
                    for (int t = 0; t < 16; t++) {
                        uint32_t r = y0 + by * 4 + (uint32_t)(t / 4), col = x0 + bx * 4 + (uint32_t)(t % 4);
                        if (r >= m || col >= m) continue;
                        size_t o = (size_t)c->perm[r] * m + c->perm[col];
                        for (uint32_t ch = 0; ch < c->channels; ch++)
                            out[ch][o] = tab[ch][dec[t][image_channel_of(c->channels, (int)ch)]];
                    }
                }
        }
    for (uint32_t r = 0; r < m && c->nnz; r++)
        for (uint32_t k = c->row_start[r]; k < c->row_start[r + 1]; k++) {
            size_t o = (size_t)c->perm[r] * m + c->perm[c->col[k]];
            for (uint32_t ch = 0; ch < c->channels; ch++) out[ch][o] += c->value[(size_t)k * c->channels + ch];
        }
    return RADM_OK;
}

double radm_compressed_rel_fro(const radm_compressed *c, const float *const *T)
{
    /* One row of blocks at a time (4 storage rows x m, every channel): the
     * same figure as decoding the whole matrix, without an m x m copy. */
    if (!c || !T || !c->perm || !c->m) return c && c->m == 0 ? 0.0 : NAN;
    const uint32_t ts = c->tile_size, m = c->m, nc = c->channels;
    float *band = malloc(sizeof(float) * 4u * m * nc);
    if (!band) return NAN;
    float tab[3][256];
    for (uint32_t ch = 0; ch < nc; ch++) radm_logcode_table(c->vmax[ch], c->log_range[ch], tab[ch]);
    double e = 0.0, r = 0.0;
    for (uint32_t y = 0; y < m; y += 4) {
        const uint32_t ty = y / ts, y0 = ty * ts, by = (y - y0) / 4, rows = y + 4 < m ? 4 : m - y;
        memset(band, 0, sizeof(float) * 4u * m * nc);
        for (uint32_t tx = 0; tx < c->tiles_per_side; tx++) {
            size_t ti = (size_t)ty * c->tiles_per_side + tx;
            if (!c->tile_present[ti]) continue;
            uint32_t x0 = tx * ts;
            uint32_t w = (x0 + ts < c->padded ? ts : c->padded - x0) / 4;
            const uint8_t *blk = c->blocks + c->tile_offset[ti] + (size_t)by * w * 8;
            for (uint32_t bx = 0; bx < w; bx++, blk += 8) {
                uint8_t dec[16][3];
                radm_bc1_decode_block(blk, c->decoder, dec);
                for (int t = 0; t < 16; t++) {
                    uint32_t rr = (uint32_t)(t / 4), col = x0 + bx * 4 + (uint32_t)(t % 4);
                    if (rr >= rows || col >= m) continue;
                    float *o = band + ((size_t)rr * m + col) * nc;
                    for (uint32_t ch = 0; ch < nc; ch++) o[ch] = tab[ch][dec[t][image_channel_of(nc, (int)ch)]];
                }
            }
        }
        for (uint32_t rr = 0; rr < rows && c->nnz; rr++)
            for (uint32_t k = c->row_start[y + rr]; k < c->row_start[y + rr + 1]; k++) {
                float *o = band + ((size_t)rr * m + c->col[k]) * nc;
                for (uint32_t ch = 0; ch < nc; ch++) o[ch] += c->value[(size_t)k * nc + ch];
            }
        for (uint32_t rr = 0; rr < rows; rr++) {
            const size_t prow = (size_t)c->perm[y + rr] * m;
            for (uint32_t col = 0; col < m; col++)
                for (uint32_t ch = 0; ch < nc; ch++) {
                    double t = T[ch][prow + c->perm[col]], d = (double)band[((size_t)rr * m + col) * nc + ch] - t;
                    e += d * d;
                    r += t * t;
                }
        }
    }
    free(band);
    if (r == 0.0) return e == 0.0 ? 0.0 : INFINITY;
    return sqrt(e / r);
}

int radm_transfer_is_grey(const float *const *T, uint32_t m)
{
    size_t n = (size_t)m * m;
    return memcmp(T[0], T[1], n * sizeof(float)) == 0 && memcmp(T[0], T[2], n * sizeof(float)) == 0;
}

double radm_transfer_rel_fro(const float *const *T, const float *const *Td, uint32_t m, uint32_t channels)
{
    double e = 0.0, r = 0.0;
    for (uint32_t c = 0; c < channels; c++)
        for (size_t i = 0; i < (size_t)m * m; i++) {
            double d = (double)Td[c][i] - (double)T[c][i];
            e += d * d;
            r += (double)T[c][i] * T[c][i];
        }
    if (r == 0.0) return e == 0.0 ? 0.0 : INFINITY;
    return sqrt(e / r);
}

void radm_radiosity_error(const float *const *T, const float *const *Td, uint32_t m, uint32_t channels,
                          const float *const *D, double *rel_rms, double *worst)
{
    double *B = calloc((size_t)m * 2, sizeof *B);
    double *E = B ? B + m : NULL;
    double se = 0.0, sr = 0.0, bmax = 0.0, w = 0.0;
    if (!B) {
        if (rel_rms) *rel_rms = NAN;
        if (worst) *worst = NAN;
        return;
    }
    for (uint32_t c = 0; c < channels; c++)
        for (uint32_t i = 0; i < m; i++) {
            double b = D[c][i], bd = D[c][i];
            const float *tr = T[c] + (size_t)i * m, *dr = Td[c] + (size_t)i * m;
            for (uint32_t j = 0; j < m; j++) {
                b += (double)tr[j] * D[c][j];
                bd += (double)dr[j] * D[c][j];
            }
            se += (bd - b) * (bd - b);
            sr += b * b;
            B[i] += b * b;
            E[i] += (bd - b) * (bd - b);
        }
    for (uint32_t i = 0; i < m; i++) bmax = fmax(bmax, sqrt(B[i]));
    for (uint32_t i = 0; i < m; i++)
        if (sqrt(B[i]) > 1e-3 * bmax && bmax > 0) w = fmax(w, sqrt(E[i] / B[i]));
    if (rel_rms) *rel_rms = sr > 0 ? sqrt(se / sr) : (se > 0 ? INFINITY : 0.0);
    if (worst) *worst = w;
    free(B);
}
