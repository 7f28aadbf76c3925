/* synth.h: a synthetic Cornell-like transfer for the compression tests and
 * benchmark (header only): the five walls of the Cornell box (open front) cut
 * into square patches of about equal area, point-to-point form factors
 * cos_i cos_j A_j / (pi r^2 + A_j) (no occluders: the empty box is convex, so
 * none are needed), the usual albedos, T = M + M^2 + M^3 per channel with
 * M = diag(rho_c) F, and the direct light of a small lamp under the ceiling.
 * Float32 T, float64 accumulation in the products. */
#ifndef RADM_TEST_COMPRESS_SYNTH_H
#define RADM_TEST_COMPRESS_SYNTH_H

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define SYNTH_PI 3.14159265358979323846

typedef struct synth_scene {
    uint32_t m;
    float (*centre)[3];
    float (*normal)[3];
    uint8_t *axis;
    float (*albedo)[3];
    float area;
    float *T[3]; /* m*m each */
    float *D[3]; /* m each: albedo times direct irradiance of the lamp */
} synth_scene;

static void synth_free(synth_scene *s)
{
    free(s->centre);
    free(s->normal);
    free(s->axis);
    free(s->albedo);
    for (int c = 0; c < 3; c++) {
        free(s->T[c]);
        free(s->D[c]);
    }
    memset(s, 0, sizeof *s);
}

#ifdef SYNTH_CBLAS
#include <cblas.h>
#endif

/* C = A * B for m x m float matrices (float64 accumulation, or OpenBLAS
 * sgemm when SYNTH_CBLAS is defined: the benchmark's large sizes). */
static void synth_matmul(const float *A, const float *B, float *C, uint32_t m)
{
#ifdef SYNTH_CBLAS
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, (int)m, (int)m, (int)m, 1.0f, A, (int)m, B, (int)m, 0.0f, C,
                (int)m);
    return;
#endif
    double *row = malloc(m * sizeof *row);
    for (uint32_t i = 0; i < m; i++) {
        for (uint32_t j = 0; j < m; j++) row[j] = 0.0;
        for (uint32_t k = 0; k < m; k++) {
            double a = A[(size_t)i * m + k];
            if (a == 0.0) continue;
            const float *b = B + (size_t)k * m;
            for (uint32_t j = 0; j < m; j++) row[j] += a * b[j];
        }
        for (uint32_t j = 0; j < m; j++) C[(size_t)i * m + j] = (float)row[j];
    }
    free(row);
}

/* Builds the scene with about n_target patches; grey != 0 gives every wall
 * the white albedo (a grey scene: the three channels of T are equal). */
static int synth_build(synth_scene *s, uint32_t n_target, int grey)
{
    static const float W = 556.0f, H = 548.8f, Dp = 559.2f;
    static const float white[3] = {0.725f, 0.71f, 0.68f}, red[3] = {0.63f, 0.065f, 0.05f},
                       green[3] = {0.14f, 0.45f, 0.091f};
    /* walls: origin, u edge, v edge, normal, axis, albedo */
    struct wall {
        float o[3], u[3], v[3], n[3];
        uint8_t axis;
        const float *rho;
    } walls[5] = {
        {{0, 0, 0}, {W, 0, 0}, {0, 0, Dp}, {0, 1, 0}, 2, white},  /* floor */
        {{0, H, 0}, {W, 0, 0}, {0, 0, Dp}, {0, -1, 0}, 3, white}, /* ceiling */
        {{0, 0, Dp}, {W, 0, 0}, {0, H, 0}, {0, 0, -1}, 5, white}, /* back */
        {{W, 0, 0}, {0, H, 0}, {0, 0, Dp}, {-1, 0, 0}, 1, red},   /* red wall, x = W */
        {{0, 0, 0}, {0, H, 0}, {0, 0, Dp}, {1, 0, 0}, 0, green},  /* green wall, x = 0 */
    };
    memset(s, 0, sizeof *s);
    double total = 2.0 * W * Dp + W * H + 2.0 * H * Dp;
    double side = sqrt(total / n_target);
    uint32_t nu[5], nv[5], m = 0;
    for (int w = 0; w < 5; w++) {
        double lu = sqrt(walls[w].u[0] * walls[w].u[0] + walls[w].u[1] * walls[w].u[1] + walls[w].u[2] * walls[w].u[2]);
        double lv = sqrt(walls[w].v[0] * walls[w].v[0] + walls[w].v[1] * walls[w].v[1] + walls[w].v[2] * walls[w].v[2]);
        nu[w] = (uint32_t)fmax(1.0, floor(lu / side + 0.5));
        nv[w] = (uint32_t)fmax(1.0, floor(lv / side + 0.5));
        m += nu[w] * nv[w];
    }
    s->m = m;
    s->centre = malloc(m * sizeof *s->centre);
    s->normal = malloc(m * sizeof *s->normal);
    s->axis = malloc(m);
    s->albedo = malloc(m * sizeof *s->albedo);
    float *area = malloc(m * sizeof *area);
    if (!s->centre || !s->normal || !s->axis || !s->albedo || !area) return -1;
    uint32_t p = 0;
    for (int w = 0; w < 5; w++) {
        double lu = sqrt(walls[w].u[0] * walls[w].u[0] + walls[w].u[1] * walls[w].u[1] + walls[w].u[2] * walls[w].u[2]);
        double lv = sqrt(walls[w].v[0] * walls[w].v[0] + walls[w].v[1] * walls[w].v[1] + walls[w].v[2] * walls[w].v[2]);
        for (uint32_t a = 0; a < nu[w]; a++)
            for (uint32_t b = 0; b < nv[w]; b++, p++) {
                double fu = (a + 0.5) / nu[w], fv = (b + 0.5) / nv[w];
                for (int k = 0; k < 3; k++) {
                    s->centre[p][k] = (float)(walls[w].o[k] + fu * walls[w].u[k] + fv * walls[w].v[k]);
                    s->normal[p][k] = walls[w].n[k];
                    s->albedo[p][k] = grey ? white[1] : walls[w].rho[k];
                }
                s->axis[p] = walls[w].axis;
                area[p] = (float)(lu * lv / (nu[w] * nv[w]));
            }
    }
    s->area = area[0];
    float *F = malloc((size_t)m * m * sizeof *F);
    float *P = malloc((size_t)m * m * sizeof *P);
    float *Q = malloc((size_t)m * m * sizeof *Q);
    if (!F || !P || !Q) return -1;
    for (uint32_t i = 0; i < m; i++)
        for (uint32_t j = 0; j < m; j++) {
            double d[3], r2 = 0, ci = 0, cj = 0;
            for (int k = 0; k < 3; k++) {
                d[k] = s->centre[j][k] - s->centre[i][k];
                r2 += d[k] * d[k];
            }
            for (int k = 0; k < 3; k++) {
                ci += s->normal[i][k] * d[k];
                cj -= s->normal[j][k] * d[k];
            }
            double f = 0.0;
            if (i != j && ci > 0 && cj > 0) {
                double r = sqrt(r2);
                f = (ci / r) * (cj / r) * area[j] / (SYNTH_PI * r2 + area[j]);
            }
            F[(size_t)i * m + j] = (float)f;
        }
    const double lamp[3] = {278.0, 540.0, 279.6}, power = 4.0e6;
    for (int c = 0; c < 3; c++) {
        s->T[c] = malloc((size_t)m * m * sizeof(float));
        s->D[c] = malloc(m * sizeof(float));
        if (!s->T[c] || !s->D[c]) return -1;
        if (grey && c > 0) {
            memcpy(s->T[c], s->T[0], (size_t)m * m * sizeof(float));
            memcpy(s->D[c], s->D[0], m * sizeof(float));
            continue;
        }
        float *Mc = s->T[c];
        for (uint32_t i = 0; i < m; i++)
            for (uint32_t j = 0; j < m; j++) Mc[(size_t)i * m + j] = s->albedo[i][c] * F[(size_t)i * m + j];
        /* T = M (I + M (I + M)) = M + M^2 + M^3 */
        memcpy(P, Mc, (size_t)m * m * sizeof(float));
        for (uint32_t i = 0; i < m; i++) P[(size_t)i * m + i] += 1.0f; /* P = I + M */
        synth_matmul(Mc, P, Q, m);                                     /* Q = M + M^2 */
        for (uint32_t i = 0; i < m; i++) Q[(size_t)i * m + i] += 1.0f; /* Q = I + M + M^2 */
        memcpy(P, Mc, (size_t)m * m * sizeof(float));
        synth_matmul(P, Q, Mc, m); /* T = M + M^2 + M^3 */
        for (uint32_t i = 0; i < m; i++) {
            double d[3], r2 = 0, ci = 0;
            for (int k = 0; k < 3; k++) {
                d[k] = lamp[k] - s->centre[i][k];
                r2 += d[k] * d[k];
            }
            for (int k = 0; k < 3; k++) ci += s->normal[i][k] * d[k];
            double e = ci > 0 ? power * (ci / sqrt(r2)) / (4.0 * SYNTH_PI * r2) : 0.0;
            s->D[c][i] = (float)(s->albedo[i][c] * e);
        }
    }
    free(F);
    free(P);
    free(Q);
    free(area);
    return 0;
}

#endif
