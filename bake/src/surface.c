/* The scene's surface cut into voxels: exact clipping of each triangle against
 * half-open voxel slabs, and the material integrated over each piece (see
 * surface.h). */
#include "surface.h"

#include "radm_common.h"

#include <math.h>
#include <string.h>


/* Sutherland-Hodgman against one axis plane. upper = 0 keeps p[axis] >= c,
 * upper = 1 keeps p[axis] < c (strict: a polygon on the plane belongs to the
 * slab above it). Crossing points get p[axis] = c exactly, so neighbouring
 * slabs share their cut edges bit for bit. */
static int clip_plane(const double (*in)[3], int n, double (*out)[3], int axis, double c, int upper)
{
    int m = 0;
    for (int k = 0; k < n; k++) {
        const double *a = in[k], *b = in[(k + 1) % n];
        double da = upper ? c - a[axis] : a[axis] - c, db = upper ? c - b[axis] : b[axis] - c;
        int ia = upper ? da > 0 : da >= 0, ib = upper ? db > 0 : db >= 0;
        if (ia) memcpy(out[m++], a, sizeof(double) * 3);
        if (ia != ib) {
            double t = da / (da - db);
            for (int d = 0; d < 3; d++) out[m][d] = a[d] + t * (b[d] - a[d]);
            out[m][axis] = c;
            m++;
        }
    }
    return m;
}

static int clip_slab(const double (*in)[3], int n, double (*out)[3], int axis, double lo)
{
    double tmp[16][3];
    int m = clip_plane(in, n, tmp, axis, lo, 0);
    if (m < 3) return 0;
    m = clip_plane((const double(*)[3])tmp, m, out, axis, lo + 1.0, 1);
    return m < 3 ? 0 : m;
}

typedef struct tri_ctx {
    const radm_scene *scene;
    uint32_t t;
    double u[3][3]; /* vertices, voxel units */
    double n[3];    /* unit normal */
    double e1[3], e2[3];
    double d11, d12, d22, inv;
    double texel_density; /* texels per voxel unit^2 of surface; 0 untextured */
    int double_sided, emissive, cutout;
    int colours;          /* the scene has vertex colours */
    float alb[3], emi[3]; /* the factors, for untextured materials */
} tri_ctx;

static void bary(const tri_ctx *tc, const double p[3], float *b1, float *b2)
{
    double w[3] = {p[0] - tc->u[0][0], p[1] - tc->u[0][1], p[2] - tc->u[0][2]};
    double d1 = radm_dot3(w, tc->e1), d2 = radm_dot3(w, tc->e2);
    *b1 = (float)((tc->d22 * d1 - tc->d12 * d2) * tc->inv);
    *b2 = (float)((tc->d11 * d2 - tc->d12 * d1) * tc->inv);
}

/* Texels per unit of surface area of a texture reference on triangle t. */
static double ref_density(const radm_scene *s, const radm_texture_ref *r, uint32_t t, double area3d)
{
    if (r->texture < 0 || (uint32_t)r->texture >= s->texture_count || !(area3d > 0)) return 0.0;
    const float *uv = s->uv[r->texcoord < 2 ? r->texcoord : 0];
    if (!uv) return 0.0;
    uv += 6 * (size_t)t;
    double a = 0.5 * fabs((double)(uv[2] - uv[0]) * (uv[5] - uv[1]) - (double)(uv[4] - uv[0]) * (uv[3] - uv[1]));
    const float *m = r->transform;
    double det = fabs((double)m[0] * m[3] - (double)m[1] * m[2]);
    const radm_texture *tx = &s->textures[r->texture];
    return a * det * (double)tx->width * (double)tx->height / area3d;
}

static int tri_setup(tri_ctx *tc, const radm_scene *s, uint32_t t, const double origin[3], double h)
{
    memset(tc, 0, sizeof *tc);
    tc->scene = s;
    tc->t = t;
    const float *p = s->positions + 9 * (size_t)t;
    for (int v = 0; v < 3; v++)
        for (int d = 0; d < 3; d++) tc->u[v][d] = ((double)p[3 * v + d] - origin[d]) / h;
    for (int d = 0; d < 3; d++) {
        tc->e1[d] = tc->u[1][d] - tc->u[0][d];
        tc->e2[d] = tc->u[2][d] - tc->u[0][d];
    }
    radm_cross3(tc->e1, tc->e2, tc->n);
    double len = sqrt(radm_dot3(tc->n, tc->n));
    if (!(len > 0)) return 0;
    for (int d = 0; d < 3; d++) tc->n[d] /= len;
    tc->d11 = radm_dot3(tc->e1, tc->e1);
    tc->d12 = radm_dot3(tc->e1, tc->e2);
    tc->d22 = radm_dot3(tc->e2, tc->e2);
    double den = tc->d11 * tc->d22 - tc->d12 * tc->d12;
    tc->inv = den > 0 ? 1.0 / den : 0.0;
    uint32_t m = s->material ? s->material[t] : UINT32_MAX;
    if (m < s->material_count) {
        const radm_material *mt = &s->materials[m];
        tc->double_sided = mt->double_sided != 0;
        tc->emissive = mt->emission[0] > 0 || mt->emission[1] > 0 || mt->emission[2] > 0;
        tc->cutout = mt->alpha_mode != RADM_ALPHA_OPAQUE;
        radm_material_diffuse_factor(mt, tc->alb);
        memcpy(tc->emi, mt->emission, sizeof tc->emi);
        double area = 0.5 * len;
        const radm_texture_ref *refs[4] = {&mt->albedo_texture, &mt->emission_texture, &mt->metallic_texture,
                                           &mt->transmission_texture};
        tc->texel_density = 0;
        int textured = 0;
        for (int k = 0; k < 4; k++) {
            if (k == 2 && !(mt->metallic > 0)) continue;
            if (k == 3 && !(mt->transmission > 0)) continue;
            const double dk = ref_density(s, refs[k], t, area);
            if (dk > tc->texel_density) tc->texel_density = dk;
            textured |= refs[k]->texture >= 0 && (uint32_t)refs[k]->texture < s->texture_count;
        }
        if (tc->texel_density <= 0 && textured)
            tc->texel_density = 1e-300; /* textured, degenerate UVs: one sample per piece */
        tc->colours = s->colors != NULL;
    } else {
        tc->alb[0] = tc->alb[1] = tc->alb[2] = 1.0f;
    }
    return 1;
}

/* Material integral over one sub-triangle: k x k equal sub-triangles, one
 * sample at each centroid (k from the texel footprint, 1 untextured). Adds
 * the solid area (cut-outs: where alpha says surface) and, when sampling,
 * albedo and emission times it. */
static void sample_tri(const tri_ctx *tc, const double *p0, const double *p1, const double *p2, double ar, int sample,
                       double alb[3], double emi[3], double *solid)
{
    if (tc->texel_density <= 0) {
        /* untextured: a cut-out material is all surface or all hole */
        const double sa = tc->cutout ? (double)radm_scene_solid_at(tc->scene, tc->t, 1.0f / 3, 1.0f / 3) * ar : ar;
        *solid += sa;
        float ca[3] = {tc->alb[0], tc->alb[1], tc->alb[2]};
        if (sample && tc->colours) {
            /* vertex colours are linear over the triangle: the sub-triangle's
             * centroid gives its exact mean */
            double q[3];
            float b1, b2;
            for (int d = 0; d < 3; d++) q[d] = (p0[d] + p1[d] + p2[d]) / 3.0;
            bary(tc, q, &b1, &b2);
            radm_scene_albedo_at(tc->scene, tc->t, b1, b2, ca);
        }
        for (int d = 0; d < 3 && sample; d++) {
            alb[d] += sa * ca[d];
            emi[d] += sa * tc->emi[d];
        }
        return;
    }
    if (!sample && !tc->cutout) {
        *solid += ar;
        return;
    }
    double texels = ar * tc->texel_density;
    int k = (int)ceil(sqrt(texels / 4.0));
    if (k < 1) k = 1;
    if (k > 16) k = 16;
    const double w = ar / ((double)k * k), inv = 1.0 / k;
    for (int a = 0; a < k; a++)
        for (int b = 0; a + b < k; b++)
            for (int down = 0; down < 2; down++) {
                if (down && a + b > k - 2) continue;
                /* upward: (a,b) (a+1,b) (a,b+1); downward: (a+1,b) (a,b+1) (a+1,b+1) */
                double sa = down ? (3.0 * a + 2.0) / 3.0 : (3.0 * a + 1.0) / 3.0;
                double sb = down ? (3.0 * b + 2.0) / 3.0 : (3.0 * b + 1.0) / 3.0;
                double q[3];
                for (int d = 0; d < 3; d++) q[d] = p0[d] + sa * inv * (p1[d] - p0[d]) + sb * inv * (p2[d] - p0[d]);
                float b1, b2, ca[3], ce[3];
                bary(tc, q, &b1, &b2);
                if (tc->cutout && !radm_scene_solid_at(tc->scene, tc->t, b1, b2)) continue;
                *solid += w;
                if (!sample) continue;
                radm_scene_albedo_at(tc->scene, tc->t, b1, b2, ca);
                radm_scene_emission_at(tc->scene, tc->t, b1, b2, ce);
                for (int d = 0; d < 3; d++) {
                    alb[d] += w * ca[d];
                    emi[d] += w * ce[d];
                }
            }
}

/* Area, solid fraction, centroid and material means of one clipped polygon. */
static void measure(const tri_ctx *tc, const double (*poly)[3], int n, int sample, radm_piece *r)
{
    double alb[3] = {0, 0, 0}, emi[3] = {0, 0, 0}, cen[3] = {0, 0, 0}, area = 0, solid = 0;
    for (int v = 1; v + 1 < n; v++) {
        const double *p0 = poly[0], *p1 = poly[v], *p2 = poly[v + 1];
        double e1[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
        double e2[3] = {p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
        double c[3];
        radm_cross3(e1, e2, c);
        double ar = 0.5 * sqrt(radm_dot3(c, c));
        if (!(ar > 0)) continue;
        area += ar;
        if (sample)
            for (int d = 0; d < 3; d++) cen[d] += ar * (p0[d] + p1[d] + p2[d]) / 3.0;
        sample_tri(tc, p0, p1, p2, ar, sample, alb, emi, &solid);
    }
    r->area = area;
    r->solid = area > 0 ? fmin(1.0, solid / area) : 0.0;
    if (sample && area > 0)
        for (int d = 0; d < 3; d++) {
            r->albedo[d] = solid > 0 ? alb[d] / solid : 0.0;
            r->emission[d] = solid > 0 ? emi[d] / solid : 0.0;
            r->centroid[d] = cen[d] / area;
        }
}

radm_result radm_surface_clip(const radm_scene *s, const double origin[3], double h, const uint32_t dims[3], int sample,
                              radm_piece_fn fn, void *user, radm_error *err)
{
    for (uint32_t t = 0; t < s->triangle_count; t++) {
        tri_ctx tc;
        if (!tri_setup(&tc, s, t, origin, h)) continue;
        int64_t lo[3], hi[3];
        for (int d = 0; d < 3; d++) {
            double mn = fmin(tc.u[0][d], fmin(tc.u[1][d], tc.u[2][d]));
            double mx = fmax(tc.u[0][d], fmax(tc.u[1][d], tc.u[2][d]));
            lo[d] = (int64_t)floor(mn);
            hi[d] = (int64_t)floor(mx);
            if (lo[d] < 0) lo[d] = 0;
            if (hi[d] > (int64_t)dims[d] - 1) hi[d] = (int64_t)dims[d] - 1;
        }
        radm_piece r;
        memset(&r, 0, sizeof r);
        r.tri = t;
        r.double_sided = (uint8_t)tc.double_sided;
        r.emissive = (uint8_t)tc.emissive;
        r.cutout = (uint8_t)tc.cutout;
        memcpy(r.normal, tc.n, sizeof r.normal);
        for (int64_t i = lo[0]; i <= hi[0]; i++) {
            double px[16][3];
            int nx = clip_slab((const double(*)[3])tc.u, 3, px, 0, (double)i);
            if (!nx) continue;
            for (int64_t j = lo[1]; j <= hi[1]; j++) {
                double py[16][3];
                int ny = clip_slab((const double(*)[3])px, nx, py, 1, (double)j);
                if (!ny) continue;
                for (int64_t k = lo[2]; k <= hi[2]; k++) {
                    double pz[16][3];
                    int nz = clip_slab((const double(*)[3])py, ny, pz, 2, (double)k);
                    if (!nz) continue;
                    measure(&tc, (const double(*)[3])pz, nz, sample, &r);
                    if (!(r.area >= RADM_PIECE_MIN_AREA)) continue;
                    r.voxel = (uint64_t)i + (uint64_t)dims[0] * ((uint64_t)j + (uint64_t)dims[1] * (uint64_t)k);
                    if (!fn(user, &r))
                        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "voxelise", UINT64_MAX,
                                              "out of memory at triangle %u", t);
                }
            }
        }
    }
    return RADM_OK;
}
