/* radm_synth.h: synthetic .radm files with the real layout, for `radm bench`
 * and the runtime tests (random BC1 blocks, absent tiles, sparse part,
 * emitter columns, a permutation, patches outside the matrix). Internal to
 * the tools; not installed. */
#ifndef RADM_SYNTH_H
#define RADM_SYNTH_H

#include <stddef.h>
#include <stdint.h>

#include "radm/container.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct radm_synth_options {
    uint32_t n, m;      /* patches, matrix size (m <= n) */
    uint32_t channels;  /* 1 or 3 */
    uint32_t tile_size; /* multiple of 4 */
    radm_bc1_decoder decoder;
    radm_feed feed;
    double absent;     /* fraction of tiles left out, 0..1 */
    double zero;       /* fraction of zero blocks, 0..1 (0: 1/16, as in the bench) */
    int sparse;        /* 1: about 2 sparse entries per row */
    uint32_t emitters; /* emissive in-matrix patches (with EMIT columns when > 0) */
    uint64_t seed;
} radm_synth_options;

/* Writes the file into a malloc'd buffer (free() it). Returns RADM_OK or the
 * writer's error. */
radm_result radm_synth_write(const radm_synth_options *o, uint8_t **out, size_t *size, radm_error *err);

/* A small deterministic generator (splitmix64). */
uint64_t radm_synth_next(uint64_t *state);
double radm_synth_uniform(uint64_t *state); /* [0, 1) */

#ifdef __cplusplus
}
#endif
#endif
