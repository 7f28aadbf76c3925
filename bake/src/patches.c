/* Voxel patches: conservative clipping voxelisation of the triangles and the
 * reduction of the clipped pieces into one rectangle per (voxel, face). */
#include "radm/patches.h"

#include "rtscene.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct piece_rec {
    uint64_t key;          /* voxel linear index * 6 + axis code */
    uint32_t tri, seq;     /* for a deterministic reduction order */
    uint32_t part;         /* which side of a wall inside the voxel (see split_parts) */
    double area;           /* voxel units^2 */
    double cen[3];         /* centroid * area */
    double nrm[3];         /* unit normal * area, oriented to the face side */
    double alb[3], emi[3]; /* * area */
    double qa[4], qc[4][3];/* per face quadrant: area and centroid * area */
    double tmin[2], tmax[2];
} piece_rec;

typedef struct rec_list {
    piece_rec *v;
    size_t n, cap;
} rec_list;

static int rec_push(rec_list *l, const piece_rec *r)
{
    if (l->n == l->cap) {
        size_t cap = l->cap ? l->cap * 2 : 1024;
        piece_rec *v = realloc(l->v, cap * sizeof *v);
        if (!v) return 0;
        l->v = v;
        l->cap = cap;
    }
    l->v[l->n++] = *r;
    return 1;
}

static int rec_cmp(const void *a, const void *b)
{
    const piece_rec *x = a, *y = b;
    if (x->key != y->key) return x->key < y->key ? -1 : 1;
    if (x->part != y->part) return x->part < y->part ? -1 : 1;
    if (x->tri != y->tri) return x->tri < y->tri ? -1 : 1;
    if (x->seq != y->seq) return x->seq < y->seq ? -1 : 1;
    return 0;
}

/* Sutherland-Hodgman against one axis-aligned plane: keeps side*(p[axis] - c) >= 0. */
static int clip_plane(const double (*in)[3], int n, double (*out)[3], int axis, double c, double side)
{
    int m = 0;
    for (int k = 0; k < n; k++) {
        const double *a = in[k], *b = in[(k + 1) % n];
        double da = side * (a[axis] - c), db = side * (b[axis] - c);
        if (da >= 0) {
            memcpy(out[m++], a, sizeof(double) * 3);
        }
        if ((da >= 0) != (db >= 0)) {
            double t = da / (da - db);
            for (int d = 0; d < 3; d++) out[m][d] = a[d] + t * (b[d] - a[d]);
            out[m][axis] = c; /* exact on the plane: no drift across slabs */
            m++;
        }
    }
    return m;
}

static int clip_slab(const double (*in)[3], int n, double (*out)[3], int axis, double lo)
{
    double tmp[16][3];
    int m = clip_plane(in, n, tmp, axis, lo, 1.0);
    if (m < 3) return 0;
    m = clip_plane((const double (*)[3])tmp, m, out, axis, lo + 1.0, -1.0);
    return m < 3 ? 0 : m;
}

static void cross3(const double a[3], const double b[3], double o[3])
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

static double dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

typedef struct tri_ctx {
    const radm_scene *scene;
    uint32_t t;
    double u[3][3];    /* vertices, voxel units */
    double n[3];       /* unit normal */
    double e1[3], e2[3];
    double d11, d12, d22, inv;
    int textured;
    float alb[3], emi[3];
} tri_ctx;

/* Barycentrics (b1, b2) of point p w.r.t. the triangle (for texture lookup). */
static void bary(const tri_ctx *tc, const double p[3], float *b1, float *b2)
{
    double w[3] = {p[0] - tc->u[0][0], p[1] - tc->u[0][1], p[2] - tc->u[0][2]};
    double d1 = dot3(w, tc->e1), d2 = dot3(w, tc->e2);
    double x = (tc->d22 * d1 - tc->d12 * d2) * tc->inv;
    double y = (tc->d11 * d2 - tc->d12 * d1) * tc->inv;
    *b1 = (float)x;
    *b2 = (float)y;
}

static void add_piece(tri_ctx *tc, const double (*poly)[3], int n, int64_t i, int64_t j, int64_t k,
                      const uint32_t dims[3], piece_rec *r)
{
    memset(r, 0, sizeof *r);
    /* Dominant axis; near-ties (a 45-degree surface) go to the lower axis so
     * that rounding in the normals of a finely tessellated surface does not
     * scatter its pieces over two faces. */
    double amax = fmax(fabs(tc->n[0]), fmax(fabs(tc->n[1]), fabs(tc->n[2])));
    int a = 0;
    while (a < 2 && fabs(tc->n[a]) < amax * (1.0 - 1e-5)) a++;
    int t1 = (a + 1) % 3, t2 = (a + 2) % 3;
    double vc[3] = {(double)i + 0.5, (double)j + 0.5, (double)k + 0.5};
    r->tmin[0] = r->tmin[1] = DBL_MAX;
    r->tmax[0] = r->tmax[1] = -DBL_MAX;
    for (int v = 0; v < n; v++) {
        double p1 = poly[v][t1], p2 = poly[v][t2];
        if (p1 < r->tmin[0]) r->tmin[0] = p1;
        if (p1 > r->tmax[0]) r->tmax[0] = p1;
        if (p2 < r->tmin[1]) r->tmin[1] = p2;
        if (p2 > r->tmax[1]) r->tmax[1] = p2;
    }
    /* Fan triangulation; each sub-triangle sampled with the degree-2 rule at
     * barycentrics (2/3, 1/6, 1/6): textures are averaged over the piece. */
    static const double qw[3][3] = {{2.0 / 3, 1.0 / 6, 1.0 / 6}, {1.0 / 6, 2.0 / 3, 1.0 / 6},
                                    {1.0 / 6, 1.0 / 6, 2.0 / 3}};
    for (int v = 1; v + 1 < n; v++) {
        const double *p0 = poly[0], *p1 = poly[v], *p2 = poly[v + 1];
        double e1[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
        double e2[3] = {p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
        double c[3];
        cross3(e1, e2, c);
        double ar = 0.5 * sqrt(dot3(c, c));
        if (!(ar > 0)) continue;
        for (int s = 0; s < 3; s++) {
            double p[3];
            for (int d = 0; d < 3; d++) p[d] = qw[s][0] * p0[d] + qw[s][1] * p1[d] + qw[s][2] * p2[d];
            double w = ar / 3.0;
            float alb[3], emi[3];
            if (tc->textured) {
                float b1, b2;
                bary(tc, p, &b1, &b2);
                radm_scene_albedo_at(tc->scene, tc->t, b1, b2, alb);
                radm_scene_emission_at(tc->scene, tc->t, b1, b2, emi);
            } else {
                memcpy(alb, tc->alb, sizeof alb);
                memcpy(emi, tc->emi, sizeof emi);
            }
            for (int d = 0; d < 3; d++) {
                r->cen[d] += w * p[d];
                r->alb[d] += w * alb[d];
                r->emi[d] += w * emi[d];
            }
            int q = (p[t1] >= vc[t1] ? 1 : 0) | (p[t2] >= vc[t2] ? 2 : 0);
            r->qa[q] += w;
            for (int d = 0; d < 3; d++) r->qc[q][d] += w * p[d];
            r->area += w;
        }
    }
    int code = 2 * a + (tc->n[a] > 0 ? 0 : 1);
    for (int d = 0; d < 3; d++) r->nrm[d] = tc->n[d] * r->area;
    uint64_t lin = ((uint64_t)k * dims[1] + (uint64_t)j) * dims[0] + (uint64_t)i;
    r->key = lin * 6u + (uint64_t)code;
    r->tri = tc->t;
}

/* A voxel face can hold surface from both sides of a wall thinner than the
 * voxel (the floors of two rooms under their shared wall). Pieces of one
 * (voxel, face) join the first part whose first piece they see (a ray between
 * the centroids, a thousandth of a voxel off the surface, against the
 * original triangles); otherwise they start a new part. Each part becomes
 * its own patch, so light cannot leak through the wall via a shared patch. */
static void split_parts(piece_rec *v, size_t n, const radm_rt *rt)
{
    size_t a = 0;
    while (a < n) {
        size_t b = a + 1;
        while (b < n && v[b].key == v[a].key) b++;
        if (b - a > 1) {
            size_t first[256];
            uint32_t parts = 0;
            for (size_t k = a; k < b; k++) {
                double pk[3], nk = 0;
                for (int d = 0; d < 3; d++) nk += v[k].nrm[d] * v[k].nrm[d];
                nk = nk > 0 ? 1e-3 / sqrt(nk) : 0;
                for (int d = 0; d < 3; d++) pk[d] = v[k].cen[d] / v[k].area + nk * v[k].nrm[d];
                uint32_t found = UINT32_MAX;
                for (uint32_t q = 0; q < parts && found == UINT32_MAX; q++) {
                    const piece_rec *f = &v[first[q]];
                    double pf[3], nf = 0;
                    for (int d = 0; d < 3; d++) nf += f->nrm[d] * f->nrm[d];
                    nf = nf > 0 ? 1e-3 / sqrt(nf) : 0;
                    for (int d = 0; d < 3; d++) pf[d] = f->cen[d] / f->area + nf * f->nrm[d];
                    if (!radm_rt_blocked(rt, pk, pf)) found = q;
                }
                if (found == UINT32_MAX) {
                    if (parts < 256) {
                        first[parts] = k;
                        found = parts++;
                    } else {
                        found = parts - 1;
                    }
                }
                v[k].part = found;
            }
        }
        a = b;
    }
}

static int mat_textured(const radm_scene *s, uint32_t m)
{
    if (m >= s->material_count) return 0;
    const radm_material *mt = &s->materials[m];
    return (mt->albedo_texture.texture >= 0 && (uint32_t)mt->albedo_texture.texture < s->texture_count) ||
           (mt->emission_texture.texture >= 0 && (uint32_t)mt->emission_texture.texture < s->texture_count);
}

/* Scene bounds from the triangles (not trusted from the struct). */
static radm_result scene_bounds(const radm_scene *s, double bmin[3], double bmax[3], double *area,
                                radm_error *err)
{
    for (int d = 0; d < 3; d++) {
        bmin[d] = DBL_MAX;
        bmax[d] = -DBL_MAX;
    }
    *area = 0;
    for (uint32_t t = 0; t < s->triangle_count; t++) {
        const float *p = s->positions + 9 * (size_t)t;
        for (int v = 0; v < 9; v++) {
            if (!isfinite(p[v]))
                return radm_error_set(err, RADM_ERROR_NOT_FINITE, "", "triangle", UINT64_MAX,
                                      "triangle %u has a non-finite coordinate", t);
        }
        for (int v = 0; v < 3; v++)
            for (int d = 0; d < 3; d++) {
                if (p[3 * v + d] < bmin[d]) bmin[d] = p[3 * v + d];
                if (p[3 * v + d] > bmax[d]) bmax[d] = p[3 * v + d];
            }
        double e1[3] = {p[3] - p[0], p[4] - p[1], p[5] - p[2]};
        double e2[3] = {p[6] - p[0], p[7] - p[1], p[8] - p[2]};
        double c[3];
        cross3(e1, e2, c);
        int ds = s->material && s->material[t] < s->material_count &&
                 s->materials[s->material[t]].double_sided;
        *area += 0.5 * sqrt(dot3(c, c)) * (ds ? 2 : 1);
    }
    return RADM_OK;
}

/* Picks the grid offset (fraction of a voxel below the minimum corner) that
 * keeps axis-aligned surfaces farthest from voxel boundaries. */
static void choose_origin(const radm_scene *s, const double bmin[3], double h, double origin[3])
{
    static const double cand[8] = {0.5, 0.381966, 0.618034, 0.292893, 0.707107, 0.447214, 0.552786, 0.25};
    for (int a = 0; a < 3; a++) {
        double best = -1;
        int besti = 0;
        for (int c = 0; c < 8; c++) {
            double o = bmin[a] - cand[c] * h;
            double score = 1.0;
            for (uint32_t t = 0; t < s->triangle_count; t++) {
                const float *p = s->positions + 9 * (size_t)t;
                if (p[a] != p[3 + a] || p[a] != p[6 + a]) continue; /* not facing this axis */
                double x = ((double)p[a] - o) / h;
                double f = x - floor(x);
                double dd = f < 0.5 ? f : 1.0 - f;
                if (dd < score) score = dd;
            }
            if (score > best + 1e-12) {
                best = score;
                besti = c;
            }
        }
        origin[a] = bmin[a] - cand[besti] * h;
    }
}

static radm_result build_at(const radm_scene *s, double h, const double bmin[3], const double bmax[3],
                            uint32_t max_dim, radm_patch_set *out, radm_error *err)
{
    memset(out, 0, sizeof *out);
    out->voxel_size = h;
    choose_origin(s, bmin, h, out->origin);
    for (int d = 0; d < 3; d++) {
        double ext = floor((bmax[d] - out->origin[d]) / h) + 2.0;
        if (!(ext <= (double)max_dim))
            return radm_error_set(err, RADM_ERROR_TOO_LARGE, "", "voxel grid", UINT64_MAX,
                                  "voxel size %g m gives %.0f voxels along axis %d (limit %u)", h, ext,
                                  d, max_dim);
        out->dims[d] = (uint32_t)ext;
    }
    rec_list recs = {0};
    for (uint32_t t = 0; t < s->triangle_count; t++) {
        tri_ctx tc;
        memset(&tc, 0, sizeof tc);
        tc.scene = s;
        tc.t = t;
        const float *p = s->positions + 9 * (size_t)t;
        for (int v = 0; v < 3; v++)
            for (int d = 0; d < 3; d++) tc.u[v][d] = ((double)p[3 * v + d] - out->origin[d]) / h;
        for (int d = 0; d < 3; d++) {
            tc.e1[d] = tc.u[1][d] - tc.u[0][d];
            tc.e2[d] = tc.u[2][d] - tc.u[0][d];
        }
        cross3(tc.e1, tc.e2, tc.n);
        double len = sqrt(dot3(tc.n, tc.n));
        if (!(len > 0)) continue;
        for (int d = 0; d < 3; d++) tc.n[d] /= len;
        tc.d11 = dot3(tc.e1, tc.e1);
        tc.d12 = dot3(tc.e1, tc.e2);
        tc.d22 = dot3(tc.e2, tc.e2);
        double den = tc.d11 * tc.d22 - tc.d12 * tc.d12;
        tc.inv = den > 0 ? 1.0 / den : 0.0;
        uint32_t m = s->material ? s->material[t] : 0;
        int ds = m < s->material_count && s->materials[m].double_sided;
        tc.textured = mat_textured(s, m);
        if (m < s->material_count) {
            memcpy(tc.alb, s->materials[m].albedo, sizeof tc.alb);
            memcpy(tc.emi, s->materials[m].emission, sizeof tc.emi);
        } else {
            tc.alb[0] = tc.alb[1] = tc.alb[2] = 1.0f;
        }
        int64_t lo[3], hi[3];
        for (int d = 0; d < 3; d++) {
            double mn = fmin(tc.u[0][d], fmin(tc.u[1][d], tc.u[2][d]));
            double mx = fmax(tc.u[0][d], fmax(tc.u[1][d], tc.u[2][d]));
            lo[d] = (int64_t)floor(mn);
            hi[d] = (int64_t)floor(mx);
            if (lo[d] < 0) lo[d] = 0;
            if (hi[d] > (int64_t)out->dims[d] - 1) hi[d] = (int64_t)out->dims[d] - 1;
        }
        double tri[3][3];
        memcpy(tri, tc.u, sizeof tri);
        uint32_t seq = 0;
        for (int64_t i = lo[0]; i <= hi[0]; i++) {
            double px[16][3];
            int nx = clip_slab((const double (*)[3])tri, 3, px, 0, (double)i);
            if (!nx) continue;
            for (int64_t j = lo[1]; j <= hi[1]; j++) {
                double py[16][3];
                int ny = clip_slab((const double (*)[3])px, nx, py, 1, (double)j);
                if (!ny) continue;
                for (int64_t k = lo[2]; k <= hi[2]; k++) {
                    double pz[16][3];
                    int nz = clip_slab((const double (*)[3])py, ny, pz, 2, (double)k);
                    if (!nz) continue;
                    piece_rec r;
                    add_piece(&tc, (const double (*)[3])pz, nz, i, j, k, out->dims, &r);
                    if (!(r.area > 1e-14)) continue;
                    r.seq = seq++;
                    int ok = rec_push(&recs, &r);
                    if (ok && ds) {
                        /* The back side: same surface, opposite face. */
                        piece_rec b = r;
                        b.key = r.key ^ 1u;
                        for (int d = 0; d < 3; d++) b.nrm[d] = -r.nrm[d];
                        b.seq = seq++;
                        ok = rec_push(&recs, &b);
                    }
                    if (!ok) {
                        free(recs.v);
                        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "voxelise",
                                              UINT64_MAX, "out of memory for %zu pieces", recs.n);
                    }
                }
            }
        }
    }
    out->pieces = recs.n;
    if (recs.n) {
        qsort(recs.v, recs.n, sizeof *recs.v, rec_cmp);
        radm_rt rt;
        radm_result rr = radm_rt_build(&rt, s, out->origin, h, err);
        if (rr) {
            free(recs.v);
            return rr;
        }
        split_parts(recs.v, recs.n, &rt);
        radm_rt_release(&rt);
        qsort(recs.v, recs.n, sizeof *recs.v, rec_cmp);
    }
#define SAME_PATCH(x, y) ((x).key == (y).key && (x).part == (y).part)
    size_t np = 0;
    for (size_t a = 0; a < recs.n; a++)
        if (a == 0 || !SAME_PATCH(recs.v[a], recs.v[a - 1])) np++;
    if (np > UINT32_MAX / 2) {
        free(recs.v);
        return radm_error_set(err, RADM_ERROR_TOO_LARGE, "", "voxelise", UINT64_MAX,
                              "%zu patches is too many", np);
    }
    out->patches = np ? calloc(np, sizeof(radm_bake_patch)) : NULL;
    if (np && !out->patches) {
        free(recs.v);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "voxelise", UINT64_MAX,
                              "out of memory for %zu patches", np);
    }
    out->grey = 1;
    size_t a = 0, pi = 0;
    while (a < recs.n) {
        size_t b = a;
        piece_rec acc;
        memset(&acc, 0, sizeof acc);
        acc.tmin[0] = acc.tmin[1] = DBL_MAX;
        acc.tmax[0] = acc.tmax[1] = -DBL_MAX;
        while (b < recs.n && SAME_PATCH(recs.v[b], recs.v[a])) {
            const piece_rec *r = &recs.v[b];
            acc.area += r->area;
            for (int d = 0; d < 3; d++) {
                acc.cen[d] += r->cen[d];
                acc.nrm[d] += r->nrm[d];
                acc.alb[d] += r->alb[d];
                acc.emi[d] += r->emi[d];
            }
            for (int q = 0; q < 4; q++) {
                acc.qa[q] += r->qa[q];
                for (int d = 0; d < 3; d++) acc.qc[q][d] += r->qc[q][d];
            }
            for (int d = 0; d < 2; d++) {
                acc.tmin[d] = fmin(acc.tmin[d], r->tmin[d]);
                acc.tmax[d] = fmax(acc.tmax[d], r->tmax[d]);
            }
            b++;
        }
        if (acc.area < 1e-6) {
            /* A sliver where a surface grazes a voxel: a millionth of a face
             * carries nothing measurable and only makes the patch list depend
             * on how the surface is tessellated. */
            a = b;
            continue;
        }
        radm_bake_patch *P = &out->patches[pi++];
        uint64_t key = recs.v[a].key;
        int code = (int)(key % 6u);
        uint64_t lin = key / 6u;
        P->axis = (uint8_t)code;
        P->part = (uint8_t)recs.v[a].part;
        P->voxel[0] = (int32_t)(lin % out->dims[0]);
        P->voxel[1] = (int32_t)((lin / out->dims[0]) % out->dims[1]);
        P->voxel[2] = (int32_t)(lin / ((uint64_t)out->dims[0] * out->dims[1]));
        int ax = code / 2, t1 = (ax + 1) % 3, t2 = (ax + 2) % 3;
        double c[3];
        for (int d = 0; d < 3; d++) c[d] = acc.cen[d] / acc.area;
        double nl = sqrt(dot3(acc.nrm, acc.nrm));
        float nrm[3];
        for (int d = 0; d < 3; d++) nrm[d] = nl > 0 ? (float)(acc.nrm[d] / nl) : 0.0f;
        if (nl <= 0) nrm[ax] = (code & 1) ? -1.0f : 1.0f;
        int black = 1;
        for (int d = 0; d < 3; d++) {
            P->albedo[d] = (float)(acc.alb[d] / acc.area);
            P->emission[d] = (float)(acc.emi[d] / acc.area);
            if (P->albedo[d] > 0) black = 0;
            if (P->emission[d] > 0) out->has_emission = 1;
            P->point[d] = (float)(out->origin[d] + h * c[d]);
            P->normal[d] = nrm[d];
        }
        if (P->albedo[0] != P->albedo[1] || P->albedo[0] != P->albedo[2]) out->grey = 0;
        if (black) P->flags |= RADM_PATCH_BLACK;
        P->rect_min[0] = (float)(out->origin[t1] + h * acc.tmin[0]);
        P->rect_min[1] = (float)(out->origin[t2] + h * acc.tmin[1]);
        P->rect_max[0] = (float)(out->origin[t1] + h * acc.tmax[0]);
        P->rect_max[1] = (float)(out->origin[t2] + h * acc.tmax[1]);
        P->plane = P->point[ax];
        P->area = (float)((acc.tmax[0] - acc.tmin[0]) * (acc.tmax[1] - acc.tmin[1]) * h * h);
        P->surface_area = (float)(acc.area * h * h);
        int nv = 0;
        for (int q = 0; q < 4; q++) {
            if (!(acc.qa[q] > 1e-9 * acc.area)) continue;
            for (int d = 0; d < 3; d++)
                P->vis[nv][d] = (float)(out->origin[d] + h * acc.qc[q][d] / acc.qa[q]);
            nv++;
        }
        if (nv == 0) {
            memcpy(P->vis[0], P->point, sizeof P->point);
            nv = 1;
        }
        P->vis_count = (uint8_t)nv;
        a = b;
    }
    out->count = (uint32_t)pi;
    free(recs.v);
    return RADM_OK;
}

radm_result radm_patches_build(const radm_scene *scene, const radm_patch_options *opts,
                               radm_patch_set *out, radm_error *err)
{
    if (!out) return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "patches", UINT64_MAX, "no output");
    memset(out, 0, sizeof *out);
    if (!scene || (scene->triangle_count && !scene->positions))
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "patches", UINT64_MAX,
                              "scene has no positions");
    radm_patch_options o = {0};
    if (opts) o = *opts;
    if (!o.target_patches) o.target_patches = 1024;
    if (!o.max_dim) o.max_dim = 4096;
    if (o.voxel_size < 0 || !isfinite(o.voxel_size))
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "voxel size", UINT64_MAX,
                              "voxel size %g is not a positive number", o.voxel_size);
    double bmin[3], bmax[3], area;
    radm_result r = scene_bounds(scene, bmin, bmax, &area, err);
    if (r) return r;
    if (!(area > 0)) { /* nothing to voxelise */
        out->voxel_size = o.voxel_size > 0 ? o.voxel_size : 1.0;
        out->grey = 1;
        return RADM_OK;
    }
    if (o.voxel_size > 0) return build_at(scene, o.voxel_size, bmin, bmax, o.max_dim, out, err);

    /* Search: patches ~ area / h^2, corrected by the measured count. */
    double h = sqrt(area / (double)o.target_patches);
    double ext = fmax(bmax[0] - bmin[0], fmax(bmax[1] - bmin[1], bmax[2] - bmin[2]));
    if (h < ext / (double)(o.max_dim - 4)) h = ext / (double)(o.max_dim - 4);
    radm_patch_set best = {0};
    double best_dev = DBL_MAX;
    for (int it = 0; it < 8; it++) {
        radm_patch_set cur;
        radm_error e2 = {0};
        r = build_at(scene, h, bmin, bmax, o.max_dim, &cur, &e2);
        if (r) {
            radm_patches_free(&best);
            if (err && !err->code) *err = e2;
            return r;
        }
        double dev = fabs((double)cur.count - o.target_patches);
        if (dev < best_dev) {
            radm_patches_free(&best);
            best = cur;
            best_dev = dev;
        } else {
            radm_patches_free(&cur);
        }
        if (best_dev <= 0.02 * o.target_patches || cur.count == 0) break;
        double ratio = (double)(cur.count ? cur.count : 1) / (double)o.target_patches;
        h *= sqrt(ratio);
    }
    *out = best;
    return RADM_OK;
}

void radm_patches_free(radm_patch_set *set)
{
    if (!set) return;
    free(set->patches);
    memset(set, 0, sizeof *set);
}

int32_t radm_patches_find(const radm_patch_set *set, int32_t i, int32_t j, int32_t k, int axis)
{
    if (!set || !set->count || axis < 0 || axis > 5) return -1;
    if (i < 0 || j < 0 || k < 0 || (uint32_t)i >= set->dims[0] || (uint32_t)j >= set->dims[1] ||
        (uint32_t)k >= set->dims[2])
        return -1;
    uint64_t want = (((uint64_t)k * set->dims[1] + (uint64_t)j) * set->dims[0] + (uint64_t)i) * 6u +
                    (uint64_t)axis;
    uint32_t lo = 0, hi = set->count; /* lower bound: the first part of that face */
    while (lo < hi) {
        uint32_t mid = lo + (hi - lo) / 2;
        const radm_bake_patch *p = &set->patches[mid];
        uint64_t key = (((uint64_t)p->voxel[2] * set->dims[1] + (uint64_t)p->voxel[1]) * set->dims[0] +
                        (uint64_t)p->voxel[0]) * 6u + p->axis;
        if (key < want) lo = mid + 1;
        else hi = mid;
    }
    if (lo < set->count) {
        const radm_bake_patch *p = &set->patches[lo];
        uint64_t key = (((uint64_t)p->voxel[2] * set->dims[1] + (uint64_t)p->voxel[1]) * set->dims[0] +
                        (uint64_t)p->voxel[0]) * 6u + p->axis;
        if (key == want) return (int32_t)lo;
    }
    return -1;
}

int32_t radm_patches_lookup(const radm_patch_set *set, const float p[3], const float n[3])
{
    if (!set || !set->count || !(set->voxel_size > 0)) return -1;
    double amax = fmax(fabs(n[0]), fmax(fabs(n[1]), fabs(n[2])));
    int a = 0;
    while (a < 2 && fabs(n[a]) < amax * (1.0 - 1e-5)) a++;
    int axis = 2 * a + (n[a] > 0 ? 0 : 1);
    int32_t v[3];
    for (int d = 0; d < 3; d++) {
        double x = floor(((double)p[d] - set->origin[d]) / set->voxel_size);
        if (!(x > -2.0 && x < (double)set->dims[d] + 2.0)) return -1;
        v[d] = (int32_t)x;
    }
    /* The voxel itself first (any of its parts: the nearest surface point
     * wins), then the 26 neighbours: the surface point may sit in a voxel
     * whose piece went to the neighbour by the clipping. */
    double bestd = 1e300;
    int32_t best = -1;
    for (int ring = 0; ring < 2 && best < 0; ring++)
        for (int dk = -1; dk <= 1; dk++)
            for (int dj = -1; dj <= 1; dj++)
                for (int di = -1; di <= 1; di++) {
                    int centre = !di && !dj && !dk;
                    if (ring == 0 ? !centre : centre) continue;
                    int32_t q = radm_patches_find(set, v[0] + di, v[1] + dj, v[2] + dk, axis);
                    for (; q >= 0 && (uint32_t)q < set->count; q++) {
                        const radm_bake_patch *P = &set->patches[q];
                        if (P->voxel[0] != v[0] + di || P->voxel[1] != v[1] + dj ||
                            P->voxel[2] != v[2] + dk || P->axis != axis)
                            break;
                        for (int k = -1; k < P->vis_count; k++) {
                            const float *c = k < 0 ? P->point : P->vis[k];
                            double d2 = 0;
                            for (int d = 0; d < 3; d++)
                                d2 += ((double)c[d] - p[d]) * ((double)c[d] - p[d]);
                            if (d2 < bestd) {
                                bestd = d2;
                                best = q;
                            }
                        }
                    }
                }
    return best;
}
