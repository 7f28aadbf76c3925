// oiio_shim.cpp: the only C++ of radm_image, a thin layer over OpenImageIO.
// Every entry point catches exceptions: none crosses into C.
#include "image_internal.h"

#include <OpenImageIO/imageio.h>

#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

namespace
{

radm_result fail(radm_error *err, radm_result code, const char *path, const std::string &why)
{
    return radm_error_set(err, code, path, "image", UINT64_MAX, "%s", why.c_str());
}

} // namespace

extern "C" radm_result radm_oiio_write_rgb8(const char *path, const uint8_t *rgb, uint32_t width, uint32_t height,
                                            radm_error *err)
{
    try {
        // By format name, not by extension: the caller writes to a
        // temporary name and renames it.
        auto out = OIIO::ImageOutput::create("png");
        if (!out) return fail(err, RADM_ERROR_UNSUPPORTED, path, "OpenImageIO has no PNG writer: " + OIIO::geterror());
        OIIO::ImageSpec spec((int)width, (int)height, 3, OIIO::TypeDesc::UINT8);
        spec.attribute("oiio:ColorSpace", "sRGB");
        if (!out->open(path, spec))
            return fail(err, RADM_ERROR_IO, path, "cannot open for writing: " + out->geterror());
        bool ok = out->write_image(OIIO::TypeDesc::UINT8, rgb);
        std::string why = ok ? std::string() : out->geterror();
        if (!out->close() && ok) {
            ok = false;
            why = out->geterror();
        }
        if (!ok) return fail(err, RADM_ERROR_IO, path, "writing the PNG failed: " + why);
        return RADM_OK;
    } catch (const std::bad_alloc &) {
        return fail(err, RADM_ERROR_OUT_OF_MEMORY, path, "out of memory writing the PNG");
    } catch (const std::exception &e) {
        return fail(err, RADM_ERROR_IO, path, std::string("writing the PNG failed: ") + e.what());
    } catch (...) {
        return fail(err, RADM_ERROR_IO, path, "writing the PNG failed");
    }
}

extern "C" radm_result radm_oiio_read_rgb(const char *path, float **rgb, uint32_t *width, uint32_t *height,
                                          radm_error *err)
{
    *rgb = nullptr;
    *width = *height = 0;
    try {
        auto in = OIIO::ImageInput::open(path);
        if (!in) return fail(err, RADM_ERROR_IO, path, "cannot read the image: " + OIIO::geterror());
        const OIIO::ImageSpec &spec = in->spec();
        const int w = spec.width, h = spec.height, nc = spec.nchannels;
        if (w <= 0 || h <= 0 || nc <= 0 || spec.depth > 1 || (uint64_t)w * (uint64_t)h > (1ull << 28))
            return fail(err, RADM_ERROR_MALFORMED, path, "unusable image size");
        std::vector<float> all((size_t)w * (size_t)h * (size_t)nc);
        if (!in->read_image(0, 0, 0, nc, OIIO::TypeDesc::FLOAT, all.data()))
            return fail(err, RADM_ERROR_IO, path, "reading the pixels failed: " + in->geterror());
        in->close();
        float *out = (float *)std::malloc(sizeof(float) * 3 * (size_t)w * (size_t)h);
        if (!out) return fail(err, RADM_ERROR_OUT_OF_MEMORY, path, "out of memory reading the image");
        for (size_t p = 0; p < (size_t)w * (size_t)h; p++) {
            const float *src = &all[p * (size_t)nc];
            for (int c = 0; c < 3; c++) out[p * 3 + (size_t)c] = nc >= 3 ? src[c] : src[0];
        }
        *rgb = out;
        *width = (uint32_t)w;
        *height = (uint32_t)h;
        return RADM_OK;
    } catch (const std::bad_alloc &) {
        return fail(err, RADM_ERROR_OUT_OF_MEMORY, path, "out of memory reading the image");
    } catch (const std::exception &e) {
        return fail(err, RADM_ERROR_IO, path, std::string("reading the image failed: ") + e.what());
    } catch (...) {
        return fail(err, RADM_ERROR_IO, path, "reading the image failed");
    }
}
