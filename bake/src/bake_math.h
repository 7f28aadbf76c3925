/* bake_math.h (internal to radm_bake): the small vector and sampling helpers
 * the bake's modules share. */
#ifndef RADM_BAKE_MATH_H
#define RADM_BAKE_MATH_H

#include <stdint.h>

static inline double radm_dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static inline void radm_cross3(const double a[3], const double b[3], double o[3])
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

/* The radical inverse of i in base b: the Halton sequence's coordinates. */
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
