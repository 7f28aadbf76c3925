/* radm_scene.h: a glTF scene as the pipeline sees it (internal to the tools;
 * not installed). The importer (formats/gltf) fills it; bake, render and
 * pathtrace read it. Plain C, no C++ types: the C++ shim around tinygltf,
 * Draco and OpenImageIO stays behind this header.
 *
 * Everything is flattened to world space in metres after node transforms:
 * one array entry per triangle, so consumers never walk the node tree. */
#ifndef RADM_SCENE_H
#define RADM_SCENE_H

#include <stdint.h>
#include "radm/light.h"
#include "radm/result.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum radm_wrap { RADM_WRAP_REPEAT = 0, RADM_WRAP_CLAMP = 1, RADM_WRAP_MIRROR = 2 } radm_wrap;

/* A decoded texture in linear light (sRGB already converted where the glTF
 * says the image is colour). Row 0 is the top row of the image, as glTF UVs
 * expect (v = 0 at the top). */
typedef struct radm_texture {
    uint32_t width, height;
    float *rgb; /* width*height*3 floats */
    radm_wrap wrap_s, wrap_t;
    float *alpha; /* width*height floats (linear, as stored); NULL: no alpha channel */
} radm_texture;

/* A reference from a material to a texture, with its texcoord set and the
 * KHR_texture_transform (identity when absent) as a 2x3 affine matrix:
 * uv' = (m[0]*u + m[2]*v + m[4], m[1]*u + m[3]*v + m[5]). */
typedef struct radm_texture_ref {
    int32_t texture;   /* index into radm_scene.textures, -1 when none */
    uint32_t texcoord; /* 0 or 1 */
    float transform[6];
} radm_texture_ref;

/* glTF alphaMode: what the base colour's alpha means. */
typedef enum radm_alpha_mode {
    RADM_ALPHA_OPAQUE = 0, /* alpha ignored: every point is surface */
    RADM_ALPHA_MASK = 1,   /* a point is surface where alpha >= alpha_cutoff (cut-outs: leaves, fences) */
    RADM_ALPHA_BLEND = 2   /* alpha is the fraction of light the surface stops (taken as a mask at 0.5) */
} radm_alpha_mode;

/* What of glTF's material model the pipeline uses: the diffuse lobe of
 * glTF's BRDF (metal-rough), whose albedo is
 *     baseColor x (1 - metallic) x (1 - transmission)
 * with baseColor = baseColorFactor x baseColorTexture x COLOR_0, metallic =
 * metallicFactor x the blue channel of metallicRoughnessTexture and
 * transmission = KHR_materials_transmission's factor x the red channel of
 * its texture; emission = emissiveFactor x emissiveTexture x
 * KHR_materials_emissive_strength. The specular lobes (the Fresnel
 * reflection of dielectrics, metals' coloured reflection, roughness), the
 * transmitted light itself, clearcoat, sheen and the rest are not part of a
 * diffuse transfer and are left out. */
typedef struct radm_material {
    float albedo[3]; /* baseColorFactor.rgb, linear */
    float alpha;     /* baseColorFactor.a */
    radm_alpha_mode alpha_mode;
    float alpha_cutoff; /* MASK: 0.5 unless the file says */
    radm_texture_ref albedo_texture;
    float metallic;                        /* metallicFactor: 1 when absent (glTF's default) */
    radm_texture_ref metallic_texture;     /* metallicRoughnessTexture (linear): metallic in blue */
    float transmission;                    /* KHR_materials_transmission transmissionFactor, 0 when absent */
    radm_texture_ref transmission_texture; /* its transmissionTexture (linear): red */
    float emission[3];                     /* emissiveFactor * KHR_materials_emissive_strength */
    radm_texture_ref emission_texture;
    int double_sided;
    char name[64];
} radm_material;


typedef struct radm_camera {
    int perspective;   /* 1 perspective, 0 orthographic */
    float yfov;        /* radians (perspective) */
    float aspect;      /* 0 when the file leaves it to the viewport */
    float znear, zfar; /* zfar 0 = infinite */
    float xmag, ymag;  /* orthographic */
    float world[16];   /* camera-to-world, column-major; looks along -Z */
    char name[64];
} radm_camera;

typedef struct radm_scene {
    uint32_t triangle_count;
    float *positions;    /* 9 floats per triangle */
    float *normals;      /* 9 floats per triangle (geometric when the file has none) */
    float *uv[2];        /* 6 floats per triangle per set; NULL when no primitive has the set */
    uint32_t *material;  /* per triangle, index into materials */
    uint32_t *node;      /* per triangle: the glTF node it came from */
    uint32_t *mesh;      /* per triangle: glTF mesh index */
    uint32_t *primitive; /* per triangle: primitive index inside its mesh */
    float *colors;       /* 9 floats per triangle: COLOR_0's rgb (linear); NULL when no primitive has it
                            (then 1; a primitive without it in a scene that has it: 1 too) */

    uint32_t material_count;
    radm_material *materials; /* glTF's default material (baseColor 1, metallic 1: diffuse
                                   albedo 0) is appended when a primitive has none */
    uint32_t texture_count;
    radm_texture *textures;
    uint32_t light_count;
    radm_light *lights; /* KHR_lights_punctual, world space (radm/light.h) */
    uint32_t camera_count;
    radm_camera *cameras;

    float bounds_min[3], bounds_max[3]; /* of all triangles, metres */
    uint32_t warning_count;             /* things skipped (each told through the load's callback) */
    uint32_t degenerate_count;          /* zero-area triangles dropped (one warning per primitive) */
    uint32_t skipped_primitive_count;   /* non-triangle primitives skipped (one warning each) */
} radm_scene;

/* Frees a scene and everything it owns; NULL-safe. */
void radm_scene_free(radm_scene *scene);

/* Bilinear sample of a texture at (u, v) through its wrap modes; NULL-safe:
 * returns 1,1,1 for texture == NULL. */
void radm_texture_sample(const radm_texture *texture, float u, float v, float out_rgb[3]);

/* Whether the point of triangle t at barycentrics (b1, b2) is surface: 1 for
 * OPAQUE materials; for MASK, base alpha (factor times texture alpha) >=
 * the cutoff; for BLEND, alpha >= 0.5 (a ray either stops or passes: the
 * renderers and the bake treat blended surfaces as stochastic cut-outs at
 * one half, stated in docs). */
int radm_scene_solid_at(const radm_scene *scene, uint32_t t, float b1, float b2);
/* 1 when triangle t's material has cut-outs (MASK or BLEND). */
int radm_scene_has_cutouts(const radm_scene *scene, uint32_t t);

/* The diffuse albedo at a point of triangle t with barycentrics (b1, b2):
 * baseColor (factor x texture x COLOR_0) x (1 - metallic) x (1 -
 * transmission), each with its texture (radm_material). The emission:
 * factor times texture. */
void radm_scene_albedo_at(const radm_scene *scene, uint32_t t, float b1, float b2, float out_rgb[3]);
/* The part of a material's diffuse albedo that does not vary over a
 * surface: baseColorFactor x (1 - metallicFactor) x (1 - transmissionFactor). */
void radm_material_diffuse_factor(const radm_material *m, float out_rgb[3]);
/* Per material (out: material_count x 3), the largest diffuse albedo any of
 * its points can have: the factors with the texture's largest texel (the
 * smallest metallic and transmission), times the largest vertex colour of
 * its triangles. */
void radm_scene_albedo_max(const radm_scene *scene, float *out);
/* 1 when the albedo varies over triangle t: a texture that changes it, or
 * vertex colours. */
int radm_scene_albedo_varies(const radm_scene *scene, uint32_t t);
void radm_scene_emission_at(const radm_scene *scene, uint32_t t, float b1, float b2, float out_rgb[3]);

#ifdef __cplusplus
}
#endif
#endif
