#include "cli_scene.h"

#include <stdlib.h>
#include <string.h>

#include "cli.h"
#ifdef RADM_RENDER_HAVE_GL_CONTEXT
#include "gl_context.h"
#endif

int radm_cli_load_scene(const char *cmd, const char *path, int quiet, int camera_given, long camera, radm_scene **out)
{
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_scene_load_options lo = {quiet, 0};
    *out = NULL;
    radm_scene *scene = NULL;
    if (radm_scene_load(path, &lo, &scene, &err) != RADM_OK) return radm_cli_report(cmd, &err);
    if (camera_given && (scene->camera_count == 0 || (uint32_t)camera >= scene->camera_count)) {
        radm_cli_errorf(cmd, "%s: /cameras: camera %ld does not exist (the scene has %u)", path, camera,
                        scene->camera_count);
        radm_scene_free(scene);
        return RADM_EXIT_REJECTED;
    }
    *out = scene;
    return RADM_EXIT_OK;
}

float *radm_cli_image_alloc(const char *cmd, long width, long height)
{
    const size_t n = (size_t)width * (size_t)height * 3;
    float *rgb = malloc(sizeof(float) * n);
    if (!rgb) radm_cli_errorf(cmd, "out of memory for a %ldx%ld image (%zu bytes)", width, height, sizeof(float) * n);
    return rgb;
}

void *radm_cli_gl_begin(radm_render_options *opts, const char **platform, radm_error *err)
{
#ifdef RADM_RENDER_HAVE_GL_CONTEXT
    radm_gl_context *ctx = NULL;
    if (radm_gl_context_create(&ctx, err) != RADM_OK) return NULL;
    opts->gl_get_proc = radm_gl_context_get_proc;
    if (platform) *platform = radm_gl_context_platform(ctx);
    return ctx;
#else
    (void)opts;
    (void)platform;
    radm_error_set(err, RADM_ERROR_GL, "", "EGL", UINT64_MAX, "this radm was built without the headless GL context");
    return NULL;
#endif
}

void radm_cli_gl_end(void *context)
{
#ifdef RADM_RENDER_HAVE_GL_CONTEXT
    radm_gl_context_destroy(context);
#else
    (void)context;
#endif
}
