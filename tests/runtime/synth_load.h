/* synth_load.h: a synthetic .radm written through the container writer and
 * parsed, for the runtime tests (header-only so its CHECKs count in the test
 * that includes it: check.h keeps its failure counter per file). */
#ifndef RADM_TEST_SYNTH_LOAD_H
#define RADM_TEST_SYNTH_LOAD_H

#include <string.h>

#include "check.h"
#include "radm/container.h"
#include "radm_synth.h"

typedef struct loaded {
    uint8_t *bytes;
    size_t size;
    radm_asset asset;
} loaded;

static int load_synth(const radm_synth_options *o, loaded *l)
{
    radm_error err;
    memset(&err, 0, sizeof err);
    memset(l, 0, sizeof *l);
    radm_result r = radm_synth_write(o, &l->bytes, &l->size, &err);
    CHECK_MSG(r == RADM_OK, "radm_synth_write: %s", err.message);
    if (r != RADM_OK) return 0;
    r = radm_parse(l->bytes, l->size, &l->asset, &err);
    CHECK_MSG(r == RADM_OK, "radm_parse: %s", err.message);
    return r == RADM_OK;
}

#endif
