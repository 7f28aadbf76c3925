/* font.h: the plotter's 5 x 7 bitmap font (internal to radm_report). */
#ifndef RADM_REPORT_FONT_H
#define RADM_REPORT_FONT_H

#define RADM_FONT_W 5
#define RADM_FONT_H 7

/* The 7 rows of character ch (bit 4 = leftmost pixel); '?' for anything
 * outside printable ASCII. */
const unsigned char *radm_font_glyph(int ch);

#endif
