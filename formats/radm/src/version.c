/* version.c: the library's own version (radm/version.h), compiled in so
 * that it is the library's, not the headers' a program was built with. */
#include "radm/version.h"

const char *radm_version(void) { return RADM_VERSION_STRING; }

uint32_t radm_version_number(void) { return RADM_VERSION_NUMBER; }
