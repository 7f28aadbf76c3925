/* exr_write.c: EXR output through OpenEXR's C API (OpenEXRCore 3.1).
 *
 * The file is encoded into memory through a custom write function and then
 * written with radm_write_file_atomic, so an EXR appears whole or not at
 * all and OpenEXR never prints: its error handler only records the message. */
#include "radm_image.h"
#include "radm/container.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <openexr.h>

typedef struct exr_sink {
    uint8_t *data;
    uint64_t size, cap;
    int failed;
    char message[200];
} exr_sink;

static int64_t sink_write(exr_const_context_t ctxt, void *user, const void *buffer, uint64_t sz, uint64_t offset,
                          exr_stream_error_func_ptr_t error_cb)
{
    (void)ctxt;
    (void)error_cb;
    exr_sink *s = user;
    if (offset > UINT64_MAX - sz) {
        s->failed = 1;
        return -1;
    }
    uint64_t end = offset + sz;
    if (end > s->cap) {
        uint64_t cap = s->cap ? s->cap : 65536;
        while (cap < end) cap *= 2;
        uint8_t *p = realloc(s->data, (size_t)cap);
        if (!p) {
            s->failed = 1;
            return -1;
        }
        memset(p + s->cap, 0, (size_t)(cap - s->cap));
        s->data = p;
        s->cap = cap;
    }
    memcpy(s->data + offset, buffer, (size_t)sz);
    if (end > s->size) s->size = end;
    return (int64_t)sz;
}

/* The error handler gets no user pointer in 3.1, only the context, whose
 * user data is our sink. */
static void sink_error(exr_const_context_t ctxt, exr_result_t code, const char *msg)
{
    void *user = NULL;
    if (exr_get_user_data(ctxt, &user) == EXR_ERR_SUCCESS && user) {
        exr_sink *s = user;
        if (!s->message[0])
            snprintf(s->message, sizeof s->message, "%s: %s", exr_get_error_code_as_string(code), msg ? msg : "");
    }
}

static radm_result exr_fail(radm_error *err, const char *path, const exr_sink *s, exr_result_t rv, const char *what)
{
    return radm_error_set(err, RADM_ERROR_IO, path, "EXR", UINT64_MAX, "%s failed: %s", what,
                          s->message[0] ? s->message : exr_get_error_code_as_string(rv));
}

radm_result radm_image_write_exr(const char *path, const float *rgb, uint32_t width, uint32_t height, radm_error *err)
{
    if (!path || !rgb || width == 0 || height == 0 || width > 65535 || height > 65535)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, path ? path : "", "image", UINT64_MAX,
                              "bad image size %ux%u", width, height);
    for (size_t i = 0; i < (size_t)width * height * 3; i++)
        if (!isfinite(rgb[i]))
            return radm_error_set(err, RADM_ERROR_NOT_FINITE, path, "image", UINT64_MAX, "pixel %zu is not finite",
                                  i / 3);

    exr_sink sink;
    memset(&sink, 0, sizeof sink);
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.user_data = &sink;
    init.write_fn = sink_write;
    init.error_handler_fn = sink_error;

    exr_context_t ctx = NULL;
    exr_result_t rv = exr_start_write(&ctx, path, EXR_WRITE_FILE_DIRECTLY, &init);
    radm_result r = RADM_OK;
    const char *stage = "exr_start_write";
    int part = 0;
    if (rv == EXR_ERR_SUCCESS) {
        stage = "defining the part";
        rv = exr_add_part(ctx, "rgb", EXR_STORAGE_SCANLINE, &part);
    }
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_initialize_required_attr_simple(ctx, part, (int32_t)width, (int32_t)height, EXR_COMPRESSION_ZIP);
    /* Channels in the alphabetical order EXR stores them. */
    static const char *const names[3] = {"B", "G", "R"};
    static const int source_channel[3] = {2, 1, 0};
    for (int c = 0; c < 3 && rv == EXR_ERR_SUCCESS; c++)
        rv = exr_add_channel(ctx, part, names[c], EXR_PIXEL_FLOAT, EXR_PERCEPTUALLY_LINEAR, 1, 1);
    if (rv == EXR_ERR_SUCCESS) {
        stage = "writing the header";
        rv = exr_write_header(ctx);
    }
    int32_t lines = 1;
    if (rv == EXR_ERR_SUCCESS) rv = exr_get_scanlines_per_chunk(ctx, part, &lines);

    exr_encode_pipeline_t enc;
    memset(&enc, 0, sizeof enc);
    int enc_started = 0;
    const size_t line_stride = (size_t)width * 3 * sizeof(float);
    for (int32_t y = 0; y < (int32_t)height && rv == EXR_ERR_SUCCESS; y += lines) {
        stage = "encoding the pixels";
        exr_chunk_info_t chunk;
        rv = exr_write_scanline_chunk_info(ctx, part, y, &chunk);
        if (rv != EXR_ERR_SUCCESS) break;
        rv = enc_started ? exr_encoding_update(ctx, part, &chunk, &enc)
                         : exr_encoding_initialize(ctx, part, &chunk, &enc);
        if (rv != EXR_ERR_SUCCESS) break;
        for (int c = 0; c < enc.channel_count; c++) {
            /* The channels come back in the header's (alphabetical) order. */
            int src = 0;
            for (int k = 0; k < 3; k++)
                if (strcmp(enc.channels[c].channel_name, names[k]) == 0) src = source_channel[k];
            enc.channels[c].encode_from_ptr =
                (const uint8_t *)(rgb + ((size_t)chunk.start_y * width * 3 + (size_t)src));
            enc.channels[c].user_pixel_stride = 3 * sizeof(float);
            enc.channels[c].user_line_stride = (int32_t)line_stride;
            enc.channels[c].user_bytes_per_element = sizeof(float);
            enc.channels[c].user_data_type = EXR_PIXEL_FLOAT;
        }
        if (!enc_started) {
            rv = exr_encoding_choose_default_routines(ctx, part, &enc);
            enc_started = 1;
            if (rv != EXR_ERR_SUCCESS) break;
        }
        rv = exr_encoding_run(ctx, part, &enc);
    }
    if (enc_started) exr_encoding_destroy(ctx, &enc);
    if (rv != EXR_ERR_SUCCESS || sink.failed) r = exr_fail(err, path, &sink, rv, stage);
    if (ctx) {
        exr_result_t fv = exr_finish(&ctx);
        if (r == RADM_OK && (fv != EXR_ERR_SUCCESS || sink.failed))
            r = exr_fail(err, path, &sink, fv, "finishing the file");
    }
    if (r == RADM_OK) r = radm_write_file_atomic(path, sink.data, (size_t)sink.size, err);
    free(sink.data);
    return r;
}
