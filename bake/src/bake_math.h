/* bake_math.h (internal to radm_bake): the sampling helpers the bake's modules
 * share (the vector products are radm_common.h's). */
#ifndef RADM_BAKE_MATH_H
#define RADM_BAKE_MATH_H

#include <stdint.h>

#include "radm_common.h" /* radm_dot3, radm_cross3 */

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
