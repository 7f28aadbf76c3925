/* radm_gltf_limits.h: what a reader of glTF input accepts (docs/CLI.md,
 * "Limits on glTF input"): the resource limits a build service can rely on
 * and the folder a glTF's URIs must stay in. One policy for the process:
 * every entry point of formats/gltf (the importer, the extension's checks,
 * the baked-glTF writer) reads it. Set it before loading, not while another
 * thread loads. */
#ifndef RADM_GLTF_LIMITS_H
#define RADM_GLTF_LIMITS_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct radm_gltf_limits {
    uint32_t json_depth;   /* arrays and objects nested in the JSON (256) */
    uint32_t nodes;        /* nodes in the document (2^20) */
    uint32_t primitives;   /* primitives drawn, once per node that draws one (2^19) */
    uint64_t image_texels; /* one image (2^26) */
    uint64_t texels;       /* the textures the materials use, together (2^27) */
    /* The folder every buffer, image and .radm URI must resolve into (after
     * percent-decoding, `..` and symbolic links). NULL: each glTF's own
     * folder. */
    const char *root;
} radm_gltf_limits;

/* The largest values a limit may be given: past them the reader's own
 * arithmetic (stack depth, int sizes) would be at risk. */
#define RADM_GLTF_LIMIT_MAX_JSON_DEPTH   4096u
#define RADM_GLTF_LIMIT_MAX_NODES        (1u << 24)
#define RADM_GLTF_LIMIT_MAX_PRIMITIVES   (1u << 24)
#define RADM_GLTF_LIMIT_MAX_IMAGE_TEXELS (1ull << 30)
#define RADM_GLTF_LIMIT_MAX_TEXELS       (1ull << 32)

/* The defaults above. */
void radm_gltf_limits_default(radm_gltf_limits *out);
/* Sets the process's policy (copied, root included); NULL restores the
 * defaults. Values of 0 or past the maxima above are clamped into
 * [1, maximum]. */
void radm_gltf_set_limits(const radm_gltf_limits *limits);
/* The policy in force (root NULL when each glTF's own folder). */
void radm_gltf_get_limits(radm_gltf_limits *out);

#ifdef __cplusplus
}
#endif
#endif
