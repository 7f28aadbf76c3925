/* bc1enc.c: BC1 block encoders (stb_dxt, libsquish, and radm's matrix-aware
 * refinement) behind one call, all encoding for a named decoder rule. */
#include "radm/compress.h"

#include <math.h>
#include <stb_dxt.h>
#include <string.h>

#include "squish_shim.h"

/* Weight of the per-block-row bias term against the squared error. Errors
 * that share a sign add up in B = D + T D (a row of T meets a smooth D), so
 * a consistent bias along a block row costs more than scatter. */
#define RADM_BC1_ROW_BIAS_WEIGHT 1.0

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
    block[0] = (uint8_t)(c0 & 0xff); block[1] = (uint8_t)(c0 >> 8);
    block[2] = (uint8_t)(c1 & 0xff); block[3] = (uint8_t)(c1 >> 8);
    block[4] = (uint8_t)(idx & 0xff); block[5] = (uint8_t)((idx >> 8) & 0xff);
    block[6] = (uint8_t)((idx >> 16) & 0xff); block[7] = (uint8_t)(idx >> 24);
}

typedef struct refine_in {
    radm_bc1_decoder rule;
    const float (*lin)[3];
    const float (*tables)[256];
    const float *weight;
    float cw[4];
} refine_in;

/* The error the radiosity sees of endpoints (c0, c1): each texel takes the
 * palette entry nearest in the linear domain; the cost is the weighted
 * squared error plus the bias penalty per block row. */
static double evaluate(const refine_in *in, uint16_t c0, uint16_t c1, uint32_t *idx_out)
{
    uint8_t pal[4][3];
    float P[4][3];
    radm_bc1_palette(c0, c1, in->rule, pal);
    for (int i = 0; i < 4; i++)
        for (int k = 0; k < 3; k++) P[i][k] = in->tables[k][pal[i][k]];
    double sq = 0.0, bias = 0.0;
    uint32_t idx = 0;
    for (int y = 0; y < 4; y++) {
        double rowe[3] = {0, 0, 0};
        for (int x = 0; x < 4; x++) {
            int t = 4 * y + x;
            double best = INFINITY;
            int bi = 0;
            for (int i = 0; i < 4; i++) {
                double e = 0.0;
                for (int k = 0; k < 3; k++) {
                    double d = (double)P[i][k] - (double)in->lin[t][k];
                    e += in->weight[k] * d * d;
                }
                if (e < best) { best = e; bi = i; }
            }
            sq += (double)in->cw[x] * in->cw[x] * best;
            for (int k = 0; k < 3; k++) rowe[k] += in->cw[x] * ((double)P[bi][k] - (double)in->lin[t][k]);
            idx |= (uint32_t)bi << (2 * t);
        }
        for (int k = 0; k < 3; k++) bias += in->weight[k] * rowe[k] * rowe[k];
    }
    if (idx_out) *idx_out = idx;
    return sq + RADM_BC1_ROW_BIAS_WEIGHT * bias;
}

/* Nearest 5- or 6-bit endpoint value for an 8-bit target (bit replication). */
static int nearest_endpoint(int v8, int bits)
{
    int best = 0, bd = 1 << 30, n = 1 << bits;
    for (int v = 0; v < n; v++) {
        int e = bits == 5 ? ((v << 3) | (v >> 2)) : ((v << 2) | (v >> 4));
        int d = e > v8 ? e - v8 : v8 - e;
        if (d < bd) { bd = d; best = v; }
    }
    return best;
}

static uint16_t pack565(const int c[3])
{
    return (uint16_t)((c[0] << 11) | (c[1] << 5) | c[2]);
}

static void unpack565(uint16_t v, int c[3])
{
    c[0] = (v >> 11) & 31; c[1] = (v >> 5) & 63; c[2] = v & 31;
}

/* Endpoints from the per-channel code range of the texels (all, or only the
 * non-zero ones for the 3-colour mode whose index 3 is an exact zero). */
static void range_endpoints(const uint8_t codes[16][3], int nonzero_only, int column,
                            uint16_t *lo, uint16_t *hi)
{
    int mn[3] = {255, 255, 255}, mx[3] = {0, 0, 0}, any = 0;
    for (int t = 0; t < 16; t++) {
        if (column >= 0 && t % 4 != column) continue;
        if (nonzero_only && codes[t][0] == 0 && codes[t][1] == 0 && codes[t][2] == 0) continue;
        any = 1;
        for (int k = 0; k < 3; k++) {
            if (codes[t][k] < mn[k]) mn[k] = codes[t][k];
            if (codes[t][k] > mx[k]) mx[k] = codes[t][k];
        }
    }
    if (!any) { *lo = *hi = 0; return; }
    int a[3], b[3];
    for (int k = 0; k < 3; k++) {
        int bits = k == 1 ? 6 : 5;
        a[k] = nearest_endpoint(mn[k], bits);
        b[k] = nearest_endpoint(mx[k], bits);
    }
    *lo = pack565(a);
    *hi = pack565(b);
}

static void refine(const refine_in *in, const uint8_t codes[16][3], uint8_t block[8])
{
    uint16_t best0 = (uint16_t)(block[0] | (block[1] << 8));
    uint16_t best1 = (uint16_t)(block[2] | (block[3] << 8));
    uint32_t bidx;
    double best = evaluate(in, best0, best1, &bidx);
    if (best == 0.0) return;

    /* Seeds: the given block, its swap (the other mode), the code range in
     * 4-colour order, and the range of the non-zero texels in 3-colour order. */
    uint16_t seeds[6][2];
    uint16_t lo, hi;
    int ns = 0;
    seeds[ns][0] = best1; seeds[ns][1] = best0; ns++;
    range_endpoints(codes, 0, -1, &lo, &hi);
    seeds[ns][0] = hi; seeds[ns][1] = lo; ns++;
    range_endpoints(codes, 1, -1, &lo, &hi);
    seeds[ns][0] = lo; seeds[ns][1] = hi; ns++;
    /* a column that outweighs the rest of the block (a brightly lit sender)
     * gets the palette to itself */
    int heavy = 0;
    float wsum = 0.0f;
    for (int x = 0; x < 4; x++) {
        wsum += in->cw[x];
        if (in->cw[x] > in->cw[heavy]) heavy = x;
    }
    if (in->cw[heavy] > 0.5f * wsum && wsum > 0.0f) {
        range_endpoints(codes, 0, heavy, &lo, &hi);
        seeds[ns][0] = hi; seeds[ns][1] = lo; ns++;
        range_endpoints(codes, 1, heavy, &lo, &hi);
        seeds[ns][0] = lo; seeds[ns][1] = hi; ns++;
    }
    for (int s = 0; s < ns; s++) {
        uint32_t idx;
        double e = evaluate(in, seeds[s][0], seeds[s][1], &idx);
        if (e < best) { best = e; best0 = seeds[s][0]; best1 = seeds[s][1]; bidx = idx; }
    }

    /* Coordinate descent: one endpoint channel by +-1 or +-2 at a time, and
     * the swap, until nothing improves (bounded passes keep it predictable). */
    static const int steps[4] = {-1, 1, -2, 2};
    for (int pass = 0; pass < 6 && best > 0.0; pass++) {
        int improved = 0;
        for (int e = 0; e < 2; e++) {
            for (int k = 0; k < 3; k++) {
                if (in->weight[k] == 0.0f) continue;
                for (int s = 0; s < 4; s++) {
                    int c[3];
                    unpack565(e == 0 ? best0 : best1, c);
                    int lim = k == 1 ? 63 : 31;
                    c[k] += steps[s];
                    if (c[k] < 0 || c[k] > lim) continue;
                    uint16_t n0 = e == 0 ? pack565(c) : best0;
                    uint16_t n1 = e == 1 ? pack565(c) : best1;
                    uint32_t idx;
                    double err = evaluate(in, n0, n1, &idx);
                    if (err < best) {
                        best = err; best0 = n0; best1 = n1; bidx = idx; improved = 1;
                    }
                }
            }
        }
        {
            uint32_t idx;
            double err = evaluate(in, best1, best0, &idx);
            if (err < best) {
                uint16_t t0 = best0;
                best = err; best0 = best1; best1 = t0; bidx = idx; improved = 1;
            }
        }
        if (!improved) break;
    }
    put_block(block, best0, best1, bidx);
}

radm_result radm_bc1_encode_block(radm_bc1_encoder encoder, radm_bc1_decoder rule,
                                  const uint8_t codes[16][3], const float lin[16][3],
                                  const float tables[3][256], const float weight[3],
                                  const float column_weight[4], uint8_t block[8])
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
    case RADM_BC1_ENCODER_STB:
        stb_compress_dxt_block(block, rgba, 0, STB_DXT_HIGHQUAL);
        return RADM_OK;
    case RADM_BC1_ENCODER_SQUISH:
        if (radm_squish_bc1_block(rgba, block) != 0) return RADM_ERROR_UNSUPPORTED;
        return RADM_OK;
    case RADM_BC1_ENCODER_DEFAULT:
    case RADM_BC1_ENCODER_RADM: {
        if (!lin || !tables || !weight) return RADM_ERROR_INVALID_ARGUMENT;
        refine_in in = {rule, lin, tables, weight, {1, 1, 1, 1}};
        if (column_weight)
            for (int x = 0; x < 4; x++) in.cw[x] = column_weight[x];
        stb_compress_dxt_block(block, rgba, 0, STB_DXT_HIGHQUAL);
        refine(&in, codes, block);
        return RADM_OK;
    }
    default:
        return RADM_ERROR_INVALID_ARGUMENT;
    }
}

uint8_t radm_logcode_encode(float v, float vmax, float L, int *above, int *below,
                            int *flushed)
{
    if (above) *above = 0;
    if (below) *below = 0;
    if (flushed) *flushed = 0;
    if (!(v > 0.0f) || !(vmax > 0.0f) || !(L > 0.0f)) return 0;
    if (v >= vmax) {
        if (v > vmax && above) *above = 1;
        return 255;
    }
    double x = 255.0 * (log((double)v / (double)vmax) / (double)L + 1.0);
    if (x < 1.0) {
        /* Below the range: code 1 or the exact zero, whichever is nearer in
         * the linear domain (that is the error the radiosity sees). */
        double v1 = (double)vmax * exp((1.0 / 255.0 - 1.0) * (double)L);
        if (below) *below = 1;
        if ((double)v < 0.5 * v1) {
            if (flushed) *flushed = 1;
            return 0;
        }
        return 1;
    }
    /* Nearest code in the linear domain between the two neighbours (the log
     * midpoint would round towards the larger value too often). */
    int q = (int)floor(x);
    if (q >= 255) return 255;
    double lo = (double)vmax * exp(((double)q / 255.0 - 1.0) * (double)L);
    double hi = (double)vmax * exp(((double)(q + 1) / 255.0 - 1.0) * (double)L);
    return (uint8_t)((double)v - lo <= hi - (double)v ? q : q + 1);
}
