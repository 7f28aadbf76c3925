/* radm_gltf_import.h: the glTF importer (radm_gltf, internal: not
 * installed), which fills the scene model of radm_scene.h. The C++ shim
 * around tinygltf, Draco and OpenImageIO stays behind this header. */
#ifndef RADM_GLTF_IMPORT_H
#define RADM_GLTF_IMPORT_H

#include "radm/result.h"
#include "radm_scene.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One warning of a load (a library prints nothing): path the file, message
 * one line without a prefix, e.g. "3 primitives: mode is not TRIANGLES
 * (3 in all); the first: ...". */
typedef void (*radm_scene_warning_fn)(void *user, const char *path, const char *message);

typedef struct radm_scene_load_options {
    int quiet;                     /* no warnings: the callback is not called */
    int skip_textures;             /* do not decode images (info) */
    radm_scene_warning_fn warning; /* where the warnings go, once the load ends (one call per
                                      kind); NULL: nowhere (radm_scene.warning_count still counts
                                      them) */
    void *warning_user;
} radm_scene_load_options;

/* Loads a .gltf or .glb (data URIs and external files, Draco, textures).
 * On failure returns an error code, fills err with the file and place, and
 * leaves *out NULL. opts may be NULL. */
radm_result radm_scene_load(const char *path, const radm_scene_load_options *opts, radm_scene **out, radm_error *err);

#ifdef __cplusplus
}
#endif
#endif
