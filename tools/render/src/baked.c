/* baked.c: the display of a baked scene (radm_render.h radm_render_baked).
 *
 * What a pixel shows, with x its visible point, a(x) the albedo there
 * (textures included) and e(x) its emission:
 *
 *     pixel = e(x) + a(x) * (E_direct(x) + E_indirect(x))
 *
 * E_direct is computed per pixel, sharp: punctual lights by shadow rays and,
 * for a feed-direct file, the emitters by a fixed stratified pattern (the
 * same k x k points on the emitters for every pixel: smooth, no noise).
 *
 * E_indirect comes from the patches. The runtime's frame gives the patch
 * radiosity B (radm/runtime.h):
 *     feed direct:    B = E + D + T x,  D = albedo * (punctual + emitter irradiance)
 *     feed emission:  B = D + T x,      D = E + albedo * punctual irradiance
 * so what is not direct light is T x = B - E - D (feed direct) or B - D
 * (feed emission). T = M + M^2 + ... starts with M = diag(albedo) F, so
 * T x is an exitance: the patch's albedo times the irradiance that reaches
 * it by interreflection. Dividing by the patch albedo gives that irradiance,
 * which is spread over the surface by bilinear interpolation between the
 * faces of neighbouring voxels with the same orientation, and multiplied by
 * the pixel's own albedo (so textures keep their detail). With feed
 * emission, T x also holds the first bounce of the emitters' light (M E): it
 * is then the emitters' only path into the image, and the per-pixel emitter
 * term is left out so that nothing is counted twice. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "radm/container.h"
#include "radm_gltf_write.h"
#include "radm/runtime.h"
#include "rt.h"
#include "transfer_eval.h"
#include "radm_common.h"

typedef struct bk_job {
    const rt_scene *rt;
    const radm_asset *asset;
    const float *irr;   /* indirect irradiance per patch, N * 3 */
    const float *far;   /* the near field's far radiance per patch, N * 3 (far_task); NULL: none yet */
    const float *depth; /* per patch the range of its surface along its axis, lo and hi (depth_task); NULL: none */
    rt_camera cam;
    uint32_t width, height, area_side;
    int area_direct; /* add the emitters per pixel (feed direct) */
    int direct_only;
    int nearest;
    int final_gather;
    const radm_volume *vol; /* non-NULL: the indirect light by the irradiance volume */
    float *rgb;
    /* The GL volume (radm_indirect.glsl on the GPU), a band of rows at a
     * time: a first pass only casts the camera rays and keeps each
     * sub-pixel's point and normal (cast_only), the GPU evaluates them, the
     * second pass casts the same rays again and shades with band_ind. */
    uint32_t band_y0;
    int cast_only;
    float *band_pos, *band_nrm; /* 3 floats per sub-pixel of the band */
    const float *band_ind;
    /* Points mode (radm_render_indirect_points): no image, the indirect
     * irradiance at given points instead. */
    const float *pt_p, *pt_n;
    size_t pt_count;
    float *pt_out;
} bk_job;

/* Truncating string copy (the error record's fields are shorter than paths). */
static void copy_str(char *dst, size_t size, const char *src)
{
    size_t n = strlen(src);
    if (n >= size) n = size - 1;
    memcpy(dst, src, n);
    dst[n] = 0;
}

/* Among the parts of one voxel face (a wall through the voxel cuts its
 * surface in pieces), the one whose surface centroid is nearest p. */
static int64_t nearest_part(const radm_asset *a, int64_t first, const double p[3])
{
    const radm_patch *f = &a->patches[first];
    int64_t best = first;
    double best_d = INFINITY;
    for (int64_t q = first; q < (int64_t)a->meta.patch_count; q++) {
        const radm_patch *c = &a->patches[q];
        if (q > first && (memcmp(c->voxel, f->voxel, sizeof c->voxel) != 0 || c->axis != f->axis)) break;
        double d = 0.0;
        for (int k = 0; k < 3; k++) d += ((double)c->point[k] - p[k]) * ((double)c->point[k] - p[k]);
        if (d < best_d) {
            best_d = d;
            best = q;
        }
    }
    return best;
}

/* The faces' directions, by axis (2 * dim + negative). */
static const int FACE_DIR[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};

/* 1 when nothing lies between po and t (po already lifted off its surface). */
static int sees_point(const bk_job *j, const float po[3], const float t[3])
{
    float d[3] = {t[0] - po[0], t[1] - po[1], t[2] - po[2]};
    float len = sqrtf(rt_dot(d, d));
    if (!(len > 0.0f)) return 1;
    for (int k = 0; k < 3; k++) d[k] /= len;
    return rt_visible(j->rt, po, d, len);
}

/* 1 when the surface point po (already lifted off its surface) sees the
 * empty voxel in front of patch q: the segment to that voxel's centre
 * crosses no triangle. A face behind the surface (a pocket under an arch,
 * the other side of a thin wall) fails, so its light does not leak in. */
static int sees_face(const bk_job *j, int64_t q, const float po[3])
{
    const radm_meta *m = &j->asset->meta;
    const radm_patch *pa = &j->asset->patches[q];
    float t[3];
    for (int k = 0; k < 3; k++)
        t[k] = (float)(m->grid_origin[k] + m->voxel_size * ((double)pa->voxel[k] + 0.5 + FACE_DIR[pa->axis][k]));
    return sees_point(j, po, t);
}

/* How far (in voxels) a point may lie along the axis outside the range of
 * the surface a patch stands for and still be of that surface. */
#define DEPTH_SLACK 0.35

/* 1 when p lies, along dimension dim, within the depth of the surface patch
 * q stands for (its sample points' range, DEPTH_SLACK voxels either side).
 * A face looks into its voxel up to three voxels deep, so the column's face
 * can stand for another surface than p's: a slab through the voxel (a
 * ceiling) parts a sunlit roof above from the wall below it, and the face
 * whose rays meet the roof first took the wall's pixels too (the Godot zdm2's
 * strip under its corridor ceiling at 1.3-1.5 of the path tracer's indirect
 * light, a voxel-sized bright rectangle). Such a point has no face of its
 * own and gathers instead. Where the face's samples hold both surfaces the
 * depth cannot part them; sees_surface does. */
static int within_depth(const bk_job *j, int64_t q, int dim, const double p[3])
{
    const double slack = DEPTH_SLACK * j->asset->meta.voxel_size;
    const float *r = j->depth + 2 * (size_t)q;
    return p[dim] >= (double)r[0] - slack && p[dim] <= (double)r[1] + slack;
}

/* 1 when the surface point po (already lifted off its surface) sees the
 * point of patch q's surface (its mean hit point, lifted a twentieth of a
 * voxel toward the face): a slab that parts the voxel (a ceiling) keeps the
 * wall below it from a face whose surface is mostly the roof above. */
static int sees_surface(const bk_job *j, int64_t q, const float po[3])
{
    const radm_patch *pa = &j->asset->patches[q];
    const float lift = (float)(0.05 * j->asset->meta.voxel_size);
    float t[3];
    for (int k = 0; k < 3; k++) t[k] = pa->point[k] + lift * (float)FACE_DIR[pa->axis][k];
    return sees_point(j, po, t);
}

/* The patch of axis on the face of voxel column (v[u], v[w]) nearest the
 * surface along the normal dimension that the point sees: the voxel holding
 * x first, then the ones beside it (a surface on a voxel boundary belongs to
 * either; a tilted surface's voxel staircase wanders off its own voxel); of
 * its parts, the one nearest the world point p. */
static int64_t find_near(const bk_job *j, int64_t v[3], int dim, uint32_t axis, const double p[3], const float po[3])
{
    static const int order[5] = {0, -1, 1, -2, 2};
    const radm_asset *a = j->asset;
    const radm_meta *m = &a->meta;
    for (int k = 0; k < 3; k++)
        if (k != dim && (v[k] < 0 || v[k] >= (int64_t)m->grid_dims[k])) return -1;
    for (int o = 0; o < 5; o++) {
        int64_t c = v[dim] + order[o];
        if (c < 0 || c >= (int64_t)m->grid_dims[dim]) continue;
        uint32_t q[3] = {(uint32_t)v[0], (uint32_t)v[1], (uint32_t)v[2]};
        q[dim] = (uint32_t)c;
        int64_t f = radm_find_patch(a, q[0], q[1], q[2], axis);
        if (f < 0) continue;
        f = nearest_part(a, f, p);
        /* out of the matrix: it sees nothing, or stands for no surface (a
         * voxel staircase's riser, whose surface is the tread's) */
        if (!(a->patches[f].flags & RADM_PATCH_IN_MATRIX)) continue;
        if (j->depth && !within_depth(j, f, dim, p)) continue;
        if (sees_face(j, f, po) && sees_surface(j, f, po)) return f;
    }
    return -1;
}

/* The indirect irradiance the faces of one orientation (dim, negative)
 * give at p: bilinear over the 2 x 2 nearest face centres; missing
 * neighbours drop out and the weights are renormalised; with none of the
 * four, the mean of the 3 x 3 faces around; 0 when none is found (returns 0
 * then, 2 when one of the faces stands for p's own surface, 1 otherwise).
 * A face stands for p's surface when it is the face of p's own voxel
 * column, or when its surface centroid lies in p's tangent plane (within
 * 1/20 of a voxel along n): a wall's strip beside a perpendicular wall,
 * whose own voxel's face the other wall covers, continues its neighbour's
 * face (the Cornell box's back wall at 600 patches, which otherwise
 * gathered with grain along its corners); a column's or an arch's side is
 * not the wall face beside it (a quarter of a voxel let enough of those in
 * to take Sponza under the sun from 0.96 of the path tracer's indirect
 * light to 0.94). */
static int indirect_axis(const bk_job *j, const double g[3], const double p[3], const float po[3], const float n[3],
                         int dim, int negative, double out[3], double out_far[3])
{
    const uint32_t axis = (uint32_t)(2 * dim + negative);
    const int u = (dim + 1) % 3, w = (dim + 2) % 3;
    /* Into the solid a little: the surface's own voxel lies behind it. */
    int64_t v[3];
    v[dim] = (int64_t)floor(g[dim] + (negative ? 1e-3 : -1e-3));
    const double fu = g[u] - 0.5, fw = g[w] - 0.5;
    const int64_t bu = (int64_t)floor(fu), bw = (int64_t)floor(fw);
    const double tu = fu - (double)bu, tw = fw - (double)bw;
    double acc[3] = {0, 0, 0}, accf[3] = {0, 0, 0}, wsum = 0.0;
    if (j->nearest) {
        v[u] = (int64_t)floor(g[u]);
        v[w] = (int64_t)floor(g[w]);
        int64_t q = find_near(j, v, dim, axis, p, po);
        if (q < 0) return 0;
        for (int k = 0; k < 3; k++) {
            out[k] = j->irr[(size_t)q * 3 + (size_t)k];
            out_far[k] = j->far ? j->far[(size_t)q * 3 + (size_t)k] : 0.0;
        }
        return 2;
    }
    const int64_t cu = (int64_t)floor(g[u]), cw = (int64_t)floor(g[w]);
    int own = 0;
    for (int du = 0; du < 2; du++)
        for (int dw = 0; dw < 2; dw++) {
            v[u] = bu + du;
            v[w] = bw + dw;
            int64_t q = find_near(j, v, dim, axis, p, po);
            if (q < 0) continue;
            if (v[u] == cu && v[w] == cw) own = 1;
            const float *c = j->asset->patches[q].point;
            const double off =
                ((double)c[0] - p[0]) * n[0] + ((double)c[1] - p[1]) * n[1] + ((double)c[2] - p[2]) * n[2];
            if (fabs(off) <= 0.05 * j->asset->meta.voxel_size) own = 1;
            double wt = (du ? tu : 1.0 - tu) * (dw ? tw : 1.0 - tw);
            for (int k = 0; k < 3; k++) acc[k] += wt * j->irr[(size_t)q * 3 + (size_t)k];
            if (j->far)
                for (int k = 0; k < 3; k++) accf[k] += wt * j->far[(size_t)q * 3 + (size_t)k];
            wsum += wt;
        }
    if (wsum <= 1e-6) {
        wsum = 0.0;
        acc[0] = acc[1] = acc[2] = accf[0] = accf[1] = accf[2] = 0.0;
        for (int du = -1; du <= 1; du++)
            for (int dw = -1; dw <= 1; dw++) {
                v[u] = cu + du;
                v[w] = cw + dw;
                int64_t q = find_near(j, v, dim, axis, p, po);
                if (q < 0) continue;
                for (int k = 0; k < 3; k++) acc[k] += j->irr[(size_t)q * 3 + (size_t)k];
                if (j->far)
                    for (int k = 0; k < 3; k++) accf[k] += j->far[(size_t)q * 3 + (size_t)k];
                wsum += 1.0;
            }
    }
    if (wsum <= 0.0) return 0;
    for (int k = 0; k < 3; k++) {
        out[k] = acc[k] / wsum;
        out_far[k] = accf[k] / wsum;
    }
    return own ? 2 : 1;
}

/* Indirect irradiance at p with normal n (returns 0 when no face of any
 * orientation it has a part in was found: out is 0 then; 2 when the face of
 * p's own voxel column in the normal's major orientation was, the face that
 * stands for p's surface; 1 when only faces beside it or of the minor
 * orientations were, which stand for other surfaces). An axis-aligned surface reads the
 * faces of its own orientation. A tilted one is a voxel staircase whose
 * faces point along each axis its normal has a part in: the orientations
 * are blended by |n_k| (those with no face nearby drop out), which turns
 * smoothly into the single orientation as the surface straightens. */
static int indirect_at_far(const bk_job *j, const float p[3], const float n[3], float out[3], float out_far[3])
{
    out_far[0] = out_far[1] = out_far[2] = 0.0f;
    if (j->vol) {
        radm_volume_sample(j->vol, p, n, out);
        return 1;
    }
    const radm_meta *m = &j->asset->meta;
    float po[3];
    rt_offset(j->rt, p, n, po);
    double g[3], pw[3];
    for (int k = 0; k < 3; k++) {
        pw[k] = p[k];
        g[k] = ((double)p[k] - m->grid_origin[k]) / m->voxel_size;
    }
    double acc[3] = {0, 0, 0}, accf[3] = {0, 0, 0}, wsum = 0.0;
    int major = 0, own = 0;
    for (int k = 1; k < 3; k++)
        if (fabsf(n[k]) > fabsf(n[major])) major = k;
    for (int dim = 0; dim < 3; dim++) {
        const double wt = fabs((double)n[dim]);
        if (wt < 0.2 || (j->nearest && dim != major)) continue;
        double v[3], vf[3];
        const int got = indirect_axis(j, g, pw, po, n, dim, n[dim] < 0.0f, v, vf);
        if (!got) continue;
        if (dim == major && got == 2) own = 1;
        for (int k = 0; k < 3; k++) {
            acc[k] += wt * v[k];
            accf[k] += wt * vf[k];
        }
        wsum += wt;
    }
    for (int k = 0; k < 3; k++) {
        out[k] = wsum > 0.0 ? (float)(acc[k] / wsum) : 0.0f;
        out_far[k] = wsum > 0.0 ? (float)(accf[k] / wsum) : 0.0f;
    }
    return wsum > 0.0 ? 1 + own : 0;
}

static int indirect_at(const bk_job *j, const float p[3], const float n[3], float out[3])
{
    float unused[3];
    return indirect_at_far(j, p, n, out, unused);
}

static void emitter_irradiance(const bk_job *j, const float p[3], const float n[3], float out[3])
{
    rt_emitter_irradiance(j->rt, j->area_side, p, n, out);
}

/* The indirect irradiance at a pixel's point with a near-field gather:
 * GATHER_RAYS cosine-distributed rays (the centres of a 4 x 16 strata
 * pattern, shifted on the torus by a hash of the sample's key: the pixel
 * and sub-pixel, or the point; deterministic whatever the thread count) out
 * to two voxels. One fixed pattern at every pixel drew each sunlit surface
 * within reach as streaks along its directions (a star on the Godot
 * zdm2 floor around a pillar's sunlit base); shifted per sample they are
 * fine grain that the 2 x 2 sub-pixels average. A ray that meets a surface at distance t
 * brings, with weight w, that surface's radiosity (emission + albedo x (its
 * direct light + its patches' indirect light)), and with 1 - w the far
 * directions' radiance of the patches (far_task), as do the rays that meet
 * nothing within reach but something beyond it; a ray that meets nothing at
 * all (the sky) brings nothing. The far radiance is what of the patch's
 * irradiance the near field does not bring, over the weight it leaves to the
 * far directions, measured by the same near field at the patch's own
 * surface points, so the display's mean over a patch is the patch's light.
 * The far rays took the patch's whole irradiance before (scaled by R / (R -
 * the sky's rays) for the sky), which holds the near walls' light that the
 * hits bring again: the light of the walls within reach was counted twice
 * where they are brighter than what lies beyond and too little where they
 * are darker (the display at the patches' own points 0.90 of the exact
 * patch model's light on the 2CylinderEngine, 0.24 on a radiator's fins
 * under an open sky; 1.01-1.02 and 0.74 now). w is 1 within a
 * voxel (where the voxel model cannot see the surface apart from the point's
 * own) and falls smoothly (smoothstep) to 0 at two voxels, so no step shows
 * where a ray starts to reach a wall. So what is finer than a voxel (an
 * engine's fins, the inside of a groove, the gap under a banner) shades
 * itself instead of taking the voxel's light. A point whose own voxel
 * face (of its normal's major orientation, seen from the point) stands in
 * no patch has no patches' irradiance of its own to fall back on: a fin's
 * side between fins about a voxel apart, a column or an arch finer than the
 * voxel, whose faces beside it or of another orientation stand for other
 * surfaces. Its rays then reach as far as the scene goes, every hit brings
 * its own radiosity and a ray that meets nothing brings nothing: a final
 * gather at that point, whose hits on surfaces no patch stands for either
 * carry the path on (hit_radiosity) (the fins of the 2CylinderEngine were black there:
 * its mean indirect light 0.79 of the path tracer's, 17% of its blocks under
 * half; 0.84 and 3% once points with no face nearby gathered; Sponza under
 * the sun had 48% of its indirect light on points without their own face,
 * which took their neighbours' faces: 0.88 of the path tracer's and 4.0% of
 * the blocks off by two, 0.96 and 1.0% once those gathered too; the
 * engine 0.82 while those gathers' hits between fins brought their direct
 * light alone, 1.02 with the paths carried on). A gathered
 * hit on an emitter brings no emission when the emitters are in the
 * point's direct term (feed direct): that would count their light twice. */
#define GATHER_U 4 /* strata in sin^2 of the angle from the normal */
/* strata in azimuth: 4 left a step at a box's edge in the Cornell box's
 * back wall (0.18 of the mean where 8 give 0.036); 16 halve the grain of the
 * shifted pattern for 1.45 times the render's time */
#define GATHER_V    16
#define GATHER_RAYS (GATHER_U * GATHER_V)

/* A 32-bit mix (the finaliser of MurmurHash3) as a number in [0, 1). */
static double gather_shift(uint32_t k)
{
    k ^= k >> 16;
    k *= 0x85ebca6bu;
    k ^= k >> 13;
    k *= 0xc2b2ae35u;
    k ^= k >> 16;
    return (double)k / 4294967296.0;
}

/* Ray k of the gather pattern around normal n (t, bt its tangents), the
 * pattern shifted by (s1, s2). */
/* The cosine-distributed direction of (u1, u2) in [0, 1)^2 about normal n
 * (t, bt its tangents): u1 is sin^2 of the angle from n, u2 the azimuth. */
static void cosine_direction(const float n[3], const float t[3], const float bt[3], double u1, double u2, float d[3])
{
    double r = sqrt(u1), ph = 6.283185307179586 * u2;
    float lx = (float)(r * cos(ph)), ly = (float)(r * sin(ph)), lz = (float)sqrt(fmax(0.0, 1.0 - u1));
    for (int c = 0; c < 3; c++) d[c] = lx * t[c] + ly * bt[c] + lz * n[c];
}

static void gather_direction(const float n[3], const float t[3], const float bt[3], int k, double s1, double s2,
                             float d[3])
{
    cosine_direction(n, t, bt, ((k % GATHER_U) + s1) / GATHER_U, ((k / GATHER_U) + s2) / GATHER_V, d);
}

/* How far the light between surfaces that no patch stands for is followed:
 * at most this many bounces past a gather ray's hit (Russian roulette ends
 * most paths long before; the cap bounds the time of a scene whose surfaces
 * mostly have no patch). */
#define CONTINUE_MAX 16

static void hit_radiosity(const bk_job *j, const rt_hit *g, const float d[3], uint32_t key, int depth, float out[3]);

/* The irradiance at a hit g that no patch stands for, by one cosine ray on
 * (a path continued from the gather's ray: the next hit's radiosity, a ray
 * that meets nothing brings nothing). key decorrelates the paths. */
static void continued_irradiance(const bk_job *j, const rt_hit *g, uint32_t key, int depth, float out[3])
{
    float t[3], bt[3], o[3], d[3];
    rt_onb(g->ng, t, bt);
    rt_offset(j->rt, g->p, g->ng, o);
    const uint32_t k1 = key * 0x9e3779b9u + (uint32_t)depth * 0x85ebca6bu;
    cosine_direction(g->ng, t, bt, gather_shift(k1), gather_shift(k1 ^ 0x68e31da4u), d);
    out[0] = out[1] = out[2] = 0.0f;
    rt_hit h;
    if (rt_intersect(j->rt, o, d, INFINITY, &h)) hit_radiosity(j, &h, d, k1, depth + 1, out);
}

/* The radiosity a gather ray's hit g sends back along -d: its emission
 * (unless the emitters are the point's direct term), plus albedo x (its
 * direct light, computed there, + its indirect light). The indirect light is
 * the patches' where a patch stands for the hit's surface (indirect_at finds
 * the face of its own voxel column); elsewhere (between an engine's fins, on
 * a column or an arch finer than the voxel, where the bake lands no light)
 * the path goes on for depth <= CONTINUE_MAX: one bounce always, then by
 * Russian roulette on the albedo's largest channel (unbiased: a path that
 * goes on is divided by its chance). Without it such a hit brought its
 * direct light alone (and the light of faces beside it, which stand for
 * other surfaces): the 2CylinderEngine's fins got 0.60 of the path tracer's
 * indirect light. depth > CONTINUE_MAX takes the faces' light as found. */
static void hit_radiosity(const bk_job *j, const rt_hit *g, const float d[3], uint32_t key, int depth, float out[3])
{
    const rt_scene *rt = j->rt;
    float e[3] = {0, 0, 0}, alb[3], irr[3], ea[3] = {0, 0, 0}, ind[3];
    if (!j->area_direct) rt_emission_seen(rt, g, d, e);
    radm_scene_albedo_at(rt->s, g->tri, g->b1, g->b2, alb);
    rt_punctual_irradiance(rt, g->p, g->ng, irr);
    if (j->area_direct) rt_emitter_irradiance(rt, 2, g->p, g->ng, ea);
    const int own = indirect_at(j, g->p, g->ng, ind) == 2;
    if (!own && depth <= CONTINUE_MAX) {
        const float amax = fmaxf(alb[0], fmaxf(alb[1], alb[2])), q = depth == 1 ? 1.0f : fminf(1.0f, amax);
        ind[0] = ind[1] = ind[2] = 0.0f;
        if (amax > 0.0f && (depth == 1 || gather_shift(key ^ 0x5bd1e995u) < q)) {
            continued_irradiance(j, g, key, depth, ind);
            for (int c = 0; c < 3; c++) ind[c] /= q;
        }
    }
    for (int c = 0; c < 3; c++) out[c] = e[c] + alb[c] * (irr[c] + ea[c] + ind[c]);
}

/* The gather pattern's rays at h, shifted by key: acc gets each hit's
 * radiosity times its weight w, *nfar the weight the patches' light takes
 * (1 - w of the hits, and the rays that meet nothing within reach but
 * something beyond it), *sky the rays that meet nothing at all. near: the
 * near field (rays out to two voxels, w falling from one voxel to two);
 * else a final gather (rays as far as the scene goes, w = 1). */
static void gather_rays(const bk_job *j, const rt_hit *h, uint32_t key, int near, double acc[3], double *nfar, int *sky)
{
    const rt_scene *rt = j->rt;
    float t[3], bt[3], o[3];
    rt_onb(h->ng, t, bt);
    rt_offset(rt, h->p, h->ng, o);
    const double h_vox = j->asset->meta.voxel_size;
    const float reach = near ? (float)(2.0 * h_vox) : INFINITY;
    acc[0] = acc[1] = acc[2] = 0.0;
    *nfar = 0.0;
    *sky = 0;
    const double s1 = gather_shift(2u * key), s2 = gather_shift(2u * key + 1u);
    for (int k = 0; k < GATHER_RAYS; k++) {
        float d[3];
        gather_direction(h->ng, t, bt, k, s1, s2, d);
        rt_hit g;
        if (!rt_intersect(rt, o, d, reach, &g)) {
            if (!near) continue; /* the final gather: nothing (no sky light) */
            if (rt_visible(rt, o, d, INFINITY))
                (*sky)++; /* the sky: nothing */
            else
                *nfar += 1.0;
            continue;
        }
        float dd[3] = {g.p[0] - o[0], g.p[1] - o[1], g.p[2] - o[2]};
        double sf = sqrt((double)rt_dot(dd, dd)) / h_vox - 1.0;
        sf = sf < 0 ? 0 : sf > 1 ? 1 : sf;
        double w = near ? 1.0 - sf * sf * (3.0 - 2.0 * sf) : 1.0;
        /* the near field's hits take the faces' light as found (a point
         * with its own face has the patches' light to blend toward) */
        float rad[3];
        hit_radiosity(j, &g, d, key + (uint32_t)k * 0x2545f491u, near ? CONTINUE_MAX + 1 : 1, rad);
        for (int c = 0; c < 3; c++) acc[c] += w * rad[c];
        *nfar += 1.0 - w;
    }
}

/* With radm_render_options.final_gather, gathered_indirect is a final
 * gather: the same pattern of rays against the real triangles as far as the
 * scene goes. A ray that
 * meets a surface brings that surface's radiosity toward the point: albedo
 * x (its direct light, computed there, + its patches' indirect light; 0
 * where no patch stands for it), plus its emission unless the emitters are
 * the point's own direct term (feed direct, where counting it again doubled
 * the Cornell box's light); a ray that meets nothing brings nothing (no sky
 * light). The first bounce is exact at every pixel and the patches carry
 * the later ones. The near field below instead gives the rays that meet
 * nothing within two voxels the patch's mean far radiance (far_task).
 * Measured in docs/BENCHMARKS.md ("The final gather"): with the paths
 * carried on between surfaces no patch stands for (hit_radiosity), 8% grain
 * per pixel on the Cornell box at 256 rays a pixel. */
static void gathered_indirect(const bk_job *j, const rt_hit *h, uint32_t key, float out[3])
{
    float far[3], far_rad[3];
    const int found = indirect_at_far(j, h->p, h->ng, far, far_rad); /* 2: p's own face */
    if (j->nearest) {
        memcpy(out, far, sizeof far);
        return;
    }
    const int near = found == 2 && !j->final_gather; /* else a final gather */
    double acc[3], nfar;
    int sky;
    gather_rays(j, h, key, near, acc, &nfar, &sky);
    if (near && sky < GATHER_RAYS) {
        /* the far directions take the patches' far radiance (far_task), per
         * ray that meets the scene: R / (R - sky) over those rays, as the
         * patch's own figure counts them, so this sample's count of sky
         * rays (64 rays: +-0.06 of the hemisphere) makes no grain */
        const double fs = nfar * GATHER_RAYS / (double)(GATHER_RAYS - sky);
        for (int c = 0; c < 3; c++) acc[c] += fs * far_rad[c];
    }
    for (int c = 0; c < 3; c++) out[c] = (float)(acc[c] / GATHER_RAYS);
}

/* The radiance the near field's far directions get, per patch. The
 * patches' irradiance E_p is the mean over the patch of all its
 * directions, the near walls' included; the near field's hits bring those
 * walls again, so far rays that took E_p (scaled for the sky) counted the
 * near walls' light a second time in proportion to the far directions, and
 * gave the far directions the near walls' light where those are darker
 * than what lies beyond. Here the near field is run at FAR_POINTS points of the
 * patch's own surface (those where the display runs it: their own face
 * found), and the far directions get what of E_p the near field does not
 * bring: L_far = (E_p - near) (1 - sky) / far, near the mean light of the
 * hits, far the mean weight left to the patches' light and sky the share of
 * rays that meet nothing at all (a sample scales its far rays by R / (R -
 * its sky rays), as before: without that the count of sky rays in 64 made
 * grain, 0.57 of the mean between neighbouring pixels on the Cornell box's
 * back wall at 600 patches, which looks out through the open front; 0.08
 * with it). So the display's mean
 * over a patch is the patch's irradiance, and within the patch the near
 * field moves it where the geometry finer than a voxel says (a contact
 * shadow keeps its dark hits and loses far directions). Where the near
 * field brings more than E_p (the patch under-counts a sunlit edge its
 * hits see), L_far is 0; where almost no direction is far E_p (the rule
 * of before) is blended in, so a few far rays cannot carry a large
 * quotient. */
#define FAR_POINTS 16u
#define FAR_MIN    0.05 /* far weight under which the old rule is blended in */

typedef struct far_job {
    const bk_job *j;
    float *out;
    float *pts, *nrm; /* each patch's FAR_POINTS surface points and normals (depth_task) */
    float *depth;     /* each patch's surface range along its axis (depth_task) */
} far_job;

/* Each patch's surface points (rt_patch_surface, as the bake samples it) and
 * the range they span along the patch's axis (bk_job.depth). */
static void depth_task(void *user, uint32_t task)
{
    const far_job *f = user;
    const bk_job *j = f->j;
    const radm_asset *a = j->asset;
    for (uint32_t p = task * 16u; p < a->meta.patch_count && p < task * 16u + 16u; p++) {
        float *pts = f->pts + (size_t)p * 3 * FAR_POINTS, *nrm = f->nrm + (size_t)p * 3 * FAR_POINTS;
        rt_patch_surface(j->rt, a, p, FAR_POINTS, pts, nrm);
        const int dim = a->patches[p].axis / 2;
        float lo = INFINITY, hi = -INFINITY;
        for (uint32_t k = 0; k < FAR_POINTS; k++) {
            lo = fminf(lo, pts[3 * k + (uint32_t)dim]);
            hi = fmaxf(hi, pts[3 * k + (uint32_t)dim]);
        }
        f->depth[2 * (size_t)p] = lo;
        f->depth[2 * (size_t)p + 1] = hi;
    }
}

static void far_task(void *user, uint32_t task)
{
    const far_job *f = user;
    const bk_job *j = f->j;
    const radm_asset *a = j->asset;
    for (uint32_t p = task * 16u; p < a->meta.patch_count && p < task * 16u + 16u; p++) {
        const float *e = j->irr + (size_t)p * 3;
        float *out = f->out + (size_t)p * 3;
        memcpy(out, e, sizeof(float) * 3);
        if (!(a->patches[p].flags & RADM_PATCH_IN_MATRIX)) continue;
        const float *pts = f->pts + (size_t)p * 3 * FAR_POINTS, *nrm = f->nrm + (size_t)p * 3 * FAR_POINTS;
        double near[3] = {0, 0, 0}, wfar = 0.0, nsky = 0.0;
        uint32_t used = 0;
        for (uint32_t k = 0; k < FAR_POINTS; k++) {
            rt_hit h;
            memset(&h, 0, sizeof h);
            memcpy(h.p, pts + 3 * k, sizeof h.p);
            memcpy(h.ng, nrm + 3 * k, sizeof h.ng);
            float ind[3];
            if (indirect_at(j, h.p, h.ng, ind) != 2) continue; /* a final gather there */
            double acc[3], nf;
            int sky;
            gather_rays(j, &h, (p * FAR_POINTS + k) * 0x9e3779b9u + 0x7f4a7c15u, 1, acc, &nf, &sky);
            for (int c = 0; c < 3; c++) near[c] += acc[c];
            wfar += nf;
            nsky += sky;
            used++;
        }
        if (!used) continue;
        const double rays = (double)used * GATHER_RAYS, ff = wfar / rays, fsky = nsky / rays;
        const double t = ff >= FAR_MIN ? 1.0 : ff / FAR_MIN;
        for (int c = 0; c < 3; c++) {
            const double rest = fmax(0.0, (double)e[c] - near[c] / rays);
            out[c] = (float)(t * (ff > 0.0 ? rest * (1.0 - fsky) / ff : 0.0) + (1.0 - t) * (double)e[c]);
        }
    }
}

static void bk_row_at(const bk_job *j, uint32_t row)
{
    const rt_scene *rt = j->rt;
    for (uint32_t x = 0; x < j->width; x++) {
        double px[3] = {0, 0, 0};
        /* 2 x 2 fixed sub-pixel positions: anti-aliased edges (the gather's
         * pattern is shifted per sub-pixel, gathered_indirect) */
        for (int s = 0; s < 4; s++) {
            const size_t b = (((size_t)(row - j->band_y0) * j->width + x) * 4 + (size_t)s) * 3;
            float o[3], d[3];
            rt_camera_ray(&j->cam, j->width, j->height, x + 0.25 + 0.5 * (s & 1), row + 0.25 + 0.5 * (s >> 1), o, d);
            rt_hit h;
            if (!rt_intersect(rt, o, d, INFINITY, &h)) {
                if (j->cast_only) /* a zero normal: radm_indirect gives 0 */
                    for (int k = 0; k < 3; k++) j->band_pos[b + k] = j->band_nrm[b + k] = 0.0f;
                continue;
            }
            if (j->cast_only) {
                memcpy(&j->band_pos[b], h.p, sizeof h.p);
                memcpy(&j->band_nrm[b], h.ng, sizeof h.ng);
                continue;
            }
            float e[3], alb[3], irr[3], ea[3] = {0, 0, 0}, ind[3];
            rt_emission_seen(rt, &h, d, e);
            radm_scene_albedo_at(rt->s, h.tri, h.b1, h.b2, alb);
            rt_punctual_irradiance(rt, h.p, h.ng, irr);
            if (j->area_direct) emitter_irradiance(j, h.p, h.ng, ea);
            if (j->direct_only)
                ind[0] = ind[1] = ind[2] = 0.0f;
            else if (j->band_ind) /* the GPU's radm_indirect() */
                memcpy(ind, &j->band_ind[b], sizeof ind);
            else if (j->vol) /* the engine's path: one sample, nothing gathered */
                radm_volume_sample(j->vol, h.p, h.ng, ind);
            else
                gathered_indirect(j, &h, ((row * j->width + x) * 4u + (uint32_t)s) * 0x9e3779b9u, ind);
            for (int k = 0; k < 3; k++) px[k] += e[k] + alb[k] * (irr[k] + ea[k] + ind[k]);
        }
        for (int k = 0; k < 3; k++) j->rgb[((size_t)row * j->width + x) * 3 + (size_t)k] = (float)(px[k] * 0.25);
    }
}

static void bk_row(void *user, uint32_t row)
{
    const bk_job *j = user;
    bk_row_at(j, j->band_y0 + row);
}

/* Points mode: 256 points a task. */
static void bk_points(void *user, uint32_t task)
{
    const bk_job *j = user;
    for (size_t i = (size_t)task * 256; i < j->pt_count && i < (size_t)task * 256 + 256; i++) {
        rt_hit h;
        memset(&h, 0, sizeof h);
        memcpy(h.p, j->pt_p + 3 * i, sizeof h.p);
        memcpy(h.ng, j->pt_n + 3 * i, sizeof h.ng);
        if (j->vol)
            radm_volume_sample(j->vol, h.p, h.ng, j->pt_out + 3 * i);
        else
            gathered_indirect(j, &h, (uint32_t)i * 0x9e3779b9u, j->pt_out + 3 * i);
    }
}

/* The GL volume's display: bands of rows of at most 2^18 sub-pixels, each
 * cast, evaluated by radm_indirect() on the GPU (te_sample_points) and
 * shaded. */
static radm_result shade_gl_volume(bk_job *j, struct radm_gl *gl, uint32_t threads, radm_error *err)
{
    const uint32_t rows = (uint32_t)(262144u / (4u * j->width)) ? (uint32_t)(262144u / (4u * j->width)) : 1u;
    const size_t cap = (size_t)rows * j->width * 4 * 3;
    float *pos = malloc(cap * sizeof(float)), *nrm = malloc(cap * sizeof(float)), *ind = malloc(cap * sizeof(float));
    radm_result r = RADM_OK;
    if (!pos || !nrm || !ind)
        r = radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "render", UINT64_MAX, "out of memory for %u rows", rows);
    for (uint32_t y0 = 0; r == RADM_OK && y0 < j->height; y0 += rows) {
        const uint32_t band = j->height - y0 < rows ? j->height - y0 : rows;
        j->band_y0 = y0;
        j->band_pos = pos;
        j->band_nrm = nrm;
        j->band_ind = NULL;
        j->cast_only = 1;
        rt_parallel_rows(band, threads, bk_row, j);
        r = te_sample_points(gl, pos, nrm, (size_t)band * j->width * 4, ind, err);
        j->cast_only = 0;
        j->band_ind = ind;
        if (r == RADM_OK) rt_parallel_rows(band, threads, bk_row, j);
    }
    j->band_y0 = 0;
    j->band_ind = NULL;
    free(pos);
    free(nrm);
    free(ind);
    return r;
}

/* The direct irradiance of every patch, as the light it reflects is seen:
 * the mean of the direct light (the punctual lights by shadow rays and, for
 * a feed-direct file, the emissive triangles by the same fixed k x k pattern
 * the pixels use) at the points where the other patches' rays land on its
 * surface, each ray weighted by its patch's area / its ray count: the
 * exitance-weighted mean. So sum_i A_i sum_j F_ij rho_j D_j, the first
 * bounce the whole scene gets, is what the rays find on the real surfaces.
 *
 * The plain mean over the surface it stands for (rt_patch_surface's
 * PATCH_DIRECT_POINTS points, the bake's samples) weighs a sunlit slab edge
 * and the shaded recess behind it alike, though the neighbours see the one
 * and not the other (or the reverse): on the Godot zdm2 (1.85 m voxels, a
 * sun) its first bounce was 1.10 times the path tracer's over the patches
 * and 1.18 in the corridor the camera looks down; the exitance-weighted
 * mean gives 1.03 and 1.05 (`radm compare --per-patch --patch-bounces 1` of
 * a `--bounces 1` bake). The plain mean
 * stays in as a prior worth FEED_PRIOR of the patch's own area, which is
 * what a patch that few rays reach (a nook) keeps. One point (the patch's
 * centroid, as earlier) fed the transfer 0.63 of the light the surface
 * receives on Sponza, 0.74 on zdm2: the centroid of a voxel's surface falls
 * in its nooks (docs/BENCHMARKS.md, "Real scenes").
 *
 * The sums are fixed point (int64, atomic): the same bits whatever the
 * thread count. */
#define PATCH_DIRECT_POINTS 16u
#define FEED_RAYS           256u /* a patch's rays, PATCH_DIRECT_POINTS points in turn */
#define FEED_PRIOR          0.01 /* the plain mean's weight, in the patch's own area */

typedef struct pd_job {
    const rt_scene *rt;
    const radm_asset *asset;
    uint32_t area_side;
    float *out;               /* the plain means, then the result */
    float *pts, *nrm;         /* each patch's points, PATCH_DIRECT_POINTS x 3 */
    int64_t *sum;             /* per patch: the landed light per channel and the weight, fixed point */
    double q_light, q_weight; /* fixed-point units */
} pd_job;

/* The direct irradiance at p with normal n. */
static void direct_at(const pd_job *j, const float p[3], const float n[3], double out[3])
{
    float irr[3], ea[3] = {0, 0, 0};
    rt_punctual_irradiance(j->rt, p, n, irr);
    if (j->asset->meta.feed == RADM_FEED_DIRECT && j->rt->emitter_count)
        rt_emitter_irradiance(j->rt, j->area_side, p, n, ea);
    for (int c = 0; c < 3; c++) out[c] = (double)irr[c] + ea[c];
}

static void pd_task(void *user, uint32_t task)
{
    const pd_job *j = user;
    for (uint32_t p = task * 64u; p < j->asset->meta.patch_count && p < task * 64u + 64u; p++) {
        float *pts = j->pts + (size_t)p * 3 * PATCH_DIRECT_POINTS, *nrm = j->nrm + (size_t)p * 3 * PATCH_DIRECT_POINTS;
        rt_patch_surface(j->rt, j->asset, p, PATCH_DIRECT_POINTS, pts, nrm);
        double acc[3] = {0, 0, 0};
        for (uint32_t k = 0; k < PATCH_DIRECT_POINTS; k++) {
            double e[3];
            direct_at(j, pts + 3 * k, nrm + 3 * k, e);
            for (int c = 0; c < 3; c++) acc[c] += e[c];
        }
        for (int c = 0; c < 3; c++) j->out[(size_t)p * 3 + c] = (float)(acc[c] / PATCH_DIRECT_POINTS);
    }
}

static int64_t fixed(double v, double unit)
{
    const double q = v / unit;
    return q < 9.0e15 ? (int64_t)llround(q) : (int64_t)9.0e15; /* a ray's share, far under 2^63 / rays */
}

/* The rays of the patches in matrix: where each lands, the direct light
 * there, weighted by the patch's area over its ray count. */
static void feed_task(void *user, uint32_t task)
{
    const pd_job *j = user;
    const radm_asset *a = j->asset;
    for (uint32_t i = task * 64u; i < a->meta.patch_count && i < task * 64u + 64u; i++) {
        if (!(a->patches[i].flags & RADM_PATCH_IN_MATRIX)) continue;
        const float *pts = j->pts + (size_t)i * 3 * PATCH_DIRECT_POINTS;
        const float *nrm = j->nrm + (size_t)i * 3 * PATCH_DIRECT_POINTS;
        const double w = (double)a->patches[i].area / FEED_RAYS, s1 = gather_shift(2u * i),
                     s2 = gather_shift(2u * i + 1u);
        const int64_t wq = fixed(w, j->q_weight);
        for (uint32_t k = 0; k < FEED_RAYS; k++) {
            const float *pp = pts + 3 * (k % PATCH_DIRECT_POINTS), *nn = nrm + 3 * (k % PATCH_DIRECT_POINTS);
            float t[3], bt[3], o[3], d[3];
            rt_onb(nn, t, bt);
            rt_offset(j->rt, pp, nn, o);
            double u1 = radm_halton(k + 1, 5) + s1, u2 = radm_halton(k + 1, 7) + s2;
            u1 -= floor(u1);
            u2 -= floor(u2);
            const double r = sqrt(u1), ph = 6.283185307179586 * u2;
            const float lx = (float)(r * cos(ph)), ly = (float)(r * sin(ph)), lz = (float)sqrt(fmax(0.0, 1.0 - u1));
            for (int c = 0; c < 3; c++) d[c] = lx * t[c] + ly * bt[c] + lz * nn[c];
            rt_hit g;
            if (!rt_intersect(j->rt, o, d, INFINITY, &g)) continue;
            const int64_t to = rt_patch_member(j->rt, a, g.p, g.ng, 1);
            if (to < 0) continue;
            double e[3];
            direct_at(j, g.p, g.ng, e);
            int64_t *acc = j->sum + 4 * (size_t)to;
            for (int c = 0; c < 3; c++) __atomic_fetch_add(&acc[c], fixed(w * e[c], j->q_light), __ATOMIC_RELAXED);
            __atomic_fetch_add(&acc[3], wq, __ATOMIC_RELAXED);
        }
    }
}

static radm_result patch_direct_rt(const rt_scene *rt, const radm_asset *asset, uint32_t area_side, uint32_t threads,
                                   float *out, radm_error *err)
{
    const uint32_t n = asset->meta.patch_count;
    pd_job j = {rt, asset, area_side, out, NULL, NULL, NULL, 0.0, 0.0};
    j.pts = malloc(sizeof(float) * 6 * PATCH_DIRECT_POINTS * (size_t)(n ? n : 1));
    j.nrm = j.pts ? j.pts + 3 * PATCH_DIRECT_POINTS * (size_t)n : NULL;
    j.sum = calloc(4 * (size_t)(n ? n : 1), sizeof(int64_t));
    if (!j.pts || !j.sum) {
        free(j.pts);
        free(j.sum);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "render", UINT64_MAX,
                              "out of memory for the direct light of %u patches", n);
    }
    rt_parallel_rows((n + 63u) / 64u, threads, pd_task, &j);
    double top = 0.0, amax = 0.0;
    for (size_t k = 0; k < 3 * (size_t)n; k++) top = fmax(top, (double)out[k]);
    for (uint32_t p = 0; p < n; p++) amax = fmax(amax, (double)asset->patches[p].area);
    if (top > 0.0 && amax > 0.0) {
        /* a ray's light up to 64 x the brightest patch's mean in 2^40 steps */
        j.q_light = amax / FEED_RAYS * 64.0 * top / 1099511627776.0;
        j.q_weight = amax / FEED_RAYS / 1099511627776.0;
        rt_parallel_rows((n + 63u) / 64u, threads, feed_task, &j);
        for (uint32_t p = 0; p < n; p++) {
            const double prior = FEED_PRIOR * (double)asset->patches[p].area;
            const double wsum = (double)j.sum[4 * (size_t)p + 3] * j.q_weight;
            for (int c = 0; c < 3; c++) {
                const size_t i = 3 * (size_t)p + (size_t)c;
                const double landed = (double)j.sum[4 * (size_t)p + (size_t)c] * j.q_light;
                out[i] = (float)((landed + prior * (double)out[i]) / (wsum + prior));
            }
        }
    }
    free(j.pts);
    free(j.sum);
    return RADM_OK;
}

static radm_result patch_direct(const radm_scene *scene, const radm_asset *asset, uint32_t area_side, uint32_t threads,
                                float *out, radm_error *err)
{
    rt_scene rt;
    radm_result r = rt_create(scene, &rt, err);
    if (r != RADM_OK) return r;
    r = patch_direct_rt(&rt, asset, area_side, threads, out, err);
    rt_destroy(&rt);
    return r;
}

/* Shades every pixel with the patches' indirect light: exitance (N x 3,
 * patch order, the part of B that is not direct light) is turned back into
 * irradiance here; o has its defaults filled. Shared by radm_render_baked
 * and radm_render_patches. */
static radm_result shade_patches(const radm_scene *scene, const radm_asset *asset, const float *exitance,
                                 const float *feed, const radm_render_options *opts, struct radm_gl *gl, float *rgb,
                                 const bk_job *points, radm_error *err)
{
    const radm_render_options o = *opts;
    const uint32_t n = asset->meta.patch_count;
    float *ind = malloc(sizeof(float) * 3 * (size_t)(n ? n : 1));
    if (!ind)
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "render", UINT64_MAX, "out of memory for %u patches",
                              n);
    /* Exitance T x back to the irradiance that produced it. */
    for (uint32_t p = 0; p < n; p++)
        for (int k = 0; k < 3; k++) {
            float al = asset->patches[p].albedo[k];
            size_t i = (size_t)p * 3 + (size_t)k;
            ind[i] = al > 1e-4f ? exitance[i] / al : 0.0f;
        }

    rt_scene rt;
    radm_volume *vol = NULL;
    radm_result r = RADM_OK;
    const int gl_volume = gl && o.indirect_volume && !o.direct_only;
    if (o.indirect_volume && !gl_volume) {
        r = radm_volume_create(asset, NULL, &vol, err);
        if (r == RADM_OK) r = radm_volume_update_with(vol, ind, feed, err);
        if (r != RADM_OK) {
            radm_volume_destroy(vol);
            free(ind);
            return r;
        }
    }
    r = rt_create(scene, &rt, err);
    if (r != RADM_OK) {
        radm_volume_destroy(vol);
        free(ind);
        return r;
    }
    bk_job j;
    memset(&j, 0, sizeof j);
    j.rt = &rt;
    j.asset = asset;
    j.irr = ind;
    j.width = o.width;
    j.height = o.height;
    j.area_side = o.area_samples;
    j.area_direct = asset->meta.feed == RADM_FEED_DIRECT;
    j.direct_only = o.direct_only;
    j.nearest = o.nearest_patch;
    j.final_gather = o.final_gather;
    j.vol = vol;
    j.rgb = rgb;
    float *far = NULL, *surf = NULL;
    if (!vol && !gl_volume && !o.direct_only && n) {
        far = malloc(sizeof(float) * 3 * (size_t)n);
        surf = malloc(sizeof(float) * (6 * FAR_POINTS + 2) * (size_t)n);
        if (!far || !surf) {
            rt_destroy(&rt);
            free(far);
            free(surf);
            free(ind);
            return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "render", UINT64_MAX,
                                  "out of memory for %u patches", n);
        }
        far_job fj = {&j, far, surf, surf + 3 * FAR_POINTS * (size_t)n, surf + 6 * FAR_POINTS * (size_t)n};
        rt_parallel_rows((n + 15u) / 16u, o.threads, depth_task, &fj);
        j.depth = fj.depth;
        if (!o.nearest_patch && !o.final_gather) {
            rt_parallel_rows((n + 15u) / 16u, o.threads, far_task, &fj);
            j.far = far;
        }
    }
    if (!points) rt_camera_setup(scene, o.camera, o.width, o.height, &j.cam);
    if (points) {
        j.pt_p = points->pt_p;
        j.pt_n = points->pt_n;
        j.pt_count = points->pt_count;
        j.pt_out = points->pt_out;
        rt_parallel_rows((uint32_t)((j.pt_count + 255) / 256), o.threads, bk_points, &j);
    } else if (gl_volume)
        r = shade_gl_volume(&j, gl, o.threads, err);
    else
        rt_parallel_rows(o.height, o.threads, bk_row, &j);
    rt_destroy(&rt);
    radm_volume_destroy(vol);
    free(far);
    free(surf);
    free(ind);
    return r;
}

radm_result radm_render_patches(const radm_scene *scene, const radm_asset *asset, const float *indirect,
                                const radm_render_options *opts, float *rgb, radm_render_stats *stats, radm_error *err)
{
    const double t0 = radm_monotonic_seconds();
    if (!scene || !asset || !indirect || !opts || !rgb)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "render", UINT64_MAX,
                              "radm_render_patches: NULL argument");
    radm_render_options o = *opts;
    if (!o.width) o.width = 256;
    if (!o.height) o.height = 256;
    if (!o.area_samples) o.area_samples = 8;
    if (o.camera >= 0 && (uint32_t)o.camera >= scene->camera_count && scene->camera_count)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "camera", UINT64_MAX,
                              "camera %d does not exist (the scene has %u)", o.camera, scene->camera_count);
    radm_result r = shade_patches(scene, asset, indirect, NULL, &o, NULL, rgb, NULL, err);
    if (r == RADM_OK && stats) {
        memset(stats, 0, sizeof *stats);
        stats->patches = asset->meta.patch_count;
        stats->feed = asset->meta.feed;
        double mean[3] = {0, 0, 0};
        for (size_t i = 0; i < (size_t)o.width * o.height * 3; i++) mean[i % 3] += rgb[i];
        for (int k = 0; k < 3; k++) stats->mean[k] = mean[k] / ((double)o.width * o.height);
        stats->seconds = radm_monotonic_seconds() - t0;
    }
    return r;
}

radm_result radm_render_indirect_points(const radm_scene *scene, const radm_asset *asset, const float *exitance,
                                        const radm_render_options *opts, const float *points, const float *normals,
                                        size_t count, float *out, radm_error *err)
{
    if (!scene || !asset || !exitance || !opts || (count && (!points || !normals || !out)))
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "render", UINT64_MAX,
                              "radm_render_indirect_points: NULL argument");
    if (count > (size_t)UINT32_MAX * 256)
        return radm_error_set(err, RADM_ERROR_TOO_LARGE, "", "render", UINT64_MAX, "%zu points is too many", count);
    radm_render_options o = *opts;
    o.direct_only = 0;
    if (!o.area_samples) o.area_samples = 8;
    bk_job pts;
    memset(&pts, 0, sizeof pts);
    pts.pt_p = points;
    pts.pt_n = normals;
    pts.pt_count = count;
    pts.pt_out = out;
    return shade_patches(scene, asset, exitance, NULL, &o, NULL, NULL, &pts, err);
}

/* An open baked scene: the extension's .radm (mapped, or the glb's own
 * bytes) and its asset. */
struct radm_baked {
    radm_asset asset;
    radm_file_bytes bytes;
    uint8_t *embedded; /* the .radm inside the glb (bytes.data then points here) */
    char radm_path[1024];
};

radm_result radm_baked_open(const char *gltf_path, radm_baked **out, radm_error *err)
{
    *out = NULL;
    radm_baked *b = calloc(1, sizeof *b);
    if (!b) return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, gltf_path, "render", UINT64_MAX, "out of memory");
    radm_gltf_transfer_info info;
    radm_result r = radm_gltf_open_radm(gltf_path, &info, &b->bytes, &b->embedded, &b->asset, err);
    if (r != RADM_OK) {
        free(b);
        return r;
    }
    copy_str(b->radm_path, sizeof b->radm_path, info.buffer_view >= 0 ? gltf_path : info.radm_path);
    *out = b;
    return RADM_OK;
}

void radm_baked_close(radm_baked *b)
{
    if (!b) return;
    radm_gltf_release_radm(&b->bytes, b->embedded);
    free(b);
}

const radm_asset *radm_baked_asset(const radm_baked *b) { return &b->asset; }

/* The patches' light under the scene's own lights, as the display uses it:
 * the direct irradiance at each patch measured on the real triangles, the
 * runtime's frame on it, and what of B is not direct light (exitance). On
 * the GL backend with the volume wanted, *keep_gl keeps the runtime. */
static radm_result patch_light(const radm_baked *b, const radm_scene *scene, const radm_render_options *o,
                               float *exitance, float *feed, float *direct_irradiance, double *solve_ms,
                               radm_bc1_decoder *driver_rule, struct radm_gl **keep_gl, radm_error *err)
{
    const radm_asset *asset = &b->asset;
    const uint32_t n = asset->meta.patch_count;
    /* The direct light at each patch against the real triangles (the voxel
     * model's occluders are up to a voxel too big: a sun through a roof
     * opening would lose much of what it lights; its emitter faces sit up to
     * a voxel off the lamp). */
    float *punctual = direct_irradiance ? direct_irradiance : malloc(sizeof(float) * 3 * (size_t)(n ? n : 1));
    radm_result r = RADM_OK;
    if (!punctual)
        r = radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, b->radm_path, "render", UINT64_MAX,
                           "out of memory for %u patches", n);
    if (r == RADM_OK) r = patch_direct(scene, asset, o->area_samples, o->threads, punctual, err);
    *driver_rule = RADM_BC1_DECODER_INVALID;
    if (r == RADM_OK)
        r = te_indirect(asset, scene->lights, scene->light_count, punctual, o, exitance, feed, solve_ms, driver_rule,
                        keep_gl, err);
    if (r != RADM_OK && err && !err->file[0]) copy_str(err->file, sizeof err->file, b->radm_path);
    if (punctual != direct_irradiance) free(punctual);
    return r;
}

radm_result radm_baked_patch_light(const radm_baked *b, const radm_scene *scene, const radm_render_options *opts,
                                   float *exitance, float *direct_irradiance, radm_error *err)
{
    radm_render_options o = *opts;
    if (!o.area_samples) o.area_samples = 8;
    o.backend = RADM_RENDER_CPU;
    o.indirect_volume = 0;
    double ms = 0;
    radm_bc1_decoder rule;
    return patch_light(b, scene, &o, exitance, NULL, direct_irradiance, &ms, &rule, NULL, err);
}

radm_result radm_render_baked(const char *gltf_path, const radm_scene *scene, const radm_render_options *opts,
                              float *rgb, radm_render_stats *stats, radm_error *err)
{
    const double t0 = radm_monotonic_seconds();
    radm_render_options o = *opts;
    if (!o.width) o.width = 256;
    if (!o.height) o.height = 256;
    if (!o.area_samples) o.area_samples = 8;
    if (o.camera >= 0 && (uint32_t)o.camera >= scene->camera_count && scene->camera_count)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, gltf_path, "camera", UINT64_MAX,
                              "camera %d does not exist (the scene has %u)", o.camera, scene->camera_count);
    radm_baked *b = NULL;
    radm_result r = radm_baked_open(gltf_path, &b, err);
    if (r != RADM_OK) return r;
    const radm_asset *asset = &b->asset;
    const uint32_t n = asset->meta.patch_count;
    float *ind = malloc(sizeof(float) * 3 * (size_t)(n ? n : 1)),
          *feed = malloc(sizeof(float) * 3 * (size_t)(n ? n : 1));
    if (!ind || !feed) {
        r = radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, b->radm_path, "render", UINT64_MAX,
                           "out of memory for %u patches", n);
        free(ind);
        free(feed);
        radm_baked_close(b);
        return r;
    }
    double solve_ms = 0.0;
    radm_bc1_decoder driver_rule = RADM_BC1_DECODER_INVALID;
    struct radm_gl *gl = NULL; /* the GL backend's runtime, kept for radm_indirect() per pixel */
    r = patch_light(b, scene, &o, ind, feed, NULL, &solve_ms, &driver_rule, &gl, err);
    if (r == RADM_OK) r = shade_patches(scene, asset, ind, feed, &o, gl, rgb, NULL, err);
    te_release(gl);
    free(ind);
    free(feed);
    if (r == RADM_OK && stats) {
        memset(stats, 0, sizeof *stats);
        stats->patches = n;
        stats->file_rule = asset->meta.bc1_decoder;
        stats->driver_rule = driver_rule;
        stats->feed = asset->meta.feed;
        stats->solve_ms = solve_ms;
        double mean[3] = {0, 0, 0};
        for (size_t i = 0; i < (size_t)o.width * o.height * 3; i++) mean[i % 3] += rgb[i];
        for (int k = 0; k < 3; k++) stats->mean[k] = mean[k] / ((double)o.width * o.height);
        copy_str(stats->radm_path, sizeof stats->radm_path, b->radm_path);
        stats->seconds = radm_monotonic_seconds() - t0;
    }
    radm_baked_close(b);
    return r;
}
