/* runtime_gl.c: the OpenGL 3.3 core runtime (radm/runtime_gl.h). */
#include "radm/runtime_gl.h"

#include <assert.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <GL/glcorearb.h>

#include "radm_gl_table.h"

#include "radm/bc1.h"
#include "radm/logcode.h"
#include "radm/runtime.h" /* RADM_VOLUME_MAX_VOXELS */

#include "indirect_glsl.h"    /* radm_indirect_glsl_source, from radm_indirect.glsl */
#include "runtime_internal.h" /* radm_rt_check_finite_, the allocator helpers (radm_runtime_shared) */
#include "volume_faces.h"     /* the volume's face lists, as the CPU volume has them */

#ifndef GL_COMPRESSED_RGB_S3TC_DXT1_EXT
#define GL_COMPRESSED_RGB_S3TC_DXT1_EXT 0x83F0
#endif

/* Tiles one draw of the matrix pass samples (units 2..15; 0 and 1 hold the
 * direct light and the log table). 16 units is GL 3.3's guaranteed minimum. */
#define SLOTS         14
#define OUT_WIDTH_MAX 1024u

/* The GL functions the runtime calls, loaded through the engine's get_proc. */
#define RADM_GL_FUNCTIONS(X)                                     \
    X(PFNGLGETERRORPROC, GetError)                               \
    X(PFNGLGETSTRINGPROC, GetString)                             \
    X(PFNGLGETSTRINGIPROC, GetStringi)                           \
    X(PFNGLGETINTEGERVPROC, GetIntegerv)                         \
    X(PFNGLGETTEXLEVELPARAMETERIVPROC, GetTexLevelParameteriv)   \
    X(PFNGLGENTEXTURESPROC, GenTextures)                         \
    X(PFNGLDELETETEXTURESPROC, DeleteTextures)                   \
    X(PFNGLBINDTEXTUREPROC, BindTexture)                         \
    X(PFNGLTEXPARAMETERIPROC, TexParameteri)                     \
    X(PFNGLTEXIMAGE2DPROC, TexImage2D)                           \
    X(PFNGLTEXSUBIMAGE2DPROC, TexSubImage2D)                     \
    X(PFNGLCOMPRESSEDTEXIMAGE2DPROC, CompressedTexImage2D)       \
    X(PFNGLTEXBUFFERPROC, TexBuffer)                             \
    X(PFNGLACTIVETEXTUREPROC, ActiveTexture)                     \
    X(PFNGLGENBUFFERSPROC, GenBuffers)                           \
    X(PFNGLDELETEBUFFERSPROC, DeleteBuffers)                     \
    X(PFNGLBINDBUFFERPROC, BindBuffer)                           \
    X(PFNGLBUFFERDATAPROC, BufferData)                           \
    X(PFNGLBUFFERSUBDATAPROC, BufferSubData)                     \
    X(PFNGLGETBUFFERPARAMETERIVPROC, GetBufferParameteriv)       \
    X(PFNGLCREATESHADERPROC, CreateShader)                       \
    X(PFNGLSHADERSOURCEPROC, ShaderSource)                       \
    X(PFNGLCOMPILESHADERPROC, CompileShader)                     \
    X(PFNGLGETSHADERIVPROC, GetShaderiv)                         \
    X(PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog)               \
    X(PFNGLDELETESHADERPROC, DeleteShader)                       \
    X(PFNGLCREATEPROGRAMPROC, CreateProgram)                     \
    X(PFNGLATTACHSHADERPROC, AttachShader)                       \
    X(PFNGLLINKPROGRAMPROC, LinkProgram)                         \
    X(PFNGLGETPROGRAMIVPROC, GetProgramiv)                       \
    X(PFNGLGETPROGRAMINFOLOGPROC, GetProgramInfoLog)             \
    X(PFNGLUSEPROGRAMPROC, UseProgram)                           \
    X(PFNGLDELETEPROGRAMPROC, DeleteProgram)                     \
    X(PFNGLGETUNIFORMLOCATIONPROC, GetUniformLocation)           \
    X(PFNGLUNIFORM1IPROC, Uniform1i)                             \
    X(PFNGLUNIFORM1IVPROC, Uniform1iv)                           \
    X(PFNGLGENFRAMEBUFFERSPROC, GenFramebuffers)                 \
    X(PFNGLDELETEFRAMEBUFFERSPROC, DeleteFramebuffers)           \
    X(PFNGLBINDFRAMEBUFFERPROC, BindFramebuffer)                 \
    X(PFNGLFRAMEBUFFERTEXTURE2DPROC, FramebufferTexture2D)       \
    X(PFNGLCHECKFRAMEBUFFERSTATUSPROC, CheckFramebufferStatus)   \
    X(PFNGLGENVERTEXARRAYSPROC, GenVertexArrays)                 \
    X(PFNGLDELETEVERTEXARRAYSPROC, DeleteVertexArrays)           \
    X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray)                 \
    X(PFNGLDRAWARRAYSPROC, DrawArrays)                           \
    X(PFNGLVIEWPORTPROC, Viewport)                               \
    X(PFNGLENABLEPROC, Enable)                                   \
    X(PFNGLDISABLEPROC, Disable)                                 \
    X(PFNGLISENABLEDPROC, IsEnabled)                             \
    X(PFNGLBLENDFUNCPROC, BlendFunc)                             \
    X(PFNGLBLENDEQUATIONPROC, BlendEquation)                     \
    X(PFNGLCOLORMASKPROC, ColorMask)                             \
    X(PFNGLCLEARCOLORPROC, ClearColor)                           \
    X(PFNGLCLEARPROC, Clear)                                     \
    X(PFNGLREADPIXELSPROC, ReadPixels)                           \
    X(PFNGLPIXELSTOREIPROC, PixelStorei)                         \
    X(PFNGLDRAWBUFFERSPROC, DrawBuffers)                         \
    X(PFNGLFRAMEBUFFERTEXTURELAYERPROC, FramebufferTextureLayer) \
    X(PFNGLTEXIMAGE3DPROC, TexImage3D)                           \
    X(PFNGLUNIFORM3FPROC, Uniform3f)                             \
    X(PFNGLUNIFORM3IPROC, Uniform3i)                             \
    X(PFNGLGETBOOLEANVPROC, GetBooleanv)                         \
    X(PFNGLGETFLOATVPROC, GetFloatv)                             \
    X(PFNGLPOLYGONMODEPROC, PolygonMode)                         \
    X(PFNGLBINDSAMPLERPROC, BindSampler)                         \
    X(PFNGLBLENDFUNCSEPARATEPROC, BlendFuncSeparate)             \
    X(PFNGLBLENDEQUATIONSEPARATEPROC, BlendEquationSeparate)

RADM_GL_TABLE(gl_api, RADM_GL_FUNCTIONS)

/* The present tiles of one tile row, in groups of at most SLOTS per draw. */
typedef struct tile_tex {
    GLuint texture;
    uint32_t tx, width;
} tile_tex;

/* The window system's "which context is current" (eglGetCurrentContext or
 * glXGetCurrentContext, through the engine's get_proc). */
typedef void *(*current_context_fn)(void);

struct radm_gl {
    gl_api f;
    radm_allocator al;          /* every host allocation (radm_gl_create_with) */
    current_context_fn current; /* NULL: the engine's get_proc resolves neither */
    void *context;              /* what it returned in radm_gl_create */
    uint32_t n, m, mp, ts, tiles_x, tiles_y, channels, feed_direct, irradiance_form;
    uint32_t out_w, out_h;
    GLuint *tile_textures; /* tiles_y * tiles_x, 0 when absent */
    tile_tex *row_tiles;   /* the present tiles, row by row */
    uint32_t *row_first;   /* tiles_y + 1: index into row_tiles */
    GLuint tex_lut, tex_x, tex_acc, tex_out, tex_irr;
    /* The irradiance volume (radm_indirect.glsl): 6 RGBA16F 3-D textures,
     * one per face direction, rgb * coverage and coverage; the faces' patch
     * lists as buffer textures; filled after every solve by prog_volume. */
    int volume_ok;
    uint32_t vol_dims[3];
    float vol_origin[3], vol_extent[3];
    GLuint tex_vol[6], fbo_vol, prog_volume;
    int volume_off;     /* radm_gl_volume_enable(gl, 0): solves leave it as it is */
    GLuint prog_points; /* radm_gl_volume_sample_points: made on first use */
    GLuint buf_faces, tbo_faces, buf_list, tbo_list, buf_weight, tbo_weight;
    GLuint fbo_x, fbo_acc, fbo_out, vao;
    GLuint buf_direct, buf_perm, buf_inverse, buf_emission, buf_albedo, buf_row_start, buf_col, buf_val;
    GLuint tbo_direct, tbo_perm, tbo_inverse, tbo_emission, tbo_albedo, tbo_row_start, tbo_col, tbo_val;
    GLuint attached_direct; /* the buffer tbo_direct currently views */
    int direct_set;         /* radm_gl_set_direct has filled buf_direct once */
    GLuint prog_gather, prog_dense, prog_final;
    GLint loc_count, loc_w, loc_tx, loc_y0;
    uint32_t parts; /* column parts per tile: fragments per row of a draw */
    int has_sparse;
    size_t dense_bytes, other_bytes;
    float *readback; /* out_w * out_h * 4 */
    char renderer[128], version[128];
    /* The driver's BC1 rule, from the probe at create (0: none of the four) */
    radm_bc1_decoder file_rule, driver_rule;
    uint32_t probe_mismatch[RADM_BC1_DECODER_MAX_ENUM], probe_values;
};

/* ---- small helpers -------------------------------------------------------- */

/* The rules differ (or the driver follows none of the four): the tiles are
 * raw blocks in RG32UI textures, decoded in the matrix pass by the file's
 * rule (radm_gl_decodes_in_shader). */
static int decodes_in_shader(const radm_gl *gl) { return gl->driver_rule != gl->file_rule; }

#define gl_fail(err, where, ...) radm_error_set((err), RADM_ERROR_GL, "", (where), UINT64_MAX, __VA_ARGS__)

/* The current-context query of EGL or GLX, whichever the engine's get_proc
 * resolves and reports a context from (radm_gl_create's): 1 found, 0 a
 * query resolved but no context is current, -1 neither resolves. */
static int find_context(radm_gl *gl, radm_gl_get_proc get_proc, void *user)
{
    static const char *const names[2] = {"eglGetCurrentContext", "glXGetCurrentContext"};
    int resolved = 0;
    for (int i = 0; i < 2; i++) {
        union {
            void *ptr;
            current_context_fn fn;
        } u;
        u.ptr = get_proc(user, names[i]);
        if (!u.ptr) continue;
        resolved = 1;
        void *ctx = u.fn();
        if (!ctx) continue;
        gl->current = u.fn;
        gl->context = ctx;
        return 1;
    }
    return resolved ? 0 : -1; /* 0: a query says no context is current */
}

/* Every entry point that calls GL: the context radm_gl_create ran in must
 * be current (its framebuffers and vertex array are that context's alone,
 * and another context's objects of the same names are not the runtime's to
 * touch). Without a current-context query, at least some context must be
 * current. */
static radm_result check_context(const radm_gl *gl, const char *where, radm_error *err)
{
    if (gl->current) {
        void *now = gl->current();
        if (!now)
            return radm_error_set(err, RADM_ERROR_STATE, "", where, UINT64_MAX,
                                  "no GL context is current (the runtime's was made current at radm_gl_create)");
        if (now != gl->context)
            return radm_error_set(err, RADM_ERROR_STATE, "", where, UINT64_MAX,
                                  "another GL context is current than the one radm_gl_create ran in");
        return RADM_OK;
    }
    if (!gl->f.GetString(GL_VERSION))
        return radm_error_set(err, RADM_ERROR_STATE, "", where, UINT64_MAX, "no GL context is current");
    return RADM_OK;
}

static radm_result check_gl_error(radm_gl *gl, const char *where, radm_error *err)
{
    GLenum e = gl->f.GetError();
    if (e == GL_NO_ERROR) return RADM_OK;
    while (gl->f.GetError() != GL_NO_ERROR) {}
    return radm_error_set(err, RADM_ERROR_GL, "", where, UINT64_MAX, "GL error 0x%04x during %s", (unsigned)e, where);
}

static int has_s3tc(const gl_api *f)
{
    GLint count = 0;
    f->GetIntegerv(GL_NUM_EXTENSIONS, &count);
    for (GLint i = 0; i < count; i++) {
        const char *e = (const char *)f->GetStringi(GL_EXTENSIONS, (GLuint)i);
        if (e &&
            (strcmp(e, "GL_EXT_texture_compression_s3tc") == 0 || strcmp(e, "GL_EXT_texture_compression_dxt1") == 0))
            return 1;
    }
    GLint formats = 0;
    f->GetIntegerv(GL_NUM_COMPRESSED_TEXTURE_FORMATS, &formats);
    if (formats > 0 && formats < 4096) {
        GLint list[4096];
        f->GetIntegerv(GL_COMPRESSED_TEXTURE_FORMATS, list);
        for (GLint i = 0; i < formats; i++)
            if (list[i] == GL_COMPRESSED_RGB_S3TC_DXT1_EXT) return 1;
    }
    return 0;
}

/* ---- shaders ---------------------------------------------------------------- */

static const char vs_source[] =
    "#version 330 core\n"
    "void main() {\n"
    "    vec2 p = vec2(gl_VertexID == 1 ? 3.0 : -1.0, gl_VertexID == 2 ? 3.0 : -1.0);\n"
    "    gl_Position = vec4(p, 0.0, 1.0);\n"
    "}\n";

static const char fs_gather[] =
    "#version 330 core\n"
    "uniform samplerBuffer u_direct;\n"
    "uniform isamplerBuffer u_perm;\n"
    "uniform int u_m;\n"
    "uniform int u_ts;\n"
    "layout(location = 0) out vec4 o;\n"
    "void main() {\n"
    "    ivec2 f = ivec2(gl_FragCoord.xy);\n"
    "    int s = f.y * u_ts + f.x;\n"
    "    vec3 d = vec3(0.0);\n"
    "    if (s < u_m) {\n"
    "        int p = texelFetch(u_perm, s).r;\n"
    "        d = vec3(texelFetch(u_direct, 3 * p).r, texelFetch(u_direct, 3 * p + 1).r,\n"
    "                 texelFetch(u_direct, 3 * p + 2).r);\n"
    "    }\n"
    "    o = vec4(d, 0.0);\n"
    "}\n";

/* The matrix pass; the tile samplers and their calls are generated below
 * because GLSL 3.30 indexes sampler arrays only with constants. */
static const char fs_dense_head[] =
    "#version 330 core\n"
    "uniform sampler2D u_x;\n"
    "uniform sampler2D u_lut;\n"
    "uniform int u_count;\n"
    "uniform int u_w[14];\n"
    "uniform int u_tx[14];\n"
    "uniform int u_parts;\n"
    "uniform int u_y0;\n"
    "layout(location = 0) out vec4 o;\n"
    "vec3 decode_q(ivec3 q) {\n"
    "#ifdef RADM_GREY\n"
    "    return vec3(texelFetch(u_lut, ivec2(q.g, 0), 0).r);\n"
    "#else\n"
    "    return vec3(texelFetch(u_lut, ivec2(q.r, 0), 0).r, texelFetch(u_lut, ivec2(q.g, 0), 0).g,\n"
    "                texelFetch(u_lut, ivec2(q.b, 0), 0).b);\n"
    "#endif\n"
    "}\n"
    "#ifdef RADM_SHADER_BC1\n"
    /* radm_bc1_palette (formats/radm/src/bc1.c) in GLSL, the file's rule
     * chosen by RADM_RULE (radm_bc1_decoder); C's truncating division where
     * a numerator can be negative */
    "int tdiv(int a, int b) { return a >= 0 ? a / b : -((-a) / b); }\n"
    "int nv_green(int e0, int e1, int wt) { int d = e1 - e0; return (256 * e0 + tdiv(d, 4) + 128 + d * wt) / 256; }\n"
    "ivec3 raw565(uint c) { return ivec3(int((c >> 11) & 31u), int((c >> 5) & 63u), int(c & 31u)); }\n"
    "ivec3 expand(ivec3 v) { return ivec3((v.r << 3) | (v.r >> 2), (v.g << 2) | (v.g >> 4), (v.b << 3) | (v.b >> 2)); }\n"
    "ivec3 bc1_texel(uvec2 blk, int t) {\n"
    "    uint c0 = blk.x & 0xFFFFu, c1 = blk.x >> 16, s = (blk.y >> uint(2 * t)) & 3u;\n"
    "    ivec3 v0 = raw565(c0), v1 = raw565(c1), e0 = expand(v0), e1 = expand(v1);\n"
    "    if (s == 0u) return e0;\n"
    "    if (s == 1u) return e1;\n"
    "    bool four = c0 > c1;\n"
    "    if (!four && s == 3u) return ivec3(0);\n"
    "    bool two = s == 2u;\n"
    "    ivec3 r;\n"
    "    for (int k = 0; k < 3; k++) {\n"
    "        int a = e0[k], b = e1[k];\n"
    "#if RADM_RULE == 1\n"
    "        r[k] = four ? (two ? (2 * a + b + 1) / 3 : (a + 2 * b + 1) / 3) : (a + b + 1) / 2;\n"
    "#elif RADM_RULE == 2\n"
    "        if (k == 1) r[k] = four ? (two ? nv_green(a, b, 80) : nv_green(b, a, 80)) : nv_green(a, b, 128);\n"
    "        else r[k] = four ? (two ? ((2 * v0[k] + v1[k]) * 22) / 8 : ((v0[k] + 2 * v1[k]) * 22) / 8)\n"
    "                         : ((v0[k] + v1[k]) * 33) / 8;\n"
    "#elif RADM_RULE == 3\n"
    "        r[k] = four ? (two ? (43 * a + 21 * b + 32) >> 6 : (21 * a + 43 * b + 32) >> 6) : (a + b + 1) >> 1;\n"
    "#else\n"
    "        r[k] = four ? (two ? (171 * a + 85 * b) >> 8 : (86 * a + 170 * b) >> 8) : (a + b + 1) >> 1;\n"
    "#endif\n"
    "    }\n"
    "    return r;\n"
    "}\n"
    "vec3 tile_sum(usampler2D t, int w, int tx, int row) {\n"
    "    vec3 acc = vec3(0.0);\n"
    "    int part = int(gl_FragCoord.y) - u_y0;\n"
    "    int c1 = (part + 1) * w / u_parts;\n"
    "    for (int c = part * w / u_parts; c < c1; c++) {\n"
    "        uvec2 blk = texelFetch(t, ivec2(c >> 2, row >> 2), 0).rg;\n"
    "        acc += decode_q(bc1_texel(blk, (row & 3) * 4 + (c & 3))) * texelFetch(u_x, ivec2(c, tx), 0).rgb;\n"
    "    }\n"
    "    return acc;\n"
    "}\n"
    "#define TILE_SAMPLER usampler2D\n"
    "#else\n"
    "vec3 tile_sum(sampler2D t, int w, int tx, int row) {\n"
    "    vec3 acc = vec3(0.0);\n"
    "    int part = int(gl_FragCoord.y) - u_y0;\n"
    "    int c1 = (part + 1) * w / u_parts;\n"
    "    for (int c = part * w / u_parts; c < c1; c++)\n"
    "        acc += decode_q(ivec3(texelFetch(t, ivec2(c, row), 0).rgb * 255.0 + 0.5)) *\n"
    "               texelFetch(u_x, ivec2(c, tx), 0).rgb;\n"
    "    return acc;\n"
    "}\n"
    "#define TILE_SAMPLER sampler2D\n"
    "#endif\n";

static const char fs_final[] =
    "#version 330 core\n"
    "uniform samplerBuffer u_direct;\n"
    "uniform isamplerBuffer u_inverse;\n"
    "uniform samplerBuffer u_emission;\n"
    "uniform samplerBuffer u_albedo;\n"
    "uniform isamplerBuffer u_row_start;\n"
    "uniform isamplerBuffer u_col;\n"
    "uniform samplerBuffer u_val;\n"
    "uniform sampler2D u_acc;\n"
    "uniform sampler2D u_x;\n"
    "uniform int u_n;\n"
    "uniform int u_w;\n"
    "uniform int u_ts;\n"
    "uniform int u_feed_direct;\n"
    "uniform int u_irradiance;\n"
    "uniform int u_has_sparse;\n"
    "uniform int u_channels;\n"
    "uniform int u_parts;\n"
    "layout(location = 0) out vec4 o;\n"
    "layout(location = 1) out vec4 o_irr;\n"
    "void main() {\n"
    "    ivec2 f = ivec2(gl_FragCoord.xy);\n"
    "    int p = f.y * u_w + f.x;\n"
    "    o_irr = vec4(0.0);\n"
    "    if (p >= u_n) { o = vec4(0.0); return; }\n"
    "    vec3 b = vec3(texelFetch(u_direct, 3 * p).r, texelFetch(u_direct, 3 * p + 1).r,\n"
    "                  texelFetch(u_direct, 3 * p + 2).r);\n"
    "    if (u_feed_direct != 0) b += texelFetch(u_emission, p).rgb;\n"
    "    int s = texelFetch(u_inverse, p).r;\n"
    "    if (s >= 0) {\n"
    "        vec3 acc = vec3(0.0);\n"
    "        for (int q = 0; q < u_parts; q++)\n"
    "            acc += texelFetch(u_acc, ivec2(s % u_ts, (s / u_ts) * u_parts + q), 0).rgb;\n"
    "        if (u_has_sparse != 0) {\n"
    "            int k1 = texelFetch(u_row_start, s + 1).r;\n"
    "            for (int k = texelFetch(u_row_start, s).r; k < k1; k++) {\n"
    "                int col = texelFetch(u_col, k).r;\n"
    "                vec3 v = u_channels == 3 ? vec3(texelFetch(u_val, 3 * k).r,\n"
    "                    texelFetch(u_val, 3 * k + 1).r, texelFetch(u_val, 3 * k + 2).r)\n"
    "                    : vec3(texelFetch(u_val, k).r);\n"
    "                acc += v * texelFetch(u_x, ivec2(col % u_ts, col / u_ts), 0).rgb;\n"
    "            }\n"
    "        }\n"
    "        vec3 al = texelFetch(u_albedo, p).rgb;\n"
    "        b += u_irradiance != 0 ? al * acc : acc;\n"
    "        vec3 q = acc / max(al, vec3(1e-4));\n"
    "        o_irr = vec4(u_irradiance != 0 ? acc : q * vec3(greaterThan(al, vec3(1e-4))), 1.0);\n"
    "    }\n"
    "    o = vec4(b, 1.0);\n"
    "}\n";

/* The irradiance volume, one z slice per draw: each fragment a cell (a
 * voxel, or with fine receivers a receiver cell), its six faces the
 * weighted sum of their patches' irradiance (the lists built at create;
 * with receivers of D + albedo x irradiance), coverage 1 where a face has
 * any. */
static const char fs_volume[] =
    "#version 330 core\n"
    "uniform isamplerBuffer u_faces;\n"
    "uniform isamplerBuffer u_list;\n"
    "uniform samplerBuffer u_weight;\n"
    "uniform sampler2D u_irr;\n"
    "uniform samplerBuffer u_direct;\n"
    "uniform samplerBuffer u_albedo;\n"
    "uniform int u_gather;\n"
    "uniform int u_w;\n"
    "uniform int u_z;\n"
    "uniform ivec3 u_dims;\n"
    "layout(location = 0) out vec4 o0;\n"
    "layout(location = 1) out vec4 o1;\n"
    "layout(location = 2) out vec4 o2;\n"
    "layout(location = 3) out vec4 o3;\n"
    "layout(location = 4) out vec4 o4;\n"
    "layout(location = 5) out vec4 o5;\n"
    "vec4 face(int lin, int axis) {\n"
    "    ivec2 r = texelFetch(u_faces, lin * 6 + axis).rg;\n"
    "    vec3 s = vec3(0.0);\n"
    "    for (int i = 0; i < r.y; i++) {\n"
    "        int p = texelFetch(u_list, r.x + i).r;\n"
    "        vec3 v = texelFetch(u_irr, ivec2(p % u_w, p / u_w), 0).rgb;\n"
    "        if (u_gather != 0)\n"
    "            v = vec3(texelFetch(u_direct, 3 * p).r, texelFetch(u_direct, 3 * p + 1).r,\n"
    "                     texelFetch(u_direct, 3 * p + 2).r) + texelFetch(u_albedo, p).rgb * v;\n"
    "        s += texelFetch(u_weight, r.x + i).r * v;\n"
    "    }\n"
    "    return r.y > 0 ? vec4(s, 1.0) : vec4(0.0);\n"
    "}\n"
    "void main() {\n"
    "    ivec2 f = ivec2(gl_FragCoord.xy);\n"
    "    int lin = f.x + u_dims.x * (f.y + u_dims.y * u_z);\n"
    "    o0 = face(lin, 0); o1 = face(lin, 1); o2 = face(lin, 2);\n"
    "    o3 = face(lin, 3); o4 = face(lin, 4); o5 = face(lin, 5);\n"
    "}\n";

static radm_result compile(radm_gl *gl, GLenum type, const char *const *parts, GLsizei count, const char *what,
                           GLuint *out, radm_error *err)
{
    GLuint sh = gl->f.CreateShader(type);
    GLint ok = 0;
    gl->f.ShaderSource(sh, count, parts, NULL);
    gl->f.CompileShader(sh);
    gl->f.GetShaderiv(sh, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[200] = {0};
        gl->f.GetShaderInfoLog(sh, (GLsizei)sizeof log - 1, NULL, log);
        for (char *c = log; *c; c++)
            if (*c == '\n') *c = ' ';
        gl->f.DeleteShader(sh);
        return radm_error_set(err, RADM_ERROR_GL, "", "shader", UINT64_MAX, "the %s shader does not compile: %s", what,
                              log);
    }
    *out = sh;
    return RADM_OK;
}

static radm_result build_program(radm_gl *gl, const char *const *fs_parts, GLsizei fs_count, const char *what,
                                 GLuint *out, radm_error *err)
{
    const char *vs_parts[1] = {vs_source};
    GLuint vs = 0, fs = 0;
    radm_result r = compile(gl, GL_VERTEX_SHADER, vs_parts, 1, "vertex", &vs, err);
    if (r != RADM_OK) return r;
    r = compile(gl, GL_FRAGMENT_SHADER, fs_parts, fs_count, what, &fs, err);
    if (r != RADM_OK) {
        gl->f.DeleteShader(vs);
        return r;
    }
    GLuint prog = gl->f.CreateProgram();
    GLint ok = 0;
    gl->f.AttachShader(prog, vs);
    gl->f.AttachShader(prog, fs);
    gl->f.LinkProgram(prog);
    gl->f.DeleteShader(vs);
    gl->f.DeleteShader(fs);
    gl->f.GetProgramiv(prog, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[200] = {0};
        gl->f.GetProgramInfoLog(prog, (GLsizei)sizeof log - 1, NULL, log);
        for (char *c = log; *c; c++)
            if (*c == '\n') *c = ' ';
        gl->f.DeleteProgram(prog);
        return radm_error_set(err, RADM_ERROR_GL, "", "shader", UINT64_MAX, "the %s program does not link: %s", what,
                              log);
    }
    *out = prog;
    return RADM_OK;
}

static void set_int(radm_gl *gl, GLuint prog, const char *name, GLint v)
{
    GLint loc = gl->f.GetUniformLocation(prog, name);
    if (loc >= 0) gl->f.Uniform1i(loc, v);
}

/* ---- objects ------------------------------------------------------------------ */

/* An RGBA32F texture, nearest, one level (not counted in the memory figure). */
static GLuint float_texture(radm_gl *gl, uint32_t w, uint32_t h, const float *data)
{
    GLuint t = 0;
    gl->f.GenTextures(1, &t);
    gl->f.BindTexture(GL_TEXTURE_2D, t);
    gl->f.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    gl->f.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    gl->f.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
    gl->f.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, (GLsizei)w, (GLsizei)h, 0, GL_RGBA, GL_FLOAT, data);
    return t;
}

/* The same, counted in radm_gl_memory_bytes (the runtime's own targets). */
static GLuint make_float_texture(radm_gl *gl, uint32_t w, uint32_t h, const float *data)
{
    gl->other_bytes += (size_t)w * h * 16;
    return float_texture(gl, w, h, data);
}

static GLuint make_fbo(radm_gl *gl, GLuint texture)
{
    GLuint f = 0;
    gl->f.GenFramebuffers(1, &f);
    gl->f.BindFramebuffer(GL_FRAMEBUFFER, f);
    gl->f.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, texture, 0);
    return f;
}

/* A buffer and a buffer texture viewing it (at least 16 bytes, so that an
 * empty part still gives a valid texture). */
static void make_tbo(radm_gl *gl, const void *data, size_t bytes, GLenum format, GLuint *buffer, GLuint *texture)
{
    static const uint32_t zeros[4] = {0, 0, 0, 0};
    if (bytes == 0) {
        data = zeros;
        bytes = sizeof zeros;
    }
    gl->f.GenBuffers(1, buffer);
    gl->f.BindBuffer(GL_TEXTURE_BUFFER, *buffer);
    gl->f.BufferData(GL_TEXTURE_BUFFER, (GLsizeiptr)bytes, data, data ? GL_STATIC_DRAW : GL_DYNAMIC_DRAW);
    gl->f.GenTextures(1, texture);
    gl->f.BindTexture(GL_TEXTURE_BUFFER, *texture);
    gl->f.TexBuffer(GL_TEXTURE_BUFFER, format, *buffer);
    gl->f.BindBuffer(GL_TEXTURE_BUFFER, 0);
    gl->other_bytes += bytes;
}

/* The engine's state that a call of the runtime would see or change, saved
 * on entry, set to what the runtime's passes need, and put back on return
 * (docs/ENGINE.md, "GL state"): an engine's wireframe toggle, a
 * GL_UNPACK_SKIP_PIXELS left set or a mipmapping sampler object on a unit
 * gave wrong light with RADM_OK. */
#define STATE_UNITS 16 /* the units the passes bind: 0..15 */
static const GLenum STATE_CAPS[] = {GL_BLEND,           GL_DEPTH_TEST,       GL_SCISSOR_TEST,
                                    GL_STENCIL_TEST,    GL_CULL_FACE,        GL_RASTERIZER_DISCARD,
                                    GL_COLOR_LOGIC_OP,  GL_FRAMEBUFFER_SRGB, GL_SAMPLE_ALPHA_TO_COVERAGE,
                                    GL_SAMPLE_COVERAGE, GL_SAMPLE_MASK,      GL_POLYGON_OFFSET_FILL,
                                    GL_CLIP_DISTANCE0,  GL_CLIP_DISTANCE1,   GL_CLIP_DISTANCE2,
                                    GL_CLIP_DISTANCE3,  GL_CLIP_DISTANCE4,   GL_CLIP_DISTANCE5,
                                    GL_CLIP_DISTANCE6,  GL_CLIP_DISTANCE7};
#define STATE_CAP_COUNT (sizeof STATE_CAPS / sizeof STATE_CAPS[0])
/* Pixel transfer: every pack and unpack parameter, set to GL's defaults. */
static const GLenum STATE_STORE[] = {
    GL_UNPACK_ALIGNMENT,    GL_PACK_ALIGNMENT,    GL_UNPACK_ROW_LENGTH,  GL_PACK_ROW_LENGTH,
    GL_UNPACK_SKIP_ROWS,    GL_PACK_SKIP_ROWS,    GL_UNPACK_SKIP_PIXELS, GL_PACK_SKIP_PIXELS,
    GL_UNPACK_IMAGE_HEIGHT, GL_PACK_IMAGE_HEIGHT, GL_UNPACK_SKIP_IMAGES, GL_PACK_SKIP_IMAGES,
    GL_UNPACK_SWAP_BYTES,   GL_PACK_SWAP_BYTES,   GL_UNPACK_LSB_FIRST,   GL_PACK_LSB_FIRST};
#define STATE_STORE_COUNT (sizeof STATE_STORE / sizeof STATE_STORE[0])

typedef struct gl_state {
    GLint draw_fbo, read_fbo, program, vao, active, viewport[4];
    GLint array_buf, pack_buf, unpack_buf, texture_buf;
    GLint polygon_mode[2];
    GLboolean color_mask[4];
    GLint blend[6]; /* src rgb, dst rgb, src alpha, dst alpha, equation rgb, equation alpha */
    GLfloat clear[4];
    GLint store[STATE_STORE_COUNT];
    GLboolean caps[STATE_CAP_COUNT];
    GLint tex_2d[STATE_UNITS], tex_3d[STATE_UNITS], tex_buffer[STATE_UNITS], sampler[STATE_UNITS];
} gl_state;

static void save_state(radm_gl *gl, gl_state *s)
{
    const gl_api *f = &gl->f;
    memset(s, 0, sizeof *s);
    f->GetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &s->draw_fbo);
    f->GetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &s->read_fbo);
    f->GetIntegerv(GL_CURRENT_PROGRAM, &s->program);
    f->GetIntegerv(GL_VERTEX_ARRAY_BINDING, &s->vao);
    f->GetIntegerv(GL_ACTIVE_TEXTURE, &s->active);
    f->GetIntegerv(GL_VIEWPORT, s->viewport);
    f->GetIntegerv(GL_ARRAY_BUFFER_BINDING, &s->array_buf);
    f->GetIntegerv(GL_PIXEL_PACK_BUFFER_BINDING, &s->pack_buf);
    f->GetIntegerv(GL_PIXEL_UNPACK_BUFFER_BINDING, &s->unpack_buf);
    f->GetIntegerv(GL_TEXTURE_BUFFER, &s->texture_buf); /* the buffer bound to the target */
    s->polygon_mode[0] = s->polygon_mode[1] = GL_FILL;
    f->GetIntegerv(GL_POLYGON_MODE, s->polygon_mode);
    f->GetBooleanv(GL_COLOR_WRITEMASK, s->color_mask);
    static const GLenum blend_q[6] = {GL_BLEND_SRC_RGB,   GL_BLEND_DST_RGB,      GL_BLEND_SRC_ALPHA,
                                      GL_BLEND_DST_ALPHA, GL_BLEND_EQUATION_RGB, GL_BLEND_EQUATION_ALPHA};
    for (int i = 0; i < 6; i++) f->GetIntegerv(blend_q[i], &s->blend[i]);
    f->GetFloatv(GL_COLOR_CLEAR_VALUE, s->clear);
    for (size_t i = 0; i < STATE_STORE_COUNT; i++) f->GetIntegerv(STATE_STORE[i], &s->store[i]);
    for (size_t i = 0; i < STATE_CAP_COUNT; i++) s->caps[i] = f->IsEnabled(STATE_CAPS[i]);
    for (GLuint u = 0; u < STATE_UNITS; u++) {
        f->ActiveTexture(GL_TEXTURE0 + u);
        f->GetIntegerv(GL_TEXTURE_BINDING_2D, &s->tex_2d[u]);
        f->GetIntegerv(GL_TEXTURE_BINDING_3D, &s->tex_3d[u]);
        f->GetIntegerv(GL_TEXTURE_BINDING_BUFFER, &s->tex_buffer[u]);
        f->GetIntegerv(GL_SAMPLER_BINDING, &s->sampler[u]);
        f->BindSampler(u, 0); /* the textures' own filters */
    }
    /* what the passes assume */
    for (size_t i = 0; i < STATE_CAP_COUNT; i++) f->Disable(STATE_CAPS[i]);
    for (size_t i = 0; i < STATE_STORE_COUNT; i++) f->PixelStorei(STATE_STORE[i], i < 2 ? 4 : 0);
    f->BindBuffer(GL_PIXEL_PACK_BUFFER, 0);
    f->BindBuffer(GL_PIXEL_UNPACK_BUFFER, 0);
    f->PolygonMode(GL_FRONT_AND_BACK, GL_FILL);
    f->ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
}

static void restore_state(radm_gl *gl, const gl_state *s)
{
    const gl_api *f = &gl->f;
    for (GLuint u = 0; u < STATE_UNITS; u++) {
        f->ActiveTexture(GL_TEXTURE0 + u);
        f->BindTexture(GL_TEXTURE_2D, (GLuint)s->tex_2d[u]);
        f->BindTexture(GL_TEXTURE_3D, (GLuint)s->tex_3d[u]);
        f->BindTexture(GL_TEXTURE_BUFFER, (GLuint)s->tex_buffer[u]);
        f->BindSampler(u, (GLuint)s->sampler[u]);
    }
    f->BindFramebuffer(GL_DRAW_FRAMEBUFFER, (GLuint)s->draw_fbo);
    f->BindFramebuffer(GL_READ_FRAMEBUFFER, (GLuint)s->read_fbo);
    f->UseProgram((GLuint)s->program);
    f->BindVertexArray((GLuint)s->vao);
    f->ActiveTexture((GLenum)s->active);
    f->Viewport(s->viewport[0], s->viewport[1], s->viewport[2], s->viewport[3]);
    f->BindBuffer(GL_ARRAY_BUFFER, (GLuint)s->array_buf);
    f->BindBuffer(GL_PIXEL_PACK_BUFFER, (GLuint)s->pack_buf);
    f->BindBuffer(GL_PIXEL_UNPACK_BUFFER, (GLuint)s->unpack_buf);
    f->BindBuffer(GL_TEXTURE_BUFFER, (GLuint)s->texture_buf);
    f->PolygonMode(GL_FRONT_AND_BACK, (GLenum)s->polygon_mode[0]);
    f->ColorMask(s->color_mask[0], s->color_mask[1], s->color_mask[2], s->color_mask[3]);
    f->BlendFuncSeparate((GLenum)s->blend[0], (GLenum)s->blend[1], (GLenum)s->blend[2], (GLenum)s->blend[3]);
    f->BlendEquationSeparate((GLenum)s->blend[4], (GLenum)s->blend[5]);
    f->ClearColor(s->clear[0], s->clear[1], s->clear[2], s->clear[3]);
    for (size_t i = 0; i < STATE_STORE_COUNT; i++) f->PixelStorei(STATE_STORE[i], s->store[i]);
    for (size_t i = 0; i < STATE_CAP_COUNT; i++) {
        if (s->caps[i])
            f->Enable(STATE_CAPS[i]);
        else
            f->Disable(STATE_CAPS[i]);
    }
}

static void bind_unit(radm_gl *gl, GLuint unit, GLenum target, GLuint texture)
{
    gl->f.ActiveTexture(GL_TEXTURE0 + unit);
    gl->f.BindTexture(target, texture);
}

/* ---- create ------------------------------------------------------------------- */

/* ---- the driver's BC1 rule ------------------------------------------------------ */

/* 64 blocks (a 32 x 32 texture) that tell the four rules apart: the
 * interpolated entries of both modes at many endpoint pairs (a fixed
 * pseudo-random sequence), plus equal endpoints, the extremes and 3-colour
 * blocks. Every texel's code (round(v * 255)) is read back. */
#define PROBE_W      32
#define PROBE_BLOCKS ((PROBE_W / 4) * (PROBE_W / 4))
static const char fs_probe[] =
    "#version 330 core\n"
    "uniform sampler2D u_t;\n"
    "layout(location = 0) out vec4 o;\n"
    "void main() {\n"
    "    o = vec4(floor(texelFetch(u_t, ivec2(gl_FragCoord.xy), 0).rgb * 255.0 + 0.5), 1.0);\n"
    "}\n";

static void probe_blocks(uint8_t blocks[PROBE_BLOCKS][8])
{
    uint32_t s = 0x2545F491u;
    for (int b = 0; b < PROBE_BLOCKS; b++) {
        for (int k = 0; k < 8; k++) {
            s = s * 1664525u + 1013904223u;
            blocks[b][k] = (uint8_t)(s >> 24);
        }
        uint16_t c0 = (uint16_t)(blocks[b][0] | blocks[b][1] << 8), c1 = (uint16_t)(blocks[b][2] | blocks[b][3] << 8);
        if (b % 2 == 0 && c0 < c1) {
            uint16_t t = c0;
            c0 = c1;
            c1 = t;
        } /* 4-colour */
        if (b % 2 == 1 && c0 > c1) {
            uint16_t t = c0;
            c0 = c1;
            c1 = t;
        } /* 3-colour */
        if (b == 0) {
            c0 = 0xFFFFu;
            c1 = 0x0000u;
        }
        if (b == 1) {
            c0 = 0x0000u;
            c1 = 0xFFFFu;
        }
        if (b == 2) c1 = c0;
        blocks[b][0] = (uint8_t)c0;
        blocks[b][1] = (uint8_t)(c0 >> 8);
        blocks[b][2] = (uint8_t)c1;
        blocks[b][3] = (uint8_t)(c1 >> 8);
    }
}

/* Decodes the probe on this GL and counts, per rule, the channel values it
 * decodes otherwise. Leaves gl->driver_rule 0 when no rule matches or the
 * probe cannot run; never fails the create. Called inside upload's saved
 * state, with the VAO bound. */
static radm_result probe_rule(radm_gl *gl, radm_error *err)
{
    uint8_t blocks[PROBE_BLOCKS][8];
    probe_blocks(blocks);
    float *texels = radm_rt_alloc_zero_(&gl->al, (size_t)PROBE_W * PROBE_W, 16);
    GLuint prog = 0, tex = 0, target = 0, fbo = 0;
    radm_error ignore = {0};
    gl->driver_rule = RADM_BC1_DECODER_INVALID;
    if (!texels) return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "BC1 probe", UINT64_MAX, "out of memory");
    const char *parts[1] = {fs_probe};
    if (build_program(gl, parts, 1, "BC1 probe", &prog, &ignore) == RADM_OK) {
        gl->f.GenTextures(1, &tex);
        gl->f.ActiveTexture(GL_TEXTURE0);
        gl->f.BindTexture(GL_TEXTURE_2D, tex);
        gl->f.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        gl->f.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
        gl->f.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
        gl->f.CompressedTexImage2D(GL_TEXTURE_2D, 0, GL_COMPRESSED_RGB_S3TC_DXT1_EXT, PROBE_W, PROBE_W, 0,
                                   (GLsizei)sizeof blocks, blocks);
        const size_t keep = gl->other_bytes;
        target = make_float_texture(gl, PROBE_W, PROBE_W, NULL);
        gl->other_bytes = keep; /* deleted below */
        fbo = make_fbo(gl, target);
        if (gl->f.CheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE) {
            gl->f.Viewport(0, 0, PROBE_W, PROBE_W);
            gl->f.ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
            gl->f.UseProgram(prog);
            set_int(gl, prog, "u_t", 0);
            gl->f.ActiveTexture(GL_TEXTURE0);
            gl->f.BindTexture(GL_TEXTURE_2D, tex);
            gl->f.DrawArrays(GL_TRIANGLES, 0, 3);
            gl->f.PixelStorei(GL_PACK_ALIGNMENT, 4);
            gl->f.ReadPixels(0, 0, PROBE_W, PROBE_W, GL_RGBA, GL_FLOAT, texels);
            if (gl->f.GetError() == GL_NO_ERROR) {
                gl->probe_values = PROBE_BLOCKS * 16 * 3;
                for (int rule = RADM_BC1_DECODER_D3D10; rule < RADM_BC1_DECODER_MAX_ENUM; rule++) {
                    uint32_t bad = 0;
                    for (int b = 0; b < PROBE_BLOCKS; b++) {
                        uint8_t rgb[16][3];
                        radm_bc1_decode_block(blocks[b], (radm_bc1_decoder)rule, rgb);
                        const int bx = b % (PROBE_W / 4), by = b / (PROBE_W / 4);
                        for (int t = 0; t < 16; t++) {
                            const float *v =
                                texels + ((size_t)(by * 4 + t / 4) * PROBE_W + (size_t)(bx * 4 + t % 4)) * 4;
                            for (int c = 0; c < 3; c++) bad += v[c] != (float)rgb[t][c];
                        }
                    }
                    gl->probe_mismatch[rule] = bad;
                }
                /* the file's rule when the driver follows it, else the first that fits */
                if (radm_bc1_decoder_valid((int)gl->file_rule) && gl->probe_mismatch[gl->file_rule] == 0)
                    gl->driver_rule = gl->file_rule;
                for (int rule = RADM_BC1_DECODER_D3D10; rule < RADM_BC1_DECODER_MAX_ENUM && !gl->driver_rule; rule++)
                    if (gl->probe_mismatch[rule] == 0) gl->driver_rule = (radm_bc1_decoder)rule;
            }
        }
    }
    for (int i = 0; i < 64 && gl->f.GetError() != GL_NO_ERROR; i++) {}
    if (fbo) gl->f.DeleteFramebuffers(1, &fbo);
    if (target) gl->f.DeleteTextures(1, &target);
    if (tex) gl->f.DeleteTextures(1, &tex);
    if (prog) gl->f.DeleteProgram(prog);
    radm_rt_release_(&gl->al, texels);
    return RADM_OK;
}

/* The irradiance volume's objects: the faces' patch lists (each face's
 * first entry and count, the patches, their area over the face's), the six
 * 3-D textures and the framebuffer their slices are drawn into. A grid the
 * GL cannot hold leaves the volume out (volume_ok 0), not the runtime. */
static void *faces_calloc(const void *ctx, size_t count, size_t size)
{
    return radm_rt_alloc_zero_((const radm_allocator *)ctx, count, size);
}

static void faces_free(const void *ctx, void *ptr) { radm_rt_release_((const radm_allocator *)ctx, ptr); }

static radm_result upload_volume(radm_gl *gl, const radm_asset *a, radm_error *err)
{
    const radm_meta *m = &a->meta;
    GLint max3d = 0, max_tbo = 0, max_draw = 0;
    gl->f.GetIntegerv(GL_MAX_3D_TEXTURE_SIZE, &max3d);
    gl->f.GetIntegerv(GL_MAX_TEXTURE_BUFFER_SIZE, &max_tbo);
    gl->f.GetIntegerv(GL_MAX_DRAW_BUFFERS, &max_draw);
    const uint64_t sub = a->receiver_count ? a->receiver_subdiv : 1;
    const uint32_t dims[3] = {(uint32_t)(m->grid_dims[0] * sub), (uint32_t)(m->grid_dims[1] * sub),
                              (uint32_t)(m->grid_dims[2] * sub)};
    const uint64_t voxels = (uint64_t)dims[0] * dims[1] * dims[2];
    for (int k = 0; k < 3; k++)
        if (dims[k] == 0 || dims[k] > (uint32_t)max3d) return RADM_OK;
    if (voxels * 6 > (uint64_t)max_tbo || voxels > RADM_VOLUME_MAX_VOXELS || max_draw < 6) return RADM_OK;
    const size_t faces = (size_t)voxels * 6;
    /* the same face lists as the CPU volume (volume_faces.h: the patch
     * faces', or the file's fine receivers), as buffer textures: per slot
     * (first entry, count), per entry the patch and its weight */
    radm_faces_ fr, fl;
    const radm_faces_mem_ heap = {faces_calloc, faces_free, &gl->al};
    radm_result lr = radm_faces_build_(a, &heap, 1, &fr, err);
    if (lr != RADM_OK) return lr;
    /* one pass per slot: the receivers' ring as lists of its own (the
     * voxel faces' lists have their ring in them already: no copy) */
    if (fr.rings) {
        lr = radm_faces_with_ring_(&fr, &heap, &fl, err);
        radm_faces_free_(&heap, &fr);
        if (lr != RADM_OK) return lr;
    } else {
        fl = fr;
    }
    const int gather = fl.gather;
    if ((uint64_t)fl.entries > (uint64_t)max_tbo ||
        fl.entries > (uint32_t)INT32_MAX) { /* no volume, as for a big grid */
        radm_faces_free_(&heap, &fl);
        return RADM_OK;
    }
    int32_t *range = radm_rt_alloc_zero_(&gl->al, faces, 2 * sizeof(int32_t));
    if (!range) {
        radm_faces_free_(&heap, &fl);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "irradiance volume", UINT64_MAX, "out of memory");
    }
    for (uint32_t i = 0; i < fl.slots; i++) {
        range[fl.slot[i] * 2] = (int32_t)fl.first[i];
        range[fl.slot[i] * 2 + 1] = (int32_t)(fl.first[i + 1] - fl.first[i]);
    }
    make_tbo(gl, range, faces * 8, GL_RG32I, &gl->buf_faces, &gl->tbo_faces);
    make_tbo(gl, fl.patch, (size_t)fl.entries * 4, GL_R32I, &gl->buf_list, &gl->tbo_list);
    make_tbo(gl, fl.weight, (size_t)fl.entries * 4, GL_R32F, &gl->buf_weight, &gl->tbo_weight);
    radm_rt_release_(&gl->al, range);
    radm_faces_free_(&heap, &fl);
    gl->f.GenTextures(6, gl->tex_vol);
    for (int i = 0; i < 6; i++) {
        gl->f.BindTexture(GL_TEXTURE_3D, gl->tex_vol[i]);
        gl->f.TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        gl->f.TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        gl->f.TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        gl->f.TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        gl->f.TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_WRAP_R, GL_CLAMP_TO_EDGE);
        gl->f.TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAX_LEVEL, 0);
        gl->f.TexImage3D(GL_TEXTURE_3D, 0, GL_RGBA16F, (GLsizei)dims[0], (GLsizei)dims[1], (GLsizei)dims[2], 0, GL_RGBA,
                         GL_FLOAT, NULL);
        gl->other_bytes += (size_t)voxels * 8;
    }
    gl->f.BindTexture(GL_TEXTURE_3D, 0);
    gl->f.GenFramebuffers(1, &gl->fbo_vol);
    gl->f.BindFramebuffer(GL_FRAMEBUFFER, gl->fbo_vol);
    for (int i = 0; i < 6; i++)
        gl->f.FramebufferTextureLayer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0 + (GLenum)i, gl->tex_vol[i], 0, 0);
    if (gl->f.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) return RADM_OK;
    const char *parts[1] = {fs_volume};
    radm_result r = build_program(gl, parts, 1, "volume", &gl->prog_volume, err);
    if (r != RADM_OK) return r;
    gl->f.UseProgram(gl->prog_volume);
    set_int(gl, gl->prog_volume, "u_faces", 0);
    set_int(gl, gl->prog_volume, "u_list", 1);
    set_int(gl, gl->prog_volume, "u_weight", 2);
    set_int(gl, gl->prog_volume, "u_irr", 3);
    set_int(gl, gl->prog_volume, "u_direct", 4);
    set_int(gl, gl->prog_volume, "u_albedo", 5);
    set_int(gl, gl->prog_volume, "u_gather", gather);
    set_int(gl, gl->prog_volume, "u_w", (GLint)gl->out_w);
    GLint loc = gl->f.GetUniformLocation(gl->prog_volume, "u_dims");
    if (loc >= 0) gl->f.Uniform3i(loc, (GLint)dims[0], (GLint)dims[1], (GLint)dims[2]);
    gl->f.UseProgram(0);
    for (int k = 0; k < 3; k++) {
        gl->vol_dims[k] = dims[k];
        gl->vol_origin[k] = m->grid_origin[k];
        gl->vol_extent[k] = (float)((double)m->grid_dims[k] * m->voxel_size);
    }
    gl->volume_ok = 1;
    return check_gl_error(gl, "irradiance volume", err);
}

/* Dense tiles: straight from the asset's bytes. */
static radm_result upload_tiles(radm_gl *gl, const radm_asset *a, radm_error *err)
{
    radm_result r;
    uint32_t k = 0;
    for (uint32_t ty = 0; ty < gl->tiles_y; ty++) {
        gl->row_first[ty] = k;
        for (uint32_t tx = 0; tx < gl->tiles_x; tx++) {
            size_t bytes = 0;
            uint32_t w = 0, h = 0;
            const uint8_t *blocks = radm_tile_blocks(a, tx, ty, &bytes);
            if (!blocks) continue;
            radm_tile_extent(a, tx, ty, &w, &h);
            GLuint t = 0;
            GLint compressed = 0, size = 0;
            gl->f.GenTextures(1, &t);
            gl->f.BindTexture(GL_TEXTURE_2D, t);
            gl->f.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
            gl->f.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
            gl->f.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
            gl->tile_textures[(size_t)ty * gl->tiles_x + tx] = t;
            if (decodes_in_shader(gl)) {
                /* one texel per block: (c0 | c1 << 16, the indices), as the
                 * 8 bytes lie in memory on a little-endian host */
                const uint32_t bw = (w + 3) / 4, bh = (h + 3) / 4;
                if ((size_t)bw * bh * 8 != bytes)
                    return radm_error_set(err, RADM_ERROR_INCONSISTENT, "", "tile", UINT64_MAX,
                                          "tile (%u, %u): %zu bytes for %u x %u blocks", tx, ty, bytes, bw, bh);
                gl->f.TexImage2D(GL_TEXTURE_2D, 0, GL_RG32UI, (GLsizei)bw, (GLsizei)bh, 0, GL_RG_INTEGER,
                                 GL_UNSIGNED_INT, blocks);
                if ((r = check_gl_error(gl, "glTexImage2D (raw BC1 blocks)", err)) != RADM_OK) return r;
                size = (GLint)bytes;
            } else {
                gl->f.CompressedTexImage2D(GL_TEXTURE_2D, 0, GL_COMPRESSED_RGB_S3TC_DXT1_EXT, (GLsizei)w, (GLsizei)h, 0,
                                           (GLsizei)bytes, blocks);
                gl->f.GetTexLevelParameteriv(GL_TEXTURE_2D, 0, GL_TEXTURE_COMPRESSED, &compressed);
                gl->f.GetTexLevelParameteriv(GL_TEXTURE_2D, 0, GL_TEXTURE_COMPRESSED_IMAGE_SIZE, &size);
                if ((r = check_gl_error(gl, "glCompressedTexImage2D", err)) != RADM_OK) return r;
                if (!compressed)
                    return radm_error_set(err, RADM_ERROR_GL, "", "tile", UINT64_MAX,
                                          "tile (%u, %u) was not kept compressed by the GL", tx, ty);
            }
            gl->dense_bytes += (size_t)size;
            gl->row_tiles[k].texture = t;
            gl->row_tiles[k].tx = tx;
            gl->row_tiles[k].width = w;
            k++;
        }
    }
    gl->row_first[gl->tiles_y] = k;
    return RADM_OK;
}

/* Log tables: texel q = (R, G, B) decoded value of code q. */
static void upload_lut(radm_gl *gl, const radm_meta *meta)
{
    float lut[3][256], texels[256 * 4];
    memset(lut, 0, sizeof lut);
    for (uint32_t c = 0; c < 3; c++)
        if (c < gl->channels) radm_logcode_table(meta->channel[c].vmax, meta->channel[c].log_range, &lut[c][0]);
    for (int q = 0; q < 256; q++) {
        for (int c = 0; c < 3; c++) texels[q * 4 + c] = gl->channels == 3 ? lut[c][q] : lut[0][q];
        texels[q * 4 + 3] = 0.0f;
    }
    gl->tex_lut = make_float_texture(gl, 256, 1, texels);
}

/* The passes' render targets: x, the accumulator, the output with the
 * irradiance as its second attachment. */
static radm_result make_targets(radm_gl *gl, radm_error *err)
{
    /* At least one texel row, so that an empty matrix (M = 0) still has
     * complete targets. */
    gl->tex_x = make_float_texture(gl, gl->ts, gl->tiles_y ? gl->tiles_y : 1, NULL);
    gl->tex_acc = make_float_texture(gl, gl->ts, gl->tiles_y ? gl->tiles_y * gl->parts : 1, NULL);
    gl->tex_out = make_float_texture(gl, gl->out_w, gl->out_h, NULL);
    gl->fbo_x = make_fbo(gl, gl->tex_x);
    gl->fbo_acc = make_fbo(gl, gl->tex_acc);
    gl->tex_irr = make_float_texture(gl, gl->out_w, gl->out_h, NULL);
    gl->fbo_out = make_fbo(gl, gl->tex_out);
    gl->f.BindFramebuffer(GL_FRAMEBUFFER, gl->fbo_out);
    gl->f.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_TEXTURE_2D, gl->tex_irr, 0);
    if (gl->f.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        return gl_fail(err, "framebuffer", "%s", "a GL_RGBA32F texture is not a complete render target");
    return RADM_OK;
}

/* Buffers: the permutation both ways, emission, albedo. */
static radm_result upload_patch_buffers(radm_gl *gl, const radm_asset *a, radm_error *err)
{
    int32_t *inverse = radm_rt_alloc_zero_(&gl->al, gl->n, 4);
    float *emission = radm_rt_alloc_zero_(&gl->al, gl->n, 16), *albedo = radm_rt_alloc_zero_(&gl->al, gl->n, 16);
    if (!inverse || !emission || !albedo) {
        radm_rt_release_(&gl->al, inverse);
        radm_rt_release_(&gl->al, emission);
        radm_rt_release_(&gl->al, albedo);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "runtime", UINT64_MAX, "out of memory");
    }
    for (uint32_t p = 0; p < gl->n; p++) {
        inverse[p] = -1;
        for (int c = 0; c < 3; c++) {
            emission[p * 4 + c] = a->patches[p].emission[c];
            albedo[p * 4 + c] = a->patches[p].albedo[c];
        }
        emission[p * 4 + 3] = albedo[p * 4 + 3] = 0.0f;
    }
    for (uint32_t s = 0; s < gl->m; s++) inverse[a->perm[s]] = (int32_t)s;
    make_tbo(gl, a->perm, (size_t)gl->m * 4, GL_R32I, &gl->buf_perm, &gl->tbo_perm);
    make_tbo(gl, inverse, (size_t)gl->n * 4, GL_R32I, &gl->buf_inverse, &gl->tbo_inverse);
    make_tbo(gl, emission, (size_t)gl->n * 16, GL_RGBA32F, &gl->buf_emission, &gl->tbo_emission);
    make_tbo(gl, albedo, (size_t)gl->n * 16, GL_RGBA32F, &gl->buf_albedo, &gl->tbo_albedo);
    radm_rt_release_(&gl->al, inverse);
    radm_rt_release_(&gl->al, emission);
    radm_rt_release_(&gl->al, albedo);
    return RADM_OK;
}

/* The sparse part, or empty buffers in its place so that the final pass's
 * samplers are complete. */
static void upload_sparse(radm_gl *gl, const radm_asset *a)
{
    if (a->has_sparse) {
        make_tbo(gl, a->sparse_row_start, (size_t)(gl->m + 1) * 4, GL_R32I, &gl->buf_row_start, &gl->tbo_row_start);
        make_tbo(gl, a->sparse_col, (size_t)a->sparse_nnz * 4, GL_R32I, &gl->buf_col, &gl->tbo_col);
        make_tbo(gl, a->sparse_value, (size_t)a->sparse_nnz * 4 * gl->channels, GL_R32F, &gl->buf_val, &gl->tbo_val);
    } else {
        make_tbo(gl, NULL, 0, GL_R32I, &gl->buf_row_start, &gl->tbo_row_start);
        make_tbo(gl, NULL, 0, GL_R32I, &gl->buf_col, &gl->tbo_col);
        make_tbo(gl, NULL, 0, GL_R32F, &gl->buf_val, &gl->tbo_val);
    }
}

/* The matrix pass: one sampler per slot, the slots' sums unrolled. */
static radm_result build_matrix_program(radm_gl *gl, radm_error *err)
{
    char decls[SLOTS * 40], calls[SLOTS * 96 + 128];
    size_t dl = 0, cl = 0;
    for (int s = 0; s < SLOTS; s++) {
        dl += (size_t)snprintf(decls + dl, sizeof decls - dl, "uniform TILE_SAMPLER u_tile%d;\n", s);
    }
    cl += (size_t)snprintf(calls + cl, sizeof calls - cl,
                           "void main() {\n    int row = int(gl_FragCoord.x);\n    vec3 acc = vec3(0.0);\n");
    for (int s = 0; s < SLOTS; s++)
        cl +=
            (size_t)snprintf(calls + cl, sizeof calls - cl,
                             "    if (u_count > %d) acc += tile_sum(u_tile%d, u_w[%d], u_tx[%d], row);\n", s, s, s, s);
    snprintf(calls + cl, sizeof calls - cl, "    o = vec4(acc, 0.0);\n}\n");
    /* #version must come first: the grey switch goes after it. */
    const char *head_rest = strchr(fs_dense_head, '\n') + 1;
    char rule[64] = "\n";
    if (decodes_in_shader(gl))
        snprintf(rule, sizeof rule, "#define RADM_SHADER_BC1 1\n#define RADM_RULE %d\n", (int)gl->file_rule);
    const char *parts[6] = {
        "#version 330 core\n", gl->channels == 1 ? "#define RADM_GREY 1\n" : "\n", rule, head_rest, decls, calls};
    return build_program(gl, parts, 6, "matrix", &gl->prog_dense, err);
}

/* Programs. */
static radm_result build_programs(radm_gl *gl, radm_error *err)
{
    radm_result r;
    {
        const char *parts[1] = {fs_gather};
        if ((r = build_program(gl, parts, 1, "gather", &gl->prog_gather, err)) != RADM_OK) return r;
    }
    {
        const char *parts[1] = {fs_final};
        if ((r = build_program(gl, parts, 1, "final", &gl->prog_final, err)) != RADM_OK) return r;
    }
    return build_matrix_program(gl, err);
}

/* Each program's samplers on their texture units, and its constants. */
static void set_uniforms(radm_gl *gl)
{
    gl->f.UseProgram(gl->prog_gather);
    set_int(gl, gl->prog_gather, "u_direct", 0);
    set_int(gl, gl->prog_gather, "u_perm", 1);
    set_int(gl, gl->prog_gather, "u_m", (GLint)gl->m);
    set_int(gl, gl->prog_gather, "u_ts", (GLint)gl->ts);
    gl->f.UseProgram(gl->prog_dense);
    set_int(gl, gl->prog_dense, "u_x", 0);
    set_int(gl, gl->prog_dense, "u_lut", 1);
    for (int s = 0; s < SLOTS; s++) {
        char name[32];
        snprintf(name, sizeof name, "u_tile%d", s);
        set_int(gl, gl->prog_dense, name, 2 + s);
    }
    gl->loc_count = gl->f.GetUniformLocation(gl->prog_dense, "u_count");
    gl->loc_w = gl->f.GetUniformLocation(gl->prog_dense, "u_w");
    gl->loc_tx = gl->f.GetUniformLocation(gl->prog_dense, "u_tx");
    gl->loc_y0 = gl->f.GetUniformLocation(gl->prog_dense, "u_y0");
    set_int(gl, gl->prog_dense, "u_parts", (GLint)gl->parts);
    gl->f.UseProgram(gl->prog_final);
    set_int(gl, gl->prog_final, "u_direct", 0);
    set_int(gl, gl->prog_final, "u_inverse", 1);
    set_int(gl, gl->prog_final, "u_emission", 2);
    set_int(gl, gl->prog_final, "u_row_start", 3);
    set_int(gl, gl->prog_final, "u_col", 4);
    set_int(gl, gl->prog_final, "u_val", 5);
    set_int(gl, gl->prog_final, "u_acc", 6);
    set_int(gl, gl->prog_final, "u_x", 7);
    set_int(gl, gl->prog_final, "u_albedo", 8);
    set_int(gl, gl->prog_final, "u_irradiance", (GLint)gl->irradiance_form);
    set_int(gl, gl->prog_final, "u_n", (GLint)gl->n);
    set_int(gl, gl->prog_final, "u_w", (GLint)gl->out_w);
    set_int(gl, gl->prog_final, "u_ts", (GLint)gl->ts);
    set_int(gl, gl->prog_final, "u_feed_direct", (GLint)gl->feed_direct);
    set_int(gl, gl->prog_final, "u_has_sparse", gl->has_sparse);
    set_int(gl, gl->prog_final, "u_channels", (GLint)gl->channels);
    set_int(gl, gl->prog_final, "u_parts", (GLint)gl->parts);
    gl->f.UseProgram(0);
}

static radm_result upload(radm_gl *gl, const radm_asset *a, radm_error *err)
{
    radm_result r;
    gl->f.BindBuffer(GL_PIXEL_UNPACK_BUFFER, 0);
    gl->f.PixelStorei(GL_UNPACK_ALIGNMENT, 4);
    gl->f.ActiveTexture(GL_TEXTURE0);
    if ((r = upload_tiles(gl, a, err)) != RADM_OK) return r;
    upload_lut(gl, &a->meta);
    if ((r = make_targets(gl, err)) != RADM_OK) return r;
    if ((r = upload_patch_buffers(gl, a, err)) != RADM_OK) return r;
    upload_sparse(gl, a);
    make_tbo(gl, NULL, (size_t)gl->n * 12, GL_R32F, &gl->buf_direct, &gl->tbo_direct);
    gl->attached_direct = gl->buf_direct;
    if ((r = check_gl_error(gl, "upload", err)) != RADM_OK) return r;
    if ((r = build_programs(gl, err)) != RADM_OK) return r;
    set_uniforms(gl);
    if ((r = check_gl_error(gl, "shader setup", err)) != RADM_OK) return r;
    return upload_volume(gl, a, err);
}

radm_result radm_gl_create(const radm_asset *asset, radm_gl_get_proc get_proc, void *user, radm_gl **out,
                           radm_error *err)
{
    return radm_gl_create_with(asset, get_proc, user, NULL, out, err);
}

radm_result radm_gl_create_with(const radm_asset *asset, radm_gl_get_proc get_proc, void *user,
                                const radm_allocator *allocator, radm_gl **out, radm_error *err)
{
    if (!asset || !get_proc || !out)
        return radm_rt_null_(err, "radm_gl_create", !asset ? "asset" : !get_proc ? "get_proc" : "out");
    *out = NULL;
    const radm_meta *meta = &asset->meta;
    /* What needs no GL first. */
    if (meta->dense_codec != RADM_CODEC_BC1 || (meta->channel_count != 1 && meta->channel_count != 3) ||
        (meta->feed != RADM_FEED_DIRECT && meta->feed != RADM_FEED_EMISSION))
        return radm_error_set(err, RADM_ERROR_UNSUPPORTED, "", "section META", UINT64_MAX,
                              "codec %u, %u channels, feed %u: not what this runtime evaluates", meta->dense_codec,
                              meta->channel_count, meta->feed);
    if (meta->patch_count > (uint32_t)INT32_MAX / 4u)
        return radm_error_set(err, RADM_ERROR_TOO_LARGE, "", "section META", UINT64_MAX,
                              "%u patches: too many for 32-bit GL indices", meta->patch_count);

    radm_gl probe;
    memset(&probe, 0, sizeof probe);
    if (find_context(&probe, get_proc, user) == 0)
        return radm_error_set(err, RADM_ERROR_STATE, "", "radm_gl_create", UINT64_MAX, "no GL context is current");
    gl_api f;
    memset(&f, 0, sizeof f);
    const char *missing = gl_api_load(&f, get_proc, user);
    if (missing) return gl_fail(err, "GL", "the GL function %s is missing (needs OpenGL 3.3)", missing);

    for (int i = 0; i < 64 && f.GetError() != GL_NO_ERROR; i++) {}
    const char *version = (const char *)f.GetString(GL_VERSION);
    const char *renderer = (const char *)f.GetString(GL_RENDERER);
    int major = 0, minor = 0;
    if (!version || sscanf(version, "%d.%d", &major, &minor) != 2)
        return gl_fail(err, "GL", "GL_VERSION '%s' is not desktop OpenGL (needs 3.3 core)",
                       version ? version : "(none)");
    if (major < 3 || (major == 3 && minor < 3)) return gl_fail(err, "GL", "OpenGL %s is older than 3.3", version);
    if (!has_s3tc(&f))
        return gl_fail(err, "GL",
                       "BC1 textures are not supported: no GL_EXT_texture_compression_s3tc and no "
                       "GL_COMPRESSED_RGB_S3TC_DXT1_EXT in GL_COMPRESSED_TEXTURE_FORMATS (%s)",
                       renderer ? renderer : "unknown renderer");
    GLint max_tex = 0, max_tbo = 0, units = 0;
    f.GetIntegerv(GL_MAX_TEXTURE_SIZE, &max_tex);
    f.GetIntegerv(GL_MAX_TEXTURE_BUFFER_SIZE, &max_tbo);
    f.GetIntegerv(GL_MAX_TEXTURE_IMAGE_UNITS, &units);
    const uint32_t n = meta->patch_count, m = meta->matrix_size, ts = meta->tile_size;
    const uint32_t out_w = n < OUT_WIDTH_MAX ? n : OUT_WIDTH_MAX;
    const uint32_t out_h = (n + out_w - 1) / out_w;
    uint64_t need_tbo = (uint64_t)n * 3;
    if (asset->has_sparse && (uint64_t)asset->sparse_nnz * meta->channel_count > need_tbo)
        need_tbo = (uint64_t)asset->sparse_nnz * meta->channel_count;
    if ((uint64_t)m + 1 > need_tbo) need_tbo = (uint64_t)m + 1;
    /* Each row's columns of a tile are split over `parts` fragments (summed in
     * the last pass), so that a draw has enough fragments to fill a GPU. */
    uint32_t parts = ts / 16;
    parts = parts < 1 ? 1 : parts > 16 ? 16 : parts;
    char why[160];
    if ((uint32_t)max_tex < ts || (uint64_t)max_tex < (uint64_t)asset->tiles_y * parts || (uint32_t)max_tex < out_h) {
        snprintf(why, sizeof why, "GL_MAX_TEXTURE_SIZE %d is below the tile size %u or the target heights (%u, %u)",
                 max_tex, ts, asset->tiles_y * parts, out_h);
        return gl_fail(err, "GL", "%s", why);
    }
    if ((uint64_t)max_tbo < need_tbo) {
        snprintf(why, sizeof why, "GL_MAX_TEXTURE_BUFFER_SIZE %d is below the %llu texels needed", max_tbo,
                 (unsigned long long)need_tbo);
        return gl_fail(err, "GL", "%s", why);
    }
    if (units < 16) {
        snprintf(why, sizeof why, "GL_MAX_TEXTURE_IMAGE_UNITS %d is below 16", units);
        return gl_fail(err, "GL", "%s", why);
    }

    radm_allocator al;
    radm_result ar = radm_rt_allocator_take_(allocator, &al, err);
    if (ar != RADM_OK) return ar;
    radm_gl *gl = radm_rt_alloc_zero_(&al, 1, sizeof *gl);
    if (!gl) return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "runtime", UINT64_MAX, "out of memory");
    gl->f = f;
    gl->al = al;
    gl->current = probe.current;
    gl->context = probe.context;
    gl->n = n;
    gl->m = m;
    gl->mp = asset->padded_size;
    gl->ts = ts;
    gl->tiles_x = asset->tiles_x;
    gl->tiles_y = asset->tiles_y;
    gl->channels = meta->channel_count;
    gl->feed_direct = meta->feed == RADM_FEED_DIRECT;
    gl->irradiance_form = meta->transfer == RADM_TRANSFER_IRRADIANCE;
    gl->file_rule = (radm_bc1_decoder)meta->bc1_decoder;
    gl->has_sparse = asset->has_sparse;
    gl->out_w = out_w;
    gl->out_h = out_h;
    gl->parts = parts;
    snprintf(gl->renderer, sizeof gl->renderer, "%s", renderer ? renderer : "");
    snprintf(gl->version, sizeof gl->version, "%s", version);
    gl->tile_textures = radm_rt_alloc_zero_(&al, (size_t)gl->tiles_x * gl->tiles_y + 1, sizeof *gl->tile_textures);
    gl->row_tiles = radm_rt_alloc_zero_(&al, (size_t)gl->tiles_x * gl->tiles_y + 1, sizeof *gl->row_tiles);
    gl->row_first = radm_rt_alloc_zero_(&al, (size_t)gl->tiles_y + 1, sizeof *gl->row_first);
    gl->readback = radm_rt_alloc_zero_(&al, (size_t)out_w * out_h, 16);
    if (!gl->tile_textures || !gl->row_tiles || !gl->row_first || !gl->readback) {
        radm_gl_destroy(gl);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "runtime", UINT64_MAX, "out of memory");
    }
    gl_state st;
    save_state(gl, &st);
    /* The driver's rule first: it decides how the tiles are uploaded. */
    gl->f.GenVertexArrays(1, &gl->vao);
    gl->f.BindVertexArray(gl->vao);
    radm_result r = probe_rule(gl, err);
    gl->f.BindFramebuffer(GL_FRAMEBUFFER, 0);
    if (r == RADM_OK) r = upload(gl, asset, err);
    gl->f.BindTexture(GL_TEXTURE_BUFFER, 0);
    gl->f.BindTexture(GL_TEXTURE_2D, 0);
    restore_state(gl, &st);
    if (r != RADM_OK) {
        radm_gl_destroy(gl);
        return r;
    }
    *out = gl;
    return RADM_OK;
}

radm_result radm_gl_load_memory(const void *data, size_t size, radm_asset *asset, radm_gl_get_proc get_proc, void *user,
                                radm_gl **out, radm_error *err)
{
    if (!asset || !get_proc || !out || (!data && size))
        return radm_rt_null_(err, "radm_gl_load_memory", "asset, get_proc, out or data");
    *out = NULL;
    radm_result r = radm_parse(data, size, asset, err);
    if (r != RADM_OK) return r;
    return radm_gl_create(asset, get_proc, user, out, err);
}

void radm_gl_destroy(radm_gl *gl)
{
    if (!gl) return;
    radm_error ignored;
    /* in another context (or none) the names are not the runtime's objects:
     * nothing is deleted, the GL objects go with their context */
    if (gl->f.DeleteTextures && check_context(gl, "radm_gl_destroy", &ignored) == RADM_OK) {
        for (size_t i = 0; gl->tile_textures && i < (size_t)gl->tiles_x * gl->tiles_y; i++)
            if (gl->tile_textures[i]) gl->f.DeleteTextures(1, &gl->tile_textures[i]);
        GLuint tex[] = {gl->tex_lut,       gl->tex_x,      gl->tex_acc,     gl->tex_out,      gl->tex_irr,
                        gl->tbo_direct,    gl->tbo_perm,   gl->tbo_inverse, gl->tbo_emission, gl->tbo_albedo,
                        gl->tbo_row_start, gl->tbo_col,    gl->tbo_val,     gl->tbo_faces,    gl->tbo_list,
                        gl->tbo_weight,    gl->tex_vol[0], gl->tex_vol[1],  gl->tex_vol[2],   gl->tex_vol[3],
                        gl->tex_vol[4],    gl->tex_vol[5]};
        GLuint buf[] = {gl->buf_direct, gl->buf_perm,      gl->buf_inverse, gl->buf_emission,
                        gl->buf_albedo, gl->buf_row_start, gl->buf_col,     gl->buf_val,
                        gl->buf_faces,  gl->buf_list,      gl->buf_weight};
        GLuint fbo[] = {gl->fbo_x, gl->fbo_acc, gl->fbo_out, gl->fbo_vol};
        for (size_t i = 0; i < sizeof tex / sizeof tex[0]; i++)
            if (tex[i]) gl->f.DeleteTextures(1, &tex[i]);
        for (size_t i = 0; i < sizeof buf / sizeof buf[0]; i++)
            if (buf[i]) gl->f.DeleteBuffers(1, &buf[i]);
        for (size_t i = 0; i < sizeof fbo / sizeof fbo[0]; i++)
            if (fbo[i]) gl->f.DeleteFramebuffers(1, &fbo[i]);
        if (gl->vao) gl->f.DeleteVertexArrays(1, &gl->vao);
        if (gl->prog_gather) gl->f.DeleteProgram(gl->prog_gather);
        if (gl->prog_dense) gl->f.DeleteProgram(gl->prog_dense);
        if (gl->prog_final) gl->f.DeleteProgram(gl->prog_final);
        if (gl->prog_volume) gl->f.DeleteProgram(gl->prog_volume);
        if (gl->prog_points) gl->f.DeleteProgram(gl->prog_points);
    }
    const radm_allocator al = gl->al;
    radm_rt_release_(&al, gl->tile_textures);
    radm_rt_release_(&al, gl->row_tiles);
    radm_rt_release_(&al, gl->row_first);
    radm_rt_release_(&al, gl->readback);
    radm_rt_release_(&al, gl);
}

/* ---- per frame ------------------------------------------------------------------ */

radm_result radm_gl_set_direct(radm_gl *gl, const float *direct, radm_error *err)
{
    if (!gl || !direct) return radm_rt_null_(err, "radm_gl_set_direct", !gl ? "gl" : "direct");
    radm_result cr = check_context(gl, "radm_gl_set_direct", err);
    if (cr != RADM_OK) return cr;
    radm_result r = radm_rt_check_finite_(direct, gl->n, "direct light", err);
    if (r != RADM_OK) return r;
    GLint bound = 0;
    gl->f.GetIntegerv(GL_TEXTURE_BUFFER, &bound);
    gl->f.BindBuffer(GL_TEXTURE_BUFFER, gl->buf_direct);
    gl->f.BufferSubData(GL_TEXTURE_BUFFER, 0, (GLsizeiptr)((size_t)gl->n * 12), direct);
    gl->f.BindBuffer(GL_TEXTURE_BUFFER, (GLuint)bound);
    r = check_gl_error(gl, "radm_gl_set_direct", err);
    if (r == RADM_OK) gl->direct_set = 1;
    return r;
}

radm_result radm_gl_solve(radm_gl *gl, uint32_t direct_buffer, uint32_t *out_texture, radm_error *err)
{
    if (!gl) return radm_rt_null_(err, "radm_gl_solve", "gl");
    radm_result cr = check_context(gl, "radm_gl_solve", err);
    if (cr != RADM_OK) return cr;
    if (!direct_buffer && !gl->direct_set)
        return radm_error_set(err, RADM_ERROR_STATE, "", "radm_gl_solve", UINT64_MAX,
                              "no direct light yet: call radm_gl_set_direct first, or pass your own buffer");
    const GLuint buffer = direct_buffer ? direct_buffer : gl->buf_direct;
    gl_state st;
    save_state(gl, &st);
    if (buffer != gl->attached_direct) {
        GLint size = 0;
        gl->f.BindBuffer(GL_TEXTURE_BUFFER, buffer);
        gl->f.GetBufferParameteriv(GL_TEXTURE_BUFFER, GL_BUFFER_SIZE, &size);
        gl->f.BindBuffer(GL_TEXTURE_BUFFER, 0);
        if (gl->f.GetError() != GL_NO_ERROR || (uint64_t)size < (uint64_t)gl->n * 12) {
            restore_state(gl, &st);
            return radm_error_set(err, RADM_ERROR_GL, "", "radm_gl_solve", UINT64_MAX,
                                  "direct buffer %u holds %d bytes, needs %u patches * 12", buffer, size, gl->n);
        }
        gl->f.BindTexture(GL_TEXTURE_BUFFER, gl->tbo_direct);
        gl->f.TexBuffer(GL_TEXTURE_BUFFER, GL_R32F, buffer);
        gl->attached_direct = buffer;
    }
    gl->f.BindVertexArray(gl->vao);

    /* (1) Direct light into storage order. */
    gl->f.BindFramebuffer(GL_FRAMEBUFFER, gl->fbo_x);
    gl->f.Viewport(0, 0, (GLsizei)gl->ts, (GLsizei)(gl->tiles_y ? gl->tiles_y : 1));
    gl->f.UseProgram(gl->prog_gather);
    bind_unit(gl, 0, GL_TEXTURE_BUFFER, gl->tbo_direct);
    bind_unit(gl, 1, GL_TEXTURE_BUFFER, gl->tbo_perm);
    gl->f.DrawArrays(GL_TRIANGLES, 0, 3);

    /* (2) The matrix: per tile row, groups of present tiles, summed by blending. */
    gl->f.BindFramebuffer(GL_FRAMEBUFFER, gl->fbo_acc);
    gl->f.Viewport(0, 0, (GLsizei)gl->ts, (GLsizei)(gl->tiles_y ? gl->tiles_y * gl->parts : 1));
    gl->f.ClearColor(0.0f, 0.0f, 0.0f, 0.0f);
    gl->f.Clear(GL_COLOR_BUFFER_BIT);
    gl->f.UseProgram(gl->prog_dense);
    bind_unit(gl, 0, GL_TEXTURE_BUFFER, 0);
    bind_unit(gl, 1, GL_TEXTURE_BUFFER, 0);
    bind_unit(gl, 0, GL_TEXTURE_2D, gl->tex_x);
    bind_unit(gl, 1, GL_TEXTURE_2D, gl->tex_lut);
    gl->f.Enable(GL_BLEND);
    gl->f.BlendEquation(GL_FUNC_ADD);
    gl->f.BlendFunc(GL_ONE, GL_ONE);
    for (uint32_t ty = 0; ty < gl->tiles_y; ty++) {
        const uint32_t first = gl->row_first[ty], last = gl->row_first[ty + 1];
        const uint32_t rows = (ty + 1) * gl->ts <= gl->mp ? gl->ts : gl->mp - ty * gl->ts;
        gl->f.Viewport(0, (GLint)(ty * gl->parts), (GLsizei)rows, (GLsizei)gl->parts);
        gl->f.Uniform1i(gl->loc_y0, (GLint)(ty * gl->parts));
        for (uint32_t g = first; g < last; g += SLOTS) {
            GLint count = (GLint)(last - g < SLOTS ? last - g : SLOTS);
            GLint w[SLOTS] = {0}, tx[SLOTS] = {0};
            for (GLint s = 0; s < count; s++) {
                const tile_tex *t = &gl->row_tiles[g + (uint32_t)s];
                w[s] = (GLint)t->width;
                tx[s] = (GLint)t->tx;
                bind_unit(gl, 2 + (GLuint)s, GL_TEXTURE_2D, t->texture);
            }
            gl->f.Uniform1i(gl->loc_count, count);
            gl->f.Uniform1iv(gl->loc_w, SLOTS, w);
            gl->f.Uniform1iv(gl->loc_tx, SLOTS, tx);
            gl->f.DrawArrays(GL_TRIANGLES, 0, 3);
        }
    }
    gl->f.Disable(GL_BLEND);

    /* (3) Sparse rows, the feed, back to patch order; the irradiance per
     * patch beside it (the volume's input). */
    gl->f.BindFramebuffer(GL_FRAMEBUFFER, gl->fbo_out);
    {
        const GLenum two[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
        gl->f.DrawBuffers(2, two);
    }
    gl->f.Viewport(0, 0, (GLsizei)gl->out_w, (GLsizei)gl->out_h);
    gl->f.UseProgram(gl->prog_final);
    bind_unit(gl, 0, GL_TEXTURE_2D, 0);
    bind_unit(gl, 1, GL_TEXTURE_2D, 0);
    bind_unit(gl, 0, GL_TEXTURE_BUFFER, gl->tbo_direct);
    bind_unit(gl, 1, GL_TEXTURE_BUFFER, gl->tbo_inverse);
    bind_unit(gl, 2, GL_TEXTURE_2D, 0);
    bind_unit(gl, 3, GL_TEXTURE_2D, 0);
    bind_unit(gl, 4, GL_TEXTURE_2D, 0);
    bind_unit(gl, 5, GL_TEXTURE_2D, 0);
    bind_unit(gl, 2, GL_TEXTURE_BUFFER, gl->tbo_emission);
    bind_unit(gl, 3, GL_TEXTURE_BUFFER, gl->tbo_row_start);
    bind_unit(gl, 4, GL_TEXTURE_BUFFER, gl->tbo_col);
    bind_unit(gl, 5, GL_TEXTURE_BUFFER, gl->tbo_val);
    bind_unit(gl, 6, GL_TEXTURE_2D, gl->tex_acc);
    bind_unit(gl, 7, GL_TEXTURE_2D, gl->tex_x);
    bind_unit(gl, 8, GL_TEXTURE_BUFFER, gl->tbo_albedo);
    gl->f.DrawArrays(GL_TRIANGLES, 0, 3);
    for (GLuint u = 0; u < 9; u++) {
        bind_unit(gl, u, GL_TEXTURE_BUFFER, 0);
        bind_unit(gl, u, GL_TEXTURE_2D, 0);
    }
    /* (4) The irradiance volume, a z slice per draw into the six textures. */
    if (gl->volume_ok && !gl->volume_off) {
        static const GLenum six[6] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2,
                                      GL_COLOR_ATTACHMENT3, GL_COLOR_ATTACHMENT4, GL_COLOR_ATTACHMENT5};
        gl->f.BindFramebuffer(GL_FRAMEBUFFER, gl->fbo_vol);
        gl->f.Viewport(0, 0, (GLsizei)gl->vol_dims[0], (GLsizei)gl->vol_dims[1]);
        gl->f.UseProgram(gl->prog_volume);
        bind_unit(gl, 0, GL_TEXTURE_BUFFER, gl->tbo_faces);
        bind_unit(gl, 1, GL_TEXTURE_BUFFER, gl->tbo_list);
        bind_unit(gl, 2, GL_TEXTURE_BUFFER, gl->tbo_weight);
        bind_unit(gl, 3, GL_TEXTURE_2D, gl->tex_irr);
        bind_unit(gl, 4, GL_TEXTURE_BUFFER, gl->tbo_direct);
        bind_unit(gl, 5, GL_TEXTURE_BUFFER, gl->tbo_albedo);
        const GLint loc_z = gl->f.GetUniformLocation(gl->prog_volume, "u_z");
        for (uint32_t z = 0; z < gl->vol_dims[2]; z++) {
            for (int i = 0; i < 6; i++)
                gl->f.FramebufferTextureLayer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0 + (GLenum)i, gl->tex_vol[i], 0,
                                              (GLint)z);
            gl->f.DrawBuffers(6, six);
            gl->f.Uniform1i(loc_z, (GLint)z);
            gl->f.DrawArrays(GL_TRIANGLES, 0, 3);
        }
        for (GLuint u = 0; u < 6; u++) {
            bind_unit(gl, u, GL_TEXTURE_BUFFER, 0);
            bind_unit(gl, u, GL_TEXTURE_2D, 0);
        }
    }
    restore_state(gl, &st);
    if (out_texture) *out_texture = gl->tex_out;
    return check_gl_error(gl, "radm_gl_solve", err);
}

radm_result radm_gl_read_radiosity(radm_gl *gl, float *radiosity, radm_error *err)
{
    if (!gl || !radiosity) return radm_rt_null_(err, "radm_gl_read_radiosity", !gl ? "gl" : "radiosity");
    radm_result cr = check_context(gl, "radm_gl_read_radiosity", err);
    if (cr != RADM_OK) return cr;
    gl_state st;
    save_state(gl, &st);
    gl->f.BindFramebuffer(GL_READ_FRAMEBUFFER, gl->fbo_out);
    gl->f.ReadPixels(0, 0, (GLsizei)gl->out_w, (GLsizei)gl->out_h, GL_RGBA, GL_FLOAT, gl->readback);
    restore_state(gl, &st);
    for (uint32_t p = 0; p < gl->n; p++)
        for (int c = 0; c < 3; c++) radiosity[(size_t)p * 3 + c] = gl->readback[(size_t)p * 4 + c];
    return check_gl_error(gl, "radm_gl_read_radiosity", err);
}

uint32_t radm_gl_direct_buffer(const radm_gl *gl) { return gl ? gl->buf_direct : 0; }

uint32_t radm_gl_output_texture(const radm_gl *gl) { return gl ? gl->tex_out : 0; }

void radm_gl_output_size(const radm_gl *gl, uint32_t *width, uint32_t *height)
{
    if (width) *width = gl ? gl->out_w : 0;
    if (height) *height = gl ? gl->out_h : 0;
}

size_t radm_gl_memory_bytes(const radm_gl *gl) { return gl ? gl->dense_bytes + gl->other_bytes : 0; }

size_t radm_gl_dense_bytes(const radm_gl *gl) { return gl ? gl->dense_bytes : 0; }

uint32_t radm_gl_tile_texture(const radm_gl *gl, uint32_t tile_x, uint32_t tile_y)
{
    if (!gl || tile_x >= gl->tiles_x || tile_y >= gl->tiles_y) return 0;
    return gl->tile_textures[(size_t)tile_y * gl->tiles_x + tile_x];
}

const char *radm_gl_renderer(const radm_gl *gl) { return gl ? gl->renderer : ""; }

const char *radm_gl_version(const radm_gl *gl) { return gl ? gl->version : ""; }

radm_bc1_decoder radm_gl_driver_rule(const radm_gl *gl) { return gl ? gl->driver_rule : RADM_BC1_DECODER_INVALID; }

int radm_gl_decodes_in_shader(const radm_gl *gl) { return gl ? decodes_in_shader(gl) : 0; }

int radm_gl_rule_matches(const radm_gl *gl)
{
    return gl && gl->driver_rule != RADM_BC1_DECODER_INVALID && gl->driver_rule == gl->file_rule;
}

uint32_t radm_gl_rule_probe(const radm_gl *gl, uint32_t mismatches[RADM_BC1_DECODER_MAX_ENUM])
{
    if (!gl || !mismatches) return 0;
    for (int r = 0; r < RADM_BC1_DECODER_MAX_ENUM; r++) mismatches[r] = gl->probe_mismatch[r];
    return gl->probe_values;
}

uint32_t radm_gl_volume_texture(const radm_gl *gl, uint32_t axis)
{
    return gl && axis < 6 && gl->volume_ok ? gl->tex_vol[axis] : 0;
}

radm_result radm_gl_volume_bind(radm_gl *gl, uint32_t program, uint32_t first_unit, radm_error *err)
{
    if (!gl) return radm_rt_null_(err, "radm_gl_volume_bind", "gl");
    radm_result cr = check_context(gl, "radm_gl_volume_bind", err);
    if (cr != RADM_OK) return cr;
    static const char *const names[6] = {"radm_volume_px", "radm_volume_nx", "radm_volume_py",
                                         "radm_volume_ny", "radm_volume_pz", "radm_volume_nz"};
    if (!gl->volume_ok)
        return radm_error_set(err, RADM_ERROR_UNSUPPORTED, "", "radm_gl_volume_bind", UINT64_MAX,
                              "no irradiance volume: the %u x %u x %u grid exceeds this GL's 3-D texture or "
                              "texture buffer limits",
                              gl->vol_dims[0], gl->vol_dims[1], gl->vol_dims[2]);
    GLint units = 0, current = 0, active = 0;
    gl->f.GetIntegerv(GL_MAX_COMBINED_TEXTURE_IMAGE_UNITS, &units);
    if ((int64_t)first_unit + 6 > units)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "radm_gl_volume_bind", UINT64_MAX,
                              "units %u..%u: this GL has %d", first_unit, first_unit + 5, units);
    gl->f.GetIntegerv(GL_CURRENT_PROGRAM, &current);
    gl->f.GetIntegerv(GL_ACTIVE_TEXTURE, &active);
    gl->f.UseProgram(program);
    for (uint32_t i = 0; i < 6; i++) {
        gl->f.ActiveTexture(GL_TEXTURE0 + first_unit + i);
        gl->f.BindTexture(GL_TEXTURE_3D, gl->tex_vol[i]);
        gl->f.BindSampler(first_unit + i, 0); /* the volume's own linear filter */
        set_int(gl, program, names[i], (GLint)(first_unit + i));
    }
    GLint lo = gl->f.GetUniformLocation(program, "radm_volume_origin");
    GLint le = gl->f.GetUniformLocation(program, "radm_volume_extent");
    if (lo >= 0) gl->f.Uniform3f(lo, gl->vol_origin[0], gl->vol_origin[1], gl->vol_origin[2]);
    if (le >= 0) gl->f.Uniform3f(le, gl->vol_extent[0], gl->vol_extent[1], gl->vol_extent[2]);
    gl->f.UseProgram((GLuint)current);
    gl->f.ActiveTexture((GLenum)active);
    return check_gl_error(gl, "radm_gl_volume_bind", err);
}

void radm_gl_volume_enable(radm_gl *gl, int enabled)
{
    if (gl) gl->volume_off = !enabled;
}

/* radm_indirect() exactly as radm_indirect.glsl has it, at the points of
 * two float textures (one texel per point), into a float target. */
static const char fs_points_main[] =
    "uniform sampler2D radm_points_pos;\n"
    "uniform sampler2D radm_points_nrm;\n"
    "out vec4 o_irr;\n"
    "void main() {\n"
    "    ivec2 f = ivec2(gl_FragCoord.xy);\n"
    "    o_irr = vec4(radm_indirect(texelFetch(radm_points_pos, f, 0).xyz,\n"
    "                               texelFetch(radm_points_nrm, f, 0).xyz), 1.0);\n"
    "}\n";

#define POINTS_W 1024u /* points per row of the staging textures */
#define POINTS_H 256u  /* rows: 2^18 points per draw */


/* One draw: the first count points of position/normal into out. */
static void sample_chunk(radm_gl *gl, const GLuint tex[2], float *stage, const float *position, const float *normal,
                         size_t count, float *out)
{
    const uint32_t rows = (uint32_t)((count + POINTS_W - 1) / POINTS_W);
    const float *src[2] = {position, normal};
    for (int t = 0; t < 2; t++) {
        memset(stage, 0, (size_t)rows * POINTS_W * 4 * sizeof(float));
        for (size_t i = 0; i < count; i++)
            for (int k = 0; k < 3; k++) stage[i * 4 + (size_t)k] = src[t][i * 3 + (size_t)k];
        bind_unit(gl, 6 + (GLuint)t, GL_TEXTURE_2D, tex[t]);
        gl->f.TexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, (GLsizei)POINTS_W, (GLsizei)rows, GL_RGBA, GL_FLOAT, stage);
    }
    gl->f.Viewport(0, 0, (GLsizei)POINTS_W, (GLsizei)rows);
    gl->f.DrawArrays(GL_TRIANGLES, 0, 3);
    gl->f.ReadPixels(0, 0, (GLsizei)POINTS_W, (GLsizei)rows, GL_RGBA, GL_FLOAT, stage);
    for (size_t i = 0; i < count; i++)
        for (int k = 0; k < 3; k++) out[i * 3 + (size_t)k] = stage[i * 4 + (size_t)k];
}

radm_result radm_gl_volume_sample_points(radm_gl *gl, const float *position, const float *normal, size_t count,
                                         float *out, radm_error *err)
{
    if (!gl || (count && (!position || !normal || !out)))
        return radm_rt_null_(err, "radm_gl_volume_sample_points", !gl ? "gl" : "position, normal or out");
    radm_result cr = check_context(gl, "radm_gl_volume_sample_points", err);
    if (cr != RADM_OK) return cr;
    if (!gl->volume_ok)
        return radm_error_set(err, RADM_ERROR_UNSUPPORTED, "", "radm_gl_volume_sample_points", UINT64_MAX,
                              "no irradiance volume: the %u x %u x %u grid exceeds this GL's 3-D texture or "
                              "texture buffer limits",
                              gl->vol_dims[0], gl->vol_dims[1], gl->vol_dims[2]);
    if (count == 0) return RADM_OK;
    radm_result r = RADM_OK;
    if (!gl->prog_points) {
        const char *parts[3] = {"#version 330 core\n", radm_indirect_glsl_source, fs_points_main};
        r = build_program(gl, parts, 3, "radm_indirect", &gl->prog_points, err);
        if (r != RADM_OK) return r;
    }
    float *stage = radm_rt_alloc_zero_(&gl->al, (size_t)POINTS_W * POINTS_H * 4, sizeof(float));
    if (!stage)
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "radm_gl_volume_sample_points", UINT64_MAX,
                              "out of memory");
    gl_state st;
    save_state(gl, &st);
    gl->f.ActiveTexture(GL_TEXTURE6); /* the staging textures are made on a unit of the documented range */
    GLuint tex[3] = {float_texture(gl, POINTS_W, POINTS_H, NULL), float_texture(gl, POINTS_W, POINTS_H, NULL),
                     float_texture(gl, POINTS_W, POINTS_H, NULL)};
    GLuint fbo = make_fbo(gl, tex[2]);
    r = radm_gl_volume_bind(gl, gl->prog_points, 0, err);
    if (r == RADM_OK && gl->f.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        r = radm_error_set(err, RADM_ERROR_GL, "", "radm_gl_volume_sample_points", UINT64_MAX,
                           "the RGBA32F target is incomplete");
    if (r == RADM_OK) {
        gl->f.UseProgram(gl->prog_points);
        gl->f.BindVertexArray(gl->vao);
        set_int(gl, gl->prog_points, "radm_points_pos", 6);
        set_int(gl, gl->prog_points, "radm_points_nrm", 7);
        bind_unit(gl, 6, GL_TEXTURE_2D, tex[0]);
        bind_unit(gl, 7, GL_TEXTURE_2D, tex[1]);
        const size_t chunk = (size_t)POINTS_W * POINTS_H;
        for (size_t first = 0; first < count; first += chunk) {
            const size_t c = count - first < chunk ? count - first : chunk;
            sample_chunk(gl, tex, stage, position + first * 3, normal + first * 3, c, out + first * 3);
        }
    }
    for (GLuint u = 0; u < 8; u++) {
        bind_unit(gl, u, GL_TEXTURE_3D, 0);
        bind_unit(gl, u, GL_TEXTURE_2D, 0);
    }
    gl->f.DeleteFramebuffers(1, &fbo);
    gl->f.DeleteTextures(3, tex);
    restore_state(gl, &st);
    radm_rt_release_(&gl->al, stage);
    if (r != RADM_OK) return r;
    return check_gl_error(gl, "radm_gl_volume_sample_points", err);
}

const char *radm_gl_indirect_glsl(void) { return radm_indirect_glsl_source; }
