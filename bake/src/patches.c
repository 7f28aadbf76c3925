/* The voxel model (radm_patches.h): the grid, occupancy, the reachable empty
 * space, and one patch per face between an occupied voxel and a reachable one. */
#include "radm_patches.h"

#include "radm/container.h" /* radm_voxel_face */

#include "radm_common.h"
#include "rtscene.h"
#include "surface.h"
#include "voxgrid.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define DEFAULT_TARGET     4096u
#define DEFAULT_MAX_DIM    4096u
#define DEFAULT_MAX_VOXELS ((uint64_t)1 << 32)

/* Weight of a back side against a front one in a face's albedo and point. */
#define BACK_WEIGHT 1e-3

static const int8_t FACE_DIR[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};

/* ---- the scene's extent and its axis-aligned planes ------------------------ */

/* An axis-aligned single-sided surface, for the grid offset: the side its
 * front faces and its coordinate along the axis. */
typedef struct plane_rec {
    double x, weight;
    int axis, sign;
} plane_rec;

typedef struct scene_info {
    double bmin[3], bmax[3];
    double area; /* one-sided surface area, m^2 */
    plane_rec *planes;
    size_t plane_count;
} scene_info;

static int plane_cmp(const void *a, const void *b)
{
    const plane_rec *x = a, *y = b;
    if (x->axis != y->axis) return x->axis - y->axis;
    if (x->sign != y->sign) return x->sign - y->sign;
    if (x->x != y->x) return x->x < y->x ? -1 : 1;
    return 0;
}

static void scene_info_free(scene_info *si)
{
    free(si->planes);
    memset(si, 0, sizeof *si);
}

static radm_result scene_info_make(const radm_scene *s, scene_info *si, radm_error *err)
{
    memset(si, 0, sizeof *si);
    for (int d = 0; d < 3; d++) {
        si->bmin[d] = DBL_MAX;
        si->bmax[d] = -DBL_MAX;
    }
    si->planes = malloc((s->triangle_count ? s->triangle_count : 1) * sizeof *si->planes);
    if (!si->planes)
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "voxelise", UINT64_MAX,
                              "out of memory for %u triangles", s->triangle_count);
    for (uint32_t t = 0; t < s->triangle_count; t++) {
        const float *p = s->positions + 9 * (size_t)t;
        for (int v = 0; v < 9; v++)
            if (!isfinite(p[v])) {
                scene_info_free(si);
                return radm_error_set(err, RADM_ERROR_NOT_FINITE, "", "triangle", UINT64_MAX,
                                      "triangle %u has a non-finite coordinate", t);
            }
        for (int v = 0; v < 3; v++)
            for (int d = 0; d < 3; d++) {
                si->bmin[d] = fmin(si->bmin[d], p[3 * v + d]);
                si->bmax[d] = fmax(si->bmax[d], p[3 * v + d]);
            }
        double e1[3] = {p[3] - p[0], p[4] - p[1], p[5] - p[2]};
        double e2[3] = {p[6] - p[0], p[7] - p[1], p[8] - p[2]};
        double c[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
        double len = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
        if (!(len > 0)) continue;
        si->area += 0.5 * len;
        uint32_t m = s->material ? s->material[t] : UINT32_MAX;
        int ds = m < s->material_count && s->materials[m].double_sided;
        for (int a = 0; a < 3 && !ds; a++)
            if (fabs(c[a]) >= len * 0.9999) {
                plane_rec *q = &si->planes[si->plane_count++];
                q->axis = a;
                q->sign = c[a] > 0 ? 1 : -1;
                q->x = ((double)p[a] + p[3 + a] + p[6 + a]) / 3.0;
                q->weight = 0.5 * len;
            }
    }
    /* Merge equal planes: real scenes have thousands of triangles per wall. */
    if (si->plane_count) {
        qsort(si->planes, si->plane_count, sizeof *si->planes, plane_cmp);
        size_t k = 0;
        for (size_t i = 0; i < si->plane_count; i++) {
            if (k && plane_cmp(&si->planes[k - 1], &si->planes[i]) == 0)
                si->planes[k - 1].weight += si->planes[i].weight;
            else
                si->planes[k++] = si->planes[i];
        }
        si->plane_count = k;
    }
    return RADM_OK;
}

/* ---- the grid ---------------------------------------------------------------- */

typedef struct grid_desc {
    double h, origin[3];
    uint32_t dims[3];
} grid_desc;

/* The offset (fraction of a voxel, per axis) that brings axis-aligned
 * surfaces nearest the face in front of them: a floor just below a voxel
 * boundary has its patch just above it. A surface within a thousandth of a
 * boundary counts as far (rounding could put it on either side). */
static double best_offset(const scene_info *si, int axis, double h)
{
    enum { CANDIDATES = 32 };
    double best = DBL_MAX, best_o = 0.5;
    for (int c = 0; c < CANDIDATES; c++) {
        double o = (c + 0.5) / CANDIDATES, score = 0;
        for (size_t i = 0; i < si->plane_count; i++) {
            const plane_rec *q = &si->planes[i];
            if (q->axis != axis) continue;
            double u = (q->x - si->bmin[axis]) / h + 1.0 + o;
            double f = u - floor(u);
            double disp = q->sign > 0 ? 1.0 - f : f;
            if (f < 1e-3 || f > 1.0 - 1e-3) disp = 1.0;
            score += q->weight * disp;
        }
        if (score < best - 1e-12 * (1.0 + fabs(best))) {
            best = score;
            best_o = o;
        }
    }
    return best_o;
}

static radm_result grid_make(const scene_info *si, double h, const radm_patch_options *o, grid_desc *g, radm_error *err)
{
    memset(g, 0, sizeof *g);
    g->h = h;
    uint64_t voxels = 1;
    for (int d = 0; d < 3; d++) {
        g->origin[d] = si->bmin[d] - h * (1.0 + best_offset(si, d, h));
        double ext = floor((si->bmax[d] - g->origin[d]) / h) + 2.0;
        if (!(ext <= (double)o->max_dim))
            return radm_error_set(err, RADM_ERROR_TOO_LARGE, "", "voxel grid", UINT64_MAX,
                                  "voxel size %g m gives %.0f voxels along axis %d (limit %u)", h, ext, d, o->max_dim);
        g->dims[d] = (uint32_t)ext;
        voxels *= g->dims[d];
    }
    if (voxels > o->max_voxels)
        return radm_error_set(err, RADM_ERROR_TOO_LARGE, "", "voxel grid", UINT64_MAX,
                              "voxel size %g m gives %u x %u x %u = %llu voxels (limit %llu)", h, g->dims[0],
                              g->dims[1], g->dims[2], (unsigned long long)voxels, (unsigned long long)o->max_voxels);
    return RADM_OK;
}

/* ---- occupancy and reachability --------------------------------------------- */

typedef struct piece_rec {
    uint64_t voxel;
    uint32_t seq; /* arrival order: the reduction order within a voxel */
    uint32_t tri;
    uint8_t double_sided;
    float area;
    float normal[3], albedo[3], emission[3], centroid[3];
} piece_rec;

typedef struct build_ctx {
    radm_voxgrid grid;
    piece_rec *v; /* NULL: occupancy only */
    size_t n, cap;
    int keep;
    uint64_t *seeds; /* the empty side of emissive pieces, then lights, then cameras */
    size_t seed_n, seed_cap;
    uint32_t dark_cameras;
    struct cut_rec { /* cut-out pieces: (voxel, solid area), reduced after clipping */
        uint64_t voxel;
        double solid;
    } * cuts;
    size_t cut_n, cut_cap;
} build_ctx;

/* A voxel holding only cut-out surface (leaves, a fence) is opaque when its
 * solid area is at least this share of a face; sparser foliage lets light
 * and sight through (its faces' look rays pass the holes either way). */
#define CUTOUT_MIN_COVER 0.1

static int push_cut(build_ctx *b, uint64_t voxel, double solid)
{
    if (b->cut_n == b->cut_cap) {
        size_t cap = b->cut_cap ? 2 * b->cut_cap : 1024;
        struct cut_rec *v = realloc(b->cuts, cap * sizeof *v);
        if (!v) return 0;
        b->cuts = v;
        b->cut_cap = cap;
    }
    b->cuts[b->cut_n].voxel = voxel;
    b->cuts[b->cut_n++].solid = solid;
    return 1;
}

static int cut_cmp(const void *a, const void *b)
{
    uint64_t x = ((const struct cut_rec *)a)->voxel, y = ((const struct cut_rec *)b)->voxel;
    return x < y ? -1 : x > y;
}

/* The cut-out voxels whose solid area adds up to CUTOUT_MIN_COVER become occupied. */
static void settle_cuts(build_ctx *b)
{
    if (!b->cut_n) return;
    qsort(b->cuts, b->cut_n, sizeof *b->cuts, cut_cmp);
    for (size_t a = 0; a < b->cut_n;) {
        size_t e = a;
        double sum = 0;
        while (e < b->cut_n && b->cuts[e].voxel == b->cuts[a].voxel) sum += b->cuts[e++].solid;
        if (sum >= CUTOUT_MIN_COVER) radm_voxgrid_set(b->grid.occ, b->cuts[a].voxel);
        a = e;
    }
}

static int push_seed(build_ctx *b, uint64_t lin)
{
    if (b->seed_n == b->seed_cap) {
        size_t cap = b->seed_cap ? 2 * b->seed_cap : 256;
        uint64_t *v = realloc(b->seeds, cap * sizeof *v);
        if (!v) return 0;
        b->seeds = v;
        b->seed_cap = cap;
    }
    b->seeds[b->seed_n++] = lin;
    return 1;
}

/* An emitter lights the space on its emitting side: the neighbour voxel
 * along its normal's dominant axis (both sides when double-sided). */
static int emitter_seeds(build_ctx *b, const radm_piece *p)
{
    const radm_voxgrid *g = &b->grid;
    int a = 0;
    for (int d = 1; d < 3; d++)
        if (fabs(p->normal[d]) > fabs(p->normal[a])) a = d;
    const uint64_t X = g->dims[0], Y = g->dims[1];
    int64_t v[3] = {(int64_t)(p->voxel % X), (int64_t)((p->voxel / X) % Y), (int64_t)(p->voxel / (X * Y))};
    for (int side = 0; side < 2; side++) {
        int sgn = (p->normal[a] > 0 ? 1 : -1) * (side ? -1 : 1);
        if (side && !p->double_sided) break;
        int64_t q[3] = {v[0], v[1], v[2]};
        q[a] += sgn;
        if (q[a] < 0 || q[a] >= (int64_t)g->dims[a]) continue;
        if (!push_seed(b, radm_voxgrid_linear(g, (uint64_t)q[0], (uint64_t)q[1], (uint64_t)q[2]))) return 0;
    }
    return 1;
}

static int store_piece(build_ctx *b, const radm_piece *p);

static int on_piece(void *user, const radm_piece *p)
{
    build_ctx *b = user;
    if (p->cutout) {
        if (!push_cut(b, p->voxel, p->area * p->solid)) return 0;
    } else {
        radm_voxgrid_set(b->grid.occ, p->voxel);
    }
    if (p->emissive && !emitter_seeds(b, p)) return 0;
    if (!b->keep) {
        b->n++;
        return 1;
    }
    return store_piece(b, p);
}

/* Appends piece p to b's pieces (their materials sampled). */
static int store_piece(build_ctx *b, const radm_piece *p)
{
    if (b->n == b->cap) {
        size_t cap = b->cap ? 2 * b->cap : 4096;
        piece_rec *v = realloc(b->v, cap * sizeof *v);
        if (!v) return 0;
        b->v = v;
        b->cap = cap;
    }
    piece_rec *r = &b->v[b->n];
    r->voxel = p->voxel;
    r->seq = (uint32_t)b->n;
    r->tri = p->tri;
    r->double_sided = p->double_sided;
    r->area = (float)(p->area * p->solid); /* the surface that is there */
    for (int d = 0; d < 3; d++) {
        r->normal[d] = (float)p->normal[d];
        r->albedo[d] = (float)p->albedo[d];
        r->emission[d] = (float)p->emission[d];
        r->centroid[d] = (float)p->centroid[d];
    }
    b->n++;
    return 1;
}

static int piece_cmp(const void *a, const void *b)
{
    const piece_rec *x = a, *y = b;
    if (x->voxel != y->voxel) return x->voxel < y->voxel ? -1 : 1;
    return x->seq < y->seq ? -1 : x->seq > y->seq;
}

/* The empty voxel a point seeds: its own voxel, or, when surface passes
 * through that one (a lamp against a ceiling, a camera near a wall at a
 * coarse voxel size), the empty neighbour across the voxel face nearest the
 * point (the side it is on). UINT64_MAX when there is none. */
static uint64_t seed_voxel(const radm_voxgrid *g, const double u[3])
{
    int64_t v[3];
    for (int d = 0; d < 3; d++) {
        double x = floor(u[d]);
        if (!(x >= 0 && x < (double)g->dims[d])) return UINT64_MAX;
        v[d] = (int64_t)x;
    }
    uint64_t lin = radm_voxgrid_linear(g, (uint64_t)v[0], (uint64_t)v[1], (uint64_t)v[2]);
    if (!radm_voxgrid_bit(g->occ, lin)) return lin;
    uint64_t best = UINT64_MAX;
    double best_d = 2.0;
    for (int a = 0; a < 6; a++) {
        int dim = a / 2;
        double f = u[dim] - (double)v[dim], dist = (a & 1) ? f : 1.0 - f;
        int64_t q[3] = {v[0] + FACE_DIR[a][0], v[1] + FACE_DIR[a][1], v[2] + FACE_DIR[a][2]};
        if (q[dim] < 0 || q[dim] >= (int64_t)g->dims[dim]) continue;
        uint64_t ql = radm_voxgrid_linear(g, (uint64_t)q[0], (uint64_t)q[1], (uint64_t)q[2]);
        if (radm_voxgrid_bit(g->occ, ql) || !(dist < best_d)) continue;
        best_d = dist;
        best = ql;
    }
    return best;
}

/* A point (world) as a seed: 1 with *lin set (UINT64_MAX: no empty voxel
 * there), 0 when it lies outside the grid. */
static int point_seed(const grid_desc *g, const radm_voxgrid *grid, const float *p, uint64_t *lin)
{
    double u[3];
    for (int d = 0; d < 3; d++) {
        u[d] = ((double)p[d] - g->origin[d]) / g->h;
        if (!(u[d] >= 0 && u[d] < (double)g->dims[d])) return 0;
    }
    *lin = seed_voxel(grid, u);
    return 1;
}

/* The space the scene's light and its viewers can be in, in two steps. The
 * light's: emitters (their seeds came with the pieces), point and spot
 * lights, and the outside of the grid for a directional light (the sun
 * comes from outside) or a light outside the grid. Then the cameras': one
 * standing where no light reaches (a closed box) is counted in
 * dark_cameras, and its space is added too, so what it sees has patches. A
 * scene with neither lights nor cameras is seen from the outside. */
static radm_result flood_scene(const radm_scene *s, const grid_desc *g, build_ctx *b, uint32_t *dark_cameras,
                               radm_error *err)
{
    int outside = 0, ok = 1;
    *dark_cameras = 0;
    for (uint32_t i = 0; i < s->light_count && ok; i++) {
        uint64_t lin;
        if (s->lights[i].type == RADM_LIGHT_DIRECTIONAL || !point_seed(g, &b->grid, s->lights[i].position, &lin))
            outside = 1;
        else if (lin != UINT64_MAX)
            ok = push_seed(b, lin);
    }
    int lit = b->seed_n > 0 || outside;
    if (ok && (lit || !s->camera_count)) ok = radm_voxgrid_flood(&b->grid, b->seeds, b->seed_n, lit ? outside : 1);
    b->seed_n = 0;
    int cam_outside = 0;
    for (uint32_t i = 0; i < s->camera_count && ok; i++) {
        uint64_t lin;
        const float *cp = s->cameras[i].world + 12;
        if (!point_seed(g, &b->grid, cp, &lin)) {
            /* Outside the grid: lit when the light reaches the grid's outer
             * layer where the camera looks in from (the open front of a
             * Cornell box), else dark and its outside is added. */
            uint64_t v[3];
            for (int d = 0; d < 3; d++) {
                double u = floor(((double)cp[d] - g->origin[d]) / g->h);
                v[d] = u < 0 ? 0 : u >= (double)g->dims[d] ? g->dims[d] - 1 : (uint64_t)u;
            }
            if (!outside && !radm_voxgrid_bit(b->grid.reach, radm_voxgrid_linear(&b->grid, v[0], v[1], v[2]))) {
                (*dark_cameras)++;
                cam_outside = 1;
            }
            continue;
        }
        if (lin == UINT64_MAX) continue;
        if (!radm_voxgrid_bit(b->grid.reach, lin)) {
            (*dark_cameras)++;
            ok = push_seed(b, lin);
        }
    }
    if (ok && (b->seed_n || (cam_outside && !outside)))
        ok = radm_voxgrid_flood(&b->grid, b->seeds, b->seed_n, cam_outside && !outside);
    if (!ok)
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "voxelise", UINT64_MAX,
                              "out of memory filling the empty space");
    return RADM_OK;
}

/* Occupancy (and, with keep, the pieces) and the reachable space of grid g. */
static radm_result occupy(const radm_scene *s, const grid_desc *g, int keep, build_ctx *b, radm_error *err)
{
    memset(b, 0, sizeof *b);
    b->keep = keep;
    if (!radm_voxgrid_init(&b->grid, g->dims))
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "voxelise", UINT64_MAX,
                              "out of memory for a %u x %u x %u grid", g->dims[0], g->dims[1], g->dims[2]);
    radm_result r = radm_surface_clip(s, g->origin, g->h, g->dims, keep, on_piece, b, err);
    if (r == RADM_OK) settle_cuts(b);
    if (r == RADM_OK) r = flood_scene(s, g, b, &b->dark_cameras, err);
    free(b->seeds);
    b->seeds = NULL;
    free(b->cuts);
    b->cuts = NULL;
    if (r != RADM_OK) {
        radm_voxgrid_free(&b->grid);
        free(b->v);
        memset(b, 0, sizeof *b);
    }
    return r;
}

/* Calls fn(user, voxel, axis) for every face between an occupied voxel and a
 * reachable one, in (voxel, axis) order; counts the cavity faces. */
typedef int (*face_fn)(void *user, uint64_t voxel, const uint32_t v[3], int axis);

static int each_face(const radm_voxgrid *g, face_fn fn, void *user, uint64_t *cavity)
{
    const uint64_t words = (g->count + 63u) / 64u;
    uint64_t cav = 0;
    for (uint64_t w = 0; w < words; w++) {
        uint64_t bits = g->occ[w];
        while (bits) {
            int bit = __builtin_ctzll(bits);
            bits &= bits - 1;
            uint64_t lin = w * 64u + (uint64_t)bit;
            uint32_t v[3] = {(uint32_t)(lin % g->dims[0]), (uint32_t)((lin / g->dims[0]) % g->dims[1]),
                             (uint32_t)(lin / ((uint64_t)g->dims[0] * g->dims[1]))};
            for (int a = 0; a < 6; a++) {
                int64_t q[3];
                int inside = 1;
                for (int d = 0; d < 3; d++) {
                    q[d] = (int64_t)v[d] + FACE_DIR[a][d];
                    if (q[d] < 0 || q[d] >= (int64_t)g->dims[d]) inside = 0;
                }
                if (!inside) continue; /* the padding keeps surface off the grid's edge */
                uint64_t nl = radm_voxgrid_linear(g, (uint64_t)q[0], (uint64_t)q[1], (uint64_t)q[2]);
                if (radm_voxgrid_bit(g->occ, nl)) continue;
                if (!radm_voxgrid_bit(g->reach, nl)) {
                    cav++;
                    continue;
                }
                if (!fn(user, lin, v, a)) return 0;
            }
        }
    }
    if (cavity) *cavity = cav;
    return 1;
}

static int count_face(void *user, uint64_t voxel, const uint32_t v[3], int axis)
{
    (void)voxel;
    (void)v;
    (void)axis;
    (*(uint64_t *)user)++;
    return 1;
}

/* ---- the patches ------------------------------------------------------------- */

typedef struct face_ctx {
    const build_ctx *b;
    const grid_desc *g;
    radm_patch_set *out;
    size_t cursor;      /* first piece of the current voxel */
    size_t (*range)[2]; /* per patch: its voxel's pieces [first, end) */
} face_ctx;

static int make_face(void *user, uint64_t voxel, const uint32_t v[3], int axis)
{
    face_ctx *fc = user;
    const build_ctx *b = fc->b;
    while (fc->cursor < b->n && b->v[fc->cursor].voxel < voxel) fc->cursor++;
    size_t end = fc->cursor;
    while (end < b->n && b->v[end].voxel == voxel) end++;
    fc->range[fc->out->count][0] = fc->cursor;
    fc->range[fc->out->count][1] = end;
    const int dim = axis / 2;
    const double sgn = (axis & 1) ? -1.0 : 1.0;
    double W = 0, A = 0, cov = 0, alb[3] = {0, 0, 0}, albA[3] = {0, 0, 0}, emi[3] = {0, 0, 0};
    double cen[3] = {0, 0, 0}, cenA[3] = {0, 0, 0};
    for (size_t k = fc->cursor; k < b->n && b->v[k].voxel == voxel; k++) {
        const piece_rec *p = &b->v[k];
        double c = sgn * p->normal[dim];
        /* The side facing d; a back side (a one-sided surface seen from
         * behind, which reflects in the path tracer too) only where no
         * front is: a slab's two sides each keep their own. */
        double wa = p->area * (fmax(c, 0.0) + BACK_WEIGHT * fmax(-c, 0.0));
        double we = p->area * (p->double_sided ? fabs(c) : fmax(c, 0.0));
        W += wa;
        cov += p->area * fabs(c);
        A += p->area;
        for (int d = 0; d < 3; d++) {
            alb[d] += wa * p->albedo[d];
            albA[d] += p->area * p->albedo[d];
            emi[d] += we * p->emission[d];
            cen[d] += wa * p->centroid[d];
            cenA[d] += p->area * p->centroid[d];
        }
    }
    radm_bake_patch *P = &fc->out->patches[fc->out->count++];
    memset(P, 0, sizeof *P);
    const int edge_on = !(W > 1e-3 * BACK_WEIGHT * A) || !(W > 0);
    const double h = fc->g->h;
    int black = 1;
    for (int d = 0; d < 3; d++) {
        P->voxel[d] = (int32_t)v[d];
        double a = edge_on ? (A > 0 ? albA[d] / A : 0.0) : alb[d] / W;
        double c = edge_on ? (A > 0 ? cenA[d] / A : v[d] + 0.5) : cen[d] / W;
        P->albedo[d] = (float)a;
        P->emission[d] = (float)emi[d]; /* flux through a unit face: exitance */
        P->point[d] = (float)(fc->g->origin[d] + h * c);
        P->normal[d] = (float)FACE_DIR[axis][d];
        if (P->albedo[d] > 0) black = 0;
        if (P->emission[d] > 0) fc->out->has_emission = 1;
    }
    P->axis = (uint8_t)axis;
    P->flags = black ? RADM_BAKE_PATCH_BLACK : 0;
    P->area = (float)(h * h);
    P->coverage = (float)cov;
    if (P->albedo[0] != P->albedo[1] || P->albedo[0] != P->albedo[2]) fc->out->grey = 0;
    return 1;
}

/* ---- what a face sees ------------------------------------------------------- */

#define LOOK_RAYS 64


/* The piece of triangle tri for a hit at x (voxel units): the triangle's piece
 * in the face's own voxel when it has one (a plane seen at a slant through
 * the face keeps the material of its part under the face), else the piece in
 * the voxel x lies in. */
static const piece_rec *find_piece(const build_ctx *b, const grid_desc *g, const double x[3], uint32_t tri,
                                   const size_t range[2])
{
    for (size_t q = range[0]; q < range[1]; q++)
        if (b->v[q].tri == tri) return &b->v[q];
    uint64_t v[3];
    for (int d = 0; d < 3; d++) {
        double f = floor(x[d]);
        if (f < 0) f = 0;
        if (f > (double)g->dims[d] - 1) f = (double)g->dims[d] - 1;
        v[d] = (uint64_t)f;
    }
    uint64_t want = v[0] + (uint64_t)g->dims[0] * (v[1] + (uint64_t)g->dims[1] * v[2]);
    size_t lo = 0, hi = b->n;
    while (lo < hi) { /* first piece of voxel `want` */
        size_t mid = lo + (hi - lo) / 2;
        if (b->v[mid].voxel < want)
            lo = mid + 1;
        else
            hi = mid;
    }
    for (size_t q = lo; q < b->n && b->v[q].voxel == want; q++)
        if (b->v[q].tri == tri) return &b->v[q];
    return NULL;
}

/* A face stands for the surface seen through it: LOOK_RAYS rays from
 * low-discrepancy points of the face into its voxel, cosine-distributed about
 * the inward normal, each stopping at the depth of the voxel's far side
 * (sideways they may pass under neighbouring faces, as slanting light does).
 * Every hit takes the hit triangle's piece (in the face's voxel when the
 * triangle has one there: its material integrated over the piece, so
 * textures are averaged, not point-sampled): the albedo is the mean
 * over the hits (depth order and both sides come out right: a banner in
 * front of a wall hides the wall, a floor's underside shows the floor); the
 * emission the emitting hits' sum over all rays (the exitance through the
 * face: E times the form factor from the face to the emitter); the point the
 * mean hit point, kept inside the voxel (where lighting is evaluated);
 * coverage the hit fraction.
 * A face whose rays all miss (surface edge-on to it) keeps the area-weighted
 * means make_face gave it. */
static void look(const radm_raytrace *rt, const build_ctx *b, const grid_desc *g, radm_patch_set *out,
                 const size_t (*range)[2])
{
    for (uint32_t i = 0; i < out->count; i++) {
        radm_bake_patch *P = &out->patches[i];
        const int dim = P->axis / 2, t1 = (dim + 1) % 3, t2 = (dim + 2) % 3;
        const double sgn = (P->axis & 1) ? -1.0 : 1.0;
        const double plane = (double)P->voxel[dim] + (sgn > 0 ? 1.0 : 0.0);
        double alb[3] = {0, 0, 0}, emi[3] = {0, 0, 0}, pt[3] = {0, 0, 0};
        uint32_t hits = 0;
        for (uint32_t k = 1; k <= LOOK_RAYS; k++) {
            double o[3], d[3];
            o[dim] = plane + sgn * 1e-4;
            o[t1] = (double)P->voxel[t1] + radm_halton(k, 2);
            o[t2] = (double)P->voxel[t2] + radm_halton(k, 3);
            double u1 = radm_halton(k, 5), u2 = radm_halton(k, 7), r = sqrt(u1), ph = 6.283185307179586 * u2;
            d[t1] = r * cos(ph);
            d[t2] = r * sin(ph);
            d[dim] = -sgn * sqrt(fmax(0.0, 1.0 - u1));
            /* down to the far side of the voxel's layer; sideways it may
             * pass under the neighbouring faces (light entering this face at
             * a slant goes there too), at most 6 voxels */
            double tmax = fmin((1.0 + 1e-4) / fmax(fabs(d[dim]), 1e-9), 6.0);
            uint32_t tri;
            double t;
            float b1, b2;
            if (!radm_rt_first_hit(rt, o, d, tmax, &tri, &t, &b1, &b2)) continue;
            double hp[3];
            for (int c = 0; c < 3; c++) hp[c] = o[c] + t * d[c];
            const piece_rec *pc = find_piece(b, g, hp, tri, range[i]);
            if (!pc) continue; /* a sliver under the piece threshold */
            double front = -(d[0] * pc->normal[0] + d[1] * pc->normal[1] + d[2] * pc->normal[2]);
            for (int c = 0; c < 3; c++) {
                alb[c] += pc->albedo[c];
                if (front > 0 || pc->double_sided) emi[c] += pc->emission[c];
                pt[c] += hp[c];
            }
            hits++;
        }
        if (!hits) continue;
        int black = 1;
        for (int c = 0; c < 3; c++) {
            P->albedo[c] = (float)(alb[c] / hits);
            P->emission[c] = (float)(emi[c] / LOOK_RAYS);
            /* kept inside the voxel: slanting hits may lie under a neighbour */
            double pc = fmin(fmax(pt[c] / hits, (double)P->voxel[c] + 1e-3), (double)P->voxel[c] + 1.0 - 1e-3);
            P->point[c] = (float)(g->origin[c] + g->h * pc);
            if (P->albedo[c] > 0) black = 0;
        }
        P->flags = black ? RADM_BAKE_PATCH_BLACK : 0;
        P->coverage = (float)hits / LOOK_RAYS;
    }
    /* grey and has_emission again: the look changed the materials */
    out->grey = 1;
    out->has_emission = 0;
    for (uint32_t i = 0; i < out->count; i++) {
        const radm_bake_patch *P = &out->patches[i];
        if (P->albedo[0] != P->albedo[1] || P->albedo[0] != P->albedo[2]) out->grey = 0;
        if (P->emission[0] > 0 || P->emission[1] > 0 || P->emission[2] > 0) out->has_emission = 1;
    }
}

/* The surface behind each face, sampled (radm_patch_set.sample_p): up to
 * RADM_PATCH_SAMPLES hits of rays from Halton points of the face straight
 * into its voxel, down to its far side (uniform over the surface behind the
 * face); when they find fewer (a surface edge-on to the face), the look's
 * cosine rays' hits behind the face, then any of theirs (a step's riser seen
 * only at a slant). Each with the hit triangle's normal turned toward the
 * face, and only the face's own surface (member_of). A face with none (the
 * side of a floor's voxel layer, the riser of a voxel staircase drawn for a
 * slope: surface that belongs to another face) has no samples and no row of
 * F: it stands for nothing. tools/render/src/rt.c rt_patch_surface takes the
 * same points. */
#define SAMPLE_TRIES 32u
/* How deep a face's straight rays look for its surface, voxels: as far
 * behind the face as a surface still belongs to it (radm_patches_member:
 * up to two voxels along the axis past the face's own). Only the face's
 * own voxel (1) left a recess seen through the face (a wall under a
 * balcony's slab, in shadow) out of its samples while its light went to
 * the face: the sunlit slab edge's. */
#define SAMPLE_DEPTH 3.0

static int occ_at(const radm_patch_set *set, const int64_t w[3])
{
    for (int k = 0; k < 3; k++)
        if (w[k] < 0 || w[k] >= (int64_t)set->dims[k]) return 0;
    const uint64_t lin =
        (uint64_t)w[0] + (uint64_t)set->dims[0] * ((uint64_t)w[1] + (uint64_t)set->dims[1] * (uint64_t)w[2]);
    return (int)((set->occupancy[lin >> 6] >> (lin & 63u)) & 1u);
}

/* Faces considered, at most: 3 x 3 voxels across the axis, 5 along it. */
#define MEMBER_CAND 45

int64_t radm_patches_member(const radm_patch_set *set, const radm_raytrace *rt, const double y[3], const double n[3],
                            int sampled)
{
    int ax = 0;
    for (int k = 1; k < 3; k++)
        if (fabs(n[k]) > fabs(n[ax])) ax = k;
    const int axis = 2 * ax + (n[ax] < 0), u = (ax + 1) % 3, w2 = (ax + 2) % 3;
    const int64_t sgn = n[ax] < 0 ? -1 : 1;
    int64_t v[3];
    for (int k = 0; k < 3; k++) {
        const double f = floor(y[k]);
        if (!(f > -1e18 && f < 1e18)) return -1;
        v[k] = (int64_t)f;
    }
    int64_t cand[MEMBER_CAND];
    double cd[MEMBER_CAND];
    int nc = 0;
    static const int along[5] = {0, -1, 1, -2, 2}, side[3] = {0, -1, 1};
    for (int q = 0; q < 5; q++)
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) {
                int64_t w[3] = {v[0], v[1], v[2]};
                w[ax] += along[q];
                w[u] += side[a];
                w[w2] += side[b];
                const double plane = (double)w[ax] + (sgn > 0 ? 1.0 : 0.0);
                if ((double)sgn * (plane - y[ax]) < -1e-3) continue; /* y in front of it: not its surface */
                int64_t e[3] = {w[0], w[1], w[2]};
                e[ax] += sgn;
                if (!occ_at(set, w) || occ_at(set, e)) continue; /* no face there */
                if (w[0] > INT32_MAX || w[1] > INT32_MAX || w[2] > INT32_MAX) continue;
                const int64_t f = radm_patches_find(set, (int32_t)w[0], (int32_t)w[1], (int32_t)w[2], axis);
                if (f < 0 || (sampled && !set->patches[f].samples)) continue;
                const double gu = fmax(0.0, fmax((double)w[u] - y[u], y[u] - (double)w[u] - 1.0));
                const double gw = fmax(0.0, fmax((double)w[w2] - y[w2], y[w2] - (double)w[w2] - 1.0));
                const double dd = (plane - y[ax]) * (plane - y[ax]) + gu * gu + gw * gw;
                int at = nc++;
                while (at > 0 && cd[at - 1] > dd) { /* by distance, stable */
                    cand[at] = cand[at - 1];
                    cd[at] = cd[at - 1];
                    at--;
                }
                cand[at] = f;
                cd[at] = dd;
            }
    if (!nc) return -1;
    double o[3];
    const double off = radm_rt_lift(y);
    for (int k = 0; k < 3; k++) o[k] = y[k] + off * n[k];
    for (int q = 0; q < nc; q++) {
        const radm_bake_patch *P = &set->patches[cand[q]];
        double b[3];
        for (int k = 0; k < 3; k++) b[k] = (double)P->voxel[k] + 0.5 + (k == ax ? (double)sgn : 0.0);
        if (!radm_rt_blocked(rt, o, b)) return cand[q];
    }
    return -1;
}

static int sample_hit(const radm_raytrace *rt, const radm_scene *s, const double o[3], const double d[3], double tmax,
                      float p[3], float n[3])
{
    uint32_t tri;
    double t;
    float b1, b2;
    if (!radm_rt_first_hit(rt, o, d, tmax, &tri, &t, &b1, &b2)) return 0;
    const float *q = s->positions + 9 * (size_t)tri;
    double e1[3], e2[3], c[3];
    for (int k = 0; k < 3; k++) {
        e1[k] = (double)q[3 + k] - q[k];
        e2[k] = (double)q[6 + k] - q[k];
    }
    radm_cross3(e1, e2, c);
    double l = sqrt(radm_dot3(c, c));
    if (!(l > 0)) return 0;
    if (radm_dot3(c, d) > 0) l = -l;
    for (int k = 0; k < 3; k++) {
        p[k] = (float)(o[k] + t * d[k]);
        n[k] = (float)(c[k] / l);
    }
    return 1;
}

static void sample_surfaces(const radm_raytrace *rt, const radm_scene *s, radm_patch_set *out)
{
    for (uint32_t i = 0; i < out->count; i++) {
        radm_bake_patch *P = &out->patches[i];
        float *sp = out->sample_p + (size_t)i * RADM_PATCH_SAMPLES * 3;
        float *sn = out->sample_n + (size_t)i * RADM_PATCH_SAMPLES * 3;
        const int dim = P->axis / 2, t1 = (dim + 1) % 3, t2 = (dim + 2) % 3;
        const double sgn = (P->axis & 1) ? -1.0 : 1.0;
        const double plane = (double)P->voxel[dim] + (sgn > 0 ? 1.0 : 0.0);
        uint32_t m = 0;
        for (int pass = 0; pass < 3 && m < RADM_PATCH_SAMPLES; pass++)
            for (uint32_t k = 1; k <= (pass ? LOOK_RAYS : SAMPLE_TRIES) && m < RADM_PATCH_SAMPLES; k++) {
                double o[3], d[3] = {0, 0, 0};
                o[dim] = plane + sgn * 1e-4;
                o[t1] = (double)P->voxel[t1] + radm_halton(k, 2);
                o[t2] = (double)P->voxel[t2] + radm_halton(k, 3);
                double tmax = SAMPLE_DEPTH + 1e-4;
                if (pass == 0) {
                    d[dim] = -sgn;
                } else { /* the look's ray */
                    double u1 = radm_halton(k, 5), u2 = radm_halton(k, 7), r = sqrt(u1), ph = 6.283185307179586 * u2;
                    d[t1] = r * cos(ph);
                    d[t2] = r * sin(ph);
                    d[dim] = -sgn * sqrt(fmax(0.0, 1.0 - u1));
                    tmax = fmin((1.0 + 1e-4) / fmax(fabs(d[dim]), 1e-9), 6.0);
                }
                float hp[3], hn[3];
                if (!sample_hit(rt, s, o, d, tmax, hp, hn)) continue;
                const int behind = floor(hp[t1]) == (double)P->voxel[t1] && floor(hp[t2]) == (double)P->voxel[t2];
                if (pass == 1 && !behind) continue;
                if (pass == 2 && behind) continue; /* taken in pass 1 */
                const double yd[3] = {hp[0], hp[1], hp[2]}, nd[3] = {hn[0], hn[1], hn[2]};
                if (radm_patches_member(out, rt, yd, nd, 0) != (int64_t)i) continue; /* another face's surface */
                memcpy(sp + 3 * m, hp, sizeof hp);
                memcpy(sn + 3 * m, hn, sizeof hn);
                m++;
            }
        P->samples = m;
    }
}

/* The patches of grid g from its occupancy and pieces, which it takes from
 * *pb (zeroed, on failure too). */
static radm_result build_from(const radm_scene *s, const grid_desc *g, build_ctx *pb, radm_patch_set *out,
                              radm_error *err)
{
    memset(out, 0, sizeof *out);
    build_ctx b = *pb;
    memset(pb, 0, sizeof *pb);
    qsort(b.v, b.n, sizeof *b.v, piece_cmp);
    uint64_t faces = 0, cavity = 0;
    each_face(&b.grid, count_face, &faces, &cavity);
    if (faces > (uint64_t)INT32_MAX / 2) {
        radm_voxgrid_free(&b.grid);
        free(b.v);
        return radm_error_set(err, RADM_ERROR_TOO_LARGE, "", "voxelise", UINT64_MAX, "%llu patches is too many",
                              (unsigned long long)faces);
    }
    out->patches = calloc(faces ? faces : 1, sizeof *out->patches);
    out->sample_p = calloc((size_t)(faces ? faces : 1) * RADM_PATCH_SAMPLES * 3, sizeof(float));
    out->sample_n = calloc((size_t)(faces ? faces : 1) * RADM_PATCH_SAMPLES * 3, sizeof(float));
    if (!out->patches || !out->sample_p || !out->sample_n) {
        radm_patches_free(out);
        radm_voxgrid_free(&b.grid);
        free(b.v);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "voxelise", UINT64_MAX,
                              "out of memory for %llu patches", (unsigned long long)faces);
    }
    out->voxel_size = g->h;
    memcpy(out->origin, g->origin, sizeof out->origin);
    memcpy(out->dims, g->dims, sizeof out->dims);
    out->grey = 1;
    out->pieces = b.n;
    out->cavity_faces = cavity;
    out->dark_cameras = b.dark_cameras;
    size_t(*range)[2] = malloc((faces ? faces : 1) * sizeof *range);
    radm_raytrace rt;
    radm_result rr = range ? radm_raytrace_build(&rt, s, g->origin, g->h, err)
                           : radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "voxelise", UINT64_MAX, "out of memory");
    if (rr != RADM_OK) {
        free(range);
        radm_voxgrid_free(&b.grid);
        free(b.v);
        radm_patches_free(out);
        return rr;
    }
    face_ctx fc = {&b, g, out, 0, range};
    each_face(&b.grid, make_face, &fc, NULL);
    look(&rt, &b, g, out, (const size_t(*)[2])range);
    out->occupancy = b.grid.occ; /* kept: the samples and the form factors look through it */
    sample_surfaces(&rt, s, out);
    radm_raytrace_release(&rt);
    free(range);
    for (uint64_t w = 0; w < (b.grid.count + 63u) / 64u; w++)
        out->occupied += (uint64_t)__builtin_popcountll(b.grid.occ[w]);
    out->reach = b.grid.reach; /* kept: a fine receiver is seen from the reachable space (receivers.c) */
    free(b.v);
    return RADM_OK;
}

/* A face "sees" when one of SEEING_RAYS rays (uniform over the hemisphere) from it
 * meets an occupied voxel: the plan's estimate of the patches whose row of
 * F is not zero (the form factors' coverage, with fewer rays). */
#define SEEING_RAYS 256

typedef struct seeing_ctx {
    const radm_voxgrid *g;
    uint64_t seeing;
} seeing_ctx;

static int count_seeing_face(void *user, uint64_t voxel, const uint32_t v[3], int a)
{
    (void)voxel;
    seeing_ctx *c = user;
    int ax = a / 2, t1 = (ax + 1) % 3, t2 = (ax + 2) % 3;
    double sgn = FACE_DIR[a][ax];
    double plane = (double)v[ax] + (sgn > 0 ? 1.0 : 0.0);
    for (uint32_t k = 1; k <= SEEING_RAYS; k++) {
        double o[3], d[3];
        o[ax] = plane + sgn * 1e-3;
        o[t1] = (double)v[t1] + radm_halton(k, 2);
        o[t2] = (double)v[t2] + radm_halton(k, 3);
        /* uniform over the hemisphere, not cosine: a face that sees surface
         * only at grazing angles (a roof's outside) still has a row of F */
        double u1 = radm_halton(k, 5), u2 = radm_halton(k, 7), z = 1.0 - u1, r = sqrt(fmax(0.0, 1.0 - z * z));
        double ph = 6.283185307179586 * u2;
        d[t1] = r * cos(ph);
        d[t2] = r * sin(ph);
        d[ax] = sgn * z;
        if (radm_voxgrid_hit(c->g, o, d)) {
            c->seeing++;
            break;
        }
    }
    return 1;
}

uint32_t radm_patches_seeing(const radm_patch_set *set)
{
    if (!set->occupancy || !set->count) return 0;
    radm_voxgrid g;
    memset(&g, 0, sizeof g);
    memcpy(g.dims, set->dims, sizeof g.dims);
    g.count = (uint64_t)g.dims[0] * g.dims[1] * g.dims[2];
    g.occ = set->occupancy;
    seeing_ctx c = {&g, 0};
    for (uint32_t i = 0; i < set->count; i++) {
        const radm_bake_patch *P = &set->patches[i];
        uint32_t v[3] = {(uint32_t)P->voxel[0], (uint32_t)P->voxel[1], (uint32_t)P->voxel[2]};
        count_seeing_face(&c, 0, v, P->axis);
    }
    return (uint32_t)c.seeing;
}

/* ---- the walk: each size voxelised once ---------------------------------------- */

/* One voxelised size: the grid, its occupancy and reachable space (and with
 * pieces, the clipped surface), and its face counts. */
typedef struct walk_slot {
    int used, pieces;
    grid_desc g;
    build_ctx b;
    uint64_t faces;
    int64_t seeing; /* -1: not counted yet */
} walk_slot;

/* The search keeps two sizes: the best count that sees (slot 0) and the best
 * blind one (slot 1), its fallback; after the search slot 0 holds the size
 * chosen, which the estimate and the build take from it. */
struct radm_patch_walk {
    const radm_scene *scene;
    radm_patch_options o;
    scene_info si;
    walk_slot slot[2];
};

static void slot_free(walk_slot *t)
{
    radm_voxgrid_free(&t->b.grid);
    free(t->b.v);
    memset(t, 0, sizeof *t);
}

static void slot_move(walk_slot *to, walk_slot *from)
{
    if (to == from) return;
    slot_free(to);
    *to = *from;
    memset(from, 0, sizeof *from);
}

static int on_piece_only(void *user, const radm_piece *p) { return store_piece(user, p); }

/* Size h in t: found among the kept sizes and moved there, or voxelised
 * (occupancy and reachable space, no materials sampled). With pieces, its
 * clipped pieces too, their materials sampled: the same clip again (the
 * same pieces in the same order as a clip that sets the occupancy) without
 * the occupancy and the flood, so that the sizes the search passes over
 * never sample materials. */
static radm_result slot_at(radm_patch_walk *w, double h, int pieces, walk_slot *t, radm_error *err)
{
    memset(t, 0, sizeof *t);
    radm_result r = RADM_OK;
    int found = 0;
    for (int k = 0; k < 2 && !found; k++)
        if (w->slot[k].used && w->slot[k].g.h == h) {
            *t = w->slot[k];
            memset(&w->slot[k], 0, sizeof w->slot[k]);
            found = 1;
        }
    if (!found) {
        r = grid_make(&w->si, h, &w->o, &t->g, err);
        if (r == RADM_OK) r = occupy(w->scene, &t->g, 0, &t->b, err);
        if (r != RADM_OK) return r;
        t->used = 1;
        t->seeing = -1;
        each_face(&t->b.grid, count_face, &t->faces, NULL);
    }
    if (pieces && !t->pieces) {
        t->b.n = 0;
        t->b.keep = 1;
        r = radm_surface_clip(w->scene, t->g.origin, t->g.h, t->g.dims, 1, on_piece_only, &t->b, err);
        if (r != RADM_OK) {
            slot_free(t);
            return r;
        }
        t->pieces = 1;
    }
    return RADM_OK;
}

/* The faces of t that see some surface (ray-tested), counted once, when t
 * has at most seeing_max faces; -1 otherwise. */
static int64_t slot_seeing(walk_slot *t, uint64_t seeing_max)
{
    if (t->seeing < 0 && t->faces <= seeing_max) {
        seeing_ctx c = {&t->b.grid, 0};
        each_face(&t->b.grid, count_seeing_face, &c, NULL);
        t->seeing = (int64_t)c.seeing;
    }
    return t->seeing;
}

static uint32_t clamp_u32(uint64_t v) { return v > UINT32_MAX ? UINT32_MAX : (uint32_t)v; }

radm_result radm_patch_walk_open(const radm_scene *scene, const radm_patch_options *opts, radm_patch_walk **out,
                                 radm_error *err)
{
    *out = NULL;
    if (!scene || (scene->triangle_count && !scene->positions))
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "patches", UINT64_MAX, "scene has no positions");
    radm_patch_walk *w = calloc(1, sizeof *w);
    if (!w) return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "patches", UINT64_MAX, "out of memory");
    w->scene = scene;
    if (opts) w->o = *opts;
    if (!w->o.target_patches) w->o.target_patches = DEFAULT_TARGET;
    if (!w->o.max_dim) w->o.max_dim = DEFAULT_MAX_DIM;
    if (!w->o.max_voxels) w->o.max_voxels = DEFAULT_MAX_VOXELS;
    radm_result r = RADM_OK;
    if (w->o.voxel_size < 0 || !isfinite(w->o.voxel_size))
        r = radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "voxel size", UINT64_MAX,
                           "voxel size %g is not a positive number", w->o.voxel_size);
    if (r == RADM_OK) r = scene_info_make(scene, &w->si, err);
    if (r != RADM_OK) {
        radm_patch_walk_close(w);
        return r;
    }
    *out = w;
    return RADM_OK;
}

void radm_patch_walk_close(radm_patch_walk *w)
{
    if (!w) return;
    for (int k = 0; k < 2; k++) slot_free(&w->slot[k]);
    scene_info_free(&w->si);
    free(w);
}

static radm_result walk_check(const radm_patch_walk *w, const radm_scene *scene, radm_error *err)
{
    if (!w || w->scene != scene)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "patches", UINT64_MAX,
                              "the voxelisation kept is another scene's");
    return RADM_OK;
}

/* The search: N ~ 1 / h^2, corrected by the measured count, keeping the
 * closest to the target (counts only: no materials sampled). A voxel so
 * coarse that the surface fills the grid leaves no exposed face (N = 0, as
 * Sponza at 2.3 m): then the next try is half the size, never kept over a
 * size that has faces. Likewise a size whose patches all look at nothing (a
 * closed box in 2 x 2 x 2 voxels, every one occupied: only the outsides are
 * exposed): for few patches (SEARCH_SEEING_MAX, or once a size was blind)
 * each face is ray-tested as the bake's estimate is, and a blind size is
 * passed over for a finer one while the count stays within 16x the target;
 * it is kept only when no size tried sees anything (a lone plane, a convex
 * object seen from outside). Each size tried is voxelised once; the one
 * chosen stays in slot 0. */
#define SEARCH_SEEING_MAX 1024u
static radm_result search(radm_patch_walk *w, uint32_t target, double *h_out, uint32_t *count_out, radm_error *err)
{
    const scene_info *si = &w->si;
    const radm_patch_options *o = &w->o;
    double ext = fmax(si->bmax[0] - si->bmin[0], fmax(si->bmax[1] - si->bmin[1], si->bmax[2] - si->bmin[2]));
    double h = sqrt(2.0 * si->area / (double)target);
    double h_min = ext / (double)(o->max_dim - 4);
    /* A voxel larger than the scene is of no use (two of them already hold
     * it whatever the grid's offset), so a target below what the scene
     * allows stops there; it grew without bound (56 m for a 0.56 m box asked
     * for 4 patches). */
    const double h_max = ext > 0 ? ext : h;
    double best_h = h, best_dev = DBL_MAX, blind_h = 0, blind_dev = DBL_MAX;
    uint32_t best_n = 0, blind_n = 0;
    for (int it = 0; it < 10; it++) {
        if (h > h_max) h = h_max;
        if (h < h_min) h = h_min;
        walk_slot t;
        radm_result r = slot_at(w, h, 0, &t, err);
        if (r != RADM_OK) {
            if ((best_dev < DBL_MAX || blind_n) && r == RADM_ERROR_TOO_LARGE) break; /* finer is impossible */
            return r;
        }
        const uint32_t n = clamp_u32(t.faces);
        const int64_t sees = slot_seeing(&t, blind_n ? UINT64_MAX : SEARCH_SEEING_MAX);
        if (n == 0) {
            slot_free(&t);
            if (best_n == 0) best_h = h;
            if (h <= h_min) break;
            h *= 0.5;
            continue;
        }
        double dev = fabs((double)n - target);
        if (sees == 0) { /* unknown (-1) counts as seeing */
            if (dev < blind_dev) {
                blind_dev = dev;
                blind_h = h;
                blind_n = n;
                slot_move(&w->slot[1], &t);
            } else {
                slot_free(&t);
            }
            if (h <= h_min || (double)n > 16.0 * target) break;
            /* finer: by the count when it is below the target, else by a
             * step small enough not to skip the few coarse sizes that see
             * (halving went from a blind 0.56 m box to a blind 0.28 m one) */
            h = n < target ? h * sqrt((double)n / (double)target) : h * 0.7;
            continue;
        }
        if (dev < best_dev) {
            best_dev = dev;
            best_h = h;
            best_n = n;
            slot_move(&w->slot[0], &t);
        } else {
            slot_free(&t);
        }
        if (best_dev <= 0.02 * target) break;
        if (h >= h_max && n > target) break; /* the coarsest there is */
        double nh = h * sqrt((double)n / (double)target);
        if (nh == h) break;
        h = nh;
    }
    if (best_n == 0 && blind_n) {
        best_h = blind_h;
        best_n = blind_n;
        slot_move(&w->slot[0], &w->slot[1]);
    }
    slot_free(&w->slot[1]);
    if (err) memset(err, 0, sizeof *err);
    *h_out = best_h;
    *count_out = best_n;
    return RADM_OK;
}

/* The share of the axis-aligned planes' area (the one-sided ones
 * scene_info keeps) that lies on one phase of a voxel of size h per axis:
 * per axis, the planes' phases (x / h, mod 1) in ALIGN_BINS bins, the most
 * area in three neighbouring bins (within 1.5% of a voxel), summed over the
 * axes, over all their area. 1: every wall meets a voxel boundary at the
 * same offset (the origin then puts them all just inside their faces); a
 * size foreign to the scene's grid spreads them evenly (3 / ALIGN_BINS each
 * axis). 0 without such planes. */
#define ALIGN_BINS 200

/* The planes' phases at h binned per axis (one pass over the planes). */
static void align_bins(const scene_info *si, double h, double bin[3][ALIGN_BINS], double total[3])
{
    memset(bin, 0, sizeof(double) * 3 * ALIGN_BINS);
    total[0] = total[1] = total[2] = 0.0;
    for (size_t i = 0; i < si->plane_count; i++) {
        const plane_rec *q = &si->planes[i];
        const double u = q->x / h, f = u - floor(u);
        int b = (int)(f * ALIGN_BINS);
        b = b < 0 ? 0 : b >= ALIGN_BINS ? ALIGN_BINS - 1 : b;
        bin[q->axis][b] += q->weight;
        total[q->axis] += q->weight;
    }
}

/* The window (three neighbouring bins) with the most area: its middle bin. */
static int align_window(const double bin[ALIGN_BINS], double *area)
{
    int best = 0;
    double bw = -1.0;
    for (int b = 0; b < ALIGN_BINS; b++) {
        const double w3 = bin[(b + ALIGN_BINS - 1) % ALIGN_BINS] + bin[b] + bin[(b + 1) % ALIGN_BINS];
        if (w3 > bw) {
            bw = w3;
            best = b;
        }
    }
    *area = bw;
    return best;
}

static double align_share(const scene_info *si, double h)
{
    double bin[3][ALIGN_BINS], total[3], on = 0.0;
    align_bins(si, h, bin, total);
    for (int axis = 0; axis < 3; axis++) {
        double area;
        align_window(bin[axis], &area);
        on += area;
    }
    const double all = total[0] + total[1] + total[2];
    return all > 0.0 ? on / all : 0.0;
}

#define ALIGN_CANDIDATES 300

/* How tightly the planes that align at x0 (in[i]: plane i's phase there in
 * its axis's best window) gather at h: per axis the length of their
 * area-weighted sum of e^(2 pi i phase), summed over the axes. Its peak is
 * the grid's own size, which the bins cannot tell from sizes a thousandth
 * off (the phases drift across a large scene); planes off the grid (a
 * skybox, a terrain's edge) do not pull it. */
static double align_tightness(const scene_info *si, const uint8_t *in, double h)
{
    double c[3] = {0, 0, 0}, sn[3] = {0, 0, 0};
    for (size_t i = 0; i < si->plane_count; i++) {
        if (!in[i]) continue;
        const plane_rec *q = &si->planes[i];
        const double u = q->x / h, f = u - floor(u);
        c[q->axis] += q->weight * cos(6.283185307179586 * f);
        sn[q->axis] += q->weight * sin(6.283185307179586 * f);
    }
    double on = 0.0;
    for (int axis = 0; axis < 3; axis++) on += sqrt(c[axis] * c[axis] + sn[axis] * sn[axis]);
    return on;
}

void radm_patch_walk_align(const radm_patch_walk *w, double h, double lo, double hi, double *best_h, double *best_share,
                           double *share_h)
{
    *best_h = h;
    *share_h = *best_share = w && h > 0 ? align_share(&w->si, h) : 0.0;
    if (!w || !(h > 0) || !(lo > 0) || !(hi >= lo)) return;
    /* the most aligned size, the largest of equal shares (fewest patches):
     * from hi down, a share must beat the best by a thousandth */
    for (int c = 0; c < ALIGN_CANDIDATES; c++) {
        const double x = hi - (hi - lo) * (double)c / (ALIGN_CANDIDATES - 1);
        const double sh = align_share(&w->si, x);
        if (sh > *best_share + 1e-3) {
            *best_share = sh;
            *best_h = x;
        }
    }
    if (*best_h == h || !w->si.plane_count) return;
    /* then, within a candidate step either side, the size at which the
     * planes aligned at the pick gather most tightly (the grid's own, not
     * a near one); out of memory skips it (the pick stands) */
    uint8_t *in = malloc(w->si.plane_count);
    if (!in) return;
    const double step = (hi - lo) / (ALIGN_CANDIDATES - 1), x0 = *best_h;
    double bin[3][ALIGN_BINS], total[3], area;
    align_bins(&w->si, x0, bin, total);
    int mid[3];
    for (int axis = 0; axis < 3; axis++) mid[axis] = align_window(bin[axis], &area);
    for (size_t i = 0; i < w->si.plane_count; i++) {
        const plane_rec *q = &w->si.planes[i];
        const double u = q->x / x0, f = u - floor(u);
        int b = (int)(f * ALIGN_BINS);
        b = b < 0 ? 0 : b >= ALIGN_BINS ? ALIGN_BINS - 1 : b;
        const int d = abs(b - mid[q->axis]);
        in[i] = d <= 1 || d >= ALIGN_BINS - 1;
    }
    double tight = align_tightness(&w->si, in, x0);
    for (int c = -100; c <= 100; c++) {
        const double x = x0 + step * (double)c / 100.0;
        if (!(x >= lo && x <= hi)) continue;
        const double t = align_tightness(&w->si, in, x);
        if (t > tight + 1e-12) {
            tight = t;
            *best_h = x;
        }
    }
    free(in);
    *best_share = align_share(&w->si, *best_h);
}

radm_result radm_patch_walk_choose(radm_patch_walk *w, const radm_scene *scene, uint32_t target, double *h,
                                   uint32_t *count, radm_error *err)
{
    *h = 0;
    *count = 0;
    radm_result r = walk_check(w, scene, err);
    if (r == RADM_OK && w->si.area > 0) r = search(w, target ? target : w->o.target_patches, h, count, err);
    return r;
}

radm_result radm_patch_walk_estimate(radm_patch_walk *w, const radm_scene *scene, double h, uint32_t *count,
                                     uint32_t *seeing, uint32_t dims[3], radm_error *err)
{
    *count = 0;
    if (seeing) *seeing = 0;
    radm_result r = walk_check(w, scene, err);
    if (r != RADM_OK) return r;
    if (!(h > 0) || !isfinite(h))
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "voxel size", UINT64_MAX,
                              "voxel size %g is not a positive number", h);
    if (!(w->si.area > 0)) return RADM_OK;
    walk_slot t;
    r = slot_at(w, h, 0, &t, err);
    if (r != RADM_OK) return r;
    *count = clamp_u32(t.faces);
    if (seeing) *seeing = clamp_u32((uint64_t)slot_seeing(&t, UINT64_MAX));
    if (dims) memcpy(dims, t.g.dims, sizeof t.g.dims);
    slot_move(&w->slot[0], &t); /* kept for the build */
    return RADM_OK;
}

radm_result radm_patch_walk_build(radm_patch_walk *w, const radm_scene *scene, double h, radm_patch_set *out,
                                  radm_error *err)
{
    if (!out) return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "patches", UINT64_MAX, "no output");
    memset(out, 0, sizeof *out);
    radm_result r = walk_check(w, scene, err);
    if (r != RADM_OK) return r;
    if (!(h > 0)) h = w->o.voxel_size;
    if (!(w->si.area > 0)) { /* nothing to voxelise */
        out->voxel_size = h > 0 ? h : 1.0;
        out->grey = 1;
        return RADM_OK;
    }
    uint32_t expect = 0;
    if (!(h > 0)) r = search(w, w->o.target_patches, &h, &expect, err);
    walk_slot t;
    memset(&t, 0, sizeof t);
    if (r == RADM_OK) r = slot_at(w, h, 1, &t, err);
    if (r == RADM_OK) r = build_from(scene, &t.g, &t.b, out, err);
    slot_free(&t);
    if (r != RADM_OK) radm_patches_free(out);
    return r;
}

/* ---- one-call entry points (a walk of their own) --------------------------------- */

radm_result radm_patches_choose(const radm_scene *scene, const radm_patch_options *opts, double *h, uint32_t *count,
                                radm_error *err)
{
    *h = 0;
    *count = 0;
    radm_patch_walk *w;
    radm_result r = radm_patch_walk_open(scene, opts, &w, err);
    if (r == RADM_OK) r = radm_patch_walk_choose(w, scene, 0, h, count, err);
    radm_patch_walk_close(w);
    return r;
}

radm_result radm_patches_count(const radm_scene *scene, double h, const radm_patch_options *opts, uint32_t *count,
                               uint32_t dims[3], radm_error *err)
{
    return radm_patches_estimate(scene, h, opts, count, NULL, dims, err);
}

radm_result radm_patches_estimate(const radm_scene *scene, double h, const radm_patch_options *opts, uint32_t *count,
                                  uint32_t *seeing, uint32_t dims[3], radm_error *err)
{
    *count = 0;
    if (seeing) *seeing = 0;
    radm_patch_walk *w;
    radm_result r = radm_patch_walk_open(scene, opts, &w, err);
    if (r == RADM_OK) r = radm_patch_walk_estimate(w, scene, h, count, seeing, dims, err);
    radm_patch_walk_close(w);
    return r;
}

radm_result radm_patches_build(const radm_scene *scene, const radm_patch_options *opts, radm_patch_set *out,
                               radm_error *err)
{
    if (!out) return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "patches", UINT64_MAX, "no output");
    memset(out, 0, sizeof *out);
    radm_patch_walk *w;
    radm_result r = radm_patch_walk_open(scene, opts, &w, err);
    if (r == RADM_OK) r = radm_patch_walk_build(w, scene, 0, out, err);
    radm_patch_walk_close(w);
    return r;
}

void radm_patches_free(radm_patch_set *set)
{
    if (!set) return;
    free(set->patches);
    free(set->occupancy);
    free(set->reach);
    free(set->sample_p);
    free(set->sample_n);
    memset(set, 0, sizeof *set);
}

/* ---- lookups ------------------------------------------------------------------ */

static uint64_t patch_key(const radm_patch_set *set, uint64_t i, uint64_t j, uint64_t k, int axis)
{
    return ((k * set->dims[1] + j) * set->dims[0] + i) * 6u + (uint64_t)axis;
}

int64_t radm_patches_find(const radm_patch_set *set, int32_t i, int32_t j, int32_t k, int axis)
{
    if (!set || !set->count || axis < 0 || axis > 5) return -1;
    if (i < 0 || j < 0 || k < 0 || (uint32_t)i >= set->dims[0] || (uint32_t)j >= set->dims[1] ||
        (uint32_t)k >= set->dims[2])
        return -1;
    uint64_t want = patch_key(set, (uint64_t)i, (uint64_t)j, (uint64_t)k, axis);
    uint32_t lo = 0, hi = set->count;
    while (lo < hi) {
        uint32_t mid = lo + (hi - lo) / 2;
        const radm_bake_patch *p = &set->patches[mid];
        uint64_t key = patch_key(set, (uint64_t)p->voxel[0], (uint64_t)p->voxel[1], (uint64_t)p->voxel[2], p->axis);
        if (key == want) return mid;
        if (key < want)
            lo = mid + 1;
        else
            hi = mid;
    }
    return -1;
}

int64_t radm_patches_lookup(const radm_patch_set *set, const float p[3], const float n[3])
{
    if (!set || !set->count) return -1;
    uint32_t v[3], axis;
    if (!radm_voxel_face(set->origin, set->voxel_size, set->dims, p, n, v, &axis)) return -1;
    return radm_patches_find(set, (int32_t)v[0], (int32_t)v[1], (int32_t)v[2], (int)axis);
}

int radm_patch_visible(const radm_patch_set *set, const double a[3], const double b[3])
{
    if (!set || !set->occupancy) return 1;
    radm_voxgrid g;
    memcpy(g.dims, set->dims, sizeof g.dims);
    g.count = (uint64_t)set->dims[0] * set->dims[1] * set->dims[2];
    g.occ = set->occupancy;
    g.reach = NULL;
    double ga[3], gb[3];
    for (int d = 0; d < 3; d++) {
        ga[d] = (a[d] - set->origin[d]) / set->voxel_size;
        gb[d] = (b[d] - set->origin[d]) / set->voxel_size;
    }
    return radm_voxgrid_visible(&g, ga, gb);
}
