/* gl_context.c: headless EGL context (see gl_context.h). */
#include "gl_context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

struct radm_gl_context {
    EGLDisplay display;
    EGLContext context;
    EGLSurface surface;
    const char *platform;
};

static int has_extension(const char *list, const char *name)
{
    size_t n = strlen(name);
    while (list && *list) {
        const char *end = strchr(list, ' ');
        size_t len = end ? (size_t)(end - list) : strlen(list);
        if (len == n && memcmp(list, name, n) == 0) return 1;
        if (!end) break;
        list = end + 1;
    }
    return 0;
}

/* A display of the named platform, or EGL_NO_DISPLAY. */
static EGLDisplay open_display(const char *platform)
{
    const char *client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    PFNEGLGETPLATFORMDISPLAYEXTPROC get_platform_display =
        (PFNEGLGETPLATFORMDISPLAYEXTPROC)eglGetProcAddress("eglGetPlatformDisplayEXT");
    if (strcmp(platform, "default") == 0) return eglGetDisplay(EGL_DEFAULT_DISPLAY);
    if (!get_platform_display) return EGL_NO_DISPLAY;
    if (strcmp(platform, "surfaceless") == 0) {
        if (!has_extension(client, "EGL_MESA_platform_surfaceless")) return EGL_NO_DISPLAY;
        return get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, NULL);
    }
    if (strcmp(platform, "device") == 0) {
        PFNEGLQUERYDEVICESEXTPROC query_devices = (PFNEGLQUERYDEVICESEXTPROC)eglGetProcAddress("eglQueryDevicesEXT");
        EGLDeviceEXT devices[16];
        EGLint count = 0;
        if (!has_extension(client, "EGL_EXT_platform_device") || !query_devices) return EGL_NO_DISPLAY;
        if (!query_devices(16, devices, &count) || count < 1) return EGL_NO_DISPLAY;
        /* The first device that gives a display: on a GPU machine that is the
         * GPU (Mesa lists its software device last). */
        for (EGLint i = 0; i < count; i++) {
            EGLDisplay d = get_platform_display(EGL_PLATFORM_DEVICE_EXT, devices[i], NULL);
            if (d != EGL_NO_DISPLAY) return d;
        }
    }
    return EGL_NO_DISPLAY;
}

/* Tries one platform; returns 1 and fills ctx on success. */
static int try_platform(radm_gl_context *ctx, const char *platform, char *why, size_t why_size)
{
    EGLint major = 0, minor = 0, count = 0;
    EGLConfig config;
    int pbuffer = strcmp(platform, "default") == 0;
    EGLDisplay d = open_display(platform);
    if (d == EGL_NO_DISPLAY) {
        snprintf(why, why_size, "%s: no display", platform);
        return 0;
    }
    if (!eglInitialize(d, &major, &minor)) {
        snprintf(why, why_size, "%s: eglInitialize failed (0x%x)", platform, (unsigned)eglGetError());
        return 0;
    }
    const char *dext = eglQueryString(d, EGL_EXTENSIONS);
    if (!pbuffer && !has_extension(dext, "EGL_KHR_surfaceless_context")) pbuffer = 1;
    const EGLint config_attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE,
                                     pbuffer ? EGL_PBUFFER_BIT : 0, EGL_NONE};
    if (!eglBindAPI(EGL_OPENGL_API) || !eglChooseConfig(d, config_attribs, &config, 1, &count) || count < 1) {
        snprintf(why, why_size, "%s: no OpenGL config", platform);
        eglTerminate(d);
        return 0;
    }
    const EGLint context_attribs[] = {
        EGL_CONTEXT_MAJOR_VERSION,           3,       EGL_CONTEXT_MINOR_VERSION, 3, EGL_CONTEXT_OPENGL_PROFILE_MASK,
        EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    EGLContext c = eglCreateContext(d, config, EGL_NO_CONTEXT, context_attribs);
    if (c == EGL_NO_CONTEXT) {
        snprintf(why, why_size, "%s: no OpenGL 3.3 core context (0x%x)", platform, (unsigned)eglGetError());
        eglTerminate(d);
        return 0;
    }
    EGLSurface s = EGL_NO_SURFACE;
    if (pbuffer) {
        const EGLint pb_attribs[] = {EGL_WIDTH, 16, EGL_HEIGHT, 16, EGL_NONE};
        s = eglCreatePbufferSurface(d, config, pb_attribs);
        if (s == EGL_NO_SURFACE) {
            snprintf(why, why_size, "%s: no pbuffer", platform);
            eglDestroyContext(d, c);
            eglTerminate(d);
            return 0;
        }
    }
    if (!eglMakeCurrent(d, s, s, c)) {
        snprintf(why, why_size, "%s: eglMakeCurrent failed (0x%x)", platform, (unsigned)eglGetError());
        if (s != EGL_NO_SURFACE) eglDestroySurface(d, s);
        eglDestroyContext(d, c);
        eglTerminate(d);
        return 0;
    }
    ctx->display = d;
    ctx->context = c;
    ctx->surface = s;
    ctx->platform = strcmp(platform, "surfaceless") == 0 ? "surfaceless"
                    : strcmp(platform, "device") == 0    ? "device"
                                                         : "default";
    return 1;
}

radm_result radm_gl_context_create(radm_gl_context **out, radm_error *err)
{
    static const char *const order[] = {"surfaceless", "device", "default"};
    char why[3][96] = {{0}};
    const char *only = getenv("RADM_EGL_PLATFORM");
    *out = NULL;
    radm_gl_context *ctx = calloc(1, sizeof *ctx);
    if (!ctx) return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "EGL", UINT64_MAX, "out of memory");
    for (int i = 0; i < 3; i++) {
        if (only && *only && strcmp(only, order[i]) != 0) {
            snprintf(why[i], sizeof why[i], "%s: skipped (RADM_EGL_PLATFORM=%s)", order[i], only);
            continue;
        }
        if (try_platform(ctx, order[i], why[i], sizeof why[i])) {
            *out = ctx;
            return RADM_OK;
        }
    }
    free(ctx);
    return radm_error_set(err, RADM_ERROR_GL, "", "EGL", UINT64_MAX, "no headless OpenGL 3.3 core context: %s; %s; %s",
                          why[0], why[1], why[2]);
}

int radm_gl_context_make_current(radm_gl_context *ctx)
{
    if (!ctx) {
        EGLDisplay d = eglGetCurrentDisplay();
        return d == EGL_NO_DISPLAY || eglMakeCurrent(d, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT) ? 0 : -1;
    }
    return eglMakeCurrent(ctx->display, ctx->surface, ctx->surface, ctx->context) ? 0 : -1;
}

void radm_gl_context_destroy(radm_gl_context *ctx)
{
    if (!ctx) return;
    eglMakeCurrent(ctx->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (ctx->surface != EGL_NO_SURFACE) eglDestroySurface(ctx->display, ctx->surface);
    eglDestroyContext(ctx->display, ctx->context);
    /* No eglTerminate: an EGL display is process-wide (the next create gets
     * the same one back and eglInitialize is then a no-op), and Mesa's
     * terminate unloads the driver leaking its state, which LeakSanitizer
     * reports in every test run under ASan. */
    eglReleaseThread();
    free(ctx);
}

void *radm_gl_context_get_proc(void *user, const char *name)
{
    (void)user;
    /* Function pointer to object pointer: the conversion POSIX dlsym relies on. */
    union {
        __eglMustCastToProperFunctionPointerType fn;
        void *ptr;
    } u;
    u.fn = eglGetProcAddress(name);
    return u.ptr;
}

const char *radm_gl_context_platform(const radm_gl_context *ctx) { return ctx ? ctx->platform : ""; }
