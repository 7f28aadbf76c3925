/* cli_scene.h: what the subcommands that draw a scene share (render,
 * pathtrace): loading it with its camera checked, and the image buffer. */
#ifndef RADM_CLI_SCENE_H
#define RADM_CLI_SCENE_H

#include "radm_render.h"
#include "radm_scene.h"

#include "cli.h"

/* Sets the process's glTF input policy (radm_gltf_set_limits) from the
 * options in (those not given keep their defaults). A root that is not a
 * folder is refused: returns the exit status (1) after one line, else 0. */
int radm_cli_apply_input(const char *cmd, const radm_cli_input *in);

/* Loads path; when camera_given, camera must index one of its cameras.
 * On failure prints one line naming the file and the place and returns the
 * exit status (1); on success returns 0 with *out set. */
int radm_cli_load_scene(const char *cmd, const char *path, int quiet, int camera_given, long camera, radm_scene **out);

/* width x height x 3 floats, or NULL after "out of memory for a WxH image"
 * on stderr (the caller exits 3). */
float *radm_cli_image_alloc(const char *cmd, long width, long height);

/* The GL backend of radm_render_baked: a headless EGL context (current on
 * the calling thread) whose get_proc goes into opts. Returns the context
 * (release it with radm_cli_gl_end) or NULL with err filled (RADM_ERROR_GL;
 * also in a build without the EGL context). *platform: "surfaceless", ... */
void *radm_cli_gl_begin(radm_render_options *opts, const char **platform, radm_error *err);
void radm_cli_gl_end(void *context);

#endif
