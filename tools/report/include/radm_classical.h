/* radm_classical.h: the classical radiosity baseline the report times the
 * compressed transfer against (internal to the tools; not installed).
 *
 * Per colour channel c, with M_c = diag(albedo_c) F (F the float32 form
 * factors, n x n, row = receiver), a frame runs k Jacobi iterations
 *     B_0 = D,   B_{j+1} = D + diag(albedo) F B_j
 * so B_k = D + (M + M^2 + ... + M^k) D: exactly what a k-bounce transfer
 * gives (B = D + T D), one full pass over F per bounce. The patch emission
 * E is then added (the mission's way (b): D is the albedo times the direct
 * irradiance of every light, emitters included, and B = E + D + T D).
 *
 * CPU: OpenBLAS, one sgemm of F with the n x 3 matrix B_j per bounce (all
 * three channels in one pass). GL: F in a GL_R32F texture, one full-viewport
 * draw per bounce (one fragment per patch looping over its row), vectors in
 * RGBA32F textures; it needs a current GL >= 3.3 core context. */
#ifndef RADM_CLASSICAL_H
#define RADM_CLASSICAL_H

#include <stddef.h>
#include <stdint.h>
#include "radm/result.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct radm_classical radm_classical;

/* CPU solver over F (n x n float32, row-major; kept by pointer: it must
 * outlive the solver) and albedo (n x 3, copied). threads: OpenBLAS threads
 * (0: one per online processor). RADM_ERROR_INVALID_ARGUMENT for n == 0 or
 * NULL arrays, RADM_ERROR_OUT_OF_MEMORY. */
radm_result radm_classical_create(const float *F, uint32_t n, const float *albedo, uint32_t threads,
                                  radm_classical **out, radm_error *err);

/* One frame: direct (n x 3) and emission (n x 3, NULL: none) to radiosity
 * (n x 3) after `bounces` >= 0 Jacobi iterations (0: B = E + D). No
 * allocation. */
void radm_classical_solve(radm_classical *c, const float *direct, const float *emission, int bounces, float *radiosity);

/* Bytes a frame reads: F (4 n^2) plus the solver's vectors. */
size_t radm_classical_bytes(const radm_classical *c);

void radm_classical_destroy(radm_classical *c);

typedef struct radm_classical_gl radm_classical_gl;

/* GL solver: uploads F (n x n, R32F; n must fit GL_MAX_TEXTURE_SIZE) and the
 * albedo, builds the shader. Needs a current GL >= 3.3 core context.
 * RADM_ERROR_GL naming what failed (shader log, texture too large). */
radm_result radm_classical_gl_create(const float *F, uint32_t n, const float *albedo, radm_classical_gl **out,
                                     radm_error *err);

/* One frame on the GPU: uploads direct and emission (n x 3), runs `bounces`
 * (>= 1; less is taken as 1)
 * draws and waits for them (glFinish), so the call's wall time is the
 * frame's. The result stays in a texture; read it with
 * radm_classical_gl_read. */
radm_result radm_classical_gl_solve(radm_classical_gl *c, const float *direct, const float *emission, int bounces,
                                    radm_error *err);

/* Reads the last frame's radiosity back (n x 3). */
radm_result radm_classical_gl_read(radm_classical_gl *c, float *radiosity, radm_error *err);

/* GPU memory: F plus the vector textures. */
size_t radm_classical_gl_bytes(const radm_classical_gl *c);

void radm_classical_gl_destroy(radm_classical_gl *c);

#ifdef __cplusplus
}
#endif
#endif
