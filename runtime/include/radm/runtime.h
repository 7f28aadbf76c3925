/* radm/runtime.h: the CPU runtime. Load a parsed .radm once, then each frame
 * turn the direct light per patch into the radiosity per patch.
 *
 *     radm_file_bytes bytes; radm_asset asset; radm_runtime *rt;
 *     radm_file_map("scene.radm", &bytes, &err);
 *     radm_parse(bytes.data, bytes.size, &asset, &err);
 *     radm_runtime_create(&asset, NULL, &rt, &err);   // NULL: defaults (a pool, one thread per core)
 *     radm_direct_light(rt, lights, light_count, 0, direct, &err);  // or the engine's own
 *     radm_runtime_solve(rt, direct, radiosity, &err); // every frame
 *
 * What a frame computes (formats/radm/SPEC.md 9 and 13), per
 * colour channel, in patch order: with x = the direct light D permuted into
 * storage order (zero in the padding),
 *     feed RADM_FEED_EMISSION:  B = D + T x            (D includes the emission)
 *     feed RADM_FEED_DIRECT:    B = E + D + T x        (E = patch emission)
 * where T = dense (BC1 codes under the file's decoder rule, log-decoded through
 * the 256-entry table of radm/logcode.h) + sparse. Patches outside the matrix
 * get B = D (+ E). A 1-channel file applies its one matrix to R, G and B.
 *
 * Exactness: the dense entries are exactly the ones radm_decode_entry()
 * gives (the palette tables are built from radm_bc1_palette and
 * radm_logcode_table at create); each block of 4 x 4 entries is decoded once
 * per frame into a palette of 4 floats per channel and applied to 4 columns
 * of x. Sums run in float32 in a fixed order (dense then sparse, each row on
 * its own), so a frame's result depends neither on the thread count nor on
 * how an engine's jobs split the rows (radm_runtime_solve_rows).
 *
 * Threads: a runtime is used from one thread at a time, except for
 * radm_runtime_solve_rows, which any number of threads may call at once on
 * disjoint row ranges between radm_runtime_begin and radm_runtime_end.
 *
 * Misuse is refused in every build, never undefined behaviour: a NULL
 * runtime, asset or output pointer gives RADM_ERROR_INVALID_ARGUMENT (the
 * getters return 0 or NULL; radm_volume_sample writes 0); calls out of order
 * give RADM_ERROR_STATE (a second radm_runtime_begin, radm_runtime_solve
 * inside an open frame, radm_runtime_end with no frame open or a row never
 * solved; radm_runtime_solve_rows outside a frame does nothing, and the end
 * reports it). Bad data (a non-finite direct light, lights whose light is
 * past float's range) is an error result. A negative direct light is
 * accepted: the transfer is linear, and an engine may subtract a light
 * (a "negative light") as well as add one.
 *
 * The asset (and the bytes it views) must outlive the runtime: the dense
 * blocks are read from the asset's memory every frame, never copied. The
 * library reads no environment variables. */
#ifndef RADM_RUNTIME_H
#define RADM_RUNTIME_H

#include "radm/export.h"

#include <stddef.h>
#include <stdint.h>

#include "radm/container.h"
#include "radm/light.h"
#include "radm/result.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct radm_runtime radm_runtime;

/* The most threads a runtime's pool runs. */
#define RADM_RUNTIME_MAX_THREADS 64u

/* The frame kernel. */
typedef enum radm_runtime_kernel {
    RADM_RUNTIME_KERNEL_AUTO = 0,     /* the widest of the three below the processor runs */
    RADM_RUNTIME_KERNEL_PORTABLE = 1, /* plain C (another fixed summation order: results differ
                                         from the SIMD kernels' by float rounding only, tested
                                         at 1e-6 relative) */
    RADM_RUNTIME_KERNEL_AVX2 = 2,     /* AVX2 + FMA */
    RADM_RUNTIME_KERNEL_AVX512 = 3    /* AVX-512F: the same bits as AVX2 (the same FMAs per
                                         entry in the same order, tested) */
} radm_runtime_kernel;

/* radm_allocator: radm/container.h (the container library takes it too). */

/* Options of radm_runtime_create; all-zero (or a NULL pointer) gives the
 * defaults. */
typedef struct radm_runtime_options {
    /* Threads solving a frame in radm_runtime_solve, the caller included:
     * 0 = one per online processor (at most RADM_RUNTIME_MAX_THREADS, and at
     * most one per block row); 1 = no pool (the caller alone, or the engine's
     * job system through radm_runtime_solve_rows); above
     * RADM_RUNTIME_MAX_THREADS: refused (RADM_ERROR_INVALID_ARGUMENT). */
    uint32_t threads;
    radm_runtime_kernel kernel;
    radm_allocator allocator;
} radm_runtime_options;

/* Creates a CPU runtime for a parsed asset (radm_parse succeeded on it).
 * Allocates every buffer a frame needs here, starts the persistent thread
 * pool (options->threads > 1), and checks what radm_parse cannot know to be
 * usable here (the dense codec and decoder rule are ones this build decodes).
 * Returns RADM_ERROR_INVALID_ARGUMENT (bad options), RADM_ERROR_UNSUPPORTED or
 * RADM_ERROR_OUT_OF_MEMORY with err filled, and *out NULL. */
RADM_API radm_result radm_runtime_create(const radm_asset *asset, const radm_runtime_options *options,
                                         radm_runtime **out, radm_error *err);

/* Stops the threads and frees everything; NULL is allowed. */
RADM_API void radm_runtime_destroy(radm_runtime *rt);

/* One frame: direct[N * 3] in patch order (R, G, B per patch, the D of the
 * file's feed: see radm_direct_light) to radiosity[N * 3] in patch order.
 * direct and radiosity must not overlap. No allocation; blocks until done.
 * A direct light that is not finite is refused (RADM_ERROR_INVALID_ARGUMENT,
 * naming the first such patch and channel) before anything is computed;
 * radiosity is then left as it was. */
RADM_API radm_result radm_runtime_solve(radm_runtime *rt, const float *direct, float *radiosity, radm_error *err);

/* Only the transfer part: out[N * 3] = T x in patch order (zero for patches
 * outside the matrix): the indirect light, for engines that add D and E
 * themselves. Errors as radm_runtime_solve. */
RADM_API radm_result radm_runtime_transfer(radm_runtime *rt, const float *direct, float *out, radm_error *err);

/* The indirect irradiance per patch, out[N * 3]: what T x is the albedo
 * times, to multiply by a surface's own (textured) albedo. Read straight from
 * the matrix for an irradiance-form file (META transfer 1); an exitance-form
 * file's T x is divided by the patch albedo (0 where that is below 1e-4).
 * Errors as radm_runtime_solve. */
RADM_API radm_result radm_runtime_irradiance(radm_runtime *rt, const float *direct, float *out, radm_error *err);

/* ---- a frame from the engine's job system --------------------------------------
 *
 *     radm_runtime_begin(rt, RADM_OUTPUT_RADIOSITY, direct, radiosity, &err);
 *     uint32_t rows = radm_runtime_row_count(rt);
 *     // jobs, on any threads: radm_runtime_solve_rows(rt, first, count) over
 *     // disjoint ranges covering [0, rows)
 *     radm_runtime_end(rt, &err);
 *
 * gives exactly radm_runtime_solve's result, whatever the ranges. A row
 * range costs about the same per row (every row crosses all column tiles). */

typedef enum radm_runtime_output {
    RADM_OUTPUT_RADIOSITY = 0, /* radm_runtime_solve's B */
    RADM_OUTPUT_TRANSFER = 1,  /* radm_runtime_transfer's T x */
    RADM_OUTPUT_IRRADIANCE = 2 /* radm_runtime_irradiance's */
} radm_runtime_output;

/* Checks direct (as radm_runtime_solve) and gathers it into storage order;
 * out[N * 3] receives the frame. direct and out must stay valid until
 * radm_runtime_end. Returns RADM_ERROR_INVALID_ARGUMENT for a bad output kind
 * or a non-finite direct light (then no frame is open). */
RADM_API radm_result radm_runtime_begin(radm_runtime *rt, radm_runtime_output what, const float *direct, float *out,
                                        radm_error *err);

/* The rows of work of a frame (block rows of the matrix: 4 matrix rows each). */
RADM_API uint32_t radm_runtime_row_count(const radm_runtime *rt);

/* Rows [first, first + count) of the open frame (clamped to the row count).
 * Thread-safe against other calls on disjoint ranges; no allocation. */
RADM_API void radm_runtime_solve_rows(radm_runtime *rt, uint32_t first, uint32_t count);

/* Closes the frame: the patches outside the matrix, once every row ran.
 * RADM_ERROR_STATE when no frame is open (radm_runtime_begin was not
 * called, or failed) or a row was never solved (the frame is closed then
 * and out is not whole); RADM_ERROR_INVALID_ARGUMENT for a NULL runtime. */
RADM_API radm_result radm_runtime_end(radm_runtime *rt, radm_error *err);

/* The asset the runtime reads. */
RADM_API const radm_asset *radm_runtime_asset(const radm_runtime *rt);

/* Threads of radm_runtime_solve (including the caller; 1: no pool). */
RADM_API uint32_t radm_runtime_threads(const radm_runtime *rt);

/* The kernel in use (AUTO resolved to PORTABLE, AVX2 or AVX512). Asking
 * for a kernel the processor lacks fails at create (RADM_ERROR_UNSUPPORTED). */
RADM_API radm_runtime_kernel radm_runtime_kernel_used(const radm_runtime *rt);

/* Memory a frame touches: the runtime's own heap (tables, vectors, pool)
 * plus the asset bytes it reads each frame (present BC1 tiles, sparse
 * arrays, permutation). */
RADM_API size_t radm_runtime_memory_bytes(const radm_runtime *rt);

/* ---- direct light ---------------------------------------------------------- */

/* radm_light, the one punctual light type of the project: radm/light.h. */

/* Flags of radm_direct_light. */
#define RADM_DIRECT_NO_SHADOWS  1u /* skip the visibility march */
#define RADM_DIRECT_NO_EMISSIVE 2u /* leave out the light of emissive patches */

/* What the direct light needs of an asset (its voxel occupancy and storage
 * order), built from the parsed asset alone: a GL-only engine needs no CPU
 * runtime (no pool) for it. The asset must outlive it. allocator may be NULL
 * (malloc). Returns RADM_ERROR_OUT_OF_MEMORY with err filled. */
typedef struct radm_direct radm_direct;
RADM_API radm_result radm_direct_create(const radm_asset *asset, const radm_allocator *allocator, radm_direct **out,
                                        radm_error *err);
RADM_API void radm_direct_destroy(radm_direct *d); /* NULL is allowed */

/* The runtime's own (created with it). */
RADM_API const radm_direct *radm_runtime_direct(const radm_runtime *rt);

/* Computes the D that radm_runtime_solve expects for the file's feed, per
 * patch (direct[N * 3], patch order):
 *   RADM_FEED_DIRECT:   D = albedo * (sum of the lights' irradiance
 *                        + sum over emitter columns of F[p][e] * E[e]);
 *                        patches outside the matrix have no emitter column
 *                        entries and get the lights' part only;
 *   RADM_FEED_EMISSION: D = E + albedo * (sum of the lights' irradiance).
 * Each light is evaluated at the patch's point (PTCH `point`: the centroid of
 * the surface it stands for), lifted 1e-3 voxel along the face's outward
 * normal, with that normal; shadows come from a 3-D DDA march through the
 * voxel grid toward the light from the same point moved onto the face
 * rectangle, just in front of it (in the voxel in front), a voxel being
 * opaque when some patch lies on it. The KHR range window is
 * clamp(1 - (d/range)^4, 0, 1)^2 and the spot cone the KHR smooth one.
 * Returns RADM_ERROR_INVALID_ARGUMENT for a light with a bad type or non-finite
 * or negative values, and RADM_ERROR_UNSUPPORTED for a feed-direct file with
 * emissive patches but no emitter columns (unless RADM_DIRECT_NO_EMISSIVE). */
RADM_API radm_result radm_direct_compute(const radm_direct *d, const radm_light *lights, uint32_t light_count,
                                         uint32_t flags, float *direct, radm_error *err);

/* radm_direct_compute with the runtime's own radm_direct. */
RADM_API radm_result radm_direct_light(const radm_runtime *rt, const radm_light *lights, uint32_t light_count,
                                       uint32_t flags, float *direct, radm_error *err);

/* 1 when the segment from point a to point b (metres) crosses no opaque
 * voxel other than the voxels containing a and b (the march the direct
 * light uses; exposed for tests and renderers). */
RADM_API int radm_direct_visible(const radm_direct *d, const float a[3], const float b[3]);
RADM_API int radm_runtime_visible(const radm_runtime *rt, const float a[3], const float b[3]);

/* ---- sampling at a point: the irradiance volume -------------------------------
 *
 * The patches are voxel faces, so the indirect light can be looked up at any
 * world position and normal without knowing which patch a surface belongs
 * to: per voxel and face direction (+x -x +y -y +z -z) the area-weighted mean
 * indirect irradiance of the patches on that face, with a coverage of 1
 * where there are any and 0 where not; a face without patches beside faces
 * of its direction that have some (the 4 voxels across its plane) takes
 * their mean, with coverage 1, one such ring wide (so a surface whose own
 * voxel holds no face of its direction, where a box stands on a floor,
 * reads its neighbours' light), unless it has such faces on both sides
 * along one direction (a wall one voxel thick between two floors: they
 * must not mix). A sample at (p, n) takes the three
 * face directions n points along, each filtered trilinearly over the 8 voxel
 * centres around p with its coverage folded in (sum of weight * coverage *
 * value over sum of weight * coverage), so empty or solid voxels beside a
 * surface do not darken it and the other side of a thin wall (whose faces
 * point the other way) does not leak into it; the three are blended by
 * n_k^2 among those that have any face nearby. Multiply by the surface's own
 * albedo for its indirect radiosity. The GL runtime keeps the same volume
 * as 3-D textures for shaders (radm/runtime_gl.h, radm_indirect.glsl).
 *
 *     radm_volume_create(&asset, NULL, &vol, &err);
 *     radm_runtime_irradiance(rt, direct, irr, &err);  // per patch, each frame
 *     radm_volume_update(vol, irr, &err);
 *     radm_volume_sample(vol, position, normal, rgb);   // any number of points
 *
 * The volume is dense over the grid (16 bytes per voxel and direction,
 * plus the faces' patch lists), unless made sparse (radm_volume_create_with):
 * grids above RADM_VOLUME_MAX_VOXELS are refused either way. */

#define RADM_VOLUME_MAX_VOXELS (1ull << 26)

typedef struct radm_volume radm_volume;

RADM_API radm_result radm_volume_create(const radm_asset *asset, const radm_allocator *allocator, radm_volume **out,
                                        radm_error *err);

/* radm_volume_create_with's flags. RADM_VOLUME_SPARSE: no dense array; the
 * volume keeps only the cells that hold a value (radm_volume_cells: a few MB
 * where the dense grid takes tens), so an update writes them one after
 * another in place of scattering them over the grid, radm_volume_values
 * returns NULL and radm_volume_sample finds a cell by its key (a binary
 * search: the same values, bit for bit, more slowly). For an engine that
 * solves on the CPU and renders on the GPU: upload the cells' rgb each frame
 * (12 bytes a cell) and scatter them into its textures there; the keys do
 * not change. Unknown flags: RADM_ERROR_INVALID_ARGUMENT. */
#define RADM_VOLUME_SPARSE 1u
RADM_API radm_result radm_volume_create_with(const radm_asset *asset, const radm_allocator *allocator, uint32_t flags,
                                             radm_volume **out, radm_error *err);
RADM_API void radm_volume_destroy(radm_volume *volume); /* NULL is allowed */

/* irradiance[N * 3]: per patch, as radm_runtime_irradiance gives it.
 * Refuses non-finite values (RADM_ERROR_INVALID_ARGUMENT). */
RADM_API radm_result radm_volume_update(radm_volume *volume, const float *irradiance, radm_error *err);

/* The same with the frame's direct light D[N * 3] (what radm_runtime_solve
 * was given), which a file with fine receivers (RCVR, SPEC.md 11a) needs:
 * its volume is the receivers' grid, subdiv times finer than the voxels,
 * each cell and face direction sum_j W_j (D_j + albedo_j irradiance_j) over
 * the patches its receiver sees (radm_volume_update refuses such a volume
 * with RADM_ERROR_INVALID_ARGUMENT). direct may be NULL for a file without. */
RADM_API radm_result radm_volume_update_with(radm_volume *volume, const float *irradiance, const float *direct,
                                             radm_error *err);

/* The filtered indirect irradiance at a world position (metres) for a
 * surface with the given normal (need not be unit); 0 where no face is near. */
RADM_API void radm_volume_sample(const radm_volume *volume, const float position[3], const float normal[3],
                                 float out[3]);

/* The grid (X, Y, Z), and the values of one face direction:
 * [voxel i + X (j + Y k)][4] = rgb, coverage (what the GL textures hold). */
RADM_API void radm_volume_dims(const radm_volume *volume, uint32_t dims[3]);
RADM_API const float *radm_volume_values(const radm_volume *volume, uint32_t axis); /* NULL: sparse */
/* The cells that hold a value (coverage 1), dense or sparse: returns their
 * count; *keys (if not NULL) their keys, voxel linear index i + X (j + Y k)
 * times 6 plus the face direction (+x -x +y -y +z -z), fixed from create:
 * increasing over the listed cells, then again over the cells that take
 * their neighbours' mean (the receivers' ring); *rgb (if not NULL) their
 * irradiance, 3 floats a cell in the same order, written by each update.
 * Every other cell has coverage 0. */
RADM_API uint32_t radm_volume_cells(const radm_volume *volume, const uint64_t **keys, const float **rgb);
RADM_API size_t radm_volume_memory_bytes(const radm_volume *volume);
/* The volume's cell edge in metres: the voxel's, or the receivers' (voxel / subdiv). */
RADM_API double radm_volume_cell(const radm_volume *volume);

#ifdef __cplusplus
}
#endif
#endif
