/* The plain-C half of radm/scene.h: freeing and sampling. */
#include "radm/scene.h"

#include <math.h>
#include <stdlib.h>

void radm_scene_free(radm_scene *scene)
{
    if (!scene) return;
    free(scene->positions);
    free(scene->normals);
    free(scene->uv[0]);
    free(scene->uv[1]);
    free(scene->material);
    free(scene->node);
    free(scene->mesh);
    free(scene->primitive);
    for (uint32_t i = 0; i < scene->texture_count; i++) {
        free(scene->textures[i].rgb);
        free(scene->textures[i].alpha);
    }
    free(scene->textures);
    free(scene->materials);
    free(scene->lights);
    free(scene->cameras);
    free(scene);
}

static int wrap_index(long i, long n, radm_wrap mode)
{
    switch (mode) {
    case RADM_WRAP_CLAMP: return (int)(i < 0 ? 0 : i >= n ? n - 1 : i);
    case RADM_WRAP_MIRROR: {
        long period = 2 * n;
        long m = ((i % period) + period) % period;
        return (int)(m < n ? m : period - 1 - m);
    }
    case RADM_WRAP_REPEAT:
    default: return (int)(((i % n) + n) % n);
    }
}

void radm_texture_sample(const radm_texture *t, float u, float v, float out[3])
{
    if (!t || !t->rgb || t->width == 0 || t->height == 0 || !isfinite(u) || !isfinite(v)) {
        out[0] = out[1] = out[2] = 1.0f;
        return;
    }
    /* texel centres at (i + 0.5) / width */
    double x = (double)u * t->width - 0.5, y = (double)v * t->height - 0.5;
    double fx = floor(x), fy = floor(y);
    double ax = x - fx, ay = y - fy;
    long x0 = (long)fx, y0 = (long)fy;
    int xs[2] = {wrap_index(x0, t->width, t->wrap_s), wrap_index(x0 + 1, t->width, t->wrap_s)};
    int ys[2] = {wrap_index(y0, t->height, t->wrap_t), wrap_index(y0 + 1, t->height, t->wrap_t)};
    double w[4] = {(1 - ax) * (1 - ay), ax * (1 - ay), (1 - ax) * ay, ax * ay};
    for (int c = 0; c < 3; c++) {
        double acc = 0;
        for (int k = 0; k < 4; k++) {
            const float *px = t->rgb + ((size_t)ys[k >> 1] * t->width + (size_t)xs[k & 1]) * 3;
            acc += w[k] * px[c];
        }
        out[c] = (float)acc;
    }
}

/* The texture coordinates of ref at (b1, b2) on triangle t; 0 without UVs. */
static int ref_uv(const radm_scene *s, const radm_texture_ref *ref, uint32_t t, float b1, float b2, float *tu,
                  float *tv)
{
    if (ref->texture < 0 || (uint32_t)ref->texture >= s->texture_count) return 0;
    const float *uv = s->uv[ref->texcoord < 2 ? ref->texcoord : 0];
    if (!uv) return 0;
    const float *q = uv + (size_t)t * 6;
    float b0 = 1.0f - b1 - b2;
    float u = b0 * q[0] + b1 * q[2] + b2 * q[4];
    float v = b0 * q[1] + b1 * q[3] + b2 * q[5];
    const float *m = ref->transform;
    *tu = m[0] * u + m[2] * v + m[4];
    *tv = m[1] * u + m[3] * v + m[5];
    return 1;
}

/* Bilinear alpha of a texture (1 without an alpha channel). */
static float texture_alpha(const radm_texture *t, float u, float v)
{
    if (!t || !t->alpha || t->width == 0 || t->height == 0 || !isfinite(u) || !isfinite(v)) return 1.0f;
    double x = (double)u * t->width - 0.5, y = (double)v * t->height - 0.5;
    double fx = floor(x), fy = floor(y), ax = x - fx, ay = y - fy;
    long x0 = (long)fx, y0 = (long)fy;
    int xs[2] = {wrap_index(x0, t->width, t->wrap_s), wrap_index(x0 + 1, t->width, t->wrap_s)};
    int ys[2] = {wrap_index(y0, t->height, t->wrap_t), wrap_index(y0 + 1, t->height, t->wrap_t)};
    double w[4] = {(1 - ax) * (1 - ay), ax * (1 - ay), (1 - ax) * ay, ax * ay}, acc = 0;
    for (int k = 0; k < 4; k++) acc += w[k] * t->alpha[(size_t)ys[k >> 1] * t->width + (size_t)xs[k & 1]];
    return (float)acc;
}

int radm_scene_has_cutouts(const radm_scene *s, uint32_t t)
{
    if (!s->material || s->material[t] >= s->material_count) return 0;
    return s->materials[s->material[t]].alpha_mode != RADM_ALPHA_OPAQUE;
}

int radm_scene_solid_at(const radm_scene *s, uint32_t t, float b1, float b2)
{
    if (!radm_scene_has_cutouts(s, t)) return 1;
    const radm_material *m = &s->materials[s->material[t]];
    float a = m->alpha, tu, tv;
    if (ref_uv(s, &m->albedo_texture, t, b1, b2, &tu, &tv))
        a *= texture_alpha(&s->textures[m->albedo_texture.texture], tu, tv);
    return a >= (m->alpha_mode == RADM_ALPHA_MASK ? m->alpha_cutoff : 0.5f);
}

static void sample_ref(const radm_scene *s, const radm_texture_ref *ref, uint32_t t, float b1, float b2, float out[3])
{
    out[0] = out[1] = out[2] = 1.0f;
    if (ref->texture < 0 || (uint32_t)ref->texture >= s->texture_count) return;
    const float *uv = s->uv[ref->texcoord < 2 ? ref->texcoord : 0];
    if (!uv) return;
    const float *q = uv + (size_t)t * 6;
    float b0 = 1.0f - b1 - b2;
    float u = b0 * q[0] + b1 * q[2] + b2 * q[4];
    float v = b0 * q[1] + b1 * q[3] + b2 * q[5];
    const float *m = ref->transform;
    float tu = m[0] * u + m[2] * v + m[4];
    float tv = m[1] * u + m[3] * v + m[5];
    radm_texture_sample(&s->textures[ref->texture], tu, tv, out);
}

void radm_scene_albedo_at(const radm_scene *s, uint32_t t, float b1, float b2, float out[3])
{
    const radm_material *m = &s->materials[s->material[t]];
    sample_ref(s, &m->albedo_texture, t, b1, b2, out);
    for (int c = 0; c < 3; c++) out[c] *= m->albedo[c];
}

void radm_scene_emission_at(const radm_scene *s, uint32_t t, float b1, float b2, float out[3])
{
    const radm_material *m = &s->materials[s->material[t]];
    if (m->emission[0] == 0 && m->emission[1] == 0 && m->emission[2] == 0) {
        out[0] = out[1] = out[2] = 0.0f;
        return;
    }
    sample_ref(s, &m->emission_texture, t, b1, b2, out);
    for (int c = 0; c < 3; c++) out[c] *= m->emission[c];
}
