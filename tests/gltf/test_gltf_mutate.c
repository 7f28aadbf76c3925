/* Robustness: every 13th truncated length of a real .glb and .gltf and of
 * a meshopt-compressed .glb, and 400 deterministic byte mutations of each,
 * go through radm_scene_load and radm_gltf_check. Each must be accepted or
 * rejected with an error naming the file, never crash; run under ASan/UBSan
 * this is where over-reads show. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "radm_gltf_write.h"
#include "radm_gltf_import.h"
#include "slurp.h"


static int try_bytes(const char *path, const unsigned char *data, size_t n)
{
    FILE *f = fopen(path, "wb");
    if (!f) return -1;
    fwrite(data, 1, n, f);
    fclose(f);
    radm_scene_load_options opts = {0};
    opts.quiet = 1;
    radm_scene *s = NULL;
    radm_error err = {0};
    radm_result r = radm_scene_load(path, &opts, &s, &err);
    if (r == RADM_OK) {
        CHECK(s != NULL);
        radm_scene_free(s);
    } else {
        CHECK(s == NULL);
        CHECK_EQ_STR(err.file, path);
        CHECK(err.message[0] != '\0');
    }
    radm_gltf_check(path, NULL, NULL, NULL);
    return r == RADM_OK;
}

static void mutate_file(const char *src, const char *tmp)
{
    size_t n = 0;
    unsigned char *orig = radm_test_slurp(src, &n);
    CHECK_MSG(orig != NULL, "%s missing", src);
    if (!orig) return;
    CHECK_EQ_INT(try_bytes(tmp, orig, n), 1);
    int accepted = 0, total = 0;
    for (size_t len = 0; len < n; len += 13) {
        accepted += try_bytes(tmp, orig, len);
        total++;
    }
    unsigned char *m = malloc(n);
    uint32_t x = 12345;
    for (int k = 0; k < 400; k++) {
        memcpy(m, orig, n);
        for (int e = 0; e < 1 + k % 4; e++) {
            x = x * 1664525u + 1013904223u;
            size_t at = (x >> 8) % n;
            x = x * 1664525u + 1013904223u;
            m[at] = (unsigned char)(x >> 24);
        }
        accepted += try_bytes(tmp, m, n);
        total++;
    }
    printf("%s: %d of %d mutants accepted\n", src, accepted, total);
    free(m);
    free(orig);
}

static void test_mutate_glb(void)
{
    mutate_file("/usr/share/assimp/models/glTF2/BoxTextured-glTF-Binary/BoxTextured.glb", "mutant.glb");
}

static void test_mutate_embedded_gltf(void)
{
    mutate_file("/usr/share/assimp/models/glTF2/BoxTextured-glTF-Embedded/BoxTextured.gltf", "mutant.gltf");
}

/* EXT_meshopt_compression's streams and counts through the decoder: the
 * Cornell box as `gltf-transform meshopt` writes it (the fuzz seed). */
static void test_mutate_meshopt_glb(void)
{
    mutate_file(RADM_SOURCE_ROOT "/tests/gltf/fuzz/seeds/meshopt_cornell.glb", "mutant-meshopt.glb");
}

RADM_TESTS(test_mutate_glb, test_mutate_embedded_gltf, test_mutate_meshopt_glb)
