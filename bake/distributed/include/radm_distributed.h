/* radm_distributed.h: the bake across the ranks of an MPI job, on
 * ScaLAPACK's 2D block-cyclic grid (docs/DISTRIBUTED.md).
 *
 * Every rank runs the same call with the same scene and options (each
 * reads the scene itself and builds the same patch list, which is
 * deterministic). Then:
 *
 *   form factors  each rank computes the entries of its own tiles of F
 *                 (N x N, NB x NB blocks dealt cyclically over a Pr x Pc
 *                 grid), Embree and the voxel march on each rank; the
 *                 coverage, the balancing and the row clamp of
 *                 radm_formfactor.h run on these tiles with vector
 *                 reductions;
 *   matrix        the patches that exchange light (radm_transfer_select's
 *                 rule) are chosen by a reduction, and F is redistributed to
 *                 the M x M matrix over them; F is freed;
 *   transfer      per channel, in the file's irradiance form
 *                 G = (I - F P)^-1 F = F + Z^T Z with Z = L^-1 P^1/2 F and
 *                 L L^T = I - P^1/2 F P^1/2 (ScaLAPACK pspotrf, PBLAS pstrsm,
 *                 pssyrk, pstran), or n bounces by Horner G <- F + (P F)^T G
 *                 (psgemm); the spectral radius by Lanczos
 *                 (radm_transfer_radius_lanczos) with distributed products;
 *   slabs         each channel, when done, moves to the compression's layout:
 *                 whole block rows of the storage order (the spatial order,
 *                 the same on every rank), a contiguous slab per rank;
 *   compression   radm_compress_dist_run: the choices by reductions, each
 *                 rank encoding its own rows; rank 0 gets the BC1 blocks and
 *                 the sparse rows, and the emitter columns;
 *   finish        rank 0 writes the container and runs the verify
 *                 (radm_pipeline_finish_compressed), the other ranks applying
 *                 their rows of G to its direct light when it asks.
 *
 * Every reduction is a gather summed in rank order, so the same P and
 * options give the same bytes; a different P gives a different block
 * layout and summation order (the figures differ at float32 rounding).
 * A failure on any rank (out of memory, the guard, a transfer that does not
 * converge) becomes the same error on every rank, naming the rank; the
 * caller (radm bake) writes nothing then. Include only in programs built
 * with MPI (the radm-mpi executable). */
#ifndef RADM_DISTRIBUTED_H
#define RADM_DISTRIBUTED_H

#include <stdint.h>

#include "radm_pipeline.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The block size of the grid (rows and columns of a tile). */
#define RADM_DISTRIBUTED_BLOCK 128

typedef struct radm_distributed_info {
    int rank, ranks;          /* this process, all of them */
    int grid_rows, grid_cols; /* the Pr x Pc process grid */
    uint32_t threads;         /* threads per rank */
    uint64_t bytes_rank;      /* the guard's estimate for the largest rank other than 0
                                   (its model plus what the process held already); P = 1: rank 0's */
    uint64_t bytes_root;      /* the same for rank 0, which also finishes the bake */
    uint64_t *peak_rss;       /* rank 0: ranks entries, each rank's peak RSS at the end
                                   (malloc'd; free with radm_distributed_info_free) */
    double seconds_gather;    /* G to the slabs, the emitter columns to rank 0 */
} radm_distributed_info;

/* MPI must be initialised (MPI_THREAD_FUNNELED or more). On rank 0 *r is
 * the whole pipeline result as radm_pipeline_run gives it (with F NULL
 * and no exact-solution figures); on the other ranks r->file is NULL.
 * The return code and err are the same on every rank. */
radm_result radm_distributed_bake(const radm_scene *scene, const radm_pipeline_options *opts, radm_pipeline_result *r,
                                  radm_distributed_info *info, radm_error *err);

/* Makes a per-rank result collective: when any rank passes rc != RADM_OK,
 * every rank returns the lowest failing rank's code with its err, the
 * message prefixed with "rank R: " when P > 1. */
radm_result radm_distributed_agree(radm_result rc, radm_error *err);

/* This process's rank and the number of ranks (MPI_COMM_WORLD). */
void radm_distributed_rank(int *rank, int *ranks);

/* The grid radm_distributed_bake uses for P ranks: Pr the largest divisor
 * of P not above sqrt(P), Pc = P / Pr. */
void radm_distributed_grid(int ranks, int *rows, int *cols);

/* The per-rank peak memory estimate of a distributed bake of n patches (m
 * exchanging light) over `ranks` ranks: the largest of the stages' (the
 * rank's tiles of F; the transfer's four matrices over m beside the slabs;
 * the compression), plus the Lanczos basis and the patches; *root adds
 * what rank 0 alone holds to finish (the whole BC1 image, the tiles, the
 * file and its check). Without what the process holds already (the guard
 * adds it). Either output may be NULL. */
void radm_distributed_bytes(uint32_t n, uint32_t m, uint32_t triangles, int channels, int ranks,
                            const radm_bake_options *opts, uint64_t *rank, uint64_t *root);

void radm_distributed_info_free(radm_distributed_info *info);

#ifdef __cplusplus
}
#endif
#endif
