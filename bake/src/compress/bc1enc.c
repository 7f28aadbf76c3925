/* bc1enc.c: BC1 block encoders (stb_dxt, libsquish, and radm's matrix-aware
 * refinement) behind one call, all encoding for a named decoder rule. */
#include "radm_compress.h"

#include <immintrin.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <stb_dxt.h>
#include <string.h>

#include "logcode_encode.h"
#include "squish_shim.h"

/* Weight of the per-block-row bias term against the squared error. Errors
 * that share a sign add up in B = D + T D (a row of T meets a smooth D), so
 * a consistent bias along a block row costs more than scatter. */
#define RADM_BC1_ROW_BIAS_WEIGHT 1.0f

const char *radm_bc1_encoder_name(radm_bc1_encoder encoder)
{
    switch (encoder) {
    case RADM_BC1_ENCODER_STB: return "stb";
    case RADM_BC1_ENCODER_SQUISH: return "squish";
    case RADM_BC1_ENCODER_RADM:
    case RADM_BC1_ENCODER_DEFAULT: return "radm";
    default: return "invalid";
    }
}

static void to_rgba(const uint8_t codes[16][3], uint8_t rgba[64])
{
    for (int t = 0; t < 16; t++) {
        rgba[4 * t + 0] = codes[t][0];
        rgba[4 * t + 1] = codes[t][1];
        rgba[4 * t + 2] = codes[t][2];
        rgba[4 * t + 3] = 255;
    }
}

static void put_block(uint8_t block[8], uint16_t c0, uint16_t c1, uint32_t idx)
{
    block[0] = (uint8_t)(c0 & 0xff);
    block[1] = (uint8_t)(c0 >> 8);
    block[2] = (uint8_t)(c1 & 0xff);
    block[3] = (uint8_t)(c1 >> 8);
    block[4] = (uint8_t)(idx & 0xff);
    block[5] = (uint8_t)((idx >> 8) & 0xff);
    block[6] = (uint8_t)((idx >> 16) & 0xff);
    block[7] = (uint8_t)(idx >> 24);
}

/* Nearest 5- or 6-bit endpoint value for an 8-bit target (bit replication;
 * ties to the lower value), as tables: near_ep[0] for 5 bits, [1] for 6. */
static uint8_t near_ep[2][256];
static pthread_once_t near_once = PTHREAD_ONCE_INIT;

static void near_init(void)
{
    for (int b = 0; b < 2; b++)
        for (int v8 = 0; v8 < 256; v8++) {
            int best = 0, bd = 1 << 30, n = b ? 64 : 32;
            for (int v = 0; v < n; v++) {
                int e = b ? ((v << 2) | (v >> 4)) : ((v << 3) | (v >> 2));
                int d = e > v8 ? e - v8 : v8 - e;
                if (d < bd) {
                    bd = d;
                    best = v;
                }
            }
            near_ep[b][v8] = (uint8_t)best;
        }
}

/* ---- the refinement's cost, fast ------------------------------------------
 *
 * The cost of endpoints (c0, c1) is what the radiosity sees: each texel takes
 * the palette entry nearest in the linear domain (channel weights inside);
 * the cost is sum_t w_x^2 |P - lin|^2 + sum_rows |sum_x w_x (P - lin)|^2.
 * It is evaluated for every candidate of the search below, so it is written
 * for speed: float32 (the differences it ranks are far above float32's
 * rounding), SSE2 (the x86-64 baseline) with an AVX2 twin that computes the
 * same floats (see cost_sse2), one 4-lane vector per block row (lane =
 * column x, so the column weights are one vector), and the channel weights
 * folded in as sqrt(w) scales of lin and of the palette. Every sum runs in a
 * fixed order, so the bytes are the same on every machine and thread count. */

/* The palette codes of every endpoint pair, per channel, for one rule, built
 * once from radm_bc1_palette itself (so they are that function's values by
 * construction): entry [four][v0][v1] holds palette entries 2 and 3 of that
 * channel for endpoint values v0, v1 (5 or 6 bits) in the 4-colour (four = 1,
 * c0 > c1) or 3-colour mode. Every rule's channel k depends only on the two
 * endpoints' channel k and the mode. Pairs that no c0, c1 can give (4-colour
 * with red v0 < v1, 3-colour with red v0 > v1) stay 0 and are never read. */
typedef struct pal_lut {
    uint8_t rb[2][2][32][32][2]; /* [channel 0 = red, 1 = blue][four][v0][v1][entry 2, 3] */
    uint8_t g[2][64][64][2];
} pal_lut;

static pal_lut pal_luts[RADM_BC1_DECODER_MAX_ENUM];
static pthread_once_t pal_once[RADM_BC1_DECODER_MAX_ENUM] = {PTHREAD_ONCE_INIT, PTHREAD_ONCE_INIT, PTHREAD_ONCE_INIT,
                                                             PTHREAD_ONCE_INIT, PTHREAD_ONCE_INIT};
_Static_assert(RADM_BC1_DECODER_MAX_ENUM == 5, "one pthread_once per rule");

/* One channel's entries for endpoint values a, b (of `bits`, at `shift` in
 * the 565 word) in the wanted mode, or 0 when no c0, c1 gives that. The
 * other channels only force the mode: red when the channel is not red,
 * green when red is equal. */
static int fill_pair(radm_bc1_decoder rule, int shift, int a, int b, int four, uint8_t out[2])
{
    uint16_t c0 = (uint16_t)(a << shift), c1 = (uint16_t)(b << shift);
    if (shift != 11) {
        if (four)
            c0 |= 1u << 11;
        else
            c1 |= 1u << 11;
    } else if (a == b) {
        if (four) c0 |= 1u << 5; /* equal in all else: c0 == c1, 3-colour */
    }
    if ((c0 > c1) != four) return 0;
    uint8_t pal[4][3];
    radm_bc1_palette(c0, c1, rule, pal);
    int k = shift == 11 ? 0 : shift == 5 ? 1 : 2;
    out[0] = pal[2][k];
    out[1] = pal[3][k];
    return 1;
}

#define DEFINE_PAL_INIT(R)                                                                                    \
    static void pal_init_##R(void)                                                                            \
    {                                                                                                         \
        pal_lut *p = &pal_luts[R];                                                                            \
        for (int four = 0; four < 2; four++) {                                                                \
            for (int a = 0; a < 32; a++)                                                                      \
                for (int b = 0; b < 32; b++) {                                                                \
                    fill_pair((radm_bc1_decoder)R, 11, a, b, four, p->rb[0][four][a][b]);                     \
                    fill_pair((radm_bc1_decoder)R, 0, a, b, four, p->rb[1][four][a][b]);                      \
                }                                                                                             \
            for (int a = 0; a < 64; a++)                                                                      \
                for (int b = 0; b < 64; b++) fill_pair((radm_bc1_decoder)R, 5, a, b, four, p->g[four][a][b]); \
        }                                                                                                     \
    }
DEFINE_PAL_INIT(1)
DEFINE_PAL_INIT(2)
DEFINE_PAL_INIT(3)
DEFINE_PAL_INIT(4)
_Static_assert(RADM_BC1_DECODER_D3D10 >= 1 && RADM_BC1_DECODER_MESA <= 4, "rules are 1..4");

static const pal_lut *pal_lut_for(radm_bc1_decoder rule)
{
    static void (*const init[5])(void) = {NULL, pal_init_1, pal_init_2, pal_init_3, pal_init_4};
    pthread_once(&pal_once[rule], init[rule]);
    return &pal_luts[rule];
}

/* Whether the CPU has AVX2 for the cost (radm_bc1_encode_block_paths can
 * ask for the SSE2 path anyway: both give the same bytes). */
static int avx2_ok;
static pthread_once_t avx2_once = PTHREAD_ONCE_INIT;

static void avx2_init(void)
{
    __builtin_cpu_init();
    avx2_ok = __builtin_cpu_supports("avx2");
}

static int use_avx2(void)
{
    pthread_once(&avx2_once, avx2_init);
    return avx2_ok;
}

/* Everything the cost needs of one block, computed once per block. */
typedef struct refine_in {
    const pal_lut *lut;
    const float (*tables)[256];
    const float *weight;
    float s[3]; /* sqrt of the channel weights */
    float cw[4];
    __m128 L[3][4];   /* [channel][row]: sqrt(w_k) lin, lane = column */
    __m128 cwv, cw2v; /* the column weights and their squares */
    int avx2;         /* cost_avx2, else cost_sse2 (the same floats) */
} refine_in;

/* bit x of a 4-bit mask to bit 2x */
static const uint8_t spread2[16] = {0x00, 0x01, 0x04, 0x05, 0x10, 0x11, 0x14, 0x15,
                                    0x40, 0x41, 0x44, 0x45, 0x50, 0x51, 0x54, 0x55};

/* Lane sums of four vectors: lane j of the result = sum of the lanes of v[j]
 * (a transpose, then adds in a fixed order). */
static inline __m128 hsum4(__m128 a, __m128 b, __m128 c, __m128 d)
{
    _MM_TRANSPOSE4_PS(a, b, c, d);
    return _mm_add_ps(_mm_add_ps(a, b), _mm_add_ps(c, d));
}

static inline float hsum(__m128 v)
{
    __m128 s = _mm_add_ps(v, _mm_movehl_ps(v, v));
    s = _mm_add_ss(s, _mm_shuffle_ps(s, s, 1));
    return _mm_cvtss_f32(s);
}

/* The four palette entries of (c0, c1) in the scaled linear domain. */
static inline void palette_lin(const refine_in *in, uint16_t c0, uint16_t c1, float p[4][3])
{
    const int four = c0 > c1;
    const int v0[3] = {(c0 >> 11) & 31, (c0 >> 5) & 63, c0 & 31};
    const int v1[3] = {(c1 >> 11) & 31, (c1 >> 5) & 63, c1 & 31};
    const uint8_t *e23[3] = {in->lut->rb[0][four][v0[0]][v1[0]], in->lut->g[four][v0[1]][v1[1]],
                             in->lut->rb[1][four][v0[2]][v1[2]]};
    for (int k = 0; k < 3; k++) {
        int e0 = k == 1 ? (v0[k] << 2) | (v0[k] >> 4) : (v0[k] << 3) | (v0[k] >> 2);
        int e1 = k == 1 ? (v1[k] << 2) | (v1[k] >> 4) : (v1[k] << 3) | (v1[k] >> 2);
        const float *tab = in->tables[k];
        p[0][k] = in->s[k] * tab[e0];
        p[1][k] = in->s[k] * tab[e1];
        p[2][k] = in->s[k] * tab[e23[k][0]];
        p[3][k] = in->s[k] * tab[four ? e23[k][1] : 0];
    }
}

/* The bias term from rowe_k (lane y: row y's sum_x w_x (P - lin) in
 * channel k): squared, summed over channels, then over rows. */
static inline float bias_of(__m128 r0, __m128 r1, __m128 r2)
{
    return hsum(_mm_add_ps(_mm_add_ps(_mm_mul_ps(r0, r0), _mm_mul_ps(r1, r1)), _mm_mul_ps(r2, r2)));
}

/* The cost of (c0, c1) and its indices; a candidate whose squared-error
 * part alone is >= bound returns INFINITY without the bias term (which only
 * adds to it: never below bound either).
 *
 * Two versions compute the same floats in the same order: SSE2 (four
 * lanes: one block row) and AVX2 (eight: two rows), chosen once at run
 * time. Per lane both do the same IEEE operations (no FMA, selections are
 * bit copies); the per-lane sum over rows is (r0 + r2) + (r1 + r3) in
 * both, and a row's four lanes sum as (x0 + x1) + (x2 + x3) in both. */
static inline __attribute__((always_inline)) float cost_sse2(const refine_in *in, uint16_t c0, uint16_t c1, float bound,
                                                             uint32_t *idx_out)
{
    float p[4][3];
    palette_lin(in, c0, c1, p);
    __m128 P[4][3];
    for (int i = 0; i < 4; i++)
        for (int k = 0; k < 3; k++) P[i][k] = _mm_set1_ps(p[i][k]);
    __m128 sqr[4];   /* [row]: w_x^2 times the nearest distance */
    __m128 rs[3][4]; /* [channel][row]: w_x (P - lin) of the nearest entry */
    uint32_t idx = 0;
    for (int y = 0; y < 4; y++) {
        __m128 best = _mm_setzero_ps(), sel[3] = {_mm_setzero_ps(), _mm_setzero_ps(), _mm_setzero_ps()};
        __m128i bi = _mm_setzero_si128();
        for (int i = 0; i < 4; i++) {
            __m128 d[3];
            for (int k = 0; k < 3; k++) d[k] = _mm_sub_ps(P[i][k], in->L[k][y]);
            __m128 e = _mm_add_ps(_mm_add_ps(_mm_mul_ps(d[0], d[0]), _mm_mul_ps(d[1], d[1])), _mm_mul_ps(d[2], d[2]));
            if (i == 0) {
                best = e;
                for (int k = 0; k < 3; k++) sel[k] = d[k];
                continue;
            }
            /* strictly nearer wins: ties keep the lower index */
            __m128 lt = _mm_cmplt_ps(e, best);
            best = _mm_min_ps(e, best);
            for (int k = 0; k < 3; k++) sel[k] = _mm_or_ps(_mm_and_ps(lt, d[k]), _mm_andnot_ps(lt, sel[k]));
            if (idx_out) {
                __m128i m = _mm_castps_si128(lt);
                bi = _mm_or_si128(_mm_andnot_si128(m, bi), _mm_and_si128(m, _mm_set1_epi32(i)));
            }
        }
        sqr[y] = _mm_mul_ps(in->cw2v, best);
        for (int k = 0; k < 3; k++) rs[k][y] = _mm_mul_ps(in->cwv, sel[k]);
        if (idx_out) {
            int b0 = _mm_movemask_ps(_mm_castsi128_ps(_mm_slli_epi32(bi, 31)));
            int b1 = _mm_movemask_ps(_mm_castsi128_ps(_mm_slli_epi32(bi, 30)));
            idx |= (uint32_t)(spread2[b0] | spread2[b1] << 1) << (8 * y);
        }
    }
    float sqs = hsum(_mm_add_ps(_mm_add_ps(sqr[0], sqr[2]), _mm_add_ps(sqr[1], sqr[3])));
    if (sqs >= bound) return INFINITY;
    __m128 r[3];
    for (int k = 0; k < 3; k++) r[k] = hsum4(rs[k][0], rs[k][1], rs[k][2], rs[k][3]);
    if (idx_out) *idx_out = idx;
    return sqs + RADM_BC1_ROW_BIAS_WEIGHT * bias_of(r[0], r[1], r[2]);
}

/* The AVX2 cost's end, from the per row pair w_x^2 nearest distances sqr
 * and selected w_x (P - lin) rs: the sums in the SSE2 version's order. */
__attribute__((target("avx2"))) static inline float tail_avx2(const __m256 sqr[2], const __m256 rs[3][2], float bound)
{
    __m256 s02 = _mm256_add_ps(sqr[0], sqr[1]); /* r0 + r2 | r1 + r3 */
    float sqs = hsum(_mm_add_ps(_mm256_castps256_ps128(s02), _mm256_extractf128_ps(s02, 1)));
    if (sqs >= bound) return INFINITY;
    /* lane sums of each row, (x0 + x1) + (x2 + x3): hadd of rows 0|1 with
     * rows 2|3 gives x01 x23 of rows 0, 2 | 1, 3; a second hadd of two
     * channels gives [k: r0 r2, k': r0 r2 | k: r1 r3, k': r1 r3] */
    __m256 a0 = _mm256_hadd_ps(rs[0][0], rs[0][1]), a1 = _mm256_hadd_ps(rs[1][0], rs[1][1]);
    __m256 a2 = _mm256_hadd_ps(rs[2][0], rs[2][1]);
    __m256 s01 = _mm256_hadd_ps(a0, a1), s22 = _mm256_hadd_ps(a2, a2);
    __m128 lo = _mm256_castps256_ps128(s01), hi = _mm256_extractf128_ps(s01, 1);
    __m128 lo2 = _mm256_castps256_ps128(s22), hi2 = _mm256_extractf128_ps(s22, 1);
    return sqs + RADM_BC1_ROW_BIAS_WEIGHT *
                     bias_of(_mm_unpacklo_ps(lo, hi), _mm_unpackhi_ps(lo, hi), _mm_unpacklo_ps(lo2, hi2));
}

__attribute__((target("avx2"))) static float cost_avx2(const refine_in *in, uint16_t c0, uint16_t c1, float bound,
                                                       uint32_t *idx_out)
{
    float p[4][3];
    palette_lin(in, c0, c1, p);
    __m256 P[4][3];
    for (int i = 0; i < 4; i++)
        for (int k = 0; k < 3; k++) P[i][k] = _mm256_set1_ps(p[i][k]);
    const __m256 cw = _mm256_set_m128(in->cwv, in->cwv), cw2 = _mm256_set_m128(in->cw2v, in->cw2v);
    __m256 sqr[2];   /* [row pair]: rows 2h | 2h + 1 */
    __m256 rs[3][2]; /* [channel][row pair] */
    uint32_t idx = 0;
    for (int h = 0; h < 2; h++) {
        __m256 L[3];
        for (int k = 0; k < 3; k++) L[k] = _mm256_loadu_ps((const float *)&in->L[k][2 * h]);
        __m256 best = _mm256_setzero_ps(), sel[3] = {_mm256_setzero_ps(), _mm256_setzero_ps(), _mm256_setzero_ps()};
        __m256i bi = _mm256_setzero_si256();
        for (int i = 0; i < 4; i++) {
            __m256 d[3];
            for (int k = 0; k < 3; k++) d[k] = _mm256_sub_ps(P[i][k], L[k]);
            __m256 e = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(d[0], d[0]), _mm256_mul_ps(d[1], d[1])),
                                     _mm256_mul_ps(d[2], d[2]));
            if (i == 0) {
                best = e;
                for (int k = 0; k < 3; k++) sel[k] = d[k];
                continue;
            }
            __m256 lt = _mm256_cmp_ps(e, best, _CMP_LT_OQ);
            best = _mm256_min_ps(e, best);
            for (int k = 0; k < 3; k++) sel[k] = _mm256_blendv_ps(sel[k], d[k], lt);
            if (idx_out) {
                __m256i m = _mm256_castps_si256(lt);
                bi = _mm256_or_si256(_mm256_andnot_si256(m, bi), _mm256_and_si256(m, _mm256_set1_epi32(i)));
            }
        }
        sqr[h] = _mm256_mul_ps(cw2, best);
        for (int k = 0; k < 3; k++) rs[k][h] = _mm256_mul_ps(cw, sel[k]);
        if (idx_out) {
            int b0 = _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_slli_epi32(bi, 31)));
            int b1 = _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_slli_epi32(bi, 30)));
            idx |= (uint32_t)(spread2[b0 & 15] | spread2[b1 & 15] << 1) << (16 * h);
            idx |= (uint32_t)(spread2[b0 >> 4] | spread2[b1 >> 4] << 1) << (16 * h + 8);
        }
    }
    if (idx_out) *idx_out = idx;
    return tail_avx2(sqr, rs, bound);
}

/* ---- moves of one endpoint channel, incrementally (AVX2) ---------------
 *
 * Most candidates of the descent differ from the best in one channel of one
 * endpoint, in the same mode: the other two channels' differences P - lin
 * and their squares are the best's, bit for bit. The cache keeps them for
 * the best, so such a move recomputes one channel; the sums then run as in
 * cost_avx2, so the result is the same float (and the bytes the same as on
 * the SSE2 path, which always computes everything). */
typedef struct move_cache {
    uint32_t pair; /* c0 << 16 | c1 of the cached endpoints */
    int valid;
    float d[3][4][2][8] __attribute__((aligned(32))); /* [channel][entry][row pair]: P - lin */
    float q[3][4][2][8] __attribute__((aligned(32))); /* its squares */
} move_cache;

/* Palette channel k of (c0, c1) in the scaled linear domain. */
static inline void palette_channel(const refine_in *in, uint16_t c0, uint16_t c1, int k, float pk[4])
{
    const int four = c0 > c1;
    const int shift = k == 0 ? 11 : k == 1 ? 5 : 0, mask = k == 1 ? 63 : 31;
    const int v0 = (c0 >> shift) & mask, v1 = (c1 >> shift) & mask;
    const uint8_t *e23 = k == 1 ? in->lut->g[four][v0][v1] : in->lut->rb[k >> 1][four][v0][v1];
    int e0 = k == 1 ? (v0 << 2) | (v0 >> 4) : (v0 << 3) | (v0 >> 2);
    int e1 = k == 1 ? (v1 << 2) | (v1 >> 4) : (v1 << 3) | (v1 >> 2);
    const float *tab = in->tables[k];
    pk[0] = in->s[k] * tab[e0];
    pk[1] = in->s[k] * tab[e1];
    pk[2] = in->s[k] * tab[e23[0]];
    pk[3] = in->s[k] * tab[four ? e23[1] : 0];
}

__attribute__((target("avx2"))) static void cache_build(const refine_in *in, move_cache *mc, uint16_t c0, uint16_t c1)
{
    float p[4][3];
    palette_lin(in, c0, c1, p);
    for (int h = 0; h < 2; h++)
        for (int k = 0; k < 3; k++) {
            __m256 L = _mm256_loadu_ps((const float *)&in->L[k][2 * h]);
            for (int i = 0; i < 4; i++) {
                __m256 d = _mm256_sub_ps(_mm256_set1_ps(p[i][k]), L);
                _mm256_store_ps(mc->d[k][i][h], d);
                _mm256_store_ps(mc->q[k][i][h], _mm256_mul_ps(d, d));
            }
        }
    mc->pair = (uint32_t)c0 << 16 | c1;
    mc->valid = 1;
}

/* The cost of a move of channel k of endpoint e from the cached pair. */
__attribute__((target("avx2"))) static inline __attribute__((always_inline)) float
move_k(const refine_in *in, const move_cache *mc, int k, int e, uint16_t c0, uint16_t c1, float bound)
{
    float pk[4];
    palette_channel(in, c0, c1, k, pk);
    const __m256 cw = _mm256_set_m128(in->cwv, in->cwv), cw2 = _mm256_set_m128(in->cw2v, in->cw2v);
    __m256 sqr[2], rs[3][2];
    for (int h = 0; h < 2; h++) {
        const __m256 Lk = _mm256_loadu_ps((const float *)&in->L[k][2 * h]);
        __m256 best = _mm256_setzero_ps(), sel[3] = {_mm256_setzero_ps(), _mm256_setzero_ps(), _mm256_setzero_ps()};
        for (int i = 0; i < 4; i++) {
            __m256 d[3], q[3];
            for (int j = 0; j < 3; j++) {
                d[j] = _mm256_load_ps(mc->d[j][i][h]);
                q[j] = _mm256_load_ps(mc->q[j][i][h]);
            }
            if (i != 1 - e) { /* the other endpoint keeps its colour */
                d[k] = _mm256_sub_ps(_mm256_set1_ps(pk[i]), Lk);
                q[k] = _mm256_mul_ps(d[k], d[k]);
            }
            __m256 ei = _mm256_add_ps(_mm256_add_ps(q[0], q[1]), q[2]);
            if (i == 0) {
                best = ei;
                for (int j = 0; j < 3; j++) sel[j] = d[j];
                continue;
            }
            __m256 lt = _mm256_cmp_ps(ei, best, _CMP_LT_OQ);
            best = _mm256_min_ps(ei, best);
            for (int j = 0; j < 3; j++) sel[j] = _mm256_blendv_ps(sel[j], d[j], lt);
        }
        sqr[h] = _mm256_mul_ps(cw2, best);
        for (int j = 0; j < 3; j++) rs[j][h] = _mm256_mul_ps(cw, sel[j]);
    }
    return tail_avx2(sqr, rs, bound);
}

/* The cost of (c0, c1), a move of channel k of endpoint e from the cached
 * pair: by the cache when the mode stays, else in full. */
__attribute__((target("avx2"))) static float cost_avx2_move(const refine_in *in, const move_cache *mc, int k, int e,
                                                            uint16_t c0, uint16_t c1, float bound)
{
    if ((c0 > c1) != ((mc->pair >> 16) > (mc->pair & 0xffffu))) return cost_avx2(in, c0, c1, bound, NULL);
    switch (k) {
    case 0: return move_k(in, mc, 0, e, c0, c1, bound);
    case 1: return move_k(in, mc, 1, e, c0, c1, bound);
    default: return move_k(in, mc, 2, e, c0, c1, bound);
    }
}

/* The cost of a candidate (the search needs no indices). */
static float evaluate(const refine_in *in, uint16_t c0, uint16_t c1, float bound)
{
    return in->avx2 ? cost_avx2(in, c0, c1, bound, NULL) : cost_sse2(in, c0, c1, bound, NULL);
}

/* The same cost for (c0, c1), a move of channel k of endpoint e from the
 * best (best0, best1): by the move cache on the AVX2 path (rebuilt when the
 * best moved). */
static float evaluate_move(const refine_in *in, move_cache *mc, uint16_t best0, uint16_t best1, int k, int e,
                           uint16_t c0, uint16_t c1, float bound)
{
    if (!in->avx2) return cost_sse2(in, c0, c1, bound, NULL);
    if (!mc->valid || mc->pair != ((uint32_t)best0 << 16 | best1)) cache_build(in, mc, best0, best1);
    return cost_avx2_move(in, mc, k, e, c0, c1, bound);
}
/* The indices of the chosen endpoints (the same nearest entries the cost
 * took). */
static void indices(const refine_in *in, uint16_t c0, uint16_t c1, uint32_t *idx)
{
    if (in->avx2)
        cost_avx2(in, c0, c1, INFINITY, idx);
    else
        cost_sse2(in, c0, c1, INFINITY, idx);
}

/* The per-block constants of the cost. */
static void refine_setup(refine_in *in, radm_bc1_decoder rule, const float lin[16][3], const float tables[3][256],
                         const float weight[3], const float cw[4], int sse2_only)
{
    in->lut = pal_lut_for(rule);
    in->avx2 = !sse2_only && use_avx2();
    pthread_once(&near_once, near_init);
    in->tables = tables;
    in->weight = weight;
    for (int k = 0; k < 3; k++) in->s[k] = sqrtf(weight[k]);
    for (int x = 0; x < 4; x++) in->cw[x] = cw ? cw[x] : 1.0f;
    in->cwv = _mm_loadu_ps(in->cw);
    in->cw2v = _mm_mul_ps(in->cwv, in->cwv);
    for (int k = 0; k < 3; k++)
        for (int y = 0; y < 4; y++) {
            float l[4];
            for (int x = 0; x < 4; x++) l[x] = in->s[k] * lin[4 * y + x][k];
            in->L[k][y] = _mm_loadu_ps(l);
        }
}

static uint16_t pack565(const int c[3]) { return (uint16_t)((c[0] << 11) | (c[1] << 5) | c[2]); }

/* Endpoints from the per-channel code ranges of the texels, in one pass:
 * r[0] all texels, r[1] the non-zero ones (for the 3-colour mode, whose
 * index 3 is an exact zero), r[2] and r[3] the same in column `column` only
 * (when column >= 0). Each as {lo, hi}; {0, 0} when no texel counts. */
static void range_endpoints(const uint8_t codes[16][3], int column, uint16_t r[4][2])
{
    /* A zero texel (all channels 0) only lowers the minimum of the "all"
     * ranges to 0 and never raises a maximum: so the non-zero minimum, the
     * maximum and whether a zero texel is there give both ranges. */
    int mn[2][3] = {{255, 255, 255}, {255, 255, 255}}, mx[2][3] = {{0, 0, 0}, {0, 0, 0}};
    int zero[2] = {0, 0}, nz[2] = {0, 0}; /* [0]: all texels, [1]: the column */
    for (int t = 0; t < 16; t++) {
        const int z = (codes[t][0] | codes[t][1] | codes[t][2]) == 0;
        for (int j = 0; j < 2; j++) {
            if (j == 1 && t % 4 != column) continue;
            zero[j] |= z;
            nz[j] |= !z;
            for (int k = 0; k < 3; k++) {
                const int v = codes[t][k];
                if (!z && v < mn[j][k]) mn[j][k] = v;
                if (v > mx[j][k]) mx[j][k] = v;
            }
        }
    }
    for (int j = 0; j < 4; j++) {
        const int g = j >> 1, nonzero_only = j & 1;
        if (!nz[g] && !(zero[g] && !nonzero_only)) {
            r[j][0] = r[j][1] = 0;
            continue;
        }
        int a[3], b[3];
        for (int k = 0; k < 3; k++) {
            const int lo = nonzero_only || !zero[g] ? mn[g][k] : 0;
            a[k] = near_ep[k == 1][nz[g] ? lo : 0];
            b[k] = near_ep[k == 1][mx[g][k]];
        }
        r[j][0] = pack565(a);
        r[j][1] = pack565(b);
    }
}

/* Refines the given block (stb's) for the cost above: seeds, then a
 * coordinate descent over the endpoint channels; writes the best endpoints
 * with their nearest-entry indices into block. */
static void refine(const refine_in *in, const uint8_t codes[16][3], uint8_t block[8])
{
    uint16_t best0 = (uint16_t)(block[0] | (block[1] << 8));
    uint16_t best1 = (uint16_t)(block[2] | (block[3] << 8));
    move_cache mc;
    mc.valid = 0;
    float best = evaluate(in, best0, best1, INFINITY);
    if (best == 0.0f) return; /* the given block is exact */

    /* Seeds: the given block, its swap (the other mode), the code range in
     * 4-colour order, and the range of the non-zero texels in 3-colour order. */
    uint16_t seeds[6][2];
    int ns = 0;
    seeds[ns][0] = best1;
    seeds[ns][1] = best0;
    ns++;
    /* a column that outweighs the rest of the block (a brightly lit sender)
     * gets the palette to itself */
    int heavy = 0;
    float wsum = 0.0f;
    for (int x = 0; x < 4; x++) {
        wsum += in->cw[x];
        if (in->cw[x] > in->cw[heavy]) heavy = x;
    }
    const int use_heavy = in->cw[heavy] > 0.5f * wsum && wsum > 0.0f;
    uint16_t r[4][2];
    range_endpoints(codes, use_heavy ? heavy : -1, r);
    seeds[ns][0] = r[0][1];
    seeds[ns][1] = r[0][0];
    ns++;
    seeds[ns][0] = r[1][0];
    seeds[ns][1] = r[1][1];
    ns++;
    if (use_heavy) {
        seeds[ns][0] = r[2][1];
        seeds[ns][1] = r[2][0];
        ns++;
        seeds[ns][0] = r[3][0];
        seeds[ns][1] = r[3][1];
        ns++;
    }
    for (int s = 0; s < ns; s++) {
        float e = evaluate(in, seeds[s][0], seeds[s][1], best);
        if (e < best) {
            best = e;
            best0 = seeds[s][0];
            best1 = seeds[s][1];
        }
    }

    /* Coordinate descent: one endpoint channel by +-1 or +-2 at a time, and
     * the swap, until nothing improves (bounded passes keep it predictable).
     * Candidates scored before in this block are skipped where that is
     * known for certain: their cost was not below the best of then, which
     * only fell since, so they could not be taken (the result is the one
     * of scoring them). They are the steps back to a value the coordinate
     * already had in this visit, and, in a pass that has not improved yet,
     * everything after the position of the previous pass's last
     * improvement: those were scored from this same best. */
    static const int steps[4] = {-1, 1, -2, 2};
    int last = -1; /* position (6 * 4 moves, then the swap) of the last improvement */
    for (int pass = 0; pass < 6 && best > 0.0f; pass++) {
        const int stop_after = last; /* the previous pass's last improvement */
        int improved = 0, done = 0;
        for (int e = 0; e < 2 && !done; e++) {
            for (int k = 0; k < 3 && !done; k++) {
                if (in->weight[k] == 0.0f) continue;
                const int lim = k == 1 ? 63 : 31, sh = k == 0 ? 11 : k == 1 ? 5 : 0;
                const uint16_t msk = (uint16_t)(lim << sh);
                int tried[5] = {((e == 0 ? best0 : best1) & msk) >> sh}, nt = 1; /* values scored in this visit */
                for (int s = 0; s < 4; s++) {
                    const int pos = (e * 3 + k) * 4 + s;
                    if (pass > 0 && !improved && pos > stop_after) {
                        done = 1;
                        break;
                    }
                    const uint16_t w = e == 0 ? best0 : best1;
                    const int v = ((w & msk) >> sh) + steps[s];
                    if (v < 0 || v > lim) continue;
                    int again = 0;
                    for (int i = 0; i < nt; i++) again |= tried[i] == v;
                    if (again) continue;
                    tried[nt++] = v;
                    const uint16_t nw = (uint16_t)((w & ~msk) | (v << sh));
                    const uint16_t n0 = e == 0 ? nw : best0, n1 = e == 1 ? nw : best1;
                    float err = evaluate_move(in, &mc, best0, best1, k, e, n0, n1, best);
                    if (err < best) {
                        best = err;
                        best0 = n0;
                        best1 = n1;
                        improved = 1;
                        last = pos;
                    }
                }
            }
        }
        if (done) break;
        if (!(pass > 0 && !improved && 24 > stop_after)) {
            float err = evaluate(in, best1, best0, best);
            if (err < best) {
                uint16_t t0 = best0;
                best = err;
                best0 = best1;
                best1 = t0;
                improved = 1;
                last = 24;
            }
        }
        if (!improved) break;
    }
    uint32_t bidx = 0;
    indices(in, best0, best1, &bidx);
    put_block(block, best0, best1, bidx);
}

radm_result radm_bc1_encode_block(radm_bc1_encoder encoder, radm_bc1_decoder rule, const uint8_t codes[16][3],
                                  const float lin[16][3], const float tables[3][256], const float weight[3],
                                  const float column_weight[4], uint8_t block[8])
{
    return radm_bc1_encode_block_paths(encoder, rule, codes, lin, tables, weight, column_weight, 0, block);
}

radm_result radm_bc1_encode_block_paths(radm_bc1_encoder encoder, radm_bc1_decoder rule, const uint8_t codes[16][3],
                                        const float lin[16][3], const float tables[3][256], const float weight[3],
                                        const float column_weight[4], int sse2_only, uint8_t block[8])
{
    uint8_t rgba[64];
    int allzero = 1;
    for (int t = 0; t < 16 && allzero; t++)
        if (codes[t][0] | codes[t][1] | codes[t][2]) allzero = 0;
    if (allzero) {
        /* c0 = c1 = 0: 3-colour mode, every index 0 = black: exact zeros on
         * every rule, and the tile-omission test sees it. */
        put_block(block, 0, 0, 0);
        return RADM_OK;
    }
    to_rgba(codes, rgba);
    switch (encoder) {
    case RADM_BC1_ENCODER_STB: stb_compress_dxt_block(block, rgba, 0, STB_DXT_HIGHQUAL); return RADM_OK;
    case RADM_BC1_ENCODER_SQUISH:
        if (radm_squish_bc1_block(rgba, block) != 0) return RADM_ERROR_UNSUPPORTED;
        return RADM_OK;
    case RADM_BC1_ENCODER_DEFAULT:
    case RADM_BC1_ENCODER_RADM: {
        if (!lin || !tables || !weight || !radm_bc1_decoder_valid((int)rule)) return RADM_ERROR_INVALID_ARGUMENT;
        refine_in in;
        refine_setup(&in, rule, lin, tables, weight, column_weight, sse2_only);
        /* stb's block is only the first seed: its plain mode is cheaper than
         * HIGHQUAL and the refinement ends lower from it (measured) */
        stb_compress_dxt_block(block, rgba, 0, 0);
        refine(&in, codes, block);
        return RADM_OK;
    }
    default: return RADM_ERROR_INVALID_ARGUMENT;
    }
}

void radm_logcode_coder_init(radm_logcode_coder *c, float vmax, float L)
{
    memset(c, 0, sizeof *c);
    c->vmax = vmax;
    c->L = L;
    c->valid = vmax > 0.0f && L > 0.0f && isfinite(vmax) && isfinite(L);
    if (!c->valid) return;
    /* the same expression as the decode table's, in double */
    for (int q = 0; q < 256; q++) c->level[q] = (double)vmax * exp(((double)q / 255.0 - 1.0) * (double)L);
    /* code ~ a log2(v) + b: only the first guess of the bracket search */
    c->guess_a = (float)(255.0 * 0.69314718055994530942 / (double)L);
    c->guess_b = (float)(255.0 - 255.0 * log((double)vmax) / (double)L);
}

uint8_t radm_logcode_encode_with(const radm_logcode_coder *c, float v, int *above, int *below, int *flushed)
{
    return logcode_encode_inline(c, v, above, below, flushed);
}

uint8_t radm_logcode_encode(float v, float vmax, float L, int *above, int *below, int *flushed)
{
    /* the coders of the last few (vmax, L) pairs of this thread */
    static _Thread_local radm_logcode_coder cache[4];
    static _Thread_local int next, filled;
    const radm_logcode_coder *c = NULL;
    for (int k = 0; k < filled && !c; k++)
        if (cache[k].vmax == vmax && cache[k].L == L) c = &cache[k];
    if (!c) {
        radm_logcode_coder_init(&cache[next], vmax, L);
        c = &cache[next];
        next = (next + 1) % 4;
        if (filled < 4) filled++;
    }
    return radm_logcode_encode_with(c, v, above, below, flushed);
}
