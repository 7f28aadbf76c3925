/* engine.c: what an engine does with a baked .radm, headless, in one file.
 *
 *     cc examples/engine/engine.c $(pkg-config --cflags --libs radm-runtime-gl radm-runtime egl) -o engine
 *     ./engine scene.radm [frames]
 *
 * It maps and parses the file, makes an OpenGL 3.3 core context through EGL
 * (no window: Mesa's surfaceless platform, or a pbuffer), creates the GL
 * runtime (the dense transfer uploaded as BC1 textures) and the direct-light
 * helper from the asset alone, then moves a point light through the scene
 * for `frames` frames (default 300): each frame the direct light per patch on
 * the CPU, uploaded, and one GL solve; the per-patch radiosity is then a
 * GL_RGBA32F texture a shader samples (radm_gl_output_texture). Every 50th
 * frame it reads the texture back and checks it against the CPU runtime on
 * the same direct light: within 0.1% RMS when the driver decodes BC1 by the
 * file's rule, within 2% when it does not (the runtime's probe says which).
 * Exit 0 when every check holds. docs/ENGINE.md walks through it. */
#define _POSIX_C_SOURCE 200809L /* clock_gettime under strict C11 */
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <radm/bc1.h>
#include <radm/container.h>
#include <radm/runtime.h>
#include <radm/runtime_gl.h>
#include <radm/version.h>

/* eglGetProcAddress in the runtime's loader shape (a function pointer to an
 * object pointer, through a union: strict C has no cast between them). */
static void *get_proc(void *user, const char *name)
{
    (void)user;
    union {
        __eglMustCastToProperFunctionPointerType fn;
        void *ptr;
    } u;
    u.fn = eglGetProcAddress(name);
    return u.ptr;
}

static double now_ms(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec * 1e3 + (double)t.tv_nsec * 1e-6;
}

/* The engine's own GL context (radm never makes one). */
typedef struct context {
    EGLDisplay display;
    EGLContext context;
    EGLSurface surface;
} context;

/* A GL 3.3 core context, current on this thread: Mesa's surfaceless
 * platform where it exists, else the default display with a pbuffer. */
static int make_context(context *out)
{
    EGLDisplay d = EGL_NO_DISPLAY;
    int pbuffer = 1;
    PFNEGLGETPLATFORMDISPLAYEXTPROC platform_display =
        (PFNEGLGETPLATFORMDISPLAYEXTPROC)eglGetProcAddress("eglGetPlatformDisplayEXT");
    const char *ext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (platform_display && ext && strstr(ext, "EGL_MESA_platform_surfaceless")) {
        d = platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, NULL);
        pbuffer = 0;
    }
    if (d == EGL_NO_DISPLAY) {
        d = eglGetDisplay(EGL_DEFAULT_DISPLAY);
        pbuffer = 1;
    }
    EGLint major, minor, count = 0;
    EGLConfig config;
    const EGLint config_attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE,
                                     pbuffer ? EGL_PBUFFER_BIT : 0, EGL_NONE};
    const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 3,
                                      EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                      EGL_NONE};
    if (d == EGL_NO_DISPLAY || !eglInitialize(d, &major, &minor) || !eglBindAPI(EGL_OPENGL_API) ||
        !eglChooseConfig(d, config_attribs, &config, 1, &count) || count < 1)
        return 0;
    EGLContext c = eglCreateContext(d, config, EGL_NO_CONTEXT, context_attribs);
    EGLSurface s = EGL_NO_SURFACE;
    if (pbuffer) {
        const EGLint pb[] = {EGL_WIDTH, 16, EGL_HEIGHT, 16, EGL_NONE};
        s = eglCreatePbufferSurface(d, config, pb);
    }
    out->display = d;
    out->context = c;
    out->surface = s;
    return c != EGL_NO_CONTEXT && eglMakeCurrent(d, s, s, c);
}

static void release_context(context *c)
{
    eglMakeCurrent(c->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (c->surface != EGL_NO_SURFACE) eglDestroySurface(c->display, c->surface);
    if (c->context != EGL_NO_CONTEXT) eglDestroyContext(c->display, c->context);
    /* no eglTerminate: Mesa unloads its driver there and leaves a few
     * allocations behind (leak checkers report them); the display lives to
     * the process's end */
}

static int fail(const char *what, const radm_error *err)
{
    char line[1024];
    radm_error_format(err, line, sizeof line);
    fprintf(stderr, "engine: %s: %s\n", what, line);
    return 1;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: engine SCENE.radm [frames]\n");
        return 2;
    }
    const int frames = argc > 2 ? atoi(argv[2]) : 300;
    /* The headers this was built with and the library it runs with. */
    if (radm_version_number() >> 8 != RADM_VERSION_NUMBER >> 8) {
        fprintf(stderr, "engine: built with radm %s headers, running libradm %s\n", RADM_VERSION_STRING, radm_version());
        return 1;
    }
    /* The file: mapped, parsed in place (the views point into the mapping,
     * which must outlive everything made from the asset). */
    radm_error err = {0};
    radm_file_bytes bytes;
    radm_asset asset;
    if (radm_file_map(argv[1], &bytes, &err) != RADM_OK) return fail("map", &err);
    if (radm_parse(bytes.data, bytes.size, &asset, &err) != RADM_OK) return fail(argv[1], &err);
    const uint32_t n = asset.meta.patch_count;
    context ctx = {EGL_NO_DISPLAY, EGL_NO_CONTEXT, EGL_NO_SURFACE};
    if (!make_context(&ctx)) {
        fprintf(stderr, "engine: no OpenGL 3.3 core context through EGL\n");
        return 1;
    }
    /* The GL runtime (uploads happen here, once) and the direct-light
     * helper (the asset alone: no CPU runtime, no thread pool). */
    radm_gl *gl = NULL;
    radm_direct *dl = NULL;
    if (radm_gl_create(&asset, get_proc, NULL, &gl, &err) != RADM_OK) return fail("GL runtime", &err);
    if (radm_direct_create(&asset, NULL, &dl, &err) != RADM_OK) return fail("direct light", &err);
    const int same_rule = radm_gl_rule_matches(gl);
    printf("engine: %s, %u patches; GL %s on %s; BC1 rule: file %s, driver %s\n", argv[1], n, radm_gl_version(gl),
           radm_gl_renderer(gl), radm_bc1_decoder_name((int)asset.meta.bc1_decoder),
           radm_gl_driver_rule(gl) ? radm_bc1_decoder_name((int)radm_gl_driver_rule(gl)) : "unknown");
    /* The CPU runtime, only to check the GL frames here. */
    radm_runtime *cpu = NULL;
    if (radm_runtime_create(&asset, NULL, &cpu, &err) != RADM_OK) return fail("CPU runtime", &err);

    float *direct = malloc(sizeof(float) * 3 * n), *gpu = malloc(sizeof(float) * 3 * n),
          *ref = malloc(sizeof(float) * 3 * n);
    if (!direct || !gpu || !ref) {
        fprintf(stderr, "engine: out of memory\n");
        return 1;
    }
    /* The light's path: back and forth along x through the middle of the
     * voxel grid, at 80% of its height. */
    const radm_meta *m = &asset.meta;
    float lo[3], ext[3];
    for (int k = 0; k < 3; k++) {
        lo[k] = m->grid_origin[k];
        ext[k] = (float)m->grid_dims[k] * m->voxel_size;
    }
    radm_light light = {.type = RADM_LIGHT_POINT, .color = {1.0f, 0.9f, 0.8f}};
    light.intensity = 4.0f * (ext[0] * ext[0] + ext[1] * ext[1] + ext[2] * ext[2]);
    uint32_t flags = 0;
    double gl_ms = 0.0, direct_ms = 0.0;
    int checks = 0, bad = 0;
    for (int f = 0; f < frames; f++) {
        float t = (float)(f % 100) / 50.0f;
        t = t > 1.0f ? 2.0f - t : t;
        light.position[0] = lo[0] + ext[0] * (0.25f + 0.5f * t);
        light.position[1] = lo[1] + ext[1] * 0.8f;
        light.position[2] = lo[2] + ext[2] * 0.5f;
        double t0 = now_ms();
        radm_result r = radm_direct_compute(dl, &light, 1, flags, direct, &err);
        if (r == RADM_ERROR_UNSUPPORTED && flags == 0) {
            /* emissive patches but no emitter columns: light from the lamp alone */
            flags = RADM_DIRECT_NO_EMISSIVE;
            memset(&err, 0, sizeof err);
            r = radm_direct_compute(dl, &light, 1, flags, direct, &err);
        }
        if (r != RADM_OK) return fail("direct light", &err);
        double t1 = now_ms();
        if (radm_gl_set_direct(gl, direct, &err) != RADM_OK || radm_gl_solve(gl, 0, NULL, &err) != RADM_OK)
            return fail("GL frame", &err);
        double t2 = now_ms();
        direct_ms += t1 - t0;
        gl_ms += t2 - t1;
        if (f % 50 == 49 || f == frames - 1) {
            /* the check: read back (a stall no real frame loop has) */
            if (radm_gl_read_radiosity(gl, gpu, &err) != RADM_OK) return fail("read back", &err);
            if (radm_runtime_solve(cpu, direct, ref, &err) != RADM_OK) return fail("CPU frame", &err);
            double e2 = 0.0, r2 = 0.0;
            for (size_t i = 0; i < (size_t)n * 3; i++) {
                const double d = (double)gpu[i] - ref[i];
                e2 += d * d;
                r2 += (double)ref[i] * ref[i];
            }
            const double tol = same_rule ? 1e-3 : 2e-2; /* relative RMS */
            const int ok = e2 <= tol * tol * r2;
            checks++;
            bad += !ok;
            printf("engine: frame %d: GL vs CPU relative RMS^2 %.3g (limit %.3g) %s\n", f + 1, r2 > 0 ? e2 / r2 : 0.0,
                   tol * tol, ok ? "ok" : "FAIL");
        }
    }
    printf("engine: %d frames, per frame: direct light %.3f ms (CPU), GL upload + solve %.3f ms (%s); %d checks, %d failed\n",
           frames, direct_ms / frames, gl_ms / frames, radm_gl_renderer(gl), checks, bad);
    free(direct);
    free(gpu);
    free(ref);
    radm_runtime_destroy(cpu);
    radm_direct_destroy(dl);
    radm_gl_destroy(gl); /* with its context still current: it deletes GL objects */
    release_context(&ctx);
    radm_file_unmap(&bytes);
    return bad || checks == 0 ? 1 : 0;
}
