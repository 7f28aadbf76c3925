/* transfer_eval.c: the transfer evaluated by the runtime (CPU or GL). */
#include "transfer_eval.h"
#include "radm_common.h"

#include <stdlib.h>
#include <string.h>

#ifdef RADM_RENDER_HAVE_RUNTIME
#include "radm/runtime.h"
#include "radm/runtime_gl.h"

radm_result te_indirect(const radm_asset *asset, const radm_light *lights, uint32_t light_count, const float *punctual,
                        const radm_render_options *opts, float *indirect, float *feed, double *solve_ms,
                        radm_bc1_decoder *driver_rule, radm_gl **keep_gl, radm_error *err)
{
    *driver_rule = RADM_BC1_DECODER_INVALID;
    if (keep_gl) *keep_gl = NULL;
    const uint32_t n = asset->meta.patch_count;
    float *direct = malloc(sizeof(float) * 3 * (size_t)n);
    float *b = malloc(sizeof(float) * 3 * (size_t)n);
    radm_runtime *rt = NULL;
    radm_direct *own_direct = NULL;
    radm_result r = RADM_OK;
    if (!direct || !b) {
        r = radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "render", UINT64_MAX, "out of memory for %u patches", n);
        goto done;
    }
    /* D from the asset alone (radm_direct: no pool) for the GL backend, the
     * CPU runtime's own for the CPU one. */
    const radm_direct *dl = NULL;
    if (opts->backend == RADM_RENDER_GL) {
        r = radm_direct_create(asset, NULL, &own_direct, err);
        dl = own_direct;
    } else {
        radm_runtime_options ro = {0};
        ro.threads = opts->threads <= RADM_RUNTIME_MAX_THREADS ? opts->threads : RADM_RUNTIME_MAX_THREADS;
        r = radm_runtime_create(asset, &ro, &rt, err);
        if (r == RADM_OK) dl = radm_runtime_direct(rt);
    }
    /* Given the direct irradiance, the helper adds only what the feed asks
     * besides it: the emission for a feed-emission file. */
    if (r == RADM_OK)
        r = radm_direct_compute(dl, lights, punctual ? 0 : light_count, punctual ? RADM_DIRECT_NO_EMISSIVE : 0, direct,
                                err);
    if (r != RADM_OK) goto done;
    for (uint32_t p = 0; punctual && p < n; p++)
        for (int k = 0; k < 3; k++)
            direct[(size_t)p * 3 + k] += asset->patches[p].albedo[k] * punctual[(size_t)p * 3 + k];
    if (opts->backend == RADM_RENDER_GL) {
        if (!opts->gl_get_proc) {
            r = radm_error_set(err, RADM_ERROR_GL, "", "render", UINT64_MAX, "the GL backend needs a GL context");
            goto done;
        }
        radm_gl *gl = NULL;
        r = radm_gl_create(asset, opts->gl_get_proc, opts->gl_user, &gl, err);
        if (r == RADM_OK) {
            *driver_rule = radm_gl_driver_rule(gl);
            radm_gl_volume_enable(gl, opts->indirect_volume && !opts->direct_only);
        }
        if (r == RADM_OK) r = radm_gl_set_direct(gl, direct, err);
        if (r == RADM_OK) {
            double t0 = radm_monotonic_seconds();
            r = radm_gl_solve(gl, 0, NULL, err);
            if (r == RADM_OK) r = radm_gl_read_radiosity(gl, b, err);
            *solve_ms = 1e3 * (radm_monotonic_seconds() - t0);
        }
        if (r == RADM_OK && keep_gl && opts->indirect_volume && !opts->direct_only)
            *keep_gl = gl;
        else
            radm_gl_destroy(gl);
        if (r != RADM_OK) goto done;
    } else {
        double t0 = radm_monotonic_seconds();
        r = radm_runtime_solve(rt, direct, b, err);
        *solve_ms = 1e3 * (radm_monotonic_seconds() - t0);
        if (r != RADM_OK) goto done;
    }
    /* What is left after taking out what the display computes per pixel. */
    const int feed_direct = asset->meta.feed == RADM_FEED_DIRECT;
    for (uint32_t p = 0; p < n; p++)
        for (int k = 0; k < 3; k++) {
            size_t i = (size_t)p * 3 + (size_t)k;
            float v = b[i] - direct[i] - (feed_direct ? asset->patches[p].emission[k] : 0.0f);
            indirect[i] = v > 0.0f ? v : 0.0f;
        }
    if (feed) memcpy(feed, direct, sizeof(float) * 3 * (size_t)n);
done:
    radm_runtime_destroy(rt);
    radm_direct_destroy(own_direct);
    free(direct);
    free(b);
    return r;
}

radm_result te_sample_points(radm_gl *gl, const float *position, const float *normal, size_t count, float *out,
                             radm_error *err)
{
    return radm_gl_volume_sample_points(gl, position, normal, count, out, err);
}

void te_release(radm_gl *gl) { radm_gl_destroy(gl); }

#else

radm_result te_sample_points(struct radm_gl *gl, const float *position, const float *normal, size_t count, float *out,
                             radm_error *err)
{
    (void)gl;
    (void)position;
    (void)normal;
    (void)count;
    (void)out;
    return radm_error_set(err, RADM_ERROR_UNSUPPORTED, "", "render", UINT64_MAX,
                          "this build has no runtime library (radm_gl)");
}

void te_release(struct radm_gl *gl) { (void)gl; }

radm_result te_indirect(const radm_asset *asset, const radm_light *lights, uint32_t light_count, const float *punctual,
                        const radm_render_options *opts, float *indirect, double *solve_ms,
                        radm_bc1_decoder *driver_rule, struct radm_gl **keep_gl, radm_error *err)
{
    *driver_rule = RADM_BC1_DECODER_INVALID;
    if (keep_gl) *keep_gl = NULL;
    (void)punctual;
    (void)driver_rule;
    (void)asset;
    (void)lights;
    (void)light_count;
    (void)opts;
    (void)indirect;
    (void)solve_ms;
    return radm_error_set(err, RADM_ERROR_UNSUPPORTED, "", "render", UINT64_MAX,
                          "this build has no runtime library (radm_gl)");
}

#endif
