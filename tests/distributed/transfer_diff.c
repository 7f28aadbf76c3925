/* radm_transfer_diff A.radm B.radm: how far B's decoded transfer is from
 * A's, over the patches both files share, as one JSON line:
 *   {"rel_fro": ||TB - TA||_F / ||TA||_F, "max_abs": ..., "matrix_a": MA,
 *    "matrix_b": MB, "same_patches": 0|1, "emitters_rel_fro": ...}
 * Entries are compared in patch order (each file's own permutation undone),
 * every channel; the emitter columns likewise. Exit 1 when a file does not
 * parse or the two do not describe the same patches. The distributed
 * bake's test compares it against the single-process bake. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "radm/container.h"
#include "slurp.h"


int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: radm_transfer_diff A.radm B.radm\n");
        return 2;
    }
    size_t sa = 0, sb = 0;
    void *da = radm_test_slurp(argv[1], &sa), *db = radm_test_slurp(argv[2], &sb);
    radm_asset a, b;
    radm_error err;
    if (!da || radm_parse(da, sa, &a, &err) != RADM_OK) {
        fprintf(stderr, "radm_transfer_diff: %s: does not parse\n", argv[1]);
        return 1;
    }
    if (!db || radm_parse(db, sb, &b, &err) != RADM_OK) {
        fprintf(stderr, "radm_transfer_diff: %s: does not parse\n", argv[2]);
        return 1;
    }
    const uint32_t n = a.meta.patch_count, ma = a.meta.matrix_size, mb = b.meta.matrix_size;
    int same = n == b.meta.patch_count && ma == mb && a.meta.channel_count == b.meta.channel_count;
    for (uint32_t i = 0; same && i < n; i++)
        same = !memcmp(a.patches[i].voxel, b.patches[i].voxel, sizeof a.patches[i].voxel) &&
               a.patches[i].axis == b.patches[i].axis;
    if (!same) {
        printf("{\"same_patches\": 0, \"matrix_a\": %u, \"matrix_b\": %u}\n", ma, mb);
        return 1;
    }
    /* storage position of each patch in B */
    uint32_t *pos_b = malloc(sizeof(uint32_t) * (n + 1));
    for (uint32_t i = 0; i < n; i++) pos_b[i] = UINT32_MAX;
    for (uint32_t s = 0; s < mb; s++) pos_b[b.perm[s]] = s;
    double num = 0, den = 0, max_abs = 0;
    const uint32_t ch = a.meta.channel_count;
    for (uint32_t r = 0; r < ma; r++) {
        uint32_t rb = pos_b[a.perm[r]];
        if (rb == UINT32_MAX) {
            printf("{\"same_patches\": 0, \"matrix_a\": %u, \"matrix_b\": %u}\n", ma, mb);
            return 1;
        }
        for (uint32_t c = 0; c < ma; c++) {
            uint32_t cb = pos_b[a.perm[c]];
            for (uint32_t k = 0; k < ch; k++) {
                double x = radm_decode_entry(&a, r, c, k), y = radm_decode_entry(&b, rb, cb, k);
                num += (y - x) * (y - x);
                den += x * x;
                if (fabs(y - x) > max_abs) max_abs = fabs(y - x);
            }
        }
    }
    /* the emitter columns: (storage column, rows in storage order) per file */
    double enum_ = 0, eden = 0;
    int emitters_match = a.emitter_count == b.emitter_count;
    for (uint32_t e = 0; emitters_match && e < a.emitter_count; e++) {
        uint32_t pa = a.perm[a.emitter_index[e]];
        uint32_t f = 0;
        while (f < b.emitter_count && b.perm[b.emitter_index[f]] != pa) f++;
        if (f == b.emitter_count) {
            emitters_match = 0;
            break;
        }
        for (uint32_t r = 0; r < ma; r++) {
            double x = a.emitter_ff[(size_t)e * ma + r], y = b.emitter_ff[(size_t)f * mb + pos_b[a.perm[r]]];
            enum_ += (y - x) * (y - x);
            eden += x * x;
        }
    }
    printf(
        "{\"same_patches\": 1, \"matrix_a\": %u, \"matrix_b\": %u, \"rel_fro\": %.9g, \"max_abs\": %.9g, "
        "\"emitters\": %u, \"emitters_match\": %d, \"emitters_rel_fro\": %.9g}\n",
        ma, mb, den > 0 ? sqrt(num / den) : (num > 0 ? INFINITY : 0.0), max_abs, a.emitter_count, emitters_match,
        eden > 0 ? sqrt(enum_ / eden) : 0.0);
    free(pos_b);
    free(da);
    free(db);
    return emitters_match ? 0 : 1;
}
