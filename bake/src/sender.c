/* sender.c: the scene's own direct light per matrix patch, estimated in the
 * bake before the file exists, as the compression's sender weights
 * (radm_pipeline.h radm_pipeline_sender_weights). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "radm_pipeline.h"
#include "radm/runtime.h"
#include "radm_common.h"
#include "rtscene.h"

/* The irradiance (3 channels, lux) light l gives the surface point p (voxel
 * units) with unit normal n, shadowed by the real triangles: the runtime's
 * formulas (runtime/src/direct.c: KHR range window and smooth spot cone). */
static void light_at(const radm_raytrace *rt, const radm_patch_set *set, const radm_light *l, const double p[3],
                     const double n[3], double reach, double out[3])
{
    const double h = set->voxel_size;
    double L[3], atten = 1.0, b[3], o[3];
    const double off = radm_rt_lift(p);
    for (int k = 0; k < 3; k++) o[k] = p[k] + off * n[k];
    if (l->type == RADM_LIGHT_DIRECTIONAL) {
        const double len = sqrt((double)l->direction[0] * l->direction[0] + (double)l->direction[1] * l->direction[1] +
                                (double)l->direction[2] * l->direction[2]);
        if (!(len > 0)) return;
        for (int k = 0; k < 3; k++) {
            L[k] = -l->direction[k] / len;
            b[k] = o[k] + L[k] * reach;
        }
    } else {
        double dist = 0;
        for (int k = 0; k < 3; k++) {
            b[k] = ((double)l->position[k] - set->origin[k]) / h;
            L[k] = b[k] - o[k];
            dist += L[k] * L[k];
        }
        dist = sqrt(dist);
        if (!(dist > 0)) return;
        for (int k = 0; k < 3; k++) L[k] /= dist;
        const double dm = dist * h;
        atten = radm_khr_falloff(dm, l->range);
        if (l->type == RADM_LIGHT_SPOT) {
            const double dl =
                sqrt((double)l->direction[0] * l->direction[0] + (double)l->direction[1] * l->direction[1] +
                     (double)l->direction[2] * l->direction[2]);
            if (!(dl > 0)) return;
            const double cd = -(L[0] * l->direction[0] + L[1] * l->direction[1] + L[2] * l->direction[2]) / dl;
            atten *= radm_khr_cone(cd, l->inner_cone, l->outer_cone);
        }
    }
    const double cosine = L[0] * n[0] + L[1] * n[1] + L[2] * n[2];
    if (!(cosine > 0.0) || !(atten > 0.0)) return;
    if (radm_rt_blocked(rt, o, b)) return;
    for (int k = 0; k < 3; k++) out[k] += (double)l->color[k] * l->intensity * cosine * atten;
}

/* The direct light the runtime's own helper (radm_direct_compute: the
 * patch's point with the face's normal, shadows marched through the occupied
 * voxels) gives each matrix patch, as the norm over channels of albedo x
 * irradiance into hw[m]: an engine that feeds the helper's light sees that,
 * not the real triangles' (the two differ on a tilted surface and where a
 * voxel casts a shadow a wall thinner than it does not), and a column the
 * helper lights but the triangles leave dark had only the floor's weight (the
 * worst visible patch of Sponza's compression 0.37 of its light). */
static radm_result helper_weights(const radm_patch_set *set, const uint32_t *sub, uint32_t m, const radm_light *lights,
                                  uint32_t light_count, const float *emit_irr, float *hw, radm_error *err)
{
    const uint32_t n = set->count;
    radm_patch *pt = radm_pipeline_container_patches(set, NULL);
    float *dir = malloc(sizeof(float) * 3 * (n ? n : 1));
    if (!pt || !dir) {
        free(pt);
        free(dir);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, NULL, "sender weights", UINT64_MAX, "out of memory");
    }
    radm_asset asset;
    memset(&asset, 0, sizeof asset);
    radm_meta *meta = &asset.meta;
    meta->patch_count = n;
    meta->matrix_size = m;
    meta->feed = RADM_FEED_DIRECT; /* D = albedo x irradiance: the patches' own emission is not light they get */
    meta->voxel_size = (float)set->voxel_size;
    for (int k = 0; k < 3; k++) {
        meta->grid_origin[k] = (float)set->origin[k];
        meta->grid_dims[k] = set->dims[k];
    }
    asset.patches = pt;
    asset.perm = sub;
    radm_direct *d = NULL;
    radm_result rc = radm_direct_create(&asset, NULL, &d, err);
    if (rc == RADM_OK) rc = radm_direct_compute(d, lights, light_count, RADM_DIRECT_NO_EMISSIVE, dir, err);
    radm_direct_destroy(d);
    if (rc == RADM_OK)
        for (uint32_t a = 0; a < m; a++) {
            const uint32_t i = sub[a];
            double w = 0.0;
            for (int c = 0; c < 3; c++) {
                /* dir is already D = albedo x irradiance */
                const double e = emit_irr ? (double)set->patches[i].albedo[c] * emit_irr[(size_t)a * 3 + c] : 0.0;
                const double v = (double)dir[(size_t)i * 3 + c] + e;
                w += v * v;
            }
            hw[a] = isfinite(w) ? (float)sqrt(w) : 0.0f;
        }
    free(pt);
    free(dir);
    return rc;
}

radm_result radm_pipeline_sender_weights(const radm_scene *scene, const radm_patch_set *set, const uint32_t *sub,
                                         uint32_t m, const float *emit_irr, float *weight, float *feeds, int *any,
                                         radm_error *err)
{
    *any = 0;
    for (uint32_t a = 0; a < m; a++) weight[a] = 0.0f;
    if (feeds)
        for (size_t a = 0; a < 2 * (size_t)m; a++) feeds[a] = 0.0f;
    if ((!scene->light_count && !emit_irr) || !m) return RADM_OK;
    const radm_light *lights = scene->lights;
    radm_raytrace rt;
    radm_result rc = radm_raytrace_build(&rt, scene, set->origin, set->voxel_size, err);
    if (rc != RADM_OK) return rc;
    const double reach = 4.0 * ((double)set->dims[0] + set->dims[1] + set->dims[2] + 1.0);
    double sum = 0.0;
    for (uint32_t a = 0; a < m; a++) {
        const uint32_t i = sub[a];
        const radm_bake_patch *P = &set->patches[i];
        const uint32_t S = P->samples && set->sample_p ? P->samples : 1;
        double irr[3] = {0, 0, 0};
        for (uint32_t q = 0; q < S; q++) {
            double p[3], n[3];
            if (P->samples && set->sample_p) {
                for (int k = 0; k < 3; k++) {
                    p[k] = set->sample_p[((size_t)i * RADM_PATCH_SAMPLES + q) * 3 + k];
                    n[k] = set->sample_n[((size_t)i * RADM_PATCH_SAMPLES + q) * 3 + k];
                }
            } else { /* the face centre */
                const int dim = P->axis / 2;
                const double sgn = (P->axis & 1) ? -1.0 : 1.0;
                for (int k = 0; k < 3; k++) {
                    p[k] = (double)P->voxel[k] + 0.5;
                    n[k] = 0.0;
                }
                p[dim] += 0.5 * sgn;
                n[dim] = sgn;
            }
            for (uint32_t l = 0; l < scene->light_count; l++) light_at(&rt, set, &lights[l], p, n, reach, irr);
        }
        double w = 0.0;
        for (int c = 0; c < 3; c++) {
            const double d = (double)P->albedo[c] * (irr[c] / S + (emit_irr ? emit_irr[(size_t)a * 3 + c] : 0.0f));
            w += d * d;
        }
        weight[a] = (float)sqrt(w);
        sum += weight[a];
    }
    radm_raytrace_release(&rt);
    float *hw = malloc(sizeof(float) * m);
    rc = hw ? helper_weights(set, sub, m, lights, scene->light_count, emit_irr, hw, err)
            : radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, NULL, "sender weights", UINT64_MAX, "out of memory");
    if (rc != RADM_OK) {
        free(hw);
        return rc;
    }
    if (feeds) {
        memcpy(feeds, weight, sizeof(float) * m);
        memcpy(feeds + m, hw, sizeof(float) * m);
    }
    /* each patch's larger share of the two feeds' light, at the triangles' scale */
    double hsum = 0.0;
    for (uint32_t a = 0; a < m; a++) hsum += hw[a];
    if (hsum > 0.0 && isfinite(hsum)) {
        const double ref = sum > 0.0 && isfinite(sum) ? sum : hsum;
        sum = 0.0;
        for (uint32_t a = 0; a < m; a++) {
            weight[a] = (float)fmax((double)weight[a], hw[a] * (ref / hsum));
            sum += weight[a];
        }
    }
    free(hw);
    if (!(sum > 0.0) || !isfinite(sum)) {
        for (uint32_t a = 0; a < m; a++) weight[a] = 0.0f;
        return RADM_OK;
    }
    /* a floor, so a sender the scene's lights leave dark still counts (the
     * engine moves its lights) */
    const float floor_w = (float)(RADM_SENDER_FLOOR * sum / m);
    for (uint32_t a = 0; a < m; a++) weight[a] += floor_w;
    *any = 1;
    return RADM_OK;
}

radm_result radm_pipeline_default_sender_weights(const radm_scene *scene, const radm_patch_set *set,
                                                 const uint32_t *sub, uint32_t m, const float *emit_irr,
                                                 radm_compress_options *co, float **owned, radm_error *err)
{
    *owned = NULL;
    if (co->sender_weight || !m) return RADM_OK;
    float *w = malloc(sizeof(float) * 3 * (size_t)m); /* the weights, then the two feeds */
    if (!w) return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, NULL, "sender weights", UINT64_MAX, "out of memory");
    int any = 0;
    radm_result rc = radm_pipeline_sender_weights(scene, set, sub, m, emit_irr, w, w + m, &any, err);
    if (rc != RADM_OK || !any) {
        free(w);
        return rc;
    }
    co->sender_weight = w;
    co->row_feed[0] = w + m;
    co->row_feed[1] = w + 2 * (size_t)m;
    *owned = w;
    return RADM_OK;
}
