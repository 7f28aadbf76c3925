/* radm_render.h: images of a scene for the tools (internal; not installed).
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

#include <stddef.h>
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
    int final_gather;      /* with the patches: a final gather over the whole scene (the
                                 first bounce computed at each ray's hit, the patches' light
                                 for the later ones) instead of the two-voxel near field;
                                 less bias, more grain (docs/ARCHITECTURE.md, "Display") */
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

/* An open baked scene: its RADM_radiosity_transfer extension and the .radm
 * it references (mapped, or the glb's own buffer view), checked as
 * radm_render_baked checks them. */
typedef struct radm_baked radm_baked;
radm_result radm_baked_open(const char *gltf_path, radm_baked **out, radm_error *err);
void radm_baked_close(radm_baked *b);
const struct radm_asset *radm_baked_asset(const radm_baked *b);

/* The patches' light under the scene's own lights, as radm_render_baked
 * computes it before shading (the CPU runtime): exitance (N x 3, patch
 * order) is what of each patch's radiosity is not direct light, the
 * runtime's B - E - D; direct_irradiance (N x 3, or NULL) the direct
 * irradiance at each patch's point measured on the real triangles, which
 * (times the albedo) is the D it was fed. */
radm_result radm_baked_patch_light(const radm_baked *b, const struct radm_scene *scene, const radm_render_options *opts,
                                   float *exitance, float *direct_irradiance, radm_error *err);

/* The display's indirect irradiance at given surface points (count points
 * and unit normals, 3 floats each): what radm_render_patches would give a
 * pixel that sees that point (opts->indirect_volume: the volume's sample;
 * otherwise the interpolation between patches plus the near-field gather),
 * from the same exitance (N x 3, patch order). out: count x 3. */
radm_result radm_render_indirect_points(const struct radm_scene *scene, const struct radm_asset *asset,
                                        const float *exitance, const radm_render_options *opts, const float *points,
                                        const float *normals, size_t count, float *out, radm_error *err);

/* The path-traced reference of every patch of a baked scene (patchref.c):
 * the indirect and the direct irradiance of the real surface the patch
 * stands for (the points the bake samples it by: the look rays' hits through
 * its voxel face, rt_patch_surface), by the path tracer's estimator, with as
 * many paths per patch as bring the patch of median indirect light to the
 * target noise (relative standard error). */
typedef struct radm_patch_reference_options {
    uint32_t threads;              /* 0 = online processors */
    uint64_t seed;                 /* 0 = 1 */
    double noise;                  /* target on the patch of median indirect light; 0 = 0.01 */
    uint32_t min_paths, max_paths; /* per patch: the first pass, the cap; 0 = 256, 16384 */
    uint32_t bounces;              /* 0 = all; b: only light of at most b bounces */
    uint32_t area_samples;         /* emitter pattern side for the direct light, 0 = 8 */
    void (*progress)(void *user, uint64_t done, uint64_t total); /* from workers, in 1/1000; optional */
    void *progress_user;
} radm_patch_reference_options;

typedef struct radm_patch_reference {
    uint32_t count;             /* the asset's patches */
    float *indirect;            /* count x 3: indirect irradiance (after >= 1 bounce) */
    float *direct;              /* count x 3: direct irradiance (punctual lights and emitters) */
    float *noise;               /* count: relative standard error of indirect (luminance); -1 when 0 */
    float *coverage;            /* count: the share of the gathers that met a surface */
    uint32_t *points;           /* count: surface points found (0: edge-on, the face's used) */
    float *sample_p, *sample_n; /* count x samples_per_patch x 3: the points and their normals */
    uint32_t samples_per_patch;
    uint32_t paths;      /* per patch */
    double median_noise; /* of the patch of median indirect light */
    uint64_t rays;
    double seconds;
} radm_patch_reference;

radm_result radm_patch_reference_make(const struct radm_scene *scene, const struct radm_asset *asset,
                                      const radm_patch_reference_options *opts, radm_patch_reference *out,
                                      radm_error *err);
void radm_patch_reference_free(radm_patch_reference *r);

/* The error split by stage on the patches (patchcmp.c): the indirect
 * irradiance of the exact float64 patch model, of the decoded file and of
 * the display, each against the path-traced reference of every patch. */
typedef struct radm_patch_compare_options {
    radm_render_options render;             /* the display (indirect_volume), threads, area samples */
    radm_patch_reference_options reference; /* the reference's paths and noise */
    int skip_exact;                         /* leave out the float64 model (it rebuilds F: N^2 floats) */
} radm_patch_compare_options;

typedef struct radm_patch_figure {
    double ratio;        /* sum over patches of the model's over the reference's (luminance) */
    double rel_rms;      /* relative RMS over patches and channels */
    double median_ratio; /* median per-patch ratio over the patches of at least 1% of the mean */
} radm_patch_figure;

/* The form factors' first hits given a patch by one landing rule
 * (radm_formfactor.h: member, entry, carried), weighed against the light
 * they find: each hit's albedo x the direct irradiance at the hit point
 * (shadow rays, as the reference's), the first bounce of the direct light. */
typedef struct radm_landing_figure {
    uint64_t rays; /* first hits the rule gave (256 rays of each patch) */
    double share;  /* their share of the light all first hits find */
    double plain;  /* the light the model gives them (the patch's albedo x the reference's plain mean of
                      its direct irradiance) over the light they find; 0 for carried hits */
    double fed;    /* the same with the direct light the display feeds */
} radm_landing_figure;

typedef struct radm_patch_figures {
    uint32_t patches;                       /* in the file */
    uint32_t measured;                      /* those with indirect light in the reference or a model */
    radm_patch_figure exact, file, display; /* indirect irradiance against the reference's */
    radm_patch_figure direct;               /* the direct irradiance fed against the reference's */
    radm_patch_figure exact_ref_feed;       /* the exact model fed the reference's direct light: the
                                               transfer's error without the feed's */
    radm_patch_figure exact_gather;         /* one gather through the exact model's F of the reference's
                                               own radiosity: F's error alone */
    radm_landing_figure landing[3];         /* by rule: member, entry, carried (skip_exact: zeros) */
    double exact_residual;                  /* the float64 solve's relative residual */
    uint32_t paths;                         /* reference paths per patch */
    double noise;                           /* the reference's relative noise on the patch of median light */
    double seconds_reference, seconds_exact;
} radm_patch_figures;

/* csv_path (NULL: none): one row per patch with every value. */
radm_result radm_compare_patches(const char *gltf_path, const struct radm_scene *scene,
                                 const radm_patch_compare_options *opts, radm_patch_figures *out, const char *csv_path,
                                 radm_error *err);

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
    /* Artefacts: among the blocks where the reference's indirect light is at
     * least a quarter of its light and at least a twentieth of its mean
     * indirect light (shadows, ceilings, corners: where the indirect light
     * is what one sees; the eligible ones), those whose baked indirect light
     * is above twice or below half the reference's. */
    uint32_t artefact_eligible, artefact_bright, artefact_dark;
    double artefact_share; /* (bright + dark) / eligible; NaN without eligible blocks */
} radm_compare_figures;

/* Block flags (block_flags, when not NULL: ceil(width / block) x ceil(height
 * / block) bytes, row-major): 0 not eligible, 1 eligible and within 2x, 2
 * too bright, 3 too dark. */
#define RADM_COMPARE_BLOCK_OK     1
#define RADM_COMPARE_BLOCK_BRIGHT 2
#define RADM_COMPARE_BLOCK_DARK   3
radm_result radm_compare_images(const float *render, const float *direct, const float *reference,
                                const uint8_t *emitter_mask, uint32_t width, uint32_t height, uint32_t block,
                                radm_compare_figures *out, uint8_t *block_flags, radm_error *err);

#ifdef __cplusplus
}
#endif
#endif
