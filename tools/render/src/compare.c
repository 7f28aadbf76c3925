/* compare.c: a baked render against a path-traced reference, and what the
 * baked indirect light adds (radm_render.h radm_compare_images). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "radm_render.h"

static double lum(const float *p) { return ((double)p[0] + p[1] + p[2]) / 3.0; }

/* Relative RMS of a against r over the means of block x block pixel tiles,
 * emitter pixels left out of each mean (tiles of emitters only drop out). */
static double block_rel_rms(const float *a, const float *r, const uint8_t *mask, uint32_t w, uint32_t h, uint32_t block,
                            uint32_t *blocks)
{
    double num = 0, den = 0;
    uint32_t nb = 0;
    for (uint32_t by = 0; by < h; by += block)
        for (uint32_t bx = 0; bx < w; bx += block) {
            double sa[3] = {0, 0, 0}, sr[3] = {0, 0, 0};
            uint32_t cnt = 0;
            for (uint32_t y = by; y < by + block && y < h; y++)
                for (uint32_t x = bx; x < bx + block && x < w; x++) {
                    size_t p = (size_t)y * w + x;
                    if (mask && mask[p]) continue;
                    for (int k = 0; k < 3; k++) {
                        sa[k] += a[3 * p + (size_t)k];
                        sr[k] += r[3 * p + (size_t)k];
                    }
                    cnt++;
                }
            if (!cnt) continue;
            nb++;
            for (int k = 0; k < 3; k++) {
                double d = (sa[k] - sr[k]) / cnt, m = sr[k] / cnt;
                num += d * d;
                den += m * m;
            }
        }
    if (blocks) *blocks = nb;
    return den > 0 ? sqrt(num / den) : NAN;
}

/* The artefact figure (radm_render.h) over block x block tiles. */
static void artefacts(const float *render, const float *direct, const float *ref, const uint8_t *mask, uint32_t w,
                      uint32_t h, uint32_t block, radm_compare_figures *out, uint8_t *flags)
{
    const uint32_t bw = (w + block - 1) / block, bh = (h + block - 1) / block;
    double *ir = malloc(sizeof(double) * bw * bh), *ib = malloc(sizeof(double) * bw * bh);
    double *rr = malloc(sizeof(double) * bw * bh);
    out->artefact_share = NAN;
    if (flags) memset(flags, 0, (size_t)bw * bh);
    if (!ir || !ib || !rr) {
        free(ir), free(ib), free(rr);
        return;
    }
    double mean = 0;
    uint32_t used = 0;
    for (uint32_t by = 0; by < bh; by++)
        for (uint32_t bx = 0; bx < bw; bx++) {
            double si = 0, sb = 0, sr = 0;
            uint32_t cnt = 0;
            for (uint32_t y = by * block; y < by * block + block && y < h; y++)
                for (uint32_t x = bx * block; x < bx * block + block && x < w; x++) {
                    const size_t p = (size_t)y * w + x;
                    if (mask && mask[p]) continue;
                    const double d = lum(direct + 3 * p);
                    si += lum(ref + 3 * p) - d;
                    sb += lum(render + 3 * p) - d;
                    sr += lum(ref + 3 * p);
                    cnt++;
                }
            const size_t b = (size_t)by * bw + bx;
            ir[b] = cnt ? si / cnt : NAN;
            ib[b] = cnt ? sb / cnt : NAN;
            rr[b] = cnt ? sr / cnt : NAN;
            if (cnt) {
                mean += ir[b];
                used++;
            }
        }
    mean = used ? mean / used : 0;
    for (size_t b = 0; b < (size_t)bw * bh; b++) {
        uint8_t f = 0;
        if (!isnan(ir[b]) && ir[b] >= 0.25 * rr[b] && ir[b] >= 0.05 * mean && ir[b] > 0) {
            out->artefact_eligible++;
            f = RADM_COMPARE_BLOCK_OK;
            if (ib[b] > 2.0 * ir[b]) {
                out->artefact_bright++;
                f = RADM_COMPARE_BLOCK_BRIGHT;
            } else if (ib[b] < 0.5 * ir[b]) {
                out->artefact_dark++;
                f = RADM_COMPARE_BLOCK_DARK;
            }
        }
        if (flags) flags[b] = f;
    }
    if (out->artefact_eligible)
        out->artefact_share = (double)(out->artefact_bright + out->artefact_dark) / out->artefact_eligible;
    free(ir), free(ib), free(rr);
}

radm_result radm_compare_images(const float *render, const float *direct, const float *reference,
                                const uint8_t *emitter_mask, uint32_t width, uint32_t height, uint32_t block,
                                radm_compare_figures *out, uint8_t *block_flags, radm_error *err)
{
    memset(out, 0, sizeof *out);
    if (!render || !direct || !reference || !width || !height || !block)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "compare", UINT64_MAX, "no images");
    const size_t n = (size_t)width * height;
    double ind_b = 0, ind_r = 0, tot_r = 0;
    uint32_t surf = 0;
    for (size_t p = 0; p < n; p++) {
        if (emitter_mask && emitter_mask[p]) {
            out->emitter_pixels++;
            continue;
        }
        surf++;
        ind_b += lum(render + 3 * p) - lum(direct + 3 * p);
        ind_r += lum(reference + 3 * p) - lum(direct + 3 * p);
        tot_r += lum(reference + 3 * p);
    }
    out->surface_pixels = surf;
    out->indirect_share = tot_r > 0 ? ind_r / tot_r : NAN;
    out->mean_indirect_ratio = ind_r > 0 ? ind_b / ind_r : NAN;
    out->block = block;
    out->block_rel_rms_with = block_rel_rms(render, reference, emitter_mask, width, height, block, &out->blocks);
    out->block_rel_rms_without = block_rel_rms(direct, reference, emitter_mask, width, height, block, NULL);
    out->error_removed =
        out->block_rel_rms_without > 0 ? 1.0 - out->block_rel_rms_with / out->block_rel_rms_without : NAN;
    /* The indirect parts alone: baked (render - direct) against the
     * reference's (reference - direct), 8 x 8 blocks. */
    float *ib = malloc(n * 3 * sizeof(float)), *ir = malloc(n * 3 * sizeof(float));
    if (!ib || !ir) {
        free(ib);
        free(ir);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "compare", UINT64_MAX, "out of memory");
    }
    for (size_t i = 0; i < n * 3; i++) {
        ib[i] = render[i] - direct[i];
        ir[i] = reference[i] - direct[i];
    }
    out->indirect_block_rel_rms = block_rel_rms(ib, ir, emitter_mask, width, height, block, NULL);
    free(ib);
    free(ir);
    artefacts(render, direct, reference, emitter_mask, width, height, block, out, block_flags);
    return RADM_OK;
}
