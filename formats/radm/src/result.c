#include "radm/result.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

const char *radm_result_string(radm_result result)
{
    switch (result) {
    case RADM_OK: return "success";
    case RADM_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case RADM_ERROR_IO: return "input/output error";
    case RADM_ERROR_OUT_OF_MEMORY: return "out of memory";
    case RADM_ERROR_TOO_LARGE: return "too large for the available resources";
    case RADM_ERROR_TRUNCATED: return "truncated data";
    case RADM_ERROR_BAD_MAGIC: return "not a .radm file";
    case RADM_ERROR_UNSUPPORTED_VERSION: return "unsupported version";
    case RADM_ERROR_MALFORMED: return "malformed data";
    case RADM_ERROR_CHECKSUM: return "checksum mismatch";
    case RADM_ERROR_INCONSISTENT: return "inconsistent data";
    case RADM_ERROR_UNSUPPORTED: return "unsupported feature";
    case RADM_ERROR_NOT_FINITE: return "non-finite number";
    case RADM_ERROR_GL: return "OpenGL error";
    case RADM_ERROR_SCENE: return "scene cannot be handled";
    case RADM_ERROR_CANCELLED: return "cancelled";
    case RADM_ERROR_STATE: return "called in the wrong state";
    case RADM_RESULT_MAX_ENUM: break;
    }
    return "unknown error";
}

static void copy_str(char *dst, size_t size, const char *src)
{
    if (!src) src = "";
    size_t n = strlen(src);
    if (n >= size) n = size - 1;
    memcpy(dst, src, n);
    dst[n] = '\0';
}

radm_result radm_error_set(radm_error *err, radm_result code, const char *file, const char *where, uint64_t offset,
                           const char *fmt, ...)
{
    if (!err || err->code != RADM_OK) return code;
    err->code = code;
    copy_str(err->file, sizeof err->file, file);
    copy_str(err->where, sizeof err->where, where);
    err->offset = offset;
    if (fmt) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err->message, sizeof err->message, fmt, ap);
        va_end(ap);
    } else {
        copy_str(err->message, sizeof err->message, radm_result_string(code));
    }
    return code;
}

char *radm_error_format(const radm_error *err, char *buf, size_t size)
{
    if (!buf || size == 0) return buf;
    buf[0] = '\0';
    if (!err) return buf;
    size_t used = 0;
#define RADM_APPEND(...)                                                 \
    do {                                                                 \
        int n_ = snprintf(buf + used, size - used, __VA_ARGS__);         \
        if (n_ < 0) return buf;                                          \
        used += (size_t)n_ < size - used ? (size_t)n_ : size - used - 1; \
    } while (0)
    if (err->file[0]) RADM_APPEND("%s: ", err->file);
    if (err->where[0]) {
        if (err->offset != UINT64_MAX)
            RADM_APPEND("%s (byte %llu): ", err->where, (unsigned long long)err->offset);
        else
            RADM_APPEND("%s: ", err->where);
    } else if (err->offset != UINT64_MAX) {
        RADM_APPEND("byte %llu: ", (unsigned long long)err->offset);
    }
    RADM_APPEND("%s", err->message[0] ? err->message : radm_result_string(err->code));
#undef RADM_APPEND
    return buf;
}
