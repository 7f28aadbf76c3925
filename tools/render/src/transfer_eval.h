/* transfer_eval.h: the runtime side of the baked display (the CPU or GL
 * runtime's frame under the scene's lights, radm/light.h). */
#ifndef RADM_RENDER_TRANSFER_EVAL_H
#define RADM_RENDER_TRANSFER_EVAL_H

#include <stddef.h>
#include <stdint.h>
#include "radm/container.h"
#include "radm_render.h"
#include "radm/result.h"
#include "radm/runtime.h" /* radm_light: the one light type */

/* Evaluates one frame of the transfer under the lights on the chosen
 * backend and returns, per patch (indirect[N * 3], patch order), the part
 * of its radiosity that is not direct light: B - E - D for feed direct,
 * B - D for feed emission (see baked.c for why). D is computed on the CPU
 * for both backends, so the backend only decides who computes T x.
 * punctual[N * 3]: the direct irradiance the caller measured at each patch
 * against the real geometry (punctual lights, and the emitters for a
 * feed-direct file); NULL: radm_direct_light's, with shadows through the
 * voxel model (occluders up to a voxel too big) and the emitter columns.
 * feed (NULL allowed): the D the frame was given, per patch (what a
 * volume with fine receivers gathers besides T x). solve_ms: the solve's time; driver_rule: for the GL backend the BC1 rule
 * the driver follows (radm_gl_driver_rule), else RADM_BC1_DECODER_INVALID. */
struct radm_gl;
radm_result te_indirect(const radm_asset *asset, const radm_light *lights, uint32_t light_count, const float *punctual,
                        const radm_render_options *opts, float *indirect, float *feed, double *solve_ms,
                        radm_bc1_decoder *driver_rule, struct radm_gl **keep_gl, radm_error *err);

/* keep_gl (may be NULL): for the GL backend with opts->indirect_volume,
 * the runtime after the solve, its irradiance volume filled, for
 * te_sample_points; release it with te_release (NULL otherwise). Without
 * indirect_volume the GL solve leaves the volume out (radm_gl_volume_enable). */

/* radm_gl_volume_sample_points: radm_indirect() on the GPU at count points. */
radm_result te_sample_points(struct radm_gl *gl, const float *position, const float *normal, size_t count, float *out,
                             radm_error *err);
void te_release(struct radm_gl *gl);

#endif
