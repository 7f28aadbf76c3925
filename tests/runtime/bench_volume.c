/* bench_volume.c: what the irradiance volume (the sampling path of
 * radm_indirect.glsl and radm_volume) costs per frame, beside the per-patch
 * frame it adds to, on baked files, in the same run:
 *
 *   CPU  radm_runtime_solve (radiosity per patch: the frame without the
 *        volume) against radm_runtime_irradiance + radm_volume_update (the
 *        frame with it), and radm_volume_sample per point (1 thread);
 *   GL   radm_gl_solve with the volume pass left out (radm_gl_volume_enable
 *        off) against with it, and one full-HD pass of radm_indirect() per
 *        pixel against the same pass without its three fetches (what the
 *        fetches cost an engine's shading).
 *
 *     radm_bench_volume [--frames K] [--cpu] FILE.radm ...
 *
 * (--cpu: the CPU lines only, without a GL context.)
 *
 * Times are wall-clock medians of K frames (glFinish for GL); headless EGL
 * (gl_context.h). Not run by ctest: docs/BENCHMARKS.md has its numbers. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <epoxy/gl.h>

#include "gl_context.h"
#include "radm/container.h"
#include "radm/runtime.h"
#include "radm/runtime_gl.h"

static double now_ms(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec * 1e3 + 1e-6 * (double)t.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double median(double *v, int k)
{
    qsort(v, (size_t)k, sizeof *v, cmp_double);
    return v[k / 2];
}

static uint64_t rng_state = 12345;
static double uniform(void)
{
    rng_state = rng_state * 6364136223846793005ull + 1442695040888963407ull;
    return (double)(rng_state >> 11) * (1.0 / 9007199254740992.0);
}

#define PASS_W 1920
#define PASS_H 1080

static const char pass_vs[] =
    "#version 330 core\n"
    "void main() {\n"
    "    vec2 p = vec2(gl_VertexID == 1 ? 3.0 : -1.0, gl_VertexID == 2 ? 3.0 : -1.0);\n"
    "    gl_Position = vec4(p, 0.0, 1.0);\n"
    "}\n";
/* A point and a normal per pixel spread over the grid, then either
 * radm_indirect() there or the same arithmetic without the fetches (two
 * programs: llvmpipe runs both sides of a branch on a uniform). */
static const char pass_fs_main[] =
    "out vec4 o;\n"
    "void main() {\n"
    "    vec2 f = gl_FragCoord.xy / vec2(1920.0, 1080.0);\n"
    "    vec3 p = radm_volume_origin + radm_volume_extent * vec3(f.x, f.y, fract(7.0 * f.x + 3.0 * f.y));\n"
    "    vec3 n = vec3(sin(40.0 * f.x), cos(30.0 * f.y), 0.5);\n"
    "#if FETCH\n"
    "    o = vec4(radm_indirect(p, n), 1.0);\n"
    "#else\n"
    "    o = vec4(1e-3 * (p + n), 1.0);\n"
    "#endif\n"
    "}\n";

static GLuint pass_program(int fetch)
{
    const char *fs_parts[4] = {"#version 330 core\n", fetch ? "#define FETCH 1\n" : "#define FETCH 0\n",
                               radm_gl_indirect_glsl(), pass_fs_main};
    const char *vs_parts[1] = {pass_vs};
    GLuint vs = glCreateShader(GL_VERTEX_SHADER), fs = glCreateShader(GL_FRAGMENT_SHADER);
    glShaderSource(vs, 1, vs_parts, NULL);
    glShaderSource(fs, 4, fs_parts, NULL);
    glCompileShader(vs);
    glCompileShader(fs);
    GLuint prog = glCreateProgram();
    glAttachShader(prog, vs);
    glAttachShader(prog, fs);
    glLinkProgram(prog);
    glDeleteShader(vs);
    glDeleteShader(fs);
    GLint ok = 0;
    glGetProgramiv(prog, GL_LINK_STATUS, &ok);
    if (!ok) {
        glDeleteProgram(prog);
        return 0;
    }
    return prog;
}

/* Median ms of k full-HD passes without the fetches (plain) and with them,
 * interleaved. */
static void time_pass(radm_gl *gl, const GLuint prog[2], int k, double *plain, double *fetch)
{
    GLuint tex = 0, fbo = 0, vao = 0;
    glGenTextures(1, &tex);
    glBindTexture(GL_TEXTURE_2D, tex);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA16F, PASS_W, PASS_H, 0, GL_RGBA, GL_FLOAT, NULL);
    glGenFramebuffers(1, &fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, tex, 0);
    glGenVertexArrays(1, &vao);
    radm_error err;
    for (int f = 0; f < 2; f++)
        if (radm_gl_volume_bind(gl, prog[f], 0, &err) != RADM_OK) fprintf(stderr, "bind: %s\n", err.message);
    glViewport(0, 0, PASS_W, PASS_H);
    glBindVertexArray(vao);
    double t[2][64];
    for (int i = 0; i < k; i++)
        for (int f = 0; f < 2; f++) {
            glUseProgram(prog[f]);
            glFinish();
            const double t0 = now_ms();
            glDrawArrays(GL_TRIANGLES, 0, 3);
            glFinish();
            t[f][i] = now_ms() - t0;
        }
    glUseProgram(0);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glDeleteFramebuffers(1, &fbo);
    glDeleteVertexArrays(1, &vao);
    glDeleteTextures(1, &tex);
    *plain = median(t[0], k);
    *fetch = median(t[1], k);
}

/* Median ms of k solves without the volume pass (off) and with it (on),
 * interleaved frame by frame so that both see the same machine. */
static void time_gl_solve(radm_gl *gl, int k, double *off, double *on)
{
    radm_error err;
    double t[2][64];
    for (int i = 0; i < k; i++)
        for (int v = 0; v < 2; v++) {
            radm_gl_volume_enable(gl, v);
            glFinish();
            const double t0 = now_ms();
            if (radm_gl_solve(gl, 0, NULL, &err) != RADM_OK) fprintf(stderr, "solve: %s\n", err.message);
            glFinish();
            t[v][i] = now_ms() - t0;
        }
    radm_gl_volume_enable(gl, 1);
    *off = median(t[0], k);
    *on = median(t[1], k);
}

static int bench_file(const char *path, int k, int have_gl)
{
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_file_bytes bytes;
    radm_asset a;
    if (radm_file_map(path, &bytes, &err) != RADM_OK || radm_parse(bytes.data, bytes.size, &a, &err) != RADM_OK) {
        fprintf(stderr, "%s: %s\n", path, err.message);
        return 1;
    }
    const uint32_t n = a.meta.patch_count;
    radm_runtime *rt = NULL;
    radm_volume *vol = NULL;
    radm_direct *dl = NULL;
    float *direct = malloc(sizeof(float) * 3 * n), *out = malloc(sizeof(float) * 3 * n);
    radm_light light = {0};
    light.type = RADM_LIGHT_POINT;
    for (int c = 0; c < 3; c++) {
        light.color[c] = 1.0f;
        light.position[c] = (float)(a.meta.grid_origin[c] + 0.5 * a.meta.grid_dims[c] * a.meta.voxel_size);
    }
    light.intensity = 1.0f;
    radm_runtime_options ro = {0};
    ro.threads = 1;
    if (radm_runtime_create(&a, &ro, &rt, &err) != RADM_OK || radm_volume_create(&a, NULL, &vol, &err) != RADM_OK ||
        radm_direct_create(&a, NULL, &dl, &err) != RADM_OK ||
        radm_direct_compute(dl, &light, 1, 0, direct, &err) != RADM_OK) {
        fprintf(stderr, "%s: %s\n", path, err.message);
        return 1;
    }
    double ts[64], tv[64], tu[64];
    for (int i = 0; i < k; i++) {
        double t0 = now_ms();
        radm_runtime_solve(rt, direct, out, &err);
        ts[i] = now_ms() - t0;
        t0 = now_ms();
        radm_runtime_irradiance(rt, direct, out, &err);
        const double t1 = now_ms();
        if (radm_volume_update_with(vol, out, direct, &err) != RADM_OK) {
            fprintf(stderr, "%s: %s\n", path, err.message);
            return 1;
        }
        tu[i] = now_ms() - t1;
        tv[i] = now_ms() - t0;
    }
    const size_t pts = 1u << 20;
    float *pn = malloc(sizeof(float) * 6 * pts);
    for (size_t i = 0; i < pts; i++)
        for (int c = 0; c < 3; c++) {
            pn[i * 6 + (size_t)c] =
                (float)(a.meta.grid_origin[c] + uniform() * a.meta.grid_dims[c] * a.meta.voxel_size);
            pn[i * 6 + 3 + (size_t)c] = (float)(2.0 * uniform() - 1.0);
        }
    double sink = 0.0, t0 = now_ms();
    for (size_t i = 0; i < pts; i++) {
        float s[3];
        radm_volume_sample(vol, &pn[i * 6], &pn[i * 6 + 3], s);
        sink += s[0];
    }
    const double ns_point = (now_ms() - t0) * 1e6 / (double)pts;
    uint32_t vd[3];
    radm_volume_dims(vol, vd);
    printf("%s: %u patches, volume %u x %u x %u (%.1f MiB; %u receivers, %u weights)\n", path, n, vd[0], vd[1], vd[2],
           (double)radm_volume_memory_bytes(vol) / 1048576.0, a.receiver_count, a.receiver_entries);
    printf(
        "  cpu (1 thread): solve %.3f ms; irradiance + volume update %.3f ms (the update alone %.3f ms); sample "
        "%.1f ns/point (sum %.3g)\n",
        median(ts, k), median(tv, k), median(tu, k), ns_point, sink);
    if (have_gl) {
        radm_gl *gl = NULL;
        if (radm_gl_create(&a, radm_gl_context_get_proc, NULL, &gl, &err) != RADM_OK ||
            radm_gl_set_direct(gl, direct, &err) != RADM_OK) {
            fprintf(stderr, "%s: GL: %s\n", path, err.message);
        } else if (!radm_gl_volume_texture(gl, 0)) {
            printf("  gl: no volume (the grid exceeds this GL's limits)\n");
        } else {
            double off = 0, on = 0, plain = -1, fetch = -1;
            time_gl_solve(gl, k, &off, &on);
            const GLuint prog[2] = {pass_program(0), pass_program(1)};
            if (prog[0] && prog[1]) time_pass(gl, prog, k, &plain, &fetch);
            printf(
                "  gl: solve without the volume %.2f ms, with it %.2f ms (+%.2f); %dx%d pass: %.2f ms plain, "
                "%.2f ms with radm_indirect (+%.2f)\n",
                off, on, on - off, PASS_W, PASS_H, plain, fetch, fetch - plain);
            for (int f = 0; f < 2; f++)
                if (prog[f]) glDeleteProgram(prog[f]);
        }
        radm_gl_destroy(gl);
    }
    free(pn);
    free(direct);
    free(out);
    radm_direct_destroy(dl);
    radm_volume_destroy(vol);
    radm_runtime_destroy(rt);
    radm_file_release(&bytes);
    return 0;
}

int main(int argc, char **argv)
{
    int k = 9, first = 1, cpu_only = 0;
    for (;;) {
        if (argc > first + 1 && strcmp(argv[first], "--frames") == 0) {
            k = atoi(argv[first + 1]);
            k = k < 1 ? 1 : k > 64 ? 64 : k;
            first += 2;
        } else if (argc > first && strcmp(argv[first], "--cpu") == 0) {
            cpu_only = 1;
            first++;
        } else {
            break;
        }
    }
    if (first >= argc) {
        fprintf(stderr, "usage: radm_bench_volume [--frames K] [--cpu] FILE.radm ...\n");
        return 2;
    }
    radm_error err;
    radm_gl_context *ctx = NULL;
    const int have_gl = !cpu_only && radm_gl_context_create(&ctx, &err) == RADM_OK;
    if (have_gl)
        printf("GL: %s\n", (const char *)glGetString(GL_RENDERER));
    else if (!cpu_only)
        fprintf(stderr, "no GL context (%s): CPU only\n", err.message);
    int rc = 0;
    for (int i = first; i < argc; i++) rc |= bench_file(argv[i], k, have_gl);
    radm_gl_context_destroy(ctx);
    return rc;
}
