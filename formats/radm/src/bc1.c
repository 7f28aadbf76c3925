/* bc1.c: exact BC1 block decoders (the rules are spelled out in radm/bc1.h). */
#include "radm/bc1.h"

#include <string.h>

int radm_bc1_decoder_valid(radm_bc1_decoder rule)
{
    return rule > RADM_BC1_DECODER_INVALID && rule < RADM_BC1_DECODER_MAX_ENUM;
}

const char *radm_bc1_decoder_name(radm_bc1_decoder rule)
{
    switch (rule) {
    case RADM_BC1_DECODER_D3D10: return "d3d10";
    case RADM_BC1_DECODER_NVIDIA: return "nvidia";
    case RADM_BC1_DECODER_AMD: return "amd";
    case RADM_BC1_DECODER_MESA: return "mesa";
    default: return "invalid";
    }
}

/* NVIDIA's green interpolation (rgbcx.h interp_6_nv / interp_half_6_nv):
 * the divisions are C's, truncating toward zero; the numerator is always
 * non-negative for 8-bit inputs, so the final division is a floor. */
static int nv_green(int e0, int e1, int weight)
{
    int d = e1 - e0;
    return (256 * e0 + d / 4 + 128 + d * weight) / 256;
}

void radm_bc1_palette(uint16_t c0, uint16_t c1, radm_bc1_decoder rule, uint8_t palette[4][3])
{
    int v0[3], v1[3], e0[3], e1[3];
    memset(palette, 0, 4 * 3);
    if (!radm_bc1_decoder_valid((int)rule)) return;
    v0[0] = (c0 >> 11) & 31;
    v0[1] = (c0 >> 5) & 63;
    v0[2] = c0 & 31;
    v1[0] = (c1 >> 11) & 31;
    v1[1] = (c1 >> 5) & 63;
    v1[2] = c1 & 31;
    for (int k = 0; k < 3; k++) {
        if (k == 1) {
            e0[k] = (v0[k] << 2) | (v0[k] >> 4);
            e1[k] = (v1[k] << 2) | (v1[k] >> 4);
        } else {
            e0[k] = (v0[k] << 3) | (v0[k] >> 2);
            e1[k] = (v1[k] << 3) | (v1[k] >> 2);
        }
        palette[0][k] = (uint8_t)e0[k];
        palette[1][k] = (uint8_t)e1[k];
    }
    const int four = c0 > c1;
    for (int k = 0; k < 3; k++) {
        int a = e0[k], b = e1[k], p2 = 0, p3 = 0;
        switch (rule) {
        case RADM_BC1_DECODER_D3D10:
            if (four) {
                p2 = (2 * a + b + 1) / 3;
                p3 = (a + 2 * b + 1) / 3;
            } else
                p2 = (a + b + 1) / 2;
            break;
        case RADM_BC1_DECODER_NVIDIA:
            if (k == 1) {
                if (four) {
                    p2 = nv_green(a, b, 80);
                    p3 = nv_green(b, a, 80);
                } else
                    p2 = nv_green(a, b, 128);
            } else {
                if (four) {
                    p2 = ((2 * v0[k] + v1[k]) * 22) / 8;
                    p3 = ((v0[k] + 2 * v1[k]) * 22) / 8;
                } else {
                    p2 = ((v0[k] + v1[k]) * 33) / 8;
                }
            }
            break;
        case RADM_BC1_DECODER_AMD:
            if (four) {
                p2 = (43 * a + 21 * b + 32) >> 6;
                p3 = (21 * a + 43 * b + 32) >> 6;
            } else
                p2 = (a + b + 1) >> 1;
            break;
        case RADM_BC1_DECODER_MESA:
            if (four) {
                p2 = (171 * a + 85 * b) >> 8;
                p3 = (86 * a + 170 * b) >> 8;
            } else
                p2 = (a + b + 1) >> 1;
            break;
        default: break;
        }
        palette[2][k] = (uint8_t)p2;
        palette[3][k] = (uint8_t)(four ? p3 : 0);
    }
}

static void block_fields(const uint8_t block[8], uint16_t *c0, uint16_t *c1, uint32_t *idx)
{
    *c0 = (uint16_t)(block[0] | (block[1] << 8));
    *c1 = (uint16_t)(block[2] | (block[3] << 8));
    *idx = (uint32_t)block[4] | ((uint32_t)block[5] << 8) | ((uint32_t)block[6] << 16) | ((uint32_t)block[7] << 24);
}

void radm_bc1_decode_block(const uint8_t block[8], radm_bc1_decoder rule, uint8_t out_rgb[16][3])
{
    uint16_t c0, c1;
    uint32_t idx;
    uint8_t pal[4][3];
    block_fields(block, &c0, &c1, &idx);
    radm_bc1_palette(c0, c1, rule, pal);
    for (unsigned t = 0; t < 16; t++) {
        unsigned s = (idx >> (2 * t)) & 3u;
        out_rgb[t][0] = pal[s][0];
        out_rgb[t][1] = pal[s][1];
        out_rgb[t][2] = pal[s][2];
    }
}

void radm_bc1_decode_texel(const uint8_t block[8], radm_bc1_decoder rule, unsigned t, uint8_t out_rgb[3])
{
    uint16_t c0, c1;
    uint32_t idx;
    uint8_t pal[4][3];
    block_fields(block, &c0, &c1, &idx);
    radm_bc1_palette(c0, c1, rule, pal);
    unsigned s = (idx >> (2 * (t & 15u))) & 3u;
    out_rgb[0] = pal[s][0];
    out_rgb[1] = pal[s][1];
    out_rgb[2] = pal[s][2];
}
