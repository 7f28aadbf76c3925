/* radm/runtime_gl.h: the OpenGL 3.3 core runtime. The dense part of the
 * transfer lives in the GPU as BC1 compressed textures (one per present
 * tile, uploaded straight from the asset's bytes: never decompressed on the
 * CPU); the texture units decode it each frame.
 *
 *     radm_gl *gl;
 *     radm_gl_create(&asset, my_get_proc, my_user, &gl, &err); // context current
 *     // each frame: fill a GL buffer with N * 3 float32 (patch order), then
 *     uint32_t tex;
 *     radm_gl_solve(gl, direct_buffer, &tex, &err);
 *     // tex: GL_RGBA32F, patch p at texel (p % width, p / width), rgb = B
 *
 * The library links no GL library: every GL function comes from the
 * get_proc callback the engine passes (eglGetProcAddress, glfwGetProcAddress,
 * SDL_GL_GetProcAddress, ...), and GL names are plain uint32_t here so this
 * header needs no GL header. Every call needs the creating context current.
 *
 * A frame is draws of a full-viewport triangle into float targets:
 * (1) gather the direct light into storage order (the permutation folded in
 * through a buffer texture), (2) one pass over the matrix: per storage row,
 * P fragments (P = tile_size / 16, 1..16) each looping over 1/P of the
 * columns of every present tile of its tile row (texelFetch on the BC1
 * texture, code = round(v * 255), log decode through a 256-entry float
 * texture), up to 14 tiles per draw, additive blending across the draws of
 * one tile row, (3) per patch: the P partial sums, the sparse row gathered from
 * buffer textures, the feed (B = E + D + T x or D + T x) and the scatter back
 * to patch order (with the irradiance per patch beside it), (4) the irradiance
 * volume, one draw per z slice of the voxel grid into six 3-D textures (see
 * "sampling at a point" below). Passes 1-3 compute what radm_runtime_solve computes (radm/runtime.h)
 * to float rounding, given a GPU whose BC1 decoder follows the file's rule.
 *
 * Misuse: a NULL handle or pointer is RADM_ERROR_INVALID_ARGUMENT in every
 * build (getters return 0). Contexts: radm_gl_create remembers the context
 * current when it runs (eglGetCurrentContext or glXGetCurrentContext through
 * get_proc); any later call with none or another current is
 * RADM_ERROR_STATE and calls no other GL, and radm_gl_destroy then deletes no
 * GL object. The library reads no environment variables.
 *
 * GL state: every entry point saves the state it could see or change and
 * puts it back on return (docs/ENGINE.md, "GL state": framebuffers,
 * viewport, program, vertex array, active unit, clear colour, buffer
 * bindings, every pixel-store parameter, the enables, polygon mode, colour
 * mask, blend functions, and on units 0..15 the 2-D, 3-D and buffer texture
 * bindings and sampler objects), so an engine's ambient state changes
 * neither the result nor, afterwards, itself. */
#ifndef RADM_RUNTIME_GL_H
#define RADM_RUNTIME_GL_H

#include "radm/export.h"

#include <stddef.h>
#include <stdint.h>

#include "radm/bc1.h"
#include "radm/container.h"
#include "radm/result.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Returns the address of GL function `name` (NULL when missing). */
typedef void *(*radm_gl_get_proc)(void *user, const char *name);

typedef struct radm_gl radm_gl;

/* Loads the GL functions it needs through get_proc, checks the context
 * (GL >= 3.3; BC1 through GL_EXT_texture_compression_s3tc or
 * GL_COMPRESSED_RGB_S3TC_DXT1_EXT in GL_COMPRESSED_TEXTURE_FORMATS;
 * GL_MAX_TEXTURE_SIZE >= the tile size and the target sizes;
 * GL_MAX_TEXTURE_BUFFER_SIZE >= the sparse part; 16 texture units), and only
 * then uploads: each present tile with glCompressedTexImage2D(
 * GL_COMPRESSED_RGB_S3TC_DXT1_EXT) from the asset's memory, the permutation,
 * emission and sparse part into buffer textures, the log tables, and builds
 * the shaders. Missing functions or limits fail with RADM_ERROR_GL and a
 * message naming what is missing, before anything is uploaded. The asset
 * must outlive the call only (GL keeps its own copies); it must be one
 * radm_parse accepted. Clears pending GL errors first so that it can tell
 * its own. */
RADM_API radm_result radm_gl_create(const radm_asset *asset, radm_gl_get_proc get_proc, void *user, radm_gl **out,
                                    radm_error *err);
/* radm_gl_create with every host allocation (the handle, its tables, the
 * read-back and staging buffers) from allocator (NULL: malloc; both
 * callbacks or neither, else RADM_ERROR_INVALID_ARGUMENT): with
 * radm_file_load_with, radm_runtime_options.allocator and
 * radm_direct_create, one allocator serves the whole runtime. */
RADM_API radm_result radm_gl_create_with(const radm_asset *asset, radm_gl_get_proc get_proc, void *user,
                                         const radm_allocator *allocator, radm_gl **out, radm_error *err);

/* radm_parse(data, size, asset) then radm_gl_create: a damaged file is
 * refused before any GL call (get_proc is not even called). *asset is the
 * caller's storage for the parsed views. */
RADM_API radm_result radm_gl_load_memory(const void *data, size_t size, radm_asset *asset, radm_gl_get_proc get_proc,
                                         void *user, radm_gl **out, radm_error *err);

/* Deletes every GL object it made; NULL is allowed. */
RADM_API void radm_gl_destroy(radm_gl *gl);

/* One frame. direct_buffer: a GL buffer object holding at least N * 3
 * float32 (R, G, B per patch, patch order: the D of the file's feed, as
 * radm_direct_light computes), or 0 for the runtime's own buffer filled by
 * radm_gl_set_direct. Writes the radiosity into the output texture
 * (*out_texture, may be NULL). Returns RADM_ERROR_GL when the buffer is too
 * small or GL reports an error, RADM_ERROR_STATE when direct_buffer is 0 and
 * radm_gl_set_direct was never called (the runtime's buffer holds nothing). */
RADM_API radm_result radm_gl_solve(radm_gl *gl, uint32_t direct_buffer, uint32_t *out_texture, radm_error *err);

/* Uploads direct[N * 3] (patch order) into the runtime's own direct buffer,
 * after checking it: a value that is not finite is refused
 * (RADM_ERROR_INVALID_ARGUMENT, naming the first such patch and channel) and
 * nothing is uploaded. A buffer the engine fills itself and passes to
 * radm_gl_solve is not read back to check (that would stall the GPU): its
 * non-finite values spread through the frame. */
RADM_API radm_result radm_gl_set_direct(radm_gl *gl, const float *direct, radm_error *err);

/* The runtime's own direct buffer (GL buffer name). */
RADM_API uint32_t radm_gl_direct_buffer(const radm_gl *gl);

/* The output texture (GL_RGBA32F, width x height texels): patch p's
 * radiosity is texel (p % width, p / width), rgb; alpha is 1. */
RADM_API uint32_t radm_gl_output_texture(const radm_gl *gl);
RADM_API void radm_gl_output_size(const radm_gl *gl, uint32_t *width, uint32_t *height);

/* Reads the output texture back (glReadPixels) into radiosity[N * 3]: a
 * helper for tests and tools, not for a frame loop (it stalls the GPU). */
RADM_API radm_result radm_gl_read_radiosity(radm_gl *gl, float *radiosity, radm_error *err);

/* GPU memory held: the compressed image sizes of the tile textures as GL
 * reports them (GL_TEXTURE_COMPRESSED_IMAGE_SIZE), plus the buffers and
 * float textures. */
RADM_API size_t radm_gl_memory_bytes(const radm_gl *gl);

/* The compressed bytes of the tile textures alone (as GL reports them). */
RADM_API size_t radm_gl_dense_bytes(const radm_gl *gl);

/* The GL texture of tile (tile_x, tile_y), 0 for an absent tile (tests). */
RADM_API uint32_t radm_gl_tile_texture(const radm_gl *gl, uint32_t tile_x, uint32_t tile_y);

/* ---- sampling at a point: the irradiance volume ---------------------------------
 *
 * Besides the per-patch output texture, every radm_gl_solve also fills the
 * irradiance volume a shader samples at any world position and normal with
 * radm_indirect() (radm_indirect.glsl, installed beside this header; its
 * source is also radm_gl_indirect_glsl()): six GL_RGBA16F 3-D textures, one
 * per face direction (+x -x +y -y +z -z), a texel per voxel holding the
 * area-weighted mean indirect irradiance of the patches on that face times
 * their coverage (1 where there are any, 0 where not) in rgb and the
 * coverage in a (with the ring of radm/runtime.h: a face without patches
 * beside faces of its direction that have some takes their mean).
 * radm_volume (radm/runtime.h) holds the same on the CPU, from the same face
 * lists, and samples it the same way. A grid past the GL's GL_MAX_3D_TEXTURE_SIZE or
 * texture buffer size has no volume (the texture names are 0). */

/* The volume texture of one face direction (RADM_AXIS_*), 0 when none. */
RADM_API uint32_t radm_gl_volume_texture(const radm_gl *gl, uint32_t axis);

/* Binds the six volume textures to texture units first_unit .. first_unit +
 * 5 (GL_TEXTURE_3D) and sets radm_indirect.glsl's uniforms in program (the
 * current program and active unit are restored). Call it after each
 * radm_gl_solve and before drawing with program. RADM_ERROR_UNSUPPORTED
 * without a volume, RADM_ERROR_INVALID_ARGUMENT for units past the GL's. */
RADM_API radm_result radm_gl_volume_bind(radm_gl *gl, uint32_t program, uint32_t first_unit, radm_error *err);

/* Whether radm_gl_solve fills the volume (the default: 1). An engine that
 * never samples it turns it off and saves its pass (docs/BENCHMARKS.md
 * times it); the textures then keep what the last filling solve left. */
RADM_API void radm_gl_volume_enable(radm_gl *gl, int enabled);

/* radm_indirect() of radm_indirect.glsl, the same shader text, evaluated on
 * the GPU at count points (position[count * 3] in metres, normal[count * 3])
 * into out[count * 3]: what a fragment shader including it computes there.
 * A helper for tools and tests (`radm render --backend gl` shades its pixels
 * with it), not for a frame loop: it uploads the points and reads the
 * results back, which stalls the GPU. The state it touches is restored as
 * radm_gl_solve restores it. RADM_ERROR_UNSUPPORTED without a volume. */
RADM_API radm_result radm_gl_volume_sample_points(radm_gl *gl, const float *position, const float *normal, size_t count,
                                                  float *out, radm_error *err);

/* The text of radm_indirect.glsl, for engines that build shaders from
 * strings (static storage). */
RADM_API const char *radm_gl_indirect_glsl(void);

/* ---- the driver's BC1 decoding rule --------------------------------------------
 *
 * BC1 leaves the interpolated palette entries' rounding to the hardware, and
 * the file's dense codes were encoded for one rule (META bc1_decoder). At
 * create the runtime decodes a probe texture of 64 blocks (3072 channel
 * values: both modes, the extremes, equal endpoints) on the context and
 * compares it with each rule radm/bc1.h knows. When the driver's rule is
 * the file's, the tiles are BC1 textures decoded by the texture units. When
 * it is not (or the driver follows none of the four), the tiles are uploaded
 * as their raw 8-byte blocks (RG32UI, one texel per block: the same bytes)
 * and the matrix pass decodes them by the file's rule in the shader, so the
 * frame is the file's values on every GPU (the CPU runtime's to float
 * rounding) at a cost in the matrix pass (docs/BENCHMARKS.md);
 * radm_gl_decodes_in_shader says which path create took. */

/* 1 when the tiles are decoded in the shader (the driver's rule is not the
 * file's), 0 when by the texture units. */
RADM_API int radm_gl_decodes_in_shader(const radm_gl *gl);

/* The rule the driver follows (RADM_BC1_DECODER_D3D10 .. MESA; the file's
 * when several fit), or RADM_BC1_DECODER_INVALID when it follows none of them
 * or the probe could not run. */
RADM_API radm_bc1_decoder radm_gl_driver_rule(const radm_gl *gl);

/* 1 when the driver decodes BC1 by the file's rule, else 0. */
RADM_API int radm_gl_rule_matches(const radm_gl *gl);

/* The probe's detail: mismatches[r] = the channel values the driver decodes
 * otherwise than rule r (index 1..4; 0 unused); returns the values compared
 * (0 when the probe did not run). */
RADM_API uint32_t radm_gl_rule_probe(const radm_gl *gl, uint32_t mismatches[RADM_BC1_DECODER_MAX_ENUM]);

/* GL_RENDERER and GL_VERSION of the context it was created on. */
RADM_API const char *radm_gl_renderer(const radm_gl *gl);
RADM_API const char *radm_gl_version(const radm_gl *gl);

#ifdef __cplusplus
}
#endif
#endif
