/* Form factors against analytic answers, reciprocity, row sums, determinism. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "radm/formfactor.h"
#include "radm/patches.h"
#include "scenes.h"

#define PI 3.14159265358979323846

/* Builds patches at voxel size h and the finished F. */
static float *make_F(const radm_scene *s, double h, radm_patch_set *ps, radm_ff_stats *st, int threads,
                     int novis)
{
    radm_patch_options po = {0};
    po.voxel_size = h;
    radm_error err = {0};
    if (radm_patches_build(s, &po, ps, &err) != RADM_OK) return NULL;
    radm_ff_options fo = {0};
    fo.no_visibility = novis;
    radm_ff_context *ctx = NULL;
    if (radm_ff_context_create(s, ps, &fo, &ctx, &err) != RADM_OK) return NULL;
    float *F = malloc(sizeof(float) * (ps->count ? (size_t)ps->count * ps->count : 1));
    radm_formfactor_compute(ctx, threads, F, st, NULL, NULL, &err);
    radm_ff_context_destroy(ctx);
    return F;
}

/* Area-weighted F from the patches with axis code a0 to those with a1. */
static double group_ff(const radm_patch_set *ps, const float *F, int a0, int a1)
{
    double num = 0, den = 0;
    for (uint32_t i = 0; i < ps->count; i++) {
        if (ps->patches[i].axis != a0) continue;
        den += ps->patches[i].area;
        for (uint32_t j = 0; j < ps->count; j++)
            if (ps->patches[j].axis == a1) num += ps->patches[i].area * (double)F[(size_t)i * ps->count + j];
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
    double corner = (A / sqrt(1 + A * A) * atan(B / sqrt(1 + A * A)) + B / sqrt(1 + B * B) * atan(A / sqrt(1 + B * B))) / (2 * PI);
    CHECK_REL(radm_ff_point_polygon(x, n, (const double (*)[3])sq, 4), 4 * corner, 1e-12);
    /* Behind the polygon: nothing. */
    double x2[3] = {0, 0, 2};
    CHECK_EQ_INT(radm_ff_point_polygon(x2, n, (const double (*)[3])sq, 4) == 0.0, 1);
    /* A huge polygon covering the hemisphere: ~1. */
    double big[4][3] = {{-1e6, -1e6, 1}, {-1e6, 1e6, 1}, {1e6, 1e6, 1}, {1e6, -1e6, 1}};
    CHECK_NEAR(radm_ff_point_polygon(x, n, (const double (*)[3])big, 4), 1.0, 1e-5);
    /* A polygon straddling the receiver's plane gets clipped: the half above
     * a tilted receiver... a vertical square through the point sees half. */
    double n2[3] = {1, 0, 0};
    double half = radm_ff_point_polygon(x, n2, (const double (*)[3])big, 4);
    CHECK_NEAR(half, 0.5, 1e-5);
}

static void test_parallel_squares(void)
{
    const double w = 1.0;
    const double ds[] = {0.25, 0.5, 1.0, 2.0, 5.0};
    for (size_t k = 0; k < sizeof ds / sizeof ds[0]; k++) {
        double d = ds[k];
        radm_scene *s = ts_new();
        uint32_t m = ts_material(s, 0.5f, 0.5f, 0.5f, 0, 0, 0, 0);
        double up[3] = {0.5, 0.5, 100}, down[3] = {0.5, 0.5, -100};
        double a[4][3] = {{0, 0, 0}, {w, 0, 0}, {w, w, 0}, {0, w, 0}};
        double b[4][3] = {{0, 0, d}, {w, 0, d}, {w, w, d}, {0, w, d}};
        ts_quad(s, a[0], a[1], a[2], a[3], m, up);
        ts_quad(s, b[0], b[1], b[2], b[3], m, down);
        radm_patch_set ps;
        radm_ff_stats st;
        float *F = make_F(s, w / 6.0, &ps, &st, 2, 0);
        CHECK(F != NULL);
        if (F) {
            double got = group_ff(&ps, F, 4, 5), want = analytic_parallel(w, d);
            fprintf(stderr, "  parallel d/w=%.2f: F=%.6f analytic %.6f rel %.2e\n", d / w, got, want,
                    fabs(got - want) / want);
            CHECK_REL(got, want, 5e-3);
        }
        free(F);
        radm_patches_free(&ps);
        ts_free(s);
    }
}

static void test_perpendicular_shared_edge(void)
{
    radm_scene *s = ts_new();
    uint32_t m = ts_material(s, 0.5f, 0.5f, 0.5f, 0, 0, 0, 0);
    double in[3] = {0.5, 0.5, 0.5};
    double fl[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 0, 1}, {0, 0, 1}};
    double wl[4][3] = {{0, 0, 0}, {0, 1, 0}, {0, 1, 1}, {0, 0, 1}};
    ts_quad(s, fl[0], fl[1], fl[2], fl[3], m, in);
    ts_quad(s, wl[0], wl[1], wl[2], wl[3], m, in);
    radm_patch_set ps;
    radm_ff_stats st;
    float *F = make_F(s, 1.0 / 6.0, &ps, &st, 2, 0);
    CHECK(F != NULL);
    if (F) {
        double got = group_ff(&ps, F, 2, 0), want = analytic_perpendicular(1, 1, 1);
        fprintf(stderr, "  perpendicular: F=%.6f analytic %.6f rel %.2e\n", got, want, fabs(got - want) / want);
        CHECK_NEAR(want, 0.20004, 1e-4);
        CHECK_REL(got, want, 1e-2);
        /* And the other direction (equal areas): the same. */
        CHECK_REL(group_ff(&ps, F, 0, 2), want, 1e-2);
    }
    free(F);
    radm_patches_free(&ps);
    ts_free(s);
}

static void test_coplanar_zero(void)
{
    radm_scene *s = ts_new();
    uint32_t m = ts_material(s, 0.5f, 0.5f, 0.5f, 0, 0, 0, 0);
    double up[3] = {0.5, 0.5, 10};
    double a[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    double b[4][3] = {{1, 0, 0}, {2, 0, 0}, {2, 1, 0}, {1, 1, 0}};
    ts_quad(s, a[0], a[1], a[2], a[3], m, up);
    ts_quad(s, b[0], b[1], b[2], b[3], m, up);
    radm_patch_set ps;
    radm_ff_stats st;
    float *F = make_F(s, 0.25, &ps, &st, 2, 0);
    CHECK(F != NULL);
    for (size_t k = 0; F && k < (size_t)ps.count * ps.count; k++)
        if (F[k] != 0.0f) {
            CHECK_MSG(0, "coplanar F[%zu] = %g, want exactly 0", k, (double)F[k]);
            break;
        }
    CHECK(ps.count > 8);
    free(F);
    radm_patches_free(&ps);
    ts_free(s);
}

static void test_closed_box_rowsum(void)
{
    radm_scene *s = ts_new();
    uint32_t m = ts_material(s, 0.5f, 0.5f, 0.5f, 0, 0, 0, 0);
    double mn[3] = {0, 0, 0}, mx[3] = {1, 0.8, 1.2};
    ts_box(s, mn, mx, m, 1);
    radm_patch_set ps;
    radm_ff_stats st;
    float *F = make_F(s, 0.1, &ps, &st, 2, 0);
    CHECK(F != NULL);
    if (F) {
        /* The patch nearest the middle of the floor. */
        float c[3] = {0.5f, 0.0f, 0.6f}, n[3] = {0, 1, 0};
        int32_t i = radm_patches_lookup(&ps, c, n);
        CHECK(i >= 0);
        if (i >= 0) {
            double sum = 0;
            for (uint32_t j = 0; j < ps.count; j++) sum += F[(size_t)i * ps.count + j];
            CHECK_NEAR(sum, 1.0, 0.01);
        }
        fprintf(stderr, "  closed box N=%u row sums min %.5f mean %.5f max %.5f (clamped %u)\n", ps.count,
                st.rowsum_min, st.rowsum_mean, st.rowsum_max, st.rows_clamped);
        CHECK_NEAR(st.rowsum_mean, 1.0, 0.01);
        CHECK(st.rowsum_min > 0.95);
        for (uint32_t r = 0; r < ps.count; r++) {
            double sum = 0;
            for (uint32_t j = 0; j < ps.count; j++) sum += F[(size_t)r * ps.count + j];
            if (!(sum <= 1.0 + 1e-5)) {
                CHECK_MSG(0, "row %u sums to %.9g > 1 after the clamp", r, sum);
                break;
            }
        }
    }
    free(F);
    radm_patches_free(&ps);
    ts_free(s);
}

static void test_symmetry_and_threads(void)
{
    radm_scene *s = ts_cornell(1e-3);
    radm_patch_set ps, ps2;
    radm_ff_stats st, st2;
    float *F1 = make_F(s, 0.06, &ps, &st, 1, 0);
    float *F2 = make_F(s, 0.06, &ps2, &st2, 2, 0);
    CHECK(F1 && F2);
    if (F1 && F2) {
        uint32_t n = ps.count;
        CHECK_EQ_INT(ps.count, ps2.count);
        CHECK(memcmp(F1, F2, sizeof(float) * n * n) == 0);
        uint32_t bad = 0, checked = 0;
        double worst = 0;
        for (uint32_t i = 0; i < n; i++)
            for (uint32_t j = i + 1; j < n; j++) {
                float ai = ps.patches[i].area, aj = ps.patches[j].area;
                float fij = F1[(size_t)i * n + j], fji = F1[(size_t)j * n + i];
                if (ai == aj) {
                    checked++;
                    if (fij != fji) bad++;
                } else {
                    double kij = (double)ai * fij, kji = (double)aj * fji, mxk = fmax(kij, kji);
                    if (mxk > 0 && fabs(kij - kji) / mxk > worst) worst = fabs(kij - kji) / mxk;
                }
                if (!isfinite(fij) || fij < 0) bad++;
            }
        fprintf(stderr, "  cornell N=%u: %u equal-area pairs exactly symmetric, reciprocity worst %.2e, "
                "raw asymmetry %.2e, rays %llu\n", n, checked, worst, st.max_asymmetry,
                (unsigned long long)st.rays);
        CHECK_EQ_INT(bad, 0);
        CHECK(checked > 1000);
        CHECK(worst < 1e-5);
    }
    free(F1);
    free(F2);
    radm_patches_free(&ps);
    radm_patches_free(&ps2);
    ts_free(s);
}

RADM_TESTS(test_point_polygon_exact, test_parallel_squares, test_perpendicular_shared_edge,
           test_coplanar_zero, test_closed_box_rowsum, test_symmetry_and_threads)
