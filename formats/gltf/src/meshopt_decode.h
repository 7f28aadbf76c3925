/* meshopt_decode.h: one bufferView of EXT_meshopt_compression (or
 * KHR_meshopt_compression, bitstream version 0) decoded with Debian's
 * meshoptimizer 0.18 (private to formats/gltf). Everything a file says is
 * checked here first: the library asserts its preconditions (a stride of
 * 260 aborted the process) and trusts the caller's sizes. */
#ifndef RADM_MESHOPT_DECODE_H
#define RADM_MESHOPT_DECODE_H

#include <stddef.h>
#include <stdint.h>

#include "radm/result.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum radm_meshopt_mode {
    RADM_MESHOPT_ATTRIBUTES = 0,
    RADM_MESHOPT_TRIANGLES = 1,
    RADM_MESHOPT_INDICES = 2
} radm_meshopt_mode;

typedef enum radm_meshopt_filter {
    RADM_MESHOPT_FILTER_NONE = 0,
    RADM_MESHOPT_FILTER_OCTAHEDRAL = 1,
    RADM_MESHOPT_FILTER_QUATERNION = 2,
    RADM_MESHOPT_FILTER_EXPONENTIAL = 3,
    RADM_MESHOPT_FILTER_COLOR = 4 /* KHR_meshopt_compression only; not decoded (0.18 has no such filter) */
} radm_meshopt_filter;

/* What is wrong: the extension property it lies in ("byteStride", "count",
 * ...; "" for the stream itself), the code and one line. */
typedef struct radm_meshopt_problem {
    const char *property;
    radm_result code;
    char message[192];
} radm_meshopt_problem;

/* The names of the extension's JSON ("ATTRIBUTES", "OCTAHEDRAL", ...):
 * 1 and *out set when known, 0 otherwise. */
int radm_meshopt_mode_parse(const char *name, radm_meshopt_mode *out);
int radm_meshopt_filter_parse(const char *name, radm_meshopt_filter *out);

/* The extension's rules on mode, filter, byteStride and count (its
 * "For the extension object to be valid" list) and whether size compressed
 * bytes can hold count elements at all (each codec's smallest stream: 1/64
 * of a byte per attribute byte, a byte per triangle, a byte per index).
 * 0 when the view may be decoded, else -1 with *p filled. */
int radm_meshopt_check(radm_meshopt_mode mode, radm_meshopt_filter filter, uint64_t count, uint64_t stride,
                       uint64_t size, radm_meshopt_problem *p);

/* Decodes size bytes at src into dst (count * stride bytes) and applies the
 * filter, after radm_meshopt_check accepted the same values. 0 on success,
 * else -1 with *p filled (a stream the codec refuses). */
int radm_meshopt_decode(void *dst, radm_meshopt_mode mode, radm_meshopt_filter filter, size_t count, size_t stride,
                        const unsigned char *src, size_t size, radm_meshopt_problem *p);

#ifdef __cplusplus
}
#endif
#endif
