/* The scene model's functions (radm_scene.h): freeing, texture sampling, the
 * material lookups. Nothing of glTF: the importer (formats/gltf) fills it. */
#include "radm_scene.h"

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
    free(scene->colors);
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

static int has_texture(const radm_scene *s, const radm_texture_ref *ref)
{
    return ref->texture >= 0 && (uint32_t)ref->texture < s->texture_count;
}

void radm_material_diffuse_factor(const radm_material *m, float out[3])
{
    const float keep = (1.0f - m->metallic) * (1.0f - m->transmission);
    for (int c = 0; c < 3; c++) out[c] = m->albedo[c] * keep;
}

int radm_scene_albedo_varies(const radm_scene *s, uint32_t t)
{
    if (s->colors) return 1;
    const radm_material *m = &s->materials[s->material[t]];
    return has_texture(s, &m->albedo_texture) || (m->metallic > 0 && has_texture(s, &m->metallic_texture)) ||
           (m->transmission > 0 && has_texture(s, &m->transmission_texture));
}

/* The largest (or, with want_min, smallest) value of each channel of a texture. */
static void texture_extreme(const radm_scene *s, const radm_texture_ref *ref, int want_min, float out[3])
{
    out[0] = out[1] = out[2] = 1.0f;
    if (!has_texture(s, ref)) return;
    const radm_texture *t = &s->textures[ref->texture];
    if (!t->rgb || !t->width || !t->height) return;
    for (int c = 0; c < 3; c++) out[c] = want_min ? 1.0f : 0.0f;
    for (size_t i = 0; i < (size_t)t->width * t->height; i++)
        for (int c = 0; c < 3; c++) {
            const float v = t->rgb[i * 3 + (size_t)c];
            out[c] = want_min ? (v < out[c] ? v : out[c]) : (v > out[c] ? v : out[c]);
        }
}

void radm_scene_albedo_max(const radm_scene *s, float *out)
{
    for (uint32_t m = 0; m < s->material_count; m++) {
        const radm_material *mt = &s->materials[m];
        float base[3], met[3], tr[3];
        texture_extreme(s, &mt->albedo_texture, 0, base);
        texture_extreme(s, &mt->metallic_texture, 1, met);
        texture_extreme(s, &mt->transmission_texture, 1, tr);
        const float keep = (1.0f - mt->metallic * met[2]) * (1.0f - mt->transmission * tr[0]);
        for (int c = 0; c < 3; c++) out[3 * (size_t)m + c] = mt->albedo[c] * base[c] * keep;
    }
    if (!s->colors) return;
    /* vertex colours scale it by their largest value over the material's triangles */
    float *cmax = calloc((size_t)s->material_count * 3 + 1, sizeof(float));
    if (!cmax) return; /* then the bound without colours (they only lower it) */
    for (uint32_t t = 0; t < s->triangle_count; t++) {
        const uint32_t m = s->material[t];
        for (int k = 0; k < 3; k++)
            for (int c = 0; c < 3; c++) {
                const float v = s->colors[(size_t)t * 9 + 3 * (size_t)k + (size_t)c];
                if (v > cmax[3 * (size_t)m + c]) cmax[3 * (size_t)m + c] = v;
            }
    }
    for (size_t k = 0; k < (size_t)s->material_count * 3; k++) out[k] *= cmax[k];
    free(cmax);
}

void radm_scene_albedo_at(const radm_scene *s, uint32_t t, float b1, float b2, float out[3])
{
    if (!s->material || t >= s->triangle_count || s->material[t] >= s->material_count) {
        out[0] = out[1] = out[2] = 0.0f; /* no material: reflects nothing */
        return;
    }
    const radm_material *m = &s->materials[s->material[t]];
    sample_ref(s, &m->albedo_texture, t, b1, b2, out);
    float metallic = m->metallic, transmission = m->transmission, tex[3];
    if (metallic > 0 && has_texture(s, &m->metallic_texture)) {
        sample_ref(s, &m->metallic_texture, t, b1, b2, tex);
        metallic *= tex[2];
    }
    if (transmission > 0 && has_texture(s, &m->transmission_texture)) {
        sample_ref(s, &m->transmission_texture, t, b1, b2, tex);
        transmission *= tex[0];
    }
    const float keep = (1.0f - metallic) * (1.0f - transmission);
    if (s->colors) {
        const float *q = s->colors + (size_t)t * 9, b0 = 1.0f - b1 - b2;
        for (int c = 0; c < 3; c++) out[c] *= b0 * q[c] + b1 * q[3 + c] + b2 * q[6 + c];
    }
    for (int c = 0; c < 3; c++) out[c] *= m->albedo[c] * keep;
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
