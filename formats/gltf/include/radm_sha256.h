/* radm_sha256.h: SHA-256 (FIPS 180-4) in plain C, for the hash that the
 * RADM_radiosity_transfer glTF extension records for its .radm file. */
#ifndef RADM_SHA256_H
#define RADM_SHA256_H

#include <stddef.h>
#include <stdint.h>
#include "radm/result.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Streaming state; zero-initialisation is not enough: call radm_sha256_init. */
typedef struct radm_sha256 {
    uint32_t h[8];
    uint64_t length; /* bytes hashed so far */
    uint8_t block[64];
    uint32_t fill; /* bytes waiting in block */
} radm_sha256;

/* Starts a new hash. */
void radm_sha256_init(radm_sha256 *s);
/* Adds size bytes (data may be NULL when size is 0). */
void radm_sha256_update(radm_sha256 *s, const void *data, size_t size);
/* Pads, writes the 32-byte digest and leaves s unusable until re-initialised. */
void radm_sha256_final(radm_sha256 *s, uint8_t digest[32]);

/* One-shot digest of a memory block. */
void radm_sha256_digest(const void *data, size_t size, uint8_t digest[32]);

/* Digest of a whole file, and its length in bytes (size may be NULL).
 * RADM_ERROR_IO (err names the file) when it cannot be opened or read. */
radm_result radm_sha256_file(const char *path, uint8_t digest[32], uint64_t *size, radm_error *err);

/* 64 lowercase hex digits and a NUL into hex[65]. */
void radm_sha256_hex(const uint8_t digest[32], char hex[65]);

/* Parses 64 hex digits (either case) into digest. Returns 1 on success, 0
 * when text is not exactly 64 hex digits. */
int radm_sha256_parse_hex(const char *text, uint8_t digest[32]);

#ifdef __cplusplus
}
#endif
#endif
