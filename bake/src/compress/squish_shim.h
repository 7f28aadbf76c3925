/* squish_shim.h: a C entry point into libsquish (C++), exceptions caught. */
#ifndef RADM_SQUISH_SHIM_H
#define RADM_SQUISH_SHIM_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Compresses 16 RGBA texels (64 bytes, alpha ignored) to one BC1 block with
 * libsquish's iterative cluster fit. Returns 0 on success, -1 if squish threw. */
int radm_squish_bc1_block(const uint8_t rgba[64], uint8_t block[8]);

#ifdef __cplusplus
}
#endif
#endif
