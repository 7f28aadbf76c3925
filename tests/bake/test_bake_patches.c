/* Voxel patches: thin walls, tilted surfaces, tiny triangles, textures,
 * order, lookup, the target-count search and scale independence. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "radm/patches.h"
#include "scenes.h"

static uint64_t key_of(const radm_patch_set *ps, const radm_bake_patch *p)
{
    return (((((uint64_t)p->voxel[2] * ps->dims[1] + (uint64_t)p->voxel[1]) * ps->dims[0] +
              (uint64_t)p->voxel[0]) * 6u + p->axis) << 8) | p->part;
}

static void test_order_and_lookup(void)
{
    radm_scene *s = ts_cornell(1e-3);
    radm_patch_options po = {0};
    po.voxel_size = 0.05;
    radm_patch_set ps;
    radm_error err = {0};
    CHECK_EQ_INT(radm_patches_build(s, &po, &ps, &err), RADM_OK);
    CHECK(ps.count > 500);
    uint32_t unordered = 0, lookfail = 0, badarea = 0;
    double total_rect = 0, total_surf = 0;
    for (uint32_t i = 0; i < ps.count; i++) {
        const radm_bake_patch *p = &ps.patches[i];
        if (i && !(key_of(&ps, &ps.patches[i - 1]) < key_of(&ps, p))) unordered++;
        if (radm_patches_lookup(&ps, p->point, p->normal) != (int32_t)i) lookfail++;
        if (!(p->area > 0 && p->area <= 0.05 * 0.05 * (1 + 1e-5))) badarea++;
        total_rect += p->area;
        total_surf += p->surface_area;
    }
    CHECK_EQ_INT(unordered, 0);
    CHECK_EQ_INT(lookfail, 0);
    CHECK_EQ_INT(badarea, 0);
    /* Axis-aligned scene parts dominate: rectangles cover the surface. */
    fprintf(stderr, "  cornell N=%u rect area %.5f m^2, surface %.5f m^2\n", ps.count, total_rect, total_surf);
    CHECK(ps.grey == 0);
    CHECK(ps.has_emission == 1);
    /* A point off the scene: no patch. */
    float far[3] = {100, 100, 100}, n[3] = {0, 1, 0};
    CHECK_EQ_INT(radm_patches_lookup(&ps, far, n), -1);
    radm_patches_free(&ps);
    ts_free(s);
}

static void test_thin_wall_two_sides(void)
{
    radm_scene *s = ts_new();
    uint32_t m = ts_material(s, 0.5f, 0.5f, 0.5f, 0, 0, 0, 0);
    double mn[3] = {0.5, 0, 0}, mx[3] = {0.52, 1, 1}; /* a 2 cm slab, voxels 10 cm */
    ts_box(s, mn, mx, m, 0);
    radm_patch_options po = {0};
    po.voxel_size = 0.1;
    radm_patch_set ps;
    radm_error err = {0};
    CHECK_EQ_INT(radm_patches_build(s, &po, &ps, &err), RADM_OK);
    uint32_t px = 0, mxn = 0, same_voxel = 0;
    for (uint32_t i = 0; i < ps.count; i++) {
        const radm_bake_patch *p = &ps.patches[i];
        if (p->axis == 0) {
            px++;
            if (radm_patches_find(&ps, p->voxel[0], p->voxel[1], p->voxel[2], 1) >= 0) same_voxel++;
            CHECK_NEAR(p->point[0], 0.52, 1e-6);
        }
        if (p->axis == 1) {
            mxn++;
            CHECK_NEAR(p->point[0], 0.5, 1e-6);
        }
    }
    CHECK(px >= 100);
    CHECK_EQ_INT(px, mxn);
    CHECK_EQ_INT(same_voxel, px); /* both sides in one voxel, separate patches */
    radm_patches_free(&ps);
    ts_free(s);
}

static void test_tilted_and_tiny(void)
{
    /* A 45-degree quad, once as 2 triangles and once as 3200 tiny ones. */
    double p0[3] = {0.03, 0.0, 0.01}, p1[3] = {0.73, 0.7, 0.01}, p2[3] = {0.73, 0.7, 0.61}, p3[3] = {0.03, 0.0, 0.61};
    double toward[3] = {0, 1, 0.3};
    radm_patch_set a, b;
    radm_error err = {0};
    radm_patch_options po = {0};
    po.voxel_size = 0.1;
    radm_scene *s1 = ts_new();
    uint32_t m1 = ts_material(s1, 0.3f, 0.6f, 0.9f, 0, 0, 0, 0);
    ts_quad(s1, p0, p1, p2, p3, m1, toward);
    radm_scene *s2 = ts_new();
    uint32_t m2 = ts_material(s2, 0.3f, 0.6f, 0.9f, 0, 0, 0, 0);
    ts_quad_split(s2, p0, p1, p2, p3, m2, toward, 40);
    CHECK_EQ_INT(radm_patches_build(s1, &po, &a, &err), RADM_OK);
    CHECK_EQ_INT(radm_patches_build(s2, &po, &b, &err), RADM_OK);
    CHECK_EQ_INT(a.count, b.count);
    CHECK(b.pieces > 3200);
    double sa = 0, sb = 0;
    for (uint32_t i = 0; i < a.count; i++) sa += a.patches[i].surface_area;
    for (uint32_t i = 0; i < b.count; i++) sb += b.patches[i].surface_area;
    double want = sqrt(0.98) * 0.6;
    CHECK_REL(sa, want, 1e-5);
    CHECK_REL(sb, want, 1e-5);
    if (a.count == b.count) {
        for (uint32_t i = 0; i < a.count; i++) {
            const radm_bake_patch *x = &a.patches[i], *y = &b.patches[i];
            CHECK_EQ_INT(x->axis, y->axis);
            CHECK_REL(x->surface_area, y->surface_area, 1e-4);
            CHECK_NEAR(x->albedo[1], 0.6, 1e-6);
            for (int d = 0; d < 3; d++) CHECK_NEAR(x->point[d], y->point[d], 1e-5);
            /* The representative point lies on the tilted plane x - y = 0.03. */
            CHECK_NEAR(x->point[0] - x->point[1], 0.03, 1e-6);
        }
    }
    radm_patches_free(&a);
    radm_patches_free(&b);
    ts_free(s1);
    ts_free(s2);
}

static void test_texture_average(void)
{
    radm_scene *s = ts_new();
    uint32_t m = ts_material(s, 1, 1, 1, 0, 0, 0, 0);
    s->materials[m].albedo_texture.texture = 0;
    float id[6] = {1, 0, 0, 1, 0, 0};
    memcpy(s->materials[m].albedo_texture.transform, id, sizeof id);
    double q[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    double up[3] = {0.5, 0.5, 1};
    ts_quad(s, q[0], q[1], q[2], q[3], m, up);
    s->uv[0] = malloc(sizeof(float) * 6 * s->triangle_count);
    for (uint32_t t = 0; t < s->triangle_count; t++)
        for (int v = 0; v < 3; v++) {
            s->uv[0][6 * t + 2 * v] = s->positions[9 * t + 3 * v];
            s->uv[0][6 * t + 2 * v + 1] = s->positions[9 * t + 3 * v + 1];
        }
    radm_texture tex = {2, 1, NULL, RADM_WRAP_CLAMP, RADM_WRAP_CLAMP};
    float px[6] = {0, 0, 0, 1, 1, 1};
    tex.rgb = px;
    s->textures = &tex;
    s->texture_count = 1;
    radm_patch_options po = {0};
    po.voxel_size = 0.1;
    radm_patch_set ps;
    radm_error err = {0};
    CHECK_EQ_INT(radm_patches_build(s, &po, &ps, &err), RADM_OK);
    double mn = 1, mx = 0, acc = 0, area = 0;
    for (uint32_t i = 0; i < ps.count; i++) {
        double a = ps.patches[i].albedo[0];
        mn = fmin(mn, a);
        mx = fmax(mx, a);
        acc += a * ps.patches[i].surface_area;
        area += ps.patches[i].surface_area;
    }
    CHECK(mn < 1e-6);
    CHECK(mx > 1 - 1e-6);
    CHECK_NEAR(acc / area, 0.5, 2e-3);
    uint32_t black = 0;
    for (uint32_t i = 0; i < ps.count; i++) black += (ps.patches[i].flags & RADM_PATCH_BLACK) ? 1 : 0;
    CHECK(black > 0);
    radm_patches_free(&ps);
    s->textures = NULL;
    s->texture_count = 0;
    free(s->uv[0]);
    ts_free(s);
}

static void test_target_and_scale(void)
{
    radm_patch_options po = {0};
    po.target_patches = 1500;
    uint32_t counts[3];
    double sizes[3];
    const double f[3] = {1e-6, 1e-3, 1e4 / 556.0};
    for (int k = 0; k < 3; k++) {
        radm_scene *s = ts_cornell(f[k]);
        radm_patch_set ps;
        radm_error err = {0};
        CHECK_EQ_INT(radm_patches_build(s, &po, &ps, &err), RADM_OK);
        counts[k] = ps.count;
        sizes[k] = ps.voxel_size / f[k];
        radm_patches_free(&ps);
        ts_free(s);
    }
    fprintf(stderr, "  target 1500: %u %u %u patches, voxel %.4f %.4f %.4f mm-units\n", counts[0], counts[1],
            counts[2], sizes[0], sizes[1], sizes[2]);
    CHECK(fabs((double)counts[1] - 1500) < 0.1 * 1500);
    CHECK_EQ_INT(counts[0], counts[1]);
    CHECK_EQ_INT(counts[2], counts[1]);
    CHECK_REL(sizes[0], sizes[1], 1e-5);
    CHECK_REL(sizes[2], sizes[1], 1e-5);
}

static void test_bad_input(void)
{
    radm_scene *s = ts_cornell(1e-3);
    radm_patch_options po = {0};
    radm_patch_set ps;
    radm_error err = {0};
    po.voxel_size = -1;
    CHECK_EQ_INT(radm_patches_build(s, &po, &ps, &err), RADM_ERROR_INVALID_ARGUMENT);
    po.voxel_size = 1e-7; /* 5 million voxels per axis */
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_patches_build(s, &po, &ps, &err), RADM_ERROR_TOO_LARGE);
    CHECK(strstr(err.message, "voxels") != NULL);
    s->positions[4] = NAN;
    po.voxel_size = 0.1;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_patches_build(s, &po, &ps, &err), RADM_ERROR_NOT_FINITE);
    CHECK(strstr(err.message, "triangle 0") != NULL);
    ts_free(s);
    radm_scene *e = ts_new(); /* empty */
    CHECK_EQ_INT(radm_patches_build(e, &po, &ps, &err), RADM_OK);
    CHECK_EQ_INT(ps.count, 0);
    ts_free(e);
}

RADM_TESTS(test_order_and_lookup, test_thin_wall_two_sides, test_tilted_and_tiny, test_texture_average,
           test_target_and_scale, test_bad_input)
