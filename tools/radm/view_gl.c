/* view_gl.c: the GL side of radm view (view.h): its shaders, the runtime it
 * drives (GL or CPU), the uploads of patches, triangles and the CPU volume,
 * and the render targets. */
#include "view.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "radm/bc1.h"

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
radm_result view_bind_volume(view_state *v, const view_gl *g, GLuint prog, radm_error *err)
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
radm_result view_relight(view_state *v, GLuint dir_tex, const view_gl *g, radm_error *err)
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
        if (r == RADM_OK) r = radm_volume_update_with(v->vol, v->radiosity, v->direct, err);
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

/* The GL functions and the limits the file needs; 0 or an exit status. */
int view_check_gl(const view_state *v, const view_options *o, view_res *r)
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
int view_make_runtime(view_state *v, view_res *r)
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
                    "tiles are decoded in the shader by the file's rule (the same light, a slower matrix pass); "
                    "rebake with --decoder %s for the texture units\n",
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
int view_upload_patches(const view_state *v, view_res *r)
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
int view_upload_triangles(const view_state *v, view_res *r)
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
        view_normalize3(n);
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
int view_make_targets(const view_state *v, const view_options *o, view_res *r)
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

/* Everything view_run_gl made, and the runtimes. */
void view_release(view_state *v, view_res *r)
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
