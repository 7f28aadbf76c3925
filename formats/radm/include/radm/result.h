/* radm/result.h: the one result enum of every radm library, and the error
 * record that says where a failure happened.
 *
 * Every call that can fail returns a radm_result. RADM_OK is 0; the numbers
 * never change once released (new codes are appended). Details (which file,
 * which section, which byte) travel in a caller-owned radm_error, never only
 * on stderr. */
#ifndef RADM_RESULT_H
#define RADM_RESULT_H

#include "radm/export.h"

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum radm_result {
    RADM_OK = 0,
    RADM_ERROR_INVALID_ARGUMENT = 1, /* a caller passed something unusable */
    RADM_ERROR_IO = 2,               /* open/read/write/rename failed */
    RADM_ERROR_OUT_OF_MEMORY = 3,    /* an allocation failed */
    RADM_ERROR_TOO_LARGE = 4,        /* refused for resources: would exceed a limit */
    RADM_ERROR_TRUNCATED = 5,        /* data ends before a structure it announces */
    RADM_ERROR_BAD_MAGIC = 6,        /* not a .radm file */
    RADM_ERROR_UNSUPPORTED_VERSION = 7,
    RADM_ERROR_MALFORMED = 8,     /* a field is out of its valid range */
    RADM_ERROR_CHECKSUM = 9,      /* a section's checksum does not match */
    RADM_ERROR_INCONSISTENT = 10, /* fields disagree with each other */
    RADM_ERROR_UNSUPPORTED = 11,  /* valid, but needs a feature this build lacks */
    RADM_ERROR_NOT_FINITE = 12,   /* NaN or Inf where a finite number is required */
    RADM_ERROR_GL = 13,           /* the GL context lacks something or failed */
    RADM_ERROR_SCENE = 14,        /* a scene the pipeline cannot handle */
    RADM_ERROR_CANCELLED = 15,    /* the caller's cancel callback asked to stop */
    RADM_ERROR_STATE = 16,        /* a call out of order: no frame open, another GL context current */
    RADM_RESULT_MAX_ENUM
} radm_result;

/* Where and why a call failed. Zero-initialise it; a failing call fills it
 * (the first failure wins unless the caller clears it). All strings are
 * NUL-terminated and may be empty. */
typedef struct radm_error {
    radm_result code;
    char file[256];    /* the file being read or written, if any */
    char where[64];    /* spec section or structure, e.g. "section PTCH" */
    uint64_t offset;   /* byte offset in the file, or UINT64_MAX when none */
    char message[256]; /* one line, no trailing newline */
} radm_error;

/* A short constant English text for a result code ("truncated data", ...). */
RADM_API const char *radm_result_string(radm_result result);

/* Fills err (if not NULL and not already holding an error) and returns code.
 * message is printf-style. offset may be UINT64_MAX for "no offset". */
RADM_API radm_result radm_error_set(radm_error *err, radm_result code, const char *file, const char *where,
                                    uint64_t offset, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 6, 7)))
#endif
    ;

/* Writes "FILE: WHERE (byte N): message" into buf (always terminated).
 * Parts that are empty are left out. Returns buf. */
RADM_API char *radm_error_format(const radm_error *err, char *buf, size_t size);

#ifdef __cplusplus
}
#endif
#endif
