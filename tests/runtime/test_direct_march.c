/* test_direct_march.c: the direct-light helper's shadow march against a
 * plain voxel-by-voxel march, on random grids. radm_direct_visible against
 * the march written out here (Amanatides-Woo, one voxel a step, as the
 * helper had it before its distance fields): the same answer for every
 * segment, ends on voxel corners and faces and along axes included; and the
 * helper's lights with its fast march against its own plain one
 * (radm_direct_plain_): the same bits, but for a sun's ray through an edge
 * or corner of voxels. The test program compiles the runtime's sources in
 * (radm_direct_plain_ is internal). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "radm/container.h"
#include "radm/runtime.h"
#include "runtime_internal.h" /* radm_direct_plain_ */

static uint64_t rng_next(uint64_t *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    return *s;
}
static double u01(uint64_t *s) { return (double)(rng_next(s) >> 11) * (1.0 / 9007199254740992.0); }

typedef struct grid {
    uint32_t dims[3];
    float origin[3], h;
    uint8_t *occ; /* X * Y * Z */
    radm_patch *patches;
    uint32_t *perm;
    uint8_t *bytes;
    size_t size;
    radm_asset asset;
} grid;

/* A random grid: mode 0 scattered voxels, 1 a closed shell (a box's walls)
 * with a few blocks inside, 2 a few slabs, 3 the same in a grid past
 * 2^18 voxels (the helper's Chebyshev field instead of the octant fields);
 * one patch per occupied voxel. */
static int build_grid(grid *g, uint64_t *s, int mode)
{
    memset(g, 0, sizeof *g);
    for (int k = 0; k < 3; k++) {
        g->dims[k] = mode == 3 ? 66 + (uint32_t)(u01(s) * 6) : 3 + (uint32_t)(u01(s) * 16);
        g->origin[k] = (float)(u01(s) * 6 - 3);
    }
    const float hs[3] = {0.1f, 0.37f, 1.25f};
    g->h = hs[rng_next(s) % 3];
    const uint32_t X = g->dims[0], Y = g->dims[1], Z = g->dims[2];
    const size_t voxels = (size_t)X * Y * Z;
    g->occ = calloc(voxels, 1);
    const double density = 0.02 + 0.3 * u01(s);
    uint32_t n = 0;
    for (uint32_t k = 0; k < Z; k++)
        for (uint32_t j = 0; j < Y; j++)
            for (uint32_t i = 0; i < X; i++) {
                int o = 0;
                if (mode == 0) o = u01(s) < density;
                if (mode == 1)
                    o = i == 0 || j == 0 || k == 0 || i == X - 1 || j == Y - 1 || k == Z - 1 || u01(s) < 0.03;
                if (mode == 2) o = (j % 5 == 2 && u01(s) < 0.8) || u01(s) < 0.01;
                if (mode == 3) o = (j % 23 == 7 && u01(s) < 0.5) || u01(s) < 0.002;
                g->occ[i + (size_t)X * (j + (size_t)Y * k)] = (uint8_t)o;
                n += (uint32_t)o;
            }
    if (n == 0) {
        g->occ[0] = 1;
        n = 1;
    }
    g->patches = calloc(n, sizeof *g->patches);
    g->perm = calloc(n, sizeof *g->perm);
    radm_write_desc d;
    memset(&d, 0, sizeof d);
    d.meta.patch_count = n;
    d.meta.matrix_size = n;
    d.meta.channel_count = 1;
    d.meta.bounces = 3;
    d.meta.feed = RADM_FEED_DIRECT;
    d.meta.split = RADM_SPLIT_CLAMP;
    d.meta.dense_codec = RADM_CODEC_BC1;
    d.meta.bc1_decoder = 4;
    d.meta.tile_size = 64;
    d.meta.voxel_size = g->h;
    for (int k = 0; k < 3; k++) {
        d.meta.grid_dims[k] = g->dims[k];
        d.meta.grid_origin[k] = g->origin[k];
        d.meta.bounds_min[k] = g->origin[k];
        d.meta.bounds_max[k] = g->origin[k] + g->h * (float)g->dims[k];
    }
    d.meta.channel[0].vmax = 0.1f;
    d.meta.channel[0].log_range = 25.0f;
    uint32_t p = 0;
    for (size_t at = 0; at < voxels; at++) {
        if (!g->occ[at]) continue;
        radm_patch *pa = &g->patches[p];
        pa->voxel[0] = (uint32_t)(at % X);
        pa->voxel[1] = (uint32_t)(at / X % Y);
        pa->voxel[2] = (uint32_t)(at / ((size_t)X * Y));
        pa->axis = (uint8_t)(rng_next(s) % RADM_AXIS_COUNT);
        pa->flags = RADM_PATCH_IN_MATRIX;
        for (int c = 0; c < 3; c++) pa->albedo[c] = (float)(0.2 + 0.8 * u01(s));
        radm_patch_center(&d.meta, pa, pa->point);
        /* the point moved within its face (half the time: the centre) */
        if (rng_next(s) & 1)
            for (int c = 0; c < 3; c++)
                if (c != pa->axis / 2) pa->point[c] += (float)((u01(s) - 0.5) * 0.9 * g->h);
        pa->area = 0.5f * g->h * g->h;
        g->perm[p] = p;
        p++;
    }
    const uint32_t tiles_x = (n + 63) / 64;
    const uint8_t **tiles = calloc((size_t)tiles_x * tiles_x, sizeof *tiles);
    d.tile_blocks = tiles;
    d.patches = g->patches;
    d.perm = g->perm;
    radm_error err;
    memset(&err, 0, sizeof err);
    radm_result r = radm_write_memory(&d, &g->bytes, &g->size, &err);
    free(tiles);
    CHECK_MSG(r == RADM_OK, "write: %s", err.message);
    if (r != RADM_OK) return 0;
    r = radm_parse(g->bytes, g->size, &g->asset, &err);
    CHECK_MSG(r == RADM_OK, "parse: %s", err.message);
    return r == RADM_OK;
}

static void free_grid(grid *g)
{
    free(g->occ);
    free(g->patches);
    free(g->perm);
    free(g->bytes);
}

static int64_t ifloor(double x)
{
    const int64_t i = (int64_t)x;
    return i - (x < (double)i);
}

/* The plain march of a -> b (metres): 0 at the first occupied voxel, 1 when
 * none; the voxels holding a and b do not count. */
static int plain_visible(const grid *g, const float a[3], const float b[3])
{
    double ga[3], d[3], t0 = 0.0, t1 = 1.0, tmax[3], tdelta[3];
    int64_t dims[3], start[3], end[3], v[3], step[3];
    for (int k = 0; k < 3; k++) {
        dims[k] = g->dims[k];
        ga[k] = ((double)a[k] - g->origin[k]) / g->h;
        d[k] = ((double)b[k] - g->origin[k]) / g->h - ga[k];
        start[k] = ifloor(ga[k]);
        end[k] = ifloor(ga[k] + d[k]);
    }
    for (int k = 0; k < 3; k++) {
        if (d[k] == 0.0) {
            if (ga[k] < 0.0 || ga[k] >= (double)dims[k]) return 1;
            continue;
        }
        double ta = (0.0 - ga[k]) / d[k], tb = ((double)dims[k] - ga[k]) / d[k];
        if (ta > tb) {
            const double t = ta;
            ta = tb;
            tb = t;
        }
        if (ta > t0) t0 = ta;
        if (tb < t1) t1 = tb;
    }
    if (!(t0 < t1)) return 1;
    for (int k = 0; k < 3; k++) {
        v[k] = ifloor(ga[k] + d[k] * t0);
        if (v[k] < 0) v[k] = 0;
        if (v[k] >= dims[k]) v[k] = dims[k] - 1;
        if (d[k] > 0.0) {
            step[k] = 1;
            tmax[k] = ((double)(v[k] + 1) - ga[k]) / d[k];
            tdelta[k] = 1.0 / d[k];
        } else if (d[k] < 0.0) {
            step[k] = -1;
            tmax[k] = ((double)v[k] - ga[k]) / d[k];
            tdelta[k] = -1.0 / d[k];
        } else {
            step[k] = 0;
            tmax[k] = tdelta[k] = INFINITY;
        }
    }
    const int end_inside =
        end[0] >= 0 && end[0] < dims[0] && end[1] >= 0 && end[1] < dims[1] && end[2] >= 0 && end[2] < dims[2];
    for (int64_t n = 0; n < dims[0] + dims[1] + dims[2] + 3; n++) {
        const int at_start = n == 0 && v[0] == start[0] && v[1] == start[1] && v[2] == start[2];
        const int at_end = end_inside && v[0] == end[0] && v[1] == end[1] && v[2] == end[2];
        if (!at_start && !at_end && g->occ[v[0] + dims[0] * (v[1] + dims[1] * v[2])]) return 0;
        if (at_end) break;
        const int k = tmax[0] < tmax[1] ? (tmax[0] < tmax[2] ? 0 : 2) : (tmax[1] < tmax[2] ? 1 : 2);
        if (tmax[k] > t1) break;
        v[k] += step[k];
        if (v[k] < 0 || v[k] >= dims[k]) break;
        tmax[k] += tdelta[k];
    }
    return 1;
}

/* A point in or near the grid: anywhere, on a voxel corner, or on a face's
 * centre (where a march meets crossings at once). */
static void random_point(const grid *g, uint64_t *s, float p[3])
{
    const int kind = (int)(rng_next(s) % 3);
    for (int k = 0; k < 3; k++) {
        double x = -2 + u01(s) * (g->dims[k] + 4);
        if (kind == 1) x = floor(x);
        if (kind == 2) x = floor(x) + 0.5;
        p[k] = (float)(g->origin[k] + x * g->h);
    }
}

static void test_visible_matches_plain_march(void)
{
    uint64_t s = 0x9e3779b97f4a7c15ull;
    long checked = 0, blocked = 0;
    for (int gi = 0; gi < 26; gi++) {
        grid g;
        if (!build_grid(&g, &s, gi < 24 ? gi % 3 : 3)) return;
        radm_direct *d = NULL;
        radm_error err;
        memset(&err, 0, sizeof err);
        CHECK_EQ_INT(radm_direct_create(&g.asset, NULL, &d, &err), RADM_OK);
        if (!d) {
            free_grid(&g);
            return;
        }
        int bad = 0;
        for (int t = 0; t < 4000; t++) {
            float a[3], b[3];
            random_point(&g, &s, a);
            random_point(&g, &s, b);
            /* along an axis or in an axis plane now and then */
            if (t % 7 == 0) b[0] = a[0];
            if (t % 11 == 0) b[2] = a[2];
            const int want = plain_visible(&g, a, b);
            const int got = radm_direct_visible(d, a, b);
            radm_direct_plain_(d, RADM_DIRECT_PLAIN_FIELDS | RADM_DIRECT_PLAIN_RAYS);
            const int plain = radm_direct_visible(d, a, b);
            radm_direct_plain_(d, 0);
            if ((got != want || plain != want) && bad++ < 5)
                CHECK_MSG(0, "grid %d (%u x %u x %u): (%.9g %.9g %.9g) -> (%.9g %.9g %.9g): %d, plain %d, want %d", gi,
                          g.dims[0], g.dims[1], g.dims[2], a[0], a[1], a[2], b[0], b[1], b[2], got, plain, want);
            checked++;
            blocked += !want;
        }
        CHECK_EQ_INT(bad, 0);
        radm_direct_destroy(d);
        free_grid(&g);
    }
    /* the segments must test something: both answers, often */
    CHECK(blocked > checked / 10 && blocked < checked * 9 / 10);
}

static void random_light(const grid *g, uint64_t *s, radm_light *l)
{
    memset(l, 0, sizeof *l);
    const int t = (int)(rng_next(s) % 3);
    l->type = t == 0 ? RADM_LIGHT_DIRECTIONAL : t == 1 ? RADM_LIGHT_POINT : RADM_LIGHT_SPOT;
    for (int k = 0; k < 3; k++) {
        l->color[k] = (float)(0.1 + u01(s));
        l->direction[k] = (float)(u01(s) * 2 - 1);
    }
    const int dir = (int)(rng_next(s) % 4);
    if (dir == 1) /* along an axis */
        for (int k = 0; k < 3; k++) l->direction[k] = k == 1 ? -1.0f : 0.0f;
    if (dir == 2) /* a diagonal: crossings of two axes at once */
        for (int k = 0; k < 3; k++) l->direction[k] = (float)((int)(rng_next(s) % 3) - 1);
    if (l->direction[0] == 0 && l->direction[1] == 0 && l->direction[2] == 0) l->direction[1] = -1;
    random_point(g, s, l->position);
    l->intensity = (float)(1 + 10 * u01(s));
    l->range = rng_next(s) & 1 ? 0.0f : (float)(u01(s) * 20 * g->h);
    l->inner_cone = (float)(0.5 * u01(s));
    l->outer_cone = l->inner_cone + 0.1f + (float)(0.8 * u01(s));
}

/* The lights: the march by the distance fields gives the plain march's bits;
 * so do the rays by their two ends (the point and spot lights' march without
 * the exit clip inside the grid box), except a sun's ray through an edge or
 * corner of voxels (on these grids: diagonal suns over face centres), which
 * may take the other voxel there. */
static void test_lights_match_plain_march(void)
{
    uint64_t s = 0x243f6a8885a308d3ull;
    long lit = 0, values = 0, sun_values = 0, sun_differ = 0;
    for (int gi = 0; gi < 19; gi++) {
        grid g;
        if (!build_grid(&g, &s, gi < 18 ? gi % 3 : 3)) return;
        radm_direct *d = NULL;
        radm_error err;
        memset(&err, 0, sizeof err);
        CHECK_EQ_INT(radm_direct_create(&g.asset, NULL, &d, &err), RADM_OK);
        const uint32_t n = g.asset.meta.patch_count;
        float *fast = calloc((size_t)n * 3, sizeof *fast), *plain = calloc((size_t)n * 3, sizeof *plain);
        float *rays = calloc((size_t)n * 3, sizeof *rays), *open = calloc((size_t)n * 3, sizeof *open);
        for (int t = 0; d && t < 40; t++) {
            radm_light ls[4];
            const uint32_t count = 1 + (uint32_t)(rng_next(&s) % 4);
            int suns = 0;
            for (uint32_t i = 0; i < count; i++) {
                random_light(&g, &s, &ls[i]);
                suns += ls[i].type == RADM_LIGHT_DIRECTIONAL;
            }
            const uint32_t f = RADM_DIRECT_NO_EMISSIVE;
            CHECK_EQ_INT(radm_direct_compute(d, ls, count, f, fast, &err), RADM_OK);
            radm_direct_plain_(d, RADM_DIRECT_PLAIN_FIELDS);
            CHECK_EQ_INT(radm_direct_compute(d, ls, count, f, plain, &err), RADM_OK);
            radm_direct_plain_(d, RADM_DIRECT_PLAIN_FIELDS | RADM_DIRECT_PLAIN_RAYS);
            CHECK_EQ_INT(radm_direct_compute(d, ls, count, f, rays, &err), RADM_OK);
            radm_direct_plain_(d, 0);
            CHECK_EQ_INT(radm_direct_compute(d, ls, count, f | RADM_DIRECT_NO_SHADOWS, open, &err), RADM_OK);
            uint32_t differ = 0, differ_rays = 0;
            for (size_t i = 0; i < (size_t)n * 3; i++) {
                differ += memcmp(&fast[i], &plain[i], sizeof(float)) != 0;
                differ_rays += memcmp(&plain[i], &rays[i], sizeof(float)) != 0;
                lit += fast[i] > 0.0f && fast[i] == open[i];
                values += open[i] > 0.0f;
            }
            CHECK_MSG(differ == 0, "grid %d light set %d: %u values differ from the plain march", gi, t, differ);
            if (suns) {
                sun_differ += differ_rays;
                sun_values += (long)n * 3;
            } else
                CHECK_MSG(differ_rays == 0,
                          "grid %d light set %d (no sun): %u values differ from the rays by their ends", gi, t,
                          differ_rays);
        }
        free(fast);
        free(plain);
        free(rays);
        free(open);
        radm_direct_destroy(d);
        free_grid(&g);
    }
    /* shadows must decide something: some lit values kept, some taken */
    CHECK(lit > values / 20 && lit < values * 19 / 20);
    /* the suns' rays through edges: a few patches (18 values here; a march_sun
     * off by 0.1 % gives 816) */
    fprintf(stderr, "suns: %ld of %ld values differ between march_sun and the rays by their ends\n", sun_differ,
            sun_values);
    CHECK(sun_differ * 10000 <= sun_values);
}

RADM_TESTS(test_visible_matches_plain_march, test_lights_match_plain_march)
