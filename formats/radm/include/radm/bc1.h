/* radm/bc1.h: exact CPU decoders for BC1 (DXT1) blocks under each GPU's rule.
 *
 * The dense part of a .radm transfer is BC1 blocks of 8-bit log codes, and a
 * log code step is a few percent of the value (radm/logcode.h), so one code of
 * difference between the rule the encoder assumed and the rule the reader uses
 * is a visible error. The file names the rule (radm_bc1_decoder); these
 * decoders follow each rule bit for bit so a CPU reference decode can match
 * the GPU that will sample the texture.
 *
 * Block layout (all rules): bytes 0-1 endpoint c0 and bytes 2-3 endpoint c1,
 * RGB565 little-endian (red in bits 15-11, green 10-5, blue 4-0); bytes 4-7 a
 * little-endian 32-bit index word, 2 bits per texel, texel t = y*4 + x (y the
 * row inside the block) in bits 2t+1..2t. If c0 > c1 (as unsigned 16-bit) the
 * block is in 4-colour mode: index 0 = c0, 1 = c1, 2 and 3 interpolants near
 * c0 and near c1. Otherwise (c0 <= c1) it is in 3-colour mode: 0 = c0, 1 = c1,
 * 2 = the midpoint, 3 = black (0, 0, 0) on every rule (the alpha bit of
 * DXT1_RGBA is not used by radm). Endpoint expansion to 8 bits is by bit
 * replication on every rule: r8 = (r5 << 3) | (r5 >> 2), g8 = (g6 << 2) |
 * (g6 >> 4). Everything here is integer arithmetic with libc only. */
#ifndef RADM_BC1_H
#define RADM_BC1_H

#include "radm/export.h"

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Which interpolation rule a decoder follows. e0, e1 below are the expanded
 * 8-bit endpoint channels, v0, v1 the raw 5- or 6-bit ones; "/" is integer
 * division (all operands non-negative unless said), ">>" a logical shift.
 *
 * RADM_BC1_DECODER_D3D10: the ideal rule of the D3D10 functional spec (BC1:
 *   interpolate in float, round to the nearest 8-bit value), written exactly:
 *   4-colour: c2 = (2*e0 + e1 + 1) / 3, c3 = (e0 + 2*e1 + 1) / 3 (a third
 *   never ties, so this is round-to-nearest of the real quotient);
 *   3-colour: c2 = (e0 + e1 + 1) / 2 (round half up).
 *
 * RADM_BC1_DECODER_NVIDIA: NVIDIA hardware as modelled by rgbcx.h
 *   (bc7enc, Richard Geldreich, "cBC1NVidia"): red and blue from the raw
 *   5-bit values, green from the expanded 8-bit values:
 *   4-colour: c2.rb = ((2*v0 + v1) * 22) / 8, c3.rb = ((v0 + 2*v1) * 22) / 8;
 *   c2.g = (256*e0 + d/4 + 128 + 80*d) / 256 with d = e1 - e0 (signed, C
 *   division truncating toward zero), c3.g the same with e0, e1 swapped;
 *   3-colour: c2.rb = ((v0 + v1) * 33) / 8,
 *   c2.g = (256*e0 + d/4 + 128 + 128*d) / 256.
 *
 * RADM_BC1_DECODER_AMD: AMD hardware as modelled by rgbcx.h ("cBC1AMD"):
 *   4-colour: c2 = (43*e0 + 21*e1 + 32) >> 6, c3 = (21*e0 + 43*e1 + 32) >> 6;
 *   3-colour: c2 = (e0 + e1 + 1) >> 1.
 *
 * RADM_BC1_DECODER_MESA: Mesa's llvmpipe (gallivm lp_bld_format_s3tc.c,
 *   lp_build_lerp23 and lp_build_pavgb), which the tests' GL runs:
 *   4-colour: c2 = e0 + floor(85*(e1 - e0) / 256) = (171*e0 + 85*e1) >> 8,
 *   c3 = e0 + floor(170*(e1 - e0) / 256) = (86*e0 + 170*e1) >> 8 (llvmpipe
 *   computes 85*(e1 - e0) in 16 bits, shifts by 8 or 7 and adds modulo 256,
 *   which is the same number); 3-colour: c2 = (e0 + e1 + 1) >> 1 (pavgb, the
 *   SSE2/AVX2 vector path llvmpipe takes for 4- and 8-wide fetches). */
typedef enum radm_bc1_decoder {
    RADM_BC1_DECODER_INVALID = 0,
    RADM_BC1_DECODER_D3D10 = 1,
    RADM_BC1_DECODER_NVIDIA = 2,
    RADM_BC1_DECODER_AMD = 3,
    RADM_BC1_DECODER_MESA = 4,
    RADM_BC1_DECODER_MAX_ENUM
} radm_bc1_decoder;

/* 1 if rule is one of the four real rules above, else 0. */
RADM_API int radm_bc1_decoder_valid(radm_bc1_decoder rule);

/* A short constant name ("d3d10", "nvidia", "amd", "mesa"; "invalid" for
 * anything else). */
RADM_API const char *radm_bc1_decoder_name(radm_bc1_decoder rule);

/* The four palette colours (8 bits per channel, R G B) of endpoints c0, c1
 * under rule; entry 3 is black in 3-colour mode (c0 <= c1). An invalid rule
 * gives an all-black palette. */
RADM_API void radm_bc1_palette(uint16_t c0, uint16_t c1, radm_bc1_decoder rule, uint8_t palette[4][3]);

/* Decodes the 16 texels of one block (texel t = y*4 + x) under rule.
 * An invalid rule gives black texels. */
RADM_API void radm_bc1_decode_block(const uint8_t block[8], radm_bc1_decoder rule, uint8_t out_rgb[16][3]);

/* Decodes texel t (0..15, t = y*4 + x) of one block under rule; t is taken
 * modulo 16. */
RADM_API void radm_bc1_decode_texel(const uint8_t block[8], radm_bc1_decoder rule, unsigned t, uint8_t out_rgb[3]);

#ifdef __cplusplus
}
#endif
#endif
