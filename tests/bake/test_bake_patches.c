/* The voxel model: exposed faces of occupied voxels, watertight walls,
 * cavities left out, independence from the tessellation, textures, order,
 * lookup, the target-count search and scale independence. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "radm_bake.h"
#include "radm_patches.h"
#include "scenes.h"

static const int DIR[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};

static uint64_t key_of(const radm_patch_set *ps, const radm_bake_patch *p)
{
    return (((uint64_t)p->voxel[2] * ps->dims[1] + (uint64_t)p->voxel[1]) * ps->dims[0] + (uint64_t)p->voxel[0]) * 6u +
           p->axis;
}

static int occupied(const radm_patch_set *ps, int64_t i, int64_t j, int64_t k)
{
    if (i < 0 || j < 0 || k < 0 || i >= ps->dims[0] || j >= ps->dims[1] || k >= ps->dims[2]) return 0;
    uint64_t l = (uint64_t)i + ps->dims[0] * ((uint64_t)j + (uint64_t)ps->dims[1] * (uint64_t)k);
    return (int)((ps->occupancy[l >> 6] >> (l & 63)) & 1u);
}

static radm_result build(radm_scene *s, double h, radm_patch_set *ps)
{
    radm_patch_options po = {0};
    po.voxel_size = h;
    radm_error err = {0};
    radm_result r = radm_patches_build(s, &po, ps, &err);
    if (r) fprintf(stderr, "  build: %s\n", err.message);
    return r;
}

static void test_faces_of_occupied_voxels(void)
{
    radm_scene *s = ts_cornell(1e-3);
    radm_patch_set ps;
    CHECK_EQ_INT(build(s, 0.05, &ps), RADM_OK);
    CHECK(ps.count > 500);
    uint32_t unordered = 0, lookfail = 0, badarea = 0, notface = 0, edge = 0;
    for (uint32_t i = 0; i < ps.count; i++) {
        const radm_bake_patch *p = &ps.patches[i];
        if (i && !(key_of(&ps, &ps.patches[i - 1]) < key_of(&ps, p))) unordered++;
        if (radm_patches_lookup(&ps, p->point, p->normal) != (int64_t)i) lookfail++;
        if (p->area != (float)(0.05 * 0.05)) badarea++;
        /* A patch is a face between an occupied voxel and an empty one. */
        const int *d = DIR[p->axis];
        if (!occupied(&ps, p->voxel[0], p->voxel[1], p->voxel[2]) ||
            occupied(&ps, p->voxel[0] + d[0], p->voxel[1] + d[1], p->voxel[2] + d[2]))
            notface++;
        /* Surface touches the padding nowhere. */
        for (int a = 0; a < 3; a++)
            if (p->voxel[a] < 1 || (uint32_t)p->voxel[a] + 2 > ps.dims[a]) edge++;
    }
    CHECK_EQ_INT(unordered, 0);
    CHECK_EQ_INT(lookfail, 0);
    CHECK_EQ_INT(badarea, 0);
    CHECK_EQ_INT(notface, 0);
    CHECK_EQ_INT(edge, 0);
    CHECK(ps.grey == 0);
    CHECK(ps.has_emission == 1);
    float far[3] = {100, 100, 100}, n[3] = {0, 1, 0};
    CHECK_EQ_INT(radm_patches_lookup(&ps, far, n), -1);
    fprintf(stderr, "  cornell at 5 cm: %u patches, %llu occupied voxels, %llu cavity faces\n", ps.count,
            (unsigned long long)ps.occupied, (unsigned long long)ps.cavity_faces);
    radm_patches_free(&ps);
    ts_free(s);
}

/* A 2 cm slab with 10 cm voxels: one voxel layer, a face on each side with
 * that side's surface, and the march through it is blocked. */
static void test_thin_wall_two_sides(void)
{
    radm_scene *s = ts_new();
    uint32_t m = ts_material(s, 0.5f, 0.5f, 0.5f, 0, 0, 0, 0);
    double mn[3] = {0.5, 0, 0}, mx[3] = {0.52, 1, 1};
    ts_box(s, mn, mx, m, 0);
    radm_patch_set ps;
    CHECK_EQ_INT(build(s, 0.1, &ps), RADM_OK);
    uint32_t px = 0, mxn = 0, same_voxel = 0;
    for (uint32_t i = 0; i < ps.count; i++) {
        const radm_bake_patch *p = &ps.patches[i];
        /* away from the slab's rim a face sees only its own side */
        int rim = p->voxel[1] <= 1 || p->voxel[2] <= 1 || (uint32_t)p->voxel[1] + 3 >= ps.dims[1] ||
                  (uint32_t)p->voxel[2] + 3 >= ps.dims[2];
        if (p->axis == 0) {
            px++;
            if (radm_patches_find(&ps, p->voxel[0], p->voxel[1], p->voxel[2], 1) >= 0) same_voxel++;
            if (!rim) CHECK_NEAR(p->point[0], 0.52, 1e-4);
            CHECK(p->point[0] > 0.5 - 1e-4 && p->point[0] < 0.52 + 1e-4);
        }
        if (p->axis == 1) {
            mxn++;
            if (!rim) CHECK_NEAR(p->point[0], 0.5, 1e-4);
        }
    }
    CHECK(px >= 100);
    CHECK_EQ_INT(px, mxn);
    CHECK_EQ_INT(same_voxel, px);
    double a[3] = {0.3, 0.5, 0.5}, b[3] = {0.7, 0.5, 0.5}, c[3] = {0.3, 0.1, 0.9};
    CHECK_EQ_INT(radm_patch_visible(&ps, a, b), 0);
    CHECK_EQ_INT(radm_patch_visible(&ps, a, c), 1);
    radm_patches_free(&ps);
    ts_free(s);
}

/* A closed cube lit from inside: only its inward faces; its outside, which no
 * light or camera reaches, has no patches; the inside of a solid block
 * standing in it (a cavity) has none either. */
static void test_reachable_space(void)
{
    radm_scene *s = ts_new();
    uint32_t m = ts_material(s, 0.8f, 0.8f, 0.8f, 0, 0, 0, 0);
    double rmn[3] = {0, 0, 0}, rmx[3] = {1, 1, 1};
    ts_box(s, rmn, rmx, m, 1);
    double bmn[3] = {0.3, 0.0, 0.3}, bmx[3] = {0.7, 0.4, 0.7};
    ts_box(s, bmn, bmx, m, 0);
    s->lights = calloc(1, sizeof *s->lights);
    s->light_count = 1;
    s->lights[0].type = RADM_LIGHT_POINT;
    s->lights[0].position[0] = 0.5f, s->lights[0].position[1] = 0.8f, s->lights[0].position[2] = 0.5f;
    s->lights[0].intensity = 1;
    radm_patch_set ps;
    CHECK_EQ_INT(build(s, 0.05, &ps), RADM_OK);
    uint32_t outward = 0, in_block = 0;
    for (uint32_t i = 0; i < ps.count; i++) {
        const radm_bake_patch *p = &ps.patches[i];
        const int *d = DIR[p->axis];
        /* a face of the room's shell pointing out of the room */
        double c[3];
        for (int k = 0; k < 3; k++) c[k] = ps.origin[k] + ps.voxel_size * (p->voxel[k] + 0.5 + 0.5 * d[k]);
        if (c[0] < 0 || c[1] < 0 || c[2] < 0 || c[0] > 1 || c[1] > 1 || c[2] > 1) outward++;
        if (c[0] > 0.36 && c[0] < 0.64 && c[2] > 0.36 && c[2] < 0.64 && c[1] < 0.34) in_block++;
    }
    CHECK_EQ_INT(outward, 0);
    CHECK_EQ_INT(in_block, 0);
    CHECK(ps.cavity_faces > 0);
    fprintf(stderr, "  lit closed room: %u patches, %llu faces onto unreachable space left out\n", ps.count,
            (unsigned long long)ps.cavity_faces);
    radm_patches_free(&ps);
    /* The same room with a sun: the outside is reachable, its faces exist. */
    s->lights[0].type = RADM_LIGHT_DIRECTIONAL;
    radm_patch_set sun;
    CHECK_EQ_INT(build(s, 0.05, &sun), RADM_OK);
    CHECK(sun.count > ps.count + 6 * 20 * 20);
    radm_patches_free(&sun);
    free(s->lights);
    s->lights = NULL;
    s->light_count = 0;
    ts_free(s);
}

/* A single one-sided plane: its back, which reflects in the path tracer
 * too, has a patch with the same albedo. */
static void test_one_sided_plane_back(void)
{
    radm_scene *s = ts_new();
    uint32_t m = ts_material(s, 0.25f, 0.5f, 0.75f, 0, 0, 0, 0);
    double q[4][3] = {{0, 0.37, 0}, {1, 0.37, 0}, {1, 0.37, 1}, {0, 0.37, 1}};
    double up[3] = {0.5, 2, 0.5};
    ts_quad(s, q[0], q[1], q[2], q[3], m, up);
    radm_patch_set ps;
    CHECK_EQ_INT(build(s, 0.1, &ps), RADM_OK);
    uint32_t top = 0, bottom = 0;
    double ctop = 0, cbottom = 0;
    for (uint32_t i = 0; i < ps.count; i++) {
        const radm_bake_patch *p = &ps.patches[i];
        if (p->axis == 2) top++, ctop += p->coverage * 0.01;
        if (p->axis == 3) bottom++, cbottom += p->coverage * 0.01;
        if (p->axis == 2 || p->axis == 3) {
            CHECK_NEAR(p->albedo[1], 0.5, 1e-6);
            CHECK_NEAR(p->point[1], 0.37, 1e-5);
            CHECK(p->coverage > 0 && p->coverage <= 1.0 + 1e-5);
        }
    }
    CHECK_EQ_INT(top, bottom);
    CHECK(top >= 100 && top <= 121); /* 10 x 10 voxels, 11 x 11 where the grid is offset */
    /* the plane's area as the faces see it, from either side (faces at the
     * rim see past the edge, the more the deeper the plane in their voxels) */
    fprintf(stderr, "  one-sided plane: coverage x face area %.3f from above, %.3f from below\n", ctop, cbottom);
    CHECK(ctop > 0.85 && ctop < 1.21);
    CHECK(cbottom > 0.85 && cbottom < 1.21);
    radm_patches_free(&ps);
    ts_free(s);
}

/* A 45-degree quad as 2 triangles and as 3200 tiny ones: the same voxels
 * and faces, the same albedo, points on the plane, coverage within one of
 * the 64 rays each face casts. */
static void test_tessellation_independent(void)
{
    double p0[3] = {0.03, 0.0, 0.01}, p1[3] = {0.73, 0.7, 0.01}, p2[3] = {0.73, 0.7, 0.61}, p3[3] = {0.03, 0.0, 0.61};
    double toward[3] = {0, 1, 0.3};
    radm_patch_set a, b;
    radm_scene *s1 = ts_new();
    uint32_t m1 = ts_material(s1, 0.3f, 0.6f, 0.9f, 0, 0, 0, 0);
    ts_quad(s1, p0, p1, p2, p3, m1, toward);
    radm_scene *s2 = ts_new();
    uint32_t m2 = ts_material(s2, 0.3f, 0.6f, 0.9f, 0, 0, 0, 0);
    ts_quad_split(s2, p0, p1, p2, p3, m2, toward, 40);
    CHECK_EQ_INT(build(s1, 0.1, &a), RADM_OK);
    CHECK_EQ_INT(build(s2, 0.1, &b), RADM_OK);
    CHECK_EQ_INT(a.count, b.count);
    CHECK(b.pieces > 3200);
    uint32_t seen = 0;
    for (uint32_t i = 0; i < a.count; i++) seen += a.patches[i].coverage > 0;
    CHECK(seen > a.count / 2);
    if (a.count == b.count) {
        for (uint32_t i = 0; i < a.count; i++) {
            const radm_bake_patch *x = &a.patches[i], *y = &b.patches[i];
            CHECK_EQ_INT(key_of(&a, x), key_of(&b, y));
            CHECK_NEAR(x->coverage, y->coverage, 1.0 / 64);
            CHECK_NEAR(x->albedo[1], 0.6, 1e-6);
            for (int d = 0; d < 3; d++) CHECK_NEAR(x->point[d], y->point[d], 1e-4);
            /* The point lies on the tilted plane x - y = 0.03. */
            CHECK_NEAR(x->point[0] - x->point[1], 0.03, 1e-4);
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
    /* 64 x 1 texels, a ramp 0..1 in u (clamped): each 10 cm face spans
     * 6.4 texels, so the integral, not one sample, gives its mean. */
    enum { W = 64 };
    float px[3 * W];
    for (int i = 0; i < W; i++) px[3 * i] = px[3 * i + 1] = px[3 * i + 2] = (float)i / (W - 1);
    radm_texture tex = {W, 1, px, RADM_WRAP_CLAMP, RADM_WRAP_CLAMP, NULL};
    s->textures = &tex;
    s->texture_count = 1;
    radm_patch_set ps;
    CHECK_EQ_INT(build(s, 0.1, &ps), RADM_OK);
    double worst = 0;
    for (uint32_t i = 0; i < ps.count; i++) {
        const radm_bake_patch *p = &ps.patches[i];
        if (p->axis != 4) continue;
        /* The exact mean of the bilinear ramp over the face's u range. */
        double u0 = ps.origin[0] + ps.voxel_size * p->voxel[0], u1 = u0 + ps.voxel_size, acc = 0;
        for (int k = 0; k < 1000; k++) {
            double u = fmin(fmax(u0 + (u1 - u0) * (k + 0.5) / 1000, 0), 1);
            float c[3];
            radm_texture_sample(&tex, (float)u, 0.5f, c);
            acc += c[0] / 1000;
        }
        worst = fmax(worst, fabs(p->albedo[0] - acc));
    }
    fprintf(stderr, "  textured quad: worst face albedo %.2e from the exact mean\n", worst);
    CHECK(worst < 5e-3);
    s->textures = NULL;
    s->texture_count = 0;
    free(s->uv[0]);
    radm_patches_free(&ps);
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
    fprintf(stderr, "  target 1500: %u %u %u patches, voxel %.4f %.4f %.4f mm-units\n", counts[0], counts[1], counts[2],
            sizes[0], sizes[1], sizes[2]);
    CHECK(fabs((double)counts[1] - 1500) < 0.1 * 1500);
    CHECK_EQ_INT(counts[0], counts[1]);
    CHECK_EQ_INT(counts[2], counts[1]);
    CHECK_REL(sizes[0], sizes[1], 1e-5);
    CHECK_REL(sizes[2], sizes[1], 1e-5);
    /* radm_patches_count and _choose agree with the build. */
    radm_scene *s = ts_cornell(1e-3);
    double h;
    uint32_t n, n2, dims[3];
    radm_error err = {0};
    CHECK_EQ_INT(radm_patches_choose(s, &po, &h, &n, &err), RADM_OK);
    CHECK_EQ_INT(n, counts[1]);
    CHECK_EQ_INT(radm_patches_count(s, h, &po, &n2, dims, &err), RADM_OK);
    CHECK_EQ_INT(n2, counts[1]);
    ts_free(s);
}

/* A target below what the scene allows: the search neither grows the voxel
 * without bound (56 m for this 0.56 m box asked for 4 patches) nor keeps a
 * size at which no patch sees another (every voxel occupied). */
static void test_target_below_one_voxel(void)
{
    radm_scene *s = ts_cornell(1e-3);
    const uint32_t targets[3] = {1, 4, 8};
    for (int k = 0; k < 3; k++) {
        radm_patch_options po = {0};
        po.target_patches = targets[k];
        double h;
        uint32_t n;
        radm_error err = {0};
        CHECK_EQ_INT(radm_patches_choose(s, &po, &h, &n, &err), RADM_OK);
        fprintf(stderr, "  target %u: voxel %.3f m, %u patches\n", targets[k], h, n);
        CHECK(h > 0 && h <= 0.56);
        CHECK(n > 0);
        if (targets[k] < 4) continue; /* 1: every size tried is blind; the closest count is kept */
        po.voxel_size = h;
        radm_patch_set ps;
        CHECK_EQ_INT(radm_patches_build(s, &po, &ps, &err), RADM_OK);
        CHECK(radm_patches_seeing(&ps) > 0);
        radm_patches_free(&ps);
    }
    ts_free(s);
}

static void test_deterministic(void)
{
    radm_scene *s = ts_cornell(1e-3);
    radm_patch_set a, b;
    CHECK_EQ_INT(build(s, 0.03, &a), RADM_OK);
    CHECK_EQ_INT(build(s, 0.03, &b), RADM_OK);
    CHECK_EQ_INT(a.count, b.count);
    if (a.count == b.count) CHECK(memcmp(a.patches, b.patches, a.count * sizeof *a.patches) == 0);
    radm_patches_free(&a);
    radm_patches_free(&b);
    ts_free(s);
}

/* A walk (the plan's search and estimate, then the build) gives the set a
 * one-call build gives, bit for bit, at the size it kept and at one it did
 * not; a walk of another scene is refused. */
static int same_set(const radm_patch_set *a, const radm_patch_set *b)
{
    if (a->count != b->count || a->voxel_size != b->voxel_size || memcmp(a->dims, b->dims, sizeof a->dims) != 0 ||
        a->pieces != b->pieces || a->occupied != b->occupied)
        return 0;
    const size_t n = a->count, words = ((size_t)a->dims[0] * a->dims[1] * a->dims[2] + 63u) / 64u;
    return memcmp(a->patches, b->patches, n * sizeof *a->patches) == 0 &&
           memcmp(a->sample_p, b->sample_p, n * RADM_PATCH_SAMPLES * 3 * sizeof(float)) == 0 &&
           memcmp(a->sample_n, b->sample_n, n * RADM_PATCH_SAMPLES * 3 * sizeof(float)) == 0 &&
           memcmp(a->occupancy, b->occupancy, words * sizeof(uint64_t)) == 0;
}

static void test_walk_same_as_one_call(void)
{
    radm_scene *s = ts_cornell(1e-3);
    radm_patch_options po = {0};
    po.target_patches = 1500;
    radm_error err = {0};
    radm_patch_set one, walked;
    CHECK_EQ_INT(radm_patches_build(s, &po, &one, &err), RADM_OK);
    radm_patch_walk *w = NULL;
    CHECK_EQ_INT(radm_patch_walk_open(s, NULL, &w, &err), RADM_OK);
    double h = 0;
    uint32_t n = 0, n2 = 0, seeing = 0, dims[3];
    CHECK_EQ_INT(radm_patch_walk_choose(w, s, 1500, &h, &n, &err), RADM_OK);
    CHECK_EQ_INT(radm_patch_walk_estimate(w, s, h, &n2, &seeing, dims, &err), RADM_OK);
    CHECK_EQ_INT(n, one.count);
    CHECK_EQ_INT(n2, one.count);
    CHECK_EQ_INT(seeing, radm_patches_seeing(&one));
    CHECK_EQ_INT(radm_patch_walk_build(w, s, h, &walked, &err), RADM_OK);
    CHECK(same_set(&one, &walked));
    radm_patches_free(&walked);
    radm_patches_free(&one);
    /* a size the walk does not hold (voxelised for the call), twice */
    CHECK_EQ_INT(build(s, 0.031, &one), RADM_OK);
    CHECK_EQ_INT(radm_patch_walk_build(w, s, 0.031, &walked, &err), RADM_OK);
    CHECK(same_set(&one, &walked));
    radm_patches_free(&walked);
    CHECK_EQ_INT(radm_patch_walk_build(w, s, 0.031, &walked, &err), RADM_OK);
    CHECK(same_set(&one, &walked));
    radm_patches_free(&walked);
    radm_patches_free(&one);
    radm_scene *other = ts_cornell(1e-3);
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_patch_walk_build(w, other, 0.031, &walked, &err), RADM_ERROR_INVALID_ARGUMENT);
    CHECK(strstr(err.message, "another scene") != NULL);
    CHECK_EQ_INT(walked.count, 0);
    radm_patch_walk_close(w);
    radm_patch_walk_close(NULL);
    ts_free(other);
    ts_free(s);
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
    po.voxel_size = 5e-4; /* 1100^3 voxels: over the voxel limit given */
    po.max_voxels = 100000000;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_patches_build(s, &po, &ps, &err), RADM_ERROR_TOO_LARGE);
    CHECK(strstr(err.message, "limit") != NULL);
    po.max_voxels = 0;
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

/* A room and blocks whose walls all lie on a 1 m grid (offset by 0.3 m),
 * one-sided: the scene a game map or a modular kit is. */
static radm_scene *grid_scene(double shift)
{
    radm_scene *s = ts_new();
    const uint32_t m = ts_material(s, 0.7f, 0.7f, 0.7f, 0, 0, 0, 0);
    const double o = 0.3 + shift;
    ts_box(s, (double[3]){o, o, o}, (double[3]){o + 12, o + 6, o + 12}, m, 1);
    ts_box(s, (double[3]){o + 2, o, o + 3}, (double[3]){o + 4, o + 2, o + 5}, m, 0);
    ts_box(s, (double[3]){o + 7, o, o + 2}, (double[3]){o + 8, o + 3, o + 9}, m, 0);
    ts_box(s, (double[3]){o + 5, o, o + 8}, (double[3]){o + 10, o + 1, o + 11}, m, 0);
    return s;
}

/* radm_patch_walk_align: on the grid scene a size foreign to its 1 m grid
 * has a low share of aligned surface and the search within a fifth below
 * finds the grid's own size with nearly all of it; the plan takes that size
 * over the target's (aligned_from, more patches but within the growth
 * allowed), deterministically; with blocks off the grid nothing stands out
 * and the plan keeps its size. */
static void test_walk_align(void)
{
    radm_scene *s = grid_scene(0.0);
    radm_error err = {0};
    radm_patch_walk *w = NULL;
    CHECK_EQ_INT(radm_patch_walk_open(s, NULL, &w, &err), RADM_OK);
    double best = 0, share = 0, share_h = 0;
    radm_patch_walk_align(w, 1.13, 1.13 / 1.25, 1.13 * 1.05, &best, &share, &share_h);
    CHECK(share_h < 0.5);
    CHECK(share > 0.95);
    CHECK(fabs(best - 1.0) < 0.01);
    /* the plan: its target's voxel first, then the aligned one */
    double h_target = 0;
    uint32_t n_target = 0;
    CHECK_EQ_INT(radm_patch_walk_choose(w, s, 500, &h_target, &n_target, &err), RADM_OK);
    double b2 = 0, s2 = 0, s2h = 0;
    radm_patch_walk_align(w, h_target, h_target / 1.25, h_target * 1.05, &b2, &s2, &s2h);
    radm_bake_options o = {0};
    o.target_patches = 500;
    o.walk = w;
    radm_bake_plan plan, again;
    CHECK_EQ_INT(radm_bake_plan_make(s, &o, &plan, &err), RADM_OK);
    CHECK_EQ_INT(radm_bake_plan_make(s, &o, &again, &err), RADM_OK);
    CHECK(plan.voxel_size == again.voxel_size && plan.patches == again.patches);
    if (s2 >= 0.5 && s2 >= 1.5 * s2h && fabs(b2 - h_target) > 1e-9) {
        CHECK(plan.aligned_from == h_target);
        CHECK(plan.voxel_size == b2);
        CHECK(plan.aligned_share == s2 && plan.aligned_from_share == s2h);
        CHECK(plan.patches >= n_target && plan.patches <= 1.6 * n_target);
    } else {
        CHECK(plan.aligned_from == 0.0);
        CHECK(plan.voxel_size == h_target);
    }
    printf("  grid scene: target 500 -> voxel %.4g (%u patches, share %.2f), aligned from %.4g (share %.2f)\n",
           plan.voxel_size, plan.patches, plan.aligned_share, plan.aligned_from, plan.aligned_from_share);
    /* --voxel is the user's: never moved */
    radm_bake_options ov = {0};
    ov.voxel_size = 1.13;
    ov.walk = w;
    CHECK_EQ_INT(radm_bake_plan_make(s, &ov, &plan, &err), RADM_OK);
    CHECK(plan.voxel_size == 1.13 && plan.aligned_from == 0.0);
    CHECK(plan.aligned_share == share_h); /* reported for the size given too */
    radm_patch_walk_close(w);
    ts_free(s);
    /* blocks at offsets foreign to each other: no size stands out */
    radm_scene *t = ts_new();
    const uint32_t m = ts_material(t, 0.7f, 0.7f, 0.7f, 0, 0, 0, 0);
    ts_box(t, (double[3]){0, 0, 0}, (double[3]){12.37, 6.11, 11.83}, m, 1);
    ts_box(t, (double[3]){2.13, 0, 3.71}, (double[3]){4.29, 2.53, 5.07}, m, 0);
    ts_box(t, (double[3]){7.41, 0, 2.19}, (double[3]){8.77, 3.31, 9.63}, m, 0);
    ts_box(t, (double[3]){5.59, 0, 8.23}, (double[3]){10.03, 1.47, 11.11}, m, 0);
    CHECK_EQ_INT(radm_patch_walk_open(t, NULL, &w, &err), RADM_OK);
    o.walk = w;
    CHECK_EQ_INT(radm_patch_walk_choose(w, t, 500, &h_target, &n_target, &err), RADM_OK);
    CHECK_EQ_INT(radm_bake_plan_make(t, &o, &plan, &err), RADM_OK);
    CHECK(plan.aligned_from == 0.0);
    CHECK(plan.voxel_size == h_target);
    radm_patch_walk_close(w);
    ts_free(t);
}

RADM_TESTS(test_faces_of_occupied_voxels, test_thin_wall_two_sides, test_reachable_space, test_one_sided_plane_back,
           test_tessellation_independent, test_texture_average, test_target_and_scale, test_target_below_one_voxel,
           test_deterministic, test_walk_same_as_one_call, test_walk_align, test_bad_input)
