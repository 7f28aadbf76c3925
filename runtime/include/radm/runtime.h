/* radm/runtime.h: the CPU runtime. Load a parsed .radm once, then each frame
 * turn the direct light per patch into the radiosity per patch.
 *
 *     radm_file_bytes bytes; radm_asset asset; radm_runtime *rt;
 *     radm_file_map("scene.radm", &bytes, &err);
 *     radm_parse(bytes.data, bytes.size, &asset, &err);
 *     radm_runtime_create(&asset, 0, &rt, &err);      // 0 = one thread per core
 *     radm_direct_light(rt, lights, light_count, 0, direct, &err);  // or the engine's own
 *     radm_runtime_solve(rt, direct, radiosity);      // every frame
 *
 * What a frame computes (formats/radm/SPEC.md 9 and 13), per
 * colour channel, in patch order: with x = the direct light D permuted into
 * storage order (zero in the padding),
 *     feed RADM_FEED_EMISSION:  B = D + T x            (D includes the emission)
 *     feed RADM_FEED_DIRECT:    B = E + D + T x        (E = patch emission)
 * where T = dense (BC1 codes under the file's decoder rule, log-decoded through
 * the 256-entry table of radm/logcode.h) + sparse. Patches outside the matrix
 * get B = D (+ E). A 1-channel file applies its one matrix to R, G and B.
 *
 * Exactness: the dense entries are exactly the ones radm_decode_entry()
 * gives (the palette tables are built from radm_bc1_palette and
 * radm_logcode_table at create); each block of 4 x 4 entries is decoded once
 * per frame into a palette of 4 floats per channel and applied to 4 columns
 * of x. Sums run in float32 in a fixed order (dense then sparse), so a
 * frame's result does not depend on the thread count.
 *
 * The asset (and the bytes it views) must outlive the runtime: the dense
 * blocks are read from the asset's memory every frame, never copied. */
#ifndef RADM_RUNTIME_H
#define RADM_RUNTIME_H

#include <stddef.h>
#include <stdint.h>

#include "radm/container.h"
#include "radm/result.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct radm_runtime radm_runtime;

/* Creates a CPU runtime for a parsed asset (radm_parse succeeded on it).
 * threads: worker threads including the caller, 0 = the number of online
 * processors (at most 64). Allocates every buffer a frame needs here, starts
 * the persistent thread pool, and checks what radm_parse cannot know to be
 * usable here (the dense codec and decoder rule are ones this build decodes).
 * On x86 processors with AVX2 and FMA the frame kernel uses them (the sums
 * then run in a different but equally fixed order); the environment variable
 * RADM_RUNTIME_SIMD=0, read here, forces the portable kernel.
 * Returns RADM_ERROR_UNSUPPORTED / RADM_ERROR_OUT_OF_MEMORY with err filled. */
radm_result radm_runtime_create(const radm_asset *asset, uint32_t threads, radm_runtime **out,
                                radm_error *err);

/* Stops the threads and frees everything; NULL is allowed. */
void radm_runtime_destroy(radm_runtime *rt);

/* One frame: direct[N * 3] in patch order (R, G, B per patch, the D of the
 * file's feed: see radm_direct_light) to radiosity[N * 3] in patch order.
 * direct and radiosity must not overlap. No allocation; blocks until done. */
void radm_runtime_solve(radm_runtime *rt, const float *direct, float *radiosity);

/* Only the transfer part: out[N * 3] = T x in patch order (zero for patches
 * outside the matrix): the indirect light, for engines that add D and E
 * themselves. */
void radm_runtime_transfer(radm_runtime *rt, const float *direct, float *out);

/* The indirect irradiance per patch, out[N * 3]: what T x is the albedo
 * times, to multiply by a surface's own (textured) albedo. Read straight from
 * the matrix for an irradiance-form file (META transfer 1); an exitance-form
 * file's T x is divided by the patch albedo (0 where that is below 1e-4). */
void radm_runtime_irradiance(radm_runtime *rt, const float *direct, float *out);

/* The asset the runtime reads. */
const radm_asset *radm_runtime_asset(const radm_runtime *rt);

/* Worker threads in use (including the caller). */
uint32_t radm_runtime_threads(const radm_runtime *rt);

/* Memory a frame touches: the runtime's own heap (tables, vectors, pool)
 * plus the asset bytes it reads each frame (present BC1 tiles, sparse
 * arrays, permutation). */
size_t radm_runtime_memory_bytes(const radm_runtime *rt);

/* ---- direct light ---------------------------------------------------------- */

/* KHR_lights_punctual light types. */
typedef enum radm_light_type {
    RADM_LIGHT_INVALID = 0,
    RADM_LIGHT_DIRECTIONAL = 1,
    RADM_LIGHT_POINT = 2,
    RADM_LIGHT_SPOT = 3,
    RADM_LIGHT_MAX_ENUM
} radm_light_type;

/* One punctual light in world space (metres), as KHR_lights_punctual
 * defines it: colour * intensity is the illuminance (lux) of a directional
 * light on a surface facing it, or the luminous intensity (candela) of a
 * point or spot light, so irradiance = colour * intensity * cos / d^2. */
typedef struct radm_light {
    radm_light_type type;
    float position[3];   /* point, spot */
    float direction[3];  /* directional, spot: where the light travels (need not be unit) */
    float color[3];      /* linear RGB, times intensity */
    float intensity;
    float range;         /* point, spot: > 0 windows the falloff to 0 at range; 0 = infinite */
    float inner_cone;    /* spot: radians, 0 <= inner < outer <= pi/2 */
    float outer_cone;
} radm_light;

/* Flags of radm_direct_light. */
#define RADM_DIRECT_NO_SHADOWS 1u  /* skip the visibility march */
#define RADM_DIRECT_NO_EMISSIVE 2u /* leave out the light of emissive patches */

/* Computes the D that radm_runtime_solve expects for the file's feed, per
 * patch (direct[N * 3], patch order):
 *   RADM_FEED_DIRECT:   D = albedo * (sum of the lights' irradiance
 *                        + sum over emitter columns of F[p][e] * E[e]);
 *                        patches outside the matrix have no emitter column
 *                        entries and get the lights' part only;
 *   RADM_FEED_EMISSION: D = E + albedo * (sum of the lights' irradiance).
 * Each light is evaluated at the patch's face centre with its outward normal;
 * shadows come from a 3-D DDA march through the voxel grid from the face
 * (starting in the voxel in front of it) toward the light, a voxel being
 * opaque when some patch lies on it. The KHR range window is
 * clamp(1 - (d/range)^4, 0, 1)^2 and the spot cone the KHR smooth one.
 * Returns RADM_ERROR_INVALID_ARGUMENT for a light with a bad type or non-finite
 * or negative values, and RADM_ERROR_UNSUPPORTED for a feed-direct file with
 * emissive patches but no emitter columns (unless RADM_DIRECT_NO_EMISSIVE). */
radm_result radm_direct_light(const radm_runtime *rt, const radm_light *lights,
                              uint32_t light_count, uint32_t flags, float *direct,
                              radm_error *err);

/* 1 when the segment from point a to point b (metres) crosses no opaque
 * voxel other than the voxels containing a and b (the march radm_direct_light
 * uses; exposed for tests and renderers). */
int radm_runtime_visible(const radm_runtime *rt, const float a[3], const float b[3]);

#ifdef __cplusplus
}
#endif
#endif
