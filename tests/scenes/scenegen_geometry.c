/* scenegen_geometry.c: the geometry facts of the generated scenes, checked
 * on the scene radm-scenegen builds in memory (the generator's source is
 * included with its main() left out) and on files it writes.
 *
 * Facts: the Cornell bounds and block corners of examples/cornell/README.md, unit flat
 * normals, counter-clockwise winding seen from the normal's side, normals
 * into the room, closed surfaces (sum of area * normal is zero for a closed
 * room, the missing face's for an open one), the light and its emission, the
 * grey variant's luminance, the thin wall of two-rooms. */
#define RADM_SCENEGEN_NO_MAIN
#include "scenegen.c"

#include "check.h"
#include "slurp.h"

static sg_options default_options(const char *kind)
{
    sg_options o = {0};
    o.kind = kind;
    o.out = "unused.gltf";
    o.scale = 1.0;
    o.albedo = -1.0;
    o.emission = 1.0;
    o.size = -1.0;
    o.wall = -1.0;
    o.n = 5;
    o.light = SG_LIGHT_DEFAULT;
    return o;
}

static int build(sg_scene *s, const sg_options *o)
{
    radm_error err = {0};
    radm_result r = sg_build(s, o, &err);
    CHECK_EQ_INT(r, RADM_OK);
    return r == RADM_OK;
}

static int find_mesh(const sg_scene *s, const char *name)
{
    for (int i = 0; i < s->nmesh; i++)
        if (strcmp(s->mesh[i].name, name) == 0) return i;
    return -1;
}

/* Sum over the triangles of a mesh of area * normal (the stored normal),
 * and checks on each triangle: unit normal, equal on its three corners,
 * counter-clockwise seen from the normal's side. */
static void mesh_area_normal(const sg_scene *s, int mesh, double sum[3], double *area)
{
    sum[0] = sum[1] = sum[2] = 0;
    *area = 0;
    const sg_mesh *m = &s->mesh[mesh];
    for (int p = m->first_prim; p < m->first_prim + m->nprims; p++) {
        const sg_prim *pr = &s->prim[p];
        CHECK_EQ_INT(pr->nidx % 3, 0);
        for (uint32_t t = 0; t < pr->nidx; t += 3) {
            const float *v[3], *n[3];
            for (int k = 0; k < 3; k++) {
                CHECK(pr->idx[t + (uint32_t)k] < pr->nvert);
                v[k] = pr->pos + 3 * pr->idx[t + (uint32_t)k];
                n[k] = pr->nrm + 3 * pr->idx[t + (uint32_t)k];
            }
            double e1[3], e2[3], c[3];
            for (int k = 0; k < 3; k++) {
                e1[k] = (double)v[1][k] - v[0][k];
                e2[k] = (double)v[2][k] - v[0][k];
            }
            radm_cross3(e1, e2, c);
            double len = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
            double nn = sqrt((double)n[0][0] * n[0][0] + (double)n[0][1] * n[0][1] + (double)n[0][2] * n[0][2]);
            CHECK_NEAR(nn, 1.0, 1e-6);
            for (int k = 0; k < 3; k++) {
                CHECK(n[1][k] == n[0][k] && n[2][k] == n[0][k]);
                /* the geometric normal of a CCW triangle is the stored one */
                CHECK_NEAR(c[k] / len, n[0][k], 1e-5);
                sum[k] += 0.5 * len * n[0][k];
            }
            *area += 0.5 * len;
        }
    }
}

static void mesh_bounds(const sg_scene *s, int mesh, double lo[3], double hi[3])
{
    for (int k = 0; k < 3; k++) {
        lo[k] = INFINITY;
        hi[k] = -INFINITY;
    }
    const sg_mesh *m = &s->mesh[mesh];
    for (int p = m->first_prim; p < m->first_prim + m->nprims; p++)
        for (uint32_t v = 0; v < s->prim[p].nvert; v++)
            for (int k = 0; k < 3; k++) {
                double x = s->prim[p].pos[3 * v + (uint32_t)k];
                lo[k] = x < lo[k] ? x : lo[k];
                hi[k] = x > hi[k] ? x : hi[k];
            }
}

/* Every triangle's normal points towards c (c is on its front side). */
static void normals_face(const sg_scene *s, int mesh, const double c[3], int towards)
{
    const sg_mesh *m = &s->mesh[mesh];
    for (int p = m->first_prim; p < m->first_prim + m->nprims; p++) {
        const sg_prim *pr = &s->prim[p];
        for (uint32_t t = 0; t < pr->nidx; t += 3) {
            const float *v = pr->pos + 3 * pr->idx[t], *n = pr->nrm + 3 * pr->idx[t];
            double d = (c[0] - v[0]) * n[0] + (c[1] - v[1]) * n[1] + (c[2] - v[2]) * n[2];
            CHECK_MSG(towards ? d > 0 : d < 0, "mesh %s triangle %u: normal faces the wrong way (%g)", m->name, t / 3,
                      d);
        }
    }
}

static void test_cornell_bounds_and_walls(void)
{
    sg_options o = default_options("cornell");
    sg_scene s;
    if (!build(&s, &o)) return;
    CHECK_EQ_INT(s.nmesh, 4);
    CHECK_EQ_INT(s.nmat, 4);
    int w = find_mesh(&s, "walls");
    CHECK(w >= 0);
    if (w < 0) goto done;
    double lo[3], hi[3];
    mesh_bounds(&s, w, lo, hi);
    const double want_hi[3] = {0.556, 0.5488, 0.5592};
    for (int k = 0; k < 3; k++) {
        CHECK_NEAR(lo[k], 0.0, 0.0);
        CHECK_NEAR(hi[k], want_hi[k], 1e-7);
    }
    /* Five walls, normals into the room: their area-weighted normals sum
     * to minus the missing front's inward normal times its area. */
    double sum[3], area;
    mesh_area_normal(&s, w, sum, &area);
    CHECK_NEAR(sum[0], 0.0, 1e-6);
    CHECK_NEAR(sum[1], 0.0, 1e-6);
    CHECK_NEAR(sum[2], -0.556 * 0.5488, 1e-6);
    CHECK_NEAR(area, 2 * 0.556 * 0.5592 + 0.556 * 0.5488 + 2 * 0.5488 * 0.5592, 1e-6);
    const double centre[3] = {0.278, 0.2744, 0.2796};
    normals_face(&s, w, centre, 1);
    /* red is the x = 0.556 wall, green x = 0 */
    const sg_mesh *m = &s.mesh[w];
    for (int p = m->first_prim; p < m->first_prim + m->nprims; p++) {
        const sg_prim *pr = &s.prim[p];
        const char *mat = s.mat[pr->material].name;
        if (strcmp(mat, "red") == 0) {
            CHECK_EQ_INT(pr->nvert, 4);
            for (uint32_t v = 0; v < pr->nvert; v++) CHECK_NEAR(pr->pos[3 * v], 0.556, 1e-7);
            CHECK_NEAR(pr->nrm[0], -1.0, 0.0);
        } else if (strcmp(mat, "green") == 0) {
            CHECK_EQ_INT(pr->nvert, 4);
            for (uint32_t v = 0; v < pr->nvert; v++) CHECK_NEAR(pr->pos[3 * v], 0.0, 0.0);
            CHECK_NEAR(pr->nrm[0], 1.0, 0.0);
        } else {
            CHECK_EQ_STR(mat, "white");
            CHECK_EQ_INT(pr->nvert, 12);
        }
    }
    CHECK_NEAR(s.mat[0].base.r, 0.725, 0);
    CHECK_NEAR(s.mat[1].base.g, 0.065, 0);
    CHECK_NEAR(s.mat[2].base.b, 0.091, 0);
    /* camera */
    CHECK(s.has_camera);
    CHECK_NEAR(s.cam_pos[0], 0.278, 1e-12);
    CHECK_NEAR(s.cam_pos[1], 0.273, 1e-12);
    CHECK_NEAR(s.cam_pos[2], -0.8, 1e-12);
    CHECK_NEAR(s.cam_yfov, 0.686, 1e-3);
done:
    sg_scene_free(&s);
}

/* The blocks: 5 faces, each top corner of examples/cornell/README.md present, normals away
 * from the block, and closed together with the (missing) bottom. */
static void check_block(const sg_scene *s, const char *name, const double top[4][3])
{
    int b = find_mesh(s, name);
    CHECK(b >= 0);
    if (b < 0) return;
    const sg_prim *pr = &s->prim[s->mesh[b].first_prim];
    CHECK_EQ_INT(pr->nvert, 20);
    CHECK_EQ_INT(pr->nidx, 30);
    for (int c = 0; c < 4; c++) {
        int found = 0;
        for (uint32_t v = 0; v < pr->nvert; v++)
            if (fabs(pr->pos[3 * v] - top[c][0]) < 1e-7 && fabs(pr->pos[3 * v + 1] - top[c][1]) < 1e-7 &&
                fabs(pr->pos[3 * v + 2] - top[c][2]) < 1e-7)
                found++;
        CHECK_MSG(found == 3, "%s corner %d appears %d times (want 3: top and two sides)", name, c, found);
    }
    double centre[3] = {0, top[0][1] / 2, 0};
    for (int c = 0; c < 4; c++) {
        centre[0] += top[c][0] / 4;
        centre[2] += top[c][2] / 4;
    }
    normals_face(s, b, centre, 0);
    /* shoelace area of the top = the missing bottom */
    double a = 0;
    for (int c = 0; c < 4; c++) {
        int d = (c + 1) % 4;
        a += top[c][0] * top[d][2] - top[d][0] * top[c][2];
    }
    a = fabs(a) / 2;
    double sum[3], area;
    mesh_area_normal(s, b, sum, &area);
    CHECK_NEAR(sum[0], 0.0, 1e-6);
    CHECK_NEAR(sum[1], a, 1e-6);
    CHECK_NEAR(sum[2], 0.0, 1e-6);
    double lo[3], hi[3];
    mesh_bounds(s, b, lo, hi);
    CHECK_NEAR(lo[1], 0.0, 0.0);
    CHECK_NEAR(hi[1], top[0][1], 1e-7);
}

static void test_cornell_blocks(void)
{
    sg_options o = default_options("cornell");
    sg_scene s;
    if (!build(&s, &o)) return;
    const double short_top[4][3] = {
        {0.130, 0.165, 0.065}, {0.082, 0.165, 0.225}, {0.240, 0.165, 0.272}, {0.290, 0.165, 0.114}};
    const double tall_top[4][3] = {
        {0.423, 0.330, 0.247}, {0.265, 0.330, 0.296}, {0.314, 0.330, 0.456}, {0.472, 0.330, 0.406}};
    check_block(&s, "short_block", short_top);
    check_block(&s, "tall_block", tall_top);
    sg_scene_free(&s);
}

static void test_cornell_light(void)
{
    sg_options o = default_options("cornell");
    sg_scene s;
    if (!build(&s, &o)) return;
    int l = find_mesh(&s, "light");
    CHECK(l >= 0);
    if (l >= 0) {
        const sg_prim *pr = &s.prim[s.mesh[l].first_prim];
        double lo[3], hi[3];
        mesh_bounds(&s, l, lo, hi);
        CHECK_NEAR(lo[0], 0.213, 1e-7);
        CHECK_NEAR(hi[0], 0.343, 1e-7);
        CHECK_NEAR(lo[2], 0.227, 1e-7);
        CHECK_NEAR(hi[2], 0.332, 1e-7);
        CHECK_NEAR(lo[1], 0.5487, 1e-7);
        CHECK_NEAR(hi[1], 0.5487, 1e-7);
        CHECK_NEAR(pr->nrm[1], -1.0, 0);
        const sg_material *m = &s.mat[pr->material];
        CHECK_NEAR(m->emission.r, 17, 0);
        CHECK_NEAR(m->emission.g, 12, 0);
        CHECK_NEAR(m->emission.b, 4, 0);
        double sum[3], area;
        mesh_area_normal(&s, l, sum, &area);
        CHECK_NEAR(area, 0.130 * 0.105, 1e-8);
    }
    sg_scene_free(&s);

    /* --emission scales it; --light point keeps the power */
    o.emission = 0.5;
    o.light = SG_LIGHT_POINT;
    if (!build(&s, &o)) return;
    CHECK_EQ_INT(find_mesh(&s, "light"), -1);
    CHECK(s.has_point);
    CHECK_NEAR(s.point_intensity, 8.5 * 0.130 * 0.105 / 4, 1e-10);
    CHECK_NEAR(s.point_color.r, 1.0, 0);
    CHECK_NEAR(s.point_color.g, 12.0 / 17.0, 1e-15);
    sg_scene_free(&s);
}

static void test_cornell_scaled_and_grey(void)
{
    const double scales[3] = {0.001, 1.0, 10000.0};
    for (int i = 0; i < 3; i++) {
        sg_options o = default_options("cornell");
        o.scale = scales[i];
        sg_scene s;
        if (!build(&s, &o)) return;
        double lo[3], hi[3];
        mesh_bounds(&s, find_mesh(&s, "walls"), lo, hi);
        CHECK_REL(hi[0], 0.556 * scales[i], 1e-7);
        CHECK_REL(hi[1], 0.5488 * scales[i], 1e-7);
        CHECK_REL(hi[2], 0.5592 * scales[i], 1e-7);
        CHECK_REL(s.cam_pos[2], -0.8 * scales[i], 1e-12);
        sg_scene_free(&s);
    }
    sg_options o = default_options("cornell");
    o.grey = 1;
    sg_scene s;
    if (!build(&s, &o)) return;
    const sg_rgb measured[3] = {{0.725, 0.71, 0.68}, {0.63, 0.065, 0.05}, {0.14, 0.45, 0.091}};
    for (int i = 0; i < 3; i++) {
        const sg_rgb c = s.mat[i].base;
        CHECK(c.r == c.g && c.g == c.b);
        CHECK_NEAR(c.r, 0.2126 * measured[i].r + 0.7152 * measured[i].g + 0.0722 * measured[i].b, 1e-15);
    }
    sg_scene_free(&s);
}

static void test_closed_box(void)
{
    const double albedos[3] = {0.9, 0.99, 0.999};
    for (int i = 0; i < 3; i++) {
        sg_options o = default_options("closed-box");
        o.albedo = albedos[i];
        o.size = 2.0;
        sg_scene s;
        if (!build(&s, &o)) return;
        int r = find_mesh(&s, "room");
        CHECK(r >= 0);
        if (r < 0) {
            sg_scene_free(&s);
            return;
        }
        double sum[3], area;
        mesh_area_normal(&s, r, sum, &area);
        for (int k = 0; k < 3; k++) CHECK_NEAR(sum[k], 0.0, 1e-9); /* closed */
        CHECK_NEAR(area, 6 * 4.0, 1e-9);
        const double c[3] = {1, 1, 1};
        normals_face(&s, r, c, 1);
        CHECK_NEAR(s.mat[s.prim[s.mesh[r].first_prim].material].base.g, albedos[i], 0);
        int l = find_mesh(&s, "light");
        CHECK(l >= 0);
        if (l >= 0) {
            double lo[3], hi[3];
            mesh_bounds(&s, l, lo, hi);
            CHECK(lo[1] < 2.0 && lo[1] > 1.99);
            CHECK_NEAR(hi[0] - lo[0], 0.4, 1e-6);
        }
        sg_scene_free(&s);
    }
    sg_options o = default_options("black");
    sg_scene s;
    if (!build(&s, &o)) return;
    for (int i = 0; i < s.nmat; i++) CHECK_NEAR(sg_max3(s.mat[i].base), 0.0, 0);
    int lights = 0;
    for (int i = 0; i < s.nmat; i++) lights += sg_max3(s.mat[i].emission) > 0;
    CHECK_EQ_INT(lights, 1);
    sg_scene_free(&s);
}

static void test_two_rooms(void)
{
    sg_options o = default_options("two-rooms");
    sg_scene s;
    if (!build(&s, &o)) return;
    int a = find_mesh(&s, "left_room"), b = find_mesh(&s, "right_room");
    CHECK(a >= 0 && b >= 0);
    if (a >= 0 && b >= 0) {
        double lo_a[3], hi_a[3], lo_b[3], hi_b[3], sum[3], area;
        mesh_bounds(&s, a, lo_a, hi_a);
        mesh_bounds(&s, b, lo_b, hi_b);
        CHECK_NEAR(lo_b[0] - hi_a[0], 0.001, 1e-7); /* the thin wall */
        mesh_area_normal(&s, a, sum, &area);
        for (int k = 0; k < 3; k++) CHECK_NEAR(sum[k], 0.0, 1e-9);
        mesh_area_normal(&s, b, sum, &area);
        for (int k = 0; k < 3; k++) CHECK_NEAR(sum[k], 0.0, 1e-9);
        const double ca[3] = {0.5, 0.5, 0.5}, cb[3] = {1.501, 0.5, 0.5};
        normals_face(&s, a, ca, 1);
        normals_face(&s, b, cb, 1);
        /* the light is in the left room */
        int l = find_mesh(&s, "light");
        CHECK(l >= 0);
        if (l >= 0) {
            double lo[3], hi[3];
            mesh_bounds(&s, l, lo, hi);
            CHECK_LE(hi[0], hi_a[0]);
        }
    }
    sg_scene_free(&s);
}

static void test_tiny_scenes(void)
{
    sg_options o = default_options("single-quad");
    sg_scene s;
    if (!build(&s, &o)) return;
    CHECK_EQ_INT(s.nprim, 1);
    CHECK_EQ_INT(s.prim[0].nvert, 4);
    CHECK_EQ_INT(s.prim[0].nidx, 6);
    CHECK_NEAR(s.prim[0].nrm[1], 1.0, 0);
    sg_scene_free(&s);
    for (int n = 1; n <= 6; n++) {
        o = default_options("box-n");
        o.n = n;
        if (!build(&s, &o)) return;
        CHECK_EQ_INT(s.prim[0].nvert, 4 * n);
        double sum[3], area;
        mesh_area_normal(&s, 0, sum, &area);
        CHECK_NEAR(area, n, 1e-9);
        if (n == 6)
            for (int k = 0; k < 3; k++) CHECK_NEAR(sum[k], 0.0, 1e-9);
        sg_scene_free(&s);
    }
    o = default_options("no-such");
    radm_error err = {0};
    CHECK_EQ_INT(sg_build(&s, &o, &err), RADM_ERROR_INVALID_ARGUMENT);
    CHECK(strstr(err.message, "no-such") != NULL);
}


/* Written files: the GLB header and chunks agree with the file, the .bin
 * matches the byteLength the JSON declares, and usage errors exit 2. */
static void test_written_files(void)
{
    char glb[512], gltf[512], bin[512];
    snprintf(glb, sizeof glb, "%s/scenegen_geometry_cornell.glb", RADM_BINARY_ROOT);
    snprintf(gltf, sizeof gltf, "%s/scenegen_geometry_cornell.gltf", RADM_BINARY_ROOT);
    snprintf(bin, sizeof bin, "%s/scenegen_geometry_cornell.bin", RADM_BINARY_ROOT);
    char *argv1[] = {"radm-scenegen", "cornell", "-o", glb, NULL};
    CHECK_EQ_INT(sg_main(4, argv1), 0);
    char *argv2[] = {"radm-scenegen", "cornell", "-o", gltf, NULL};
    CHECK_EQ_INT(sg_main(4, argv2), 0);
    size_t n = 0, nb = 0, nj = 0;
    unsigned char *d = radm_test_slurp(glb, &n);
    CHECK(d != NULL);
    if (d) {
        CHECK(n >= 28 && memcmp(d, "glTF", 4) == 0);
        uint32_t total = (uint32_t)d[8] | (uint32_t)d[9] << 8 | (uint32_t)d[10] << 16 | (uint32_t)d[11] << 24;
        uint32_t jl = (uint32_t)d[12] | (uint32_t)d[13] << 8 | (uint32_t)d[14] << 16 | (uint32_t)d[15] << 24;
        CHECK_EQ_INT(total, n);
        CHECK_EQ_INT(jl % 4, 0);
        CHECK(memcmp(d + 16, "JSON", 4) == 0);
        CHECK(20 + jl + 8 <= n && memcmp(d + 20 + jl + 4, "BIN", 4) == 0);
        free(d);
    }
    unsigned char *b = radm_test_slurp(bin, &nb), *j = radm_test_slurp(gltf, &nj);
    CHECK(b != NULL && j != NULL);
    if (b && j) {
        char want[160];
        snprintf(want, sizeof want, "\"buffers\":[{\"byteLength\":%zu,\"uri\":\"scenegen_geometry_cornell.bin\"", nb);
        j[nj < (1 << 20) ? nj : (1 << 20) - 1] = 0;
        CHECK_MSG(strstr((char *)j, want) != NULL, "the .gltf does not declare %s", want);
        CHECK(strstr((char *)j, "\"emissiveStrength\":17") != NULL);
    }
    free(b);
    free(j);
    char *argv3[] = {"radm-scenegen", "cornell", "--albedo", "2", "-o", gltf, NULL};
    CHECK_EQ_INT(sg_main(6, argv3), 2);
    char *argv4[] = {"radm-scenegen", "cornell", "--grey", "--albedo", "0.5", "-o", gltf, NULL};
    CHECK_EQ_INT(sg_main(7, argv4), 2);
}

RADM_TESTS(test_cornell_bounds_and_walls, test_cornell_blocks, test_cornell_light, test_cornell_scaled_and_grey,
           test_closed_box, test_two_rooms, test_tiny_scenes, test_written_files)
