/* radm/light.h: the one punctual light type of radm (installed with the
 * runtime): what the glTF importer reads from KHR_lights_punctual (the
 * scene's lights, the scene model, radm_scene.h), what the bake's sender weights, the
 * renderers and the path tracer light with, and what an engine hands the
 * runtime's direct-light helper (radm/runtime.h radm_direct_light). Types
 * only: no library to link. */
#ifndef RADM_LIGHT_H
#define RADM_LIGHT_H

#ifdef __cplusplus
extern "C" {
#endif

/* KHR_lights_punctual light types. */
typedef enum radm_light_type {
    RADM_LIGHT_INVALID = 0,
    RADM_LIGHT_DIRECTIONAL = 1,
    RADM_LIGHT_POINT = 2,
    RADM_LIGHT_SPOT = 3,
    RADM_LIGHT_MAX_ENUM
} radm_light_type;

/* One punctual light in world space (metres), as KHR_lights_punctual
 * defines it: colour * intensity is the illuminance (lux) of a directional
 * light on a surface facing it, or the luminous intensity (candela) of a
 * point or spot light, so irradiance = colour * intensity * cos / d^2. */
typedef struct radm_light {
    radm_light_type type;
    float position[3];  /* point, spot */
    float direction[3]; /* directional, spot: where the light travels (need not be unit) */
    float color[3];     /* linear RGB, times intensity */
    float intensity;
    float range;      /* point, spot: > 0 windows the falloff to 0 at range; 0 = infinite */
    float inner_cone; /* spot: radians, 0 <= inner < outer <= pi/2 */
    float outer_cone;
} radm_light;

#ifdef __cplusplus
}
#endif
#endif
