/* radm/container.h: the .radm container, version 1 (spec: formats/radm/SPEC.md).
 *
 * A .radm file holds a precomputed radiosity transfer T (M x M, 1 or 3
 * channels) as BC1 blocks of log codes (the dense part) plus an exact float32
 * sparse part, the patch list, the permutation between storage order and
 * patch order, and optional emitter columns, provenance and bake statistics.
 *
 * Reading: radm_parse() checks everything (sizes with overflow-safe
 * arithmetic before anything is read or allocated, checksums, reserved zeros,
 * padding, finite floats, sortedness, the permutation) and fills a
 * caller-owned radm_asset whose pointers are zero-copy views into the caller's
 * bytes: keep the bytes alive as long as the asset. radm_file_map() and
 * radm_file_read() are thin wrappers that get the bytes from a file.
 * radm_validate() runs the same checks but reports every problem through a
 * callback instead of stopping at the first.
 *
 * Writing: fill a radm_write_desc and call radm_write_memory() or
 * radm_write_file() (atomic: temporary file in the same folder, fsync,
 * rename). Output is deterministic: same description, same bytes.
 *
 * Hosts: the structs below are the on-disk layout on a little-endian host
 * (the only kind v1 readers here support; radm_parse refuses on big-endian
 * with RADM_ERROR_UNSUPPORTED). The bytes handed to radm_parse must be
 * 8-byte aligned (malloc and mmap are). */
#ifndef RADM_CONTAINER_H
#define RADM_CONTAINER_H

#include "radm/export.h"

#include <stddef.h>
#include <stdint.h>

#include "radm/bc1.h"
#include "radm/result.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- constants of the format (SPEC.md section numbers in brackets) ------ */

#define RADM_FORMAT_VERSION 1u /* [3] header.version: the file format's, not the library's (radm/version.h) */
#define RADM_VERSION        RADM_FORMAT_VERSION /* the older name of RADM_FORMAT_VERSION, kept for callers */
#define RADM_MAGIC_SIZE     8
RADM_API extern const uint8_t radm_magic[RADM_MAGIC_SIZE]; /* 89 52 41 44 4D 0D 0A 1A */
#define RADM_HEADER_SIZE        64u                        /* [3] */
#define RADM_DIR_ENTRY_SIZE     32u                        /* [4] */
#define RADM_ALIGN              64u                        /* [2] every payload starts at a multiple */
#define RADM_MAX_SECTIONS       64u                        /* [3] section_count limit */
#define RADM_META_SIZE          144u                       /* [5] */
#define RADM_PATCH_SIZE         56u                        /* [6] */
#define RADM_TILE_ENTRY_SIZE    16u                        /* [8] */
#define RADM_STAT_SIZE          32u                        /* [12.2] */
#define RADM_MAX_STATS          256u                       /* [12.2] entries in STAT at most */
#define RADM_MAX_TILE_SIZE      16384u                     /* [5] */
#define RADM_MAX_GRID_DIM       (1u << 20)                 /* [5] so voxel linear indices fit 60 bits */
#define RADM_RECEIVER_SCALE_MAX (1u << 24)                 /* [11a] weight codes' denominator at most */
#define RADM_BOUNCES_INFINITE   0xFFFFFFFFu

/* Section types: four ASCII characters, first character in the lowest byte. */
#define RADM_FOURCC(a, b, c, d)                                                                \
    ((uint32_t)(uint8_t)(a) | ((uint32_t)(uint8_t)(b) << 8) | ((uint32_t)(uint8_t)(c) << 16) | \
     ((uint32_t)(uint8_t)(d) << 24))
#define RADM_SECTION_META          RADM_FOURCC('M', 'E', 'T', 'A') /* [5] required */
#define RADM_SECTION_PTCH          RADM_FOURCC('P', 'T', 'C', 'H') /* [6] required */
#define RADM_SECTION_PERM          RADM_FOURCC('P', 'E', 'R', 'M') /* [7] required */
#define RADM_SECTION_TDIR          RADM_FOURCC('T', 'D', 'I', 'R') /* [8] required */
#define RADM_SECTION_DENS          RADM_FOURCC('D', 'E', 'N', 'S') /* [8] required */
#define RADM_SECTION_SPRS          RADM_FOURCC('S', 'P', 'R', 'S') /* [10] required when present */
#define RADM_SECTION_EMIT          RADM_FOURCC('E', 'M', 'I', 'T') /* [11] required when present */
#define RADM_SECTION_PROV          RADM_FOURCC('P', 'R', 'O', 'V') /* [12] optional */
#define RADM_SECTION_STAT          RADM_FOURCC('S', 'T', 'A', 'T') /* [12] optional */
#define RADM_SECTION_RCVR          RADM_FOURCC('R', 'C', 'V', 'R') /* [11a] optional: fine receivers */
#define RADM_SECTION_FLAG_REQUIRED 1u

typedef enum radm_feed {
    RADM_FEED_INVALID = 0,
    RADM_FEED_EMISSION = 1, /* D = emission (+ albedo * punctual irradiance); B = D + T D */
    RADM_FEED_DIRECT = 2,   /* D = albedo * direct irradiance of all lights; B = E + D + T D */
    RADM_FEED_MAX_ENUM
} radm_feed;

/* What the matrix holds (META offset 36). Both give the same radiosity:
 * exitance: T = sum M^k (the paper's), B = ... + T D;
 * irradiance: G with T = diag(albedo) G, B = ... + albedo * (G D); G D is the
 * indirect irradiance itself, so a runtime (and the display) never divides
 * by an albedo, and the three channels of G differ only by the colour of the
 * interreflections, which BC1 (one colour line per block) keeps well. */
typedef enum radm_transfer_form {
    RADM_TRANSFER_EXITANCE = 0,
    RADM_TRANSFER_IRRADIANCE = 1,
    RADM_TRANSFER_MAX_ENUM
} radm_transfer_form;

typedef enum radm_split {
    RADM_SPLIT_INVALID = 0,
    RADM_SPLIT_ZERO = 1,  /* the paper: above-threshold entries zeroed in the dense part */
    RADM_SPLIT_CLAMP = 2, /* dense keeps min(T, threshold); sparse keeps the residual */
    RADM_SPLIT_MAX_ENUM
} radm_split;

typedef enum radm_codec { RADM_CODEC_INVALID = 0, RADM_CODEC_BC1 = 1, RADM_CODEC_MAX_ENUM } radm_codec;

/* Patch axis: the outward normal of the voxel face. */
enum {
    RADM_AXIS_POS_X = 0,
    RADM_AXIS_NEG_X,
    RADM_AXIS_POS_Y,
    RADM_AXIS_NEG_Y,
    RADM_AXIS_POS_Z,
    RADM_AXIS_NEG_Z,
    RADM_AXIS_COUNT
};
#define RADM_PATCH_EMITTER   1u /* patch flag bit 0: emission > 0 in some channel */
#define RADM_PATCH_IN_MATRIX 2u /* patch flag bit 1: the patch has a row/column of T */
#define RADM_TILE_PRESENT    1u

/* ---- section structures ---------------------------------------------------- */

typedef struct radm_channel_params {
    float vmax;        /* > 0: log code 255 decodes to vmax */
    float log_range;   /* L > 0: code q in 1..255 decodes to vmax * exp((q/255 - 1) * L) */
    float threshold;   /* >= 0: the split threshold of this channel */
    uint32_t reserved; /* 0 */
} radm_channel_params;

/* META [5]: 144 bytes. */
typedef struct radm_meta {
    uint32_t patch_count;   /* N >= 1 */
    uint32_t matrix_size;   /* M <= N */
    uint32_t channel_count; /* 1 (grey: the runtime broadcasts) or 3 */
    uint32_t bounces;       /* 1..255 or RADM_BOUNCES_INFINITE */
    uint32_t feed;          /* radm_feed */
    uint32_t split;         /* radm_split */
    uint32_t dense_codec;   /* radm_codec: RADM_CODEC_BC1 in v1 */
    uint32_t bc1_decoder;   /* radm_bc1_decoder (radm/bc1.h): what the encoder assumed */
    uint32_t tile_size;     /* texels per tile edge, multiple of 4, 4..16384 */
    uint32_t transfer;      /* radm_transfer_form: 0 exitance (T), 1 irradiance (G) */
    float voxel_size;       /* metres, > 0; also the patch edge length */
    float grid_origin[3];   /* metres */
    uint32_t grid_dims[3];  /* voxels, 1..2^20 each */
    float bounds_min[3];    /* metres, scene bounds, min <= max */
    float bounds_max[3];
    uint32_t reserved1;             /* 0 */
    radm_channel_params channel[3]; /* entries >= channel_count are all zero */
} radm_meta;

/* PTCH [6]: one 56-byte record per patch, sorted strictly by (voxel linear
 * index, axis, part). A patch is the part of one voxel face's surface on one
 * side of any wall thinner than a voxel: parts of a face are numbered 0..k-1. */
typedef struct radm_patch {
    uint32_t voxel[3]; /* i, j, k < grid_dims */
    uint8_t axis;      /* RADM_AXIS_* */
    uint8_t flags;     /* RADM_PATCH_EMITTER | RADM_PATCH_IN_MATRIX */
    uint8_t part;      /* 0..k-1 among the patches of this (voxel, axis) */
    uint8_t reserved;  /* 0 */
    float albedo[3];   /* [0, 1] */
    float emission[3]; /* >= 0, exitance in the radiosity's unit */
    float point[3];    /* metres: area-weighted centroid of the patch's surface,
                          * inside the voxel box grown by half a voxel; what a
                          * runtime lights (not the face centre) */
    float area;        /* m^2, in (0, voxel_size^2 (1 + 1e-4)]: the face clipped to the surface */
} radm_patch;

/* TDIR [8]: one 16-byte entry per tile, tiles in row-major tile order. */
typedef struct radm_tile_entry {
    uint64_t offset; /* into the DENS payload, multiple of 64; 0 when absent */
    uint32_t size;   /* bytes of BC1 blocks: (w/4)*(h/4)*8; 0 when absent */
    uint32_t flags;  /* RADM_TILE_PRESENT; other bits 0 */
} radm_tile_entry;

/* STAT [12]: one 32-byte named figure. */
typedef struct radm_stat {
    char name[24]; /* [a-z0-9_], NUL-padded, at least one character */
    double value;  /* finite */
} radm_stat;

/* One directory entry as read [4]. */
typedef struct radm_section_info {
    uint32_t type; /* fourcc */
    uint32_t flags;
    uint64_t offset;
    uint64_t size;
    uint32_t crc;        /* CRC-32 (ISO-HDLC, the zlib one) of the payload */
    const uint8_t *data; /* view of the payload */
} radm_section_info;

/* A parsed file: every pointer is a view into the parsed bytes. */
typedef struct radm_asset {
    const uint8_t *data;
    uint64_t size;
    uint32_t version;
    uint32_t section_count;
    radm_section_info sections[RADM_MAX_SECTIONS];
    radm_meta meta;
    const radm_patch *patches;    /* meta.patch_count */
    const uint32_t *perm;         /* meta.matrix_size: storage index -> patch index */
    uint32_t padded_size;         /* Mp = round_up(M, 4) */
    uint32_t tiles_x, tiles_y;    /* ceil(Mp / tile_size) each */
    const radm_tile_entry *tiles; /* tiles_x * tiles_y */
    const uint8_t *dense;         /* DENS payload */
    uint64_t dense_size;
    int has_sparse;
    uint32_t sparse_nnz;
    const uint32_t *sparse_row_start; /* M + 1 */
    const uint32_t *sparse_col;       /* nnz */
    const float *sparse_value;        /* nnz * channel_count, channels interleaved */
    uint32_t emitter_count;           /* K (0 when EMIT is absent) */
    const uint32_t *emitter_index;    /* K storage indices, increasing */
    const float *emitter_ff;          /* K * M: F[e][row] = emitter_ff[e * M + row] */
    int has_provenance;
    const char *tool_version; /* not NUL-terminated: use the lengths */
    uint32_t tool_version_len;
    const char *options;
    uint32_t options_len;
    const uint8_t *scene_hash; /* 32 bytes */
    uint32_t stat_count;
    const radm_stat *stats;
    /* Fine receivers [11a] (receiver_count 0 when RCVR is absent): a
     * stream of varints, checked by radm_parse; radm_decode_receivers
     * expands it into arrays (receiver r at slot[r], the fine cell linear
     * index * 6 + face direction over the fine grid grid_dims *
     * receiver_subdiv from grid_origin, has the entries first[r] ..
     * first[r + 1] - 1 of patch / weight). */
    uint32_t receiver_count;
    uint32_t receiver_subdiv;
    uint32_t receiver_rays;
    uint32_t receiver_entries;
    uint32_t receiver_scale;        /* a weight is its code / receiver_scale */
    const uint8_t *receiver_stream; /* the RCVR payload after its 32-byte head */
    uint64_t receiver_stream_size;
} radm_asset;

/* ---- reading ---------------------------------------------------------------- */

/* Memory callbacks for everything the library allocates (cgltf style):
 * alloc(user, size) returns size bytes aligned for any type, or NULL;
 * release(user, ptr) frees what alloc returned (ptr is never NULL). Both NULL:
 * malloc and free. The CPU runtime's pool threads are started with pthread_create,
 * whose own stacks the C library allocates. */
typedef struct radm_allocator {
    void *(*alloc)(void *user, size_t size);
    void (*release)(void *user, void *ptr);
    void *user;
} radm_allocator;


/* Parses and fully checks a .radm image in memory (data 8-byte aligned, size
 * bytes). On success fills *out with views into data and returns RADM_OK; on
 * failure returns the code of the first problem and fills err (section name in
 * where, file byte offset in offset). Allocates only a bitmap of N bits (after
 * N is checked against the bytes present) and frees it before returning. */
RADM_API radm_result radm_parse(const void *data, size_t size, radm_asset *out, radm_error *err);
/* radm_parse with its one allocation (the bitmap) through allocator (NULL:
 * malloc), so that a whole runtime's memory can come from one allocator. */
RADM_API radm_result radm_parse_with(const void *data, size_t size, const radm_allocator *allocator, radm_asset *out,
                                     radm_error *err);

/* Bytes of a file, owned by the caller through radm_file_release(). */
typedef struct radm_file_bytes {
    const uint8_t *data;
    size_t size;
    int mapped;               /* 1: mmap; 0: allocated (allocator's, or malloc) */
    radm_allocator allocator; /* what radm_file_read_with allocated with (zero: malloc) */
} radm_file_bytes;

/* Maps path read-only (mmap). An empty file maps to size 0. err->file = path. */
RADM_API radm_result radm_file_map(const char *path, radm_file_bytes *out, radm_error *err);
/* Reads path into a malloc'd buffer (for systems or files where mmap is unwanted). */
RADM_API radm_result radm_file_read(const char *path, radm_file_bytes *out, radm_error *err);
/* radm_file_read into a buffer from allocator (NULL: malloc); radm_file_release
 * gives it back to the same allocator. */
RADM_API radm_result radm_file_read_with(const char *path, const radm_allocator *allocator, radm_file_bytes *out,
                                         radm_error *err);
/* Gives back what radm_file_map (unmaps) or radm_file_read/_with (frees, to
 * the allocator it came from) returned; safe on a zeroed struct, which it
 * leaves zeroed. */
RADM_API void radm_file_release(radm_file_bytes *bytes);
/* The older name of radm_file_release (it frees read buffers too), kept for callers. */
RADM_API void radm_file_unmap(radm_file_bytes *bytes);

/* radm_file_map then radm_parse: *asset views *bytes, which the caller
 * releases with radm_file_unmap after the asset's last use. Every error
 * record names path (err->file): a damaged file's with the section and the
 * byte offset radm_parse found. On failure nothing stays mapped. */
RADM_API radm_result radm_file_load(const char *path, radm_file_bytes *bytes, radm_asset *asset, radm_error *err);
/* radm_file_load whose heap memory (the parse's bitmap; the buffer too when
 * map is 0: the file is read, not mapped) comes from allocator (NULL:
 * malloc). */
RADM_API radm_result radm_file_load_with(const char *path, const radm_allocator *allocator, int map,
                                         radm_file_bytes *bytes, radm_asset *asset, radm_error *err);

/* ---- validation: every problem, from one table of ids ---------------------- */

typedef enum radm_problem_id {
    RADM_PROBLEM_NONE = 0,
    RADM_PROBLEM_FILE_TOO_SMALL,
    RADM_PROBLEM_BAD_MAGIC,
    RADM_PROBLEM_VERSION,
    RADM_PROBLEM_HEADER_RESERVED,
    RADM_PROBLEM_HEADER_CRC,
    RADM_PROBLEM_FILE_SIZE,
    RADM_PROBLEM_TRAILING_DATA,
    RADM_PROBLEM_SECTION_COUNT,
    RADM_PROBLEM_DIRECTORY_RANGE,
    RADM_PROBLEM_DIRECTORY_CRC,
    RADM_PROBLEM_SECTION_RESERVED,
    RADM_PROBLEM_SECTION_ALIGN,
    RADM_PROBLEM_SECTION_RANGE,
    RADM_PROBLEM_SECTION_ORDER,
    RADM_PROBLEM_SECTION_DUPLICATE,
    RADM_PROBLEM_SECTION_FLAGS,
    RADM_PROBLEM_UNKNOWN_REQUIRED,
    RADM_PROBLEM_SECTION_MISSING,
    RADM_PROBLEM_SECTION_CRC,
    RADM_PROBLEM_PADDING,
    RADM_PROBLEM_META_SIZE,
    RADM_PROBLEM_META_FIELD,
    RADM_PROBLEM_META_NOT_FINITE,
    RADM_PROBLEM_PTCH_SIZE,
    RADM_PROBLEM_PTCH_FIELD,
    RADM_PROBLEM_PTCH_NOT_FINITE,
    RADM_PROBLEM_PTCH_ORDER,
    RADM_PROBLEM_PTCH_MATRIX_COUNT,
    RADM_PROBLEM_PERM_SIZE,
    RADM_PROBLEM_PERM_VALUE,
    RADM_PROBLEM_TDIR_SIZE,
    RADM_PROBLEM_TDIR_ENTRY,
    RADM_PROBLEM_DENS_LAYOUT,
    RADM_PROBLEM_DENS_PADDING,
    RADM_PROBLEM_SPRS_SIZE,
    RADM_PROBLEM_SPRS_ROWS,
    RADM_PROBLEM_SPRS_COLS,
    RADM_PROBLEM_SPRS_VALUE,
    RADM_PROBLEM_EMIT_SIZE,
    RADM_PROBLEM_EMIT_INDEX,
    RADM_PROBLEM_EMIT_VALUE,
    RADM_PROBLEM_PROV_FIELD,
    RADM_PROBLEM_STAT_FIELD,
    RADM_PROBLEM_TOO_MANY,
    RADM_PROBLEM_PTCH_PART,    /* parts of one voxel face not numbered 0..k-1 */
    RADM_PROBLEM_PTCH_POINT,   /* point outside its voxel grown by half a voxel */
    RADM_PROBLEM_PTCH_AREA,    /* area not in (0, voxel_size^2 (1 + 1e-4)] */
    RADM_PROBLEM_MEMORY_ALIGN, /* the bytes are not 8-byte aligned in memory: radm_parse refuses them */
    RADM_PROBLEM_RCVR_SIZE,    /* RCVR's header or size: SPEC.md 11a */
    RADM_PROBLEM_RCVR_SLOT,    /* a receiver's slot past the fine grid or out of order */
    RADM_PROBLEM_RCVR_ENTRY,   /* a receiver's entries: ranges, patch indices, weights */
    RADM_PROBLEM_MAX_ENUM
} radm_problem_id;

/* One reported problem. The strings are valid during the callback only. */
typedef struct radm_problem {
    radm_problem_id id;
    radm_result code;    /* the result radm_parse would return for it */
    const char *name;    /* stable short id, e.g. "section-crc" */
    const char *spec;    /* SPEC.md section number, e.g. "4.3" */
    const char *where;   /* "header", "directory", "section PTCH", ... */
    uint64_t offset;     /* byte offset in the file, UINT64_MAX when none */
    const char *message; /* one line */
} radm_problem;

typedef void (*radm_problem_callback)(void *user, const radm_problem *problem);

/* Checks everything radm_parse checks and reports every problem (at most
 * 1000, then one RADM_PROBLEM_TOO_MANY). Checks that depend on a broken
 * structure are skipped rather than guessed. Returns the number of problems
 * reported: 0 exactly when radm_parse(data, size) succeeds. data may lie at
 * any address: the file's checks then run on an aligned copy (the same
 * problems as for aligned bytes), followed by one RADM_PROBLEM_MEMORY_ALIGN,
 * since radm_parse needs 8-byte aligned memory for its views (a problem of
 * the call, not of the file). callback may be NULL. */
RADM_API size_t radm_validate(const void *data, size_t size, radm_problem_callback callback, void *user);

/* radm_validate with its allocations (the aligned copy, the asset it fills,
 * the parse's bitmap) through allocator (NULL: libc). An allocator with one
 * of its two functions NULL is reported as one problem of code
 * RADM_ERROR_INVALID_ARGUMENT (where "allocator"); an allocation that fails
 * as one of code RADM_ERROR_OUT_OF_MEMORY. */
RADM_API size_t radm_validate_with(const void *data, size_t size, const radm_allocator *allocator,
                                   radm_problem_callback callback, void *user);

/* The table behind the ids: short name and spec section for an id. */
RADM_API const char *radm_problem_name(radm_problem_id id);
RADM_API const char *radm_problem_spec(radm_problem_id id);

/* ---- access ----------------------------------------------------------------- */

/* The BC1 blocks of tile (tile_x, tile_y): a view into the DENS payload, in
 * row-major block order, ready for glCompressedTexImage2D. Sets *bytes to
 * their size. Returns NULL (and *bytes = 0) for an absent (all-zero) tile
 * and for coordinates outside tiles_x x tiles_y. */
RADM_API const uint8_t *radm_tile_blocks(const radm_asset *asset, uint32_t tile_x, uint32_t tile_y, size_t *bytes);

/* Texel width and height of tile (tile_x, tile_y) (edge tiles are smaller). */
RADM_API void radm_tile_extent(const radm_asset *asset, uint32_t tile_x, uint32_t tile_y, uint32_t *width,
                               uint32_t *height);

/* The dense part alone at storage (row, col), channel ch, decoded under the
 * file's bc1_decoder (SPEC.md 9). */
RADM_API float radm_decode_dense(const radm_asset *asset, uint32_t row, uint32_t col, uint32_t channel);
/* The sparse part alone at storage (row, col), channel ch (0 when not stored). */
RADM_API float radm_decode_sparse(const radm_asset *asset, uint32_t row, uint32_t col, uint32_t channel);
/* T at storage (row, col), channel (SPEC.md 9): dense + sparse. For patch
 * order use T[perm[r]][perm[c]] = radm_decode_entry(asset, r, c, ch). When
 * channel_count is 1, channel must be 0. Asserts the indices are in range. */
RADM_API float radm_decode_entry(const radm_asset *asset, uint32_t row, uint32_t col, uint32_t channel);
/* As radm_decode_dense but under an explicit decoder rule (radm_bc1_decoder). */
RADM_API float radm_decode_dense_with(const radm_asset *asset, uint32_t row, uint32_t col, uint32_t channel,
                                      radm_bc1_decoder bc1_decoder);

/* The fine receivers [11a] of a parsed asset, expanded: slot
 * (receiver_count), first (receiver_count + 1), patch and weight
 * (receiver_entries each), all given by the caller. radm_parse has checked
 * the stream, so this cannot fail; nothing is written when receiver_count
 * is 0. */
RADM_API void radm_decode_receivers(const radm_asset *asset, uint64_t *slot, uint32_t *first, uint32_t *patch,
                                    float *weight);

/* The centre of a patch's voxel face in metres: grid_origin + (voxel + 0.5)
 * * voxel_size, moved half a voxel along its axis. Derived from the key alone;
 * for lighting use patch->point, the centroid of the surface the patch stands
 * for (parts of one face share a face centre but not a point). */
RADM_API void radm_patch_center(const radm_meta *meta, const radm_patch *patch, float out[3]);

/* Part 0 of the face of voxel (i, j, k) facing axis, by binary search of the
 * sorted patch list: its index, or -1 when there is none. The other parts
 * of that face, when any, follow it in the list. */
RADM_API int64_t radm_find_patch(const radm_asset *asset, uint32_t i, uint32_t j, uint32_t k, uint32_t axis);

/* The patch of a surface point p (metres) with normal n (SPEC.md 6.2): the
 * voxel floor((p - grid_origin) / voxel_size), the axis nearest n (largest
 * |n| component, its sign; ties go to the lower of x, y, z), and among the
 * parts of that (voxel, axis) the one whose point is nearest p (ties: the
 * lower part). Only that voxel is searched, not its neighbours. Returns the
 * patch index, or -1 when p is outside the grid, p or n is not finite, n is
 * zero, or that voxel face has no patch. */
RADM_API int64_t radm_lookup_patch(const radm_asset *asset, const float p[3], const float n[3]);

/* The voxel face of SPEC.md 6.2 for a point p with normal n on any grid of
 * dims voxels of edge voxel_size from origin: the voxel floor((p - origin) /
 * voxel_size) into voxel[3] and the axis nearest n into *axis (largest |n|
 * component, its sign; ties go to the lower of x, y, z). Returns 0 when p is
 * outside the grid, p or n is not finite, or n is zero. radm_lookup_patch
 * and the bake's patch lookup both find their patch through it. */
RADM_API int radm_voxel_face(const double origin[3], double voxel_size, const uint32_t dims[3], const float p[3],
                             const float n[3], uint32_t voxel[3], uint32_t *axis);

/* The section with the given type, or NULL. */
RADM_API const radm_section_info *radm_find_section(const radm_asset *asset, uint32_t type);
/* "META" etc. for a fourcc, into buf[5]; non-printable bytes become '?'. */
RADM_API const char *radm_fourcc_string(uint32_t type, char buf[5]);

/* CRC-32 (ISO-HDLC: polynomial 0x04C11DB7 reflected, init and xorout
 * 0xFFFFFFFF; the zlib crc32) of size bytes, continuing from crc (0 to start). */
RADM_API uint32_t radm_crc32(uint32_t crc, const void *data, size_t size);

/* ---- writing ---------------------------------------------------------------- */

/* An extra section to write verbatim (tests, and future optional data). */
typedef struct radm_extra_section {
    uint32_t type;
    uint32_t flags;
    const void *data;
    uint64_t size;
} radm_extra_section;

/* What to write. Zero-initialise, then fill. Arrays are in the on-disk
 * layout above; the writer checks the same rules radm_parse does (it
 * parses its own output before returning it). */
typedef struct radm_write_desc {
    radm_meta meta;            /* reserved fields must be zero */
    const radm_patch *patches; /* meta.patch_count, sorted (SPEC 6) */
    const uint32_t *perm;      /* meta.matrix_size */
    /* tiles_x * tiles_y pointers in row-major tile order; NULL = absent tile.
     * A present tile has (w/4)*(h/4) blocks of 8 bytes (radm_tile_extent). */
    const uint8_t *const *tile_blocks;
    /* Sparse part; row_start NULL = no SPRS section. */
    const uint32_t *sparse_row_start; /* M + 1 */
    const uint32_t *sparse_col;
    const float *sparse_value; /* nnz * channel_count */
    /* Emitter columns; emitter_count 0 = no EMIT section. */
    uint32_t emitter_count;
    const uint32_t *emitter_index;
    const float *emitter_ff; /* emitter_count * M */
    /* Provenance; tool_version NULL = no PROV section. */
    const char *tool_version; /* NUL-terminated */
    const char *options;      /* NUL-terminated, may be NULL */
    uint8_t scene_hash[32];
    /* Statistics; stat_count 0 = no STAT section. */
    uint32_t stat_count;
    const radm_stat *stats;
    /* Extra sections, written after the known ones. */
    uint32_t extra_count;
    const radm_extra_section *extras;
    /* Fine receivers [11a]; receiver_count 0 = no RCVR section. The arrays
     * as radm_decode_receivers gives them; each weight is written as its
     * nearest multiple of 1 / receiver_scale (1..2^24; radm_bake's weights
     * are multiples already), and one under half a step is refused. */
    uint32_t receiver_count;
    uint32_t receiver_subdiv;
    uint32_t receiver_rays;
    uint32_t receiver_scale;
    const uint64_t *receiver_slot;
    const uint32_t *receiver_first;
    const uint32_t *receiver_patch;
    const float *receiver_weight;
} radm_write_desc;

/* Number of tiles per edge for M and tile_size (0 when M is 0). */
RADM_API uint32_t radm_tiles_per_edge(uint32_t matrix_size, uint32_t tile_size);

/* The RCVR stream [11a] of count receivers (the arrays as in
 * radm_write_desc): its size in bytes, written to out when out is not NULL
 * (the size first, with out NULL, to allocate). Each weight becomes its
 * nearest code of 1 / scale. Returns 0 when a weight is not finite, rounds
 * to no code or above scale, scale is 0 or an array is NULL: the writer's
 * refusal. first must start at 0 and not decrease (the writer checks it). Engines'
 * own tests and tools that budget a file's bytes use it. */
RADM_API uint64_t radm_encode_receivers(uint32_t count, const uint64_t *slot, const uint32_t *first,
                                        const uint32_t *patch, const float *weight, uint32_t scale, uint8_t *out);

/* Serialises desc into a malloc'd buffer (*out, *out_size; free() it).
 * Returns RADM_ERROR_INVALID_ARGUMENT (with err naming the field) when desc
 * breaks a rule of the spec. */
RADM_API radm_result radm_write_memory(const radm_write_desc *desc, uint8_t **out, size_t *out_size, radm_error *err);

/* radm_write_memory with every allocation (the output, and the parse of it
 * that checks it) through allocator (NULL: libc): release *out with
 * allocator->release. Both of its functions or neither, else
 * RADM_ERROR_INVALID_ARGUMENT; a failed allocation is
 * RADM_ERROR_OUT_OF_MEMORY with nothing left allocated. */
RADM_API radm_result radm_write_memory_with(const radm_write_desc *desc, const radm_allocator *allocator, uint8_t **out,
                                            size_t *out_size, radm_error *err);

/* radm_write_memory, then radm_write_file_atomic. */
RADM_API radm_result radm_write_file(const char *path, const radm_write_desc *desc, radm_error *err);

/* radm_write_file with its allocations through allocator (NULL: libc). */
RADM_API radm_result radm_write_file_with(const char *path, const radm_write_desc *desc,
                                          const radm_allocator *allocator, radm_error *err);

/* Writes size bytes to path atomically: a temporary file in the same folder,
 * write, fsync, rename over path, fsync of the folder. On any failure the
 * temporary file is removed and path is untouched. */
RADM_API radm_result radm_write_file_atomic(const char *path, const void *bytes, size_t size, radm_error *err);

/* radm_write_file_atomic with its one allocation (the temporary name)
 * through allocator (NULL: libc). */
RADM_API radm_result radm_write_file_atomic_with(const char *path, const radm_allocator *allocator, const void *bytes,
                                                 size_t size, radm_error *err);

#ifdef __cplusplus
}
#endif
#endif
