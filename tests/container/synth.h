/* synth.h: synthetic .radm descriptions for the container tests and the
 * golden-file generator (deterministic: same parameters, same bytes). */
#ifndef RADM_TEST_CONTAINER_SYNTH_H
#define RADM_TEST_CONTAINER_SYNTH_H

#include <stddef.h>
#include <stdint.h>

#include "radm/container.h"

typedef struct synth_params {
    uint64_t seed;
    uint32_t patches;   /* N */
    uint32_t out_every; /* every out_every-th patch is left out of the matrix (0: none) */
    uint32_t channels;  /* 1 or 3 */
    uint32_t tile_size;
    uint32_t bc1_decoder;
    int absent_every;   /* every absent_every-th tile is absent (0: none) */
    int sparse_per_row; /* sparse entries per row (0: no SPRS) */
    int emitters;       /* every emitters-th patch emits (0: none); EMIT when > 0 */
    int provenance;
    int stats;
} synth_params;

typedef struct synth {
    radm_write_desc desc;
    radm_patch *patches;
    uint32_t *perm;
    uint8_t **tiles;
    uint32_t tile_count;
    uint32_t *row_start, *col;
    float *value;
    uint32_t *emit_index;
    float *emit_ff;
    radm_stat stats[4];
} synth;

/* Fills s from p (all arrays malloc'd); returns 0 on success. */
int synth_make(synth *s, const synth_params *p);
void synth_free(synth *s);

/* Recomputes every CRC of a .radm image in place (section payloads, the
 * directory, the header), so a test can damage one field and see only the
 * problem it planted. Sizes and offsets are trusted as far as they are in range. */
void synth_fix_crcs(uint8_t *bytes, size_t size);

#endif
