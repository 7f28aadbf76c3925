/* image_internal.h: the OpenImageIO shim's C entry points (oiio_shim.cpp). */
#ifndef RADM_IMAGE_INTERNAL_H
#define RADM_IMAGE_INTERNAL_H

#include <stdint.h>
#include "radm/result.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Writes 8-bit RGB to exactly this path (no atomicity: the caller renames). */
radm_result radm_oiio_write_rgb8(const char *path, const uint8_t *rgb, uint32_t width, uint32_t height,
                                 radm_error *err);
/* See radm_image_read. */
radm_result radm_oiio_read_rgb(const char *path, float **rgb, uint32_t *width, uint32_t *height, radm_error *err);

#ifdef __cplusplus
}
#endif
#endif
