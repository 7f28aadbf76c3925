/* view.h (internal to radm view): what the command (cmd_view.c: the window,
 * the camera, the frame loop, the screenshot) and the GL side (view_gl.c: the
 * shaders, the runtime, the uploads and the render targets) share. */
#ifndef RADM_VIEW_H
#define RADM_VIEW_H

#include <math.h>
#include <stdint.h>

#define GLFW_INCLUDE_NONE
#include <GL/glcorearb.h>
#include <GLFW/glfw3.h>

#include "radm_gl_table.h"

#include "radm/container.h"
#include "radm/runtime.h"
#include "radm/runtime_gl.h"
#include "radm_scene.h"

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

/* The viewer's own GL calls, loaded as the GL runtime loads its own. */
RADM_GL_TABLE(view_gl, VIEW_GL_FUNCS)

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

/* Scales v to unit length (left alone when zero). */
static inline void view_normalize3(float v[3])
{
    float l = sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (l > 0.0f)
        for (int k = 0; k < 3; k++) v[k] /= l;
}

/* ---- view_gl.c: the GL side ------------------------------------------------ */

/* Each returns 0 or an exit status after printing why (view_relight and
 * view_bind_volume: a radm_result, the record in *err). Their comments in
 * view_gl.c say what each makes. */
int view_check_gl(const view_state *v, const view_options *o, view_res *r);
int view_make_runtime(view_state *v, view_res *r);
int view_upload_patches(const view_state *v, view_res *r);
int view_upload_triangles(const view_state *v, view_res *r);
int view_make_targets(const view_state *v, const view_options *o, view_res *r);
radm_result view_relight(view_state *v, GLuint dir_tex, const view_gl *g, radm_error *err);
radm_result view_bind_volume(view_state *v, const view_gl *g, GLuint prog, radm_error *err);
/* Deletes the GL objects of r and v and the runtimes (view_res's fields may
 * be 0: not made). */
void view_release(view_state *v, view_res *r);

#endif
