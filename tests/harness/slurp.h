/* slurp.h: the one whole-file reader of the tests (header-only).
 *
 *     size_t n;
 *     unsigned char *bytes = radm_test_slurp(path, &n); // free() it
 *
 * The bytes are 16-byte aligned (as radm_parse wants them) and followed by
 * a NUL (for strstr on text files); NULL with *size 0 when the file cannot
 * be opened or read whole. */
#ifndef RADM_TEST_SLURP_H
#define RADM_TEST_SLURP_H

#include <stdio.h>
#include <stdlib.h>

static inline unsigned char *radm_test_slurp(const char *path, size_t *size)
{
    *size = 0;
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    long n = -1;
    if (fseek(f, 0, SEEK_END) == 0) n = ftell(f);
    if (n < 0 || fseek(f, 0, SEEK_SET) != 0) {
        fclose(f);
        return NULL;
    }
    unsigned char *p = aligned_alloc(16, ((size_t)n + 1 + 15) / 16 * 16);
    if (p && fread(p, 1, (size_t)n, f) != (size_t)n) {
        free(p);
        p = NULL;
    }
    fclose(f);
    if (!p) return NULL;
    p[n] = 0;
    *size = (size_t)n;
    return p;
}

#endif
