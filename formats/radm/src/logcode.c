/* logcode.c: the 8-bit log code decode (radm/logcode.h). */
#include "radm/logcode.h"

#include <math.h>

static int usable(float vmax, float L) { return isfinite(vmax) && isfinite(L) && vmax > 0.0f && L > 0.0f; }

float radm_logcode_decode(uint8_t q, float vmax, float L)
{
    if (q == 0 || !usable(vmax, L)) return 0.0f;
    if (q == 255) return vmax; /* exp(0) is exact, but say so */
    return (float)((double)vmax * exp(((double)q / 255.0 - 1.0) * (double)L));
}

void radm_logcode_table(float vmax, float L, float table[256])
{
    for (int q = 0; q < 256; q++) table[q] = radm_logcode_decode((uint8_t)q, vmax, L);
}
