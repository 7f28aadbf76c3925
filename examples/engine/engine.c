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
 * the CPU, uploaded, and one GL solve, after which a shader samples the
 * indirect light at any surface point with radm_indirect(position, normal)
 * (the installed radm_indirect.glsl). Every 50th frame it draws that shader
 * at every patch's point and normal, reads it back and checks it against the
 * CPU runtime's irradiance volume on the same direct light (radm_volume),
 * and the per-patch radiosity against radm_runtime_solve: within 0.5% RMS
 * when the driver decodes BC1 by the file's rule, within 2% when it does not
 * (the runtime's probe says which). Exit 0 when every check holds.
 * docs/ENGINE.md walks through it. */
#define _POSIX_C_SOURCE 200809L /* clock_gettime under strict C11 */
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/glcorearb.h>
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

/* The GL functions this program calls itself (the runtime loads its own). */
#define GL_FUNCS(X)                                        \
    X(PFNGLCREATESHADERPROC, CreateShader)                 \
    X(PFNGLSHADERSOURCEPROC, ShaderSource)                 \
    X(PFNGLCOMPILESHADERPROC, CompileShader)               \
    X(PFNGLGETSHADERIVPROC, GetShaderiv)                   \
    X(PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog)         \
    X(PFNGLDELETESHADERPROC, DeleteShader)                 \
    X(PFNGLCREATEPROGRAMPROC, CreateProgram)               \
    X(PFNGLATTACHSHADERPROC, AttachShader)                 \
    X(PFNGLLINKPROGRAMPROC, LinkProgram)                   \
    X(PFNGLGETPROGRAMIVPROC, GetProgramiv)                 \
    X(PFNGLUSEPROGRAMPROC, UseProgram)                     \
    X(PFNGLDELETEPROGRAMPROC, DeleteProgram)               \
    X(PFNGLGETUNIFORMLOCATIONPROC, GetUniformLocation)     \
    X(PFNGLUNIFORM1IPROC, Uniform1i)                       \
    X(PFNGLGENTEXTURESPROC, GenTextures)                   \
    X(PFNGLDELETETEXTURESPROC, DeleteTextures)             \
    X(PFNGLBINDTEXTUREPROC, BindTexture)                   \
    X(PFNGLTEXPARAMETERIPROC, TexParameteri)               \
    X(PFNGLTEXIMAGE2DPROC, TexImage2D)                     \
    X(PFNGLACTIVETEXTUREPROC, ActiveTexture)               \
    X(PFNGLGENFRAMEBUFFERSPROC, GenFramebuffers)           \
    X(PFNGLDELETEFRAMEBUFFERSPROC, DeleteFramebuffers)     \
    X(PFNGLBINDFRAMEBUFFERPROC, BindFramebuffer)           \
    X(PFNGLFRAMEBUFFERTEXTURE2DPROC, FramebufferTexture2D) \
    X(PFNGLGENVERTEXARRAYSPROC, GenVertexArrays)           \
    X(PFNGLDELETEVERTEXARRAYSPROC, DeleteVertexArrays)     \
    X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray)           \
    X(PFNGLVIEWPORTPROC, Viewport)                         \
    X(PFNGLDRAWARRAYSPROC, DrawArrays)                     \
    X(PFNGLREADPIXELSPROC, ReadPixels)
#define GL_FIELD(type, name) type name;
static struct {
    GL_FUNCS(GL_FIELD)
} g;
#define GL_LOAD(type, name)                    \
    {                                          \
        void *p_ = get_proc(NULL, "gl" #name); \
        if (!p_) return 0;                     \
        memcpy(&g.name, &p_, sizeof p_);       \
    }

static int load_gl(void)
{
    GL_FUNCS(GL_LOAD)
    return 1;
}

/* The engine's shader, reduced to what the check needs: for each texel of
 * the query textures, a surface point and its normal, the indirect
 * irradiance there by radm_indirect(). A real one shades pixels with
 * albedo * radm_indirect(world_position, world_normal). */
static const char vs_src[] =
    "#version 330 core\n"
    "void main() {\n"
    "    vec2 p = vec2(gl_VertexID == 1 ? 3.0 : -1.0, gl_VertexID == 2 ? 3.0 : -1.0);\n"
    "    gl_Position = vec4(p, 0.0, 1.0);\n"
    "}\n";
static const char fs_main[] =
    "uniform sampler2D q_pos;\n"
    "uniform sampler2D q_nrm;\n"
    "layout(location = 0) out vec4 o;\n"
    "void main() {\n"
    "    ivec2 f = ivec2(gl_FragCoord.xy);\n"
    "    o = vec4(radm_indirect(texelFetch(q_pos, f, 0).xyz, texelFetch(q_nrm, f, 0).xyz), 1.0);\n"
    "}\n";

static GLuint shader(GLenum type, GLsizei count, const char *const *parts)
{
    GLuint sh = g.CreateShader(type);
    GLint ok = 0;
    g.ShaderSource(sh, count, parts, NULL);
    g.CompileShader(sh);
    g.GetShaderiv(sh, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[512] = "";
        g.GetShaderInfoLog(sh, sizeof log, NULL, log);
        fprintf(stderr, "engine: shader: %s\n", log);
    }
    return sh;
}

static GLuint float_texture(GLsizei w, GLsizei h, const float *rgba)
{
    GLuint t = 0;
    g.GenTextures(1, &t);
    g.BindTexture(GL_TEXTURE_2D, t);
    g.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    g.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    g.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, w, h, 0, GL_RGBA, GL_FLOAT, rgba);
    return t;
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
    const EGLint context_attribs[] = {
        EGL_CONTEXT_MAJOR_VERSION,           3,       EGL_CONTEXT_MINOR_VERSION, 3, EGL_CONTEXT_OPENGL_PROFILE_MASK,
        EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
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
        fprintf(stderr, "engine: built with radm %s headers, running libradm %s\n", RADM_VERSION_STRING,
                radm_version());
        return 1;
    }
    /* The file: mapped, parsed in place (the views point into the mapping,
     * which must outlive everything made from the asset); an error names
     * the file, the section and the byte offset. */
    radm_error err = {0};
    radm_file_bytes bytes;
    radm_asset asset;
    if (radm_file_load(argv[1], &bytes, &asset, &err) != RADM_OK) return fail("load", &err);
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
    printf("engine: %s, %u patches; GL %s on %s; BC1 rule: file %s, driver %s (%s)\n", argv[1], n, radm_gl_version(gl),
           radm_gl_renderer(gl), radm_bc1_decoder_name((int)asset.meta.bc1_decoder),
           radm_gl_driver_rule(gl) ? radm_bc1_decoder_name((int)radm_gl_driver_rule(gl)) : "unknown",
           radm_gl_decodes_in_shader(gl) ? "decoded in the shader by the file's rule" : "decoded by the texture units");
    /* The CPU runtime and its irradiance volume, only to check the GL
     * frames here. */
    radm_runtime *cpu = NULL;
    radm_volume *vol = NULL, *sparse = NULL;
    if (radm_runtime_create(&asset, NULL, &cpu, &err) != RADM_OK) return fail("CPU runtime", &err);
    if (radm_volume_create(&asset, NULL, &vol, &err) != RADM_OK) return fail("volume", &err);
    /* the same volume as an engine that uploads its cells keeps it
     * (RADM_VOLUME_SPARSE: no dense grid; docs/ENGINE.md) */
    if (radm_volume_create_with(&asset, NULL, RADM_VOLUME_SPARSE, &sparse, &err) != RADM_OK)
        return fail("sparse volume", &err);

    /* The engine's shader: radm_indirect.glsl (here its text from the
     * library; an engine may #include the installed file) and a main. */
    if (!load_gl()) {
        fprintf(stderr, "engine: GL 3.3 functions missing\n");
        return 1;
    }
    const char *vs_parts[1] = {vs_src};
    const char *fs_parts[3] = {"#version 330 core\n", radm_gl_indirect_glsl(), fs_main};
    GLuint vs = shader(GL_VERTEX_SHADER, 1, vs_parts), fs = shader(GL_FRAGMENT_SHADER, 3, fs_parts);
    GLuint prog = g.CreateProgram();
    GLint linked = 0;
    g.AttachShader(prog, vs);
    g.AttachShader(prog, fs);
    g.LinkProgram(prog);
    g.DeleteShader(vs);
    g.DeleteShader(fs);
    g.GetProgramiv(prog, GL_LINK_STATUS, &linked);
    if (!linked) {
        fprintf(stderr, "engine: the radm_indirect shader does not link\n");
        return 1;
    }
    /* Query points: every patch's point and the normal of its face. */
    const GLsizei qw = n < 1024 ? (GLsizei)n : 1024, qh = (GLsizei)((n + (uint32_t)qw - 1) / (uint32_t)qw);
    float *qpos = calloc((size_t)qw * qh * 4, sizeof(float)), *qnrm = calloc((size_t)qw * qh * 4, sizeof(float)),
          *qout = calloc((size_t)qw * qh * 4, sizeof(float)), *irr = malloc(sizeof(float) * 3 * n);
    if (!qpos || !qnrm || !qout || !irr) {
        fprintf(stderr, "engine: out of memory\n");
        return 1;
    }
    static const float axis_normal[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    for (uint32_t p = 0; p < n; p++)
        for (int k = 0; k < 3; k++) {
            qpos[(size_t)p * 4 + k] = asset.patches[p].point[k];
            qnrm[(size_t)p * 4 + k] = axis_normal[asset.patches[p].axis % 6][k];
        }
    GLuint tpos = float_texture(qw, qh, qpos), tnrm = float_texture(qw, qh, qnrm), tout = float_texture(qw, qh, NULL);
    GLuint fbo = 0, vao = 0;
    g.GenFramebuffers(1, &fbo);
    g.BindFramebuffer(GL_FRAMEBUFFER, fbo);
    g.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, tout, 0);
    g.BindFramebuffer(GL_FRAMEBUFFER, 0);
    g.GenVertexArrays(1, &vao);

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
            /* the check: read back (stalls no real frame loop has) */
            if (radm_gl_read_radiosity(gl, gpu, &err) != RADM_OK) return fail("read back", &err);
            if (radm_runtime_solve(cpu, direct, ref, &err) != RADM_OK) return fail("CPU frame", &err);
            double e2 = 0.0, r2 = 0.0;
            for (size_t i = 0; i < (size_t)n * 3; i++) {
                const double d = (double)gpu[i] - ref[i];
                e2 += d * d;
                r2 += (double)ref[i] * ref[i];
            }
            /* radm_indirect() at every patch against the CPU volume */
            if (radm_gl_volume_bind(gl, prog, 2, &err) != RADM_OK) return fail("volume bind", &err);
            g.BindFramebuffer(GL_FRAMEBUFFER, fbo);
            g.Viewport(0, 0, qw, qh);
            g.UseProgram(prog);
            g.ActiveTexture(GL_TEXTURE0);
            g.BindTexture(GL_TEXTURE_2D, tpos);
            g.ActiveTexture(GL_TEXTURE1);
            g.BindTexture(GL_TEXTURE_2D, tnrm);
            g.Uniform1i(g.GetUniformLocation(prog, "q_pos"), 0);
            g.Uniform1i(g.GetUniformLocation(prog, "q_nrm"), 1);
            g.BindVertexArray(vao);
            g.DrawArrays(GL_TRIANGLES, 0, 3);
            g.ReadPixels(0, 0, qw, qh, GL_RGBA, GL_FLOAT, qout);
            g.BindFramebuffer(GL_FRAMEBUFFER, 0);
            g.UseProgram(0);
            if (radm_runtime_irradiance(cpu, direct, irr, &err) != RADM_OK ||
                radm_volume_update(vol, irr, &err) != RADM_OK || radm_volume_update(sparse, irr, &err) != RADM_OK)
                return fail("CPU volume", &err);
            double v2 = 0.0, w2 = 0.0;
            uint32_t sparse_differ = 0;
            for (uint32_t p = 0; p < n; p++) {
                float want[3], cells[3];
                radm_volume_sample(vol, &qpos[(size_t)p * 4], &qnrm[(size_t)p * 4], want);
                radm_volume_sample(sparse, &qpos[(size_t)p * 4], &qnrm[(size_t)p * 4], cells);
                sparse_differ += memcmp(want, cells, sizeof want) != 0;
                for (int k = 0; k < 3; k++) {
                    const double d = (double)qout[(size_t)p * 4 + k] - want[k];
                    v2 += d * d;
                    w2 += (double)want[k] * want[k];
                }
            }
            /* relative RMS: the file's values whichever rule the driver has
             * (the tiles are decoded in the shader when it differs) */
            const double tol = 5e-3;
            const int ok = e2 <= tol * tol * r2 && v2 <= tol * tol * w2 && w2 > 0.0 && sparse_differ == 0;
            checks++;
            bad += !ok;
            printf(
                "engine: frame %d: GL vs CPU relative RMS^2: radiosity %.3g, radm_indirect %.3g (limit %.3g); "
                "sparse volume: %u of %u samples differ %s\n",
                f + 1, r2 > 0 ? e2 / r2 : 0.0, w2 > 0 ? v2 / w2 : 0.0, tol * tol, sparse_differ, n, ok ? "ok" : "FAIL");
        }
    }
    printf(
        "engine: %d frames, per frame: direct light %.3f ms (CPU), GL upload + solve %.3f ms (%s); %d checks, %d failed\n",
        frames, direct_ms / frames, gl_ms / frames, radm_gl_renderer(gl), checks, bad);
    free(direct);
    free(gpu);
    free(ref);
    free(qpos);
    free(qnrm);
    free(qout);
    free(irr);
    g.DeleteFramebuffers(1, &fbo);
    g.DeleteVertexArrays(1, &vao);
    g.DeleteTextures(1, &tpos);
    g.DeleteTextures(1, &tnrm);
    g.DeleteTextures(1, &tout);
    g.DeleteProgram(prog);
    radm_volume_destroy(vol);
    radm_volume_destroy(sparse);
    radm_runtime_destroy(cpu);
    radm_direct_destroy(dl);
    radm_gl_destroy(gl); /* with its context still current: it deletes GL objects */
    release_context(&ctx);
    radm_file_release(&bytes);
    return bad || checks == 0 ? 1 : 0;
}
