/* golden.h: the golden .radm files of tests/data/radm/, built in memory
 * (gen_golden writes them; test_container_golden checks the committed bytes
 * against a fresh build and the validator against the expected outcome). */
#ifndef RADM_TEST_GOLDEN_H
#define RADM_TEST_GOLDEN_H

#include <stddef.h>
#include <stdint.h>

#include "radm/container.h"

typedef struct golden_file {
    const char *name;      /* file name without folder, e.g. "valid_rgb.radm" */
    int valid;             /* 1: radm validate must accept it */
    radm_problem_id first; /* when invalid: the first problem reported */
    const char *what;      /* one line: what the file shows */
} golden_file;

size_t golden_count(void);
const golden_file *golden_info(size_t index);
/* Builds file index into a malloc'd buffer. Returns 0 on success. */
int golden_build(size_t index, uint8_t **bytes, size_t *size);

/* The worked example of SPEC.md 9.5. */
int golden_worked_example(uint8_t **bytes, size_t *size);

#endif
