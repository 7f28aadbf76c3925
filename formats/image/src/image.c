/* image.c: format dispatch, sRGB, the PNG path (encode here, write through
 * the OpenImageIO shim to a temporary name, rename) and reading. */
#include "radm_image.h"
#include "image_internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

static int has_ext(const char *path, const char *ext)
{
    size_t n = strlen(path), e = strlen(ext);
    return n > e && strcasecmp(path + n - e, ext) == 0;
}

radm_image_format radm_image_format_of(const char *path)
{
    if (!path) return RADM_IMAGE_UNKNOWN;
    if (has_ext(path, ".png")) return RADM_IMAGE_PNG;
    if (has_ext(path, ".exr")) return RADM_IMAGE_EXR;
    return RADM_IMAGE_UNKNOWN;
}

float radm_srgb_encode(float x)
{
    if (!(x > 0.0f)) return 0.0f;
    if (x >= 1.0f) return 1.0f;
    return x <= 0.0031308f ? 12.92f * x : 1.055f * powf(x, 1.0f / 2.4f) - 0.055f;
}

float radm_srgb_decode(float v)
{
    if (!(v > 0.0f)) return 0.0f;
    if (v >= 1.0f) return 1.0f;
    return v <= 0.04045f ? v / 12.92f : powf((v + 0.055f) / 1.055f, 2.4f);
}

radm_result radm_image_write_png(const char *path, const float *rgb, uint32_t width, uint32_t height, float exposure,
                                 radm_error *err)
{
    if (!path || !rgb || width == 0 || height == 0 || width > 65535 || height > 65535)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, path ? path : "", "image", UINT64_MAX,
                              "bad image size %ux%u", width, height);
    size_t n = (size_t)width * height * 3;
    uint8_t *px = malloc(n);
    size_t plen = strlen(path);
    char *tmp = malloc(plen + 32);
    if (!px || !tmp) {
        free(px);
        free(tmp);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, path, "image", UINT64_MAX, "out of memory for a %ux%u PNG",
                              width, height);
    }
    for (size_t i = 0; i < n; i++) {
        float v = rgb[i] * exposure;
        /* radm_srgb_encode clamps, and maps NaN to 0 through its !(x > 0) test. */
        px[i] = (uint8_t)lrintf(radm_srgb_encode(v) * 255.0f);
    }
    /* A temporary name in the same folder, so the rename is atomic. */
    snprintf(tmp, plen + 32, "%s.tmp-%ld", path, (long)getpid());
    radm_result r = radm_oiio_write_rgb8(tmp, px, width, height, err);
    free(px);
    if (r == RADM_OK && rename(tmp, path) != 0)
        r = radm_error_set(err, RADM_ERROR_IO, path, "image", UINT64_MAX,
                           "cannot rename the temporary file into place");
    if (r != RADM_OK) {
        remove(tmp);
        if (err && strcmp(err->file, tmp) == 0) snprintf(err->file, sizeof err->file, "%s", path);
    }
    free(tmp);
    return r;
}

radm_result radm_image_write(const char *path, const float *rgb, uint32_t width, uint32_t height, float exposure,
                             radm_error *err)
{
    switch (radm_image_format_of(path)) {
    case RADM_IMAGE_PNG: return radm_image_write_png(path, rgb, width, height, exposure, err);
    case RADM_IMAGE_EXR: return radm_image_write_exr(path, rgb, width, height, err);
    default:
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, path ? path : "", "image", UINT64_MAX,
                              "unknown image format (want .png or .exr)");
    }
}

radm_result radm_image_read(const char *path, float **rgb, uint32_t *width, uint32_t *height, radm_error *err)
{
    return radm_oiio_read_rgb(path, rgb, width, height, err);
}
