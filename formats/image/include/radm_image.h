/* radm_image.h: writing and reading the images the tools make (internal to
 * the tools; not installed). Pixels are float RGB in linear light, row 0 at
 * the top, 3 floats per pixel.
 *
 * EXR files are written with OpenEXR's C API (scanline, ZIP, float32 R G B),
 * linear values as they are. PNG files are 8-bit sRGB: each value is times
 * the exposure, clamped to [0, 1] and sRGB-encoded. Every write is atomic:
 * the file appears whole under its final name or not at all. */
#ifndef RADM_IMAGE_H
#define RADM_IMAGE_H

#include <stdint.h>
#include "radm/result.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum radm_image_format { RADM_IMAGE_UNKNOWN = 0, RADM_IMAGE_PNG = 1, RADM_IMAGE_EXR = 2 } radm_image_format;

/* The format a path's extension names (.png / .exr, case-insensitive), or
 * RADM_IMAGE_UNKNOWN. */
radm_image_format radm_image_format_of(const char *path);

/* Writes rgb[width * height * 3] (linear) to path in the format its
 * extension names. exposure scales the values for PNG only (EXR stays
 * linear and unscaled). Returns RADM_ERROR_INVALID_ARGUMENT for an unknown
 * extension or a zero size, RADM_ERROR_NOT_FINITE for a NaN/Inf pixel in an
 * EXR (PNG maps them to 0), RADM_ERROR_IO when writing fails; err names the
 * file. */
radm_result radm_image_write(const char *path, const float *rgb, uint32_t width, uint32_t height, float exposure,
                             radm_error *err);

/* Writes an EXR (linear float32 RGB) atomically. */
radm_result radm_image_write_exr(const char *path, const float *rgb, uint32_t width, uint32_t height, radm_error *err);

/* Writes an 8-bit sRGB PNG atomically (values times exposure, clamped). */
radm_result radm_image_write_png(const char *path, const float *rgb, uint32_t width, uint32_t height, float exposure,
                                 radm_error *err);

/* Reads any image OpenImageIO reads into *rgb (malloc'd, width*height*3
 * floats; free() it). Values are the file's own: linear for EXR, the
 * encoded value / 255 for an 8-bit PNG (no sRGB decoding; see
 * radm_srgb_decode). A 1- or 2-channel image is broadcast to grey, alpha
 * dropped. */
radm_result radm_image_read(const char *path, float **rgb, uint32_t *width, uint32_t *height, radm_error *err);

/* sRGB transfer function (IEC 61966-2-1) for one value in [0, 1]. */
float radm_srgb_encode(float linear);
float radm_srgb_decode(float encoded);

#ifdef __cplusplus
}
#endif
#endif
