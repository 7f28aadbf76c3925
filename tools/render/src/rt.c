/* rt.c: the scene ray tracer in world units (radm_raytrace), the camera,
 * emitters, punctual lights, RNG and the row-parallel loop shared by the
 * path tracer and the baked display. */
#include "rt.h"
#include "radm_common.h"
#include "radm_parallel.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

radm_result rt_create(const radm_scene *s, rt_scene *rt, radm_error *err)
{
    memset(rt, 0, sizeof *rt);
    rt->s = s;
    if (s->triangle_count == 0)
        return radm_error_set(err, RADM_ERROR_SCENE, "", "scene", UINT64_MAX, "the scene has no triangles to render");
    radm_result r = radm_raytrace_build(&rt->ray, s, NULL, 1.0, err);
    if (r != RADM_OK) return r;

    float ext = 0.0f;
    for (int k = 0; k < 3; k++) ext = fmaxf(ext, fmaxf(fabsf(s->bounds_min[k]), fabsf(s->bounds_max[k])));
    rt->scale = ext > 0.0f ? ext : 1.0f;

    rt->area = malloc(sizeof(float) * s->triangle_count);
    rt->emitter = malloc(sizeof(uint32_t) * s->triangle_count);
    rt->emitter_cdf = malloc(sizeof(double) * s->triangle_count);
    rt->emit_pdf_area = calloc(s->triangle_count, sizeof(double));
    if (!rt->area || !rt->emitter || !rt->emitter_cdf || !rt->emit_pdf_area) {
        rt_destroy(rt);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "render", UINT64_MAX, "out of memory for %u triangles",
                              s->triangle_count);
    }
    double total = 0.0;
    for (uint32_t t = 0; t < s->triangle_count; t++) {
        const float *p = s->positions + (size_t)t * 9;
        double e1[3], e2[3], c[3];
        for (int k = 0; k < 3; k++) {
            e1[k] = (double)p[3 + k] - p[k];
            e2[k] = (double)p[6 + k] - p[k];
        }
        c[0] = e1[1] * e2[2] - e1[2] * e2[1];
        c[1] = e1[2] * e2[0] - e1[0] * e2[2];
        c[2] = e1[0] * e2[1] - e1[1] * e2[0];
        double a = 0.5 * sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
        rt->area[t] = (float)a;
        const radm_material *m = &s->materials[s->material[t]];
        /* Power by the emission factor: a texture only scales it within
         * [0, factor], so the pdf stays positive wherever light comes out. */
        double lum = 0.2126 * m->emission[0] + 0.7152 * m->emission[1] + 0.0722 * m->emission[2];
        double mx = fmax(m->emission[0], fmax(m->emission[1], m->emission[2]));
        if (mx > 0.0 && a > 0.0) {
            double w = a * (lum > 0.0 ? lum : mx);
            total += w;
            rt->emitter[rt->emitter_count] = t;
            rt->emitter_cdf[rt->emitter_count] = total;
            rt->emitter_count++;
        }
    }
    rt->emitter_total = total;
    for (uint32_t i = 0; i < rt->emitter_count; i++) {
        const uint32_t t = rt->emitter[i];
        double w = rt->emitter_cdf[i] - (i ? rt->emitter_cdf[i - 1] : 0.0);
        rt->emit_pdf_area[t] = w / total / (double)rt->area[t];
    }
    for (uint32_t i = 0; i < rt->emitter_count; i++) rt->emitter_cdf[i] /= total;
    if (rt->emitter_count) rt->emitter_cdf[rt->emitter_count - 1] = 1.0;
    return RADM_OK;
}

void rt_destroy(rt_scene *rt)
{
    radm_raytrace_release(&rt->ray);
    free(rt->area);
    free(rt->emitter);
    free(rt->emitter_cdf);
    free(rt->emit_pdf_area);
    memset(rt, 0, sizeof *rt);
}

static void normalize3(float v[3])
{
    float l = sqrtf(rt_dot(v, v));
    if (l > 0.0f)
        for (int k = 0; k < 3; k++) v[k] /= l;
}

int rt_intersect(const rt_scene *rt, const float o[3], const float d[3], float tmax, rt_hit *h)
{
    radm_raytrace_hit hit;
    if (!radm_raytrace_first_hit(&rt->ray, o, d, tmax, &hit)) return 0;
    const radm_scene *s = rt->s;
    h->tri = hit.tri;
    h->t = hit.t;
    h->b1 = hit.u;
    h->b2 = hit.v;
    for (int k = 0; k < 3; k++) h->p[k] = o[k] + d[k] * h->t;
    memcpy(h->ng, hit.ng, sizeof h->ng);
    normalize3(h->ng);
    const float *n = s->normals + (size_t)h->tri * 9;
    const float b0 = 1.0f - h->b1 - h->b2;
    for (int k = 0; k < 3; k++) h->ns_front[k] = b0 * n[k] + h->b1 * n[3 + k] + h->b2 * n[6 + k];
    normalize3(h->ns_front);
    if (rt_dot(h->ns_front, h->ns_front) == 0.0f) memcpy(h->ns_front, h->ng, sizeof h->ng);
    if (rt_dot(h->ng, d) > 0.0f)
        for (int k = 0; k < 3; k++) h->ng[k] = -h->ng[k];
    return 1;
}

int rt_visible(const rt_scene *rt, const float o[3], const float d[3], float tmax)
{
    return !radm_raytrace_occluded(&rt->ray, o, d, tmax);
}

void rt_emission_seen(const rt_scene *rt, const rt_hit *h, const float d[3], float out[3])
{
    const radm_material *m = &rt->s->materials[rt->s->material[h->tri]];
    if (!m->double_sided && rt_dot(h->ns_front, d) >= 0.0f) {
        out[0] = out[1] = out[2] = 0.0f;
        return;
    }
    radm_scene_emission_at(rt->s, h->tri, h->b1, h->b2, out);
}

int rt_sample_emitter(const rt_scene *rt, double u, double v, rt_light_sample *ls)
{
    if (rt->emitter_count == 0) return 0;
    uint32_t lo = 0, hi = rt->emitter_count - 1;
    while (lo < hi) {
        uint32_t mid = (lo + hi) / 2;
        if (rt->emitter_cdf[mid] > u)
            hi = mid;
        else
            lo = mid + 1;
    }
    double c0 = lo ? rt->emitter_cdf[lo - 1] : 0.0, w = rt->emitter_cdf[lo] - c0;
    double uu = w > 0.0 ? (u - c0) / w : 0.5;
    uu = uu < 0.0 ? 0.0 : uu > 1.0 ? 1.0 : uu;
    const uint32_t t = rt->emitter[lo];
    /* Square to triangle (sqrt mapping), uniform in area. */
    double su = sqrt(uu);
    float b1 = (float)(su * (1.0 - v)), b2 = (float)(su * v);
    const float *p = rt->s->positions + (size_t)t * 9, *n = rt->s->normals + (size_t)t * 9;
    const float b0 = 1.0f - b1 - b2;
    for (int k = 0; k < 3; k++) {
        ls->p[k] = b0 * p[k] + b1 * p[3 + k] + b2 * p[6 + k];
        ls->n[k] = b0 * n[k] + b1 * n[3 + k] + b2 * n[6 + k];
    }
    normalize3(ls->n);
    ls->tri = t;
    ls->b1 = b1;
    ls->b2 = b2;
    ls->pdf_area = w / (double)rt->area[t];
    return 1;
}

void rt_offset(const rt_scene *rt, const float p[3], const float n[3], float out[3])
{
    const float eps = 1e-4f * rt->scale;
    for (int k = 0; k < 3; k++) out[k] = p[k] + n[k] * eps;
}

int rt_light_irradiance(const rt_scene *rt, uint32_t i, const float p[3], const float n[3], double out[3])
{
    const radm_light *l = &rt->s->lights[i];
    out[0] = out[1] = out[2] = 0.0;
    double L[3], dist = INFINITY, atten = 1.0;
    if (l->type == RADM_LIGHT_DIRECTIONAL) {
        for (int k = 0; k < 3; k++) L[k] = -l->direction[k];
    } else {
        for (int k = 0; k < 3; k++) L[k] = (double)l->position[k] - p[k];
        dist = sqrt(L[0] * L[0] + L[1] * L[1] + L[2] * L[2]);
        if (!(dist > 0.0)) return 0;
        atten = radm_khr_falloff(dist, l->range);
    }
    double len = sqrt(L[0] * L[0] + L[1] * L[1] + L[2] * L[2]);
    if (!(len > 0.0)) return 0;
    for (int k = 0; k < 3; k++) L[k] /= len;
    if (l->type == RADM_LIGHT_SPOT) {
        double cd = -(L[0] * l->direction[0] + L[1] * l->direction[1] + L[2] * l->direction[2]);
        atten *= radm_khr_cone(cd, l->inner_cone, l->outer_cone);
    }
    double cosine = L[0] * n[0] + L[1] * n[1] + L[2] * n[2];
    if (cosine <= 0.0 || atten <= 0.0) return 0;
    float o[3];
    rt_offset(rt, p, n, o);
    float dir[3] = {(float)L[0], (float)L[1], (float)L[2]};
    float tmax = isfinite(dist) ? (float)dist * (1.0f - 1e-4f) : INFINITY;
    if (!rt_visible(rt, o, dir, tmax)) return 0;
    for (int k = 0; k < 3; k++) out[k] = (double)l->color[k] * l->intensity * cosine * atten;
    return 1;
}

void rt_punctual_irradiance(const rt_scene *rt, const float p[3], const float n[3], float out[3])
{
    double irr[3] = {0, 0, 0};
    for (uint32_t i = 0; i < rt->s->light_count; i++) {
        double e[3];
        if (!rt_light_irradiance(rt, i, p, n, e)) continue;
        for (int k = 0; k < 3; k++) irr[k] += e[k];
    }
    for (int k = 0; k < 3; k++) out[k] = (float)irr[k];
}

void rt_emitter_irradiance(const rt_scene *rt, uint32_t k, const float p[3], const float n[3], float out[3])
{
    double acc[3] = {0, 0, 0};
    float o[3];
    rt_offset(rt, p, n, o);
    for (uint32_t a = 0; a < k; a++)
        for (uint32_t b = 0; b < k; b++) {
            rt_light_sample ls;
            if (!rt_sample_emitter(rt, (a + 0.5) / k, (b + 0.5) / k, &ls)) continue;
            float wv[3];
            for (int c = 0; c < 3; c++) wv[c] = ls.p[c] - o[c];
            float d2 = rt_dot(wv, wv), dist = sqrtf(d2);
            if (!(dist > 0.0f)) continue;
            for (int c = 0; c < 3; c++) wv[c] /= dist;
            float cx = rt_dot(n, wv), cy = -rt_dot(ls.n, wv);
            if (rt->s->materials[rt->s->material[ls.tri]].double_sided) cy = fabsf(cy);
            if (cx <= 0.0f || cy <= 0.0f || !rt_visible(rt, o, wv, dist * (1.0f - 1e-4f))) continue;
            float le[3];
            radm_scene_emission_at(rt->s, ls.tri, ls.b1, ls.b2, le);
            double g = (double)cx * cy / (RT_PI * d2 * ls.pdf_area);
            for (int c = 0; c < 3; c++) acc[c] += le[c] * g;
        }
    for (int c = 0; c < 3; c++) out[c] = (float)(acc[c] / ((double)k * k));
}

/* rt.h; the order and tests of bake/src/patches.c radm_patches_member. */
int64_t rt_patch_member(const rt_scene *rt, const radm_asset *asset, const float pw[3], const float n[3], int in_matrix)
{
    const radm_meta *m = &asset->meta;
    int ax = 0;
    for (int k = 1; k < 3; k++)
        if (fabsf(n[k]) > fabsf(n[ax])) ax = k;
    const uint32_t axis = (uint32_t)(2 * ax + (n[ax] < 0));
    const int u = (ax + 1) % 3, w2 = (ax + 2) % 3;
    const double sgn = n[ax] < 0 ? -1.0 : 1.0;
    double y[3], v[3];
    for (int k = 0; k < 3; k++) {
        y[k] = ((double)pw[k] - m->grid_origin[k]) / m->voxel_size;
        v[k] = floor(y[k]);
    }
    int64_t cand[45];
    double cd[45];
    int nc = 0;
    static const int along[5] = {0, -1, 1, -2, 2}, side[3] = {0, -1, 1};
    for (int q = 0; q < 5; q++)
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) {
                double w[3] = {v[0], v[1], v[2]};
                w[ax] += along[q];
                w[u] += side[a];
                w[w2] += side[b];
                const double plane = w[ax] + (sgn > 0 ? 1.0 : 0.0);
                if (sgn * (plane - y[ax]) < -1e-3) continue;
                if (w[0] < 0 || w[1] < 0 || w[2] < 0 || w[0] >= m->grid_dims[0] || w[1] >= m->grid_dims[1] ||
                    w[2] >= m->grid_dims[2])
                    continue;
                const int64_t f = radm_find_patch(asset, (uint32_t)w[0], (uint32_t)w[1], (uint32_t)w[2], axis);
                if (f < 0 || (in_matrix && !(asset->patches[f].flags & RADM_PATCH_IN_MATRIX))) continue;
                const double gu = fmax(0.0, fmax(w[u] - y[u], y[u] - w[u] - 1.0));
                const double gw = fmax(0.0, fmax(w[w2] - y[w2], y[w2] - w[w2] - 1.0));
                const double dd = (plane - y[ax]) * (plane - y[ax]) + gu * gu + gw * gw;
                int at = nc++;
                while (at > 0 && cd[at - 1] > dd) {
                    cand[at] = cand[at - 1];
                    cd[at] = cd[at - 1];
                    at--;
                }
                cand[at] = f;
                cd[at] = dd;
            }
    if (!nc) return -1;
    float o[3];
    rt_offset(rt, pw, n, o);
    for (int q = 0; q < nc; q++) {
        const radm_patch *pa = &asset->patches[cand[q]];
        float d[3];
        for (int k = 0; k < 3; k++)
            d[k] = (float)(m->grid_origin[k] + m->voxel_size * ((double)pa->voxel[k] + 0.5 + (k == ax ? sgn : 0.0))) -
                   o[k];
        const float len = sqrtf(rt_dot(d, d));
        if (!(len > 0.0f)) return cand[q];
        for (int k = 0; k < 3; k++) d[k] /= len;
        if (rt_visible(rt, o, d, len)) return cand[q];
    }
    return -1;
}

/* How deep a face's straight rays look for its surface, voxels: as far
 * behind the face as a surface still belongs to it (rt_patch_member). */
#define RT_SAMPLE_DEPTH 3.0

uint32_t rt_patch_surface(const rt_scene *rt, const radm_asset *asset, uint32_t p, uint32_t count, float *pts,
                          float *nrm)
{
    const radm_meta *m = &asset->meta;
    const radm_patch *pa = &asset->patches[p];
    const int dim = pa->axis / 2, t1 = (dim + 1) % 3, t2 = (dim + 2) % 3;
    const double sgn = (pa->axis & 1) ? -1.0 : 1.0, h = m->voxel_size;
    const double plane = m->grid_origin[dim] + h * ((double)pa->voxel[dim] + (sgn > 0 ? 1.0 : 0.0));
    uint32_t found = 0;
    /* bake/src/patches.c sample_surfaces: straight in, then the look's rays
     * behind the face, then any of theirs */
    for (int pass = 0; pass < 3 && found < count; pass++)
        for (uint32_t k = 1; k <= (pass ? 64u : 32u) && found < count; k++) {
            float o[3], d[3] = {0, 0, 0};
            o[dim] = (float)(plane + sgn * 1e-4 * h);
            o[t1] = (float)(m->grid_origin[t1] + h * ((double)pa->voxel[t1] + radm_halton(k, 2)));
            o[t2] = (float)(m->grid_origin[t2] + h * ((double)pa->voxel[t2] + radm_halton(k, 3)));
            double tmax = h * (RT_SAMPLE_DEPTH + 1e-4);
            if (pass == 0) {
                d[dim] = (float)-sgn;
            } else {
                double u1 = radm_halton(k, 5), u2 = radm_halton(k, 7), r = sqrt(u1), ph = 6.283185307179586 * u2;
                d[t1] = (float)(r * cos(ph));
                d[t2] = (float)(r * sin(ph));
                d[dim] = (float)(-sgn * sqrt(fmax(0.0, 1.0 - u1)));
                tmax = h * fmin((1.0 + 1e-4) / fmax(fabs((double)d[dim]), 1e-9), 6.0);
            }
            rt_hit hit;
            if (!rt_intersect(rt, o, d, (float)tmax, &hit)) continue;
            const int behind = floor(((double)hit.p[t1] - m->grid_origin[t1]) / h) == (double)pa->voxel[t1] &&
                               floor(((double)hit.p[t2] - m->grid_origin[t2]) / h) == (double)pa->voxel[t2];
            if ((pass == 1 && !behind) || (pass == 2 && behind)) continue;
            if (rt_patch_member(rt, asset, hit.p, hit.ng, 0) != (int64_t)p) continue; /* another face's surface */
            memcpy(pts + 3 * found, hit.p, sizeof hit.p);
            memcpy(nrm + 3 * found, hit.ng, sizeof hit.ng);
            found++;
        }
    /* fewer hits than count: the found ones repeat (none: the face's own points) */
    for (uint32_t k = found; k < count; k++) {
        if (found) {
            memcpy(pts + 3 * k, pts + 3 * (k % found), 3 * sizeof(float));
            memcpy(nrm + 3 * k, nrm + 3 * (k % found), 3 * sizeof(float));
            continue;
        }
        pts[3 * k + dim] = (float)(plane + sgn * 1e-4 * h);
        pts[3 * k + t1] = (float)(m->grid_origin[t1] + h * ((double)pa->voxel[t1] + radm_halton(k + 1, 2)));
        pts[3 * k + t2] = (float)(m->grid_origin[t2] + h * ((double)pa->voxel[t2] + radm_halton(k + 1, 3)));
        for (int c = 0; c < 3; c++) nrm[3 * k + c] = c == dim ? (float)sgn : 0.0f;
    }
    return found;
}

void rt_camera_setup(const radm_scene *s, int32_t index, uint32_t width, uint32_t height, rt_camera *cam)
{
    memset(cam, 0, sizeof *cam);
    cam->aspect = (float)width / (float)height;
    if (index >= 0 && (uint32_t)index < s->camera_count) {
        const radm_camera *c = &s->cameras[index];
        const float *m = c->world;
        for (int k = 0; k < 3; k++) {
            cam->right[k] = m[k];
            cam->up[k] = m[4 + k];
            cam->fwd[k] = -m[8 + k];
            cam->origin[k] = m[12 + k];
        }
        normalize3(cam->right);
        normalize3(cam->up);
        normalize3(cam->fwd);
        cam->perspective = c->perspective;
        cam->tan_half = tanf(c->yfov * 0.5f);
        cam->xmag = c->xmag;
        cam->ymag = c->ymag;
        return;
    }
    /* No camera: look at the bounds from +Z, the whole box in a 40 degree view. */
    float c[3], r = 0.0f;
    for (int k = 0; k < 3; k++) {
        c[k] = 0.5f * (s->bounds_min[k] + s->bounds_max[k]);
        r = fmaxf(r, 0.5f * (s->bounds_max[k] - s->bounds_min[k]));
    }
    cam->perspective = 1;
    cam->tan_half = tanf(0.35f);
    cam->right[0] = 1.0f;
    cam->up[1] = 1.0f;
    cam->fwd[2] = -1.0f;
    cam->origin[0] = c[0];
    cam->origin[1] = c[1];
    cam->origin[2] = c[2] + r + r / cam->tan_half;
}

void rt_camera_ray(const rt_camera *cam, uint32_t width, uint32_t height, double x, double y, float o[3], float d[3])
{
    const float sx = (float)(2.0 * x / width - 1.0), sy = (float)(1.0 - 2.0 * y / height);
    if (cam->perspective) {
        const float a = sx * cam->tan_half * cam->aspect, b = sy * cam->tan_half;
        for (int k = 0; k < 3; k++) {
            o[k] = cam->origin[k];
            d[k] = cam->fwd[k] + a * cam->right[k] + b * cam->up[k];
        }
        normalize3(d);
    } else {
        for (int k = 0; k < 3; k++) {
            o[k] = cam->origin[k] + sx * cam->xmag * cam->right[k] + sy * cam->ymag * cam->up[k];
            d[k] = cam->fwd[k];
        }
    }
}

/* splitmix64, to turn (pixel, seed) into well-mixed PCG state. */
static uint64_t mix64(uint64_t z)
{
    z += 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

void rt_rng_seed(rt_rng *r, uint64_t seq, uint64_t seed)
{
    r->state = 0;
    r->inc = (mix64(seq ^ mix64(seed)) << 1) | 1u;
    (void)rt_rng_next(r);
    r->state += mix64(seed + 0x632BE59BD9B4E019ull * (seq + 1));
    (void)rt_rng_next(r);
}

double rt_rng_next(rt_rng *r)
{
    uint64_t old = r->state;
    r->state = old * 6364136223846793005ull + r->inc;
    uint32_t xs = (uint32_t)(((old >> 18) ^ old) >> 27);
    uint32_t rot = (uint32_t)(old >> 59);
    uint32_t v = (xs >> rot) | (xs << ((32u - rot) & 31u));
    return (double)v * (1.0 / 4294967296.0);
}

uint32_t rt_default_threads(void)
{
    const uint32_t n = radm_online_processors();
    return n > 64 ? 64u : n;
}

void rt_parallel_rows(uint32_t rows, uint32_t threads, void (*fn)(void *user, uint32_t row), void *user)
{
    radm_parallel_for(fn, user, rows, threads ? threads : rt_default_threads());
}

void rt_onb(const float n[3], float t[3], float bt[3])
{
    /* Duff et al. 2017, branchless orthonormal basis. */
    float sign = n[2] >= 0.0f ? 1.0f : -1.0f;
    float a = -1.0f / (sign + n[2]), b = n[0] * n[1] * a;
    t[0] = 1.0f + sign * n[0] * n[0] * a;
    t[1] = sign * b;
    t[2] = -sign * n[0];
    bt[0] = b;
    bt[1] = sign + n[1] * n[1] * a;
    bt[2] = -n[1];
}
