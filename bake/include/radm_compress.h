/* radm_compress.h: compression of a transfer matrix T into the .radm dense
 * (BC1 of 8-bit log codes) and sparse (float32 CSR) parts, and back.
 *
 * Pipeline (radm_compress): one symmetric permutation (radm_reorder) puts the
 * M x M matrix in storage order; a threshold splits it into a dense part and a
 * sparse part (radm_split); each channel of the dense part is log encoded
 * (radm/logcode.h) with its own vmax and log range L; the log codes form an
 * image (row = storage row = image y, column = image x, padded with zeros to a
 * multiple of 4; channels 0,1,2 -> R,G,B; a grey transfer has one channel and
 * it goes to G, the 6-bit one) cut into square tiles and compressed to BC1
 * blocks for a named GPU decoding rule (radm/bc1.h). Tiles that decode to all
 * zeros are left out; no sparse entries are stored when nothing is above the
 * threshold. The result can be decoded back (radm_compressed_decode) for the
 * error figures (radm_transfer_rel_fro, radm_radiosity_error).
 *
 * Input layout: per channel a float32 row-major M x M array (row = receiver,
 * column = sender) in patch order. Storage order: perm[s] = patch index of
 * storage row/column s. Deterministic: the same input and options give the
 * same bytes for any thread count. The library never prints. */
#ifndef RADM_COMPRESS_H
#define RADM_COMPRESS_H

#include <stddef.h>
#include <stdint.h>

#include "radm/bc1.h"
#include "radm/container.h"
#include "radm/result.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- reordering --------------------------------------------------------- */

typedef enum radm_order {
    RADM_ORDER_DEFAULT = 0,    /* = RADM_ORDER_SPATIAL (measured: as good, far faster) */
    RADM_ORDER_NONE = 1,       /* identity */
    RADM_ORDER_SPATIAL = 2,    /* by patch axis, then a Morton curve over the centres */
    RADM_ORDER_SIMILARITY = 3, /* greedy nearest-neighbour chain on row features, then 2-opt */
    RADM_ORDER_MAX_ENUM
} radm_order;

/* Computes a permutation perm[s] = patch index (s = storage position) of the
 * m patches. centre (m x 3) and axis (m entries, 0..5: +x -x +y -y +z -z) are
 * needed by RADM_ORDER_SPATIAL and RADM_ORDER_SIMILARITY (its seed); T and
 * channels (1 or 3) by RADM_ORDER_SIMILARITY only (may be NULL otherwise).
 * Returns RADM_ERROR_INVALID_ARGUMENT for m == 0, a missing input, or a
 * non-finite centre; RADM_ERROR_OUT_OF_MEMORY. */
radm_result radm_reorder(radm_order order, uint32_t m, const float (*centre)[3], const uint8_t *axis,
                         const float *const *T, uint32_t channels, uint32_t *perm, radm_error *err);

/* A short name: "none", "spatial", "similarity" (DEFAULT gives "spatial"). */
const char *radm_order_name(radm_order order);

/* ---- compression options ------------------------------------------------ */

/* The split rule is the container's radm_split (radm/container.h): one
 * name per concept. In the options 0 means the default, RADM_SPLIT_ZERO
 * (measured: equal radiosity RMS, lower transfer and worst-patch error;
 * docs/BENCHMARKS.md). RADM_SPLIT_ZERO is the paper's rule (an entry above
 * the threshold is zeroed in the dense part and stored whole in the sparse
 * part); RADM_SPLIT_CLAMP keeps min(T, threshold) per channel dense and only
 * the residual T - threshold sparse. */

typedef enum radm_log_range {
    RADM_LOG_RANGE_DEFAULT = 0, /* = RADM_LOG_RANGE_FITTED */
    RADM_LOG_RANGE_PAPER = 1,   /* L = 25 */
    RADM_LOG_RANGE_FITTED = 2,  /* per channel L = ln(vmax / vmin) * 255/254, vmin the
                                   smallest kept value, vmin chosen among quantiles of the
                                   positive dense values by measured error */
    RADM_LOG_RANGE_MAX_ENUM
} radm_log_range;

typedef enum radm_bc1_encoder {
    RADM_BC1_ENCODER_DEFAULT = 0, /* = RADM_BC1_ENCODER_RADM */
    RADM_BC1_ENCODER_STB = 1,     /* stb_dxt.h, high-quality mode */
    RADM_BC1_ENCODER_SQUISH = 2,  /* libsquish, iterative cluster fit */
    RADM_BC1_ENCODER_RADM = 3,    /* matrix-aware: endpoints refined for the linear-domain
                                     error under the file's decoder rule, with a row-bias
                                     penalty and the 3-colour mode for exact zeros */
    RADM_BC1_ENCODER_MAX_ENUM
} radm_bc1_encoder;

/* Zero-initialised options are the defaults. */
typedef struct radm_compress_options {
    radm_split split;
    /* 0: auto (threshold among quantiles of the entries, by measured error times
     * bytes, under max_bytes_per_entry); > 0: explicit (an entry goes to the
     * sparse part when any channel is above it); +INFINITY: nothing sparse.
     * Negative or NaN: RADM_ERROR_INVALID_ARGUMENT. */
    double threshold;
    radm_log_range log_range;
    radm_bc1_encoder encoder;
    radm_bc1_decoder decoder;   /* 0: RADM_BC1_DECODER_D3D10 */
    uint32_t tile_size;         /* multiple of 4, <= 16384; 0: 4096 (or the padded size
                                   if smaller) */
    uint32_t threads;           /* worker threads; 0: one per online processor; the bytes never
                                   depend on it */
    int no_bias_correction;     /* nonzero: keep vmax as fitted (see radm_compressed) */
    int sse2_only;              /* nonzero: the radm encoder's SSE2 cost path even where the CPU has
                                   AVX2 (the same bytes: a check, not a setting) */
    double max_bytes_per_entry; /* budget for the auto threshold (dense + sparse bytes
                                   per matrix entry, M^2 entries); 0: 0.53 */
    /* Optional, m entries in patch order: how much light each sender is
     * expected to send (e.g. the norm over channels of the scene's own direct
     * light D). The error the radiosity sees in column j scales with it, so
     * the BC1 encoder weights column j by it and the threshold and log-range
     * trials measure the radiosity error with it. NULL: all senders alike.
     * Must be finite and >= 0 (else RADM_ERROR_INVALID_ARGUMENT). */
    const float *sender_weight;
    /* Optional, m entries in patch order each (NULL: not given): up to two
     * direct-light feeds (the norm over channels of D per sender, e.g. the
     * scene's lights on the real triangles and as the runtime's own helper
     * computes them) that the row corrections hold each row to. None given:
     * the sender weights serve. Finite and >= 0, like sender_weight. */
    const float *row_feed[2];
    /* nonzero: no row corrections. By default (automatic threshold only) a
     * row whose radiosity error, under any of the row feeds (or the sender
     * weights) or under all senders alike, is above 2% gets the residuals
     * of the entries of largest error into the sparse part too, at most
     * m / 16 a row (1 byte per matrix entry on top of the budget if every
     * row took them all; Sponza's file grew 11%). */
    int no_row_corrections;
} radm_compress_options;

/* ---- the compressed transfer -------------------------------------------- */

typedef struct radm_compressed {
    uint32_t m;               /* patches */
    uint32_t channels;        /* 1 (grey: the codes are in G) or 3 */
    uint32_t padded;          /* m rounded up to a multiple of 4: the image size */
    uint32_t tile_size;       /* tile edge in texels (edge tiles clipped to padded) */
    uint32_t tiles_per_side;  /* ceil(padded / tile_size) */
    radm_split split;         /* the rule used (never DEFAULT) */
    float threshold;          /* the threshold used (+INFINITY when nothing sparse) */
    radm_bc1_decoder decoder; /* the decoding rule the blocks were encoded for */
    radm_bc1_encoder encoder; /* the encoder used */
    float vmax[3];            /* per channel (first `channels` used) */
    float log_range[3];       /* per channel L */
    uint32_t *perm;           /* m entries: perm[s] = patch index */
    /* tiles_per_side^2 entries, tile (tx, ty) at ty * tiles_per_side + tx:
     * 1 if present. A present tile's blocks (row-major, 8 bytes each, tile
     * width/4 x height/4 blocks) start at blocks + tile_offset[t]; absent
     * tiles have tile_offset UINT64_MAX and are all-zero. */
    uint8_t *tile_present;
    uint64_t *tile_offset;
    uint8_t *blocks;
    uint64_t blocks_bytes;
    /* Sparse part over storage rows: row_start[m + 1], col[nnz] strictly
     * increasing within a row, value[nnz * channels] interleaved. All NULL
     * and nnz == 0 when nothing is above the threshold and no row needs a
     * correction (radm_compress_options.no_row_corrections). Decoded transfer =
     * dense decode + sparse (for both split rules). */
    uint32_t nnz;
    uint32_t corrections; /* of those, the row corrections' (below the threshold) */
    uint32_t *row_start;
    uint32_t *col;
    float *value;
    /* What the log encoding had to bend, per channel: values above vmax
     * clamped to code 255, values below the range (under code 1) clamped up to
     * code 1, values below the range flushed to code 0 (nearer to 0 than to
     * the code-1 value), negative values treated as 0. */
    uint64_t above_vmax[3];
    uint64_t below_range[3];
    uint64_t flushed_zero[3];
    uint64_t negative[3];
    double bias_scale[3]; /* factor applied to vmax to remove the mean bias (1: none) */
    double seconds;       /* wall time of radm_compress */
    double rows_rel_fro;  /* radm_compress_dist_run: ||decode - T||_F / ||T||_F, measured
                                where the rows live; NAN from radm_compress */
} radm_compressed;

/* Compresses T (channels arrays of m*m float32, patch order) with the
 * permutation perm (m entries; NULL: identity) into *out (zeroed first; free
 * with radm_compressed_free, also after a failure).
 * Errors: RADM_ERROR_INVALID_ARGUMENT (m == 0, channels not 1 or 3, bad perm,
 * bad option), RADM_ERROR_NOT_FINITE (a NaN or Inf entry: err->where names
 * channel, row and column; nothing is encoded), RADM_ERROR_TOO_LARGE (m above
 * 2^31 / 4 or nnz above 2^32 - 1), RADM_ERROR_OUT_OF_MEMORY. */
radm_result radm_compress(const float *const *T, uint32_t m, uint32_t channels, const uint32_t *perm,
                          const radm_compress_options *options, radm_compressed *out, radm_error *err);

/* The same compression of a matrix whose storage rows are spread over
 * processes (the distributed bake): process k holds rows [r0, r1) in
 * storage order (perm applied to rows and columns), the processes' ranges in
 * process order tile [0, m). The choices are reductions through the
 * callbacks (the threshold and log-range candidates are order statistics of
 * the same samples as radm_compress's, the dense maxima and sparse counts
 * max and sum, the trials and the bias sums sums in process order), each
 * process encodes its own block rows, and process 0 gets the BC1 image and
 * the sparse rows and cuts the tiles: *out is whole there (with
 * rows_rel_fro, which every process gets); elsewhere it holds the settings
 * (vmax, log_range, threshold, perm) without blocks or sparse part. The
 * same P and options give the same bytes; against radm_compress on the
 * whole matrix the sums' order differs (last-bit differences in vmax). */
typedef struct radm_compress_dist {
    uint32_t r0, r1;          /* r0 a multiple of 4; r1 too, or m */
    const float *const *rows; /* per channel (r1 - r0) x m */
    int is_root;              /* 1 on process 0 */
    void *user;
    /* the first failing process's result on every process (RADM_OK if none) */
    radm_result (*agree)(void *user, radm_result rc);
    /* in place: the sum over the processes (in process order), the max */
    void (*sum)(void *user, double *v, int n);
    void (*sum_u64)(void *user, uint64_t *v, int n);
    void (*max)(void *user, float *v, int n);
    /* every process's n floats concatenated in process order, on every
     * process (malloc'd; *total their count) */
    float *(*all)(void *user, const float *v, size_t n, size_t *total);
    /* the same for bytes, on process 0 only (NULL elsewhere) */
    void *(*root)(void *user, const void *v, size_t bytes, size_t *total);
} radm_compress_dist;

radm_result radm_compress_dist_run(const radm_compress_dist *dist, uint32_t m, uint32_t channels, const uint32_t *perm,
                                   const radm_compress_options *options, radm_compressed *out, radm_error *err);

/* Frees what radm_compress allocated and zeroes *c. NULL is fine. */
void radm_compressed_free(radm_compressed *c);

/* Payload bytes: present tiles' blocks + sparse part (row_start, col, value;
 * 0 when nnz == 0). Headers, patch list and permutation are not counted. */
uint64_t radm_compressed_bytes(const radm_compressed *c);

/* Decodes c back into channels arrays of m*m floats in PATCH order (the
 * permutation undone): dense BC1 decode under c->decoder, log decode, plus the
 * sparse part. Returns RADM_ERROR_INVALID_ARGUMENT for missing arrays. */
radm_result radm_compressed_decode(const radm_compressed *c, float *const *out);

/* 1 if the three channels of T are bitwise equal (a grey scene: store one). */
int radm_transfer_is_grey(const float *const *T, uint32_t m);

/* ||decode(c) - T||_F / ||T||_F over the channels (T: m x m per channel in
 * patch order, as given to radm_compress), decoding one row of blocks at a
 * time: no m x m copy. NAN when out of memory. */
double radm_compressed_rel_fro(const radm_compressed *c, const float *const *T);

/* Relative Frobenius error ||Td - T|| / ||T|| over all channels (0 when both
 * are zero, +INFINITY when only T is zero). Float64 accumulation. */
double radm_transfer_rel_fro(const float *const *T, const float *const *Td, uint32_t m, uint32_t channels);

/* Radiosity error for direct light D (channels arrays of m floats): with
 * B = D + T D and Bd = D + Td D per channel, *rel_rms = sqrt(sum_i sum_c
 * (Bd - B)^2 / sum_i sum_c B^2) and *worst = max over patches i with
 * |B_i| > 1e-3 max_i |B_i| of |Bd_i - B_i| / |B_i| (|.| the norm over
 * channels). Either output may be NULL. Float64 accumulation. */
void radm_radiosity_error(const float *const *T, const float *const *Td, uint32_t m, uint32_t channels,
                          const float *const *D, double *rel_rms, double *worst);

/* ---- building blocks (used by radm_compress; exposed for tests and the
 * benchmark) ---------------------------------------------------------------- */

/* Encodes one 4x4 block of target codes for rule with an encoder.
 * codes: 16 texels x 3 channels (the log codes, 0 = exact zero); lin: the
 * linear values the codes stand for (16 x 3), used by RADM_BC1_ENCODER_RADM
 * with the per-channel decode tables tables[3][256], channel weights
 * weight[3] (0 for a channel that is not stored) and per-column weights
 * column_weight[4] (x = 0..3 inside the block; NULL: all 1); lin, tables,
 * weight and column_weight may be NULL for STB and SQUISH. The radm encoder
 * minimises sum_t w_x^2 |P - lin|^2 + sum_rows |sum_x w_x (P - lin)|^2.
 * Returns RADM_ERROR_UNSUPPORTED when the encoder is not in this build. */
radm_result radm_bc1_encode_block(radm_bc1_encoder encoder, radm_bc1_decoder rule, const uint8_t codes[16][3],
                                  const float lin[16][3], const float tables[3][256], const float weight[3],
                                  const float column_weight[4], uint8_t block[8]);

/* The same, with sse2_only nonzero: the radm encoder's cost on its SSE2
 * path even where the CPU has AVX2 (the two give the same bytes; the
 * compress option sse2_only and test_encode_paths_agree use it). */
radm_result radm_bc1_encode_block_paths(radm_bc1_encoder encoder, radm_bc1_decoder rule, const uint8_t codes[16][3],
                                        const float lin[16][3], const float tables[3][256], const float weight[3],
                                        const float column_weight[4], int sse2_only, uint8_t block[8]);

/* A short name: "stb", "squish", "radm". */
const char *radm_bc1_encoder_name(radm_bc1_encoder encoder);

/* Log encodes one value v >= 0 for (vmax, L): 0 -> 0; otherwise the code in
 * 1..255 whose decoded value (radm_logcode_table) is nearest to v in the
 * linear domain among the two codes around v, with values at or above vmax
 * giving 255 (*above set to 1 when above) and values below the code-1 value
 * giving 1 or, when nearer to 0, 0 (*below set to 1, *flushed to 1 for 0).
 * Outputs may be NULL. */
uint8_t radm_logcode_encode(float v, float vmax, float L, int *above, int *below, int *flushed);

/* The same encoding for one (vmax, L) prepared once: the decoded levels in
 * double and a first guess of the code; radm_logcode_encode_with gives
 * exactly radm_logcode_encode's code, without a log per value. A coder whose
 * vmax or L is not finite and > 0 encodes everything as 0. */
typedef struct radm_logcode_coder {
    float vmax, L;
    int valid;
    float guess_a, guess_b; /* code ~ guess_a log2(v) + guess_b */
    double level[256];      /* vmax exp((q / 255 - 1) L) */
} radm_logcode_coder;

void radm_logcode_coder_init(radm_logcode_coder *coder, float vmax, float L);
uint8_t radm_logcode_encode_with(const radm_logcode_coder *coder, float v, int *above, int *below, int *flushed);

#ifdef __cplusplus
}
#endif
#endif
