/* imgdiff.c: `radm_test_imgdiff A B [--rms X] [--max Y] [--size WxH]`:
 * reads two images through radm_image (OpenImageIO), prints their
 * difference as one line of JSON, and exits 1 when the sizes differ or the
 * relative RMS difference exceeds X or the largest per-value difference
 * exceeds Y (both relative to the RMS of B). Values as the files hold them
 * (linear for EXR). --clamp C clamps both to [0, C] first (what a display
 * with that white point shows: keeps a tiny bright light from dominating);
 * --skip-above T leaves out the pixels where A or B exceeds T in some channel
 * (the emitters themselves, to compare the light on the surfaces).
 * --smooth X0,Y0,X1,Y1 --max-jump J: in that pixel box, the largest second
 * difference of (A - B) along rows and columns, |v[x-1] - 2 v[x] + v[x+1]|,
 * relative to the box's mean of (A - B), must be <= J (A = full render, B =
 * its direct light only: the indirect light must have no voxel steps; a
 * gradient has no second difference, a step has one as large as itself). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "radm_image.h"

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: radm_test_imgdiff A B [--rms X] [--max Y] [--clamp C] [--skip-above T] [--size WxH]\n");
        return 2;
    }
    double rms_tol = INFINITY, max_tol = INFINITY, clamp = INFINITY, skip = INFINITY;
    unsigned want_w = 0, want_h = 0, box[4] = {0, 0, 0, 0};
    int smooth = 0;
    double max_jump = INFINITY;
    for (int i = 3; i + 1 < argc; i += 2) {
        if (strcmp(argv[i], "--rms") == 0)
            rms_tol = atof(argv[i + 1]);
        else if (strcmp(argv[i], "--max") == 0)
            max_tol = atof(argv[i + 1]);
        else if (strcmp(argv[i], "--smooth") == 0 &&
                 sscanf(argv[i + 1], "%u,%u,%u,%u", &box[0], &box[1], &box[2], &box[3]) == 4)
            smooth = 1;
        else if (strcmp(argv[i], "--max-jump") == 0)
            max_jump = atof(argv[i + 1]);
        else if (strcmp(argv[i], "--skip-above") == 0)
            skip = atof(argv[i + 1]);
        else if (strcmp(argv[i], "--clamp") == 0)
            clamp = atof(argv[i + 1]);
        else if (strcmp(argv[i], "--size") == 0 && sscanf(argv[i + 1], "%ux%u", &want_w, &want_h) == 2)
            ;
        else {
            fprintf(stderr, "imgdiff: bad option %s\n", argv[i]);
            return 2;
        }
    }
    float *a = NULL, *b = NULL;
    uint32_t aw, ah, bw, bh;
    radm_error err;
    memset(&err, 0, sizeof err);
    char buf[600];
    if (radm_image_read(argv[1], &a, &aw, &ah, &err) != RADM_OK ||
        radm_image_read(argv[2], &b, &bw, &bh, &err) != RADM_OK) {
        fprintf(stderr, "imgdiff: %s\n", radm_error_format(&err, buf, sizeof buf));
        return 1;
    }
    int bad = 0;
    if (aw != bw || ah != bh || (want_w && (aw != want_w || ah != want_h))) {
        fprintf(stderr, "imgdiff: sizes %ux%u and %ux%u (want %ux%u)\n", aw, ah, bw, bh, want_w, want_h);
        return 1;
    }
    if (smooth) {
        if (box[2] >= aw || box[3] >= ah || box[0] >= box[2] || box[1] >= box[3]) {
            fprintf(stderr, "imgdiff: box outside the %ux%u image\n", aw, ah);
            return 2;
        }
        double mean = 0.0, jump = 0.0;
        unsigned cnt = 0;
        for (unsigned y = box[1]; y <= box[3]; y++)
            for (unsigned x = box[0]; x <= box[2]; x++, cnt++)
                for (int c = 0; c < 3; c++) {
                    size_t i = ((size_t)y * aw + x) * 3 + (size_t)c;
                    mean += (double)a[i] - b[i];
                }
        mean /= 3.0 * cnt;
        for (unsigned y = box[1]; y <= box[3]; y++)
            for (unsigned x = box[0]; x <= box[2]; x++)
                for (int c = 0; c < 3; c++) {
                    size_t i = ((size_t)y * aw + x) * 3 + (size_t)c;
                    double v = (double)a[i] - b[i];
                    const size_t dx = 3, dy = (size_t)aw * 3;
                    if (x > box[0] && x < box[2])
                        jump =
                            fmax(jump, fabs((double)a[i - dx] - b[i - dx] - 2.0 * v + ((double)a[i + dx] - b[i + dx])));
                    if (y > box[1] && y < box[3])
                        jump =
                            fmax(jump, fabs((double)a[i - dy] - b[i - dy] - 2.0 * v + ((double)a[i + dy] - b[i + dy])));
                }
        double rel = mean > 0.0 ? jump / mean : INFINITY;
        printf("{\"box_mean\":%.6g,\"max_second_diff_rel\":%.6g}\n", mean, rel);
        free(a);
        free(b);
        if (!(rel <= max_jump)) {
            fprintf(stderr, "imgdiff: largest second difference %.6g of the mean above %.6g\n", rel, max_jump);
            return 1;
        }
        return 0;
    }
    const size_t n = (size_t)aw * ah * 3;
    double sd = 0.0, sb = 0.0, mx = 0.0;
    size_t at = 0, used = 0;
    for (size_t i = 0; i < n; i++) {
        const float *pa = a + (i / 3) * 3, *pb = b + (i / 3) * 3;
        if (pa[0] > skip || pa[1] > skip || pa[2] > skip || pb[0] > skip || pb[1] > skip || pb[2] > skip) continue;
        used++;
        double va = fmin(a[i], clamp), vb = fmin(b[i], clamp);
        double d = va - vb;
        sd += d * d;
        sb += vb * vb;
        if (fabs(d) > mx || d != d) {
            mx = d != d ? INFINITY : fabs(d);
            at = i;
        }
    }
    const double cnt = used ? (double)used : 1.0;
    const double ref = sqrt(sb / cnt);
    const double rel_rms = ref > 0.0 ? sqrt(sd / cnt) / ref : (sd > 0.0 ? INFINITY : 0.0);
    const double max_rel = ref > 0.0 ? mx / ref : (mx > 0.0 ? INFINITY : 0.0);
    printf("{\"width\":%u,\"height\":%u,\"values\":%zu,\"rel_rms\":%.6g,\"max_rel\":%.6g,\"max_at\":[%zu,%zu,%zu]}\n",
           aw, ah, used, rel_rms, max_rel, (at / 3) % aw, (at / 3) / aw, at % 3);
    if (!(rel_rms <= rms_tol)) {
        fprintf(stderr, "imgdiff: relative RMS difference %.6g above %.6g\n", rel_rms, rms_tol);
        bad = 1;
    }
    if (!(max_rel <= max_tol)) {
        fprintf(stderr, "imgdiff: largest difference %.6g (relative to the RMS) above %.6g\n", max_rel, max_tol);
        bad = 1;
    }
    free(a);
    free(b);
    return bad;
}
