/* classical_cpu.c: the classical Jacobi radiosity on the CPU (radm_classical.h). */
#include <stdlib.h>
#include <string.h>

#include <cblas.h>

#include "radm_classical.h"
#include "radm_common.h"

void openblas_set_num_threads(int num_threads);

struct radm_classical {
    const float *F;
    uint32_t n;
    float *albedo; /* n x 3 */
    float *b;      /* n x 3: B_j */
    float *y;      /* n x 3: F B_j */
};

radm_result radm_classical_create(const float *F, uint32_t n, const float *albedo, uint32_t threads,
                                  radm_classical **out, radm_error *err)
{
    *out = NULL;
    if (!F || !albedo || n == 0)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "classical", UINT64_MAX,
                              "classical solver needs F, albedo and n > 0 (n = %u)", n);
    radm_classical *c = calloc(1, sizeof *c);
    const size_t vec = (size_t)n * 3;
    if (c) {
        c->albedo = malloc(vec * sizeof(float));
        c->b = malloc(vec * sizeof(float));
        c->y = malloc(vec * sizeof(float));
    }
    if (!c || !c->albedo || !c->b || !c->y) {
        radm_classical_destroy(c);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "classical", UINT64_MAX,
                              "out of memory for %u patches", n);
    }
    memcpy(c->albedo, albedo, vec * sizeof(float));
    c->F = F;
    c->n = n;
    openblas_set_num_threads((int)radm_threads_resolve(threads));
    *out = c;
    return RADM_OK;
}

void radm_classical_solve(radm_classical *c, const float *direct, const float *emission, int bounces, float *radiosity)
{
    const size_t vec = (size_t)c->n * 3;
    memcpy(c->b, direct, vec * sizeof(float));
    for (int k = 0; k < bounces; k++) {
        /* Y = F B: one pass over F for all three channels. */
        cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, (int)c->n, 3, (int)c->n, 1.0f, c->F, (int)c->n, c->b, 3,
                    0.0f, c->y, 3);
        for (size_t i = 0; i < vec; i++) c->b[i] = direct[i] + c->albedo[i] * c->y[i];
    }
    for (size_t i = 0; i < vec; i++) radiosity[i] = c->b[i] + (emission ? emission[i] : 0.0f);
}

size_t radm_classical_bytes(const radm_classical *c)
{
    return (size_t)c->n * c->n * sizeof(float) + 3 * (size_t)c->n * 3 * sizeof(float);
}

void radm_classical_destroy(radm_classical *c)
{
    if (!c) return;
    free(c->albedo);
    free(c->b);
    free(c->y);
    free(c);
}
