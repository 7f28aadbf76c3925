/* radm/render.h: images of a scene for the tools (internal; not installed).
 *
 *   radm_pathtrace  an unbiased path-traced reference of any imported scene;
 *   radm_render_baked  the display of a baked scene: per-pixel direct light
 *                   plus the indirect light of the .radm's patches.
 *
 * Units: every pixel value is in the unit of the radiosity pipeline, pi times
 * the radiance (so a Lambertian surface of exitance B shows B). An emissive
 * material of emission e (emissiveFactor * strength) is a Lambertian emitter
 * of exitance e (the .radm's patch emission); a punctual light of intensity I
 * (candela) at distance d gives irradiance E = I cos / d^2 and a surface of
 * albedo a shows a * E: exactly what radm_direct_light feeds the transfer,
 * so the two renderers and the runtime agree on what a light means.
 *
 * Images are float RGB, row 0 at the top, width * height * 3 floats. */
#ifndef RADM_RENDER_H
#define RADM_RENDER_H

#include <stdint.h>
#include "radm/container.h" /* radm_feed, radm_bc1_decoder */
#include "radm/result.h"

#ifdef __cplusplus
extern "C" {
#endif

struct radm_scene;

typedef struct radm_pathtrace_options {
    uint32_t width, height; /* 0 = 256 */
    int32_t camera;         /* index into scene->cameras; -1 or no camera = a default view */
    uint32_t spp;           /* samples per pixel, 0 = 64 */
    uint64_t seed;
    uint32_t threads;   /* 0 = online processors */
    uint32_t rr_depth;  /* bounces before Russian roulette, 0 = 3 */
    uint32_t max_depth; /* 0 = unbiased (no limit); k = light gathered at the first k
                                 surface points only: 1 = direct light, 1 + b = b bounces of
                                 indirect light (to compare with a b-bounce transfer) */
    /* Optional progress: rows finished out of total, called from workers. */
    void (*progress)(void *user, uint64_t done, uint64_t total);
    void *progress_user;
    /* Optional out, width * height bytes: 1 where some camera ray hit emission
     * (the pixels noise_surface_rel leaves out), else 0. NULL: not written. */
    uint8_t *emitter_mask;
} radm_pathtrace_options;

typedef struct radm_pathtrace_stats {
    uint32_t spp_a, spp_b;    /* samples of the two halves (seed, derived seed) */
    double noise_half_rel;    /* rel. RMS noise of one half: rms(A-B)/sqrt(2)/rms(image); -1 if spp < 2 */
    double noise_rel;         /* of the output image (both halves): rms(A-B)/2/rms(image) */
    double noise_surface_rel; /* as noise_rel over the pixels that see no emitter directly */
    uint32_t emitter_pixels;  /* pixels left out of noise_surface_rel */
    double mean[3];           /* mean pixel value per channel */
    uint64_t rays;
    double seconds;
} radm_pathtrace_stats;

/* Path-traces scene into rgb (caller-allocated width*height*3 floats).
 * Lambertian surfaces (two-sided reflection, the material's albedo and
 * textures); emissive surfaces emit from their front (the side the shading
 * normals point to; both sides when doubleSided); next-event estimation
 * samples the emissive triangles by power and every punctual light with a
 * shadow ray at every diffuse vertex; emission reached by a bounce is then
 * not counted again (only camera rays see emitters directly), which keeps
 * the estimator unbiased without MIS since every BSDF is diffuse. Russian
 * roulette after rr_depth bounces. The image is the average of two halves
 * rendered with different seeds; their difference measures the noise
 * (stats). Per-pixel random streams seeded from (pixel index, seed): the
 * same bytes for any thread count. */
radm_result radm_pathtrace(const struct radm_scene *scene, const radm_pathtrace_options *opts, float *rgb,
                           radm_pathtrace_stats *stats, radm_error *err);

typedef enum radm_render_backend { RADM_RENDER_CPU = 0, RADM_RENDER_GL = 1 } radm_render_backend;

/* What the caller must supply for the GL backend: a current GL >= 3.3 core
 * context's getProcAddress (radm/runtime_gl.h radm_gl_get_proc shape). */
typedef void *(*radm_render_get_proc)(void *user, const char *name);

typedef struct radm_render_options {
    uint32_t width, height; /* 0 = 256 */
    int32_t camera;
    radm_render_backend backend;
    radm_render_get_proc gl_get_proc; /* GL backend: required */
    void *gl_user;
    uint32_t threads;      /* CPU runtime and ray casting; 0 = online processors */
    uint32_t area_samples; /* side of the fixed stratified pattern for emitters, 0 = 8 (64) */
    int direct_only;       /* leave out the patches' indirect light (to see what it adds) */
    int nearest_patch;     /* indirect light of the one patch under each point, no
                                 interpolation (shows the voxel blocks it hides; tests) */
    int indirect_volume;   /* the indirect light by the irradiance volume (radm_volume_sample,
                                 what radm_indirect.glsl computes on a GPU) instead of the
                                 visibility-tested patch interpolation */
} radm_render_options;

typedef struct radm_render_stats {
    uint32_t patches;
    radm_feed feed;               /* of the file */
    double solve_ms;              /* the runtime's frame (solve) time */
    radm_bc1_decoder file_rule;   /* the rule the file was encoded for */
    radm_bc1_decoder driver_rule; /* GL backend: the one the driver follows (radm_gl_driver_rule;
                                   RADM_BC1_DECODER_INVALID: none of the four); CPU backend: INVALID */
    double seconds;
    double mean[3];
    char radm_path[1024];
} radm_render_stats;

/* Renders the baked scene gltf_path (already loaded as scene): reads its
 * RADM_radiosity_transfer extension and the .radm it references, evaluates
 * the transfer on the chosen backend under the scene's own lights and shades
 * every pixel. Fails with RADM_ERROR_SCENE naming the glTF when the file has
 * no extension, or the .radm's error when it is missing or damaged. */
radm_result radm_render_baked(const char *gltf_path, const struct radm_scene *scene, const radm_render_options *opts,
                              float *rgb, radm_render_stats *stats, radm_error *err);

struct radm_asset;

/* Renders scene as radm_render_baked does (direct light per pixel, the
 * patches' indirect light spread over the surfaces), but with the indirect
 * light given: indirect[N * 3] in patch order is the part of each patch's
 * radiosity that is not direct light (B - E - D for a feed-direct asset,
 * B - D for feed emission), from any solver (the report's classical and
 * uncompressed variants). asset gives the patch grid and the feed; it is
 * only read. opts->backend is ignored (nothing is solved here); stats has no
 * solve time or path. */
radm_result radm_render_patches(const struct radm_scene *scene, const struct radm_asset *asset, const float *indirect,
                                const radm_render_options *opts, float *rgb, radm_render_stats *stats, radm_error *err);

/* A baked render against a path-traced reference of the same view. The
 * pixels that see an emitter (emitter_mask, from radm_pathtrace) are left
 * out everywhere. "Indirect" is what is not direct light: render - direct
 * for the bake, reference - direct for the path tracer (direct: the same
 * render with direct_only, the exact per-pixel direct light both share). */
typedef struct radm_compare_figures {
    double mean_indirect_ratio;    /* mean baked indirect / mean reference indirect */
    double indirect_share;         /* the reference's indirect / its whole image */
    double block_rel_rms_with;     /* block x block means: render vs reference, rel. RMS */
    double block_rel_rms_without;  /* the same for the direct-only render */
    double error_removed;          /* 1 - with / without: what the baked light fixes */
    double indirect_block_rel_rms; /* baked indirect vs reference indirect, blocks */
    uint32_t block, blocks, surface_pixels, emitter_pixels;
} radm_compare_figures;

radm_result radm_compare_images(const float *render, const float *direct, const float *reference,
                                const uint8_t *emitter_mask, uint32_t width, uint32_t height, uint32_t block,
                                radm_compare_figures *out, radm_error *err);

#ifdef __cplusplus
}
#endif
#endif
