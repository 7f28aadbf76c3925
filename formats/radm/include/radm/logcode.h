/* radm/logcode.h: the 8-bit log code of the dense transfer (decode side).
 *
 * The paper maps a value v in (0, vmax] to v' = (ln(v / vmax) / L + 1) * 255
 * with L = 25 and decodes v = vmax * exp((v'/255 - 1) * L). radm keeps that
 * formula per channel (vmax and L are stored per channel) and reserves code 0
 * for an exact zero, so the many entries of T that are exactly 0 (patches that
 * do not see each other, padding) decode to 0, not to vmax * e^-L:
 *
 *   q = 0        -> 0
 *   q = 1..255   -> vmax * exp((q / 255 - 1) * L)     (q = 255 gives vmax)
 *
 * The paper's L is 25; a fitted L maps the smallest value the encoder keeps to
 * q = 1, i.e. L = ln(vmax / vmin) * 255 / 254. The arithmetic is done in
 * double and rounded once to float, so every reader gets the same table. */
#ifndef RADM_LOGCODE_H
#define RADM_LOGCODE_H

#include "radm/export.h"

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The paper's log range. */
#define RADM_LOGCODE_PAPER_RANGE 25.0f

/* Fills table[q] with the decoded value of code q (see above). vmax and L are
 * expected finite and > 0 (the container checks this when it reads them);
 * if either is not, the table is all zeros. */
RADM_API void radm_logcode_table(float vmax, float L, float table[256]);

/* The decoded value of one code q, the same number as radm_logcode_table's
 * table[q]. */
RADM_API float radm_logcode_decode(uint8_t q, float vmax, float L);

#ifdef __cplusplus
}
#endif
#endif
