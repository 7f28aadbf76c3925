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

#include "view.h"

#include "cli.h"
#include "cli_scene.h"
#include "json.h"
#include "radm_gltf_import.h"
#include "radm_gltf_write.h"
#include "radm_image.h"
#include "radm_pipeline.h"

static const char usage[] =
    "radm view SCENE [--width W] [--height H] [--light point|emissive|scene] [--backend gl|cpu]\n"
    "                 [--direct-only] [--camera N] [--exposure X]\n"
    "                 [--screenshot IMAGE] [--frames N] [--json] [--quiet]";

/* GLFW reports errors through a callback without a user pointer: the last
 * one is kept here for the one-line message. */
static char view_glfw_error[256];

static void view_on_glfw_error(int code, const char *description)
{
    snprintf(view_glfw_error, sizeof view_glfw_error, "%s (GLFW error 0x%x)", description ? description : "unknown",
             (unsigned)code);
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
        view_normalize3(right);
        view_normalize3(up);
        view_normalize3(back);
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

/* The light along the screenshot path (and the start of the interactive one):
 * a circle in the upper part of the scene bounds. */
static void light_on_path(view_state *v, uint32_t frame)
{
    const float t = 0.7f * (float)frame;
    v->light.position[0] = v->centre[0] + 0.45f * v->half[0] * cosf(t);
    v->light.position[1] = v->centre[1] + 0.55f * v->half[1];
    v->light.position[2] = v->centre[2] + 0.45f * v->half[2] * sinf(t);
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
    if (view_bind_volume(v, g, r->prog, err) != RADM_OK) return err->code;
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
    radm_scene_load_options lo = {.quiet = o->quiet, .skip_textures = 1, .warning = radm_cli_warning};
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
    if (radm_gltf_open_radm(o->in, &info, &v->bytes, &v->embedded, &v->asset, &err) != RADM_OK)
        return radm_cli_report(v->cmd, &err);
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
        if (v->scene->lights[i].type == RADM_LIGHT_POINT) {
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
    if (v->light_count) memcpy(v->lights, v->scene->lights, sizeof *v->lights * v->light_count);
    return RADM_EXIT_OK;
}

static void view_free(view_state *v)
{
    radm_runtime_destroy(v->rt);
    if (v->embedded)
        free(v->embedded);
    else
        radm_file_release(&v->bytes);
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
    radm_cli_input input = {0};
    const radm_cli_spec spec = {.cmd = cmd,
                                .usage = usage,
                                .help = help,
                                .options = options,
                                .option_count = RADM_CLI_COUNT(options),
                                .input = &input,
                                .operand = &o->in,
                                .operand_name = "SCENE"};
    int status = radm_cli_parse(&spec, argc, argv);
    if (status != RADM_EXIT_OK) return status;
    status = radm_cli_apply_input(cmd, &input);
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
