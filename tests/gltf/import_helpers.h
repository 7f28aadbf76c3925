/* import_helpers.h: what the importer's tests share (header only, after
 * check.h): a file's presence, a quiet load that checks the failure
 * contract, base64 for data: URIs. */
#ifndef RADM_IMPORT_HELPERS_H
#define RADM_IMPORT_HELPERS_H

#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "radm_gltf_import.h"

#define ASSIMP      "/usr/share/assimp/models/glTF2/"
#define ASSIMP_HINT "apt-get install assimp-testmodels, or run bash scripts/setup.sh"

static int file_exists(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (f) fclose(f);
    return f != NULL;
}

static radm_scene *load(const char *path, radm_error *err)
{
    radm_scene_load_options opts = {0};
    opts.quiet = 1;
    radm_scene *s = NULL;
    memset(err, 0, sizeof *err);
    radm_result r = radm_scene_load(path, &opts, &s, err);
    if (r != RADM_OK) {
        CHECK(s == NULL);
        return NULL;
    }
    return s;
}

static void base64(const uint8_t *in, size_t n, char *out)
{
    static const char t[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    size_t o = 0;
    for (size_t i = 0; i < n; i += 3) {
        uint32_t v = (uint32_t)in[i] << 16 | (i + 1 < n ? (uint32_t)in[i + 1] << 8 : 0) | (i + 2 < n ? in[i + 2] : 0);
        out[o++] = t[v >> 18 & 63];
        out[o++] = t[v >> 12 & 63];
        out[o++] = i + 1 < n ? t[v >> 6 & 63] : '=';
        out[o++] = i + 2 < n ? t[v & 63] : '=';
    }
    out[o] = '\0';
}

#endif
