/* radm view SCENE: a GLFW window (OpenGL 3.3 core) showing a baked scene from
 * its camera, lit by a point light the keys move; each time the light moves
 * the per-patch direct light is recomputed (radm_direct_light, with its
 * voxel shadows) and the runtime (GL or CPU) turns it into the radiosity,
 * so the indirect light follows the light.
 *
 * What a fragment shows, with a(x) the material albedo and e(x) its
 * emission:  e(x) + a(x) * (D(x) + radm_indirect(x, n)).
 * The indirect light is exactly what an engine's shader gets: the installed
 * radm_indirect.glsl sampling the irradiance volume. With --backend gl the
 * runtime fills that volume on the GPU each solve (radm_gl_volume_bind) and
 * the light never leaves it; with --backend cpu the CPU runtime's
 * irradiance goes through radm_volume and its six face textures are
 * uploaded in the same layout, so the same shader samples them.
 * D is the direct irradiance per patch (radm_direct_light, with its voxel
 * shadows: the viewer has no shadow maps), (D - E) / albedo, spread over the
 * surface the way `radm render --indirect patches` spreads light
 * (tools/render/src/baked.c): bilinear between the faces of neighbouring
 * voxels with the surface's orientation, tilted surfaces blending the
 * orientations by |n_k|, and of the parts of a face the one whose point is
 * nearest the fragment. The patch of a voxel face comes from two 3-D
 * integer textures over the voxel grid (part 0 of each of the 6 faces per
 * voxel; its parts follow it), so the lookup is per fragment.
 *
 * The scene is drawn into a float framebuffer (linear, the pipeline's unit)
 * and shown through an sRGB-encoding pass; --screenshot reads that float
 * framebuffer back and writes it with radm_image_write. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define GLFW_INCLUDE_NONE
#include <GL/glcorearb.h>
#include <GLFW/glfw3.h>

#include "radm_gl_table.h"

#include "cli.h"
#include "json.h"
#include "radm/container.h"
#include "radm/gltf_write.h"
#include "radm/image.h"
#include "radm/pipeline.h"
#include "radm/runtime.h"
#include "radm/bc1.h"
#include "radm/runtime_gl.h"
#include "radm/scene.h"

static const char usage[] =
    "radm view SCENE [--width W] [--height H] [--light point|emissive|scene] [--backend gl|cpu]\n"
    "                 [--direct-only] [--camera N] [--exposure X]\n"
    "                 [--screenshot IMAGE] [--frames N] [--json] [--quiet]";

/* ---- GL functions, loaded through glfwGetProcAddress ----------------------- */

#define VIEW_GL_FUNCS(X)                                         \
    X(PFNGLGETSTRINGPROC, GetString)                             \
    X(PFNGLGETINTEGERVPROC, GetIntegerv)                         \
    X(PFNGLGETERRORPROC, GetError)                               \
    X(PFNGLVIEWPORTPROC, Viewport)                               \
    X(PFNGLCLEARCOLORPROC, ClearColor)                           \
    X(PFNGLCLEARPROC, Clear)                                     \
    X(PFNGLENABLEPROC, Enable)                                   \
    X(PFNGLDISABLEPROC, Disable)                                 \
    X(PFNGLCREATESHADERPROC, CreateShader)                       \
    X(PFNGLSHADERSOURCEPROC, ShaderSource)                       \
    X(PFNGLCOMPILESHADERPROC, CompileShader)                     \
    X(PFNGLGETSHADERIVPROC, GetShaderiv)                         \
    X(PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog)               \
    X(PFNGLCREATEPROGRAMPROC, CreateProgram)                     \
    X(PFNGLATTACHSHADERPROC, AttachShader)                       \
    X(PFNGLLINKPROGRAMPROC, LinkProgram)                         \
    X(PFNGLGETPROGRAMIVPROC, GetProgramiv)                       \
    X(PFNGLGETPROGRAMINFOLOGPROC, GetProgramInfoLog)             \
    X(PFNGLDELETESHADERPROC, DeleteShader)                       \
    X(PFNGLDELETEPROGRAMPROC, DeleteProgram)                     \
    X(PFNGLUSEPROGRAMPROC, UseProgram)                           \
    X(PFNGLGETUNIFORMLOCATIONPROC, GetUniformLocation)           \
    X(PFNGLUNIFORM1IPROC, Uniform1i)                             \
    X(PFNGLUNIFORM1FPROC, Uniform1f)                             \
    X(PFNGLUNIFORM3IPROC, Uniform3i)                             \
    X(PFNGLUNIFORM3FVPROC, Uniform3fv)                           \
    X(PFNGLUNIFORMMATRIX4FVPROC, UniformMatrix4fv)               \
    X(PFNGLGENVERTEXARRAYSPROC, GenVertexArrays)                 \
    X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray)                 \
    X(PFNGLDELETEVERTEXARRAYSPROC, DeleteVertexArrays)           \
    X(PFNGLGENBUFFERSPROC, GenBuffers)                           \
    X(PFNGLBINDBUFFERPROC, BindBuffer)                           \
    X(PFNGLBUFFERDATAPROC, BufferData)                           \
    X(PFNGLDELETEBUFFERSPROC, DeleteBuffers)                     \
    X(PFNGLVERTEXATTRIBPOINTERPROC, VertexAttribPointer)         \
    X(PFNGLENABLEVERTEXATTRIBARRAYPROC, EnableVertexAttribArray) \
    X(PFNGLGENTEXTURESPROC, GenTextures)                         \
    X(PFNGLBINDTEXTUREPROC, BindTexture)                         \
    X(PFNGLACTIVETEXTUREPROC, ActiveTexture)                     \
    X(PFNGLTEXIMAGE2DPROC, TexImage2D)                           \
    X(PFNGLTEXIMAGE3DPROC, TexImage3D)                           \
    X(PFNGLTEXSUBIMAGE2DPROC, TexSubImage2D)                     \
    X(PFNGLTEXPARAMETERIPROC, TexParameteri)                     \
    X(PFNGLDELETETEXTURESPROC, DeleteTextures)                   \
    X(PFNGLPIXELSTOREIPROC, PixelStorei)                         \
    X(PFNGLGENFRAMEBUFFERSPROC, GenFramebuffers)                 \
    X(PFNGLBINDFRAMEBUFFERPROC, BindFramebuffer)                 \
    X(PFNGLFRAMEBUFFERTEXTURE2DPROC, FramebufferTexture2D)       \
    X(PFNGLCHECKFRAMEBUFFERSTATUSPROC, CheckFramebufferStatus)   \
    X(PFNGLDELETEFRAMEBUFFERSPROC, DeleteFramebuffers)           \
    X(PFNGLGENRENDERBUFFERSPROC, GenRenderbuffers)               \
    X(PFNGLBINDRENDERBUFFERPROC, BindRenderbuffer)               \
    X(PFNGLRENDERBUFFERSTORAGEPROC, RenderbufferStorage)         \
    X(PFNGLFRAMEBUFFERRENDERBUFFERPROC, FramebufferRenderbuffer) \
    X(PFNGLDELETERENDERBUFFERSPROC, DeleteRenderbuffers)         \
    X(PFNGLDRAWARRAYSPROC, DrawArrays)                           \
    X(PFNGLREADPIXELSPROC, ReadPixels)                           \
    X(PFNGLREADBUFFERPROC, ReadBuffer)                           \
    X(PFNGLFINISHPROC, Finish)

/* radm_gl_create's loader shape: function pointer to object pointer, the
 * conversion POSIX dlsym relies on. */
static void *view_get_proc(void *user, const char *name)
{
    (void)user;
    union {
        GLFWglproc fn;
        void *ptr;
    } u;
    u.fn = glfwGetProcAddress(name);
    return u.ptr;
}

/* The viewer's own GL calls, loaded as the GL runtime loads its own. */
RADM_GL_TABLE(view_gl, VIEW_GL_FUNCS)

/* GLFW reports errors through a callback without a user pointer: the last
 * one is kept here for the one-line message. */
static char view_glfw_error[256];

static void view_on_glfw_error(int code, const char *description)
{
    snprintf(view_glfw_error, sizeof view_glfw_error, "%s (GLFW error 0x%x)", description ? description : "unknown",
             (unsigned)code);
}

/* ---- shaders ----------------------------------------------------------------- */

static const char scene_vs[] =
    "#version 330 core\n"
    "layout(location = 0) in vec3 a_pos;\n"
    "layout(location = 1) in vec3 a_nrm;\n"
    "layout(location = 2) in vec3 a_alb;\n"
    "layout(location = 3) in vec3 a_emi;\n"
    "uniform mat4 u_mvp;\n"
    "out vec3 v_pos; out vec3 v_nrm; out vec3 v_alb; out vec3 v_emi;\n"
    "void main() {\n"
    "  v_pos = a_pos; v_nrm = a_nrm; v_alb = a_alb; v_emi = a_emi;\n"
    "  gl_Position = u_mvp * vec4(a_pos, 1.0);\n"
    "}\n";

/* The lookup of baked.c (indirect_at / indirect_axis / find_near), per
 * fragment, for the direct light; the patch of a voxel face is part 0 of
 * that face. It follows radm_indirect.glsl (compiled after its text). */
static const char scene_fs[] =
    "in vec3 v_pos; in vec3 v_nrm; in vec3 v_alb; in vec3 v_emi;\n"
    "out vec4 o_color;\n"
    "uniform sampler2D u_irr;    // direct irradiance per patch at (p % u_bw, p / u_bw)\n"
    "uniform int u_indirect;     // 0: direct light only\n"
    "uniform sampler2D u_point;  // xyz: patch point; w: parts of its face (part 0)\n"
    "uniform int u_bw;\n"
    "uniform isampler3D u_idx0;  // patch of faces +x -x +y -y per voxel, -1 none\n"
    "uniform isampler3D u_idx1;  // faces +z -z\n"
    "uniform ivec3 u_dims;\n"
    "uniform vec3 u_origin;\n"
    "uniform float u_voxel;\n"
    "uniform vec3 u_eye;\n"
    "int patch_at(ivec3 v, int axis) {\n"
    "  if (any(lessThan(v, ivec3(0))) || any(greaterThanEqual(v, u_dims))) return -1;\n"
    "  if (axis < 4) return texelFetch(u_idx0, v, 0)[axis];\n"
    "  return texelFetch(u_idx1, v, 0)[axis - 4];\n"
    "}\n"
    "ivec2 texel(int p) { return ivec2(p % u_bw, p / u_bw); }\n"
    "// Of the parts of one face (a wall through the voxel cuts it), the one\n"
    "// whose surface centroid is nearest the fragment.\n"
    "int nearest_part(int p0) {\n"
    "  vec4 f = texelFetch(u_point, texel(p0), 0);\n"
    "  int k = int(f.w), best = p0;\n"
    "  float bd = dot(f.xyz - v_pos, f.xyz - v_pos);\n"
    "  for (int j = 1; j < k; j++) {\n"
    "    vec3 c = texelFetch(u_point, texel(p0 + j), 0).xyz;\n"
    "    float d = dot(c - v_pos, c - v_pos);\n"
    "    if (d < bd) { bd = d; best = p0 + j; }\n"
    "  }\n"
    "  return best;\n"
    "}\n"
    "int find_near(ivec3 v, int dim, int axis) {\n"
    "  int order[5] = int[5](0, -1, 1, -2, 2);\n"
    "  for (int o = 0; o < 5; o++) {\n"
    "    ivec3 q = v; q[dim] += order[o];\n"
    "    int p = patch_at(q, axis);\n"
    "    if (p >= 0) return nearest_part(p);\n"
    "  }\n"
    "  return -1;\n"
    "}\n"
    "vec3 patch_irr(int p) {\n"
    "  return texelFetch(u_irr, texel(p), 0).rgb;\n"
    "}\n"
    "bool axis_irr(vec3 g, int dim, bool neg, out vec3 res) {\n"
    "  int axis = 2 * dim + (neg ? 1 : 0);\n"
    "  int u = (dim + 1) % 3, w = (dim + 2) % 3;\n"
    "  ivec3 v = ivec3(0);\n"
    "  v[dim] = int(floor(g[dim] + (neg ? 1e-3 : -1e-3)));\n"
    "  float fu = g[u] - 0.5, fw = g[w] - 0.5;\n"
    "  int bu = int(floor(fu)), bw = int(floor(fw));\n"
    "  float tu = fu - floor(fu), tw = fw - floor(fw);\n"
    "  vec3 acc = vec3(0.0); float ws = 0.0;\n"
    "  for (int du = 0; du < 2; du++)\n"
    "    for (int dw = 0; dw < 2; dw++) {\n"
    "      v[u] = bu + du; v[w] = bw + dw;\n"
    "      int p = find_near(v, dim, axis);\n"
    "      if (p < 0) continue;\n"
    "      float wt = (du == 1 ? tu : 1.0 - tu) * (dw == 1 ? tw : 1.0 - tw);\n"
    "      acc += wt * patch_irr(p); ws += wt;\n"
    "    }\n"
    "  if (ws <= 1e-6) {\n"
    "    acc = vec3(0.0); ws = 0.0;\n"
    "    int cu = int(floor(g[u])), cw = int(floor(g[w]));\n"
    "    for (int du = -1; du <= 1; du++)\n"
    "      for (int dw = -1; dw <= 1; dw++) {\n"
    "        v[u] = cu + du; v[w] = cw + dw;\n"
    "        int p = find_near(v, dim, axis);\n"
    "        if (p < 0) continue;\n"
    "        acc += patch_irr(p); ws += 1.0;\n"
    "      }\n"
    "  }\n"
    "  if (ws <= 0.0) return false;\n"
    "  res = acc / ws;\n"
    "  return true;\n"
    "}\n"
    "void main() {\n"
    "  vec3 n = normalize(v_nrm);\n"
    "  if (dot(n, u_eye - v_pos) < 0.0) n = -n;  // the side the eye sees\n"
    "  vec3 g = (v_pos - u_origin) / u_voxel;\n"
    "  vec3 acc = vec3(0.0); float ws = 0.0;\n"
    "  for (int dim = 0; dim < 3; dim++) {\n"
    "    float wt = abs(n[dim]);\n"
    "    if (wt < 0.2) continue;\n"
    "    vec3 r;\n"
    "    if (axis_irr(g, dim, n[dim] < 0.0, r)) { acc += wt * r; ws += wt; }\n"
    "  }\n"
    "  vec3 irr = ws > 0.0 ? acc / ws : vec3(0.0);\n"
    "  if (u_indirect != 0) irr += radm_indirect(v_pos, n);\n"
    "  o_color = vec4(v_emi + v_alb * irr, 1.0);\n"
    "}\n";

/* A marker for the point light: one fat point. */
static const char marker_vs[] =
    "#version 330 core\n"
    "uniform mat4 u_mvp; uniform vec3 u_pos;\n"
    "void main() { gl_Position = u_mvp * vec4(u_pos, 1.0); gl_PointSize = 6.0; }\n";
static const char marker_fs[] =
    "#version 330 core\n"
    "out vec4 o_color; uniform vec3 u_color;\n"
    "void main() { o_color = vec4(u_color, 1.0); }\n";

/* The float framebuffer to the window: exposure, clamp, sRGB encode. */
static const char present_vs[] =
    "#version 330 core\n"
    "void main() {\n"
    "  vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));\n"
    "  gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);\n"
    "}\n";
static const char present_fs[] =
    "#version 330 core\n"
    "out vec4 o_color; uniform sampler2D u_img; uniform float u_exposure;\n"
    "vec3 enc(vec3 c) {\n"
    "  c = clamp(c, 0.0, 1.0);\n"
    "  return mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, c));\n"
    "}\n"
    "void main() {\n"
    "  o_color = vec4(enc(texelFetch(u_img, ivec2(gl_FragCoord.xy), 0).rgb * u_exposure), 1.0);\n"
    "}\n";

/* Compiles and links; on failure fills msg with the log's first line. */
static GLuint view_program(const view_gl *g, const char *vs, const char *fs_head, const char *fs, char *msg,
                           size_t size)
{
    /* fs_head (may be NULL) comes before fs: the scene's shader is the
     * version line and the include, then scene_fs */
    const char *parts[2][3] = {{vs, "", ""}, {fs_head ? "#version 330 core\n" : "", fs_head ? fs_head : "", fs}};
    const GLenum type[2] = {GL_VERTEX_SHADER, GL_FRAGMENT_SHADER};
    GLuint sh[2] = {0, 0};
    GLint ok = 0;
    for (int i = 0; i < 2; i++) {
        sh[i] = g->CreateShader(type[i]);
        g->ShaderSource(sh[i], 3, parts[i], NULL);
        g->CompileShader(sh[i]);
        g->GetShaderiv(sh[i], GL_COMPILE_STATUS, &ok);
        if (!ok) {
            char log[512] = "";
            g->GetShaderInfoLog(sh[i], sizeof log, NULL, log);
            log[strcspn(log, "\n")] = 0;
            snprintf(msg, size, "%s shader does not compile: %s", i ? "fragment" : "vertex", log);
            g->DeleteShader(sh[0]);
            if (i) g->DeleteShader(sh[1]);
            return 0;
        }
    }
    GLuint p = g->CreateProgram();
    g->AttachShader(p, sh[0]);
    g->AttachShader(p, sh[1]);
    g->LinkProgram(p);
    g->DeleteShader(sh[0]);
    g->DeleteShader(sh[1]);
    g->GetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[512] = "";
        g->GetProgramInfoLog(p, sizeof log, NULL, log);
        log[strcspn(log, "\n")] = 0;
        snprintf(msg, size, "program does not link: %s", log);
        g->DeleteProgram(p);
        return 0;
    }
    return p;
}

/* ---- camera ------------------------------------------------------------------ */

static void mat_mul(const float a[16], const float b[16], float out[16])
{
    for (int c = 0; c < 4; c++)
        for (int r = 0; r < 4; r++) {
            float s = 0.0f;
            for (int k = 0; k < 4; k++) s += a[k * 4 + r] * b[c * 4 + k];
            out[c * 4 + r] = s;
        }
}

static void normalize3(float v[3])
{
    float l = sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (l > 0.0f)
        for (int k = 0; k < 3; k++) v[k] /= l;
}

/* World to clip for camera index (or, with none, the bounds seen from +Z as
 * radm render does); eye gets the camera position. */
static void view_camera(const radm_scene *s, int32_t index, float aspect, float mvp[16], float eye[3], float axes[9])
{
    float right[3] = {1, 0, 0}, up[3] = {0, 1, 0}, back[3] = {0, 0, 1};
    float c[3], r = 0.0f, extent = 0.0f;
    for (int k = 0; k < 3; k++) {
        c[k] = 0.5f * (s->bounds_min[k] + s->bounds_max[k]);
        r = fmaxf(r, 0.5f * (s->bounds_max[k] - s->bounds_min[k]));
    }
    extent = fmaxf(r, 1e-3f);
    int perspective = 1;
    float yfov = 0.7f, znear = 0.0f, zfar = 0.0f, xmag = 1.0f, ymag = 1.0f;
    if (index >= 0 && (uint32_t)index < s->camera_count) {
        const radm_camera *cam = &s->cameras[index];
        for (int k = 0; k < 3; k++) {
            right[k] = cam->world[k];
            up[k] = cam->world[4 + k];
            back[k] = cam->world[8 + k];
            eye[k] = cam->world[12 + k];
        }
        normalize3(right);
        normalize3(up);
        normalize3(back);
        perspective = cam->perspective;
        yfov = cam->yfov;
        znear = cam->znear;
        zfar = cam->zfar;
        xmag = cam->xmag;
        ymag = cam->ymag;
    } else {
        const float tan_half = tanf(0.35f);
        eye[0] = c[0];
        eye[1] = c[1];
        eye[2] = c[2] + r + r / tan_half;
    }
    /* The scene's distance range when the file leaves one open. */
    float dist = 0.0f;
    for (int k = 0; k < 3; k++) dist += (eye[k] - c[k]) * (eye[k] - c[k]);
    dist = sqrtf(dist);
    if (!(znear > 0.0f)) znear = fmaxf(1e-3f * extent, 1e-4f);
    if (!(zfar > znear)) zfar = (dist + 4.0f * extent) * 2.0f;
    float view[16] = {right[0],
                      up[0],
                      back[0],
                      0,
                      right[1],
                      up[1],
                      back[1],
                      0,
                      right[2],
                      up[2],
                      back[2],
                      0,
                      -(right[0] * eye[0] + right[1] * eye[1] + right[2] * eye[2]),
                      -(up[0] * eye[0] + up[1] * eye[1] + up[2] * eye[2]),
                      -(back[0] * eye[0] + back[1] * eye[1] + back[2] * eye[2]),
                      1};
    float proj[16];
    memset(proj, 0, sizeof proj);
    if (perspective) {
        const float f = 1.0f / tanf(0.5f * yfov);
        proj[0] = f / aspect;
        proj[5] = f;
        proj[10] = (zfar + znear) / (znear - zfar);
        proj[11] = -1.0f;
        proj[14] = 2.0f * zfar * znear / (znear - zfar);
    } else {
        /* The window's aspect wins over xmag, as radm render does with ymag. */
        (void)xmag;
        proj[0] = 1.0f / (ymag * aspect);
        proj[5] = 1.0f / ymag;
        proj[10] = 2.0f / (znear - zfar);
        proj[14] = (zfar + znear) / (znear - zfar);
        proj[15] = 1.0f;
    }
    mat_mul(proj, view, mvp);
    memcpy(axes, right, sizeof right);
    memcpy(axes + 3, up, sizeof up);
    for (int k = 0; k < 3; k++) axes[6 + k] = -back[k];
}

/* ---- the viewer --------------------------------------------------------------- */

typedef struct view_state {
    const char *cmd;
    radm_scene *scene;
    radm_file_bytes bytes;
    uint8_t *embedded;
    radm_asset asset;
    radm_runtime *rt;
    radm_gl *rgl;
    int backend_gl;
    int direct_only;    /* show B = D (+ E): no transfer (then backend_gl is 0) */
    int emissive;       /* the emitters light the scene too */
    int scene_only;     /* --light scene: the file's own lights, nothing moves */
    radm_light *lights; /* [0] the moving light, then the scene's (scene_only) */
    uint32_t light_count;
    int has_scene_point; /* the interactive light starts at the file's first point light */
    float scene_point[3];
    uint32_t n;
    float *direct, *base, *radiosity, *rgba;
    radm_light light;
    float centre[3], half[3];
    uint32_t bw, bh;  /* layout of the per-patch direct irradiance texture */
    radm_volume *vol; /* --backend cpu: the irradiance volume, uploaded to vol_tex */
    GLuint vol_tex[6];
    double solve_ms_sum;
    uint32_t solves;
} view_state;

/* The light along the screenshot path (and the start of the interactive one):
 * a circle in the upper part of the scene bounds. */
static void light_on_path(view_state *v, uint32_t frame)
{
    const float t = 0.7f * (float)frame;
    v->light.position[0] = v->centre[0] + 0.45f * v->half[0] * cosf(t);
    v->light.position[1] = v->centre[1] + 0.55f * v->half[1];
    v->light.position[2] = v->centre[2] + 0.45f * v->half[2] * sinf(t);
}

/* The CPU volume's six face textures, in the GL runtime's layout (RGBA16F,
 * rgb = irradiance x coverage, a = coverage, linear, clamped to the edge). */
static void upload_volume(view_state *v, const view_gl *g)
{
    uint32_t d[3];
    radm_volume_dims(v->vol, d);
    for (uint32_t a = 0; a < 6; a++) {
        if (!v->vol_tex[a]) {
            g->GenTextures(1, &v->vol_tex[a]);
            g->BindTexture(GL_TEXTURE_3D, v->vol_tex[a]);
            g->TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
            g->TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
            g->TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
            g->TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
            g->TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_WRAP_R, GL_CLAMP_TO_EDGE);
        }
        g->BindTexture(GL_TEXTURE_3D, v->vol_tex[a]);
        g->PixelStorei(GL_UNPACK_ALIGNMENT, 4);
        g->TexImage3D(GL_TEXTURE_3D, 0, GL_RGBA16F, (GLsizei)d[0], (GLsizei)d[1], (GLsizei)d[2], 0, GL_RGBA, GL_FLOAT,
                      radm_volume_values(v->vol, a));
    }
}

/* Binds the volume radm_indirect() samples to units 4..9 for prog. */
static radm_result bind_volume(view_state *v, const view_gl *g, GLuint prog, radm_error *err)
{
    if (v->backend_gl) return radm_gl_volume_bind(v->rgl, prog, 4, err);
    static const char *const names[6] = {"radm_volume_px", "radm_volume_nx", "radm_volume_py",
                                         "radm_volume_ny", "radm_volume_pz", "radm_volume_nz"};
    const radm_meta *m = &v->asset.meta;
    /* Direct light only (no volume, u_indirect 0): the samplers still need
     * units of their own, or they share unit 0 with u_irr's 2-D texture. */
    for (int a = 0; a < 6; a++) {
        g->ActiveTexture(GL_TEXTURE4 + (GLenum)a);
        g->BindTexture(GL_TEXTURE_3D, v->vol ? v->vol_tex[a] : 0);
        g->Uniform1i(g->GetUniformLocation(prog, names[a]), 4 + a);
    }
    const float ext[3] = {(float)(m->grid_dims[0] * m->voxel_size), (float)(m->grid_dims[1] * m->voxel_size),
                          (float)(m->grid_dims[2] * m->voxel_size)};
    g->Uniform3fv(g->GetUniformLocation(prog, "radm_volume_origin"), 1, m->grid_origin);
    g->Uniform3fv(g->GetUniformLocation(prog, "radm_volume_extent"), 1, ext);
    return RADM_OK;
}

/* Direct light for the light where it is now, then one frame of the
 * runtime (its volume filled), then the direct irradiance per patch into
 * dir_tex: (D - E) / albedo, E where D holds it (feed emission with the
 * emitters on). */
static radm_result view_relight(view_state *v, GLuint dir_tex, const view_gl *g, radm_error *err)
{
    radm_result r;
    if (v->scene_only)
        r = radm_direct_light(v->rt, v->lights, v->light_count, 0u, v->direct, err);
    else
        r = radm_direct_light(v->rt, &v->light, 1, v->emissive ? 0u : RADM_DIRECT_NO_EMISSIVE, v->direct, err);
    if (r != RADM_OK) return r;
    const double t0 = radm_monotonic_seconds();
    if (v->backend_gl) {
        r = radm_gl_set_direct(v->rgl, v->direct, err);
        if (r == RADM_OK) r = radm_gl_solve(v->rgl, 0, NULL, err);
    } else if (v->vol) {
        r = radm_runtime_irradiance(v->rt, v->direct, v->radiosity, err);
        if (r == RADM_OK) r = radm_volume_update(v->vol, v->radiosity, err);
        if (r == RADM_OK) upload_volume(v, g);
    }
    if (r != RADM_OK) return r;
    const int e_in_d = v->asset.meta.feed == RADM_FEED_EMISSION && v->emissive;
    memset(v->rgba, 0, sizeof(float) * 4 * (size_t)v->bw * v->bh);
    for (uint32_t p = 0; p < v->n; p++) {
        const radm_patch *pa = &v->asset.patches[p];
        for (int k = 0; k < 3; k++) {
            const float d = v->direct[(size_t)p * 3 + (size_t)k] - (e_in_d ? pa->emission[k] : 0.0f);
            v->rgba[(size_t)p * 4 + (size_t)k] = pa->albedo[k] > 1e-4f ? fmaxf(d, 0.0f) / pa->albedo[k] : 0.0f;
        }
        v->rgba[(size_t)p * 4 + 3] = 1.0f;
    }
    g->BindTexture(GL_TEXTURE_2D, dir_tex);
    g->PixelStorei(GL_UNPACK_ALIGNMENT, 4);
    g->TexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, (GLsizei)v->bw, (GLsizei)v->bh, GL_RGBA, GL_FLOAT, v->rgba);
    v->solve_ms_sum += (radm_monotonic_seconds() - t0) * 1e3;
    v->solves++;
    return RADM_OK;
}

static GLuint float_texture(const view_gl *g, GLint internal, uint32_t w, uint32_t h, GLenum format, const float *data)
{
    GLuint t = 0;
    g->GenTextures(1, &t);
    g->BindTexture(GL_TEXTURE_2D, t);
    g->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    g->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    g->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    g->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    g->PixelStorei(GL_UNPACK_ALIGNMENT, 4);
    g->TexImage2D(GL_TEXTURE_2D, 0, internal, (GLsizei)w, (GLsizei)h, 0, format, GL_FLOAT, data);
    return t;
}

static GLuint int_texture3d(const view_gl *g, const radm_meta *m, const int32_t *data)
{
    GLuint t = 0;
    g->GenTextures(1, &t);
    g->BindTexture(GL_TEXTURE_3D, t);
    g->TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    g->TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    g->PixelStorei(GL_UNPACK_ALIGNMENT, 4);
    g->TexImage3D(GL_TEXTURE_3D, 0, GL_RGBA32I, (GLsizei)m->grid_dims[0], (GLsizei)m->grid_dims[1],
                  (GLsizei)m->grid_dims[2], 0, GL_RGBA_INTEGER, GL_INT, data);
    return t;
}

typedef struct view_options {
    const char *in, *shot, *backend, *light;
    long width, height, frames, camera;
    double exposure;
    int json, quiet, camera_given, frames_given, direct_only;
} view_options;

/* The viewer's GL objects (everything view_run_gl makes; 0 = not made). */
typedef struct view_res {
    view_gl g;
    GLuint prog, mprog, pprog; /* scene, light marker, present */
    GLuint vao, evao, vbo;     /* triangles; an empty one for full-screen draws */
    GLuint dir_tex, point_tex, idx_tex[2];
    GLuint fbo, color, depth; /* the float framebuffer the scene is drawn into */
    uint32_t tri;
    float mvp[16], eye[3], axes[9];
} view_res;

/* The GL functions and the limits the file needs; 0 or an exit status. */
static int view_check_gl(const view_state *v, const view_options *o, view_res *r)
{
    const char *missing = view_gl_load(&r->g, view_get_proc, NULL);
    if (missing) {
        radm_cli_errorf(v->cmd, "the GL context lacks %s (needs OpenGL 3.3 core)", missing);
        return RADM_EXIT_REJECTED;
    }
    /* Errors left by the window system's setup are not ours (bounded: a
     * lost context keeps reporting one). */
    for (int i = 0; i < 64 && r->g.GetError() != GL_NO_ERROR; i++) {}
    const radm_meta *m = &v->asset.meta;
    GLint max3d = 0, max2d = 0;
    r->g.GetIntegerv(GL_MAX_3D_TEXTURE_SIZE, &max3d);
    r->g.GetIntegerv(GL_MAX_TEXTURE_SIZE, &max2d);
    for (int k = 0; k < 3; k++)
        if (m->grid_dims[k] > (uint32_t)max3d) {
            radm_cli_errorf(v->cmd, "%s: the voxel grid (%u x %u x %u) exceeds GL_MAX_3D_TEXTURE_SIZE %d", o->in,
                            m->grid_dims[0], m->grid_dims[1], m->grid_dims[2], max3d);
            return RADM_EXIT_REJECTED;
        }
    const size_t voxels = (size_t)m->grid_dims[0] * m->grid_dims[1] * m->grid_dims[2];
    /* 32 bytes per voxel (two RGBA32I texels), on the host and the GPU. */
    if (voxels > ((size_t)1 << 24)) {
        radm_cli_errorf(v->cmd,
                        "%s: the voxel grid has %zu voxels; the viewer's face index holds at most %zu (512 MiB)", o->in,
                        voxels, (size_t)1 << 24);
        return RADM_EXIT_RESOURCES;
    }
    const uint32_t bw = v->n < 1024 ? v->n : 1024, bh = (v->n + bw - 1) / bw;
    if (bh > (uint32_t)max2d) {
        radm_cli_errorf(v->cmd, "%s: %u patches do not fit a %d-texel texture", o->in, v->n, max2d);
        return RADM_EXIT_REJECTED;
    }
    return 0;
}

/* The runtime that lights the volume (GL, or the CPU volume uploaded) and
 * the per-patch direct irradiance texture; 0 or an exit status. */
static int view_make_runtime(view_state *v, view_res *r)
{
    radm_error err;
    memset(&err, 0, sizeof err);
    if (v->backend_gl) {
        if (radm_gl_create(&v->asset, view_get_proc, NULL, &v->rgl, &err) != RADM_OK)
            return radm_cli_report(v->cmd, &err);
        if (!radm_gl_rule_matches(v->rgl)) {
            const radm_bc1_decoder dr = radm_gl_driver_rule(v->rgl);
            fprintf(stderr,
                    "radm view: note: this GL driver decodes BC1 by the %s rule, the file was encoded for %s: the "
                    "GL frame differs from the CPU one by that; rebake with --decoder %s to match\n",
                    dr ? radm_bc1_decoder_name((int)dr) : "an unknown",
                    radm_bc1_decoder_name((int)v->asset.meta.bc1_decoder),
                    dr ? radm_bc1_decoder_name((int)dr) : "RULE");
        }
    } else if (!v->direct_only && radm_volume_create(&v->asset, NULL, &v->vol, &err) != RADM_OK) {
        return radm_cli_report(v->cmd, &err);
    }
    v->bw = v->n < 1024 ? v->n : 1024;
    v->bh = (v->n + v->bw - 1) / v->bw;
    v->rgba = malloc(sizeof(float) * 4 * (size_t)v->bw * v->bh);
    if (!v->rgba) {
        radm_cli_errorf(v->cmd, "out of memory for %u patches", v->n);
        return RADM_EXIT_RESOURCES;
    }
    r->dir_tex = float_texture(&r->g, GL_RGBA32F, v->bw, v->bh, GL_RGBA, NULL);
    return 0;
}

/* Per patch, in the direct texture's layout, its point and the parts of its
 * face; per voxel the patch of each face (part 0; -1 none) in two 3-D
 * integer textures. 0 or an exit status. */
static int view_upload_patches(const view_state *v, view_res *r)
{
    const radm_meta *m = &v->asset.meta;
    const size_t voxels = (size_t)m->grid_dims[0] * m->grid_dims[1] * m->grid_dims[2];
    float *pinfo = calloc((size_t)v->bw * v->bh * 4, sizeof(float));
    int32_t *idx = malloc(sizeof(int32_t) * 8 * voxels);
    if (!pinfo || !idx) {
        free(pinfo);
        free(idx);
        radm_cli_errorf(v->cmd, "out of memory for %u patches and %zu voxels", v->n, voxels);
        return RADM_EXIT_RESOURCES;
    }
    for (uint32_t p = 0; p < v->n; p++) {
        const radm_patch *pa = &v->asset.patches[p];
        for (int k = 0; k < 3; k++) pinfo[(size_t)p * 4 + (size_t)k] = pa->point[k];
        /* Part 0 records how many parts its face has: they follow it in
         * the sorted list (radm_find_patch). */
        if (pa->part == 0) {
            uint32_t q = p + 1;
            while (q < v->n && v->asset.patches[q].axis == pa->axis &&
                   memcmp(v->asset.patches[q].voxel, pa->voxel, sizeof pa->voxel) == 0)
                q++;
            pinfo[(size_t)p * 4 + 3] = (float)(q - p);
        }
    }
    for (size_t i = 0; i < 8 * voxels; i++) idx[i] = -1;
    for (uint32_t p = 0; p < v->n; p++) {
        const radm_patch *pa = &v->asset.patches[p];
        if (pa->part != 0 || pa->axis >= RADM_AXIS_COUNT) continue;
        const size_t vox = ((size_t)pa->voxel[2] * m->grid_dims[1] + pa->voxel[1]) * m->grid_dims[0] + pa->voxel[0];
        /* Axes 0..3 in the first texture, 4..5 in the second. */
        const size_t at = pa->axis < 4 ? vox * 4 + pa->axis : 4 * voxels + vox * 4 + (pa->axis - 4u);
        idx[at] = (int32_t)p;
    }
    r->point_tex = float_texture(&r->g, GL_RGBA32F, v->bw, v->bh, GL_RGBA, pinfo);
    r->idx_tex[0] = int_texture3d(&r->g, m, idx);
    r->idx_tex[1] = int_texture3d(&r->g, m, idx + 4 * voxels);
    free(pinfo);
    free(idx);
    return 0;
}

/* The triangles as a vertex buffer: position, flat normal (the geometric
 * one, turned toward the file's normals), material albedo and emission. */
static int view_upload_triangles(const view_state *v, view_res *r)
{
    const uint32_t tri = v->scene->triangle_count;
    float *vert = malloc(sizeof(float) * 36 * (size_t)(tri ? tri : 1));
    if (!vert) {
        radm_cli_errorf(v->cmd, "out of memory for %u triangles", tri);
        return RADM_EXIT_RESOURCES;
    }
    for (uint32_t t = 0; t < tri; t++) {
        const float *pp = &v->scene->positions[(size_t)t * 9];
        const float *nn = &v->scene->normals[(size_t)t * 9];
        float e1[3], e2[3], n[3];
        for (int k = 0; k < 3; k++) {
            e1[k] = pp[3 + k] - pp[k];
            e2[k] = pp[6 + k] - pp[k];
        }
        n[0] = e1[1] * e2[2] - e1[2] * e2[1];
        n[1] = e1[2] * e2[0] - e1[0] * e2[2];
        n[2] = e1[0] * e2[1] - e1[1] * e2[0];
        normalize3(n);
        float s = 0.0f;
        for (int c = 0; c < 3; c++)
            for (int k = 0; k < 3; k++) s += n[k] * nn[c * 3 + k];
        if (s < 0.0f)
            for (int k = 0; k < 3; k++) n[k] = -n[k];
        const radm_material *mat = &v->scene->materials[v->scene->material[t]];
        for (int c = 0; c < 3; c++) {
            float *dst = &vert[((size_t)t * 3 + (size_t)c) * 12];
            memcpy(dst, &pp[c * 3], sizeof(float) * 3);
            memcpy(dst + 3, n, sizeof n);
            memcpy(dst + 6, mat->albedo, sizeof(float) * 3);
            memcpy(dst + 9, mat->emission, sizeof(float) * 3);
        }
    }
    const view_gl *g = &r->g;
    r->tri = tri;
    g->GenVertexArrays(1, &r->vao);
    g->BindVertexArray(r->vao);
    g->GenBuffers(1, &r->vbo);
    g->BindBuffer(GL_ARRAY_BUFFER, r->vbo);
    g->BufferData(GL_ARRAY_BUFFER, (GLsizeiptr)(sizeof(float) * 36 * (size_t)tri), vert, GL_STATIC_DRAW);
    for (GLuint a = 0; a < 4; a++) {
        g->VertexAttribPointer(a, 3, GL_FLOAT, GL_FALSE, 12 * sizeof(float),
                               (const void *)(uintptr_t)(a * 3 * sizeof(float)));
        g->EnableVertexAttribArray(a);
    }
    g->GenVertexArrays(1, &r->evao);
    free(vert);
    return 0;
}

/* The float framebuffer and the three programs; 0 or an exit status. */
static int view_make_targets(const view_state *v, const view_options *o, view_res *r)
{
    const view_gl *g = &r->g;
    g->GenTextures(1, &r->color);
    g->BindTexture(GL_TEXTURE_2D, r->color);
    g->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    g->TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    g->TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, (GLsizei)o->width, (GLsizei)o->height, 0, GL_RGBA, GL_FLOAT, NULL);
    g->GenRenderbuffers(1, &r->depth);
    g->BindRenderbuffer(GL_RENDERBUFFER, r->depth);
    g->RenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, (GLsizei)o->width, (GLsizei)o->height);
    g->GenFramebuffers(1, &r->fbo);
    g->BindFramebuffer(GL_FRAMEBUFFER, r->fbo);
    g->FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, r->color, 0);
    g->FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, r->depth);
    if (g->CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
        radm_cli_errorf(v->cmd, "GL: a %ldx%ld RGBA32F framebuffer is not complete here", o->width, o->height);
        return RADM_EXIT_REJECTED;
    }
    g->BindFramebuffer(GL_FRAMEBUFFER, 0);
    char msg[600] = "";
    r->prog = view_program(g, scene_vs, radm_gl_indirect_glsl(), scene_fs, msg, sizeof msg);
    if (r->prog) r->mprog = view_program(g, marker_vs, NULL, marker_fs, msg, sizeof msg);
    if (r->mprog) r->pprog = view_program(g, present_vs, NULL, present_fs, msg, sizeof msg);
    if (!r->pprog) {
        radm_cli_errorf(v->cmd, "GL: %s", msg);
        return RADM_EXIT_REJECTED;
    }
    const GLenum gerr = g->GetError();
    if (gerr != GL_NO_ERROR) {
        radm_cli_errorf(v->cmd, "GL error 0x%x while uploading the scene", (unsigned)gerr);
        return RADM_EXIT_REJECTED;
    }
    return 0;
}

/* The interactive light: keys along the camera's axes (A/D right, Q/E up,
 * S/W forward, away from the eye; the negative key of each pair first) and
 * dragging with the left button in the view plane (the window's width is
 * the scene's size). Returns 1 when the light moved, -1 on Esc. */
typedef struct view_input {
    double mouse_x, mouse_y;
    int dragging;
    float step;
} view_input;

static int view_move_light(view_state *v, const view_options *o, const view_res *r, GLFWwindow *win, view_input *in)
{
    static const int keys[6][3] = {{GLFW_KEY_A, GLFW_KEY_LEFT, 0},      {GLFW_KEY_D, GLFW_KEY_RIGHT, 0},
                                   {GLFW_KEY_Q, GLFW_KEY_PAGE_DOWN, 1}, {GLFW_KEY_E, GLFW_KEY_PAGE_UP, 1},
                                   {GLFW_KEY_S, GLFW_KEY_DOWN, 2},      {GLFW_KEY_W, GLFW_KEY_UP, 2}};
    int moved = 0;
    for (int k = 0; k < 6; k++)
        if (glfwGetKey(win, keys[k][0]) == GLFW_PRESS || glfwGetKey(win, keys[k][1]) == GLFW_PRESS) {
            const float sgn = (k & 1) ? 1.0f : -1.0f;
            for (int c = 0; c < 3; c++) v->light.position[c] += sgn * in->step * r->axes[3 * keys[k][2] + c];
            moved = 1;
        }
    double mx = 0.0, my = 0.0;
    glfwGetCursorPos(win, &mx, &my);
    if (glfwGetMouseButton(win, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS) {
        if (in->dragging && (mx != in->mouse_x || my != in->mouse_y)) {
            const float sx = 200.0f * in->step * (float)(mx - in->mouse_x) / (float)o->width;
            const float sy = -200.0f * in->step * (float)(my - in->mouse_y) / (float)o->width;
            for (int k = 0; k < 3; k++) v->light.position[k] += sx * r->axes[k] + sy * r->axes[3 + k];
            moved = 1;
        }
        in->dragging = 1;
    } else {
        in->dragging = 0;
    }
    in->mouse_x = mx;
    in->mouse_y = my;
    return glfwGetKey(win, GLFW_KEY_ESCAPE) == GLFW_PRESS ? -1 : moved;
}

/* One frame: the scene into the float framebuffer (the runtime changes the
 * texture bindings, so ours are bound every frame), the light's marker in
 * interactive use, then to the window. RADM_OK or the volume's bind error. */
static radm_result view_draw(view_state *v, const view_options *o, const view_res *r, GLFWwindow *win, radm_error *err)
{
    const view_gl *g = &r->g;
    const radm_meta *m = &v->asset.meta;
    g->BindFramebuffer(GL_FRAMEBUFFER, r->fbo);
    g->Viewport(0, 0, (GLsizei)o->width, (GLsizei)o->height);
    g->ClearColor(0.0f, 0.0f, 0.0f, 1.0f);
    g->Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    g->Enable(GL_DEPTH_TEST);
    g->UseProgram(r->prog);
    const GLuint units[4] = {r->dir_tex, r->point_tex, r->idx_tex[0], r->idx_tex[1]};
    const char *names[4] = {"u_irr", "u_point", "u_idx0", "u_idx1"};
    for (int u = 0; u < 4; u++) {
        g->ActiveTexture(GL_TEXTURE0 + (GLenum)u);
        g->BindTexture(u < 2 ? GL_TEXTURE_2D : GL_TEXTURE_3D, units[u]);
        g->Uniform1i(g->GetUniformLocation(r->prog, names[u]), u);
    }
    g->Uniform1i(g->GetUniformLocation(r->prog, "u_bw"), (GLint)v->bw);
    g->Uniform3i(g->GetUniformLocation(r->prog, "u_dims"), (GLint)m->grid_dims[0], (GLint)m->grid_dims[1],
                 (GLint)m->grid_dims[2]);
    g->Uniform3fv(g->GetUniformLocation(r->prog, "u_origin"), 1, m->grid_origin);
    g->Uniform1f(g->GetUniformLocation(r->prog, "u_voxel"), m->voxel_size);
    g->Uniform3fv(g->GetUniformLocation(r->prog, "u_eye"), 1, r->eye);
    g->Uniform1i(g->GetUniformLocation(r->prog, "u_indirect"), v->direct_only ? 0 : 1);
    if (bind_volume(v, g, r->prog, err) != RADM_OK) return err->code;
    g->UseProgram(r->prog);
    g->UniformMatrix4fv(g->GetUniformLocation(r->prog, "u_mvp"), 1, GL_FALSE, r->mvp);
    g->BindVertexArray(r->vao);
    g->DrawArrays(GL_TRIANGLES, 0, (GLsizei)(3 * r->tri));
    if (!o->shot && !v->scene_only) {
        /* The light itself, in interactive use only (screenshots show the
         * light's effect, not a marker). */
        const float mc[3] = {1.0f, 1.0f, 0.2f};
        g->Enable(GL_PROGRAM_POINT_SIZE);
        g->UseProgram(r->mprog);
        g->UniformMatrix4fv(g->GetUniformLocation(r->mprog, "u_mvp"), 1, GL_FALSE, r->mvp);
        g->Uniform3fv(g->GetUniformLocation(r->mprog, "u_pos"), 1, v->light.position);
        g->Uniform3fv(g->GetUniformLocation(r->mprog, "u_color"), 1, mc);
        g->BindVertexArray(r->evao);
        g->DrawArrays(GL_POINTS, 0, 1);
    }
    g->Disable(GL_DEPTH_TEST);
    /* To the window. */
    g->BindFramebuffer(GL_FRAMEBUFFER, 0);
    int fw = 0, fh = 0;
    glfwGetFramebufferSize(win, &fw, &fh);
    g->Viewport(0, 0, fw, fh);
    g->UseProgram(r->pprog);
    g->ActiveTexture(GL_TEXTURE0);
    g->BindTexture(GL_TEXTURE_2D, r->color);
    g->Uniform1i(g->GetUniformLocation(r->pprog, "u_img"), 0);
    g->Uniform1f(g->GetUniformLocation(r->pprog, "u_exposure"), (float)o->exposure);
    g->BindVertexArray(r->evao);
    g->DrawArrays(GL_TRIANGLES, 0, 3);
    glfwSwapBuffers(win);
    return RADM_OK;
}

/* The float framebuffer back, top-down, into the screenshot (mean per
 * channel into mean); 0 or an exit status. */
static int view_write_shot(const view_state *v, const view_options *o, const view_res *r, double mean[3])
{
    const view_gl *g = &r->g;
    const size_t px = (size_t)o->width * (size_t)o->height;
    float *shot = malloc(sizeof(float) * 4 * px), *rgb = malloc(sizeof(float) * 3 * px);
    if (!shot || !rgb) {
        free(shot);
        free(rgb);
        radm_cli_errorf(v->cmd, "out of memory for a %ldx%ld screenshot", o->width, o->height);
        return RADM_EXIT_RESOURCES;
    }
    g->BindFramebuffer(GL_FRAMEBUFFER, r->fbo);
    g->ReadBuffer(GL_COLOR_ATTACHMENT0);
    g->PixelStorei(GL_PACK_ALIGNMENT, 4);
    g->ReadPixels(0, 0, (GLsizei)o->width, (GLsizei)o->height, GL_RGBA, GL_FLOAT, shot);
    g->BindFramebuffer(GL_FRAMEBUFFER, 0);
    const GLenum gerr = g->GetError();
    int rc = 0;
    if (gerr != GL_NO_ERROR) {
        radm_cli_errorf(v->cmd, "GL error 0x%x reading the frame back", (unsigned)gerr);
        rc = RADM_EXIT_REJECTED;
    } else {
        /* GL's rows run bottom-up; images top-down. */
        for (long y = 0; y < o->height; y++)
            for (long x = 0; x < o->width; x++)
                for (int k = 0; k < 3; k++) {
                    const float c = shot[((size_t)(o->height - 1 - y) * (size_t)o->width + (size_t)x) * 4 + (size_t)k];
                    rgb[((size_t)y * (size_t)o->width + (size_t)x) * 3 + (size_t)k] = c;
                    mean[k] += c;
                }
        radm_error err;
        memset(&err, 0, sizeof err);
        if (radm_image_write(o->shot, rgb, (uint32_t)o->width, (uint32_t)o->height, (float)o->exposure, &err) !=
            RADM_OK)
            rc = radm_cli_report(v->cmd, &err);
    }
    free(shot);
    free(rgb);
    return rc;
}

/* The --json object or the one-line summary. */
static void view_report(const view_state *v, const view_options *o, const view_res *r, uint32_t frames, double frame_ms,
                        const double mean[3])
{
    const double px = (double)o->width * (double)o->height;
    const char *backend = v->direct_only ? "none" : v->backend_gl ? "gl" : "cpu";
    const char *renderer = (const char *)r->g.GetString(GL_RENDERER);
    const double solve_ms = v->solves ? v->solve_ms_sum / v->solves : 0.0;
    if (o->json) {
        radm_json j;
        radm_json_begin(&j, stdout);
        radm_json_kstring(&j, "scene", o->in);
        if (o->shot) radm_json_kstring(&j, "output", o->shot);
        radm_json_kstring(&j, "backend", backend);
        radm_json_kstring(&j, "light", v->scene_only ? "scene" : v->emissive ? "emissive" : "point");
        radm_json_kstring(&j, "gl_renderer", renderer);
        radm_json_kuint(&j, "width", (uint64_t)o->width);
        radm_json_kuint(&j, "height", (uint64_t)o->height);
        radm_json_kuint(&j, "frames", frames);
        radm_json_kuint(&j, "patches", v->n);
        radm_json_knumber(&j, "frame_ms", frame_ms);
        radm_json_knumber(&j, "solve_ms", solve_ms);
        if (!v->scene_only) {
            float lp[3] = {v->light.position[0], v->light.position[1], v->light.position[2]};
            radm_json_kvec3(&j, "light_position", lp);
        }
        if (o->shot) {
            float mf[3] = {(float)(mean[0] / px), (float)(mean[1] / px), (float)(mean[2] / px)};
            radm_json_kvec3(&j, "mean", mf);
        }
        radm_json_end(&j);
    } else if (!o->quiet) {
        fprintf(stderr,
                "radm view: %s%s%s(%ldx%ld, %u frames, %s backend on %s, %u patches, "
                "%.2f ms/frame, solve %.2f ms over %u solves)\n",
                o->shot ? "wrote " : "", o->shot ? o->shot : "", o->shot ? " " : "", o->width, o->height, frames,
                v->direct_only ? "no" : backend, renderer, v->n, frame_ms, solve_ms, v->solves);
    }
}

static void view_release(view_state *v, view_res *r)
{
    const view_gl *g = &r->g;
    const GLuint progs[3] = {r->prog, r->mprog, r->pprog};
    for (int i = 0; i < 3; i++)
        if (progs[i]) g->DeleteProgram(progs[i]);
    if (r->vbo) g->DeleteBuffers(1, &r->vbo);
    if (r->vao) g->DeleteVertexArrays(1, &r->vao);
    if (r->evao) g->DeleteVertexArrays(1, &r->evao);
    if (r->fbo) g->DeleteFramebuffers(1, &r->fbo);
    if (r->depth) g->DeleteRenderbuffers(1, &r->depth);
    const GLuint texs[11] = {r->color,      r->dir_tex,    r->idx_tex[0], r->idx_tex[1], r->point_tex, v->vol_tex[0],
                             v->vol_tex[1], v->vol_tex[2], v->vol_tex[3], v->vol_tex[4], v->vol_tex[5]};
    for (int i = 0; i < 11; i++)
        if (texs[i]) g->DeleteTextures(1, &texs[i]);
    memset(v->vol_tex, 0, sizeof v->vol_tex);
    radm_volume_destroy(v->vol);
    v->vol = NULL;
    radm_gl_destroy(v->rgl);
    v->rgl = NULL;
}

/* Everything after the window exists: GL objects, the loop, the screenshot. */
static int view_run_gl(view_state *v, const view_options *o, GLFWwindow *win)
{
    view_res r;
    memset(&r, 0, sizeof r);
    int rc = view_check_gl(v, o, &r);
    if (rc) return rc; /* nothing made yet (and r.g may be incomplete) */
    rc = view_make_runtime(v, &r);
    if (!rc) rc = view_upload_patches(v, &r);
    if (!rc) rc = view_upload_triangles(v, &r);
    if (!rc) rc = view_make_targets(v, o, &r);
    if (rc) {
        view_release(v, &r);
        return rc;
    }
    radm_error err;
    memset(&err, 0, sizeof err);
    view_camera(v->scene, o->camera_given ? (int32_t)o->camera : (v->scene->camera_count ? 0 : -1),
                (float)o->width / (float)o->height, r.mvp, r.eye, r.axes);
    view_input in = {0.0, 0.0, 0, 0.01f * fmaxf(fmaxf(v->half[0], v->half[1]), v->half[2])};
    light_on_path(v, 0);
    if (v->has_scene_point && !o->shot) memcpy(v->light.position, v->scene_point, sizeof v->scene_point);
    int need = 1;
    uint32_t frame = 0, title_frames = 0;
    double frame_ms_sum = 0.0, title_at = radm_monotonic_seconds(), title_ms = 0.0;
    glfwSwapInterval(o->shot ? 0 : 1);
    for (;;) {
        const double t0 = radm_monotonic_seconds();
        glfwPollEvents();
        if (!o->shot && glfwWindowShouldClose(win)) break;
        frame++;
        if (v->scene_only) {
            /* Nothing moves: one solve, then frames of the same light. */
        } else if (o->shot) {
            light_on_path(v, frame);
            need = 1;
        } else {
            const int moved = view_move_light(v, o, &r, win, &in);
            if (moved < 0) break;
            need |= moved;
        }
        if (need) {
            if (view_relight(v, r.dir_tex, &r.g, &err) != RADM_OK) {
                rc = radm_cli_report(v->cmd, &err);
                break;
            }
            need = 0;
        }
        if (view_draw(v, o, &r, win, &err) != RADM_OK) {
            rc = radm_cli_report(v->cmd, &err);
            break;
        }
        const GLenum gerr = r.g.GetError();
        if (gerr != GL_NO_ERROR) {
            radm_cli_errorf(v->cmd, "GL error 0x%x in frame %u", (unsigned)gerr, frame);
            rc = RADM_EXIT_REJECTED;
            break;
        }
        const double ms = (radm_monotonic_seconds() - t0) * 1e3;
        frame_ms_sum += ms;
        title_ms += ms;
        title_frames++;
        if (radm_monotonic_seconds() - title_at > 0.25) {
            char title[160];
            snprintf(title, sizeof title, "radm view: %.2f ms/frame, solve %.2f ms, %u patches, %s",
                     title_ms / title_frames, v->solves ? v->solve_ms_sum / v->solves : 0.0, v->n,
                     v->direct_only  ? "none"
                     : v->backend_gl ? "gl"
                                     : "cpu");
            glfwSetWindowTitle(win, title);
            title_at = radm_monotonic_seconds();
            title_ms = 0.0;
            title_frames = 0;
        }
        if ((o->shot || o->frames_given) && frame >= (uint32_t)o->frames) break;
    }
    double mean[3] = {0, 0, 0};
    if (!rc && o->shot) rc = view_write_shot(v, o, &r, mean);
    if (!rc) view_report(v, o, &r, frame, frame ? frame_ms_sum / frame : 0.0, mean);
    view_release(v, &r);
    return rc;
}

/* Loads the scene and its .radm (before any display is opened, so that an
 * unbaked scene is reported as such even without one). */
static int view_load(view_state *v, const view_options *o)
{
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_scene_load_options lo = {o->quiet, 1};
    if (radm_scene_load(o->in, &lo, &v->scene, &err) != RADM_OK) return radm_cli_report(v->cmd, &err);
    if (o->camera_given && (uint32_t)o->camera >= v->scene->camera_count) {
        radm_cli_errorf(v->cmd, "%s: /cameras: camera %ld does not exist (the scene has %u)", o->in, o->camera,
                        v->scene->camera_count);
        return RADM_EXIT_REJECTED;
    }
    if (v->scene->triangle_count == 0) {
        radm_cli_errorf(v->cmd, "%s: the scene has no triangles to show", o->in);
        return RADM_EXIT_REJECTED;
    }
    radm_gltf_transfer_info info;
    (void)radm_gltf_check(o->in, &info, NULL, NULL);
    if (!info.present) {
        radm_cli_errorf(v->cmd,
                        "%s: /extensions: not a baked scene: no RADM_radiosity_transfer "
                        "extension (run `radm bake` first)",
                        o->in);
        return RADM_EXIT_REJECTED;
    }
    const char *radm_path = info.radm_path;
    if (info.buffer_view >= 0) {
        uint64_t size = 0;
        if (radm_gltf_embedded_radm(o->in, &v->embedded, &size, &err) != RADM_OK) return radm_cli_report(v->cmd, &err);
        v->bytes.data = v->embedded;
        v->bytes.size = (size_t)size;
        radm_path = o->in;
    } else if (radm_file_load(info.radm_path, &v->bytes, &v->asset, &err) != RADM_OK) {
        return radm_cli_report(v->cmd, &err);
    }
    if (v->embedded && radm_parse(v->bytes.data, v->bytes.size, &v->asset, &err) != RADM_OK) {
        if (!err.file[0]) {
            /* Truncating copy: the record's field is shorter than a path. */
            size_t len = strlen(radm_path);
            if (len >= sizeof err.file) len = sizeof err.file - 1;
            memcpy(err.file, radm_path, len);
            err.file[len] = 0;
        }
        return radm_cli_report(v->cmd, &err);
    }
    if (radm_runtime_create(&v->asset, NULL, &v->rt, &err) != RADM_OK) return radm_cli_report(v->cmd, &err);
    v->n = v->asset.meta.patch_count;
    v->direct = malloc(sizeof(float) * 3 * (size_t)v->n);
    v->radiosity = malloc(sizeof(float) * 3 * (size_t)v->n);
    if (!v->direct || !v->radiosity) {
        radm_cli_errorf(v->cmd, "out of memory for %u patches", v->n);
        return RADM_EXIT_RESOURCES;
    }
    /* The light: the scene's first point light when it has one, else a
     * white one whose irradiance is about 1 at the scene's half size. */
    float r = 0.0f;
    for (int k = 0; k < 3; k++) {
        v->centre[k] = 0.5f * (v->scene->bounds_min[k] + v->scene->bounds_max[k]);
        v->half[k] = fmaxf(0.5f * (v->scene->bounds_max[k] - v->scene->bounds_min[k]), 1e-3f);
        r = fmaxf(r, v->half[k]);
    }
    memset(&v->light, 0, sizeof v->light);
    v->light.type = RADM_LIGHT_POINT;
    v->light.color[0] = v->light.color[1] = v->light.color[2] = 1.0f;
    v->light.intensity = r * r;
    for (uint32_t i = 0; i < v->scene->light_count; i++)
        if (v->scene->lights[i].type == RADM_SCENE_LIGHT_POINT) {
            memcpy(v->light.color, v->scene->lights[i].color, sizeof v->light.color);
            v->light.intensity = v->scene->lights[i].intensity;
            v->light.range = v->scene->lights[i].range;
            v->has_scene_point = 1;
            memcpy(v->scene_point, v->scene->lights[i].position, sizeof v->scene_point);
            break;
        }
    /* The scene's own lights, for --light scene (as radm render lights it). */
    v->lights = calloc(v->scene->light_count ? v->scene->light_count : 1, sizeof *v->lights);
    if (!v->lights) {
        radm_cli_errorf(v->cmd, "out of memory for %u lights", v->scene->light_count);
        return RADM_EXIT_RESOURCES;
    }
    v->light_count = v->scene->light_count;
    radm_pipeline_scene_lights(v->scene, v->lights);
    return RADM_EXIT_OK;
}

static void view_free(view_state *v)
{
    radm_runtime_destroy(v->rt);
    if (v->embedded)
        free(v->embedded);
    else
        radm_file_unmap(&v->bytes);
    radm_scene_free(v->scene);
    free(v->direct);
    free(v->radiosity);
    free(v->rgba);
    free(v->lights);
}

static const char help[] =
    "Opens a window (GLFW, OpenGL 3.3 core) showing a baked scene (a glTF with\n"
    "the RADM_radiosity_transfer extension, as `radm bake` writes it) from its\n"
    "first camera, lit by a point light you move; each move recomputes the\n"
    "per-patch direct light (with voxel shadows) and runs the runtime, so the\n"
    "indirect light follows. Each fragment's indirect light is radm_indirect()\n"
    "of the installed radm_indirect.glsl, as an engine's shader samples it.\n"
    "The window title shows the frame and solve times.\n\n"
    "Keys (along the camera's axes): A/D or Left/Right move the light left and\n"
    "right, Q/E or PageDown/PageUp down and up, S/W or Down/Up toward and away\n"
    "from the eye; dragging with the left mouse button moves it in the view\n"
    "plane; Esc closes.\n\n"
    "  --width W, --height H   window size (default 640 x 480)\n"
    "  --light point|emissive|scene  point: the moving point light alone\n"
    "                    (default); emissive: the scene's emissive surfaces\n"
    "                    light it too; scene: only the file's own lights\n"
    "                    (KHR_lights_punctual and emitters, as radm render\n"
    "                    lights it; nothing moves)\n"
    "  --backend gl|cpu  which runtime evaluates the transfer (default gl; cpu\n"
    "                    uploads its irradiance volume each time the light moves)\n"
    "  --direct-only     leave out the transfer: the patches' direct light alone\n"
    "                    (what the indirect light adds is the difference)\n"
    "  --camera N        camera index (default 0)\n"
    "  --exposure X      display and PNG scale (default 1)\n"
    "  --screenshot IMAGE   render --frames frames moving the light along a fixed\n"
    "                    circle, write the last one (.png sRGB, .exr linear), exit\n"
    "  --frames N        frames before the screenshot (default 60); without\n"
    "                    --screenshot: close the window after N frames\n"
    "  --json            with --screenshot or --frames: one JSON object on stdout\n"
    "  --quiet           no messages besides errors\n\n"
    "Needs an X display (a virtual one works: xvfb-run -a radm view ...).\n"
    "exit status: 0 closed / screenshot written, 1 no display, GL too old, not a\n"
    "baked scene or .radm missing or damaged, 2 usage error, 3 resources\n";

/* RADM_EXIT_OK, RADM_CLI_HELP or a usage error's status. */
static int parse_args(int argc, char **argv, view_options *o)
{
    const char *cmd = "view";
    *o = (view_options){.backend = "gl", .light = "point", .width = 640, .height = 480, .frames = 60, .exposure = 1.0};
    const radm_cli_option options[] = {
        {"--json", .flag = &o->json},
        {"--quiet", .flag = &o->quiet},
        {"--direct-only", .flag = &o->direct_only},
        {"--screenshot", .string = &o->shot},
        {"--backend", .string = &o->backend},
        {"--light", .string = &o->light},
        {"--width", .integer = &o->width, .min = 1, .max = 8192},
        {"--height", .integer = &o->height, .min = 1, .max = 8192},
        {"--frames", .integer = &o->frames, .min = 1, .max = 1000000, .given = &o->frames_given},
        {"--camera", .integer = &o->camera, .min = 0, .max = 1 << 20, .given = &o->camera_given},
        {"--exposure", .number = &o->exposure, .min = 0.0, .max = 1e30},
    };
    const radm_cli_spec spec = {.cmd = cmd,
                                .usage = usage,
                                .help = help,
                                .options = options,
                                .option_count = RADM_CLI_COUNT(options),
                                .operand = &o->in,
                                .operand_name = "SCENE"};
    int status = radm_cli_parse(&spec, argc, argv);
    if (status != RADM_EXIT_OK) return status;
    if (strcmp(o->backend, "gl") != 0 && strcmp(o->backend, "cpu") != 0)
        return radm_cli_usage(cmd, usage, "--backend must be gl or cpu, not '%s'", o->backend);
    if (strcmp(o->light, "point") != 0 && strcmp(o->light, "emissive") != 0 && strcmp(o->light, "scene") != 0)
        return radm_cli_usage(cmd, usage, "--light must be point, emissive or scene, not '%s'", o->light);
    if (o->shot && radm_image_format_of(o->shot) == RADM_IMAGE_UNKNOWN)
        return radm_cli_usage(cmd, usage, "%s: the screenshot must end in .png or .exr", o->shot);
    if (o->json && !o->shot && !o->frames_given)
        return radm_cli_usage(cmd, usage, "--json needs --screenshot or --frames");
    return RADM_EXIT_OK;
}

/* The window with an OpenGL 3.3 core context, current; NULL (printed, GLFW
 * terminated) when there is no display or no such context. */
static GLFWwindow *view_open_window(const char *cmd, const view_options *o)
{
    glfwSetErrorCallback(view_on_glfw_error);
    if (!glfwInit()) {
        radm_cli_errorf(cmd, "no display: cannot open a window (%s)",
                        view_glfw_error[0] ? view_glfw_error : "glfwInit failed");
        return NULL;
    }
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    glfwWindowHint(GLFW_RESIZABLE, GLFW_FALSE);
    glfwWindowHint(GLFW_SRGB_CAPABLE, GLFW_FALSE);
    view_glfw_error[0] = 0;
    GLFWwindow *win = glfwCreateWindow((int)o->width, (int)o->height, "radm view", NULL, NULL);
    if (!win) {
        radm_cli_errorf(cmd, "cannot create an OpenGL 3.3 core window (%s)",
                        view_glfw_error[0] ? view_glfw_error : "the driver offers no GL 3.3 core");
        glfwTerminate();
        return NULL;
    }
    glfwMakeContextCurrent(win);
    return win;
}

static int run(int argc, char **argv)
{
    const char *cmd = "view";
    view_options o;
    int rc = parse_args(argc, argv, &o);
    if (rc != RADM_EXIT_OK) return rc == RADM_CLI_HELP ? RADM_EXIT_OK : rc;
    view_state v;
    memset(&v, 0, sizeof v);
    v.cmd = cmd;
    v.direct_only = o.direct_only;
    v.backend_gl = strcmp(o.backend, "gl") == 0 && !o.direct_only;
    v.scene_only = strcmp(o.light, "scene") == 0;
    v.emissive = strcmp(o.light, "emissive") == 0 || v.scene_only;
    rc = view_load(&v, &o);
    GLFWwindow *win = rc == RADM_EXIT_OK ? view_open_window(cmd, &o) : NULL;
    if (win) {
        rc = view_run_gl(&v, &o, win);
        glfwDestroyWindow(win);
        glfwTerminate();
    } else if (rc == RADM_EXIT_OK) {
        rc = RADM_EXIT_REJECTED;
    }
    view_free(&v);
    return rc;
}

const radm_command radm_cmd_view = {"view", "window on a baked scene: move the light, the indirect light follows", run};
