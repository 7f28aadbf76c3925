/* The bake across MPI ranks on ScaLAPACK's block-cyclic grid
 * (radm_distributed.h, docs/DISTRIBUTED.md). */
#include "radm_distributed.h"

#include <math.h>
#include <mpi.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "radm_bake.h"
#include "radm_formfactor.h"
#include "radm_linalg.h"
#include "radm_transfer.h"
#include "radm_common.h"
#include "radm_parallel.h"

/* ---- ScaLAPACK, BLACS and PBLAS (no C headers in Debian's package) ------ */

void Cblacs_get(int icontxt, int what, int *val);
void Cblacs_gridinit(int *icontxt, const char *order, int nprow, int npcol);
void Cblacs_gridinfo(int icontxt, int *nprow, int *npcol, int *myprow, int *mypcol);
void Cblacs_gridexit(int icontxt);
int numroc_(const int *n, const int *nb, const int *iproc, const int *isrcproc, const int *nprocs);
void descinit_(int *desc, const int *m, const int *n, const int *mb, const int *nb, const int *irsrc, const int *icsrc,
               const int *ictxt, const int *lld, int *info);
/* Fortran: the hidden length of the CHARACTER argument last */
void pspotrf_(const char *uplo, const int *n, float *a, const int *ia, const int *ja, const int *desca, int *info,
              size_t uplo_len);
void pstrsm_(const char *side, const char *uplo, const char *transa, const char *diag, const int *m, const int *n,
             const float *alpha, const float *a, const int *ia, const int *ja, const int *desca, float *b,
             const int *ib, const int *jb, const int *descb);
void psgemm_(const char *transa, const char *transb, const int *m, const int *n, const int *k, const float *alpha,
             const float *a, const int *ia, const int *ja, const int *desca, const float *b, const int *ib,
             const int *jb, const int *descb, const float *beta, float *c, const int *ic, const int *jc,
             const int *descc);
void pssyrk_(const char *uplo, const char *trans, const int *n, const int *k, const float *alpha, const float *a,
             const int *ia, const int *ja, const int *desca, const float *beta, float *c, const int *ic, const int *jc,
             const int *descc);
void pstran_(const int *m, const int *n, const float *alpha, const float *a, const int *ia, const int *ja,
             const int *desca, const float *beta, float *c, const int *ic, const int *jc, const int *descc);
void openblas_set_num_threads(int num_threads);

/* ---- the grid ------------------------------------------------------------ */

typedef struct grid {
    int rank, P, pr, pc, myr, myc;
    int nb;
    int ctx;                 /* BLACS context */
    MPI_Comm row, col, node; /* ranks of my process row, my process column, my node */
    uint32_t threads;
} grid;

/* A distributed n x n float matrix: NB x NB blocks dealt cyclically over the
 * grid, column-major local storage as ScaLAPACK keeps it. */
typedef struct dmat {
    uint32_t n;
    int mloc, nloc, lld;
    int desc[9];
    float *a;
} dmat;

static size_t l2g(size_t l, int nb, int me, int np)
{
    return ((l / (size_t)nb) * (size_t)np + (size_t)me) * (size_t)nb + l % (size_t)nb;
}
static int owner(size_t g, int nb, int np) { return (int)((g / (size_t)nb) % (size_t)np); }
static size_t g2l(size_t g, int nb, int np) { return (g / ((size_t)nb * (size_t)np)) * (size_t)nb + g % (size_t)nb; }
static int local_count(uint32_t n, int nb, int me, int np)
{
    int nn = (int)n, zero = 0;
    return numroc_(&nn, &nb, &me, &zero, &np);
}
static int grid_rank(const grid *g, int r, int c) { return r * g->pc + c; }
#define AT(M, il, jl) ((M)->a[(size_t)(il) + (size_t)(jl) * (size_t)(M)->lld])

void radm_distributed_grid(int ranks, int *rows, int *cols)
{
    int r = 1;
    for (int k = 1; (long)k * k <= ranks; k++)
        if (ranks % k == 0) r = k;
    *rows = r;
    *cols = ranks / r;
}

void radm_distributed_rank(int *rank, int *ranks)
{
    MPI_Comm_rank(MPI_COMM_WORLD, rank);
    MPI_Comm_size(MPI_COMM_WORLD, ranks);
}

/* A small allocation inside a collective step cannot be agreed on without
 * leaving the others waiting: the job stops with the reason. */
static void *need(void *p, const char *what)
{
    if (!p) {
        int rank;
        MPI_Comm_rank(MPI_COMM_WORLD, &rank);
        fprintf(stderr, "radm bake: rank %d: out of memory for %s; stopping every rank\n", rank, what);
        MPI_Abort(MPI_COMM_WORLD, 1);
    }
    return p;
}

radm_result radm_distributed_agree(radm_result rc, radm_error *err)
{
    int rank, P;
    radm_distributed_rank(&rank, &P);
    int mine = rc != RADM_OK ? rank : P, first = P;
    MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
    if (first == P) return RADM_OK;
    radm_error e;
    memset(&e, 0, sizeof e);
    if (rank == first) {
        if (err) e = *err;
        e.code = rc;
    }
    MPI_Bcast(&e, (int)sizeof e, MPI_BYTE, first, MPI_COMM_WORLD);
    if (P > 1) {
        char msg[sizeof e.message + 16];
        snprintf(msg, sizeof msg, "rank %d: %s", first, e.message);
        memcpy(e.message, msg, sizeof e.message - 1);
        e.message[sizeof e.message - 1] = '\0';
    }
    if (err) *err = e;
    return e.code;
}

static radm_result dmat_alloc(const grid *g, uint32_t n, dmat *m, radm_error *err)
{
    memset(m, 0, sizeof *m);
    m->n = n;
    m->mloc = local_count(n, g->nb, g->myr, g->pr);
    m->nloc = local_count(n, g->nb, g->myc, g->pc);
    m->lld = m->mloc > 1 ? m->mloc : 1;
    int nn = (int)n, zero = 0, info = 0, nb = g->nb, ctx = g->ctx;
    if (n) descinit_(m->desc, &nn, &nn, &nb, &nb, &zero, &zero, &ctx, &m->lld, &info);
    if (info != 0)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "distributed", UINT64_MAX,
                              "descinit refused a %u x %u matrix (info %d)", n, n, info);
    size_t count = (size_t)m->lld * (size_t)(m->nloc > 0 ? m->nloc : 1);
    m->a = calloc(count, sizeof(float));
    if (!m->a)
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "distributed", UINT64_MAX,
                              "out of memory for this rank's %d x %d tiles of a %u x %u matrix", m->mloc, m->nloc, n,
                              n);
    return RADM_OK;
}

static void dmat_free(dmat *m)
{
    free(m->a);
    m->a = NULL;
}

/* ---- reductions, summed in rank order (the same bytes for the same P) ---- */

/* part: mloc x k values (this rank's partial sums over its columns, row il
 * at part[il * k]); out: n x k, the sums over all columns, on every rank. */
static void rowsum_full(const grid *g, const double *part, int mloc, uint32_t n, int k, double *out)
{
    double *all = need(malloc(sizeof(double) * (size_t)g->pc * (size_t)mloc * k + 1), "a row reduction");
    MPI_Allgather(part, mloc * k, MPI_DOUBLE, all, mloc * k, MPI_DOUBLE, g->row);
    double *tot = need(malloc(sizeof(double) * (size_t)mloc * k + 1), "a row reduction");
    for (size_t i = 0; i < (size_t)mloc * k; i++) {
        double s = 0;
        for (int c = 0; c < g->pc; c++) s += all[(size_t)c * mloc * k + i];
        tot[i] = s;
    }
    int *cnt = need(malloc(sizeof(int) * g->pr), "a row reduction"),
        *dsp = need(malloc(sizeof(int) * g->pr), "a row reduction");
    int off = 0;
    for (int r = 0; r < g->pr; r++) {
        cnt[r] = local_count(n, g->nb, r, g->pr) * k;
        dsp[r] = off;
        off += cnt[r];
    }
    double *buf = need(malloc(sizeof(double) * (size_t)n * k + 1), "a row reduction");
    MPI_Allgatherv(tot, mloc * k, MPI_DOUBLE, buf, cnt, dsp, MPI_DOUBLE, g->col);
    for (int r = 0; r < g->pr; r++)
        for (int il = 0; il < cnt[r] / k; il++)
            for (int c = 0; c < k; c++) out[l2g((size_t)il, g->nb, r, g->pr) * k + c] = buf[dsp[r] + il * k + c];
    free(all);
    free(tot);
    free(cnt);
    free(dsp);
    free(buf);
}

typedef struct matvec_job {
    const grid *g;
    const dmat *A;
    const double *x;
    int k;
    double *part;
} matvec_job;

/* Task t: local rows 256 t .. 256 t + 255, each row summed in column
 * order: the same doubles for any thread count. */
static void matvec_task(void *arg, uint32_t t)
{
    matvec_job *mj = arg;
    const dmat *A = mj->A;
    const int k = mj->k, i0 = (int)t * 256, i1 = i0 + 256 < A->mloc ? i0 + 256 : A->mloc;
    for (int jl = 0; jl < A->nloc; jl++) {
        size_t j = l2g((size_t)jl, mj->g->nb, mj->g->myc, mj->g->pc);
        const float *col = &A->a[(size_t)jl * A->lld];
        for (int il = i0; il < i1; il++)
            for (int c = 0; c < k; c++) mj->part[(size_t)il * k + c] += (double)col[il] * mj->x[j * k + c];
    }
}

/* out = sum_j A_ij x_j over all rows (x, out: n x k row-major, doubles). */
static void matvec(const grid *g, const dmat *A, const double *x, int k, double *out)
{
    matvec_job mj = {g, A, x, k, need(calloc((size_t)A->mloc * k + 1, sizeof(double)), "a product")};
    radm_parallel_for(matvec_task, &mj, (uint32_t)(A->mloc + 255) / 256u, g->threads);
    rowsum_full(g, mj.part, A->mloc, A->n, k, out);
    free(mj.part);
}

/* ---- form factors on the tiles ------------------------------------------ */

/* Each rank traces the rays of the patches of its tiles' rows and columns
 * (radm_formfactor_trace: each row's own fixed ray pattern, the same
 * numbers a single process gets), takes the patches' areas from the rays'
 * column sums (A_i c_i = sum_j A_j a_ji, reduced over the grid) and fills its
 * tiles with F_ij = (A_i a_ij + A_j a_ji) / (2 A_i), a_ij = row i's hits on j
 * over the rays: the single process's reciprocity, with the column sums
 * added in the ranks' order and then reduced, so the areas (and F) may
 * differ from the single process's in their last bits. */
typedef struct ff_tiles {
    const grid *g;
    const radm_ff_context *ctx;
    dmat *F;
    int pass;        /* 0: the rows' estimates a_ij; 1: the columns' a_ji, averaged in */
    double *cov;     /* pass 0, per global patch: its rays' share that landed (this rank's rows) */
    const double *A; /* pass 1: every patch's area, in faces */
    uint64_t *lost;  /* per task */
    double *asym;    /* per task */
} ff_tiles;


/* Task t: local rows (pass 0) or local columns (pass 1) 8 t .. 8 t + 7. */
static void ff_tiles_task(void *arg, uint32_t task)
{
    ff_tiles *t = arg;
    const grid *g = t->g;
    dmat *F = t->F;
    const uint32_t n = F->n, R = radm_ff_rays(t->ctx);
    uint32_t *target = need(malloc(sizeof(uint32_t) * (R ? R : 1)), "the form factors");
    float *weight = need(malloc(sizeof(float) * (R ? R : 1)), "the form factors");
    float *count = need(calloc((size_t)n + 1, sizeof(float)), "the form factors");
    const int lmax = t->pass ? F->nloc : F->mloc;
    for (int l = (int)task * 8; l < lmax && l < (int)task * 8 + 8; l++) {
        const uint32_t i = (uint32_t)l2g((size_t)l, g->nb, t->pass ? g->myc : g->myr, t->pass ? g->pc : g->pr);
        radm_formfactor_trace(t->ctx, i, target, weight);
        double landed = 0;
        for (uint32_t k = 0; k < R; k++) {
            if (target[k] < n) {
                count[target[k]] += weight[k];
                landed += weight[k];
            } else if (target[k] == RADM_FF_LOST) {
                t->lost[task]++;
            }
        }
        if (t->pass == 0) {
            t->cov[i] = landed / R;
            for (int jl = 0; jl < F->nloc; jl++) {
                const size_t j = l2g((size_t)jl, g->nb, g->myc, g->pc);
                AT(F, l, jl) = count[j] / (float)R;
            }
        } else {
            /* column i: entry (r, i) = (A_r a_ri + A_i a_ir) / (2 A_r), a_ir = count[r] / R */
            const double floor_v = 8.0 / R, ai = t->A[i];
            for (int rl = 0; rl < F->mloc; rl++) {
                const size_t r = l2g((size_t)rl, g->nb, g->myr, g->pr);
                if (r == i) continue; /* the diagonal is row i's own estimate */
                const double ar = t->A[r];
                const double x = ar * AT(F, rl, l), y = ai * (count[r] / (float)R), mx = x > y ? x : y;
                if (mx > floor_v * fmin(ar, ai)) t->asym[task] = fmax(t->asym[task], fabs(x - y) / mx);
                AT(F, rl, l) = (float)(0.5 * (x + y) / ar);
            }
        }
        for (uint32_t k = 0; k < R; k++)
            if (target[k] < n) count[target[k]] = 0.0f;
    }
    free(target);
    free(weight);
    free(count);
}

/* The areas from pass 0's raw tiles (radm_formfactor.h: two of
 * radm_formfactor_area_step from radm_formfactor_area_prior):
 * each rank sums its rows into its columns, the process column adds its
 * rows' parts, the process row puts the columns together. */
static void areas_from_tiles(const grid *g, const radm_ff_context *ctx, const dmat *F, const double *cov, double *A)
{
    const uint32_t n = F->n;
    double *part = need(calloc((size_t)F->nloc + 1, sizeof(double)), "the areas");
    double *colsum = need(calloc((size_t)F->nloc + 1, sizeof(double)), "the areas");
    double *all = need(calloc((size_t)n + 1, sizeof(double)), "the areas");
    double *A0 = need(calloc((size_t)n + 1, sizeof(double)), "the areas");
    for (uint32_t i = 0; i < n; i++) A[i] = A0[i] = radm_formfactor_area_prior(ctx, i);
    for (int step = 0; step < 2; step++) {
        memset(part, 0, sizeof(double) * (size_t)F->nloc);
        for (int il = 0; il < F->mloc; il++) { /* rows in order, as the single process */
            const double aj = A[l2g((size_t)il, g->nb, g->myr, g->pr)];
            for (int jl = 0; jl < F->nloc; jl++)
                if (AT(F, il, jl) != 0.0f) part[jl] += aj * AT(F, il, jl);
        }
        MPI_Allreduce(part, colsum, F->nloc, MPI_DOUBLE, MPI_SUM, g->col);
        memset(all, 0, sizeof(double) * n);
        if (g->myr == 0)
            for (int jl = 0; jl < F->nloc; jl++) all[l2g((size_t)jl, g->nb, g->myc, g->pc)] = colsum[jl];
        MPI_Allreduce(MPI_IN_PLACE, all, (int)n, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
        for (uint32_t i = 0; i < n; i++)
            if (cov[i] > 0) A[i] = radm_formfactor_area_step(all[i], cov[i], A0[i], radm_ff_rays(ctx));
    }
    free(A0);
    free(part);
    free(colsum);
    free(all);
}

/* Both passes; every patch's coverage summed over the ranks of process
 * column 0 (each row is traced by the Pc ranks of its process row). */
static void ff_tiles_run(const grid *g, const radm_ff_context *ctx, dmat *F, double *cov, double *A, uint64_t *lost,
                         double *asym)
{
    const uint32_t n = F->n;
    double *mine = need(calloc((size_t)n + 1, sizeof(double)), "the form factors");
    uint64_t lsum = 0;
    double amax = 0;
    for (int pass = 0; pass < 2; pass++) {
        const uint32_t tasks = (uint32_t)((pass ? F->nloc : F->mloc) + 7) / 8u;
        ff_tiles ft = {g,
                       ctx,
                       F,
                       pass,
                       mine,
                       A,
                       need(calloc(tasks + 1u, sizeof(uint64_t)), "the form factors"),
                       need(calloc(tasks + 1u, sizeof(double)), "the form factors")};
        radm_parallel_for(ff_tiles_task, &ft, tasks, g->threads);
        for (uint32_t k = 0; k < tasks; k++) {
            if (pass == 0 && g->myc == 0) lsum += ft.lost[k];
            amax = fmax(amax, ft.asym[k]);
        }
        free(ft.lost);
        free(ft.asym);
        if (pass == 0) {
            if (g->myc != 0) memset(mine, 0, sizeof(double) * n);
            MPI_Allreduce(mine, cov, (int)n, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
            areas_from_tiles(g, ctx, F, cov, A);
        }
    }
    MPI_Allreduce(&lsum, lost, 1, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD);
    MPI_Allreduce(&amax, asym, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    free(mine);
}

static void row_sums(const grid *g, const dmat *F, double *sums)
{
    double *part = need(calloc((size_t)F->mloc + 1, sizeof(double)), "row sums");
    for (int jl = 0; jl < F->nloc; jl++)
        for (int il = 0; il < F->mloc; il++) part[il] += AT(F, il, jl);
    rowsum_full(g, part, F->mloc, F->n, 1, sums);
    free(part);
}

static void sum_stats(const double *s, uint32_t n, double *mn, double *mean, double *mx, uint32_t *over,
                      uint32_t *over_tol)
{
    *mn = n ? 1e300 : 0;
    *mx = *mean = 0;
    *over = *over_tol = 0;
    for (uint32_t i = 0; i < n; i++) {
        *mn = fmin(*mn, s[i]);
        *mx = fmax(*mx, s[i]);
        *mean += s[i];
        if (s[i] > 1.0 + 1e-6) (*over)++;
        if (s[i] > 1.0 + RADM_FF_ROWSUM_TOLERANCE) (*over_tol)++;
    }
    if (n) *mean /= n;
}

/* radm_formfactor_compute on the tiles: the pairs, the coverage, the
 * symmetric balancing, the clamp of rows over 1. */
static radm_result form_factors(const grid *g, const radm_scene *scene, const radm_patch_set *set, int quality, dmat *F,
                                double *areas, radm_ff_stats *st, radm_error *err)
{
    const uint32_t n = set->count;
    memset(st, 0, sizeof *st);
    radm_ff_options fo = {0};
    fo.quality = quality;
    radm_ff_context *ctx = NULL;
    radm_result rc = radm_ff_context_create(scene, set, &fo, &ctx, err);
    if (rc == RADM_OK) rc = dmat_alloc(g, n, F, err);
    double *cov = malloc(sizeof(double) * (n + 1)), *s = malloc(sizeof(double) * (n + 1));
    double *d = malloc(sizeof(double) * (n + 1)), *t = malloc(sizeof(double) * (n + 1));
    if (rc == RADM_OK && (!cov || !s || !d || !t))
        rc = radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "form factors", UINT64_MAX, "out of memory");
    rc = radm_distributed_agree(rc, err);
    if (rc != RADM_OK) goto done;

    memset(F->a, 0, sizeof(float) * (size_t)F->lld * (size_t)(F->nloc ? F->nloc : 1));
    ff_tiles_run(g, ctx, F, cov, areas, &st->rays_lost, &st->max_asymmetry);
    st->rays = (uint64_t)n * radm_ff_rays(ctx);
    for (int jl = 0; jl < F->nloc && rc == RADM_OK; jl++)
        for (int il = 0; il < F->mloc; il++) {
            float v = AT(F, il, jl);
            if (!isfinite(v) || v < 0) {
                rc = radm_error_set(err, RADM_ERROR_NOT_FINITE, "", "form factors", UINT64_MAX, "F(%zu, %zu) = %g",
                                    l2g((size_t)il, g->nb, g->myr, g->pr), l2g((size_t)jl, g->nb, g->myc, g->pc),
                                    (double)v);
                break;
            }
        }
    rc = radm_distributed_agree(rc, err);
    if (rc != RADM_OK) goto done;

    row_sums(g, F, s);
    sum_stats(s, n, &st->raw_rowsum_min, &st->raw_rowsum_mean, &st->raw_rowsum_max, &st->raw_rows_over,
              &st->raw_rows_over_tolerance);
    /* balancing (radm_formfactor.h): F_ij <- d_i F_ij d_j towards each row's target */
    double cm = 0;
    for (uint32_t i = 0; i < n; i++) {
        cm += cov[i];
        t[i] = radm_formfactor_row_target(s[i], cov[i], radm_ff_rays(ctx));
        d[i] = 1.0;
    }
    st->coverage_mean = n ? cm / n : 0;
    for (int it = 0; it < 30; it++) {
        matvec(g, F, d, 1, s);
        double e = 0;
        for (uint32_t i = 0; i < n; i++) {
            s[i] *= d[i];
            if (!(s[i] > 0) || !(t[i] > 0)) continue;
            double r = t[i] / s[i];
            e = fmax(e, fabs(r - 1.0));
            d[i] *= sqrt(r);
        }
        if (e < 1e-5) break;
    }
    for (uint32_t i = 0; i < n; i++) st->balance_max = fmax(st->balance_max, fabs(d[i] - 1.0));
    for (int jl = 0; jl < F->nloc; jl++) {
        size_t j = l2g((size_t)jl, g->nb, g->myc, g->pc);
        for (int il = 0; il < F->mloc; il++) {
            size_t i = l2g((size_t)il, g->nb, g->myr, g->pr);
            AT(F, il, jl) = (float)((double)AT(F, il, jl) * d[i] * d[j]);
        }
    }
    /* radm_formfactor_finish: the stats, then rows over 1 scaled back */
    row_sums(g, F, s);
    sum_stats(s, n, &st->rowsum_min, &st->rowsum_mean, &st->rowsum_max, &st->rows_clamped, &st->rows_over_tolerance);
    if (st->rows_clamped) {
        for (uint32_t i = 0; i < n; i++) s[i] = (double)(float)s[i];
        for (int jl = 0; jl < F->nloc; jl++) {
            size_t j = l2g((size_t)jl, g->nb, g->myc, g->pc);
            for (int il = 0; il < F->mloc; il++) {
                size_t i = l2g((size_t)il, g->nb, g->myr, g->pr);
                double dv = fmax(1.0, fmax(s[i] > 1.0 + 1e-6 ? s[i] : 1.0, s[j] > 1.0 + 1e-6 ? s[j] : 1.0));
                if (dv > 1.0) AT(F, il, jl) = (float)(AT(F, il, jl) / dv);
            }
        }
    }
done:
    radm_ff_context_destroy(ctx);
    free(cov);
    free(s);
    free(d);
    free(t);
    return rc;
}

/* ---- the matrix over the patches that exchange light --------------------- */

/* radm_transfer_select's rule on the tiles: index (n of room) gets the
 * patches, in patch order; returns m. */
static uint32_t select_patches(const grid *g, const dmat *F, const radm_patch_set *set, uint32_t *index)
{
    const uint32_t n = set->count;
    uint8_t *sees = need(calloc(n + 1, 1), "the selection"), *all = need(calloc(n + 1, 1), "the selection");
    for (int jl = 0; jl < F->nloc; jl++)
        for (int il = 0; il < F->mloc; il++)
            if (AT(F, il, jl) > 0) sees[l2g((size_t)il, g->nb, g->myr, g->pr)] = 1;
    MPI_Allreduce(sees, all, (int)n, MPI_UNSIGNED_CHAR, MPI_MAX, MPI_COMM_WORLD);
    uint32_t m = 0;
    for (uint32_t i = 0; i < n; i++) {
        const radm_bake_patch *p = &set->patches[i];
        if ((radm_bake_patch_reflects(p) || radm_bake_patch_emits(p)) && all[i]) index[m++] = i;
    }
    free(sees);
    free(all);
    return m;
}

/* Fs(a, b) = F(index[a], index[b]), one block row of Fs at a time: every
 * rank sends what it holds of those rows, in (a, b) order, to the rank that
 * holds the entry in Fs, which reads them back in the same order. */
static void redistribute(const grid *g, const dmat *F, const uint32_t *index, uint32_t m, dmat *Fs)
{
    const uint32_t n = F->n;
    uint32_t *inv = need(malloc(sizeof(uint32_t) * (n + 1)), "the redistribution");
    for (uint32_t i = 0; i < n; i++) inv[i] = UINT32_MAX;
    for (uint32_t a = 0; a < m; a++) inv[index[a]] = a;
    int *scnt = need(calloc(g->P, sizeof(int)), "the redistribution"), *sdsp = need(calloc(g->P, sizeof(int)), "x");
    int *rcnt = need(calloc(g->P, sizeof(int)), "the redistribution"), *rdsp = need(calloc(g->P, sizeof(int)), "x");
    int *fill = need(calloc(g->P, sizeof(int)), "the redistribution");
    float *sbuf = need(malloc(sizeof(float) * ((size_t)g->nb * (size_t)(F->nloc + 1))), "the redistribution");
    float *rbuf = need(malloc(sizeof(float) * ((size_t)g->nb * (size_t)(Fs->nloc + 1))), "the redistribution");
    for (uint32_t a0 = 0; a0 < m; a0 += (uint32_t)g->nb) {
        const uint32_t a1 = a0 + (uint32_t)g->nb < m ? a0 + (uint32_t)g->nb : m;
        const int psr = owner(a0, g->nb, g->pr); /* the process row of Fs holding these rows */
        memset(scnt, 0, sizeof(int) * g->P);
        memset(rcnt, 0, sizeof(int) * g->P);
        for (int pass = 0; pass < 2; pass++) {
            if (pass) {
                for (int r = 0, off = 0; r < g->P; r++) sdsp[r] = off, off += scnt[r], fill[r] = 0;
            }
            for (uint32_t a = a0; a < a1; a++) {
                size_t i = index[a];
                if (owner(i, g->nb, g->pr) != g->myr) continue;
                size_t il = g2l(i, g->nb, g->pr);
                for (int jl = 0; jl < F->nloc; jl++) {
                    uint32_t b = inv[l2g((size_t)jl, g->nb, g->myc, g->pc)];
                    if (b == UINT32_MAX) continue;
                    int dest = grid_rank(g, psr, owner(b, g->nb, g->pc));
                    if (!pass)
                        scnt[dest]++;
                    else
                        sbuf[sdsp[dest] + fill[dest]++] = AT(F, il, jl);
                }
            }
        }
        if (g->myr == psr)
            for (uint32_t a = a0; a < a1; a++) {
                int sr = owner(index[a], g->nb, g->pr);
                for (int bl = 0; bl < Fs->nloc; bl++)
                    rcnt[grid_rank(g, sr, owner(index[l2g((size_t)bl, g->nb, g->myc, g->pc)], g->nb, g->pc))]++;
            }
        for (int r = 0, off = 0; r < g->P; r++) rdsp[r] = off, off += rcnt[r], fill[r] = 0;
        MPI_Alltoallv(sbuf, scnt, sdsp, MPI_FLOAT, rbuf, rcnt, rdsp, MPI_FLOAT, MPI_COMM_WORLD);
        if (g->myr == psr)
            for (uint32_t a = a0; a < a1; a++) {
                int sr = owner(index[a], g->nb, g->pr);
                size_t al = g2l(a, g->nb, g->pr);
                for (int bl = 0; bl < Fs->nloc; bl++) {
                    int src = grid_rank(g, sr, owner(index[l2g((size_t)bl, g->nb, g->myc, g->pc)], g->nb, g->pc));
                    AT(Fs, al, bl) = rbuf[rdsp[src] + fill[src]++];
                }
            }
    }
    free(inv);
    free(scnt);
    free(sdsp);
    free(rcnt);
    free(rdsp);
    free(fill);
    free(sbuf);
    free(rbuf);
}

/* ---- gathering to rank 0 ------------------------------------------------- */

/* ---- storage-order row slabs (the compression's layout) ------------------- */

/* Rank k holds storage rows [slab_row(k), slab_row(k + 1)): whole block rows
 * of 4, in rank order. */
static uint32_t slab_row(uint32_t m, int k, int P)
{
    uint64_t bh = (m + 3u) / 4u, r = 4u * (bh * (uint64_t)k / (uint64_t)P);
    return r > m ? m : (uint32_t)r;
}

/* A (over the matrix indices, on the grid) into this rank's storage-order
 * rows: slab[(s - r0) * m + t] = A(perm[s], perm[t]), pos = perm^-1. One
 * block row of A at a time: its holders send each entry, in (a, b) order, to
 * the rank whose slab has storage row pos[a], which reads them back alike. */
static void to_slabs(const grid *g, const dmat *A, const uint32_t *pos, float *slab)
{
    const uint32_t m = A->n, r0 = slab_row(m, g->rank, g->P);
    int *owner_of = need(malloc(sizeof(int) * ((size_t)m + 1)), "the slabs");
    for (int k = 0; k < g->P; k++)
        for (uint32_t s2 = slab_row(m, k, g->P); s2 < slab_row(m, k + 1, g->P); s2++) owner_of[s2] = k;
    int *scnt = need(calloc(g->P, sizeof(int)), "the slabs"), *sdsp = need(calloc(g->P, sizeof(int)), "the slabs");
    int *rcnt = need(calloc(g->P, sizeof(int)), "the slabs"), *rdsp = need(calloc(g->P, sizeof(int)), "the slabs");
    int *fill = need(calloc(g->P, sizeof(int)), "the slabs");
    float *sbuf = need(malloc(sizeof(float) * ((size_t)g->nb * (size_t)(A->nloc + 1))), "the slabs");
    float *rbuf = need(malloc(sizeof(float) * ((size_t)g->nb * (size_t)m + 1)), "the slabs");
    for (uint32_t a0 = 0; a0 < m; a0 += (uint32_t)g->nb) {
        const uint32_t a1 = a0 + (uint32_t)g->nb < m ? a0 + (uint32_t)g->nb : m;
        const int psr = owner(a0, g->nb, g->pr);
        memset(scnt, 0, sizeof(int) * g->P);
        memset(rcnt, 0, sizeof(int) * g->P);
        if (g->myr == psr)
            for (uint32_t a = a0; a < a1; a++) scnt[owner_of[pos[a]]] += A->nloc;
        for (uint32_t a = a0; a < a1; a++)
            if (owner_of[pos[a]] == g->rank)
                for (int pc = 0; pc < g->pc; pc++) rcnt[grid_rank(g, psr, pc)] += local_count(m, g->nb, pc, g->pc);
        for (int r = 0, so = 0, ro = 0; r < g->P; r++)
            sdsp[r] = so, so += scnt[r], rdsp[r] = ro, ro += rcnt[r], fill[r] = 0;
        if (g->myr == psr)
            for (uint32_t a = a0; a < a1; a++) {
                const int dest = owner_of[pos[a]];
                const size_t al = g2l(a, g->nb, g->pr);
                for (int bl = 0; bl < A->nloc; bl++) sbuf[sdsp[dest] + fill[dest]++] = AT(A, al, bl);
            }
        for (int r = 0; r < g->P; r++) fill[r] = 0;
        MPI_Alltoallv(sbuf, scnt, sdsp, MPI_FLOAT, rbuf, rcnt, rdsp, MPI_FLOAT, MPI_COMM_WORLD);
        for (uint32_t a = a0; a < a1; a++) {
            if (owner_of[pos[a]] != g->rank) continue;
            float *row = slab + (size_t)(pos[a] - r0) * m;
            for (int pc = 0; pc < g->pc; pc++) {
                const int src = grid_rank(g, psr, pc), w = local_count(m, g->nb, pc, g->pc);
                for (int bl = 0; bl < w; bl++)
                    row[pos[l2g((size_t)bl, g->nb, pc, g->pc)]] = rbuf[rdsp[src] + fill[src]++];
            }
        }
    }
    free(owner_of);
    free(scnt);
    free(sdsp);
    free(rcnt);
    free(rdsp);
    free(fill);
    free(sbuf);
    free(rbuf);
}

/* ---- the compression's reductions (radm_compress_dist) -------------------- */

static radm_result cb_agree(void *user, radm_result rc)
{
    (void)user;
    return radm_distributed_agree(rc, NULL);
}

/* v summed over the ranks in rank order, on every rank */
static void cb_sum(void *user, double *v, int n)
{
    const grid *g = user;
    double *all = need(malloc(sizeof(double) * (size_t)n * g->P + 1), "a reduction");
    MPI_Allgather(v, n, MPI_DOUBLE, all, n, MPI_DOUBLE, MPI_COMM_WORLD);
    for (int i = 0; i < n; i++) {
        double acc = 0;
        for (int r = 0; r < g->P; r++) acc += all[(size_t)r * n + i];
        v[i] = acc;
    }
    free(all);
}

static void cb_sum_u64(void *user, uint64_t *v, int n)
{
    (void)user;
    MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD);
}

static void cb_max(void *user, float *v, int n)
{
    (void)user;
    MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_FLOAT, MPI_MAX, MPI_COMM_WORLD);
}

/* every rank's bytes concatenated in rank order, to every rank (all) or to
 * rank 0 (root), in rounds of at most 1 GiB per rank (MPI counts are int) */
static void *concat(const grid *g, const void *v, size_t bytes, size_t *total, int to_all)
{
    uint64_t mine = bytes, *len = need(malloc(sizeof(uint64_t) * g->P), "a gather");
    MPI_Allgather(&mine, 1, MPI_UINT64_T, len, 1, MPI_UINT64_T, MPI_COMM_WORLD);
    uint64_t sum = 0, most = 0;
    for (int r = 0; r < g->P; r++) sum += len[r], most = len[r] > most ? len[r] : most;
    const int receive = to_all || g->rank == 0;
    uint8_t *out = receive ? need(malloc(sum + 1), "a gather") : NULL;
    const uint64_t chunk = (uint64_t)1 << 30;
    int *cnt = need(calloc(g->P, sizeof(int)), "a gather"), *dsp = need(calloc(g->P, sizeof(int)), "a gather");
    uint8_t *stage = receive ? need(malloc((size_t)(g->P * (most < chunk ? most : chunk)) + 1), "a gather") : NULL;
    for (uint64_t off = 0; off < most; off += chunk) {
        int o = 0;
        for (int r = 0; r < g->P; r++) {
            uint64_t left = len[r] > off ? len[r] - off : 0;
            cnt[r] = (int)(left < chunk ? left : chunk);
            dsp[r] = o;
            o += cnt[r];
        }
        const uint8_t *src = (const uint8_t *)v + off;
        if (to_all)
            MPI_Allgatherv(src, cnt[g->rank], MPI_BYTE, stage, cnt, dsp, MPI_BYTE, MPI_COMM_WORLD);
        else
            MPI_Gatherv(src, cnt[g->rank], MPI_BYTE, stage, cnt, dsp, MPI_BYTE, 0, MPI_COMM_WORLD);
        if (receive) {
            uint64_t base = 0;
            for (int r = 0; r < g->P; r++) {
                memcpy(out + base + off, stage + dsp[r], (size_t)cnt[r]);
                base += len[r];
            }
        }
    }
    free(len);
    free(cnt);
    free(dsp);
    free(stage);
    *total = receive ? (size_t)sum : 0;
    return out;
}

static float *cb_all(void *user, const float *v, size_t n, size_t *total)
{
    size_t bytes = 0;
    float *out = concat(user, v, n * sizeof(float), &bytes, 1);
    *total = bytes / sizeof(float);
    return out;
}

static void *cb_root(void *user, const void *v, size_t bytes, size_t *total)
{
    return concat(user, v, bytes, total, 0);
}

/* ---- rank 0's finish, the others serving its products ---------------------- */

typedef struct slabs {
    const grid *g;
    uint32_t m, n, r0, r1;
    int channels;
    const uint32_t *index; /* matrix index -> patch */
    const uint32_t *perm;  /* storage -> matrix index */
    float *rows[3];        /* (r1 - r0) x m per channel, storage order */
} slabs;

/* acc (this rank's rows, (r1 - r0) x 3) = G x over its storage rows */
static void slab_apply(const slabs *sl, const float *x, double *acc)
{
    for (uint32_t s2 = sl->r0; s2 < sl->r1; s2++)
        for (int c = 0; c < 3; c++) {
            const float *row = sl->rows[sl->channels == 1 ? 0 : c] + (size_t)(s2 - sl->r0) * sl->m;
            double v = 0;
            for (uint32_t t = 0; t < sl->m; t++) v += (double)row[t] * x[3 * (size_t)sl->index[sl->perm[t]] + c];
            acc[3 * (size_t)(s2 - sl->r0) + c] = v;
        }
}

enum { SERVE_DONE = 0, SERVE_APPLY = 1 };

/* One product for rank 0's verify: x to every rank, each applies its rows,
 * rank 0 collects them in matrix order. */
static void serve_apply(const slabs *sl, float *x, double *acc_matrix)
{
    const grid *g = sl->g;
    MPI_Bcast(x, (int)(3 * sl->n), MPI_FLOAT, 0, MPI_COMM_WORLD);
    double *mine = need(malloc(sizeof(double) * 3 * ((size_t)(sl->r1 - sl->r0) + 1)), "a product");
    slab_apply(sl, x, mine);
    size_t got = 0;
    double *all = concat(g, mine, sizeof(double) * 3 * (sl->r1 - sl->r0), &got, 0);
    if (g->rank == 0)
        for (uint32_t s2 = 0; s2 < sl->m; s2++)
            for (int c = 0; c < 3; c++) acc_matrix[3 * (size_t)sl->perm[s2] + c] = all[3 * (size_t)s2 + c];
    free(mine);
    free(all);
}

static radm_result root_apply(void *user, const float *x, double *acc, radm_error *err)
{
    (void)err;
    const slabs *sl = user;
    int cmd = SERVE_APPLY;
    MPI_Bcast(&cmd, 1, MPI_INT, 0, MPI_COMM_WORLD);
    float *xc = need(malloc(sizeof(float) * 3 * sl->n + 1), "a product");
    memcpy(xc, x, sizeof(float) * 3 * sl->n);
    serve_apply(sl, xc, acc);
    free(xc);
    return RADM_OK;
}

/* The ranks other than 0 while it finishes: a product when asked, until done. */
static void serve(const slabs *sl)
{
    float *x = need(malloc(sizeof(float) * 3 * sl->n + 1), "a product");
    for (;;) {
        int cmd = SERVE_DONE;
        MPI_Bcast(&cmd, 1, MPI_INT, 0, MPI_COMM_WORLD);
        if (cmd != SERVE_APPLY) break;
        serve_apply(sl, x, NULL);
    }
    free(x);
}

/* Rank 0 gets the columns cols[0..k) of A: out[e * n + row] = A(row, cols[e]). */
static void gather_cols(const grid *g, const dmat *A, const uint32_t *cols, uint32_t k, float *out)
{
    const uint32_t n = A->n;
    size_t mine = 0;
    for (uint32_t e = 0; e < k; e++) mine += owner(cols[e], g->nb, g->pc) == g->myc ? (size_t)A->mloc : 0;
    float *sbuf = need(malloc(sizeof(float) * (mine + 1)), "the emitter columns");
    size_t f = 0;
    for (uint32_t e = 0; e < k; e++) {
        if (owner(cols[e], g->nb, g->pc) != g->myc) continue;
        size_t bl = g2l(cols[e], g->nb, g->pc);
        for (int il = 0; il < A->mloc; il++) sbuf[f++] = AT(A, il, bl);
    }
    int *cnt = need(calloc(g->P, sizeof(int)), "the gather"), *dsp = need(calloc(g->P, sizeof(int)), "the gather");
    float *rbuf = NULL;
    if (g->rank == 0) {
        int off = 0;
        for (int r = 0; r < g->P; r++) {
            int pr = r / g->pc, pc = r % g->pc, h = local_count(n, g->nb, pr, g->pr), c = 0;
            for (uint32_t e = 0; e < k; e++) c += owner(cols[e], g->nb, g->pc) == pc;
            cnt[r] = c * h;
            dsp[r] = off;
            off += cnt[r];
        }
        rbuf = need(malloc(sizeof(float) * ((size_t)off + 1)), "the emitter columns");
    }
    MPI_Gatherv(sbuf, (int)mine, MPI_FLOAT, rbuf, cnt, dsp, MPI_FLOAT, 0, MPI_COMM_WORLD);
    if (g->rank == 0)
        for (int r = 0; r < g->P; r++) {
            int pr = r / g->pc, pc = r % g->pc, h = local_count(n, g->nb, pr, g->pr);
            size_t q = (size_t)dsp[r];
            for (uint32_t e = 0; e < k; e++) {
                if (owner(cols[e], g->nb, g->pc) != pc) continue;
                for (int il = 0; il < h; il++) out[(size_t)e * n + l2g((size_t)il, g->nb, pr, g->pr)] = rbuf[q++];
            }
        }
    free(sbuf);
    free(rbuf);
    free(cnt);
    free(dsp);
}

/* ---- the transfer --------------------------------------------------------- */

typedef struct dist_mul {
    const grid *g;
    const dmat *Fs;
    double *x, *y;
} dist_mul;

/* Y = Fs X for the Lanczos (X, Y: m x cols row-major floats). */
static void dist_matvec(void *user, uint32_t cols, const float *X, float *Y)
{
    dist_mul *d = user;
    const size_t len = (size_t)d->Fs->n * cols;
    double *x = need(malloc(sizeof(double) * (len + 1)), "a product"),
           *y = need(malloc(sizeof(double) * (len + 1)), "a product");
    for (size_t i = 0; i < len; i++) x[i] = X[i];
    matvec(d->g, d->Fs, x, (int)cols, y);
    for (size_t i = 0; i < len; i++) Y[i] = (float)y[i];
    free(x);
    free(y);
}

static double albedo_of(const radm_bake_patch *p, int nc, int c) { return p->albedo[nc == 1 ? 0 : c]; }

/* sqrt of patch a's area in faces: U = diag(u) makes Y = U Fs U^-1
 * symmetric (A F is, by reciprocity), G = U^-1 G_Y U. */
static double sqrt_area(const radm_bake_patch *p, double face)
{
    const double a = face > 0 ? (double)p->area / face : 1.0;
    return sqrt(a > 0 ? a : 1.0);
}

/* G_c over the grid, infinite bounces, on Y = U Fs U^-1: G_Y = Y + Z^T Z,
 * Z = L^-1 P^1/2 Y, L L^T = I - P^1/2 Y P^1/2; G = U^-1 G_Y U. */
static radm_result channel_inf(const grid *g, const dmat *Fs, const radm_bake_patch *const *pp, int nc, int c,
                               double face, dmat *G, radm_error *err)
{
    dmat A, W;
    memset(&A, 0, sizeof A);
    memset(&W, 0, sizeof W);
    radm_result rc = dmat_alloc(g, Fs->n, &A, err);
    if (rc == RADM_OK) rc = dmat_alloc(g, Fs->n, &W, err);
    if (rc == RADM_OK) rc = dmat_alloc(g, Fs->n, G, err);
    rc = radm_distributed_agree(rc, err);
    if (rc != RADM_OK) goto done;
    for (int jl = 0; jl < Fs->nloc; jl++) {
        size_t b = l2g((size_t)jl, g->nb, g->myc, g->pc);
        double pb = sqrt(albedo_of(pp[b], nc, c)), ub = sqrt_area(pp[b], face);
        for (int il = 0; il < Fs->mloc; il++) {
            size_t a = l2g((size_t)il, g->nb, g->myr, g->pr);
            double pa = sqrt(albedo_of(pp[a], nc, c)), f = AT(Fs, il, jl) * sqrt_area(pp[a], face) / ub;
            AT(&A, il, jl) = (float)((a == b ? 1.0 : 0.0) - pa * f * pb);
            AT(&W, il, jl) = (float)(pa * f);
            AT(G, il, jl) = (float)f;
        }
    }
    int m = (int)Fs->n, one = 1, info = 0;
    const float fone = 1.0f;
    pspotrf_("L", &m, A.a, &one, &one, A.desc, &info, 1);
    if (info != 0)
        rc = radm_error_set(err, RADM_ERROR_INCONSISTENT, "", "transfer", UINT64_MAX,
                            "the bounces do not converge: I - M is not positive definite at column %d "
                            "(albedo 1 in a closed room?); lower the albedos or bake a finite --bounces",
                            info);
    rc = radm_distributed_agree(rc, err);
    if (rc != RADM_OK) goto done;
    pstrsm_("L", "L", "N", "N", &m, &m, &fone, A.a, &one, &one, A.desc, W.a, &one, &one, W.desc);
    /* Z^T Z into G's lower triangle (half a GEMM), then the upper triangle
     * from its transpose (A, no longer needed, takes G^T) */
    pssyrk_("L", "T", &m, &m, &fone, W.a, &one, &one, W.desc, &fone, G->a, &one, &one, G->desc);
    const float fzero = 0.0f;
    pstran_(&m, &m, &fone, G->a, &one, &one, G->desc, &fzero, A.a, &one, &one, A.desc);
    for (int jl = 0; jl < G->nloc; jl++) {
        size_t b = l2g((size_t)jl, g->nb, g->myc, g->pc);
        const double ub = sqrt_area(pp[b], face);
        for (int il = 0; il < G->mloc; il++) {
            const size_t a = l2g((size_t)il, g->nb, g->myr, g->pr);
            if (a < b) AT(G, il, jl) = AT(&A, il, jl);
            AT(G, il, jl) = (float)(AT(G, il, jl) * ub / sqrt_area(pp[a], face)); /* G = U^-1 G_Y U */
        }
    }
done:
    dmat_free(&A);
    dmat_free(&W);
    return rc;
}

/* G_c for n bounces on Y = U Fs U^-1 (symmetric): G_1 = Y,
 * G_{k+1} = Y + (P Y)^T G_k; G = U^-1 G_Y U. */
static radm_result channel_series(const grid *g, const dmat *Fs, const radm_bake_patch *const *pp, int nc, int c,
                                  uint32_t bounces, double face, dmat *G, radm_error *err)
{
    dmat V, H;
    memset(&V, 0, sizeof V);
    memset(&H, 0, sizeof H);
    radm_result rc = dmat_alloc(g, Fs->n, G, err);
    if (rc == RADM_OK && bounces > 1) rc = dmat_alloc(g, Fs->n, &V, err);
    if (rc == RADM_OK && bounces > 1) rc = dmat_alloc(g, Fs->n, &H, err);
    rc = radm_distributed_agree(rc, err);
    if (rc != RADM_OK) goto done;
    size_t count = (size_t)Fs->lld * (size_t)(Fs->nloc > 0 ? Fs->nloc : 1);
    dmat Y;
    memset(&Y, 0, sizeof Y);
    rc = radm_distributed_agree(dmat_alloc(g, Fs->n, &Y, err), err);
    if (rc != RADM_OK) goto done;
    for (int jl = 0; jl < Fs->nloc; jl++) {
        const double ub = sqrt_area(pp[l2g((size_t)jl, g->nb, g->myc, g->pc)], face);
        for (int il = 0; il < Fs->mloc; il++)
            AT(&Y, il, jl) = (float)(AT(Fs, il, jl) * sqrt_area(pp[l2g((size_t)il, g->nb, g->myr, g->pr)], face) / ub);
    }
    memcpy(G->a, Y.a, count * sizeof(float));
    if (bounces > 1) {
        for (int jl = 0; jl < Fs->nloc; jl++)
            for (int il = 0; il < Fs->mloc; il++) {
                size_t a = l2g((size_t)il, g->nb, g->myr, g->pr);
                AT(&V, il, jl) = (float)(albedo_of(pp[a], nc, c) * AT(&Y, il, jl));
            }
    }
    int m = (int)Fs->n, one = 1;
    const float fone = 1.0f;
    for (uint32_t k = 1; k < bounces; k++) {
        memcpy(H.a, Y.a, count * sizeof(float));
        psgemm_("T", "N", &m, &m, &m, &fone, V.a, &one, &one, V.desc, G->a, &one, &one, G->desc, &fone, H.a, &one, &one,
                H.desc);
        float *sw = G->a;
        G->a = H.a;
        H.a = sw;
    }
    for (int jl = 0; jl < G->nloc; jl++) { /* G = U^-1 G_Y U */
        const double ub = sqrt_area(pp[l2g((size_t)jl, g->nb, g->myc, g->pc)], face);
        for (int il = 0; il < G->mloc; il++)
            AT(G, il, jl) = (float)(AT(G, il, jl) * ub / sqrt_area(pp[l2g((size_t)il, g->nb, g->myr, g->pr)], face));
    }
    dmat_free(&Y);
done:
    dmat_free(&V);
    dmat_free(&H);
    return rc;
}

/* ---- memory --------------------------------------------------------------- */

void radm_distributed_bytes(uint32_t n, uint32_t m, uint32_t triangles, int channels, int ranks,
                            const radm_bake_options *opts, uint64_t *rank, uint64_t *root)
{
    int pr, pc;
    radm_distributed_grid(ranks > 0 ? ranks : 1, &pr, &pc);
    const uint64_t nb = RADM_DISTRIBUTED_BLOCK;
    /* the largest rank's tiles: its share rounded up to whole blocks */
    uint64_t rn = ((n + nb * pr - 1) / (nb * pr)) * nb, cn = ((n + nb * pc - 1) / (nb * pc)) * nb;
    uint64_t rm = ((m + nb * pr - 1) / (nb * pr)) * nb, cm = ((m + nb * pc - 1) / (nb * pc)) * nb;
    if (rn > n) rn = n;
    if (cn > n) cn = n;
    if (rm > m) rm = m;
    if (cm > m) cm = m;
    const uint64_t f_local = rn * cn * 4u, m_local = rm * cm * 4u, mm = (uint64_t)m * m;
    (void)opts;
    /* form factors: F, then F + Fs during the redistribution */
    uint64_t ff = f_local + m_local + (uint64_t)n * 8u * 6u + nb * (cn + cm) * 4u;
    /* the storage-order slabs of the channels: whole block rows, rank 0's
     * share rounded up */
    const uint64_t rows = m ? 4u * (((m + 3u) / 4u + (uint64_t)ranks - 1u) / (uint64_t)ranks) : 0u;
    const uint64_t slab_bytes = rows * m * 4u * (uint64_t)channels;
    /* transfer: Fs, one channel's G and A, W (inf) or V, H (series) beside
     * the slabs filling up: the last channel's slab is written (its pages
     * taken) only once that channel's G is done */
    uint64_t tr = m_local * 4u + slab_bytes / (uint64_t)channels * (uint64_t)(channels - 1);
    /* compression: the slabs, this rank's BC1 rows, the samples (every
     * rank's, gathered) */
    uint64_t cmp = slab_bytes + rows * m / 2u + 2u * 2000000u * 4u;
    uint64_t lanczos = (uint64_t)m * 161u * 8u * (uint64_t)channels + (uint64_t)m * channels * 40u;
    uint64_t common = (uint64_t)n * (sizeof(radm_bake_patch) + 512u) + (uint64_t)triangles * 128u;
    uint64_t peak = ff > tr ? ff : tr;
    peak = peak > cmp ? peak : cmp;
    if (rank) *rank = peak + lanczos + common;
    if (root) {
        /* rank 0 also gets the whole BC1 image, cuts it into tiles, writes
         * and checks the file (about half a byte per entry each), and holds
         * the emitter columns */
        uint64_t fin = cmp + 2u * mm + (uint64_t)m * 64u;
        *root = (peak > fin ? peak : fin) + lanczos + common;
    }
}

void radm_distributed_info_free(radm_distributed_info *info)
{
    if (!info) return;
    free(info->peak_rss);
    info->peak_rss = NULL;
}

/* The guard per rank and per node: the ranks on one machine share its memory. */
static radm_result guard(const grid *g, uint64_t need_bytes, const radm_bake_options *o, radm_distributed_info *info,
                         radm_error *err)
{
    uint64_t held = radm_peak_rss(), mine = need_bytes + held, node_need = 0, top = 0, other = g->rank ? mine : 0;
    MPI_Allreduce(&other, &top, 1, MPI_UINT64_T, MPI_MAX, MPI_COMM_WORLD);
    /* what the guard compares: the model plus what each process holds already */
    info->bytes_rank = g->P > 1 ? top : mine;
    if (g->rank == 0) info->bytes_root = mine;
    MPI_Bcast(&info->bytes_root, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD);
    MPI_Allreduce(&mine, &node_need, 1, MPI_UINT64_T, MPI_SUM, g->node);
    int node_ranks = 1;
    MPI_Comm_size(g->node, &node_ranks);
    uint64_t avail = radm_available_memory(), lim = avail, node_held = 0;
    MPI_Allreduce(&held, &node_held, 1, MPI_UINT64_T, MPI_SUM, g->node);
    lim = avail > UINT64_MAX - node_held ? UINT64_MAX : avail + node_held;
    radm_result rc = RADM_OK;
    if (o->max_memory && mine > o->max_memory)
        rc = radm_error_set(err, RADM_ERROR_TOO_LARGE, "", "resource guard", UINT64_MAX,
                            "this rank needs %.1f MiB, over the --max-memory limit of %.1f MiB per rank",
                            (double)mine / 1048576.0, (double)o->max_memory / 1048576.0);
    else if (node_need > lim)
        rc = radm_error_set(err, RADM_ERROR_TOO_LARGE, "", "resource guard", UINT64_MAX,
                            "the %d ranks on this machine need %.1f MiB, over the available memory of %.1f MiB",
                            node_ranks, (double)node_need / 1048576.0, (double)lim / 1048576.0);
    return radm_distributed_agree(rc, err);
}

/* ---- the bake -------------------------------------------------------------- */

static void stage_mark(radm_bake_result *b, const char *name, double t0)
{
    if (b->stage_count >= RADM_BAKE_MAX_STAGES) return;
    radm_bake_stage *s = &b->stages[b->stage_count++];
    s->name = name;
    s->seconds = radm_monotonic_seconds() - t0;
    s->cpu_seconds = 0;
    s->peak_rss = radm_peak_rss();
    b->seconds_total += s->seconds;
}

static void progress(const radm_bake_options *o, const grid *g, const char *stage, double f)
{
    if (g->rank == 0 && o->progress) o->progress(o->progress_user, stage, f);
}

static int grid_make(grid *g, const radm_bake_options *o, radm_error *err)
{
    memset(g, 0, sizeof *g);
    radm_distributed_rank(&g->rank, &g->P);
    radm_distributed_grid(g->P, &g->pr, &g->pc);
    g->myr = g->rank / g->pc;
    g->myc = g->rank % g->pc;
    g->nb = RADM_DISTRIBUTED_BLOCK;
    MPI_Comm_split(MPI_COMM_WORLD, g->myr, g->myc, &g->row);
    MPI_Comm_split(MPI_COMM_WORLD, g->myc, g->myr, &g->col);
    MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, g->rank, MPI_INFO_NULL, &g->node);
    int node_ranks = 1;
    MPI_Comm_size(g->node, &node_ranks);
    /* 0: the node's processors shared among its ranks */
    g->threads = o->threads ? o->threads : radm_online_processors() / (uint32_t)(node_ranks > 0 ? node_ranks : 1);
    if (g->threads < 1) g->threads = 1;
    Cblacs_get(-1, 0, &g->ctx);
    Cblacs_gridinit(&g->ctx, "Row", g->pr, g->pc);
    int r, c, mr, mc;
    Cblacs_gridinfo(g->ctx, &r, &c, &mr, &mc);
    radm_result rc = RADM_OK;
    if (r != g->pr || c != g->pc || mr != g->myr || mc != g->myc)
        rc = radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "distributed", UINT64_MAX,
                            "BLACS placed this rank at (%d, %d) of %d x %d, not (%d, %d) of %d x %d", mr, mc, r, c,
                            g->myr, g->myc, g->pr, g->pc);
    openblas_set_num_threads((int)g->threads);
    return radm_distributed_agree(rc, err) == RADM_OK;
}

static void grid_free(grid *g)
{
    Cblacs_gridexit(g->ctx);
    MPI_Comm_free(&g->row);
    MPI_Comm_free(&g->col);
    MPI_Comm_free(&g->node);
}

/* What the stages of the distributed bake share on each rank. */
typedef struct dist_bake {
    const radm_scene *scene;
    const radm_pipeline_options *opts;
    const radm_bake_options *o;
    radm_pipeline_result *r;
    radm_distributed_info *info;
    grid g;
    dmat F, Fs, G[3];
    const radm_bake_patch **pp; /* matrix index -> patch */
    radm_patch_set sub_set;     /* the matrix patches */
    uint32_t n, m;
    int nc;
    double face; /* voxel_size^2: the patches' areas in faces */
    slabs sl;
    uint32_t *perm_sub, *pos; /* storage -> matrix index, and back */
    uint32_t *ecol, k;        /* the matrix indices of the emitter columns */
} dist_bake;

static void dist_bake_free(dist_bake *d)
{
    free(d->perm_sub);
    free(d->pos);
    free(d->ecol);
    for (int c = 0; c < 3; c++) free(d->sl.rows[c]);
    dmat_free(&d->F);
    dmat_free(&d->Fs);
    for (int c = 0; c < 3; c++) dmat_free(&d->G[c]);
    free(d->pp);
    free(d->sub_set.patches);
    grid_free(&d->g);
}

/* The options the distributed bake cannot follow. */
static radm_result check_options(const radm_pipeline_options *opts, radm_error *err)
{
    const radm_bake_options *o = &opts->bake;
    if (o->precision == RADM_PRECISION_FLOAT64 || !(o->voxel_size > 0))
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "distributed", UINT64_MAX,
                              o->voxel_size > 0 ? "the distributed bake computes in float32 only"
                                                : "the distributed bake needs the voxel size (the plan's)");
    if (opts->order == RADM_ORDER_SIMILARITY)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "distributed", UINT64_MAX,
                              "--order similarity needs the whole matrix in one place; the distributed bake "
                              "takes none or spatial");
    return RADM_OK;
}

static radm_result out_of_memory(radm_error *err)
{
    return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "distributed", UINT64_MAX, "out of memory");
}

/* Voxelise (every rank the same patches), then the memory guard on the model's figures. */
static radm_result voxelise(dist_bake *d, radm_error *err)
{
    const radm_bake_options *o = d->o;
    radm_bake_result *b = &d->r->bake;
    double t0 = radm_monotonic_seconds();
    progress(o, &d->g, "voxelise", 0.0);
    radm_patch_options po = {0};
    po.voxel_size = o->voxel_size;
    /* the plan's voxelisation when the caller kept it (o->walk) */
    radm_result rc =
        radm_distributed_agree(o->walk ? radm_patch_walk_build(o->walk, d->scene, o->voxel_size, &b->patches, err)
                                       : radm_patches_build(d->scene, &po, &b->patches, err),
                               err);
    if (rc != RADM_OK) return rc;
    const radm_patch_set *set = &b->patches;
    d->n = set->count;
    d->nc = (set->grey && !o->force_rgb) ? 1 : 3;
    stage_mark(b, "voxelise", t0);
    progress(o, &d->g, "voxelise", 1.0);
    uint32_t m_est = radm_patches_seeing(set);
    uint64_t model_rank = 0, model_root = 0;
    radm_distributed_bytes(d->n, m_est, d->scene->triangle_count, d->nc, d->g.P, o, &model_rank, &model_root);
    rc = guard(&d->g, d->g.rank == 0 ? model_root : model_rank, o, d->info, err);
    b->bytes_needed = d->info->bytes_root;
    b->bytes_available = radm_available_memory() + radm_peak_rss();
    return rc;
}

/* The matrix over the patches that exchange light: their form factors Fs
 * on the grid (F freed), their patches in pp and sub_set. */
static radm_result matrix_patches(dist_bake *d, radm_error *err)
{
    radm_bake_result *b = &d->r->bake;
    const radm_patch_set *set = &b->patches;
    double t0 = radm_monotonic_seconds();
    radm_transfer *tr = &b->transfer;
    tr->n = d->n;
    tr->channels = d->nc;
    tr->bounces = d->o->bounces ? d->o->bounces : RADM_BOUNCES_INFINITE;
    tr->irradiance = 1;
    tr->index = malloc(sizeof(uint32_t) * (d->n + 1));
    radm_result rc = radm_distributed_agree(tr->index ? RADM_OK : out_of_memory(err), err);
    if (rc != RADM_OK) return rc;
    const uint32_t m = d->m = tr->m = select_patches(&d->g, &d->F, set, tr->index);
    rc = radm_distributed_agree(dmat_alloc(&d->g, m, &d->Fs, err), err);
    if (rc != RADM_OK) return rc;
    redistribute(&d->g, &d->F, tr->index, m, &d->Fs);
    dmat_free(&d->F);
    d->pp = malloc(sizeof *d->pp * (m + 1));
    d->sub_set = *set;
    d->sub_set.patches = malloc(sizeof(radm_bake_patch) * (m + 1));
    d->sub_set.count = m;
    rc = radm_distributed_agree(d->pp && d->sub_set.patches ? RADM_OK : out_of_memory(err), err);
    if (rc != RADM_OK) return rc;
    for (uint32_t a = 0; a < m; a++) {
        d->pp[a] = &set->patches[tr->index[a]];
        d->sub_set.patches[a] = set->patches[tr->index[a]];
    }
    stage_mark(b, "redistribute", t0);
    return RADM_OK;
}

/* Analysis first: a series that does not converge is refused before its
 * O(m^3) work. */
static radm_result analyse(dist_bake *d, radm_error *err)
{
    radm_bake_result *b = &d->r->bake;
    radm_transfer *tr = &b->transfer;
    if (d->m == 0 || (d->o->no_analysis && tr->bounces != RADM_BOUNCES_INFINITE)) return RADM_OK;
    double t0 = radm_monotonic_seconds();
    progress(d->o, &d->g, "analysis", 0.0);
    dist_mul dm = {&d->g, &d->Fs, NULL, NULL};
    radm_result rc = radm_transfer_analyse_by(&d->sub_set, d->nc, tr->bounces, dist_matvec, &dm, tr->channel_radius,
                                              &tr->spectral_radius, &tr->truncation, &tr->truncation_estimated,
                                              &tr->truncation_uniform_d, err);
    rc = radm_distributed_agree(rc, err);
    if (rc != RADM_OK) return rc;
    stage_mark(b, "analysis", t0);
    progress(d->o, &d->g, "analysis", 1.0);
    return RADM_OK;
}

/* The storage order (every rank the same), each rank's slab of it. */
static radm_result storage_order(dist_bake *d, radm_error *err)
{
    const grid *g = &d->g;
    const uint32_t m = d->m;
    const uint32_t *index = d->r->bake.transfer.index;
    double t0 = radm_monotonic_seconds();
    slabs *sl = &d->sl;
    d->perm_sub = malloc(sizeof(uint32_t) * (m + 1));
    d->pos = malloc(sizeof(uint32_t) * (m + 1));
    sl->g = g;
    sl->m = m;
    sl->n = d->n;
    sl->r0 = slab_row(m, g->rank, g->P);
    sl->r1 = slab_row(m, g->rank + 1, g->P);
    sl->channels = d->nc;
    sl->index = index;
    sl->perm = d->perm_sub;
    for (int c = 0; c < d->nc; c++) sl->rows[c] = malloc(sizeof(float) * ((size_t)(sl->r1 - sl->r0) * m + 1));
    radm_result rc = RADM_OK;
    if (!d->perm_sub || !d->pos || !sl->rows[d->nc - 1])
        rc = radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "distributed", UINT64_MAX,
                            "out of memory for this rank's %u of %u rows", sl->r1 - sl->r0, m);
    if (rc == RADM_OK && m > 0)
        rc =
            radm_pipeline_order(&d->r->bake.patches, index, m, d->opts->order, NULL, (uint32_t)d->nc, d->perm_sub, err);
    rc = radm_distributed_agree(rc, err);
    if (rc != RADM_OK) return rc;
    for (uint32_t s2 = 0; s2 < m; s2++) d->pos[d->perm_sub[s2]] = s2;
    d->r->seconds_order = radm_monotonic_seconds() - t0;
    return RADM_OK;
}

/* The emitter columns' room on rank 0. */
static radm_result emitter_room(dist_bake *d, radm_error *err)
{
    radm_bake_result *b = &d->r->bake;
    const uint32_t m = d->m;
    radm_result rc = RADM_OK;
    d->ecol = malloc(sizeof(uint32_t) * (m + 1));
    const radm_feed feed = d->opts->feed ? d->opts->feed : RADM_FEED_DIRECT;
    if (d->ecol && feed == RADM_FEED_DIRECT && b->patches.has_emission)
        for (uint32_t a = 0; a < m; a++)
            if (radm_bake_patch_emits(d->pp[a])) d->ecol[d->k++] = a;
    if (d->g.rank == 0 && d->k) {
        b->emitter_ff = malloc(sizeof(float) * (size_t)d->k * m);
        b->emitter_count = d->k;
        if (!b->emitter_ff)
            rc = radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "distributed", UINT64_MAX,
                                "out of memory for %u emitter columns on rank 0", d->k);
    }
    if (!d->ecol) rc = out_of_memory(err);
    return radm_distributed_agree(rc, err);
}

/* The transfer on the grid, each channel moved to the slabs when done; then
 * the emitter columns to rank 0 and Fs gone. */
static radm_result transfer_to_slabs(dist_bake *d, radm_error *err)
{
    const radm_bake_options *o = d->o;
    radm_bake_result *b = &d->r->bake;
    const radm_transfer *tr = &b->transfer;
    const int nc = d->nc;
    double t0 = radm_monotonic_seconds();
    double moved = 0;
    progress(o, &d->g, "transfer", 0.0);
    for (int c = 0; c < nc && d->m > 0; c++) {
        radm_result rc = tr->bounces == RADM_BOUNCES_INFINITE
                             ? channel_inf(&d->g, &d->Fs, d->pp, nc, c, d->face, &d->G[c], err)
                             : channel_series(&d->g, &d->Fs, d->pp, nc, c, tr->bounces, d->face, &d->G[c], err);
        if (rc != RADM_OK) return rc;
        double tm = radm_monotonic_seconds();
        to_slabs(&d->g, &d->G[c], d->pos, d->sl.rows[c]);
        dmat_free(&d->G[c]);
        moved += radm_monotonic_seconds() - tm;
        progress(o, &d->g, "transfer", (c + 1.0) / nc);
    }
    stage_mark(b, "transfer", t0 + moved);
    progress(o, &d->g, "transfer", 1.0);
    t0 = radm_monotonic_seconds() - moved;
    if (d->m > 0 && d->k) gather_cols(&d->g, &d->Fs, d->ecol, d->k, b->emitter_ff);
    free(d->ecol);
    d->ecol = NULL;
    dmat_free(&d->Fs);
    d->info->seconds_gather = radm_monotonic_seconds() - t0;
    stage_mark(b, "slabs", t0);
    return RADM_OK;
}

/* *out: radm_pipeline_emitter_irradiance from rank 0's emitter columns, on
 * every rank (the other ranks add zeros: the sum is rank 0's floats). */
static radm_result emitter_light(dist_bake *d, float **out, radm_error *err)
{
    radm_bake_result *b = &d->r->bake;
    const uint32_t m = d->m;
    float *e = NULL;
    radm_result rc = RADM_OK;
    if (d->g.rank == 0)
        rc = radm_pipeline_emitter_irradiance(&b->patches, b->transfer.index, m, NULL, 0, b->emitter_ff, &e, err);
    double *v = calloc((size_t)m * 3 + 1, sizeof *v);
    if (rc == RADM_OK && !v) rc = out_of_memory(err);
    if ((rc = radm_distributed_agree(rc, err)) != RADM_OK) {
        free(e);
        free(v);
        return rc;
    }
    if (e)
        for (size_t i = 0; i < (size_t)m * 3; i++) v[i] = e[i];
    cb_sum(&d->g, v, (int)(3 * m));
    if (!e) e = malloc(sizeof(float) * ((size_t)m * 3 + 1));
    if (e)
        for (size_t i = 0; i < (size_t)m * 3; i++) e[i] = (float)v[i];
    free(v);
    if ((rc = radm_distributed_agree(e ? RADM_OK : out_of_memory(err), err)) != RADM_OK) {
        free(e);
        return rc;
    }
    *out = e;
    return RADM_OK;
}

/* Compression where the rows live. */
static radm_result compress_slabs(dist_bake *d, radm_error *err)
{
    radm_pipeline_result *r = d->r;
    if (d->m == 0) return RADM_OK;
    progress(d->o, &d->g, "compress", 0.0);
    radm_compress_dist cd = {d->sl.r0,       d->sl.r1,   (const float *const *)d->sl.rows,
                             d->g.rank == 0, &d->g,      cb_agree,
                             cb_sum,         cb_sum_u64, cb_max,
                             cb_all,         cb_root};
    radm_compress_options co = d->opts->compress;
    if (!co.threads) co.threads = d->g.threads;
    /* the same sender weights as the single-process bake (every rank computes
     * them), with the emitters' light from rank 0's emitter columns */
    float *w = NULL, *emit = NULL;
    const radm_feed feed = d->opts->feed ? d->opts->feed : RADM_FEED_DIRECT;
    radm_result rc = RADM_OK;
    if (feed == RADM_FEED_DIRECT && d->k) rc = emitter_light(d, &emit, err);
    if (rc == RADM_OK)
        rc = radm_distributed_agree(radm_pipeline_default_sender_weights(
                                        d->scene, &r->bake.patches, r->bake.transfer.index, d->m, emit, &co, &w, err),
                                    err);
    free(emit);
    if (rc == RADM_OK)
        rc = radm_distributed_agree(radm_compress_dist_run(&cd, d->m, (uint32_t)d->nc, d->perm_sub, &co, &r->comp, err),
                                    err);
    free(w);
    r->seconds_compress = r->comp.seconds;
    progress(d->o, &d->g, "compress", 1.0);
    return rc;
}

/* Rank 0 finishes (container, verify); the others serve its products. Then
 * every rank's peak memory to rank 0. */
static radm_result finish_and_serve(dist_bake *d, radm_error *err)
{
    const grid *g = &d->g;
    radm_result rc = RADM_OK;
    if (g->rank == 0) {
        radm_pipeline_matrix mx = {root_apply, &d->sl};
        rc = radm_pipeline_finish_compressed(d->scene, d->opts, d->r, &mx, err);
        int cmd = SERVE_DONE;
        MPI_Bcast(&cmd, 1, MPI_INT, 0, MPI_COMM_WORLD);
    } else {
        serve(&d->sl);
    }
    rc = radm_distributed_agree(rc, err);
    uint64_t peak = radm_peak_rss();
    if (g->rank == 0) d->info->peak_rss = need(calloc((size_t)g->P, sizeof(uint64_t)), "the memory figures");
    MPI_Gather(&peak, 1, MPI_UINT64_T, d->info->peak_rss, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD);
    return rc;
}

radm_result radm_distributed_bake(const radm_scene *scene, const radm_pipeline_options *opts, radm_pipeline_result *r,
                                  radm_distributed_info *info, radm_error *err)
{
    memset(r, 0, sizeof *r);
    memset(info, 0, sizeof *info);
    dist_bake d;
    memset(&d, 0, sizeof d);
    d.scene = scene;
    d.opts = opts;
    d.o = &opts->bake;
    d.r = r;
    d.info = info;
    if (!grid_make(&d.g, d.o, err)) return err->code;
    info->rank = d.g.rank;
    info->ranks = d.g.P;
    info->grid_rows = d.g.pr;
    info->grid_cols = d.g.pc;
    info->threads = d.g.threads;
    radm_result rc = radm_distributed_agree(check_options(opts, err), err);
    if (rc != RADM_OK || (rc = voxelise(&d, err)) != RADM_OK) goto done;

    /* ---- form factors on the tiles ------------------------------------- */
    double t0 = radm_monotonic_seconds();
    progress(d.o, &d.g, "form factors", 0.0);
    double *areas = malloc(sizeof(double) * ((size_t)r->bake.patches.count + 1));
    rc = radm_distributed_agree(areas ? RADM_OK : out_of_memory(err), err);
    if (rc == RADM_OK) rc = form_factors(&d.g, scene, &r->bake.patches, d.o->ff_quality, &d.F, areas, &r->bake.ff, err);
    /* the transfer weighs reciprocity by the surfaces' areas (A F symmetric) */
    d.face = r->bake.patches.voxel_size * r->bake.patches.voxel_size;
    for (uint32_t i = 0; rc == RADM_OK && i < r->bake.patches.count; i++)
        r->bake.patches.patches[i].area = (float)(areas[i] * d.face);
    free(areas);
    if (rc != RADM_OK) goto done;
    stage_mark(&r->bake, "form factors", t0);
    progress(d.o, &d.g, "form factors", 1.0);

    if ((rc = matrix_patches(&d, err)) != RADM_OK || (rc = analyse(&d, err)) != RADM_OK) goto done;
    if ((rc = storage_order(&d, err)) != RADM_OK || (rc = emitter_room(&d, err)) != RADM_OK) goto done;
    if ((rc = transfer_to_slabs(&d, err)) != RADM_OK || (rc = compress_slabs(&d, err)) != RADM_OK) goto done;
    rc = finish_and_serve(&d, err);
done:
    dist_bake_free(&d);
    return rc;
}
