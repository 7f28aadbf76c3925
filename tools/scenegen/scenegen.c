/* radm-scenegen: writes the built-in Cornell box and the stress scenes of the
 * tests as glTF 2.0 (.gltf + .bin, .gltf with a data: URI, or .glb).
 *
 *     radm-scenegen KIND -o OUT.gltf|OUT.glb [options]
 *
 * The JSON text and the binary buffer are written here by hand (no JSON
 * library): the output is a pure function of the arguments, so the committed
 * examples/cornell/ can be compared byte for byte with a fresh run. Files are
 * written atomically (temp file in the same folder, fsync, rename).
 *
 * Geometry facts (examples/cornell/README.md): the Cornell box in
 * millimetres, y up, open at z = 0. Coordinates are kept as integer tenths of
 * a millimetre and turned into metres times --scale only when written, so the
 * same numbers come out on every machine.
 *
 * Every surface is a planar convex quad, two indexed triangles, flat normals
 * per vertex, wound counter-clockwise seen from the side its normal points to
 * (the inside of the room). Materials are diffuse (metallic 0, roughness 1);
 * an emitter's colour is split into emissiveFactor (max component 1) and
 * KHR_materials_emissive_strength (the rest).
 *
 * The test tests/scenes/scenegen_geometry.c includes this file with
 * RADM_SCENEGEN_NO_MAIN defined to check the scene it builds in memory. */
#include <errno.h>
#include <fcntl.h>
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "radm/result.h"

#include "radm_common.h" /* radm_cross3 */

#define SG_MAX_MATERIALS 8
#define SG_MAX_PRIMS     16
#define SG_MAX_MESHES    8

typedef struct sg_rgb {
    double r, g, b;
} sg_rgb;

typedef struct sg_material {
    char name[32];
    sg_rgb base;     /* linear diffuse albedo */
    sg_rgb emission; /* emitted radiance; all zero when not an emitter */
} sg_material;

/* One glTF primitive: its own vertices and indices, one material. */
typedef struct sg_prim {
    int material;
    float *pos, *nrm; /* 3 floats per vertex */
    uint32_t nvert, cap_vert;
    uint16_t *idx;
    uint32_t nidx, cap_idx;
} sg_prim;

typedef struct sg_mesh {
    char name[32];
    int first_prim, nprims;
} sg_mesh;

typedef struct sg_scene {
    sg_material mat[SG_MAX_MATERIALS];
    int nmat;
    sg_prim prim[SG_MAX_PRIMS];
    int nprim;
    sg_mesh mesh[SG_MAX_MESHES];
    int nmesh;
    int has_camera;
    double cam_pos[3], cam_yfov, cam_znear, cam_zfar;
    int has_point;
    double point_pos[3];
    sg_rgb point_color; /* max component 1 */
    double point_intensity;
    char args[512]; /* the arguments that made it, for asset.extras */
    int oom;        /* an allocation failed while building */
} sg_scene;

typedef enum sg_light { SG_LIGHT_DEFAULT, SG_LIGHT_NONE, SG_LIGHT_EMISSIVE, SG_LIGHT_POINT } sg_light;

typedef struct sg_options {
    const char *kind;
    const char *out;
    double scale;    /* factor on the metre model */
    int grey;        /* albedos -> luminance-equal grey */
    double albedo;   /* < 0: kind's default */
    double emission; /* multiplier on the kind's default emission */
    double size;     /* room edge in metres (before scale); < 0: default 1 */
    double wall;     /* two-rooms: gap between the rooms in metres (before scale) */
    int n;           /* box-n: number of faces */
    sg_light light;
    int embed;
} sg_options;

/* ---------------------------------------------------------------- geometry */

static int sg_reserve(sg_prim *p, uint32_t addv, uint32_t addi)
{
    if (p->nvert + addv > p->cap_vert) {
        uint32_t cap = p->cap_vert ? p->cap_vert * 2 : 64;
        while (cap < p->nvert + addv) cap *= 2;
        float *np = realloc(p->pos, (size_t)cap * 3 * sizeof(float));
        if (!np) return 0;
        p->pos = np;
        float *nn = realloc(p->nrm, (size_t)cap * 3 * sizeof(float));
        if (!nn) return 0;
        p->nrm = nn;
        p->cap_vert = cap;
    }
    if (p->nidx + addi > p->cap_idx) {
        uint32_t cap = p->cap_idx ? p->cap_idx * 2 : 96;
        while (cap < p->nidx + addi) cap *= 2;
        uint16_t *ni = realloc(p->idx, (size_t)cap * sizeof(uint16_t));
        if (!ni) return 0;
        p->idx = ni;
        p->cap_idx = cap;
    }
    return 1;
}


/* Adds the planar convex quad q (corners in order around it) to p, facing the
 * side hint points to: the corner order is reversed if needed so that the
 * triangles are counter-clockwise seen from there, and the flat normal is the
 * unit normal of that side. */
static void sg_add_quad(sg_scene *s, int prim, double q[4][3], const double hint[3])
{
    sg_prim *p = &s->prim[prim];
    if (s->oom || !sg_reserve(p, 4, 6)) {
        s->oom = 1;
        return;
    }
    double e1[3], e2[3], n[3];
    for (int k = 0; k < 3; k++) {
        e1[k] = q[1][k] - q[0][k];
        e2[k] = q[2][k] - q[0][k];
    }
    radm_cross3(e1, e2, n);
    int flip = n[0] * hint[0] + n[1] * hint[1] + n[2] * hint[2] < 0;
    double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (int k = 0; k < 3; k++) n[k] = (flip ? -n[k] : n[k]) / len;
    static const int order_ccw[4] = {0, 1, 2, 3}, order_flip[4] = {0, 3, 2, 1};
    const int *order = flip ? order_flip : order_ccw;
    uint16_t base = (uint16_t)p->nvert;
    for (int v = 0; v < 4; v++) {
        for (int k = 0; k < 3; k++) {
            /* + 0.0 turns -0 into 0 so the text never says "-0". */
            p->pos[(p->nvert + (uint32_t)v) * 3 + (uint32_t)k] = (float)q[order[v]][k] + 0.0f;
            p->nrm[(p->nvert + (uint32_t)v) * 3 + (uint32_t)k] = (float)n[k] + 0.0f;
        }
    }
    p->nvert += 4;
    static const uint16_t tri[6] = {0, 1, 2, 0, 2, 3};
    for (int i = 0; i < 6; i++) p->idx[p->nidx++] = (uint16_t)(base + tri[i]);
}

static int sg_add_material(sg_scene *s, const char *name, sg_rgb base, sg_rgb emission)
{
    sg_material *m = &s->mat[s->nmat];
    snprintf(m->name, sizeof m->name, "%s", name);
    m->base = base;
    m->emission = emission;
    return s->nmat++;
}

static int sg_add_prim(sg_scene *s, int material)
{
    sg_prim *p = &s->prim[s->nprim];
    memset(p, 0, sizeof *p);
    p->material = material;
    return s->nprim++;
}

/* A mesh owning the next nprims primitives added (they must follow). */
static void sg_add_mesh(sg_scene *s, const char *name, int first_prim, int nprims)
{
    sg_mesh *m = &s->mesh[s->nmesh++];
    snprintf(m->name, sizeof m->name, "%s", name);
    m->first_prim = first_prim;
    m->nprims = nprims;
}

enum { SG_FLOOR, SG_CEILING, SG_BACK, SG_FRONT, SG_XLO, SG_XHI, SG_NFACES };

/* The six faces of the box [lo, hi], facing inward; face f goes to primitive
 * prims[f], or is left out when prims[f] < 0. */
static void sg_add_box_inside(sg_scene *s, const int prims[SG_NFACES], const double lo[3], const double hi[3])
{
    for (int f = 0; f < SG_NFACES; f++) {
        if (prims[f] < 0) continue;
        int axis = f == SG_FLOOR || f == SG_CEILING ? 1 : f == SG_BACK || f == SG_FRONT ? 2 : 0;
        int at_hi = f == SG_CEILING || f == SG_BACK || f == SG_XHI;
        int u = (axis + 1) % 3, v = (axis + 2) % 3;
        double q[4][3], hint[3] = {0, 0, 0};
        static const int cu[4] = {0, 1, 1, 0}, cv[4] = {0, 0, 1, 1};
        for (int c = 0; c < 4; c++) {
            q[c][axis] = at_hi ? hi[axis] : lo[axis];
            q[c][u] = cu[c] ? hi[u] : lo[u];
            q[c][v] = cv[c] ? hi[v] : lo[v];
        }
        hint[axis] = at_hi ? -1.0 : 1.0;
        sg_add_quad(s, prims[f], q, hint);
    }
}

/* A horizontal rectangle x0..x1 by z0..z1 at height y, facing hint_y. */
static void sg_add_hrect(sg_scene *s, int prim, double x0, double x1, double z0, double z1, double y, double hint_y)
{
    double q[4][3] = {{x0, y, z0}, {x1, y, z0}, {x1, y, z1}, {x0, y, z1}};
    double hint[3] = {0, hint_y, 0};
    sg_add_quad(s, prim, q, hint);
}

/* tenths of a millimetre -> metres times scale */
static double sg_tmm(int tenths, double scale) { return (double)tenths * scale / 10000.0; }

/* A Cornell block: the top corners (tenths of a mm, in order around the top)
 * and its height; four sides and the top, facing away from the block. */
static void sg_add_block(sg_scene *s, int prim, const int top[4][2], int height, double scale)
{
    double cx = 0, cz = 0;
    for (int i = 0; i < 4; i++) {
        cx += sg_tmm(top[i][0], scale) / 4;
        cz += sg_tmm(top[i][1], scale) / 4;
    }
    double h = sg_tmm(height, scale);
    for (int i = 0; i < 4; i++) {
        int j = (i + 1) % 4;
        double xi = sg_tmm(top[i][0], scale), zi = sg_tmm(top[i][1], scale);
        double xj = sg_tmm(top[j][0], scale), zj = sg_tmm(top[j][1], scale);
        double q[4][3] = {{xi, 0, zi}, {xj, 0, zj}, {xj, h, zj}, {xi, h, zi}};
        double hint[3] = {(xi + xj) / 2 - cx, 0, (zi + zj) / 2 - cz};
        sg_add_quad(s, prim, q, hint);
    }
    double q[4][3];
    for (int i = 0; i < 4; i++) {
        q[i][0] = sg_tmm(top[i][0], scale);
        q[i][1] = h;
        q[i][2] = sg_tmm(top[i][1], scale);
    }
    double up[3] = {0, 1, 0};
    sg_add_quad(s, prim, q, up);
}

static sg_rgb sg_grey(double a)
{
    sg_rgb c = {a, a, a};
    return c;
}

/* The grey of equal luminance (Rec. 709 / sRGB primaries, linear). */
static sg_rgb sg_luminance_grey(sg_rgb c) { return sg_grey(0.2126 * c.r + 0.7152 * c.g + 0.0722 * c.b); }

static sg_rgb sg_albedo_for(const sg_options *o, sg_rgb measured)
{
    if (o->albedo >= 0) return sg_grey(o->albedo);
    if (o->grey) return sg_luminance_grey(measured);
    return measured;
}

static sg_rgb sg_scaled(sg_rgb c, double k)
{
    sg_rgb r = {c.r * k, c.g * k, c.b * k};
    return r;
}

static double sg_max3(sg_rgb c)
{
    double m = c.r > c.g ? c.r : c.g;
    return m > c.b ? m : c.b;
}

/* The light of a room [lo, hi]: an emissive square (a fifth of the room's
 * width and depth) a ten-thousandth of the room's height below its ceiling,
 * facing down; or a point light at the room's centre with the same total
 * power (Phi = pi * L * A for the patch, I = Phi / (4 pi) for the point). */
static void sg_add_room_light(sg_scene *s, sg_light light, const double lo[3], const double hi[3], sg_rgb radiance,
                              sg_rgb base)
{
    double w = (hi[0] - lo[0]) / 5, d = (hi[2] - lo[2]) / 5;
    double cx = (lo[0] + hi[0]) / 2, cz = (lo[2] + hi[2]) / 2;
    if (light == SG_LIGHT_EMISSIVE) {
        int m = sg_add_material(s, "light", base, radiance);
        int p = sg_add_prim(s, m);
        sg_add_hrect(s, p, cx - w / 2, cx + w / 2, cz - d / 2, cz + d / 2, hi[1] - (hi[1] - lo[1]) * 1e-4, -1.0);
        sg_add_mesh(s, "light", p, 1);
    } else if (light == SG_LIGHT_POINT) {
        double mx = sg_max3(radiance);
        s->has_point = 1;
        s->point_pos[0] = cx;
        s->point_pos[1] = (lo[1] + hi[1]) / 2;
        s->point_pos[2] = cz;
        s->point_color = mx > 0 ? sg_scaled(radiance, 1.0 / mx) : sg_grey(1.0);
        s->point_intensity = mx * w * d / 4;
    }
}

/* A camera inside the room [lo, hi], a tenth of its depth behind the front
 * wall, looking at the back wall (+z). */
static void sg_room_camera(sg_scene *s, const double lo[3], const double hi[3])
{
    double depth = hi[2] - lo[2];
    s->has_camera = 1;
    s->cam_pos[0] = (lo[0] + hi[0]) / 2;
    s->cam_pos[1] = (lo[1] + hi[1]) / 2;
    s->cam_pos[2] = lo[2] + depth / 10;
    s->cam_yfov = 1.2;
    s->cam_znear = depth / 1000;
    s->cam_zfar = depth * 10;
}

static void sg_build_cornell(sg_scene *s, const sg_options *o)
{
    const double k = o->scale;
    const sg_rgb white = {0.725, 0.71, 0.68}, red = {0.63, 0.065, 0.05}, green = {0.14, 0.45, 0.091};
    const sg_rgb emission = {17.0, 12.0, 4.0};
    int mw = sg_add_material(s, "white", sg_albedo_for(o, white), sg_grey(0));
    int mr = sg_add_material(s, "red", sg_albedo_for(o, red), sg_grey(0));
    int mg = sg_add_material(s, "green", sg_albedo_for(o, green), sg_grey(0));

    /* Walls: x 0..556, y 0..548.8, z 0..559.2 mm, open at z = 0. The
     * measured red wall leans from x = 552.8 (floor, front) to 556; it is
     * taken as the plane x = 556, which the floor and ceiling (x 0..556)
     * meet exactly, so the room is closed but for its front. */
    int pw = sg_add_prim(s, mw), pr = sg_add_prim(s, mr), pg = sg_add_prim(s, mg);
    const int faces[SG_NFACES] = {pw, pw, pw, -1, pg, pr};
    const double lo[3] = {0, 0, 0};
    const double hi[3] = {sg_tmm(5560, k), sg_tmm(5488, k), sg_tmm(5592, k)};
    sg_add_box_inside(s, faces, lo, hi);
    sg_add_mesh(s, "walls", pw, 3);

    static const int short_top[4][2] = {{1300, 650}, {820, 2250}, {2400, 2720}, {2900, 1140}};
    static const int tall_top[4][2] = {{4230, 2470}, {2650, 2960}, {3140, 4560}, {4720, 4060}};
    int ps = sg_add_prim(s, mw);
    sg_add_block(s, ps, short_top, 1650, k);
    sg_add_mesh(s, "short_block", ps, 1);
    int pt = sg_add_prim(s, mw);
    sg_add_block(s, pt, tall_top, 3300, k);
    sg_add_mesh(s, "tall_block", pt, 1);

    sg_rgb radiance = sg_scaled(emission, o->emission);
    if (o->light == SG_LIGHT_POINT) {
        /* Same power as the ceiling light (130 x 105 mm), from its centre
         * lowered to mid-height of the room's upper half. */
        double a = sg_tmm(1300, k) * sg_tmm(1050, k), mx = sg_max3(radiance);
        s->has_point = 1;
        s->point_pos[0] = sg_tmm(2780, k);
        s->point_pos[1] = sg_tmm(4116, k);
        s->point_pos[2] = sg_tmm(2795, k);
        s->point_color = mx > 0 ? sg_scaled(radiance, 1.0 / mx) : sg_grey(1.0);
        s->point_intensity = mx * a / 4;
    } else if (o->light != SG_LIGHT_NONE) {
        /* The ceiling light x 213..343, z 227..332, 0.1 mm below the
         * ceiling (y = 548.7), facing down. */
        int ml = sg_add_material(s, "light", sg_albedo_for(o, white), radiance);
        int pl = sg_add_prim(s, ml);
        sg_add_hrect(s, pl, sg_tmm(2130, k), sg_tmm(3430, k), sg_tmm(2270, k), sg_tmm(3320, k), sg_tmm(5487, k), -1.0);
        sg_add_mesh(s, "light", pl, 1);
    }

    /* The measured camera: at (278, 273, -800) mm looking along +z, a 35 mm
     * lens on a 25 mm square film: yfov = 2 atan(12.5 / 35). */
    s->has_camera = 1;
    s->cam_pos[0] = sg_tmm(2780, k);
    s->cam_pos[1] = sg_tmm(2730, k);
    s->cam_pos[2] = sg_tmm(-8000, k);
    s->cam_yfov = 2.0 * atan(12.5 / 35.0);
    s->cam_znear = sg_tmm(100, k);
    s->cam_zfar = sg_tmm(100000, k);
}

static double sg_size(const sg_options *o) { return (o->size > 0 ? o->size : 1.0) * o->scale; }

static double sg_albedo_or(const sg_options *o, double dflt) { return o->albedo >= 0 ? o->albedo : dflt; }

/* A closed cube room; "black" is the same with every albedo 0. */
static void sg_build_closed_box(sg_scene *s, const sg_options *o, int black)
{
    double L = sg_size(o), a = black ? 0.0 : sg_albedo_or(o, 0.9);
    int m = sg_add_material(s, "wall", sg_grey(a), sg_grey(0));
    int p = sg_add_prim(s, m);
    const int faces[SG_NFACES] = {p, p, p, p, p, p};
    const double lo[3] = {0, 0, 0}, hi[3] = {L, L, L};
    sg_add_box_inside(s, faces, lo, hi);
    sg_add_mesh(s, "room", p, 1);
    sg_add_room_light(s, o->light == SG_LIGHT_DEFAULT ? SG_LIGHT_EMISSIVE : o->light, lo, hi, sg_grey(o->emission),
                      sg_grey(a));
    sg_room_camera(s, lo, hi);
}

/* Two closed cube rooms side by side along x, the left one lit, the right
 * one sealed and dark; the wall between them is two faces `wall` apart
 * (default 1 mm, thinner than any sensible voxel). */
static void sg_build_two_rooms(sg_scene *s, const sg_options *o)
{
    double L = sg_size(o), t = (o->wall > 0 ? o->wall : 0.001) * o->scale;
    double a = sg_albedo_or(o, 0.9);
    int m = sg_add_material(s, "wall", sg_grey(a), sg_grey(0));
    int pl = sg_add_prim(s, m);
    const int fl[SG_NFACES] = {pl, pl, pl, pl, pl, pl};
    const double lo1[3] = {0, 0, 0}, hi1[3] = {L, L, L};
    sg_add_box_inside(s, fl, lo1, hi1);
    sg_add_mesh(s, "left_room", pl, 1);
    int pr = sg_add_prim(s, m);
    const int fr[SG_NFACES] = {pr, pr, pr, pr, pr, pr};
    const double lo2[3] = {L + t, 0, 0}, hi2[3] = {2 * L + t, L, L};
    sg_add_box_inside(s, fr, lo2, hi2);
    sg_add_mesh(s, "right_room", pr, 1);
    sg_add_room_light(s, o->light == SG_LIGHT_DEFAULT ? SG_LIGHT_EMISSIVE : o->light, lo1, hi1, sg_grey(o->emission),
                      sg_grey(a));
    sg_room_camera(s, lo1, hi1);
}

/* One square L x L on the floor plane y = 0, facing up (+y). */
static void sg_build_single_quad(sg_scene *s, const sg_options *o)
{
    double L = sg_size(o);
    int m = sg_add_material(s, "surface", sg_grey(sg_albedo_or(o, 0.9)), sg_grey(0));
    int p = sg_add_prim(s, m);
    sg_add_hrect(s, p, 0, L, 0, L, 0, 1.0);
    sg_add_mesh(s, "quad", p, 1);
    const double lo[3] = {0, 0, 0}, hi[3] = {L, L, L};
    sg_add_room_light(s, o->light == SG_LIGHT_DEFAULT ? SG_LIGHT_NONE : o->light, lo, hi, sg_grey(o->emission),
                      sg_grey(sg_albedo_or(o, 0.9)));
}

/* The first n inward faces of the cube [0, L]^3 in the order floor, back,
 * x = 0, x = L, ceiling, front: n = 5 is a box open at the front, 6 closed. */
static void sg_build_box_n(sg_scene *s, const sg_options *o)
{
    double L = sg_size(o), a = sg_albedo_or(o, 0.9);
    int m = sg_add_material(s, "wall", sg_grey(a), sg_grey(0));
    int p = sg_add_prim(s, m);
    static const int order[SG_NFACES] = {SG_FLOOR, SG_BACK, SG_XLO, SG_XHI, SG_CEILING, SG_FRONT};
    int faces[SG_NFACES] = {-1, -1, -1, -1, -1, -1};
    for (int i = 0; i < o->n; i++) faces[order[i]] = p;
    const double lo[3] = {0, 0, 0}, hi[3] = {L, L, L};
    sg_add_box_inside(s, faces, lo, hi);
    sg_add_mesh(s, "box", p, 1);
    sg_add_room_light(s, o->light == SG_LIGHT_DEFAULT ? SG_LIGHT_NONE : o->light, lo, hi, sg_grey(o->emission),
                      sg_grey(a));
}

static void sg_scene_free(sg_scene *s)
{
    for (int i = 0; i < s->nprim; i++) {
        free(s->prim[i].pos);
        free(s->prim[i].nrm);
        free(s->prim[i].idx);
    }
    memset(s, 0, sizeof *s);
}

/* Builds the scene of o->kind; RADM_ERROR_INVALID_ARGUMENT for an unknown
 * kind, RADM_ERROR_OUT_OF_MEMORY if an allocation failed. */
static radm_result sg_build(sg_scene *s, const sg_options *o, radm_error *err)
{
    memset(s, 0, sizeof *s);
    if (strcmp(o->kind, "cornell") == 0)
        sg_build_cornell(s, o);
    else if (strcmp(o->kind, "closed-box") == 0)
        sg_build_closed_box(s, o, 0);
    else if (strcmp(o->kind, "black") == 0)
        sg_build_closed_box(s, o, 1);
    else if (strcmp(o->kind, "two-rooms") == 0)
        sg_build_two_rooms(s, o);
    else if (strcmp(o->kind, "single-quad") == 0)
        sg_build_single_quad(s, o);
    else if (strcmp(o->kind, "box-n") == 0)
        sg_build_box_n(s, o);
    else
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "KIND", UINT64_MAX, "unknown scene kind '%s'",
                              o->kind);
    if (s->oom) {
        sg_scene_free(s);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "geometry", UINT64_MAX,
                              "out of memory building the scene");
    }
    return RADM_OK;
}

/* ------------------------------------------------------------ byte buffers */

typedef struct sg_buf {
    unsigned char *data;
    size_t len, cap;
    int oom;
} sg_buf;

static void sg_put(sg_buf *b, const void *p, size_t n)
{
    if (b->oom) return;
    if (b->len + n > b->cap) {
        size_t cap = b->cap ? b->cap : 4096;
        while (cap < b->len + n) cap *= 2;
        unsigned char *d = realloc(b->data, cap);
        if (!d) {
            b->oom = 1;
            return;
        }
        b->data = d;
        b->cap = cap;
    }
    memcpy(b->data + b->len, p, n);
    b->len += n;
}

static void sg_pad(sg_buf *b, unsigned char with)
{
    while (b->len % 4 != 0) sg_put(b, &with, 1);
}

#if defined(__GNUC__)
__attribute__((format(printf, 2, 3)))
#endif
static void
sg_printf(sg_buf *b, const char *fmt, ...)
{
    char small[512];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(small, sizeof small, fmt, ap);
    va_end(ap);
    if (n < 0) {
        b->oom = 1;
        return;
    }
    if ((size_t)n < sizeof small) {
        sg_put(b, small, (size_t)n);
        return;
    }
    char *big = malloc((size_t)n + 1);
    if (!big) {
        b->oom = 1;
        return;
    }
    va_start(ap, fmt);
    vsnprintf(big, (size_t)n + 1, fmt, ap);
    va_end(ap);
    sg_put(b, big, (size_t)n);
    free(big);
}

static void sg_put_f32le(sg_buf *b, float f)
{
    uint32_t u;
    memcpy(&u, &f, 4);
    unsigned char c[4] = {(unsigned char)u, (unsigned char)(u >> 8), (unsigned char)(u >> 16),
                          (unsigned char)(u >> 24)};
    sg_put(b, c, 4);
}

static void sg_put_u16le(sg_buf *b, uint16_t v)
{
    unsigned char c[2] = {(unsigned char)v, (unsigned char)(v >> 8)};
    sg_put(b, c, 2);
}

static void sg_put_u32le(sg_buf *b, uint32_t v)
{
    unsigned char c[4] = {(unsigned char)v, (unsigned char)(v >> 8), (unsigned char)(v >> 16),
                          (unsigned char)(v >> 24)};
    sg_put(b, c, 4);
}

/* ------------------------------------------------------------- JSON text */

/* The shortest decimal that reads back as the same double: the same text on
 * every machine with a correctly rounding printf/strtod (glibc). */
static void sg_num(sg_buf *b, double v)
{
    char t[40];
    v += 0.0; /* no "-0" */
    if (v == floor(v) && fabs(v) < 1e15) {
        sg_printf(b, "%.0f", v); /* 10, not 1e+01 */
        return;
    }
    for (int prec = 1; prec <= 17; prec++) {
        snprintf(t, sizeof t, "%.*g", prec, v);
        if (strtod(t, NULL) == v) break;
    }
    sg_printf(b, "%s", t);
}

/* The shortest decimal that a reader parsing to double and rounding to float
 * turns back into exactly f (accessor min/max must equal the data). */
static void sg_num_f32(sg_buf *b, float f)
{
    char t[40];
    if (f == floorf(f) && fabsf(f) < 1e15f) {
        sg_printf(b, "%.0f", (double)f + 0.0);
        return;
    }
    for (int prec = 1; prec <= 17; prec++) {
        snprintf(t, sizeof t, "%.*g", prec, (double)f + 0.0);
        if ((float)strtod(t, NULL) == f) break;
    }
    sg_printf(b, "%s", t);
}

static void sg_str(sg_buf *b, const char *s)
{
    sg_put(b, "\"", 1);
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\')
            sg_printf(b, "\\%c", c);
        else if (c < 0x20)
            sg_printf(b, "\\u%04x", c);
        else
            sg_put(b, &c, 1);
    }
    sg_put(b, "\"", 1);
}

static void sg_vec3(sg_buf *b, double x, double y, double z)
{
    sg_put(b, "[", 1);
    sg_num(b, x);
    sg_put(b, ",", 1);
    sg_num(b, y);
    sg_put(b, ",", 1);
    sg_num(b, z);
    sg_put(b, "]", 1);
}

static void sg_base64(sg_buf *b, const unsigned char *d, size_t n)
{
    static const char tab[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    for (size_t i = 0; i < n; i += 3) {
        uint32_t v = (uint32_t)d[i] << 16;
        if (i + 1 < n) v |= (uint32_t)d[i + 1] << 8;
        if (i + 2 < n) v |= d[i + 2];
        char o[4] = {tab[(v >> 18) & 63], tab[(v >> 12) & 63], i + 1 < n ? tab[(v >> 6) & 63] : '=',
                     i + 2 < n ? tab[v & 63] : '='};
        sg_put(b, o, 4);
    }
}

/* Percent-encodes a file name for a relative URI. */
static void sg_uri(sg_buf *b, const char *name)
{
    for (; *name; name++) {
        unsigned char c = (unsigned char)*name;
        if ((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' || c == '.' ||
            c == '_' || c == '~')
            sg_put(b, &c, 1);
        else
            sg_printf(b, "%%%02X", c);
    }
}

typedef enum sg_buffer_mode { SG_BUFFER_FILE, SG_BUFFER_EMBED, SG_BUFFER_GLB } sg_buffer_mode;

/* Where each primitive's positions, normals and indices lie in the binary buffer. */
typedef struct sg_views {
    size_t off[SG_MAX_PRIMS][3], len[SG_MAX_PRIMS][3];
} sg_views;

/* Fills bin in sg_serialise's layout and notes where each view lies. */
static void sg_layout_bin(const sg_scene *s, sg_buf *bin, sg_views *v)
{
    for (int i = 0; i < s->nprim; i++) {
        const sg_prim *p = &s->prim[i];
        v->off[i][0] = bin->len;
        for (uint32_t k = 0; k < p->nvert * 3; k++) sg_put_f32le(bin, p->pos[k]);
        v->len[i][0] = bin->len - v->off[i][0];
        v->off[i][1] = bin->len;
        for (uint32_t k = 0; k < p->nvert * 3; k++) sg_put_f32le(bin, p->nrm[k]);
        v->len[i][1] = bin->len - v->off[i][1];
        v->off[i][2] = bin->len;
        for (uint32_t k = 0; k < p->nidx; k++) sg_put_u16le(bin, p->idx[k]);
        v->len[i][2] = bin->len - v->off[i][2];
        sg_pad(bin, 0);
    }
}

/* asset, extensionsUsed and the point light's KHR_lights_punctual entry. */
static void sg_json_asset(const sg_scene *s, sg_buf *json)
{
    int emissive_strength = 0;
    for (int i = 0; i < s->nmat; i++)
        if (sg_max3(s->mat[i].emission) > 1.0) emissive_strength = 1;

    sg_printf(json,
              "{\n\"asset\":{\"version\":\"2.0\",\"generator\":\"radm-scenegen\","
              "\"extras\":{\"radm_scenegen\":");
    sg_str(json, s->args);
    sg_printf(json, ",\"units\":\"metres\"}},\n");
    if (emissive_strength || s->has_point) {
        sg_printf(json, "\"extensionsUsed\":[");
        if (emissive_strength) sg_printf(json, "\"KHR_materials_emissive_strength\"%s", s->has_point ? "," : "");
        if (s->has_point) sg_printf(json, "\"KHR_lights_punctual\"");
        sg_printf(json, "],\n");
    }
    if (s->has_point) {
        sg_printf(json,
                  "\"extensions\":{\"KHR_lights_punctual\":{\"lights\":[{\"name\":\"light\","
                  "\"type\":\"point\",\"color\":");
        sg_vec3(json, s->point_color.r, s->point_color.g, s->point_color.b);
        sg_printf(json, ",\"intensity\":");
        sg_num(json, s->point_intensity);
        sg_printf(json, "}]}},\n");
    }
}

/* The scene and its nodes. */
static void sg_json_nodes(const sg_scene *s, sg_buf *json)
{
    /* nodes: one per mesh, then the camera, then the point light */
    int nnodes = s->nmesh + s->has_camera + s->has_point;
    sg_printf(json, "\"scene\":0,\n\"scenes\":[{\"name\":\"scene\",\"nodes\":[");
    for (int i = 0; i < nnodes; i++) sg_printf(json, "%s%d", i ? "," : "", i);
    sg_printf(json, "]}],\n\"nodes\":[\n");
    for (int i = 0; i < s->nmesh; i++) {
        sg_printf(json, "{\"name\":");
        sg_str(json, s->mesh[i].name);
        sg_printf(json, ",\"mesh\":%d}%s\n", i, i + 1 < nnodes ? "," : "");
    }
    if (s->has_camera) {
        /* glTF cameras look down their local -z; a half turn about y makes
         * that +z (and puts x = 0 on the right, the Cornell view). */
        sg_printf(json, "{\"name\":\"camera\",\"camera\":0,\"rotation\":[0,1,0,0],\"translation\":");
        sg_vec3(json, s->cam_pos[0], s->cam_pos[1], s->cam_pos[2]);
        sg_printf(json, "}%s\n", s->has_point ? "," : "");
    }
    if (s->has_point) {
        sg_printf(json, "{\"name\":\"light\",\"translation\":");
        sg_vec3(json, s->point_pos[0], s->point_pos[1], s->point_pos[2]);
        sg_printf(json, ",\"extensions\":{\"KHR_lights_punctual\":{\"light\":0}}}\n");
    }
    sg_printf(json, "],\n");
}

static void sg_json_cameras(const sg_scene *s, sg_buf *json)
{
    if (s->has_camera) {
        sg_printf(json,
                  "\"cameras\":[{\"name\":\"camera\",\"type\":\"perspective\",\"perspective\":"
                  "{\"aspectRatio\":1,\"yfov\":");
        sg_num(json, s->cam_yfov);
        sg_printf(json, ",\"znear\":");
        sg_num(json, s->cam_znear);
        sg_printf(json, ",\"zfar\":");
        sg_num(json, s->cam_zfar);
        sg_printf(json, "}}],\n");
    }
}

/* One mesh per name, its primitives pointing at their three accessors each. */
static void sg_json_meshes(const sg_scene *s, sg_buf *json)
{
    sg_printf(json, "\"meshes\":[\n");
    for (int i = 0; i < s->nmesh; i++) {
        const sg_mesh *m = &s->mesh[i];
        sg_printf(json, "{\"name\":");
        sg_str(json, m->name);
        sg_printf(json, ",\"primitives\":[");
        for (int j = 0; j < m->nprims; j++) {
            int p = m->first_prim + j;
            sg_printf(json,
                      "%s{\"attributes\":{\"POSITION\":%d,\"NORMAL\":%d},\"indices\":%d,"
                      "\"material\":%d,\"mode\":4}",
                      j ? "," : "", 3 * p, 3 * p + 1, 3 * p + 2, s->prim[p].material);
        }
        sg_printf(json, "]}%s\n", i + 1 < s->nmesh ? "," : "");
    }
    sg_printf(json, "],\n");
}

static void sg_json_materials(const sg_scene *s, sg_buf *json)
{
    sg_printf(json, "\"materials\":[\n");
    for (int i = 0; i < s->nmat; i++) {
        const sg_material *m = &s->mat[i];
        sg_printf(json, "{\"name\":");
        sg_str(json, m->name);
        sg_printf(json, ",\"pbrMetallicRoughness\":{\"baseColorFactor\":[");
        sg_num(json, m->base.r);
        sg_put(json, ",", 1);
        sg_num(json, m->base.g);
        sg_put(json, ",", 1);
        sg_num(json, m->base.b);
        sg_printf(json, ",1],\"metallicFactor\":0,\"roughnessFactor\":1}");
        double mx = sg_max3(m->emission);
        if (mx > 0) {
            /* emissiveFactor is at most 1: a brighter emission keeps its colour
             * there and the rest in KHR_materials_emissive_strength */
            sg_rgb f = mx > 1.0 ? sg_scaled(m->emission, 1.0 / mx) : m->emission;
            sg_printf(json, ",\"emissiveFactor\":");
            sg_vec3(json, f.r, f.g, f.b);
            if (mx > 1.0) {
                sg_printf(json,
                          ",\"extensions\":{\"KHR_materials_emissive_strength\":"
                          "{\"emissiveStrength\":");
                sg_num(json, mx);
                sg_printf(json, "}}");
            }
        }
        sg_printf(json, "}%s\n", i + 1 < s->nmat ? "," : "");
    }
    sg_printf(json, "],\n");
}

/* Three floats as a JSON array, each the shortest that reads back as itself. */
static void sg_f32_list3(sg_buf *b, const float *v)
{
    sg_put(b, "[", 1);
    for (int k = 0; k < 3; k++) {
        if (k) sg_put(b, ",", 1);
        sg_num_f32(b, v[k]);
    }
    sg_put(b, "]", 1);
}

/* Three accessors per primitive (positions with their bounds, normals, indices). */
static void sg_json_accessors(const sg_scene *s, sg_buf *json)
{
    sg_printf(json, "\"accessors\":[\n");
    for (int i = 0; i < s->nprim; i++) {
        const sg_prim *p = &s->prim[i];
        float lo[3] = {FLT_MAX, FLT_MAX, FLT_MAX}, hi[3] = {-FLT_MAX, -FLT_MAX, -FLT_MAX};
        for (uint32_t v = 0; v < p->nvert; v++)
            for (int k = 0; k < 3; k++) {
                float c = p->pos[v * 3 + (uint32_t)k];
                if (c < lo[k]) lo[k] = c;
                if (c > hi[k]) hi[k] = c;
            }
        sg_printf(json, "{\"bufferView\":%d,\"componentType\":5126,\"count\":%u,\"type\":\"VEC3\",\"min\":", 3 * i,
                  p->nvert);
        sg_f32_list3(json, lo);
        sg_printf(json, ",\"max\":");
        sg_f32_list3(json, hi);
        sg_printf(json, "},\n");
        sg_printf(json, "{\"bufferView\":%d,\"componentType\":5126,\"count\":%u,\"type\":\"VEC3\"},\n", 3 * i + 1,
                  p->nvert);
        sg_printf(json, "{\"bufferView\":%d,\"componentType\":5123,\"count\":%u,\"type\":\"SCALAR\"}%s\n", 3 * i + 2,
                  p->nidx, i + 1 < s->nprim ? "," : "");
    }
    sg_printf(json, "],\n");
}

/* The buffer views and the one buffer: beside the .gltf, embedded, or the GLB's own. */
static void sg_json_buffers(const sg_scene *s, const sg_views *v, sg_buffer_mode mode, const char *bin_uri,
                            sg_buf *json, const sg_buf *bin)
{
    sg_printf(json, "\"bufferViews\":[\n");
    for (int i = 0; i < s->nprim; i++)
        for (int k = 0; k < 3; k++)
            sg_printf(json, "{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu,\"target\":%d}%s\n", v->off[i][k],
                      v->len[i][k], k < 2 ? 34962 : 34963, i + 1 < s->nprim || k < 2 ? "," : "");
    sg_printf(json, "],\n\"buffers\":[{\"byteLength\":%zu", bin->len);
    if (mode == SG_BUFFER_FILE) {
        sg_printf(json, ",\"uri\":\"");
        sg_uri(json, bin_uri);
        sg_printf(json, "\"");
    } else if (mode == SG_BUFFER_EMBED) {
        sg_printf(json, ",\"uri\":\"data:application/octet-stream;base64,");
        sg_base64(json, bin->data, bin->len);
        sg_printf(json, "\"");
    }
    sg_printf(json, "}]\n}\n");
}

/* Lays out the binary buffer (per primitive: positions, normals, indices,
 * each 4-byte aligned) into bin and writes the glTF JSON into json. bin_uri
 * is the .bin's relative name for SG_BUFFER_FILE. */
static radm_result sg_serialise(const sg_scene *s, sg_buffer_mode mode, const char *bin_uri, sg_buf *json, sg_buf *bin,
                                radm_error *err)
{
    sg_views views;
    sg_layout_bin(s, bin, &views);
    sg_json_asset(s, json);
    sg_json_nodes(s, json);
    sg_json_cameras(s, json);
    sg_json_meshes(s, json);
    sg_json_materials(s, json);
    sg_json_accessors(s, json);
    sg_json_buffers(s, &views, mode, bin_uri, json, bin);
    if (json->oom || bin->oom)
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "glTF", UINT64_MAX, "out of memory writing the glTF");
    return RADM_OK;
}

/* ------------------------------------------------------------------ files */

/* Writes data to path through a temp file in the same folder, fsync and
 * rename: a reader never sees a half-written scene. */
static radm_result sg_write_atomic(const char *path, const unsigned char *data, size_t len, radm_error *err)
{
    size_t n = strlen(path);
    char *tmp = malloc(n + 16);
    if (!tmp) return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, path, "", UINT64_MAX, "out of memory");
    memcpy(tmp, path, n);
    memcpy(tmp + n, ".tmp-XXXXXX", 12);
    int fd = mkstemp(tmp);
    if (fd < 0) {
        radm_result r = radm_error_set(err, RADM_ERROR_IO, path, "", UINT64_MAX,
                                       "cannot create a temp file beside it: %s", strerror(errno));
        free(tmp);
        return r;
    }
    mode_t mask = umask(0);
    umask(mask);
    int ok = fchmod(fd, 0666 & ~mask) == 0;
    for (size_t off = 0; ok && off < len;) {
        ssize_t w = write(fd, data + off, len - off);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0)
            ok = 0;
        else
            off += (size_t)w;
    }
    if (ok && fsync(fd) != 0) ok = 0;
    int saved = errno;
    if (close(fd) != 0 && ok) {
        ok = 0;
        saved = errno;
    }
    if (ok && rename(tmp, path) != 0) {
        ok = 0;
        saved = errno;
    }
    radm_result r = RADM_OK;
    if (!ok) {
        unlink(tmp);
        r = radm_error_set(err, RADM_ERROR_IO, path, "", UINT64_MAX, "cannot write: %s", strerror(saved));
    }
    free(tmp);
    return r;
}

static int sg_ends_with(const char *s, const char *suffix)
{
    size_t a = strlen(s), b = strlen(suffix);
    return a >= b && strcmp(s + a - b, suffix) == 0;
}

/* Builds the scene of o and writes it to o->out. */
static radm_result sg_generate(const sg_options *o, const char *args, radm_error *err)
{
    sg_scene s;
    radm_result r = sg_build(&s, o, err);
    if (r != RADM_OK) return r;
    snprintf(s.args, sizeof s.args, "%s", args);
    sg_buffer_mode mode = sg_ends_with(o->out, ".glb") ? SG_BUFFER_GLB : o->embed ? SG_BUFFER_EMBED : SG_BUFFER_FILE;
    /* OUT.gltf -> OUT.bin beside it (any other name: OUT + ".bin") */
    size_t n = strlen(o->out);
    char *bin_path = malloc(n + 8);
    sg_buf json = {0}, bin = {0}, glb = {0};
    if (!bin_path) {
        sg_scene_free(&s);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, o->out, "", UINT64_MAX, "out of memory");
    }
    memcpy(bin_path, o->out, n + 1);
    if (sg_ends_with(bin_path, ".gltf")) bin_path[n - 5] = '\0';
    strcat(bin_path, ".bin");
    const char *slash = strrchr(bin_path, '/');
    const char *bin_name = slash ? slash + 1 : bin_path;

    r = sg_serialise(&s, mode, bin_name, &json, &bin, err);
    if (r == RADM_OK && mode == SG_BUFFER_GLB) {
        sg_pad(&json, ' ');
        sg_put_u32le(&glb, 0x46546C67u); /* "glTF" */
        sg_put_u32le(&glb, 2);
        sg_put_u32le(&glb, (uint32_t)(12 + 8 + json.len + 8 + bin.len));
        sg_put_u32le(&glb, (uint32_t)json.len);
        sg_put_u32le(&glb, 0x4E4F534Au); /* "JSON" */
        sg_put(&glb, json.data, json.len);
        sg_put_u32le(&glb, (uint32_t)bin.len);
        sg_put_u32le(&glb, 0x004E4942u); /* "BIN\0" */
        sg_put(&glb, bin.data, bin.len);
        r = glb.oom ? radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, o->out, "GLB", UINT64_MAX, "out of memory")
                    : sg_write_atomic(o->out, glb.data, glb.len, err);
    } else if (r == RADM_OK) {
        /* the buffer first, so the glTF never names a .bin that is not there */
        if (mode == SG_BUFFER_FILE) r = sg_write_atomic(bin_path, bin.data, bin.len, err);
        if (r == RADM_OK) r = sg_write_atomic(o->out, json.data, json.len, err);
    }
    free(json.data);
    free(bin.data);
    free(glb.data);
    free(bin_path);
    sg_scene_free(&s);
    return r;
}

/* -------------------------------------------------------------------- CLI */

static const char sg_usage_text[] =
    "usage: radm-scenegen KIND -o OUT.gltf|OUT.glb [options]\n"
    "Writes a test scene as glTF 2.0 (metres, y up). OUT.gltf gets OUT.bin beside\n"
    "it (or a data: URI with --embed); OUT.glb is one binary file.\n"
    "\n"
    "kinds:\n"
    "  cornell      the Cornell box from the measured data (open front at z = 0,\n"
    "               red wall x = 0.556, green wall x = 0, two blocks, ceiling light,\n"
    "               the measured camera)\n"
    "  closed-box   a closed cube room, walls of albedo A facing inward, a light\n"
    "  two-rooms    two closed cube rooms side by side, a --wall thick gap between\n"
    "               them; the left one lit, the right one sealed and dark\n"
    "  single-quad  one L x L square facing up (no light unless --light)\n"
    "  box-n        the first N inward faces of a cube: floor, back, x=0, x=L,\n"
    "               ceiling, front (no light unless --light)\n"
    "  black        closed-box with every albedo 0, one light\n"
    "\n"
    "options:\n"
    "  -o OUT          output file (.gltf or .glb); required\n"
    "  --scale S       multiply every coordinate by S (default 1: metres)\n"
    "  --grey          every albedo replaced by the grey of equal luminance\n"
    "  --albedo A      every albedo the grey A in [0, 1] (default 0.9; cornell: measured)\n"
    "  --emission E    multiply the light by E >= 0 (cornell: (17, 12, 4); others: 1)\n"
    "  --light KIND    emissive (a quad below the ceiling), point (KHR_lights_punctual,\n"
    "                  same power) or none\n"
    "  --size L        room / quad edge in metres before --scale (default 1)\n"
    "  --wall T        two-rooms: gap between the rooms in metres (default 0.001)\n"
    "  --n N           box-n: number of faces, 1..6 (default 5)\n"
    "  --embed         put the buffer in the .gltf as a data: URI\n"
    "  --help          this text\n"
    "exit status: 0 written, 1 could not write, 2 usage error, 3 out of memory\n";

#if defined(__GNUC__)
__attribute__((format(printf, 1, 2)))
#endif
static int
sg_usage_error(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "radm-scenegen: ");
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fprintf(stderr, "\nusage: radm-scenegen KIND -o OUT.gltf|OUT.glb [options] (see --help)\n");
    return 2;
}

/* Parses a finite number in [lo, hi]. */
static int sg_parse_num(const char *s, double lo, double hi, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || *end != '\0' || errno != 0 || !isfinite(v) || v < lo || v > hi) return 0;
    *out = v;
    return 1;
}

static int sg_main(int argc, char **argv)
{
    sg_options o = {0};
    o.scale = 1.0;
    o.albedo = -1.0;
    o.emission = 1.0;
    o.size = -1.0;
    o.wall = -1.0;
    o.n = 5;
    o.light = SG_LIGHT_DEFAULT;
    char args[512] = "";
    size_t alen = 0;
    int n_given = 0, wall_given = 0, size_given = 0;

    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *val = NULL;
        int takes = strcmp(a, "-o") == 0 || strcmp(a, "--scale") == 0 || strcmp(a, "--albedo") == 0 ||
                    strcmp(a, "--emission") == 0 || strcmp(a, "--light") == 0 || strcmp(a, "--size") == 0 ||
                    strcmp(a, "--wall") == 0 || strcmp(a, "--n") == 0;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            fputs(sg_usage_text, stdout);
            return 0;
        }
        if (takes) {
            if (i + 1 >= argc) return sg_usage_error("%s needs a value", a);
            val = argv[++i];
        }
        /* Remember what made the scene (all but the output name). */
        if (strcmp(a, "-o") != 0) {
            int w = snprintf(args + alen, sizeof args - alen, "%s%s%s%s", alen ? " " : "", a, val ? " " : "",
                             val ? val : "");
            if (w < 0 || (size_t)w >= sizeof args - alen) return sg_usage_error("%s", "too many arguments");
            alen += (size_t)w;
        }
        if (strcmp(a, "-o") == 0)
            o.out = val;
        else if (strcmp(a, "--scale") == 0) {
            if (!sg_parse_num(val, 1e-9, 1e9, &o.scale) || o.scale <= 0)
                return sg_usage_error("--scale wants a number > 0, not '%s'", val);
        } else if (strcmp(a, "--albedo") == 0) {
            if (!sg_parse_num(val, 0.0, 1.0, &o.albedo))
                return sg_usage_error("--albedo wants a number in [0, 1], not '%s'", val);
        } else if (strcmp(a, "--emission") == 0) {
            if (!sg_parse_num(val, 0.0, 1e12, &o.emission))
                return sg_usage_error("--emission wants a number >= 0, not '%s'", val);
        } else if (strcmp(a, "--size") == 0) {
            if (!sg_parse_num(val, 1e-9, 1e9, &o.size) || o.size <= 0)
                return sg_usage_error("--size wants a number > 0, not '%s'", val);
            size_given = 1;
        } else if (strcmp(a, "--wall") == 0) {
            if (!sg_parse_num(val, 1e-12, 1e9, &o.wall) || o.wall <= 0)
                return sg_usage_error("--wall wants a number > 0, not '%s'", val);
            wall_given = 1;
        } else if (strcmp(a, "--n") == 0) {
            double v;
            if (!sg_parse_num(val, 1, 6, &v) || v != floor(v))
                return sg_usage_error("--n wants an integer 1..6, not '%s'", val);
            o.n = (int)v;
            n_given = 1;
        } else if (strcmp(a, "--light") == 0) {
            if (strcmp(val, "emissive") == 0)
                o.light = SG_LIGHT_EMISSIVE;
            else if (strcmp(val, "point") == 0)
                o.light = SG_LIGHT_POINT;
            else if (strcmp(val, "none") == 0)
                o.light = SG_LIGHT_NONE;
            else
                return sg_usage_error("--light wants emissive, point or none, not '%s'", val);
        } else if (strcmp(a, "--grey") == 0)
            o.grey = 1;
        else if (strcmp(a, "--embed") == 0)
            o.embed = 1;
        else if (a[0] == '-')
            return sg_usage_error("unknown option %s", a);
        else if (!o.kind)
            o.kind = a;
        else
            return sg_usage_error("unexpected argument '%s' (one KIND only)", a);
    }
    if (!o.kind) return sg_usage_error("%s", "no KIND given");
    if (!o.out || !o.out[0]) return sg_usage_error("%s", "no output given (-o OUT.gltf)");
    if (!sg_ends_with(o.out, ".gltf") && !sg_ends_with(o.out, ".glb"))
        return sg_usage_error("the output must end in .gltf or .glb, not '%s'", o.out);
    if (o.grey && o.albedo >= 0) return sg_usage_error("%s", "--grey and --albedo exclude each other");
    int is_black = strcmp(o.kind, "black") == 0, is_cornell = strcmp(o.kind, "cornell") == 0;
    if (is_black && (o.grey || o.albedo >= 0))
        return sg_usage_error("%s", "black has every albedo 0: no --grey or --albedo");
    if (o.grey && !is_cornell) return sg_usage_error("%s", "--grey is for cornell (the others are grey)");
    if (n_given && strcmp(o.kind, "box-n") != 0) return sg_usage_error("%s", "--n is for box-n");
    if (wall_given && strcmp(o.kind, "two-rooms") != 0) return sg_usage_error("%s", "--wall is for two-rooms");
    if (size_given && is_cornell) return sg_usage_error("%s", "cornell has its measured size: use --scale");

    radm_error err = {0};
    radm_result r = sg_generate(&o, args, &err);
    if (r != RADM_OK) {
        char line[700];
        fprintf(stderr, "radm-scenegen: error: %s\n", radm_error_format(&err, line, sizeof line));
        return r == RADM_ERROR_INVALID_ARGUMENT ? 2 : r == RADM_ERROR_OUT_OF_MEMORY ? 3 : 1;
    }
    return 0;
}

#ifndef RADM_SCENEGEN_NO_MAIN
int main(int argc, char **argv) { return sg_main(argc, argv); }
#endif
