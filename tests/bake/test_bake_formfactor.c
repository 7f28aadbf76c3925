/* Form factors against analytic answers, reciprocity, row sums, determinism. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "radm_formfactor.h"
#include "radm_patches.h"
#include "scenes.h"

#define PI 3.14159265358979323846

/* A scene of quads, its patches at a 1 m voxel and their F. */
typedef struct ffs {
    radm_scene *s;
    radm_patch_set ps;
    float *F;
    double *A; /* the areas reciprocity weighs by, in faces */
    radm_ff_stats st;
} ffs;

static int ffs_make(ffs *f, radm_scene *s, double voxel, uint32_t threads)
{
    memset(f, 0, sizeof *f);
    f->s = s;
    radm_patch_options po = {0};
    po.voxel_size = voxel;
    radm_error err = {0};
    if (radm_patches_build(s, &po, &f->ps, &err) != RADM_OK) return 0;
    radm_ff_context *ctx = NULL;
    if (radm_ff_context_create(s, &f->ps, NULL, &ctx, &err) != RADM_OK) return 0;
    f->F = malloc(sizeof(float) * ((size_t)f->ps.count * f->ps.count + 1));
    f->A = malloc(sizeof(double) * ((size_t)f->ps.count + 1));
    radm_result r = f->F && f->A ? radm_formfactor_compute(ctx, threads, f->F, f->A, &f->st, NULL, NULL, &err)
                                 : RADM_ERROR_OUT_OF_MEMORY;
    radm_ff_context_destroy(ctx);
    return r == RADM_OK;
}

static void ffs_free(ffs *f)
{
    free(f->F);
    free(f->A);
    radm_patches_free(&f->ps);
    ts_free(f->s);
}

/* An axis-aligned w x w square at height y (x, z from lo to lo + w), facing +y or -y. */
static void square_y(radm_scene *s, double lo, double w, double y, int up, uint32_t mat)
{
    double p[4][3] = {{lo, y, lo}, {lo + w, y, lo}, {lo + w, y, lo + w}, {lo, y, lo + w}};
    double toward[3] = {lo + w / 2, y + (up ? 1.0 : -1.0), lo + w / 2};
    ts_quad(s, p[0], p[1], p[2], p[3], mat, toward);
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

/* The raw rows (each patch's own rays) from the patches of axis a0 near
 * plane c0 to those of a1 near c1, weighted by the surface each stands for
 * (its coverage: the edge patches of a square hold a strip of it): the form
 * factor between the two surfaces, per unit area of the first. */
static double group_raw(const ffs *f, int a0, double c0, int a1, double c1)
{
    radm_ff_context *ctx = NULL;
    radm_error err = {0};
    if (radm_ff_context_create(f->s, &f->ps, NULL, &ctx, &err) != RADM_OK) return NAN;
    const uint32_t n = f->ps.count;
    float *row = malloc(sizeof(float) * (n + 1));
    double num = 0, den = 0;
    for (uint32_t i = 0; row && i < n; i++) {
        const radm_bake_patch *p = &f->ps.patches[i];
        if (p->axis != a0 || fabs(p->point[a0 / 2] - c0) > 0.25) continue;
        radm_formfactor_rows(ctx, i, i + 1, row);
        double to = 0;
        for (uint32_t j = 0; j < n; j++) {
            const radm_bake_patch *q = &f->ps.patches[j];
            if (q->axis == a1 && fabs(q->point[a1 / 2] - c1) < 0.25) to += row[j];
        }
        num += p->coverage * to;
        den += p->coverage;
    }
    free(row);
    radm_ff_context_destroy(ctx);
    return den > 0 ? num / den : NAN;
}

/* Two 6 x 6 m squares facing each other d m apart, patches of 0.5 m. For
 * every patch of the lower square whose footprint lies wholly on it, its
 * rays that land on the upper square against the exact form factor from its
 * footprint to that square (the point-to-polygon form factor over 8 x 8
 * Gauss points of the footprint): the estimator, patch by patch, without
 * the edge strips' areas. Summed over the patches, within the rays' noise. */
static void test_parallel_squares(void)
{
    static const double g8[8] = {0.0198550717512319, 0.1016667612931866, 0.2372337950418355, 0.4082826787521751,
                                 0.5917173212478249, 0.7627662049581645, 0.8983332387068134, 0.9801449282487681};
    static const double w8[8] = {0.0506142681451881, 0.1111905172266872, 0.1568533229389436, 0.1813418916891810,
                                 0.1813418916891810, 0.1568533229389436, 0.1111905172266872, 0.0506142681451881};
    const double ds[] = {1, 2, 3, 6, 12};
    for (size_t k = 0; k < sizeof ds / sizeof ds[0]; k++) {
        const double d = ds[k], lo = 0.3, w = 6, y0 = 0.4;
        radm_scene *s = ts_new();
        uint32_t m = ts_material(s, 0.5f, 0.5f, 0.5f, 0, 0, 0, 0);
        square_y(s, lo, w, y0, 1, m);
        square_y(s, lo, w, y0 + d, 0, m);
        ffs f;
        CHECK(ffs_make(&f, s, 0.5, 2));
        radm_ff_context *ctx = NULL;
        radm_error err = {0};
        CHECK(f.F && radm_ff_context_create(f.s, &f.ps, NULL, &ctx, &err) == RADM_OK);
        const uint32_t n = f.ps.count;
        float *row = malloc(sizeof(float) * (n + 1));
        double got = 0, want = 0;
        uint32_t used = 0;
        const double h = f.ps.voxel_size;
        const double top[4][3] = {
            {lo, y0 + d, lo}, {lo + w, y0 + d, lo}, {lo + w, y0 + d, lo + w}, {lo, y0 + d, lo + w}};
        for (uint32_t i = 0; ctx && row && i < n; i++) {
            const radm_bake_patch *p = &f.ps.patches[i];
            const double x0 = f.ps.origin[0] + h * p->voxel[0], z0 = f.ps.origin[2] + h * p->voxel[2];
            if (p->axis != 2 || fabs(p->point[1] - y0) > 0.1 || x0 < lo || z0 < lo || x0 + h > lo + w ||
                z0 + h > lo + w)
                continue;
            radm_formfactor_rows(ctx, i, i + 1, row);
            for (uint32_t j = 0; j < n; j++)
                if (f.ps.patches[j].axis == 3 && fabs(f.ps.patches[j].point[1] - (y0 + d)) < 0.1) got += row[j];
            double e = 0;
            for (int a = 0; a < 8; a++)
                for (int b = 0; b < 8; b++) {
                    const double x[3] = {x0 + h * g8[a], y0, z0 + h * g8[b]}, nx[3] = {0, 1, 0};
                    e += w8[a] * w8[b] * radm_ff_point_polygon(x, nx, top, 4);
                }
            want += e;
            used++;
        }
        if (used) {
            got /= used;
            want /= used;
        }
        /* the footprint integral itself, over the whole square: Howell C-11 */
        double full = 0;
        for (int cx = 0; cx < 12; cx++)
            for (int cz = 0; cz < 12; cz++)
                for (int a = 0; a < 8; a++)
                    for (int b = 0; b < 8; b++) {
                        const double x[3] = {lo + 0.5 * (cx + g8[a]), y0, lo + 0.5 * (cz + g8[b])}, nx[3] = {0, 1, 0};
                        full += w8[a] * w8[b] * radm_ff_point_polygon(x, nx, top, 4) / 144.0;
                    }
        CHECK_REL(full, analytic_parallel(w, d), 1e-4);
        fprintf(stderr, "  parallel 6x6 at %g: %u whole patches, F=%.5f exact %.5f rel %.2e (lost %llu)\n", d, used,
                got, want, fabs(got - want) / want, (unsigned long long)f.st.rays_lost);
        CHECK(used >= 100);
        /* 2048 rays a patch over >= 100 patches: sqrt(F (1 - F) / 204800) <= 0.12% absolute */
        CHECK_NEAR(got, want, 0.004);
        CHECK_EQ_INT((int)f.st.rays_lost, 0);
        free(row);
        radm_ff_context_destroy(ctx);
        ffs_free(&f);
    }
}

/* A 5 x 5 m floor and a 5 x 5 m wall meeting along an edge (Howell C-14),
 * and the other direction. */
static void test_perpendicular_shared_edge(void)
{
    radm_scene *s = ts_new();
    uint32_t m = ts_material(s, 0.5f, 0.5f, 0.5f, 0, 0, 0, 0);
    double fl[4][3] = {{0.4, 0.4, 0.4}, {5.4, 0.4, 0.4}, {5.4, 0.4, 5.4}, {0.4, 0.4, 5.4}};
    double wa[4][3] = {{0.4, 0.4, 0.4}, {0.4, 5.4, 0.4}, {0.4, 5.4, 5.4}, {0.4, 0.4, 5.4}};
    double up[3] = {3, 5, 3}, in[3] = {5, 3, 3};
    ts_quad(s, fl[0], fl[1], fl[2], fl[3], m, up);
    ts_quad(s, wa[0], wa[1], wa[2], wa[3], m, in);
    ffs f;
    CHECK(ffs_make(&f, s, 1.0, 2));
    if (f.F) {
        double got = group_raw(&f, 2, 0.4, 0, 0.4), want = analytic_perpendicular(5, 5, 5);
        double back = group_raw(&f, 0, 0.4, 2, 0.4);
        fprintf(stderr, "  perpendicular 5x5: F=%.5f (back %.5f) analytic %.5f\n", got, back, want);
        CHECK_NEAR(analytic_perpendicular(1, 1, 1), 0.20004, 1e-4);
        CHECK_NEAR(got, want, 0.006);
        CHECK_NEAR(back, want, 0.006);
    }
    ffs_free(&f);
}

/* A plane does not see itself: flat, or tilted so that its voxel model is a
 * staircase of faces at right angles (the old face-to-face quadrature gave
 * neighbouring steps 0.2 of each other): exactly 0 between its patches. */
static void test_plane_sees_nothing_of_itself(void)
{
    for (int tilt = 0; tilt < 2; tilt++) {
        radm_scene *s = ts_new();
        uint32_t m = ts_material(s, 0.5f, 0.5f, 0.5f, 0, 0, 0, 0);
        const double rise = tilt ? 4.0 : 0.0;
        double p[4][3] = {{0.3, 0.35, 0.3}, {6.3, 0.35 + rise, 0.3}, {6.3, 0.35 + rise, 6.3}, {0.3, 0.35, 6.3}};
        double toward[3] = {3.3 - rise, 10, 3.3};
        ts_quad(s, p[0], p[1], p[2], p[3], m, toward);
        ffs f;
        CHECK(ffs_make(&f, s, 1.0, 2));
        uint32_t nonzero = 0, front = 0;
        for (uint32_t i = 0; f.F && i < f.ps.count; i++) {
            if (f.ps.patches[i].normal[1] < 0) continue; /* the side toward +y */
            front++;
            for (uint32_t j = 0; j < f.ps.count; j++)
                if (f.ps.patches[j].normal[1] >= 0 && f.F[(size_t)i * f.ps.count + j] != 0.0f) nonzero++;
        }
        fprintf(stderr, "  plane (tilted %d): %u patches on its upper side, %u nonzero pairs among them\n", tilt, front,
                nonzero);
        CHECK(front >= 36);
        CHECK_EQ_INT((int)nonzero, 0);
        ffs_free(&f);
    }
}

/* A closed room with a block standing in it: every ray meets a surface and
 * lands on a patch (the floor's strip inside a wall's voxel layer included),
 * so each row's coverage is 1; reciprocity moves energy between rows but not
 * in total: the area-weighted mean of the rows stays 1; balancing makes
 * every row 1 and A F stays symmetric. */
static void test_closed_box_rowsum(void)
{
    radm_scene *s = ts_new();
    uint32_t m = ts_material(s, 0.5f, 0.5f, 0.5f, 0, 0, 0, 0);
    double r0[3] = {0.4, 0.4, 0.4}, r1[3] = {10.4, 8.4, 12.4}, b0[3] = {3, 0.4, 3}, b1[3] = {6, 3, 7};
    ts_box(s, r0, r1, m, 1);
    ts_box(s, b0, b1, m, 0);
    s->light_count = 1;
    radm_light light = {0};
    light.type = RADM_LIGHT_POINT;
    light.position[0] = 8, light.position[1] = 6, light.position[2] = 9;
    light.intensity = 1;
    light.color[0] = light.color[1] = light.color[2] = 1;
    s->lights = &light;
    ffs f;
    CHECK(ffs_make(&f, s, 1.0, 2));
    s->lights = NULL;
    s->light_count = 0;
    if (f.F) {
        const uint32_t n = f.ps.count;
        fprintf(stderr,
                "  closed room N=%u: raw rows %.5f..%.5f (mean %.5f), after balancing %.6f..%.6f, coverage %.4f, "
                "lost %llu\n",
                n, f.st.raw_rowsum_min, f.st.raw_rowsum_max, f.st.raw_rowsum_mean, f.st.rowsum_min, f.st.rowsum_max,
                f.st.coverage_mean, (unsigned long long)f.st.rays_lost);
        CHECK_NEAR(f.st.coverage_mean, 1.0, 0);
        CHECK_EQ_INT((int)f.st.rays_lost, 0);
        CHECK(f.st.rowsum_min > 0.999 && f.st.rowsum_max < 1.0 + 1e-4);
        uint32_t asym = 0;
        double wsum = 0, asum = 0;
        for (uint32_t i = 0; i < n; i++) {
            double row = 0;
            for (uint32_t j = 0; j < n; j++) row += f.F[(size_t)i * n + j];
            wsum += f.A[i] * row;
            asum += f.A[i];
            for (uint32_t j = i + 1; j < n; j++) {
                const double x = f.A[i] * f.F[(size_t)i * n + j], y = f.A[j] * f.F[(size_t)j * n + i];
                asym += fabs(x - y) > 1e-6 * fmax(fabs(x), fabs(y)) + 1e-12;
            }
        }
        CHECK_NEAR(wsum / asum, 1.0, 1e-4);
        CHECK_EQ_INT(asym, 0);
    }
    ffs_free(&f);
}

/* An open box (no lid) under the sky: the floor's centre patch sees the
 * opening as a 10 x 12 m rectangle 8 m up; its row sums to 1 minus that
 * sky's form factor (Lambert, at the centre: the patch's own size changes it
 * by under half a percent), within the rays' noise. */
static void test_open_box_coverage(void)
{
    radm_scene *s = ts_new();
    uint32_t m = ts_material(s, 0.5f, 0.5f, 0.5f, 0, 0, 0, 0);
    const double lo = 0.4, X = 10, Z = 12, H = 8;
    double fl[4][3] = {{lo, lo, lo}, {lo + X, lo, lo}, {lo + X, lo, lo + Z}, {lo, lo, lo + Z}};
    double c[3] = {lo + X / 2, lo + H / 2, lo + Z / 2};
    ts_quad(s, fl[0], fl[1], fl[2], fl[3], m, c);
    for (int a = 0; a < 2; a++) /* the walls x = lo, lo + X and z = lo, lo + Z */
        for (int side = 0; side < 2; side++) {
            double p[4][3];
            for (int k = 0; k < 4; k++) {
                double u = (k == 1 || k == 2) ? 1 : 0, v = k >= 2 ? 1 : 0;
                p[k][1] = lo + v * H;
                if (a == 0) {
                    p[k][0] = lo + side * X;
                    p[k][2] = lo + u * Z;
                } else {
                    p[k][2] = lo + side * Z;
                    p[k][0] = lo + u * X;
                }
            }
            ts_quad(s, p[0], p[1], p[2], p[3], m, c);
        }
    ffs f;
    CHECK(ffs_make(&f, s, 1.0, 2));
    int seen = 0;
    for (uint32_t i = 0; f.F && i < f.ps.count; i++) {
        const radm_bake_patch *p = &f.ps.patches[i];
        if (p->axis != 2 || fabs(p->point[0] - (lo + X / 2 + 0.5)) > 0.51 ||
            fabs(p->point[2] - (lo + Z / 2 + 0.5)) > 0.51 || fabs(p->point[1] - lo) > 0.1)
            continue;
        double sum = 0;
        for (uint32_t j = 0; j < f.ps.count; j++) sum += f.F[(size_t)i * f.ps.count + j];
        double x[3] = {p->point[0], lo, p->point[2]}, n[3] = {0, 1, 0};
        double sky[4][3] = {{lo, lo + H, lo}, {lo + X, lo + H, lo}, {lo + X, lo + H, lo + Z}, {lo, lo + H, lo + Z}};
        double open = radm_ff_point_polygon(x, n, (const double(*)[3])sky, 4);
        fprintf(stderr, "  open box: floor centre row %.4f, 1 - sky %.4f\n", sum, 1 - open);
        CHECK_NEAR(sum, 1 - open, 0.03);
        seen++;
        break;
    }
    CHECK_EQ_INT(seen, 1);
    ffs_free(&f);
}

/* A roof under the sky with a low kerb on it (Sponza's roof tops and the
 * risers on them): the kerb's top 0.2 voxels poke into the next layer, so
 * its side faces there stand for a 0.2-face strip, and both it and the roof
 * see mostly sky. The areas the form factors weigh by must be the surfaces'
 * (0.18 faces for the strips, one face for the roof). The plain fixed point
 * A_i c_i = sum_j A_j a_ji in two steps from one face each gave the strips
 * 0.41 and the roof 0.84 (0.5-1.4 face by face: its faces' rays meet the
 * kerb 20-60 times); from the straight rays' estimate alone 0.82. */
static void test_areas_open_kerb(void)
{
    radm_scene *s = ts_new();
    uint32_t m = ts_material(s, 0.5f, 0.5f, 0.5f, 0, 0, 0, 0);
    const double h = 0.5, lo = 0.3, W = 6, y0 = 0.45, kh = 1.2 * h, z0 = 3.05, kt = 0.2, x0 = 1.3, x1 = 5.3;
    square_y(s, lo, W, y0, 1, m);
    const double kmn[3] = {x0, y0, z0}, kmx[3] = {x1, y0 + kh, z0 + kt};
    ts_box(s, kmn, kmx, m, 0);
    ffs f;
    CHECK(ffs_make(&f, s, h, 2));
    const double oy = f.ps.origin[1];
    double strip = 0, roof = 0, strip_cov = 0, want = 0;
    int ns = 0, nr = 0;
    for (uint32_t i = 0; f.F && i < f.ps.count; i++) {
        const radm_bake_patch *p = &f.ps.patches[i];
        if (!p->samples) continue;
        const double vy = oy + h * p->voxel[1], vx = f.ps.origin[0] + h * p->voxel[0];
        double c = 0;
        for (uint32_t j = 0; j < f.ps.count; j++) c += f.F[(size_t)i * f.ps.count + j];
        /* a side face (+-z) of the kerb's top voxel layer, wholly along the kerb: its
         * surface is the strip of the kerb's side above the layer's floor */
        if (p->axis / 2 == 2 && vy > y0 && vy < y0 + kh && vy + h > y0 + kh && vx >= x0 && vx + h <= x1) {
            strip += f.A[i];
            want += (y0 + kh - vy) / h;
            strip_cov += c;
            ns++;
        }
        /* the roof's top faces two voxels or more from the kerb */
        const double vz = f.ps.origin[2] + h * p->voxel[2];
        if (p->axis == 2 && vy < y0 && vy + h > y0 && (vz + h < z0 - 2 * h || vz > z0 + kt + 2 * h) && vx > lo &&
            vx + h < lo + W && vz > lo && vz + h < lo + W) {
            roof += f.A[i];
            nr++;
        }
    }
    CHECK(ns >= 8 && nr >= 40);
    if (ns && nr) {
        strip /= ns;
        roof /= nr;
        strip_cov /= ns;
        want /= ns;
        fprintf(stderr, "  open kerb: %d strip faces, area %.3f faces (surface %.3f), row %.3f; %d roof faces %.3f\n",
                ns, strip, want, strip_cov, nr, roof);
        CHECK_NEAR(strip, want, 0.25 * want);
        CHECK_NEAR(roof, 1.0, 0.1);
    }
    ffs_free(&f);
}

/* The Cornell box's patches: A F is symmetric (reciprocity with the
 * surfaces' areas) and F the same bytes with 1 and 2 threads; a raw row is
 * that patch's own estimate. */
typedef struct ff_progress_log {
    int calls;
    double last;
    int rising, stop_after; /* stop_after: return 1 on that call (0: never) */
} ff_progress_log;

static int ff_progress(void *user, double fraction)
{
    ff_progress_log *l = user;
    l->calls++;
    if (!(fraction >= l->last) || fraction > 1.0) l->rising = 0;
    l->last = fraction;
    return l->stop_after && l->calls >= l->stop_after;
}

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
    double *A1 = malloc(sizeof(double) * n), *A2 = malloc(sizeof(double) * n);
    radm_ff_stats st, st2;
    CHECK_EQ_INT(radm_formfactor_compute(ctx, 1, F1, A1, &st, NULL, NULL, &err), RADM_OK);
    CHECK_EQ_INT(radm_formfactor_compute(ctx, 2, F2, A2, &st2, NULL, NULL, &err), RADM_OK);
    CHECK(memcmp(F1, F2, sizeof(float) * n * n) == 0);
    CHECK(memcmp(A1, A2, sizeof(double) * n) == 0);
    /* progress: rising fractions to 1 on the caller's thread, the same F;
     * a callback that says stop gets RADM_ERROR_CANCELLED */
    for (int threads = 1; threads <= 2; threads++) {
        ff_progress_log log = {0, 0.0, 1, 0};
        CHECK_EQ_INT(radm_formfactor_compute(ctx, (uint32_t)threads, F2, A2, &st2, ff_progress, &log, &err), RADM_OK);
        CHECK(log.calls > 2 && log.rising && log.last == 1.0);
        CHECK(memcmp(F1, F2, sizeof(float) * n * n) == 0);
        ff_progress_log stop = {0, 0.0, 1, 2};
        CHECK_EQ_INT(radm_formfactor_compute(ctx, (uint32_t)threads, F2, A2, &st2, ff_progress, &stop, &err),
                     RADM_ERROR_CANCELLED);
        CHECK_EQ_INT(stop.calls, 2);
    }
    uint32_t bad = 0;
    for (uint32_t i = 0; i < n; i++)
        for (uint32_t j = i + 1; j < n; j++) {
            const double fij = A1[i] * F1[(size_t)i * n + j], fji = A1[j] * F1[(size_t)j * n + i];
            if (fabs(fij - fji) > 1e-6 * fmax(fij, fji) + 1e-12 || !isfinite(fij) || fij < 0) bad++;
        }
    float *row = malloc(sizeof(float) * n);
    radm_formfactor_rows(ctx, n / 2, n / 2 + 1, row);
    double raw = 0;
    for (uint32_t j = 0; j < n; j++) raw += row[j];
    fprintf(stderr, "  cornell N=%u: reciprocal, raw rows max %.4f, after balancing max %.4f, rays %llu, lost %llu\n",
            n, st.raw_rowsum_max, st.rowsum_max, (unsigned long long)st.rays, (unsigned long long)st.rays_lost);
    CHECK_EQ_INT(bad, 0);
    CHECK(n > 1000);
    CHECK(st.rowsum_max <= 1.0 + 1e-4);
    CHECK(raw > 0 && raw <= 1.0 + 1e-6);
    CHECK(st.rays_lost < st.rays / 100);
    free(row);
    free(F1);
    free(F2);
    free(A1);
    free(A2);
    radm_ff_context_destroy(ctx);
    radm_patches_free(&ps);
    ts_free(s);
}

/* radm_formfactor_first_hit is the first leg of the rows' own rays: where it
 * gives a hit to a patch (rule 1 or 2) the trace's ray lands there too, where
 * it meets nothing the trace's ray is the sky, and a carried hit (rule 3)
 * goes on. A closed room with a comb of 0.1 m slats 0.3 m apart on its
 * floor at a 1 m voxel has all three: the slats' sides are buried surface
 * (entered through the comb's top faces) and, for the rays that start on the
 * slats' tops, surface no patch stands for. */
static void test_first_hit_matches_trace(void)
{
    radm_scene *s = ts_new();
    uint32_t m = ts_material(s, 0.5f, 0.5f, 0.5f, 0, 0, 0, 0);
    double r0[3] = {0.4, 0.4, 0.4}, r1[3] = {8.4, 6.4, 8.4};
    ts_box(s, r0, r1, m, 1);
    for (int q = 0; q < 12; q++) {
        double b0[3] = {2.45 + 0.3 * q, 0.4, 2.5}, b1[3] = {2.55 + 0.3 * q, 1.05, 6.5};
        ts_box(s, b0, b1, m, 0);
    }
    radm_light light;
    ts_point_light(s, &light, 4, 5, 4);
    radm_patch_options po = {0};
    po.voxel_size = 1.0;
    radm_error err = {0};
    radm_patch_set ps;
    CHECK(radm_patches_build(s, &po, &ps, &err) == RADM_OK);
    radm_ff_context *ctx = NULL;
    CHECK(radm_ff_context_create(s, &ps, NULL, &ctx, &err) == RADM_OK);
    if (ctx) {
        const uint32_t R = radm_ff_rays(ctx);
        uint32_t *target = malloc(sizeof(uint32_t) * R);
        float *weight = malloc(sizeof(float) * R);
        uint64_t rule[4] = {0, 0, 0, 0}, bad = 0;
        for (uint32_t i = 0; target && weight && i < ps.count; i++) {
            radm_formfactor_trace(ctx, i, target, weight);
            for (uint32_t k = 0; k < R; k++) {
                radm_ff_hit h;
                const int hit = radm_formfactor_first_hit(ctx, i, k, &h);
                rule[hit ? h.rule : 0]++;
                if (!hit)
                    bad += target[k] != RADM_FF_SKY;
                else if (h.rule != RADM_FF_RULE_CARRIED)
                    bad += target[k] != h.target || h.target >= ps.count || weight[k] != 1.0f;
                else
                    bad += h.target != RADM_FF_LOST;
            }
        }
        fprintf(stderr, "  first hits: member %llu, entry %llu, carried %llu, none %llu\n", (unsigned long long)rule[1],
                (unsigned long long)rule[2], (unsigned long long)rule[3], (unsigned long long)rule[0]);
        CHECK_EQ_INT((int)bad, 0);
        CHECK(rule[1] > 0 && rule[2] > 0 && rule[3] > 0);
        radm_ff_hit h;
        CHECK(!radm_formfactor_first_hit(ctx, ps.count, 0, &h) && h.target == RADM_FF_SKY && h.rule == 0);
        free(target);
        free(weight);
    }
    radm_ff_context_destroy(ctx);
    radm_patches_free(&ps);
    s->lights = NULL;
    s->light_count = 0;
    ts_free(s);
}

RADM_TESTS(test_point_polygon_exact, test_areas_open_kerb, test_parallel_squares, test_perpendicular_shared_edge,
           test_plane_sees_nothing_of_itself, test_closed_box_rowsum, test_open_box_coverage, test_symmetry_and_threads,
           test_first_hit_matches_trace)
