/* gltf_probe FILE...: loads each scene with radm_scene_load and prints one
 * line per file (triangles, materials, textures, lights, cameras, bounds,
 * warnings) or the error line; exit 1 when any is rejected. The ctest
 * rejection checks use it so they do not depend on `radm info`. */
#include <stdio.h>

#include "radm_gltf_import.h"

int main(int argc, char **argv)
{
    int status = 0;
    for (int i = 1; i < argc; i++) {
        radm_scene *s = NULL;
        radm_error err = {0};
        radm_scene_load_options opts = {0};
        opts.quiet = 1;
        if (radm_scene_load(argv[i], &opts, &s, &err) != RADM_OK) {
            char line[700];
            fprintf(stderr, "gltf_probe: %s\n", radm_error_format(&err, line, sizeof line));
            status = 1;
            continue;
        }
        printf(
            "%s: triangles %u materials %u textures %u lights %u cameras %u "
            "bounds [%g %g %g] [%g %g %g] warnings %u\n",
            argv[i], s->triangle_count, s->material_count, s->texture_count, s->light_count, s->camera_count,
            s->bounds_min[0], s->bounds_min[1], s->bounds_min[2], s->bounds_max[0], s->bounds_max[1], s->bounds_max[2],
            s->warning_count);
        radm_scene_free(s);
    }
    return status;
}
