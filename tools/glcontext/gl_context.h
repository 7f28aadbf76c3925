/* gl_context.h: a headless OpenGL 3.3+ core context through EGL, for the
 * tools and the tests (the runtime library itself never creates contexts:
 * the engine owns its context and passes radm_gl_context_get_proc).
 *
 * Platforms tried, in order (or only the one named by the environment
 * variable RADM_EGL_PLATFORM = surfaceless | device | default):
 *   1. EGL_PLATFORM_SURFACELESS_MESA through eglGetPlatformDisplayEXT
 *      (Mesa: llvmpipe on a machine without a GPU);
 *   2. EGL_PLATFORM_DEVICE_EXT on the first device (a real GPU, headless);
 *   3. eglGetDisplay(EGL_DEFAULT_DISPLAY) with a 16x16 pbuffer.
 * The context is made current on the calling thread. */
#ifndef RADM_GL_CONTEXT_H
#define RADM_GL_CONTEXT_H

#include "radm/result.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct radm_gl_context radm_gl_context;

/* Creates a GL >= 3.3 core context and makes it current. Fills err
 * (RADM_ERROR_GL, where = "EGL") with what failed on every platform tried. */
radm_result radm_gl_context_create(radm_gl_context **out, radm_error *err);

/* Releases the context made by radm_gl_context_create (the EGL display stays
 * initialised for the process: see gl_context.c); NULL is allowed. */
void radm_gl_context_destroy(radm_gl_context *ctx);

/* Makes ctx current on the calling thread (NULL: none). 0, or -1 when EGL
 * refuses. */
int radm_gl_context_make_current(radm_gl_context *ctx);

/* eglGetProcAddress in the shape radm_gl_create() takes (user is ignored). */
void *radm_gl_context_get_proc(void *user, const char *name);

/* "surfaceless", "device" or "default": the platform that worked. */
const char *radm_gl_context_platform(const radm_gl_context *ctx);

#ifdef __cplusplus
}
#endif
#endif
