/* cli_scene.h: what the subcommands that draw a scene share (render,
 * pathtrace): loading it with its camera checked, and the image buffer. */
#ifndef RADM_CLI_SCENE_H
#define RADM_CLI_SCENE_H

#include "radm/scene.h"

/* Loads path; when camera_given, camera must index one of its cameras.
 * On failure prints one line naming the file and the place and returns the
 * exit status (1); on success returns 0 with *out set. */
int radm_cli_load_scene(const char *cmd, const char *path, int quiet, int camera_given, long camera,
                        radm_scene **out);

/* width x height x 3 floats, or NULL after "out of memory for a WxH image"
 * on stderr (the caller exits 3). */
float *radm_cli_image_alloc(const char *cmd, long width, long height);

#endif
