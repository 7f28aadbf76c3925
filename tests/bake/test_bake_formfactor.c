/* Form factors against analytic answers, reciprocity, row sums, determinism. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "radm/formfactor.h"
#include "radm/patches.h"
#include "scenes.h"

#define PI 3.14159265358979323846

/* A voxel model by hand: a grid of X x Y x Z unit voxels (voxel size 1 m,
 * origin 0), the occupied voxels given, and every face between an occupied
 * voxel and an empty one a patch (all empty voxels reachable). What the form
 * factors see is then exactly these faces, so analytic answers for squares
 * apply to them directly. */
typedef struct synth {
    radm_patch_set ps;
    uint8_t *occ;
} synth;

static void synth_init(synth *y, uint32_t X, uint32_t Y, uint32_t Z)
{
    memset(y, 0, sizeof *y);
    y->ps.dims[0] = X, y->ps.dims[1] = Y, y->ps.dims[2] = Z;
    y->ps.voxel_size = 1.0;
    y->occ = calloc((size_t)X * Y * Z, 1);
}

static void synth_fill(synth *y, int i0, int j0, int k0, int i1, int j1, int k1)
{
    for (int k = k0; k <= k1; k++)
        for (int j = j0; j <= j1; j++)
            for (int i = i0; i <= i1; i++)
                y->occ[(size_t)i + y->ps.dims[0] * ((size_t)j + (size_t)y->ps.dims[1] * k)] = 1;
}

static int synth_occ(const synth *y, int64_t i, int64_t j, int64_t k)
{
    const uint32_t *d = y->ps.dims;
    if (i < 0 || j < 0 || k < 0 || i >= d[0] || j >= d[1] || k >= d[2]) return 0;
    return y->occ[(size_t)i + d[0] * ((size_t)j + (size_t)d[1] * k)];
}

static void synth_finish(synth *y)
{
    static const int dir[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    const uint32_t *d = y->ps.dims;
    size_t nv = (size_t)d[0] * d[1] * d[2];
    y->ps.occupancy = calloc((nv + 63) / 64, sizeof(uint64_t));
    y->ps.patches = calloc(6 * nv, sizeof(radm_bake_patch));
    for (size_t l = 0; l < nv; l++) {
        if (!y->occ[l]) continue;
        y->ps.occupancy[l >> 6] |= (uint64_t)1 << (l & 63);
        int v[3] = {(int)(l % d[0]), (int)((l / d[0]) % d[1]), (int)(l / ((size_t)d[0] * d[1]))};
        for (int a = 0; a < 6; a++) {
            if (synth_occ(y, v[0] + dir[a][0], v[1] + dir[a][1], v[2] + dir[a][2])) continue;
            radm_bake_patch *p = &y->ps.patches[y->ps.count++];
            for (int c = 0; c < 3; c++) {
                p->voxel[c] = v[c];
                p->albedo[c] = 0.5f;
                p->normal[c] = (float)dir[a][c];
                p->point[c] = (float)(v[c] + 0.5 + 0.5 * dir[a][c]);
            }
            p->axis = (uint8_t)a;
            p->area = 1.0f;
            p->coverage = 1.0f;
        }
    }
}

static void synth_free(synth *y)
{
    radm_patches_free(&y->ps);
    free(y->occ);
}

static float *synth_F(const synth *y, radm_ff_stats *st, int threads, int novis)
{
    radm_ff_options fo = {0};
    fo.no_visibility = novis;
    radm_ff_context *ctx = NULL;
    radm_error err = {0};
    if (radm_ff_context_create(NULL, &y->ps, &fo, &ctx, &err) != RADM_OK) return NULL;
    float *F = malloc(sizeof(float) * (y->ps.count ? (size_t)y->ps.count * y->ps.count : 1));
    radm_formfactor_compute(ctx, threads, F, st, NULL, NULL, &err);
    radm_ff_context_destroy(ctx);
    return F;
}

/* F from the group of faces (axis a0, plane coordinate c0) to the group
 * (a1, c1), per unit area of the first. */
static double group_ff(const radm_patch_set *ps, const float *F, int a0, int c0, int a1, int c1)
{
    double num = 0, den = 0;
    for (uint32_t i = 0; i < ps->count; i++) {
        const radm_bake_patch *p = &ps->patches[i];
        if (p->axis != a0 || (int)floorf(p->point[a0 / 2] + 0.5f) != c0) continue;
        den += 1;
        for (uint32_t j = 0; j < ps->count; j++) {
            const radm_bake_patch *q = &ps->patches[j];
            if (q->axis == a1 && (int)floorf(q->point[a1 / 2] + 0.5f) == c1) num += F[(size_t)i * ps->count + j];
        }
    }
    return den > 0 ? num / den : 0;
}

/* Identical parallel coaxial squares side w at distance d (Howell C-11). */
static double analytic_parallel(double w, double d)
{
    double X = w / d, Y = w / d;
    double a = log(sqrt((1 + X * X) * (1 + Y * Y) / (1 + X * X + Y * Y)));
    double b = X * sqrt(1 + Y * Y) * atan(X / sqrt(1 + Y * Y)) + Y * sqrt(1 + X * X) * atan(Y / sqrt(1 + X * X));
    return 2.0 / (PI * X * Y) * (a + b - X * atan(X) - Y * atan(Y));
}

/* Perpendicular rectangles sharing an edge of length l, other sides h, w (Howell C-14). */
static double analytic_perpendicular(double l, double h, double w)
{
    double H = h / l, W = w / l, S = H * H + W * W;
    double t = W * atan(1 / W) + H * atan(1 / H) - sqrt(S) * atan(1 / sqrt(S));
    double l1 = log((1 + W * W) * (1 + H * H) / (1 + S));
    double l2 = W * W * log(W * W * (1 + S) / ((1 + W * W) * S));
    double l3 = H * H * log(H * H * (1 + S) / ((1 + H * H) * S));
    return (t + 0.25 * (l1 + l2 + l3)) / (PI * W);
}

static void test_point_polygon_exact(void)
{
    /* Differential area below the centre of a square, facing it: 4 x the corner formula. */
    double sq[4][3] = {{-1, -1, 1}, {-1, 1, 1}, {1, 1, 1}, {1, -1, 1}}; /* ccw seen from below (normal -z) */
    double x[3] = {0, 0, 0}, n[3] = {0, 0, 1};
    double A = 1.0, B = 1.0; /* half sides over distance */
    double corner =
        (A / sqrt(1 + A * A) * atan(B / sqrt(1 + A * A)) + B / sqrt(1 + B * B) * atan(A / sqrt(1 + B * B))) / (2 * PI);
    CHECK_REL(radm_ff_point_polygon(x, n, (const double(*)[3])sq, 4), 4 * corner, 1e-12);
    /* Behind the polygon: nothing. */
    double x2[3] = {0, 0, 2};
    CHECK_EQ_INT(radm_ff_point_polygon(x2, n, (const double(*)[3])sq, 4) == 0.0, 1);
    /* A huge polygon covering the hemisphere: ~1. */
    double big[4][3] = {{-1e6, -1e6, 1}, {-1e6, 1e6, 1}, {1e6, 1e6, 1}, {1e6, -1e6, 1}};
    CHECK_NEAR(radm_ff_point_polygon(x, n, (const double(*)[3])big, 4), 1.0, 1e-5);
    /* A polygon straddling the receiver's plane gets clipped: the half above
     * a tilted receiver... a vertical square through the point sees half. */
    double n2[3] = {1, 0, 0};
    double half = radm_ff_point_polygon(x, n2, (const double(*)[3])big, 4);
    CHECK_NEAR(half, 0.5, 1e-5);
}

/* Two 6 x 6 voxel slabs facing each other d voxels apart: their facing
 * faces are parallel 6 x 6 squares, F of Howell C-11 (w = 6, distance d). */
static void test_parallel_squares(void)
{
    const int ds[] = {1, 2, 3, 6, 12};
    for (size_t k = 0; k < sizeof ds / sizeof ds[0]; k++) {
        int d = ds[k];
        synth y;
        synth_init(&y, 8, 8, (uint32_t)(d + 4));
        synth_fill(&y, 1, 1, 1, 6, 6, 1);
        synth_fill(&y, 1, 1, d + 2, 6, 6, d + 2);
        synth_finish(&y);
        radm_ff_stats st;
        float *F = synth_F(&y, &st, 2, 0);
        CHECK(F != NULL);
        if (F) {
            /* +z faces of the lower slab lie on z = 2, -z faces of the upper on z = d + 2 */
            double got = group_ff(&y.ps, F, 4, 2, 5, d + 2), want = analytic_parallel(6, d);
            double raw = st.raw_rowsum_max;
            fprintf(stderr, "  parallel 6x6 at %d: F=%.6f analytic %.6f rel %.2e (raw rows max %.4f)\n", d, got, want,
                    fabs(got - want) / want, raw);
            CHECK_REL(got, want, 5e-3);
        }
        free(F);
        synth_free(&y);
    }
}

/* A 5 x 5 floor and a 5 x 5 wall meeting along an edge (Howell C-14), and
 * the other direction. */
static void test_perpendicular_shared_edge(void)
{
    synth y;
    synth_init(&y, 8, 8, 8);
    synth_fill(&y, 1, 1, 1, 6, 1, 5); /* floor slab y = 1; its +y faces on y = 2, x 2..6 past the wall */
    synth_fill(&y, 1, 2, 1, 1, 6, 5); /* wall slab x = 1; its +x faces on x = 2 */
    synth_finish(&y);
    radm_ff_stats st;
    float *F = synth_F(&y, &st, 2, 0);
    CHECK(F != NULL);
    if (F) {
        /* floor faces x 2..6 (5), z 1..5 (5); wall faces y 2..6 (5), z 1..5 (5) */
        double got = group_ff(&y.ps, F, 2, 2, 0, 2), want = analytic_perpendicular(5, 5, 5);
        fprintf(stderr, "  perpendicular 5x5: F=%.6f analytic %.6f rel %.2e\n", got, want, fabs(got - want) / want);
        CHECK_NEAR(analytic_perpendicular(1, 1, 1), 0.20004, 1e-4);
        CHECK_REL(got, want, 5e-3);
        CHECK_REL(group_ff(&y.ps, F, 0, 2, 2, 2), want, 5e-3);
    }
    free(F);
    synth_free(&y);
}

/* Faces in one plane see nothing of each other: exactly 0. */
static void test_coplanar_zero(void)
{
    synth y;
    synth_init(&y, 10, 3, 10);
    synth_fill(&y, 1, 1, 1, 8, 1, 8);
    synth_finish(&y);
    radm_ff_stats st;
    float *F = synth_F(&y, &st, 2, 0);
    CHECK(F != NULL);
    uint32_t up = 0;
    for (uint32_t i = 0; F && i < y.ps.count; i++) {
        if (y.ps.patches[i].axis != 2) continue;
        up++;
        for (uint32_t j = 0; j < y.ps.count; j++)
            if (y.ps.patches[j].axis == 2 && F[(size_t)i * y.ps.count + j] != 0.0f) {
                CHECK_MSG(0, "coplanar F(%u, %u) = %g, want exactly 0", i, j, (double)F[(size_t)i * y.ps.count + j]);
                i = y.ps.count;
                break;
            }
    }
    CHECK_EQ_INT(up, 64);
    free(F);
    synth_free(&y);
}

/* A closed room (10 x 8 x 12 voxels inside, a block standing in it): every
 * inward face sees only other faces, so its row sums to 1; the quadrature's
 * own rows are within half a percent of it; balancing makes them 1 and F
 * stays symmetric. */
static void test_closed_box_rowsum(void)
{
    synth y;
    synth_init(&y, 14, 12, 16);
    synth_fill(&y, 1, 1, 1, 12, 10, 14);
    /* hollow it out, then a block on the floor */
    for (int k = 2; k <= 13; k++)
        for (int j = 2; j <= 9; j++)
            for (int i = 2; i <= 11; i++) y.occ[(size_t)i + 14 * ((size_t)j + 12 * (size_t)k)] = 0;
    synth_fill(&y, 4, 2, 4, 6, 4, 7);
    /* the shell's outside and the block's inside are not "reachable": keep
     * only faces onto the room (each face's empty neighbour inside it) */
    synth_finish(&y);
    uint32_t keep = 0;
    for (uint32_t i = 0; i < y.ps.count; i++) {
        const radm_bake_patch *p = &y.ps.patches[i];
        double c[3] = {p->point[0] + 0.01 * p->normal[0], p->point[1] + 0.01 * p->normal[1],
                       p->point[2] + 0.01 * p->normal[2]};
        if (c[0] > 2 && c[0] < 12 && c[1] > 2 && c[1] < 10 && c[2] > 2 && c[2] < 14) y.ps.patches[keep++] = *p;
    }
    y.ps.count = keep;
    radm_ff_stats st;
    float *F = synth_F(&y, &st, 2, 0);
    CHECK(F != NULL);
    if (F) {
        fprintf(stderr,
                "  closed room N=%u: raw rows %.5f..%.5f (mean %.5f), after balancing %.6f..%.6f, coverage %.4f\n",
                y.ps.count, st.raw_rowsum_min, st.raw_rowsum_max, st.raw_rowsum_mean, st.rowsum_min, st.rowsum_max,
                st.coverage_mean);
        CHECK_NEAR(st.coverage_mean, 1.0, 0);
        CHECK(st.raw_rowsum_min > 0.98);
        CHECK(st.raw_rowsum_max < 1.02);
        CHECK(st.rowsum_min > 0.999 && st.rowsum_max < 1.0 + 1e-4);
        uint32_t asym = 0;
        for (uint32_t i = 0; i < y.ps.count; i++)
            for (uint32_t j = i + 1; j < y.ps.count; j++)
                asym += F[(size_t)i * y.ps.count + j] != F[(size_t)j * y.ps.count + i];
        CHECK_EQ_INT(asym, 0);
    }
    free(F);
    synth_free(&y);
}

/* An open box (no lid) under the sky: coverage is the part of each face's
 * hemisphere the walls fill; rows sum to it. The floor's centre face sees
 * the opening as a 10 x 12 rectangle 8 voxels up: its sky share is the
 * analytic point-to-rectangle form factor (Lambert, at the face centre; the
 * face's own size changes it by under half a percent here). */
static void test_open_box_coverage(void)
{
    synth y;
    synth_init(&y, 14, 12, 16);
    synth_fill(&y, 1, 1, 1, 12, 9, 14);
    for (int k = 2; k <= 13; k++)
        for (int j = 2; j <= 9; j++)
            for (int i = 2; i <= 11; i++) y.occ[(size_t)i + 14 * ((size_t)j + 12 * (size_t)k)] = 0;
    synth_finish(&y);
    radm_ff_stats st;
    float *F = synth_F(&y, &st, 2, 0);
    CHECK(F != NULL);
    if (F) {
        /* the floor face at voxel (6, 1, 7), +y: the centre of the floor */
        for (uint32_t i = 0; i < y.ps.count; i++) {
            const radm_bake_patch *p = &y.ps.patches[i];
            if (p->axis != 2 || p->voxel[0] != 6 || p->voxel[1] != 1 || p->voxel[2] != 7) continue;
            double sum = 0;
            for (uint32_t j = 0; j < y.ps.count; j++) sum += F[(size_t)i * y.ps.count + j];
            double x[3] = {7, 2, 8}, n[3] = {0, 1, 0};
            double sky[4][3] = {{2, 10, 2}, {12, 10, 2}, {12, 10, 14}, {2, 10, 14}}; /* ccw seen from below */
            double open = radm_ff_point_polygon(x, n, (const double(*)[3])sky, 4);
            fprintf(stderr, "  open box: floor centre row %.4f, 1 - sky %.4f\n", sum, 1 - open);
            CHECK_NEAR(sum, 1 - open, 0.01);
        }
    }
    free(F);
    synth_free(&y);
}

/* The Cornell box's voxel model: F is symmetric (every patch has the same
 * area) and the same bytes with 1 and 2 threads. */
static void test_symmetry_and_threads(void)
{
    radm_scene *s = ts_cornell(1e-3);
    radm_patch_options po = {0};
    po.voxel_size = 0.06;
    radm_patch_set ps;
    radm_error err = {0};
    CHECK_EQ_INT(radm_patches_build(s, &po, &ps, &err), RADM_OK);
    radm_ff_options fo = {0};
    radm_ff_context *ctx = NULL;
    CHECK_EQ_INT(radm_ff_context_create(s, &ps, &fo, &ctx, &err), RADM_OK);
    uint32_t n = ps.count;
    float *F1 = malloc(sizeof(float) * n * n), *F2 = malloc(sizeof(float) * n * n);
    radm_ff_stats st, st2;
    CHECK_EQ_INT(radm_formfactor_compute(ctx, 1, F1, &st, NULL, NULL, &err), RADM_OK);
    CHECK_EQ_INT(radm_formfactor_compute(ctx, 2, F2, &st2, NULL, NULL, &err), RADM_OK);
    CHECK(memcmp(F1, F2, sizeof(float) * n * n) == 0);
    uint32_t bad = 0;
    for (uint32_t i = 0; i < n; i++)
        for (uint32_t j = i + 1; j < n; j++) {
            float fij = F1[(size_t)i * n + j], fji = F1[(size_t)j * n + i];
            if (fij != fji || !isfinite(fij) || fij < 0) bad++;
        }
    /* The rows of radm_formfactor_rows are the raw (unbalanced) F. */
    float *row = malloc(sizeof(float) * n);
    radm_formfactor_rows(ctx, n / 2, n / 2 + 1, row);
    double raw = 0;
    for (uint32_t j = 0; j < n; j++) raw += row[j];
    fprintf(stderr,
            "  cornell N=%u: symmetric, raw rows max %.4f, after balancing max %.4f, raw asymmetry "
            "%.2e, rays %llu\n",
            n, st.raw_rowsum_max, st.rowsum_max, st.max_asymmetry, (unsigned long long)st.rays);
    CHECK_EQ_INT(bad, 0);
    CHECK(n > 1000);
    CHECK(st.rowsum_max <= 1.0 + 1e-4);
    CHECK(st.raw_rowsum_max <= 1.0 + RADM_FF_ROWSUM_TOLERANCE * 3);
    CHECK(raw > 0 && raw <= st.raw_rowsum_max + 1e-6);
    free(row);
    free(F1);
    free(F2);
    radm_ff_context_destroy(ctx);
    radm_patches_free(&ps);
    ts_free(s);
}

RADM_TESTS(test_point_polygon_exact, test_parallel_squares, test_perpendicular_shared_edge, test_coplanar_zero,
           test_closed_box_rowsum, test_open_box_coverage, test_symmetry_and_threads)
