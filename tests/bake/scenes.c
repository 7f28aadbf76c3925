/* In-memory test scenes (see scenes.h). */
#include "scenes.h"

#include <math.h>

#include <stdlib.h>
#include <string.h>

radm_scene *ts_new(void) { return calloc(1, sizeof(radm_scene)); }

void ts_free(radm_scene *s)
{
    if (!s) return;
    free(s->positions);
    free(s->normals);
    free(s->material);
    free(s->node);
    free(s->mesh);
    free(s->primitive);
    free(s->materials);
    free(s);
}

void ts_point_light(radm_scene *s, radm_light *storage, double x, double y, double z)
{
    memset(storage, 0, sizeof *storage);
    storage->type = RADM_LIGHT_POINT;
    storage->position[0] = (float)x;
    storage->position[1] = (float)y;
    storage->position[2] = (float)z;
    storage->intensity = 1;
    storage->color[0] = storage->color[1] = storage->color[2] = 1;
    s->lights = storage;
    s->light_count = 1;
}

uint32_t ts_material(radm_scene *s, float r, float g, float b, float er, float eg, float eb, int double_sided)
{
    s->materials = realloc(s->materials, sizeof(radm_material) * (s->material_count + 1));
    radm_material *m = &s->materials[s->material_count];
    memset(m, 0, sizeof *m);
    m->albedo[0] = r, m->albedo[1] = g, m->albedo[2] = b;
    m->emission[0] = er, m->emission[1] = eg, m->emission[2] = eb;
    m->albedo_texture.texture = -1;
    m->emission_texture.texture = -1;
    m->double_sided = double_sided;
    return s->material_count++;
}

static void add_tri(radm_scene *s, const double a[3], const double b[3], const double c[3], uint32_t mat)
{
    uint32_t t = s->triangle_count;
    s->positions = realloc(s->positions, sizeof(float) * 9 * (t + 1));
    s->normals = realloc(s->normals, sizeof(float) * 9 * (t + 1));
    s->material = realloc(s->material, sizeof(uint32_t) * (t + 1));
    s->node = realloc(s->node, sizeof(uint32_t) * (t + 1));
    s->mesh = realloc(s->mesh, sizeof(uint32_t) * (t + 1));
    s->primitive = realloc(s->primitive, sizeof(uint32_t) * (t + 1));
    const double *v[3] = {a, b, c};
    double e1[3], e2[3], n[3];
    for (int d = 0; d < 3; d++) e1[d] = b[d] - a[d], e2[d] = c[d] - a[d];
    n[0] = e1[1] * e2[2] - e1[2] * e2[1];
    n[1] = e1[2] * e2[0] - e1[0] * e2[2];
    n[2] = e1[0] * e2[1] - e1[1] * e2[0];
    double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (int k = 0; k < 3; k++)
        for (int d = 0; d < 3; d++) {
            s->positions[9 * t + 3 * k + d] = (float)v[k][d];
            s->normals[9 * t + 3 * k + d] = l > 0 ? (float)(n[d] / l) : 0.0f;
        }
    s->material[t] = mat;
    s->node[t] = s->mesh[t] = s->primitive[t] = 0;
    for (int k = 0; k < 3; k++)
        for (int d = 0; d < 3; d++) {
            float x = (float)v[k][d];
            if (t == 0 && k == 0) s->bounds_min[d] = s->bounds_max[d] = x;
            if (x < s->bounds_min[d]) s->bounds_min[d] = x;
            if (x > s->bounds_max[d]) s->bounds_max[d] = x;
        }
    s->triangle_count = t + 1;
}

void ts_quad(radm_scene *s, const double p0[3], const double p1[3], const double p2[3], const double p3[3],
             uint32_t mat, const double toward[3])
{
    ts_quad_split(s, p0, p1, p2, p3, mat, toward, 1);
}

void ts_quad_split(radm_scene *s, const double p0[3], const double p1[3], const double p2[3], const double p3[3],
                   uint32_t mat, const double toward[3], int sub)
{
    double e1[3], e2[3], n[3], c[3];
    for (int d = 0; d < 3; d++) {
        e1[d] = p1[d] - p0[d];
        e2[d] = p2[d] - p0[d];
        c[d] = 0.25 * (p0[d] + p1[d] + p2[d] + p3[d]);
    }
    n[0] = e1[1] * e2[2] - e1[2] * e2[1];
    n[1] = e1[2] * e2[0] - e1[0] * e2[2];
    n[2] = e1[0] * e2[1] - e1[1] * e2[0];
    double side = 0;
    for (int d = 0; d < 3; d++) side += n[d] * (toward[d] - c[d]);
    const double *q[4] = {p0, p1, p2, p3};
    if (side < 0) { /* reverse the winding */
        q[1] = p3;
        q[3] = p1;
    }
    for (int a = 0; a < sub; a++)
        for (int b = 0; b < sub; b++) {
            double uv[4][2] = {{(double)a / sub, (double)b / sub},
                               {(double)(a + 1) / sub, (double)b / sub},
                               {(double)(a + 1) / sub, (double)(b + 1) / sub},
                               {(double)a / sub, (double)(b + 1) / sub}};
            double P[4][3];
            for (int k = 0; k < 4; k++)
                for (int d = 0; d < 3; d++) {
                    double u = uv[k][0], v = uv[k][1];
                    P[k][d] =
                        (1 - u) * (1 - v) * q[0][d] + u * (1 - v) * q[1][d] + u * v * q[2][d] + (1 - u) * v * q[3][d];
                }
            add_tri(s, P[0], P[1], P[2], mat);
            add_tri(s, P[0], P[2], P[3], mat);
        }
}

void ts_box(radm_scene *s, const double mn[3], const double mx[3], uint32_t mat, int inward)
{
    double c[3], far[3];
    for (int d = 0; d < 3; d++) c[d] = 0.5 * (mn[d] + mx[d]);
    for (int a = 0; a < 3; a++)
        for (int side = 0; side < 2; side++) {
            int t1 = (a + 1) % 3, t2 = (a + 2) % 3;
            double p[4][3];
            double w = side ? mx[a] : mn[a];
            double uv[4][2] = {{mn[t1], mn[t2]}, {mx[t1], mn[t2]}, {mx[t1], mx[t2]}, {mn[t1], mx[t2]}};
            for (int k = 0; k < 4; k++) {
                p[k][a] = w;
                p[k][t1] = uv[k][0];
                p[k][t2] = uv[k][1];
            }
            memcpy(far, c, sizeof far);
            far[a] = side ? mx[a] + (mx[a] - mn[a]) : mn[a] - (mx[a] - mn[a]);
            ts_quad(s, p[0], p[1], p[2], p[3], mat, inward ? c : far);
        }
}

static void block(radm_scene *s, const double top[4][3], uint32_t mat)
{
    double c[3] = {0, 0, 0};
    for (int k = 0; k < 4; k++)
        for (int d = 0; d < 3; d++) c[d] += 0.25 * top[k][d];
    double above[3] = {c[0], c[1] * 4.0, c[2]};
    ts_quad(s, top[0], top[1], top[2], top[3], mat, above);
    c[1] *= 0.5;
    for (int k = 0; k < 4; k++) {
        const double *a = top[k], *b = top[(k + 1) % 4];
        double a0[3] = {a[0], 0, a[2]}, b0[3] = {b[0], 0, b[2]};
        double out[3] = {2 * (0.5 * (a[0] + b[0])) - c[0], c[1], 2 * (0.5 * (a[2] + b[2])) - c[2]};
        ts_quad(s, a, b, b0, a0, mat, out);
    }
}

radm_scene *ts_cornell(double f)
{
    radm_scene *s = ts_new();
    uint32_t white = ts_material(s, 0.725f, 0.71f, 0.68f, 0, 0, 0, 0);
    uint32_t red = ts_material(s, 0.63f, 0.065f, 0.05f, 0, 0, 0, 0);
    uint32_t green = ts_material(s, 0.14f, 0.45f, 0.091f, 0, 0, 0, 0);
    uint32_t light = ts_material(s, 0.78f, 0.78f, 0.78f, 17.0f, 12.0f, 4.0f, 0);
    const double X = 552.8 * f, Y = 548.8 * f, Z = 559.2 * f;
    double in[3] = {0.5 * X, 0.5 * Y, 0.5 * Z};
    double fl[4][3] = {{0, 0, 0}, {X, 0, 0}, {X, 0, Z}, {0, 0, Z}};
    ts_quad(s, fl[0], fl[1], fl[2], fl[3], white, in);
    double ce[4][3] = {{0, Y, 0}, {X, Y, 0}, {X, Y, Z}, {0, Y, Z}};
    ts_quad(s, ce[0], ce[1], ce[2], ce[3], white, in);
    double bk[4][3] = {{0, 0, Z}, {X, 0, Z}, {X, Y, Z}, {0, Y, Z}};
    ts_quad(s, bk[0], bk[1], bk[2], bk[3], white, in);
    double rw[4][3] = {{X, 0, 0}, {X, Y, 0}, {X, Y, Z}, {X, 0, Z}};
    ts_quad(s, rw[0], rw[1], rw[2], rw[3], red, in);
    double gw[4][3] = {{0, 0, 0}, {0, Y, 0}, {0, Y, Z}, {0, 0, Z}};
    ts_quad(s, gw[0], gw[1], gw[2], gw[3], green, in);
    double ly = Y - 0.5 * f;
    double li[4][3] = {{213 * f, ly, 227 * f}, {343 * f, ly, 227 * f}, {343 * f, ly, 332 * f}, {213 * f, ly, 332 * f}};
    double below[3] = {278 * f, 0, 280 * f};
    ts_quad(s, li[0], li[1], li[2], li[3], light, below);
    double sb[4][3] = {{130 * f, 165 * f, 65 * f},
                       {82 * f, 165 * f, 225 * f},
                       {240 * f, 165 * f, 272 * f},
                       {290 * f, 165 * f, 114 * f}};
    block(s, (const double(*)[3])sb, white);
    double tb[4][3] = {{423 * f, 330 * f, 247 * f},
                       {265 * f, 330 * f, 296 * f},
                       {314 * f, 330 * f, 456 * f},
                       {472 * f, 330 * f, 406 * f}};
    block(s, (const double(*)[3])tb, white);
    return s;
}

radm_scene *ts_two_rooms(double wall)
{
    radm_scene *s = ts_new();
    uint32_t white = ts_material(s, 0.8f, 0.8f, 0.8f, 0, 0, 0, 0);
    uint32_t light = ts_material(s, 0.8f, 0.8f, 0.8f, 5.0f, 5.0f, 5.0f, 0);
    double a0[3] = {0, 0, 0}, a1[3] = {1, 1, 1};
    ts_box(s, a0, a1, white, 1);
    double b0[3] = {1 + wall, 0, 0}, b1[3] = {2 + wall, 1, 1};
    ts_box(s, b0, b1, white, 1);
    double li[4][3] = {{0.4, 0.99, 0.4}, {0.6, 0.99, 0.4}, {0.6, 0.99, 0.6}, {0.4, 0.99, 0.6}};
    double below[3] = {0.5, 0, 0.5};
    ts_quad(s, li[0], li[1], li[2], li[3], light, below);
    return s;
}
