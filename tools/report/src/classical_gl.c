/* classical_gl.c: the classical Jacobi radiosity on GL (radm_classical.h).
 * One fragment per patch and bounce: B'[r] = D[r] + rho[r] sum_c F[r][c] B[c]
 * (+ E[r] on the last bounce). Vectors are W x H RGBA32F textures, patch r
 * at texel (r % W, r / W). GL functions come from libepoxy (the context is
 * the caller's, current on this thread). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <epoxy/gl.h>

#include "radm_classical.h"

struct radm_classical_gl {
    uint32_t n, w, h;
    GLuint prog, vao;
    GLuint tex_f, tex_d, tex_e, tex_rho, tex_b[2];
    GLuint fbo[2];
    int last;       /* index into tex_b of the last result */
    float *staging; /* w * h * 4 */
    GLint u_last;
};

static const char *const vs_src =
    "#version 330 core\n"
    "void main() {\n"
    "    vec2 p = vec2(gl_VertexID == 1 ? 3.0 : -1.0, gl_VertexID == 2 ? 3.0 : -1.0);\n"
    "    gl_Position = vec4(p, 0.0, 1.0);\n"
    "}\n";

static const char *const fs_src =
    "#version 330 core\n"
    "uniform sampler2D u_f;\n"
    "uniform sampler2D u_b;\n"
    "uniform sampler2D u_d;\n"
    "uniform sampler2D u_e;\n"
    "uniform sampler2D u_rho;\n"
    "uniform int u_n;\n"
    "uniform int u_w;\n"
    "uniform float u_last;\n"
    "layout(location = 0) out vec4 o;\n"
    "void main() {\n"
    "    ivec2 f = ivec2(gl_FragCoord.xy);\n"
    "    int r = f.y * u_w + f.x;\n"
    "    if (r >= u_n) { o = vec4(0.0); return; }\n"
    "    vec3 acc = vec3(0.0);\n"
    "    for (int c = 0; c < u_n; c++)\n"
    "        acc += texelFetch(u_f, ivec2(c, r), 0).r * texelFetch(u_b, ivec2(c % u_w, c / u_w), 0).rgb;\n"
    "    o = vec4(texelFetch(u_d, f, 0).rgb + texelFetch(u_rho, f, 0).rgb * acc\n"
    "             + u_last * texelFetch(u_e, f, 0).rgb, 1.0);\n"
    "}\n";

static radm_result shader(GLenum type, const char *src, GLuint *out, radm_error *err)
{
    GLuint s = glCreateShader(type);
    glShaderSource(s, 1, &src, NULL);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[512];
        glGetShaderInfoLog(s, sizeof log, NULL, log);
        glDeleteShader(s);
        return radm_error_set(err, RADM_ERROR_GL, "", "classical GL shader", UINT64_MAX, "shader does not compile: %s",
                              log);
    }
    *out = s;
    return RADM_OK;
}

static GLuint texture(GLenum internal, GLsizei w, GLsizei h, GLenum format, const void *data)
{
    GLuint t;
    glGenTextures(1, &t);
    glBindTexture(GL_TEXTURE_2D, t);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
    glTexImage2D(GL_TEXTURE_2D, 0, (GLint)internal, w, h, 0, format, GL_FLOAT, data);
    return t;
}

/* Vector n x 3 -> the staging RGBA image. */
static void pack(radm_classical_gl *c, const float *v)
{
    memset(c->staging, 0, (size_t)c->w * c->h * 4 * sizeof(float));
    if (!v) return;
    for (uint32_t p = 0; p < c->n; p++)
        for (int k = 0; k < 3; k++) c->staging[(size_t)p * 4 + (size_t)k] = v[(size_t)p * 3 + (size_t)k];
}

radm_result radm_classical_gl_create(const float *F, uint32_t n, const float *albedo, radm_classical_gl **out,
                                     radm_error *err)
{
    *out = NULL;
    if (!F || !albedo || n == 0)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "classical GL", UINT64_MAX,
                              "classical GL solver needs F, albedo and n > 0 (n = %u)", n);
    GLint max_tex = 0;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max_tex);
    if ((int64_t)n > (int64_t)max_tex)
        return radm_error_set(err, RADM_ERROR_GL, "", "classical GL", UINT64_MAX,
                              "F of %u x %u does not fit GL_MAX_TEXTURE_SIZE %d", n, n, max_tex);
    radm_classical_gl *c = calloc(1, sizeof *c);
    if (!c) return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "classical GL", UINT64_MAX, "out of memory");
    c->n = n;
    c->w = n < 1024 ? n : 1024;
    c->h = (n + c->w - 1) / c->w;
    c->staging = malloc((size_t)c->w * c->h * 4 * sizeof(float));
    if (!c->staging) {
        free(c);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "classical GL", UINT64_MAX, "out of memory");
    }
    while (glGetError() != GL_NO_ERROR) {}
    GLuint vs = 0, fs = 0;
    radm_result r = shader(GL_VERTEX_SHADER, vs_src, &vs, err);
    if (r == RADM_OK) r = shader(GL_FRAGMENT_SHADER, fs_src, &fs, err);
    if (r != RADM_OK) {
        if (vs) glDeleteShader(vs);
        free(c->staging);
        free(c);
        return r;
    }
    c->prog = glCreateProgram();
    glAttachShader(c->prog, vs);
    glAttachShader(c->prog, fs);
    glLinkProgram(c->prog);
    glDeleteShader(vs);
    glDeleteShader(fs);
    GLint ok = 0;
    glGetProgramiv(c->prog, GL_LINK_STATUS, &ok);
    if (!ok) {
        radm_classical_gl_destroy(c);
        return radm_error_set(err, RADM_ERROR_GL, "", "classical GL shader", UINT64_MAX, "program does not link");
    }
    const GLsizei w = (GLsizei)c->w, h = (GLsizei)c->h;
    c->tex_f = texture(GL_R32F, (GLsizei)n, (GLsizei)n, GL_RED, F);
    pack(c, albedo);
    c->tex_rho = texture(GL_RGBA32F, w, h, GL_RGBA, c->staging);
    c->tex_d = texture(GL_RGBA32F, w, h, GL_RGBA, NULL);
    c->tex_e = texture(GL_RGBA32F, w, h, GL_RGBA, NULL);
    c->tex_b[0] = texture(GL_RGBA32F, w, h, GL_RGBA, NULL);
    c->tex_b[1] = texture(GL_RGBA32F, w, h, GL_RGBA, NULL);
    glGenFramebuffers(2, c->fbo);
    for (int i = 0; i < 2; i++) {
        glBindFramebuffer(GL_FRAMEBUFFER, c->fbo[i]);
        glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, c->tex_b[i], 0);
        if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
            glBindFramebuffer(GL_FRAMEBUFFER, 0);
            radm_classical_gl_destroy(c);
            return radm_error_set(err, RADM_ERROR_GL, "", "classical GL", UINT64_MAX,
                                  "RGBA32F render target incomplete");
        }
    }
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glGenVertexArrays(1, &c->vao);
    glUseProgram(c->prog);
    glUniform1i(glGetUniformLocation(c->prog, "u_f"), 0);
    glUniform1i(glGetUniformLocation(c->prog, "u_b"), 1);
    glUniform1i(glGetUniformLocation(c->prog, "u_d"), 2);
    glUniform1i(glGetUniformLocation(c->prog, "u_rho"), 3);
    glUniform1i(glGetUniformLocation(c->prog, "u_e"), 4);
    glUniform1i(glGetUniformLocation(c->prog, "u_n"), (GLint)n);
    glUniform1i(glGetUniformLocation(c->prog, "u_w"), (GLint)c->w);
    c->u_last = glGetUniformLocation(c->prog, "u_last");
    glUseProgram(0);
    GLenum e = glGetError();
    if (e != GL_NO_ERROR) {
        radm_classical_gl_destroy(c);
        return radm_error_set(err, RADM_ERROR_GL, "", "classical GL", UINT64_MAX,
                              "GL error 0x%x while uploading F (%u x %u)", (unsigned)e, n, n);
    }
    *out = c;
    return RADM_OK;
}

radm_result radm_classical_gl_solve(radm_classical_gl *c, const float *direct, const float *emission, int bounces,
                                    radm_error *err)
{
    const GLsizei w = (GLsizei)c->w, h = (GLsizei)c->h;
    pack(c, direct);
    glBindTexture(GL_TEXTURE_2D, c->tex_d);
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, w, h, GL_RGBA, GL_FLOAT, c->staging);
    pack(c, emission);
    glBindTexture(GL_TEXTURE_2D, c->tex_e);
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, w, h, GL_RGBA, GL_FLOAT, c->staging);
    glUseProgram(c->prog);
    glBindVertexArray(c->vao);
    glViewport(0, 0, w, h);
    glDisable(GL_BLEND);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, c->tex_f);
    glActiveTexture(GL_TEXTURE2);
    glBindTexture(GL_TEXTURE_2D, c->tex_d);
    glActiveTexture(GL_TEXTURE3);
    glBindTexture(GL_TEXTURE_2D, c->tex_rho);
    glActiveTexture(GL_TEXTURE4);
    glBindTexture(GL_TEXTURE_2D, c->tex_e);
    /* B_0 = D: the first bounce reads the D texture itself (at least one bounce). */
    if (bounces < 1) bounces = 1;
    GLuint src = c->tex_d;
    int dst = 0;
    for (int b = 0; b < bounces; b++) {
        glBindFramebuffer(GL_FRAMEBUFFER, c->fbo[dst]);
        glActiveTexture(GL_TEXTURE1);
        glBindTexture(GL_TEXTURE_2D, src);
        glUniform1f(c->u_last, b == bounces - 1 ? 1.0f : 0.0f);
        glDrawArrays(GL_TRIANGLES, 0, 3);
        src = c->tex_b[dst];
        c->last = dst;
        dst ^= 1;
    }
    glFinish();
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glUseProgram(0);
    glActiveTexture(GL_TEXTURE0);
    GLenum e = glGetError();
    if (e != GL_NO_ERROR)
        return radm_error_set(err, RADM_ERROR_GL, "", "classical GL", UINT64_MAX, "GL error 0x%x in a frame",
                              (unsigned)e);
    return RADM_OK;
}

radm_result radm_classical_gl_read(radm_classical_gl *c, float *radiosity, radm_error *err)
{
    glBindFramebuffer(GL_FRAMEBUFFER, c->fbo[c->last]);
    glReadPixels(0, 0, (GLsizei)c->w, (GLsizei)c->h, GL_RGBA, GL_FLOAT, c->staging);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    GLenum e = glGetError();
    if (e != GL_NO_ERROR)
        return radm_error_set(err, RADM_ERROR_GL, "", "classical GL", UINT64_MAX, "GL error 0x%x reading the result",
                              (unsigned)e);
    for (uint32_t p = 0; p < c->n; p++)
        for (int k = 0; k < 3; k++) radiosity[(size_t)p * 3 + (size_t)k] = c->staging[(size_t)p * 4 + (size_t)k];
    return RADM_OK;
}

size_t radm_classical_gl_bytes(const radm_classical_gl *c)
{
    return (size_t)c->n * c->n * 4 + (size_t)c->w * c->h * 16 * 5;
}

void radm_classical_gl_destroy(radm_classical_gl *c)
{
    if (!c) return;
    if (c->prog) glDeleteProgram(c->prog);
    if (c->vao) glDeleteVertexArrays(1, &c->vao);
    if (c->fbo[0]) glDeleteFramebuffers(2, c->fbo);
    GLuint t[6] = {c->tex_f, c->tex_d, c->tex_e, c->tex_rho, c->tex_b[0], c->tex_b[1]};
    for (int i = 0; i < 6; i++)
        if (t[i]) glDeleteTextures(1, &t[i]);
    free(c->staging);
    free(c);
}
