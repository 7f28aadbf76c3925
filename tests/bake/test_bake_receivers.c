/* Fine receivers (radm_receivers.h): each one's weights against the exact
 * point-to-polygon form factor, the same bits whatever the thread count,
 * and no receiver inside a solid. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "radm_formfactor.h"
#include "radm_patches.h"
#include "radm_receivers.h"
#include "scenes.h"

typedef struct rcv_scene {
    radm_scene *s;
    radm_patch_set ps;
    radm_ff_context *ctx;
} rcv_scene;

static int make(rcv_scene *r, radm_scene *s, double voxel)
{
    memset(r, 0, sizeof *r);
    r->s = s;
    radm_patch_options po = {0};
    po.voxel_size = voxel;
    radm_error err = {0};
    if (radm_patches_build(s, &po, &r->ps, &err) != RADM_OK) return 0;
    return radm_ff_context_create(s, &r->ps, NULL, &r->ctx, &err) == RADM_OK;
}

static void release(rcv_scene *r)
{
    radm_ff_context_destroy(r->ctx);
    radm_patches_free(&r->ps);
    ts_free(r->s);
}

/* A 6 x 6 m floor facing a 6 x 6 m ceiling 2 m above (the ceiling facing
 * down): a floor receiver's weights over the ceiling's patches sum to the
 * form factor from its point to the ceiling square, which
 * radm_ff_point_polygon gives exactly. 2048 rays: sigma <= 1.1% absolute. */
static void test_weights_exact(void)
{
    const double lo = 0.3, w = 6, y0 = 0.4, d = 2;
    radm_scene *s = ts_new();
    uint32_t m = ts_material(s, 0.5f, 0.5f, 0.5f, 0, 0, 0, 0);
    double f[4][3] = {{lo, y0, lo}, {lo + w, y0, lo}, {lo + w, y0, lo + w}, {lo, y0, lo + w}};
    double c[4][3] = {{lo, y0 + d, lo}, {lo + w, y0 + d, lo}, {lo + w, y0 + d, lo + w}, {lo, y0 + d, lo + w}};
    const double up[3] = {lo + w / 2, y0 + 1, lo + w / 2}, down[3] = {lo + w / 2, y0 + d - 1, lo + w / 2};
    ts_quad(s, f[0], f[1], f[2], f[3], m, up);
    ts_quad(s, c[0], c[1], c[2], c[3], m, down);
    rcv_scene r;
    CHECK(make(&r, s, 0.5));
    radm_receivers rv;
    radm_error err = {0};
    const radm_receivers_options o = {2, 2048, 2};
    CHECK_EQ_INT(radm_receivers_build(s, &r.ps, r.ctx, &o, &rv, &err), RADM_OK);
    uint32_t used = 0;
    double worst = 0, mean = 0;
    for (uint32_t k = 0; k < rv.count; k++) {
        const float *p = rv.point + 3 * (size_t)k, *n = rv.normal + 3 * (size_t)k;
        if (rv.slot[k] % 6 != 2 || fabs(p[1] - y0) > 1e-4) continue; /* floor receivers, facing +y */
        double got = 0;
        for (uint32_t e = rv.first[k]; e < rv.first[k + 1]; e++) {
            const radm_bake_patch *P = &r.ps.patches[rv.patch[e]];
            CHECK(P->axis == 3); /* the floor sees only the ceiling */
            got += rv.weight[e];
        }
        const double x[3] = {p[0], p[1], p[2]}, nx[3] = {n[0], n[1], n[2]};
        const double want = radm_ff_point_polygon(x, nx, (const double(*)[3])c, 4);
        const double sigma = sqrt(want * (1 - want) / 2048.0);
        CHECK_MSG(fabs(got - want) < 5 * sigma + 1e-3, "receiver %u at (%.3f %.3f): %.4f, exact %.4f", k, p[0], p[2],
                  got, want);
        worst = fmax(worst, fabs(got - want));
        mean += got - want;
        used++;
    }
    CHECK(used >= 100); /* 12 x 12 cells of 0.25 m at least partly on the floor */
    if (used) mean /= used;
    fprintf(stderr, "  %u floor receivers: mean error %+.5f, worst %.4f\n", used, mean, worst);
    CHECK(fabs(mean) < 0.003); /* unbiased: 2048 rays x >= 100 receivers */
    radm_receivers_free(&rv);
    release(&r);
}

/* The Cornell box's receivers at 1 and 2 threads: the same bits. */
static void test_threads(void)
{
    rcv_scene r;
    CHECK(make(&r, ts_cornell(1e-3), 0.05));
    radm_receivers a, b;
    radm_error err = {0};
    const radm_receivers_options o1 = {2, 64, 1}, o2 = {2, 64, 2};
    CHECK_EQ_INT(radm_receivers_build(r.s, &r.ps, r.ctx, &o1, &a, &err), RADM_OK);
    CHECK_EQ_INT(radm_receivers_build(r.s, &r.ps, r.ctx, &o2, &b, &err), RADM_OK);
    CHECK(a.count > 0 && a.count == b.count && a.entries == b.entries);
    if (a.count == b.count && a.entries == b.entries) {
        CHECK(memcmp(a.slot, b.slot, a.count * sizeof *a.slot) == 0);
        CHECK(memcmp(a.first, b.first, (a.count + 1) * sizeof *a.first) == 0);
        CHECK(memcmp(a.patch, b.patch, a.entries * sizeof *a.patch) == 0);
        CHECK(memcmp(a.weight, b.weight, a.entries * sizeof *a.weight) == 0);
    }
    /* slots increasing, patches increasing per receiver, weights in (0, 1], sums <= 1 */
    for (uint32_t k = 0; k < a.count; k++) {
        if (k) CHECK(a.slot[k] > a.slot[k - 1]);
        double sum = 0;
        for (uint32_t e = a.first[k]; e < a.first[k + 1]; e++) {
            if (e > a.first[k]) CHECK(a.patch[e] > a.patch[e - 1]);
            CHECK(a.weight[e] > 0 && a.weight[e] <= 1);
            sum += a.weight[e];
        }
        CHECK(sum <= 1 + 1e-5);
    }
    radm_receivers_free(&a);
    radm_receivers_free(&b);
    release(&r);
}

/* A closed double-sided cube standing in a room: its outside faces get
 * receivers, its inside (which nothing in the room sees) none. */
static void test_nothing_inside_a_solid(void)
{
    radm_scene *s = ts_new();
    uint32_t wall = ts_material(s, 0.6f, 0.6f, 0.6f, 0, 0, 0, 0);
    uint32_t two = ts_material(s, 0.6f, 0.6f, 0.6f, 0, 0, 0, 1);
    const double rmn[3] = {0, 0, 0}, rmx[3] = {4, 3, 4}, cmn[3] = {1.3, 0, 1.3}, cmx[3] = {2.7, 1.4, 2.7};
    ts_box(s, rmn, rmx, wall, 1);
    ts_box(s, cmn, cmx, two, 0);
    rcv_scene r;
    CHECK(make(&r, s, 0.25));
    radm_receivers rv;
    radm_error err = {0};
    const radm_receivers_options o = {2, 64, 2};
    CHECK_EQ_INT(radm_receivers_build(s, &r.ps, r.ctx, &o, &rv, &err), RADM_OK);
    uint32_t inside = 0, outside = 0;
    for (uint32_t k = 0; k < rv.count; k++) {
        const float *p = rv.point + 3 * (size_t)k, *n = rv.normal + 3 * (size_t)k;
        /* a point on the cube whose normal points into it */
        int on_cube = 1;
        for (int d = 0; d < 3; d++) on_cube = on_cube && p[d] > cmn[d] - 1e-3 && p[d] < cmx[d] + 1e-3;
        if (!on_cube) continue;
        const double mid[3] = {2.0, 0.7, 2.0};
        const double into = (mid[0] - p[0]) * n[0] + (mid[1] - p[1]) * n[1] + (mid[2] - p[2]) * n[2];
        if (into > 0)
            inside++;
        else
            outside++;
    }
    fprintf(stderr, "  cube: %u receivers outside, %u inside\n", outside, inside);
    CHECK(outside >= 50);
    CHECK_EQ_INT(inside, 0);
    radm_receivers_free(&rv);
    release(&r);
}

/* Every receiver's point lies on the real surface. Two blocks side by side
 * whose +x faces stand 0.1 m apart (a door jamb and the wall behind it)
 * share fine cells along their seam; the cell's point is one of its pieces',
 * not their mean between the two faces, inside the solid (pandora's jamb:
 * its receivers found no light, docs/BENCHMARKS.md "Fine receivers"). Five
 * such pairs at other offsets, so some seam cell holds both faces whatever
 * the grid's phase. */
typedef struct box {
    double mn[3], mx[3];
} box;

static int on_box(const box *b, const float *p)
{
    int on = 0, in = 1;
    for (int d = 0; d < 3; d++) {
        in = in && p[d] > b->mn[d] - 1e-4 && p[d] < b->mx[d] + 1e-4;
        on = on || fabs(p[d] - b->mn[d]) < 1e-4 || fabs(p[d] - b->mx[d]) < 1e-4;
    }
    return in && on;
}

static void test_points_on_the_surface(void)
{
    radm_scene *s = ts_new();
    uint32_t m = ts_material(s, 0.6f, 0.6f, 0.6f, 0, 0, 0, 0);
    box b[11] = {{{0, 0, 0}, {4, 3.4, 4}}};
    for (int q = 0; q < 5; q++) {
        const double a = 2.0 + 0.05 * q, y0 = 0.65 * q, y1 = 0.65 * q + 0.5;
        b[1 + 2 * q] = (box){{1.0, y0, 1.0}, {a, y1, 2.1}};
        b[2 + 2 * q] = (box){{1.0, y0, 2.1}, {a + 0.1, y1, 3.0}};
    }
    ts_box(s, b[0].mn, b[0].mx, m, 1);
    for (int q = 1; q < 11; q++) ts_box(s, b[q].mn, b[q].mx, m, 0);
    radm_light light;
    ts_point_light(s, &light, 3.5, 3, 3.5);
    rcv_scene r;
    CHECK(make(&r, s, 0.5));
    radm_receivers rv;
    radm_error err = {0};
    const radm_receivers_options o = {2, 16, 2};
    CHECK_EQ_INT(radm_receivers_build(s, &r.ps, r.ctx, &o, &rv, &err), RADM_OK);
    uint32_t off = 0, seam = 0;
    for (uint32_t k = 0; k < rv.count; k++) {
        const float *p = rv.point + 3 * (size_t)k;
        int on = 0;
        for (int q = 0; q < 11 && !on; q++) on = on_box(&b[q], p);
        off += !on;
        /* a +x receiver on a pair's faces near their seam */
        seam += rv.normal[3 * (size_t)k] > 0.9f && fabs(p[2] - 2.1) < 0.25 && p[0] > 1.9f && p[0] < 2.35f;
    }
    fprintf(stderr, "  pairs: %u receivers, %u off the surface, %u on the seams' +x faces\n", rv.count, off, seam);
    CHECK(seam >= 10);
    CHECK_EQ_INT(off, 0);
    radm_receivers_free(&rv);
    s->lights = NULL;
    s->light_count = 0;
    release(&r);
}

RADM_TESTS(test_weights_exact, test_threads, test_nothing_inside_a_solid, test_points_on_the_surface)
