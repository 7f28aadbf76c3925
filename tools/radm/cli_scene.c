#include "cli_scene.h"

#include <stdlib.h>
#include <sys/stat.h>
#include <string.h>

#include "cli.h"
#include "radm_gltf_import.h"
#include "radm_gltf_limits.h"
#ifdef RADM_RENDER_HAVE_GL_CONTEXT
#include "gl_context.h"
#endif

_Static_assert(RADM_GLTF_LIMIT_MAX_JSON_DEPTH == 4096u && RADM_GLTF_LIMIT_MAX_NODES == 1u << 24 &&
                   RADM_GLTF_LIMIT_MAX_PRIMITIVES == 1u << 24 && RADM_GLTF_LIMIT_MAX_IMAGE_TEXELS == 1ull << 30 &&
                   RADM_GLTF_LIMIT_MAX_TEXELS == 1ull << 32,
               "radm_cli_input_option's ranges are radm_gltf_limits.h's maxima");

int radm_cli_apply_input(const char *cmd, const radm_cli_input *in)
{
    radm_gltf_limits l;
    radm_gltf_limits_default(&l);
    if (in->json_depth) l.json_depth = (uint32_t)in->json_depth;
    if (in->nodes) l.nodes = (uint32_t)in->nodes;
    if (in->primitives) l.primitives = (uint32_t)in->primitives;
    if (in->image_texels) l.image_texels = (uint64_t)in->image_texels;
    if (in->texels) l.texels = (uint64_t)in->texels;
    if (in->root) {
        struct stat st;
        if (!*in->root || strlen(in->root) >= 4096 || stat(in->root, &st) != 0 || !S_ISDIR(st.st_mode)) {
            radm_cli_errorf(cmd, "--asset-root %s: not a folder", in->root);
            return RADM_EXIT_REJECTED;
        }
        l.root = in->root;
    }
    radm_gltf_set_limits(&l);
    return RADM_EXIT_OK;
}

int radm_cli_load_scene(const char *cmd, const char *path, int quiet, int camera_given, long camera, radm_scene **out)
{
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_scene_load_options lo = {.quiet = quiet, .warning = radm_cli_warning};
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
