/* libFuzzer target for the glTF importer (clang, -DRADM_FUZZ=ON). The
 * importer reads files (external buffers resolve against the file's folder),
 * so each input is written to one temporary file and loaded from there, as
 * .glb or .gltf by its first bytes. Seeds: the assimp-testmodels files. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#include "radm_gltf_write.h"
#include "radm_gltf_import.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static char path[64];
    if (!path[0]) snprintf(path, sizeof path, "/tmp/radm-fuzz-gltf-%ld.gltf", (long)getpid());
    FILE *f = fopen(path, "wb");
    if (!f) return 0;
    fwrite(data, 1, size, f);
    fclose(f);
    radm_scene_load_options opts = {0};
    opts.quiet = 1;
    radm_scene *s = NULL;
    radm_error err = {0};
    if (radm_scene_load(path, &opts, &s, &err) == RADM_OK) radm_scene_free(s);
    radm_gltf_check(path, NULL, NULL, NULL);
    return 0;
}
