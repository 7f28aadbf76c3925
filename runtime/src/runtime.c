/* runtime.c: the CPU runtime (radm/runtime.h): BC1 palette tables, the
 * per-frame kernel, the persistent thread pool. */
#include "radm/runtime.h"

#include <assert.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "radm/bc1.h"
#include "radm/logcode.h"
#include "runtime_internal.h"
#include "radm_common.h"

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#include <immintrin.h>
#define RADM_RUNTIME_AVX2 1
#else
#define RADM_RUNTIME_AVX2 0
#endif


/* A storage row's patch's albedo and emission, in storage order. */
typedef struct row_info {
    float albedo[3];
    float emission[3];
} row_info;

/* A present tile as the kernel walks it. */
typedef struct tile_ref {
    const uint8_t *blocks; /* NULL: absent */
    uint32_t blocks_x;     /* blocks per block row */
} tile_ref;

typedef struct worker {
    struct radm_runtime *rt;
    uint32_t index;
    pthread_t thread;
} worker;

struct radm_runtime {
    const radm_asset *asset;
    uint32_t n, m, mp, channels, ts, tiles_x, tiles_y;
    int feed_direct;
    int irradiance_form;     /* the matrix is G (T = diag(albedo) G) */
    radm_allocator al;       /* alloc NULL: malloc */
    radm_direct *direct;     /* occupancy and storage order (the direct light; inverse) */
    const uint32_t *inverse; /* N: patch -> storage index, UINT32_MAX outside the matrix (direct's) */
    row_info *rows;          /* m: each storage row's albedo and emission */
    uint32_t *outside;       /* patches outside the matrix */
    uint32_t outside_count;
    /* Float palette tables: [mode][v0][v1][4] for the R (5-bit), G (6-bit)
     * and B (5-bit) endpoint channels, the log decode folded in. For a grey
     * file only the G table is used, and its value goes to all three lanes. */
    float *tab_r, *tab_g, *tab_b;
    tile_ref *tiles; /* tiles_y * tiles_x */
    float *x;        /* mp * 4: direct light in storage order, lane 3 zero */
    float *xc;       /* 3 * xc_stride: the same, channel-major (the SIMD kernels) */
    uint32_t xc_stride;
    radm_runtime_kernel kernel; /* resolved: PORTABLE, AVX2 or AVX512 */
    size_t heap_bytes, asset_bytes;
    /* Pool. */
    uint32_t threads;
    uint32_t *row_block_start; /* threads + 1: block-row ranges */
    worker *workers;
    uint32_t started;
    pthread_mutex_t lock;
    pthread_cond_t start_cond, done_cond;
    int pool_ready;
    uint64_t generation;
    uint32_t pending;
    int stop;
    /* The job of the current frame. */
    const float *job_direct;
    float *job_out;
    int job_full;      /* 1: B = (E) + D + T x; 0: T x only; -1: the irradiance of T x */
    int job_open;      /* between radm_runtime_begin and radm_runtime_end */
    uint8_t *row_done; /* per block row of the open frame: solved (each written by the one thread that ran it) */
};

/* ---- palette tables ----------------------------------------------------------- */

/* Fills the table of one endpoint channel (k: 0 red, 1 green, 2 blue) from
 * radm_bc1_palette itself, so the runtime decodes by exactly the rule the
 * container library implements. Every rule is per channel: a channel's four
 * palette values depend only on that channel's two endpoints and the mode
 * (c0 > c1), so endpoints are crafted with the other channels chosen to force
 * the mode. Combinations no block can have (red v0 < v1 in 4-colour mode)
 * are filled too but never read. */
static void build_table(float *tab, int k, radm_bc1_decoder rule, const float *lut)
{
    const int bits = k == 1 ? 6 : 5;
    const int levels = 1 << bits;
    const int shift = k == 0 ? 11 : k == 1 ? 5 : 0;
    for (int mode = 0; mode < 2; mode++) {
        for (int v0 = 0; v0 < levels; v0++) {
            for (int v1 = 0; v1 < levels; v1++) {
                unsigned c0 = (unsigned)v0 << shift, c1 = (unsigned)v1 << shift;
                uint8_t pal[4][3];
                if (k == 0) {
                    if (mode && v0 == v1) c0 |= 1u << 5;
                } else if (mode) {
                    c0 |= 1u << 11;
                } else {
                    c1 |= 1u << 11;
                }
                radm_bc1_palette((uint16_t)c0, (uint16_t)c1, rule, pal);
                float *dst = tab + ((((size_t)mode << (2 * bits)) | ((size_t)v0 << bits) | (size_t)v1) * 4);
                for (int e = 0; e < 4; e++) dst[e] = lut[pal[e][k]];
            }
        }
    }
}

/* ---- the kernel ----------------------------------------------------------------- */

/* acc[i][c] += sum_j T[r0 + i][c0 + j] x[c0 + j][c] for one 4x4 block. */
static inline void block_madd(const radm_runtime *rt, const uint8_t *b, const float *x, float acc[4][4])
{
    const unsigned c0 = (unsigned)b[0] | ((unsigned)b[1] << 8);
    const unsigned c1 = (unsigned)b[2] | ((unsigned)b[3] << 8);
    const uint32_t idx = (uint32_t)b[4] | ((uint32_t)b[5] << 8) | ((uint32_t)b[6] << 16) | ((uint32_t)b[7] << 24);
    const unsigned mode = c0 > c1;
    float pal[4][4];
    /* c0 = c1 = 0 in 3-colour mode: every texel is code 0 or black, i.e. 0. */
    if ((c0 | c1) == 0) return;
    const float *pg = rt->tab_g + (((mode << 12) | (((c0 >> 5) & 63u) << 6) | ((c1 >> 5) & 63u)) * 4);
    if (rt->channels == 3) {
        const float *pr = rt->tab_r + (((mode << 10) | ((c0 >> 11) << 5) | (c1 >> 11)) * 4);
        const float *pb = rt->tab_b + (((mode << 10) | ((c0 & 31u) << 5) | (c1 & 31u)) * 4);
        for (int e = 0; e < 4; e++) {
            pal[e][0] = pr[e];
            pal[e][1] = pg[e];
            pal[e][2] = pb[e];
            pal[e][3] = 0.0f;
        }
    } else {
        for (int e = 0; e < 4; e++) {
            pal[e][0] = pg[e];
            pal[e][1] = pg[e];
            pal[e][2] = pg[e];
            pal[e][3] = 0.0f;
        }
    }
    for (int i = 0; i < 4; i++) {
        const unsigned row = idx >> (8 * i);
        for (int j = 0; j < 4; j++) {
            const float *p = pal[(row >> (2 * j)) & 3u];
            const float *xj = x + 4 * j;
            for (int c = 0; c < 4; c++) acc[i][c] += p[c] * xj[c];
        }
    }
}

/* The dense part of block row br, the portable way: acc[i][c] for rows
 * 4*br + i, columns left to right. */
static void dense_block_row(const radm_runtime *rt, uint32_t br, float acc[4][4])
{
    const uint32_t r0 = br * 4;
    const uint32_t ty = r0 / rt->ts;
    const uint32_t local = (r0 - ty * rt->ts) / 4;
    const tile_ref *row_tiles = rt->tiles + (size_t)ty * rt->tiles_x;
    memset(acc, 0, sizeof(float) * 16);
    for (uint32_t tx = 0; tx < rt->tiles_x; tx++) {
        const tile_ref *t = &row_tiles[tx];
        if (!t->blocks) continue;
        const uint8_t *b = t->blocks + (size_t)local * t->blocks_x * 8;
        const float *xc = rt->x + (size_t)tx * rt->ts * 4;
        for (uint32_t bx = 0; bx < t->blocks_x; bx++) block_madd(rt, b + 8 * bx, xc + 16 * bx, acc);
    }
}

#if RADM_RUNTIME_AVX2
/* The same with AVX2, channel-major: per block and channel, the row pair's
 * 8 palette values are one in-lane permute (vpermilps uses the low 2 bits
 * of each index lane, so the BC1 index word only needs shifting) times the
 * block's 4 columns of x, fused into 8 lane accumulators; the lanes of a
 * row are added at the end of the block row. A fixed order as well, so the
 * result does not depend on the thread count. */
__attribute__((target("avx2,fma"))) static inline __m256 bcast4(const float *p)
{
    return _mm256_broadcast_ps((const __m128 *)(const void *)p);
}

__attribute__((target("avx2,fma"))) static float hsum4(__m128 v)
{
    float l[4];
    _mm_storeu_ps(l, v);
    return (l[0] + l[1]) + (l[2] + l[3]);
}

__attribute__((target("avx2,fma"))) static void dense_block_row_avx2(const radm_runtime *rt, uint32_t br,
                                                                     float acc[4][4])
{
    const uint32_t r0 = br * 4;
    const uint32_t ty = r0 / rt->ts;
    const uint32_t local = (r0 - ty * rt->ts) / 4;
    const tile_ref *row_tiles = rt->tiles + (size_t)ty * rt->tiles_x;
    const __m256i sh0 = _mm256_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14);
    const __m256i sh1 = _mm256_setr_epi32(16, 18, 20, 22, 24, 26, 28, 30);
    const float *xr = rt->xc, *xg = rt->xc + rt->xc_stride, *xb = rt->xc + 2 * (size_t)rt->xc_stride;
    __m256 a[3][2];
    for (int c = 0; c < 3; c++) a[c][0] = a[c][1] = _mm256_setzero_ps();
    const int rgb = rt->channels == 3;
    for (uint32_t tx = 0; tx < rt->tiles_x; tx++) {
        const tile_ref *t = &row_tiles[tx];
        if (!t->blocks) continue;
        const uint8_t *b = t->blocks + (size_t)local * t->blocks_x * 8;
        const size_t col0 = (size_t)tx * rt->ts;
        for (uint32_t bx = 0; bx < t->blocks_x; bx++, b += 8) {
            uint16_t e[2];
            uint32_t idx;
            memcpy(e, b, 4);
            memcpy(&idx, b + 4, 4);
            const unsigned c0 = e[0], c1 = e[1];
            if ((c0 | c1) == 0) continue;
            const unsigned mode = c0 > c1;
            const size_t col = col0 + 4 * (size_t)bx;
            const __m256i vi = _mm256_set1_epi32((int)idx);
            const __m256i i0 = _mm256_srlv_epi32(vi, sh0), i1 = _mm256_srlv_epi32(vi, sh1);
            const __m256 x0 = bcast4(xr + col), x1 = bcast4(xg + col), x2 = bcast4(xb + col);
            const __m256 pg = bcast4(rt->tab_g + (((mode << 12) | (((c0 >> 5) & 63u) << 6) | ((c1 >> 5) & 63u)) * 4));
            if (rgb) {
                const __m256 pr = bcast4(rt->tab_r + (((mode << 10) | ((c0 >> 11) << 5) | (c1 >> 11)) * 4));
                const __m256 pb = bcast4(rt->tab_b + (((mode << 10) | ((c0 & 31u) << 5) | (c1 & 31u)) * 4));
                a[0][0] = _mm256_fmadd_ps(_mm256_permutevar_ps(pr, i0), x0, a[0][0]);
                a[0][1] = _mm256_fmadd_ps(_mm256_permutevar_ps(pr, i1), x0, a[0][1]);
                a[1][0] = _mm256_fmadd_ps(_mm256_permutevar_ps(pg, i0), x1, a[1][0]);
                a[1][1] = _mm256_fmadd_ps(_mm256_permutevar_ps(pg, i1), x1, a[1][1]);
                a[2][0] = _mm256_fmadd_ps(_mm256_permutevar_ps(pb, i0), x2, a[2][0]);
                a[2][1] = _mm256_fmadd_ps(_mm256_permutevar_ps(pb, i1), x2, a[2][1]);
            } else {
                const __m256 v0 = _mm256_permutevar_ps(pg, i0), v1 = _mm256_permutevar_ps(pg, i1);
                a[0][0] = _mm256_fmadd_ps(v0, x0, a[0][0]);
                a[0][1] = _mm256_fmadd_ps(v1, x0, a[0][1]);
                a[1][0] = _mm256_fmadd_ps(v0, x1, a[1][0]);
                a[1][1] = _mm256_fmadd_ps(v1, x1, a[1][1]);
                a[2][0] = _mm256_fmadd_ps(v0, x2, a[2][0]);
                a[2][1] = _mm256_fmadd_ps(v1, x2, a[2][1]);
            }
        }
    }
    for (int c = 0; c < 3; c++)
        for (int p = 0; p < 2; p++) {
            acc[2 * p][c] = hsum4(_mm256_castps256_ps128(a[c][p]));
            acc[2 * p + 1][c] = hsum4(_mm256_extractf128_ps(a[c][p], 1));
        }
    for (int i = 0; i < 4; i++) acc[i][3] = 0.0f;
}

/* The AVX-512 kernel: a whole 4 x 4 block per channel in one register, lane
 * 4i + j for row i, column j: the palette row loaded into the low lanes,
 * vpermps picking each lane's entry by its 2-bit index, times x's 4 columns
 * broadcast to the four 128-bit lanes, so a block is 3 permutes and 3 FMAs.
 * Every lane sees the same FMAs in the same order as the AVX2 kernel's lane
 * for that entry, and the row sums are added as it adds them, so the two
 * give the same bits. Four block rows of a tile row go together (x loaded
 * once for four, twelve independent chains); each row's sums are as alone.
 * A column whose four blocks are all zero is skipped (it adds exactly 0, as
 * the AVX2 kernel's skip of a zero block does). */
__attribute__((target("avx512f"))) static inline __m512 bcast16(const float *p)
{
    return _mm512_broadcast_f32x4(_mm_loadu_ps(p));
}

__attribute__((target("avx512f"))) static void row_sums_avx512(const __m512 a[3], float acc[4][4])
{
    float l[3][16];
    for (int c = 0; c < 3; c++) _mm512_storeu_ps(l[c], a[c]);
    for (int i = 0; i < 4; i++) {
        for (int c = 0; c < 3; c++) acc[i][c] = (l[c][4 * i] + l[c][4 * i + 1]) + (l[c][4 * i + 2] + l[c][4 * i + 3]);
        acc[i][3] = 0.0f;
    }
}

/* The table offsets and index words of 16 consecutive blocks, computed 16
 * at a time (the scalar arithmetic was most of a block's instructions):
 * og/or_/ob the G, R and B palette rows (in floats), idx the index word. */
typedef struct blocks16 {
    uint32_t og[16], or_[16], ob[16], idx[16];
} blocks16;

/* Fills o for the 16 blocks at b; returns the blocks (bit k: block k) that
 * are not zero. With ep = c0 | c1 << 16 per block, an offset (in floats) is
 * (mode << 14 | v0 << 8 | v1 << 2) for G, whose endpoints are bits 5..10
 * and 21..26 of ep, and (mode << 12 | v0 << 7 | v1 << 2) for R (bits 11..15,
 * 27..31) and B (bits 0..4, 16..20): each a shift of ep per endpoint merged
 * by one vpternlogd ((a & c) | (b & ~c) or (a & c) | b), mode (c0 > c1, as
 * (c0 << 16) > ep) or'ed in under its mask. */
__attribute__((target("avx512f"))) static inline uint32_t offsets16_avx512(const uint8_t *b, blocks16 *o)
{
    const __m512i lo = _mm512_loadu_si512((const void *)b), hi = _mm512_loadu_si512((const void *)(b + 64));
    const __m512i even = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
    const __m512i odd = _mm512_setr_epi32(1, 3, 5, 7, 9, 11, 13, 15, 17, 19, 21, 23, 25, 27, 29, 31);
    const __m512i ep = _mm512_permutex2var_epi32(lo, even, hi);
    const __m512i ix = _mm512_permutex2var_epi32(lo, odd, hi);
    const __mmask16 mode = _mm512_cmpgt_epu32_mask(_mm512_slli_epi32(ep, 16), ep);
    const __m512i g =
        _mm512_ternarylogic_epi32(_mm512_slli_epi32(ep, 3), _mm512_srli_epi32(ep, 19), _mm512_set1_epi32(0x3f03), 0xe4);
    const __m512i r = _mm512_ternarylogic_epi32(
        _mm512_srli_epi32(ep, 4), _mm512_slli_epi32(_mm512_srli_epi32(ep, 27), 2), _mm512_set1_epi32(0xf80), 0xec);
    const __m512i e = _mm512_and_si512(ep, _mm512_set1_epi32(0x001f001f));
    const __m512i bl =
        _mm512_ternarylogic_epi32(_mm512_slli_epi32(e, 7), _mm512_srli_epi32(e, 14), _mm512_set1_epi32(0xf80), 0xec);
    const __m512i mode14 = _mm512_set1_epi32(1 << 14), mode12 = _mm512_set1_epi32(1 << 12);
    _mm512_storeu_si512((void *)o->og, _mm512_mask_or_epi32(g, mode, g, mode14));
    _mm512_storeu_si512((void *)o->or_, _mm512_mask_or_epi32(r, mode, r, mode12));
    _mm512_storeu_si512((void *)o->ob, _mm512_mask_or_epi32(bl, mode, bl, mode12));
    _mm512_storeu_si512((void *)o->idx, ix);
    return (uint32_t)_mm512_test_epi32_mask(ep, ep);
}

/* The offsets of one block, as offsets16_avx512 computes them; 1 when the
 * block is not zero. */
static inline uint32_t offsets1(const uint8_t *b, blocks16 *o, int k)
{
    uint16_t e[2];
    memcpy(e, b, 4);
    memcpy(&o->idx[k], b + 4, 4);
    const unsigned c0 = e[0], c1 = e[1], mode = c0 > c1;
    o->og[k] = ((mode << 12) | (((c0 >> 5) & 63u) << 6) | ((c1 >> 5) & 63u)) * 4;
    o->or_[k] = ((mode << 10) | ((c0 >> 11) << 5) | (c1 >> 11)) * 4;
    o->ob[k] = ((mode << 10) | ((c0 & 31u) << 5) | (c1 & 31u)) * 4;
    return (c0 | c1) != 0;
}

/* A palette row into the low lanes of a register (vpermps reads lanes 0..3
 * only): a plain load, no shuffle. */
__attribute__((target("avx512f"))) static inline __m512 pal16(const float *p)
{
    return _mm512_castps128_ps512(_mm_loadu_ps(p));
}

/* Block rows per pass: x is loaded once for them, and their 12 accumulators
 * are independent chains (2 rows a pass took 1.15x the time, 3 rows 1.05x,
 * N = 8192 on an AVX-512 EPYC). */
#define RADM_AVX512_ROWS 4

/* A run of at most 16 blocks of one tile, the rows' block rows from bb. */
typedef struct group16 {
    const uint8_t *bb;
    size_t stride;  /* bytes from one block row to the next in this tile */
    uint32_t count; /* blocks, 1..16 */
    size_t col;     /* the first column */
    uint32_t tx, bx0;
} group16;

/* The group after g in the tile row (absent tiles skipped); 0 at the end. */
static inline int group_next(const radm_runtime *rt, const tile_ref *row_tiles, uint32_t local, group16 *g)
{
    uint32_t tx = g->tx, bx0 = g->bx0 + 16;
    for (; tx < rt->tiles_x; tx++, bx0 = 0) {
        const tile_ref *t = &row_tiles[tx];
        if (!t->blocks || bx0 >= t->blocks_x) continue;
        g->tx = tx;
        g->bx0 = bx0;
        g->stride = (size_t)t->blocks_x * 8;
        g->bb = t->blocks + (size_t)local * g->stride + (size_t)bx0 * 8;
        g->count = t->blocks_x - bx0 < 16 ? t->blocks_x - bx0 : 16;
        g->col = (size_t)tx * rt->ts + 4 * (size_t)bx0;
        return 1;
    }
    return 0;
}

/* The offsets of a group's blocks; returns the columns (bit k: block k)
 * where a row's block is not zero. */
__attribute__((target("avx512f"), always_inline)) static inline uint32_t group_offsets(const group16 *g, const int rows,
                                                                                       blocks16 *o)
{
    uint32_t live = 0;
    if (g->count == 16) {
        for (int q = 0; q < rows; q++) live |= offsets16_avx512(g->bb + q * g->stride, &o[q]);
    } else {
        for (uint32_t k = 0; k < g->count; k++)
            for (int q = 0; q < rows; q++) live |= offsets1(g->bb + q * g->stride + 8 * k, &o[q], (int)k) << k;
    }
    return live;
}

/* ROWS block rows of one group: a[q][c] += palette_c[index] * x_c, lane
 * 4i + j. RGB and ROWS are constants where it is inlined, so the loop has
 * no branch but its own. */
__attribute__((target("avx512f"), always_inline)) static inline void
blocks_avx512(const blocks16 *o, uint32_t live, const float *xr, const float *xg, const float *xb, const float *tr,
              const float *tg, const float *tb, const int rgb, const int rows, __m512 (*a)[3])
{
    const __m512i sh = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
    const __m512i m3 = _mm512_set1_epi32(3);
    for (; live; live &= live - 1) {
        const uint32_t k = (uint32_t)__builtin_ctz(live);
        const __m512 x0 = bcast16(xr + 4 * k), x1 = bcast16(xg + 4 * k), x2 = bcast16(xb + 4 * k);
        for (int q = 0; q < rows; q++) {
            const __m512i vi = _mm512_and_si512(_mm512_srlv_epi32(_mm512_set1_epi32((int)o[q].idx[k]), sh), m3);
            if (rgb) {
                a[q][0] = _mm512_fmadd_ps(_mm512_permutexvar_ps(vi, pal16(tr + o[q].or_[k])), x0, a[q][0]);
                a[q][1] = _mm512_fmadd_ps(_mm512_permutexvar_ps(vi, pal16(tg + o[q].og[k])), x1, a[q][1]);
                a[q][2] = _mm512_fmadd_ps(_mm512_permutexvar_ps(vi, pal16(tb + o[q].ob[k])), x2, a[q][2]);
            } else {
                const __m512 v = _mm512_permutexvar_ps(vi, pal16(tg + o[q].og[k]));
                a[q][0] = _mm512_fmadd_ps(v, x0, a[q][0]);
                a[q][1] = _mm512_fmadd_ps(v, x1, a[q][1]);
                a[q][2] = _mm512_fmadd_ps(v, x2, a[q][2]);
            }
        }
    }
}

/* ROWS block rows from br of one tile row, group by group. The next group's
 * offsets are computed before this group's blocks, so their stores are long
 * done when the loads come (computed just before, the loads waited on them).
 * The next ROWS block rows' bytes are prefetched in every group, when they
 * are in this tile row: a block row is one run of bytes per tile, more
 * streams than the hardware prefetchers follow. */
__attribute__((target("avx512f"), always_inline)) static inline void
rows_avx512(const radm_runtime *rt, uint32_t br, const int rgb, const int rows, float (*acc)[4][4])
{
    const uint32_t r0 = br * 4;
    const uint32_t ty = r0 / rt->ts;
    const uint32_t local = (r0 - ty * rt->ts) / 4;
    const uint32_t ahead = local + 2 * (uint32_t)rows <= rt->ts / 4 ? (uint32_t)rows : 0;
    const tile_ref *row_tiles = rt->tiles + (size_t)ty * rt->tiles_x;
    const float *xr = rt->xc, *xg = rt->xc + rt->xc_stride, *xb = rt->xc + 2 * (size_t)rt->xc_stride;
    const float *tg = rt->tab_g, *tr = rgb ? rt->tab_r : tg, *tb = rgb ? rt->tab_b : tg;
    __m512 a[RADM_AVX512_ROWS][3];
    for (int q = 0; q < RADM_AVX512_ROWS; q++)
        for (int c = 0; c < 3; c++) a[q][c] = _mm512_setzero_ps();
    blocks16 o[2][RADM_AVX512_ROWS];
    group16 g = {.tx = 0, .bx0 = (uint32_t)-16}, gn;
    int have = group_next(rt, row_tiles, local, &g), cur = 0;
    uint32_t live = have ? group_offsets(&g, rows, o[cur]) : 0, live_next = 0;
    while (have) {
        gn = g;
        const int more = group_next(rt, row_tiles, local, &gn);
        if (more) live_next = group_offsets(&gn, rows, o[cur ^ 1]);
        if (ahead)
            for (int q = 0; q < rows; q++) {
                _mm_prefetch((const char *)(g.bb + (ahead + q) * g.stride), _MM_HINT_T0);
                _mm_prefetch((const char *)(g.bb + (ahead + q) * g.stride + 64), _MM_HINT_T0);
            }
        blocks_avx512(o[cur], live, xr + g.col, xg + g.col, xb + g.col, tr, tg, tb, rgb, rows, a);
        g = gn;
        have = more;
        live = live_next;
        cur ^= 1;
    }
    for (int q = 0; q < rows; q++) row_sums_avx512(a[q], acc[q]);
}

__attribute__((target("avx512f"))) static void dense_block_rows_avx512(const radm_runtime *rt, uint32_t br,
                                                                       uint32_t rows, float (*acc)[4][4])
{
#define RADM_ROWS_CASE(n)                   \
    case n:                                 \
        if (rt->channels == 3)              \
            rows_avx512(rt, br, 1, n, acc); \
        else                                \
            rows_avx512(rt, br, 0, n, acc); \
        break;
    switch (rows) {
        RADM_ROWS_CASE(1)
        RADM_ROWS_CASE(2)
        RADM_ROWS_CASE(3)
        RADM_ROWS_CASE(4)
    }
#undef RADM_ROWS_CASE
}
#endif

/* Storage row s's output from acc (T x, or G x in the irradiance form, for
 * that row): what the job asks for, into the row's patch (perm[s]). The
 * row's albedo, emission and direct light are read in storage order
 * (rt->rows, rt->x), not gathered from the patch list at perm[s]. */
static inline void row_output(const radm_runtime *rt, uint32_t s, const float acc[4])
{
    const row_info *ri = &rt->rows[s];
    float *out = rt->job_out + (size_t)rt->asset->perm[s] * 3;
    /* acc is T x (exitance form) or G x, the irradiance (irradiance
     * form, T x = albedo * G x) */
    float tx[3], irr[3];
    for (int c = 0; c < 3; c++) {
        const float al = ri->albedo[c];
        tx[c] = rt->irradiance_form ? al * acc[c] : acc[c];
        irr[c] = rt->irradiance_form ? acc[c] : (al > 1e-4f ? acc[c] / al : 0.0f);
    }
    if (rt->job_full > 0) {
        const float *d = rt->x + (size_t)s * 4; /* the direct light, gathered in storage order */
        for (int c = 0; c < 3; c++) {
            float base = d[c];
            if (rt->feed_direct) base += ri->emission[c];
            out[c] = base + tx[c];
        }
    } else {
        for (int c = 0; c < 3; c++) out[c] = rt->job_full < 0 ? irr[c] : tx[c];
    }
}

/* The rows of block rows [br0, br1): dense, sparse, then the output. */
static void run_rows(radm_runtime *rt, uint32_t br0, uint32_t br1)
{
    const radm_asset *a = rt->asset;
    const float *x = rt->x;
#if RADM_RUNTIME_AVX2
    float group[RADM_AVX512_ROWS][4][4];
    uint32_t group_br = 0, group_rows = 0; /* group holds block rows group_br .. + group_rows - 1 */
#endif
    for (uint32_t br = br0; br < br1; br++) {
        float acc[4][4];
        const uint32_t r0 = br * 4;
#if RADM_RUNTIME_AVX2
        if (rt->kernel == RADM_RUNTIME_KERNEL_AVX512) {
            if (br >= group_br + group_rows) {
                /* with up to RADM_AVX512_ROWS - 1 more block rows in this range and this tile row */
                const uint32_t tile_end = (r0 / rt->ts + 1) * (rt->ts / 4);
                uint32_t rows = RADM_AVX512_ROWS;
                if (rows > br1 - br) rows = br1 - br;
                if (rows > tile_end - br) rows = tile_end - br;
                dense_block_rows_avx512(rt, br, rows, group);
                group_br = br;
                group_rows = rows;
            }
            memcpy(acc, group[br - group_br], sizeof acc);
        } else if (rt->kernel == RADM_RUNTIME_KERNEL_AVX2) {
            dense_block_row_avx2(rt, br, acc);
        } else
#endif
            dense_block_row(rt, br, acc);
        for (uint32_t i = 0; i < 4; i++) {
            const uint32_t s = r0 + i;
            if (s >= rt->m) break;
            if (a->has_sparse) {
                const uint32_t k0 = a->sparse_row_start[s], k1 = a->sparse_row_start[s + 1];
                for (uint32_t k = k0; k < k1; k++) {
                    const float *xs = x + (size_t)a->sparse_col[k] * 4;
                    if (rt->channels == 3) {
                        const float *v = a->sparse_value + (size_t)k * 3;
                        for (int c = 0; c < 3; c++) acc[i][c] += v[c] * xs[c];
                    } else {
                        const float v = a->sparse_value[k];
                        for (int c = 0; c < 3; c++) acc[i][c] += v * xs[c];
                    }
                }
            }
            row_output(rt, s, acc[i]);
        }
    }
}

static void run_share(radm_runtime *rt, uint32_t index)
{
    run_rows(rt, rt->row_block_start[index], rt->row_block_start[index + 1]);
}

static void *worker_main(void *arg)
{
    worker *w = arg;
    radm_runtime *rt = w->rt;
    uint64_t seen = 0;
    for (;;) {
        pthread_mutex_lock(&rt->lock);
        while (rt->generation == seen && !rt->stop) pthread_cond_wait(&rt->start_cond, &rt->lock);
        if (rt->stop) {
            pthread_mutex_unlock(&rt->lock);
            break;
        }
        seen = rt->generation;
        pthread_mutex_unlock(&rt->lock);
        run_share(rt, w->index);
        pthread_mutex_lock(&rt->lock);
        if (--rt->pending == 0) pthread_cond_signal(&rt->done_cond);
        pthread_mutex_unlock(&rt->lock);
    }
    return NULL;
}

radm_result radm_runtime_begin(radm_runtime *rt, radm_runtime_output what, const float *direct, float *out,
                               radm_error *err)
{
    if (!rt || !direct || !out)
        return radm_rt_null_(err, "radm_runtime_begin", !rt ? "the runtime" : !direct ? "direct" : "out");
    if (direct == out)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "radm_runtime_begin", UINT64_MAX,
                              "direct and out are the same array (the frame reads one while it writes the other)");
    if (rt->job_open)
        return radm_error_set(err, RADM_ERROR_STATE, "", "radm_runtime_begin", UINT64_MAX,
                              "a frame is open: radm_runtime_end it before the next (or before radm_runtime_solve)");
    if (what != RADM_OUTPUT_RADIOSITY && what != RADM_OUTPUT_TRANSFER && what != RADM_OUTPUT_IRRADIANCE)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "runtime", UINT64_MAX, "unknown output %d",
                              (int)what);
    radm_result r = radm_rt_check_finite_(direct, rt->n, "direct light", err);
    if (r != RADM_OK) return r;
    const radm_asset *a = rt->asset;
    /* Gather x in storage order before any row needs any column. */
    for (uint32_t s = 0; s < rt->m; s++) {
        const float *d = direct + (size_t)a->perm[s] * 3;
        float *xs = rt->x + (size_t)s * 4;
        xs[0] = d[0];
        xs[1] = d[1];
        xs[2] = d[2];
        rt->xc[s] = d[0];
        rt->xc[rt->xc_stride + s] = d[1];
        rt->xc[2 * (size_t)rt->xc_stride + s] = d[2];
    }
    rt->job_direct = direct;
    rt->job_out = out;
    rt->job_full = what == RADM_OUTPUT_RADIOSITY ? 1 : what == RADM_OUTPUT_TRANSFER ? 0 : -1;
    memset(rt->row_done, 0, rt->mp / 4 ? rt->mp / 4 : 1);
    rt->job_open = 1;
    return RADM_OK;
}

uint32_t radm_runtime_row_count(const radm_runtime *rt) { return rt ? rt->mp / 4 : 0; }

void radm_runtime_solve_rows(radm_runtime *rt, uint32_t first, uint32_t count)
{
    if (!rt || !rt->job_open) return; /* radm_runtime_end reports it */
    const uint32_t rows = rt->mp / 4;
    if (first >= rows) return;
    const uint32_t end = count > rows - first ? rows : first + count;
    run_rows(rt, first, end);
    memset(rt->row_done + first, 1, end - first);
}

/* Closes the open frame: the patches outside the matrix. */
static void close_frame(radm_runtime *rt)
{
    rt->job_open = 0;
    const radm_asset *a = rt->asset;
    for (uint32_t i = 0; i < rt->outside_count; i++) {
        const uint32_t p = rt->outside[i];
        for (int c = 0; c < 3; c++) {
            float v = 0.0f;
            if (rt->job_full > 0) {
                v = rt->job_direct[(size_t)p * 3 + c];
                if (rt->feed_direct) v += a->patches[p].emission[c];
            }
            rt->job_out[(size_t)p * 3 + c] = v;
        }
    }
}

radm_result radm_runtime_end(radm_runtime *rt, radm_error *err)
{
    if (!rt) return radm_rt_null_(err, "radm_runtime_end", "the runtime");
    if (!rt->job_open)
        return radm_error_set(err, RADM_ERROR_STATE, "", "radm_runtime_end", UINT64_MAX,
                              "no frame is open (radm_runtime_begin failed or was not called)");
    const uint32_t rows = rt->mp / 4;
    for (uint32_t r = 0; r < rows; r++)
        if (!rt->row_done[r]) {
            rt->job_open = 0;
            return radm_error_set(err, RADM_ERROR_STATE, "", "radm_runtime_end", UINT64_MAX,
                                  "row %u of %u was never solved (radm_runtime_solve_rows): the frame is not whole", r,
                                  rows);
        }
    close_frame(rt);
    return RADM_OK;
}

/* A frame on the pool: the block rows split evenly over its threads. */
static radm_result run_frame(radm_runtime *rt, const float *direct, float *out, radm_runtime_output what,
                             radm_error *err)
{
    radm_result r = radm_runtime_begin(rt, what, direct, out, err);
    if (r != RADM_OK) return r;
    if (rt->started) {
        pthread_mutex_lock(&rt->lock);
        rt->pending = rt->started;
        rt->generation++;
        pthread_cond_broadcast(&rt->start_cond);
        pthread_mutex_unlock(&rt->lock);
    }
    run_share(rt, 0);
    if (rt->started) {
        pthread_mutex_lock(&rt->lock);
        while (rt->pending) pthread_cond_wait(&rt->done_cond, &rt->lock);
        pthread_mutex_unlock(&rt->lock);
    }
    close_frame(rt); /* the pool ran every row */
    return RADM_OK;
}

radm_result radm_runtime_solve(radm_runtime *rt, const float *direct, float *radiosity, radm_error *err)
{
    return run_frame(rt, direct, radiosity, RADM_OUTPUT_RADIOSITY, err);
}

radm_result radm_runtime_irradiance(radm_runtime *rt, const float *direct, float *out, radm_error *err)
{
    return run_frame(rt, direct, out, RADM_OUTPUT_IRRADIANCE, err);
}

radm_result radm_runtime_transfer(radm_runtime *rt, const float *direct, float *out, radm_error *err)
{
    return run_frame(rt, direct, out, RADM_OUTPUT_TRANSFER, err);
}

/* ---- create / destroy ------------------------------------------------------------ */

static void *counted_calloc(radm_runtime *rt, size_t count, size_t size)
{
    void *p = radm_rt_alloc_zero_(&rt->al, count, size);
    if (p) rt->heap_bytes += count * size;
    return p;
}

/* The options a runtime can be made with. */
static radm_result check_options(const radm_runtime_options *opt, radm_error *err)
{
    if (opt->threads > RADM_RUNTIME_MAX_THREADS)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "runtime options", UINT64_MAX,
                              "threads %u: at most %u (0 = one per processor)", opt->threads, RADM_RUNTIME_MAX_THREADS);
    if (opt->kernel != RADM_RUNTIME_KERNEL_AUTO && opt->kernel != RADM_RUNTIME_KERNEL_PORTABLE &&
        opt->kernel != RADM_RUNTIME_KERNEL_AVX2 && opt->kernel != RADM_RUNTIME_KERNEL_AVX512)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "runtime options", UINT64_MAX, "unknown kernel %d",
                              (int)opt->kernel);
    return RADM_OK;
}

/* What of META this runtime evaluates. */
static radm_result check_meta_supported(const radm_meta *meta, radm_error *err)
{
    if (meta->dense_codec != RADM_CODEC_BC1)
        return radm_error_set(err, RADM_ERROR_UNSUPPORTED, "", "section META", UINT64_MAX, "dense codec %u is not BC1",
                              meta->dense_codec);
    if (!radm_bc1_decoder_valid((int)meta->bc1_decoder))
        return radm_error_set(err, RADM_ERROR_UNSUPPORTED, "", "section META", UINT64_MAX,
                              "unknown BC1 decoder rule %u", meta->bc1_decoder);
    if (meta->channel_count != 1 && meta->channel_count != 3)
        return radm_error_set(err, RADM_ERROR_UNSUPPORTED, "", "section META", UINT64_MAX,
                              "channel count %u (1 or 3 supported)", meta->channel_count);
    if (meta->feed != RADM_FEED_DIRECT && meta->feed != RADM_FEED_EMISSION)
        return radm_error_set(err, RADM_ERROR_UNSUPPORTED, "", "section META", UINT64_MAX, "unknown feed %u",
                              meta->feed);
    return RADM_OK;
}

/* The direct light's occupancy and the per-frame buffers: palette tables,
 * tile references, x in both layouts. */
static radm_result alloc_buffers(radm_runtime *rt, radm_error *err)
{
    radm_result dr = radm_direct_create(rt->asset, &rt->al, &rt->direct, err);
    if (dr != RADM_OK) return dr;
    rt->inverse = radm_direct_inverse_(rt->direct);
    rt->heap_bytes += radm_direct_heap_bytes_(rt->direct);
    rt->tab_g = counted_calloc(rt, 2u * 64 * 64 * 4, sizeof(float));
    if (rt->channels == 3) {
        rt->tab_r = counted_calloc(rt, 2u * 32 * 32 * 4, sizeof(float));
        rt->tab_b = counted_calloc(rt, 2u * 32 * 32 * 4, sizeof(float));
    }
    rt->tiles = counted_calloc(rt, (size_t)rt->tiles_x * rt->tiles_y, sizeof *rt->tiles);
    rt->x = counted_calloc(rt, (size_t)rt->mp * 4 + 16, sizeof(float));
    rt->xc_stride = rt->mp + 16;
    rt->xc = counted_calloc(rt, (size_t)rt->xc_stride * 3, sizeof(float));
    rt->rows = counted_calloc(rt, (size_t)rt->m + 1, sizeof *rt->rows);
    rt->row_done = counted_calloc(rt, (size_t)rt->mp / 4 + 1, 1);
    if (!rt->tab_g || (rt->channels == 3 && (!rt->tab_r || !rt->tab_b)) || !rt->tiles || !rt->x || !rt->xc ||
        !rt->rows || !rt->row_done)
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "runtime", UINT64_MAX,
                              "out of memory for a runtime of %u patches", rt->asset->meta.patch_count);
    return RADM_OK;
}

/* AUTO: the widest kernel the processor runs (tests run every one). */
static radm_result pick_kernel(radm_runtime *rt, radm_runtime_kernel asked, radm_error *err)
{
    rt->kernel = RADM_RUNTIME_KERNEL_PORTABLE;
#if RADM_RUNTIME_AVX2
    const int has_avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    const int has_avx512 = has_avx2 && __builtin_cpu_supports("avx512f");
    if (asked == RADM_RUNTIME_KERNEL_AUTO)
        rt->kernel = has_avx512 ? RADM_RUNTIME_KERNEL_AVX512
                     : has_avx2 ? RADM_RUNTIME_KERNEL_AVX2
                                : RADM_RUNTIME_KERNEL_PORTABLE;
    else if ((asked == RADM_RUNTIME_KERNEL_AVX2 && has_avx2) || (asked == RADM_RUNTIME_KERNEL_AVX512 && has_avx512))
        rt->kernel = asked;
#else
    const int has_avx2 = 0, has_avx512 = 0;
#endif
    if (rt->kernel != asked && asked != RADM_RUNTIME_KERNEL_AUTO)
        return radm_error_set(err, RADM_ERROR_UNSUPPORTED, "", "runtime", UINT64_MAX,
                              "the %s kernel needs a processor with %s (this one has%s%s)",
                              asked == RADM_RUNTIME_KERNEL_AVX512 ? "AVX-512" : "AVX2",
                              asked == RADM_RUNTIME_KERNEL_AVX512 ? "AVX-512F" : "AVX2 and FMA",
                              has_avx2 ? " AVX2" : " neither", has_avx512 ? " AVX-512F" : "");
    return RADM_OK;
}

/* The patches outside the matrix. */
static radm_result list_outside(radm_runtime *rt, radm_error *err)
{
    rt->outside_count = rt->n - rt->m;
    rt->outside = counted_calloc(rt, rt->outside_count, sizeof *rt->outside);
    if (!rt->outside) return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "runtime", UINT64_MAX, "out of memory");
    for (uint32_t p = 0, k = 0; p < rt->n; p++)
        if (rt->inverse[p] == UINT32_MAX && k < rt->outside_count) rt->outside[k++] = p;
    return RADM_OK;
}

/* Palette tables with the log decode folded in. */
static void fill_tables(radm_runtime *rt)
{
    const radm_meta *meta = &rt->asset->meta;
    float lut[3][256];
    const radm_bc1_decoder rule = (radm_bc1_decoder)meta->bc1_decoder;
    memset(lut, 0, sizeof lut);
    for (uint32_t c = 0; c < 3; c++)
        if (c < rt->channels) radm_logcode_table(meta->channel[c].vmax, meta->channel[c].log_range, &lut[c][0]);
    if (rt->channels == 3) {
        build_table(rt->tab_r, 0, rule, lut[0]);
        build_table(rt->tab_g, 1, rule, lut[1]);
        build_table(rt->tab_b, 2, rule, lut[2]);
    } else {
        /* Grey: the value is in the G code (SPEC.md 9). */
        build_table(rt->tab_g, 1, rule, lut[0]);
    }
}

/* Tiles: where each one's blocks are, and the asset bytes the runtime reads. */
/* Each storage row's albedo and emission, in storage order. */
static void fill_rows(radm_runtime *rt)
{
    const radm_asset *asset = rt->asset;
    for (uint32_t s = 0; s < rt->m; s++) {
        const uint32_t p = asset->perm[s];
        row_info *ri = &rt->rows[s];
        memcpy(ri->albedo, asset->patches[p].albedo, sizeof ri->albedo);
        memcpy(ri->emission, asset->patches[p].emission, sizeof ri->emission);
    }
}

static void map_tiles(radm_runtime *rt)
{
    const radm_asset *asset = rt->asset;
    for (uint32_t ty = 0; ty < rt->tiles_y; ty++) {
        for (uint32_t tx = 0; tx < rt->tiles_x; tx++) {
            size_t bytes = 0;
            uint32_t w = 0, h = 0;
            tile_ref *t = &rt->tiles[(size_t)ty * rt->tiles_x + tx];
            t->blocks = radm_tile_blocks(asset, tx, ty, &bytes);
            radm_tile_extent(asset, tx, ty, &w, &h);
            t->blocks_x = w / 4;
            rt->asset_bytes += bytes;
        }
    }
    rt->asset_bytes += (size_t)rt->m * sizeof(uint32_t);
    if (asset->has_sparse)
        rt->asset_bytes += (size_t)(rt->m + 1) * 4 + (size_t)asset->sparse_nnz * 4 * (1 + rt->channels);
}

/* The pool's lock and conditions; each one made is unmade on a later failure,
 * as pool_ready (which tells destroy to) is not yet set. */
static radm_result init_sync(radm_runtime *rt, radm_error *err)
{
    if (pthread_mutex_init(&rt->lock, NULL) != 0)
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "runtime", UINT64_MAX, "no mutex");
    if (pthread_cond_init(&rt->start_cond, NULL) != 0) {
        pthread_mutex_destroy(&rt->lock);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "runtime", UINT64_MAX, "no condition variable");
    }
    if (pthread_cond_init(&rt->done_cond, NULL) != 0) {
        pthread_cond_destroy(&rt->start_cond);
        pthread_mutex_destroy(&rt->lock);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "runtime", UINT64_MAX, "no condition variable");
    }
    return RADM_OK;
}

/* Threads: block rows split evenly (the work per block row is about the
 * same: every row crosses all column tiles). */
static radm_result start_pool(radm_runtime *rt, uint32_t threads, radm_error *err)
{
    threads = radm_threads_resolve(threads);
    if (threads > RADM_RUNTIME_MAX_THREADS) threads = RADM_RUNTIME_MAX_THREADS;
    const uint32_t block_rows = rt->mp / 4;
    if (threads > block_rows && block_rows > 0) threads = block_rows;
    if (threads == 0) threads = 1;
    rt->threads = threads;
    rt->row_block_start = counted_calloc(rt, threads + 1, sizeof *rt->row_block_start);
    rt->workers = counted_calloc(rt, threads, sizeof *rt->workers);
    if (!rt->row_block_start || !rt->workers)
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "runtime", UINT64_MAX, "out of memory");
    for (uint32_t t = 0; t <= threads; t++) rt->row_block_start[t] = (uint32_t)((uint64_t)block_rows * t / threads);
    radm_result r = init_sync(rt, err);
    if (r != RADM_OK) return r;
    rt->pool_ready = 1;
    for (uint32_t t = 1; t < threads; t++) {
        worker *w = &rt->workers[t];
        w->rt = rt;
        w->index = t;
        if (pthread_create(&w->thread, NULL, worker_main, w) != 0)
            return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "runtime", UINT64_MAX,
                                  "could not start worker thread %u", t);
        rt->started++;
    }
    return RADM_OK;
}

radm_result radm_runtime_create(const radm_asset *asset, const radm_runtime_options *options, radm_runtime **out,
                                radm_error *err)
{
    if (!asset || !out) return radm_rt_null_(err, "radm_runtime_create", !asset ? "the asset" : "out");
    *out = NULL;
    radm_runtime_options opt;
    memset(&opt, 0, sizeof opt);
    if (options) opt = *options;
    radm_result r = check_options(&opt, err);
    if (r != RADM_OK) return r;
    r = radm_rt_allocator_take_(&opt.allocator, &opt.allocator, err);
    if (r != RADM_OK) return r;
    const radm_meta *meta = &asset->meta;
    r = check_meta_supported(meta, err);
    if (r != RADM_OK) return r;
    radm_runtime *rt = radm_rt_alloc_zero_(&opt.allocator, 1, sizeof *rt);
    if (!rt) return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "runtime", UINT64_MAX, "out of memory");
    rt->al = opt.allocator;
    rt->heap_bytes = sizeof *rt;
    rt->asset = asset;
    rt->n = meta->patch_count;
    rt->m = meta->matrix_size;
    rt->mp = asset->padded_size;
    rt->channels = meta->channel_count;
    rt->ts = meta->tile_size;
    rt->tiles_x = asset->tiles_x;
    rt->tiles_y = asset->tiles_y;
    rt->feed_direct = meta->feed == RADM_FEED_DIRECT;
    rt->irradiance_form = meta->transfer == RADM_TRANSFER_IRRADIANCE;

    /* On a failure destroy undoes what was made: a zeroed field is nothing to
     * free, and the pool is torn down once pool_ready is set. */
    r = alloc_buffers(rt, err);
    if (r == RADM_OK) r = pick_kernel(rt, opt.kernel, err);
    if (r == RADM_OK) r = list_outside(rt, err);
    if (r == RADM_OK) {
        fill_tables(rt);
        fill_rows(rt);
        map_tiles(rt);
        r = start_pool(rt, opt.threads, err);
    }
    if (r != RADM_OK) {
        radm_runtime_destroy(rt);
        return r;
    }
    *out = rt;
    return RADM_OK;
}

void radm_runtime_destroy(radm_runtime *rt)
{
    if (!rt) return;
    if (rt->pool_ready) {
        pthread_mutex_lock(&rt->lock);
        rt->stop = 1;
        pthread_cond_broadcast(&rt->start_cond);
        pthread_mutex_unlock(&rt->lock);
        for (uint32_t t = 1; t <= rt->started; t++) pthread_join(rt->workers[t].thread, NULL);
        pthread_cond_destroy(&rt->done_cond);
        pthread_cond_destroy(&rt->start_cond);
        pthread_mutex_destroy(&rt->lock);
    }
    const radm_allocator al = rt->al;
    radm_direct_destroy(rt->direct);
    radm_rt_release_(&al, rt->outside);
    radm_rt_release_(&al, rt->tab_r);
    radm_rt_release_(&al, rt->tab_g);
    radm_rt_release_(&al, rt->tab_b);
    radm_rt_release_(&al, rt->tiles);
    radm_rt_release_(&al, rt->x);
    radm_rt_release_(&al, rt->xc);
    radm_rt_release_(&al, rt->rows);
    radm_rt_release_(&al, rt->row_done);
    radm_rt_release_(&al, rt->row_block_start);
    radm_rt_release_(&al, rt->workers);
    radm_rt_release_(&al, rt);
}

const radm_asset *radm_runtime_asset(const radm_runtime *rt) { return rt ? rt->asset : NULL; }

uint32_t radm_runtime_threads(const radm_runtime *rt) { return rt ? rt->threads : 0; }

radm_runtime_kernel radm_runtime_kernel_used(const radm_runtime *rt)
{
    return rt ? rt->kernel : RADM_RUNTIME_KERNEL_PORTABLE;
}

size_t radm_runtime_memory_bytes(const radm_runtime *rt) { return rt ? rt->heap_bytes + rt->asset_bytes : 0; }

const radm_direct *radm_runtime_direct(const radm_runtime *rt) { return rt ? rt->direct : NULL; }
