/* EXT_meshopt_compression bufferViews through meshoptimizer's C API
 * (meshopt_decode.h). */
#include "meshopt_decode.h"

#include <meshoptimizer.h>

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

static int problem(radm_meshopt_problem *p, radm_result code, const char *property, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

static int problem(radm_meshopt_problem *p, radm_result code, const char *property, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(p->message, sizeof p->message, fmt, ap);
    va_end(ap);
    p->property = property;
    p->code = code;
    return -1;
}

int radm_meshopt_mode_parse(const char *name, radm_meshopt_mode *out)
{
    static const char *const names[] = {"ATTRIBUTES", "TRIANGLES", "INDICES"};
    for (int i = 0; i < 3; i++)
        if (strcmp(name, names[i]) == 0) {
            *out = (radm_meshopt_mode)i;
            return 1;
        }
    return 0;
}

int radm_meshopt_filter_parse(const char *name, radm_meshopt_filter *out)
{
    static const char *const names[] = {"NONE", "OCTAHEDRAL", "QUATERNION", "EXPONENTIAL", "COLOR"};
    for (int i = 0; i < 5; i++)
        if (strcmp(name, names[i]) == 0) {
            *out = (radm_meshopt_filter)i;
            return 1;
        }
    return 0;
}

/* The most elements size bytes of a stream can decode to: each codec's
 * smallest encoding (meshoptimizer 0.18, vertexcodec.cpp and indexcodec.cpp):
 * attributes a header byte, per 16-element group of each byte of the
 * element 2 header bits and no data, and a tail of max(stride, 32) bytes;
 * triangles a header byte, a code byte per triangle and a 16-byte table;
 * indices a header byte, a byte per index and a 4-byte tail. */
static uint64_t max_count(radm_meshopt_mode mode, uint64_t stride, uint64_t size)
{
    switch (mode) {
    case RADM_MESHOPT_ATTRIBUTES: {
        const uint64_t tail = stride < 32 ? 32 : stride;
        if (size < 1 + tail) return 0;
        /* stride * ceil(count / 64) header bytes at least */
        return (size - 1 - tail) / stride * 64;
    }
    case RADM_MESHOPT_TRIANGLES: return size < 17 ? 0 : (size - 17) * 3;
    default: return size < 5 ? 0 : size - 5;
    }
}

int radm_meshopt_check(radm_meshopt_mode mode, radm_meshopt_filter filter, uint64_t count, uint64_t stride,
                       uint64_t size, radm_meshopt_problem *p)
{
    if (count < 1) return problem(p, RADM_ERROR_MALFORMED, "count", "must be at least 1");
    if (mode == RADM_MESHOPT_ATTRIBUTES) {
        if (stride < 4 || stride > 256 || stride % 4 != 0)
            return problem(p, RADM_ERROR_MALFORMED, "byteStride",
                           "%llu: mode ATTRIBUTES needs a multiple of 4 from 4 to 256", (unsigned long long)stride);
    } else {
        if (stride != 2 && stride != 4)
            return problem(p, RADM_ERROR_MALFORMED, "byteStride", "%llu: mode %s needs 2 or 4",
                           (unsigned long long)stride, mode == RADM_MESHOPT_TRIANGLES ? "TRIANGLES" : "INDICES");
        if (filter != RADM_MESHOPT_FILTER_NONE)
            return problem(p, RADM_ERROR_MALFORMED, "filter", "only mode ATTRIBUTES takes a filter");
        if (mode == RADM_MESHOPT_TRIANGLES && count % 3 != 0)
            return problem(p, RADM_ERROR_MALFORMED, "count", "%llu: mode TRIANGLES needs a multiple of 3",
                           (unsigned long long)count);
    }
    if (filter == RADM_MESHOPT_FILTER_OCTAHEDRAL && stride != 4 && stride != 8)
        return problem(p, RADM_ERROR_MALFORMED, "byteStride", "%llu: filter OCTAHEDRAL needs 4 or 8",
                       (unsigned long long)stride);
    if (filter == RADM_MESHOPT_FILTER_QUATERNION && stride != 8)
        return problem(p, RADM_ERROR_MALFORMED, "byteStride", "%llu: filter QUATERNION needs 8",
                       (unsigned long long)stride);
    if (filter == RADM_MESHOPT_FILTER_COLOR)
        return problem(p, RADM_ERROR_UNSUPPORTED, "filter",
                       "filter COLOR (KHR_meshopt_compression) is not supported: meshoptimizer 0.18 has no decoder "
                       "for it");
    const uint64_t most = max_count(mode, stride, size);
    if (count > most)
        return problem(p, RADM_ERROR_TRUNCATED, "byteLength",
                       "%llu bytes cannot hold %llu elements of %llu bytes (at most %llu)", (unsigned long long)size,
                       (unsigned long long)count, (unsigned long long)stride, (unsigned long long)most);
    return 0;
}

int radm_meshopt_decode(void *dst, radm_meshopt_mode mode, radm_meshopt_filter filter, size_t count, size_t stride,
                        const unsigned char *src, size_t size, radm_meshopt_problem *p)
{
    int rc;
    switch (mode) {
    case RADM_MESHOPT_ATTRIBUTES:
        /* 0xA0: version 0, the only one meshoptimizer 0.18 reads */
        if (size >= 1 && (src[0] & 0xF0) == 0xA0 && (src[0] & 0x0F) != 0)
            return problem(p, RADM_ERROR_UNSUPPORTED, "",
                           "vertex stream version %d is not supported: meshoptimizer 0.18 decodes version 0 only",
                           src[0] & 0x0F);
        rc = meshopt_decodeVertexBuffer(dst, count, stride, src, size);
        break;
    case RADM_MESHOPT_TRIANGLES: rc = meshopt_decodeIndexBuffer(dst, count, stride, src, size); break;
    default: rc = meshopt_decodeIndexSequence(dst, count, stride, src, size); break;
    }
    if (rc != 0)
        return problem(p, rc == -2 || rc == -3 ? RADM_ERROR_TRUNCATED : RADM_ERROR_MALFORMED, "",
                       "meshoptimizer cannot decode the stream (%s, error %d)",
                       rc == -1   ? "not a stream of this mode"
                       : rc == -2 ? "it ends early"
                                  : "its byteLength is not where the stream ends",
                       rc);
    switch (filter) {
    case RADM_MESHOPT_FILTER_OCTAHEDRAL: meshopt_decodeFilterOct(dst, count, stride); break;
    case RADM_MESHOPT_FILTER_QUATERNION: meshopt_decodeFilterQuat(dst, count, stride); break;
    case RADM_MESHOPT_FILTER_EXPONENTIAL: meshopt_decodeFilterExp(dst, count, stride); break;
    default: break;
    }
    return 0;
}
