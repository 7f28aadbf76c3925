/* logcode_encode.h: radm_logcode_encode_with's body, inline for the
 * compressor's per-entry loop (private to bake/src/compress). */
#ifndef RADM_LOGCODE_ENCODE_H
#define RADM_LOGCODE_ENCODE_H

#include <stdint.h>
#include <string.h>

#include "radm_compress.h"

/* log2(v) for finite v > 0 to about 2e-4 (the exponent, plus a quartic
 * least-squares fit of log2 on the mantissa in [1, 2)); subnormals come out
 * low, which the bracket search corrects. */
static inline float logcode_log2_rough(float v)
{
    uint32_t b;
    memcpy(&b, &v, sizeof b);
    const float e = (float)((int)(b >> 23 & 0xffu) - 127);
    b = (b & 0x7fffffu) | 0x3f800000u;
    float m;
    memcpy(&m, &b, sizeof m);
    const float t = m - 1.0f;
    return e + t * (1.4385468f + t * (-0.67808149f + t * (0.32363037f - 0.084285093f * t)));
}

static inline uint8_t logcode_encode_inline(const radm_logcode_coder *c, float v, int *above, int *below, int *flushed)
{
    if (above) *above = 0;
    if (below) *below = 0;
    if (flushed) *flushed = 0;
    if (!(v > 0.0f) || !c->valid) return 0;
    if (v >= c->vmax) {
        if (v > c->vmax && above) *above = 1;
        return 255;
    }
    /* The bracket level[q] <= v < level[q + 1] (level[255] = vmax > v): a
     * guess from the rough log, then exact steps, so the code depends on the
     * levels alone, not on the guess. */
    const double *level = c->level, dv = (double)v;
    float g = c->guess_a * logcode_log2_rough(v) + c->guess_b;
    int q = g > 0.0f ? (g < 254.0f ? (int)g : 254) : 0;
    while (q < 254 && dv >= level[q + 1]) q++;
    while (q > 0 && dv < level[q]) q--;
    if (q == 0) {
        /* Below the range: code 1 or the exact zero, whichever is nearer in
         * the linear domain (that is the error the radiosity sees). */
        if (below) *below = 1;
        if (dv < 0.5 * level[1]) {
            if (flushed) *flushed = 1;
            return 0;
        }
        return 1;
    }
    /* Nearest code in the linear domain between the two neighbours (the log
     * midpoint would round towards the larger value too often). */
    return (uint8_t)(dv - level[q] <= level[q + 1] - dv ? q : q + 1);
}

#endif
