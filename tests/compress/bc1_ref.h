/* bc1_ref.h: the radm BC1 refinement as it was before the fast encoder
 * (commit 9a07bf3, bake/src/compress/bc1enc.c), kept verbatim (names prefixed
 * ref_) so the micro-benchmark can time it and compare its error against the
 * current encoder in the same run. Header only; not used by the library.
 * Call: stb block first (radm_bc1_encode_block with RADM_BC1_ENCODER_STB),
 * then ref_refine(&in, codes, block). */
#ifndef RADM_TEST_BC1_REF_H
#define RADM_TEST_BC1_REF_H

#include <math.h>
#include <stdint.h>

#include "radm/bc1.h"

#define REF_ROW_BIAS_WEIGHT 1.0

static void ref_put_block(uint8_t block[8], uint16_t c0, uint16_t c1, uint32_t idx)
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

typedef struct ref_refine_in {
    radm_bc1_decoder rule;
    const float (*lin)[3];
    const float (*tables)[256];
    const float *weight;
    float cw[4];
} ref_refine_in;

/* The error the radiosity sees of endpoints (c0, c1): each texel takes the
 * palette entry nearest in the linear domain; the cost is the weighted
 * squared error plus the bias penalty per block row. */
static double ref_evaluate(const ref_refine_in *in, uint16_t c0, uint16_t c1, uint32_t *idx_out)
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
                if (e < best) {
                    best = e;
                    bi = i;
                }
            }
            sq += (double)in->cw[x] * in->cw[x] * best;
            for (int k = 0; k < 3; k++) rowe[k] += in->cw[x] * ((double)P[bi][k] - (double)in->lin[t][k]);
            idx |= (uint32_t)bi << (2 * t);
        }
        for (int k = 0; k < 3; k++) bias += in->weight[k] * rowe[k] * rowe[k];
    }
    if (idx_out) *idx_out = idx;
    return sq + REF_ROW_BIAS_WEIGHT * bias;
}

/* Nearest 5- or 6-bit endpoint value for an 8-bit target (bit replication). */
static int ref_nearest_endpoint(int v8, int bits)
{
    int best = 0, bd = 1 << 30, n = 1 << bits;
    for (int v = 0; v < n; v++) {
        int e = bits == 5 ? ((v << 3) | (v >> 2)) : ((v << 2) | (v >> 4));
        int d = e > v8 ? e - v8 : v8 - e;
        if (d < bd) {
            bd = d;
            best = v;
        }
    }
    return best;
}

static uint16_t ref_pack565(const int c[3]) { return (uint16_t)((c[0] << 11) | (c[1] << 5) | c[2]); }

static void ref_unpack565(uint16_t v, int c[3])
{
    c[0] = (v >> 11) & 31;
    c[1] = (v >> 5) & 63;
    c[2] = v & 31;
}

/* Endpoints from the per-channel code range of the texels (all, or only the
 * non-zero ones for the 3-colour mode whose index 3 is an exact zero). */
static void ref_range_endpoints(const uint8_t codes[16][3], int nonzero_only, int column, uint16_t *lo, uint16_t *hi)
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
    if (!any) {
        *lo = *hi = 0;
        return;
    }
    int a[3], b[3];
    for (int k = 0; k < 3; k++) {
        int bits = k == 1 ? 6 : 5;
        a[k] = ref_nearest_endpoint(mn[k], bits);
        b[k] = ref_nearest_endpoint(mx[k], bits);
    }
    *lo = ref_pack565(a);
    *hi = ref_pack565(b);
}

static void ref_refine(const ref_refine_in *in, const uint8_t codes[16][3], uint8_t block[8])
{
    uint16_t best0 = (uint16_t)(block[0] | (block[1] << 8));
    uint16_t best1 = (uint16_t)(block[2] | (block[3] << 8));
    uint32_t bidx;
    double best = ref_evaluate(in, best0, best1, &bidx);
    if (best == 0.0) return;

    /* Seeds: the given block, its swap (the other mode), the code range in
     * 4-colour order, and the range of the non-zero texels in 3-colour order. */
    uint16_t seeds[6][2];
    uint16_t lo, hi;
    int ns = 0;
    seeds[ns][0] = best1;
    seeds[ns][1] = best0;
    ns++;
    ref_range_endpoints(codes, 0, -1, &lo, &hi);
    seeds[ns][0] = hi;
    seeds[ns][1] = lo;
    ns++;
    ref_range_endpoints(codes, 1, -1, &lo, &hi);
    seeds[ns][0] = lo;
    seeds[ns][1] = hi;
    ns++;
    /* a column that outweighs the rest of the block (a brightly lit sender)
     * gets the palette to itself */
    int heavy = 0;
    float wsum = 0.0f;
    for (int x = 0; x < 4; x++) {
        wsum += in->cw[x];
        if (in->cw[x] > in->cw[heavy]) heavy = x;
    }
    if (in->cw[heavy] > 0.5f * wsum && wsum > 0.0f) {
        ref_range_endpoints(codes, 0, heavy, &lo, &hi);
        seeds[ns][0] = hi;
        seeds[ns][1] = lo;
        ns++;
        ref_range_endpoints(codes, 1, heavy, &lo, &hi);
        seeds[ns][0] = lo;
        seeds[ns][1] = hi;
        ns++;
    }
    for (int s = 0; s < ns; s++) {
        uint32_t idx;
        double e = ref_evaluate(in, seeds[s][0], seeds[s][1], &idx);
        if (e < best) {
            best = e;
            best0 = seeds[s][0];
            best1 = seeds[s][1];
            bidx = idx;
        }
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
                    ref_unpack565(e == 0 ? best0 : best1, c);
                    int lim = k == 1 ? 63 : 31;
                    c[k] += steps[s];
                    if (c[k] < 0 || c[k] > lim) continue;
                    uint16_t n0 = e == 0 ? ref_pack565(c) : best0;
                    uint16_t n1 = e == 1 ? ref_pack565(c) : best1;
                    uint32_t idx;
                    double err = ref_evaluate(in, n0, n1, &idx);
                    if (err < best) {
                        best = err;
                        best0 = n0;
                        best1 = n1;
                        bidx = idx;
                        improved = 1;
                    }
                }
            }
        }
        {
            uint32_t idx;
            double err = ref_evaluate(in, best1, best0, &idx);
            if (err < best) {
                uint16_t t0 = best0;
                best = err;
                best0 = best1;
                best1 = t0;
                bidx = idx;
                improved = 1;
            }
        }
        if (!improved) break;
    }
    ref_put_block(block, best0, best1, bidx);
}

#endif
