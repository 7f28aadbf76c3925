/* radm_common.h: the few helpers every part of the project shares, header-only
 * and never installed (target radm_common): the monotonic clock, the thread
 * count rule and the 3-vector products. One definition each, so that a
 * "0 threads" or a timing means the same in the bake, the runtime and the
 * tools. */
#ifndef RADM_COMMON_H
#define RADM_COMMON_H

#include <math.h>
#include <stdint.h>
#include <time.h>
#include <unistd.h>

/* Seconds on CLOCK_MONOTONIC: for durations only (the origin is arbitrary). */
static inline double radm_monotonic_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The processors online now, at least 1. */
static inline uint32_t radm_online_processors(void)
{
    const long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 0 ? (uint32_t)(n < 4096 ? n : 4096) : 1u;
}

/* The project's one rule for a `threads` option: 0 means one thread per
 * online processor, any other value is taken as given. Results never depend
 * on it, only the time they take. */
static inline uint32_t radm_threads_resolve(uint32_t threads) { return threads ? threads : radm_online_processors(); }

static inline double radm_dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static inline void radm_cross3(const double a[3], const double b[3], double o[3])
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

/* The radical inverse of i in base b: the Halton sequence's coordinates
 * (the bake's face rays, and the patch reference that looks through the
 * same faces). */
/* KHR_lights_punctual's falloff of a point or spot light at distance d > 0
 * (metres): 1 / d^2, windowed to 0 at range by (1 - (d / range)^4)^2 when
 * range > 0 (0: infinite). The one formula of the runtime's direct-light
 * helper, the renderers and the bake's sender weights. */
static inline double radm_khr_falloff(double d, double range)
{
    double a = 1.0 / (d * d);
    if (range > 0.0) {
        const double q = d / range, w = 1.0 - q * q * q * q;
        a *= w > 0.0 ? w * w : 0.0;
    }
    return a;
}

/* A spot light's cone at cd, the cosine of the angle between its axis and
 * the direction to the point: smoothstep-free KHR form, the square of the
 * clamped linear ramp from the outer cone (0) to the inner one (1):
 * radm_khr_cone, or radm_khr_cone_at with co and span worked out once per
 * light by radm_khr_cone_span (the same bits). */
static inline double radm_khr_cone_at(double cd, double co, double span)
{
    double s = (cd - co) / span;
    s = s < 0.0 ? 0.0 : s > 1.0 ? 1.0 : s;
    return s * s;
}
/* co = cos(outer) and the returned span = fmax(1e-3, cos(inner) - co). */
static inline double radm_khr_cone_span(double inner, double outer, double *co)
{
    *co = cos(outer);
    return fmax(1e-3, cos(inner) - *co);
}
static inline double radm_khr_cone(double cd, double inner, double outer)
{
    double co;
    const double span = radm_khr_cone_span(inner, outer, &co);
    return radm_khr_cone_at(cd, co, span);
}

static inline double radm_halton(uint32_t i, uint32_t b)
{
    double f = 1.0, r = 0.0;
    while (i > 0) {
        f /= (double)b;
        r += f * (double)(i % b);
        i /= b;
    }
    return r;
}

#endif
