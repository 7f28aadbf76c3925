/* The process's glTF input policy (radm_gltf_limits.h). */
#include "radm_gltf_limits.h"

#include <stdio.h>
#include <string.h>

static radm_gltf_limits g_limits = {256u, 1u << 20, 1u << 19, 1ull << 26, 1ull << 27, NULL};
static char g_root[4096];

void radm_gltf_limits_default(radm_gltf_limits *out)
{
    const radm_gltf_limits d = {256u, 1u << 20, 1u << 19, 1ull << 26, 1ull << 27, NULL};
    *out = d;
}

static uint64_t clamp(uint64_t v, uint64_t max) { return v < 1 ? 1 : v > max ? max : v; }

void radm_gltf_set_limits(const radm_gltf_limits *limits)
{
    radm_gltf_limits l;
    if (limits)
        l = *limits;
    else
        radm_gltf_limits_default(&l);
    g_limits.json_depth = (uint32_t)clamp(l.json_depth, RADM_GLTF_LIMIT_MAX_JSON_DEPTH);
    g_limits.nodes = (uint32_t)clamp(l.nodes, RADM_GLTF_LIMIT_MAX_NODES);
    g_limits.primitives = (uint32_t)clamp(l.primitives, RADM_GLTF_LIMIT_MAX_PRIMITIVES);
    g_limits.image_texels = clamp(l.image_texels, RADM_GLTF_LIMIT_MAX_IMAGE_TEXELS);
    g_limits.texels = clamp(l.texels, RADM_GLTF_LIMIT_MAX_TEXELS);
    g_limits.root = NULL;
    if (l.root && *l.root && strlen(l.root) < sizeof g_root) {
        snprintf(g_root, sizeof g_root, "%s", l.root);
        g_limits.root = g_root;
    }
}

void radm_gltf_get_limits(radm_gltf_limits *out) { *out = g_limits; }
