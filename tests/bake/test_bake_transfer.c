/* Transfer and reference solver: stiff box, scales, sealed rooms, extremes,
 * precision, determinism, the memory guard. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "radm_bake.h"
#include "radm_reference.h"
#include "scenes.h"

static int bake(const radm_scene *s, double h, uint32_t bounces, radm_precision prec, uint32_t threads,
                radm_bake_result *r)
{
    radm_bake_options o = {0};
    o.voxel_size = h;
    o.bounces = bounces;
    o.precision = prec;
    o.threads = threads;
    radm_error err = {0};
    radm_result rc = radm_bake_run(s, &o, r, &err);
    if (rc) fprintf(stderr, "  bake failed: %s: %s\n", radm_result_string(rc), err.message);
    return rc == RADM_OK;
}

static double *emission_d(const radm_patch_set *ps, float **Df)
{
    double *D = malloc(sizeof(double) * 3 * (ps->count ? ps->count : 1));
    *Df = malloc(sizeof(float) * 3 * (ps->count ? ps->count : 1));
    for (uint32_t i = 0; i < ps->count; i++)
        for (int c = 0; c < 3; c++) {
            D[3 * i + c] = ps->patches[i].emission[c];
            (*Df)[3 * i + c] = ps->patches[i].emission[c];
        }
    return D;
}

static int all_finite_f(const float *v, size_t n)
{
    for (size_t k = 0; k < n; k++)
        if (!isfinite(v[k])) return 0;
    return 1;
}

/* Max over patches of |a - b| / max|b| per channel. */
static double max_rel(const double *a, const double *b, uint32_t n)
{
    double worst = 0;
    for (int c = 0; c < 3; c++) {
        double mx = 0;
        for (uint32_t i = 0; i < n; i++) mx = fmax(mx, fabs(b[3 * i + c]));
        if (!(mx > 0)) continue;
        for (uint32_t i = 0; i < n; i++) worst = fmax(worst, fabs(a[3 * i + c] - b[3 * i + c]) / mx);
    }
    return worst;
}

static radm_scene *stiff_box(void)
{
    radm_scene *s = ts_new();
    uint32_t w = ts_material(s, 0.99f, 0.99f, 0.99f, 0, 0, 0, 0);
    uint32_t l = ts_material(s, 0.99f, 0.99f, 0.99f, 1.0f, 1.0f, 1.0f, 0);
    double mn[3] = {0, 0, 0}, mx[3] = {1, 1, 1};
    ts_box(s, mn, mx, w, 1);
    double li[4][3] = {{0.4, 0.999, 0.4}, {0.6, 0.999, 0.4}, {0.6, 0.999, 0.6}, {0.4, 0.999, 0.6}};
    double below[3] = {0.5, 0, 0.5};
    ts_quad(s, li[0], li[1], li[2], li[3], l, below);
    return s;
}

static void test_stiff_box(void)
{
    radm_scene *s = stiff_box();
    radm_bake_result inf, b3, inf64;
    CHECK(bake(s, 1.0 / 7.0, RADM_BOUNCES_INFINITE, RADM_PRECISION_FLOAT32, 2, &inf));
    CHECK(bake(s, 1.0 / 7.0, RADM_BOUNCES_INFINITE, RADM_PRECISION_FLOAT64, 2, &inf64));
    CHECK(bake(s, 1.0 / 7.0, 3, RADM_PRECISION_FLOAT32, 2, &b3));
    uint32_t n = inf.patches.count;
    CHECK(n > 200);
    CHECK_EQ_INT(inf.transfer.channels, 1);
    float *Df;
    double *D = emission_d(&inf.patches, &Df);
    double *Bref = malloc(sizeof(double) * 3 * n), *B = malloc(sizeof(double) * 3 * n),
           *B64 = malloc(sizeof(double) * 3 * n), *B3 = malloc(sizeof(double) * 3 * n);
    radm_error err = {0};
    CHECK_EQ_INT(radm_reference_solve(inf.F, &inf.patches, D, Bref, &err), RADM_OK);
    radm_transfer_apply(&inf.transfer, Df, B);
    radm_transfer_apply(&inf64.transfer, Df, B64);
    radm_transfer_apply(&b3.transfer, Df, B3);
    double e32 = max_rel(B, Bref, n), e64 = max_rel(B64, Bref, n), e3 = max_rel(B3, Bref, n);
    fprintf(stderr,
            "  stiff box N=%u rho=%.5f: inf float32 rel %.2e, float64 rel %.2e; 3 bounces rel %.3f, "
            "truncation %.3f (estimated %d)\n",
            n, inf.transfer.spectral_radius, e32, e64, e3, b3.transfer.truncation, b3.transfer.truncation_estimated);
    CHECK(e32 < 1e-3);
    CHECK(e64 < 1e-6);
    /* Way (b): B = E + D + T D with D = diag(rho) F E, the first bounce exact. */
    double *Db = malloc(sizeof(double) * 3 * n), *Bb = malloc(sizeof(double) * 3 * n);
    float *Dbf = malloc(sizeof(float) * 3 * n);
    radm_transfer_direct_emission(inf.F, &inf.patches, Db);
    for (uint32_t k = 0; k < 3 * n; k++) Dbf[k] = (float)Db[k];
    radm_transfer_apply(&inf.transfer, Dbf, Bb);
    for (uint32_t k = 0; k < 3 * n; k++) Bb[k] += D[k];
    double eb = max_rel(Bb, Bref, n);
    fprintf(stderr, "  way (b) E + D + T D vs reference: rel %.2e\n", eb);
    CHECK(eb < 1e-3);
    free(Db);
    free(Bb);
    free(Dbf);
    CHECK(inf.transfer.spectral_radius > 0.97 && inf.transfer.spectral_radius < 0.99 + 1e-6);
    CHECK_EQ_INT(inf.transfer.truncation == 0.0, 1);
    CHECK(b3.transfer.truncation > 0.5); /* 3 bounces leave most of the light out here */
    CHECK(b3.transfer.truncation > RADM_TRUNCATION_WARN);
    /* The measured truncation agrees with what the exact solution says. */
    double ind_ref = 0, ind_3 = 0;
    for (uint32_t k = 0; k < 3 * n; k++) {
        ind_ref += Bref[k] - D[k];
        ind_3 += B3[k] - D[k];
    }
    CHECK_NEAR(b3.transfer.truncation, 1.0 - ind_3 / ind_ref, 0.01);
    free(D);
    free(Df);
    free(Bref);
    free(B);
    free(B64);
    free(B3);
    radm_bake_result_free(&inf);
    radm_bake_result_free(&inf64);
    radm_bake_result_free(&b3);
    ts_free(s);
}

static void test_series_precision(void)
{
    /* float32 Horner against float64 Horner: the measured product error. */
    radm_scene *s = ts_cornell(1e-3);
    radm_bake_result a, b;
    CHECK(bake(s, 0.07, 3, RADM_PRECISION_FLOAT32, 2, &a));
    CHECK(bake(s, 0.07, 3, RADM_PRECISION_FLOAT64, 2, &b));
    uint32_t n = a.patches.count, m = a.transfer.m;
    CHECK_EQ_INT(a.transfer.channels, 3);
    CHECK_EQ_INT(b.transfer.m, m);
    CHECK(m > n / 3);
    double worst = 0, mx = 0;
    for (int c = 0; c < 3; c++)
        for (size_t k = 0; k < (size_t)m * m; k++) {
            worst = fmax(worst, fabs((double)a.transfer.T[c][k] - b.transfer.T[c][k]));
            mx = fmax(mx, b.transfer.T[c][k]);
        }
    fprintf(stderr, "  cornell N=%u 3 bounces: float32 vs float64 max |dT| / max T = %.2e; rho %.4f trunc %.4f\n", n,
            worst / mx, a.transfer.spectral_radius, a.transfer.truncation);
    CHECK(worst / mx < 1e-5);
    radm_bake_result_free(&a);
    radm_bake_result_free(&b);
    ts_free(s);
}

static void test_cornell_scales(void)
{
    const double f[3] = {1e-6, 1e-3, 1e4 / 556.0}; /* ~0.56 mm, 0.55 m, 10 km */
    double *B[3] = {0};
    uint32_t n[3] = {0};
    for (int k = 0; k < 3; k++) {
        radm_scene *s = ts_cornell(f[k]);
        radm_bake_result r;
        CHECK(bake(s, 0.08 * f[k] / 1e-3, RADM_BOUNCES_INFINITE, RADM_PRECISION_FLOAT32, 2, &r));
        n[k] = r.patches.count;
        float *Df;
        double *D = emission_d(&r.patches, &Df);
        B[k] = malloc(sizeof(double) * 3 * n[k]);
        radm_transfer_apply(&r.transfer, Df, B[k]);
        CHECK(all_finite_f(r.F, (size_t)n[k] * n[k]));
        free(D);
        free(Df);
        radm_bake_result_free(&r);
        ts_free(s);
    }
    CHECK_EQ_INT(n[0], n[1]);
    CHECK_EQ_INT(n[2], n[1]);
    if (n[0] == n[1] && n[1] == n[2]) {
        double e0 = max_rel(B[0], B[1], n[1]), e2 = max_rel(B[2], B[1], n[1]);
        fprintf(stderr, "  cornell N=%u: 1 mm vs 0.55 m %.2e, 10 km vs 0.55 m %.2e (max rel)\n", n[1], e0, e2);
        CHECK(e0 < 0.01);
        CHECK(e2 < 0.01);
    }
    for (int k = 0; k < 3; k++) free(B[k]);
}

/* A camera at p (looking along -z): it seeds the reachable space, so the room
 * it stands in gets patches even without a light. */
static void add_camera(radm_scene *s, float x, float y, float z)
{
    s->cameras = calloc(1, sizeof *s->cameras);
    s->camera_count = 1;
    radm_camera *c = &s->cameras[0];
    c->perspective = 1;
    c->yfov = 0.8f;
    c->znear = 0.01f;
    for (int k = 0; k < 16; k++) c->world[k] = (k % 5 == 0) ? 1.0f : 0.0f;
    c->world[12] = x, c->world[13] = y, c->world[14] = z;
}

static void test_sealed_rooms(void)
{
    radm_scene *s = ts_two_rooms(0.02); /* wall 0.02 m, voxels 0.1 m */
    add_camera(s, 1.5f, 0.5f, 0.5f);    /* in the dark room: its faces exist */
    for (int pass = 0; pass < 2; pass++) {
        radm_bake_result r;
        CHECK(bake(s, 0.1, pass ? RADM_BOUNCES_INFINITE : 3, RADM_PRECISION_FLOAT32, 2, &r));
        uint32_t n = r.patches.count;
        float *Df;
        double *D = emission_d(&r.patches, &Df);
        double *B = malloc(sizeof(double) * 3 * n), *Bref = malloc(sizeof(double) * 3 * n);
        radm_transfer_apply(&r.transfer, Df, B);
        radm_error err = {0};
        CHECK_EQ_INT(radm_reference_solve(r.F, &r.patches, D, Bref, &err), RADM_OK);
        uint32_t dark = 0, lit_nonzero = 0, both_sides = 0;
        for (uint32_t i = 0; i < n; i++) {
            const radm_bake_patch *P = &r.patches.patches[i];
            /* The dark room's surfaces face into x > 1.02 (its wall at 1.02 faces +x). */
            int in_dark = P->point[0] > 1.01f;
            for (int c = 0; c < 3; c++) {
                if (in_dark && (B[3 * i + c] != 0.0 || Bref[3 * i + c] != 0.0)) dark++;
                if (!in_dark && B[3 * i + c] > 0) lit_nonzero++;
            }
            if (in_dark && P->axis == 0 && P->point[0] < 1.05f) both_sides++;
        }
        /* The shared wall: its two sides share voxels but keep their own patches. */
        uint32_t shared = 0;
        for (uint32_t i = 0; i < n; i++) {
            const radm_bake_patch *P = &r.patches.patches[i];
            if (P->axis == 0 && P->point[0] > 1.01f && P->point[0] < 1.05f) {
                if (radm_patches_find(&r.patches, P->voxel[0], P->voxel[1], P->voxel[2], 1) >= 0) shared++;
            }
        }
        CHECK_EQ_INT(dark, 0);
        CHECK(lit_nonzero > 100);
        CHECK(both_sides > 50);
        CHECK(shared > 50);
        uint32_t dark_patches = 0;
        for (uint32_t i = 0; i < n; i++) dark_patches += r.patches.patches[i].point[0] > 1.01f;
        CHECK(dark_patches > 400);
        free(D);
        free(Df);
        free(B);
        free(Bref);
        radm_bake_result_free(&r);
    }
    free(s->cameras);
    s->cameras = NULL;
    s->camera_count = 0;
    ts_free(s);
}

static void test_black_scene(void)
{
    radm_scene *s = ts_new();
    uint32_t m = ts_material(s, 0, 0, 0, 0, 0, 0, 0);
    double mn[3] = {0, 0, 0}, mx[3] = {1, 1, 1};
    ts_box(s, mn, mx, m, 1);
    radm_bake_result r;
    CHECK(bake(s, 0.2, 3, RADM_PRECISION_FLOAT32, 2, &r));
    uint32_t n = r.patches.count;
    CHECK(n > 0);
    uint32_t nonzero = 0, notblack = 0;
    for (size_t k = 0; k < (size_t)r.transfer.m * r.transfer.m; k++)
        if (r.transfer.T[0][k] != 0.0f) nonzero++;
    CHECK_EQ_INT(r.transfer.m, 0); /* nothing reflects or emits: no matrix */
    for (uint32_t i = 0; i < n; i++)
        if (!(r.patches.patches[i].flags & RADM_BAKE_PATCH_BLACK)) notblack++;
    CHECK_EQ_INT(nonzero, 0);
    CHECK_EQ_INT(notblack, 0);
    CHECK_EQ_INT(r.transfer.spectral_radius == 0.0, 1);
    CHECK_EQ_INT(r.transfer.truncation == 0.0, 1);
    CHECK(all_finite_f(r.F, (size_t)n * n));
    radm_bake_result_free(&r);
    CHECK(bake(s, 0.2, RADM_BOUNCES_INFINITE, RADM_PRECISION_FLOAT32, 2, &r));
    nonzero = 0;
    for (size_t k = 0; k < (size_t)r.transfer.m * r.transfer.m; k++)
        if (r.transfer.T[0][k] != 0.0f) nonzero++;
    CHECK_EQ_INT(nonzero, 0);
    radm_bake_result_free(&r);
    ts_free(s);
}

static void test_single_patch_and_odd_n(void)
{
    radm_scene *s = ts_new();
    uint32_t m = ts_material(s, 0.5f, 0.5f, 0.5f, 1, 1, 1, 0);
    double up[3] = {0, 0, 5};
    double q[4][3] = {{0.01, 0.01, 0.02}, {0.03, 0.01, 0.02}, {0.03, 0.03, 0.02}, {0.01, 0.03, 0.02}};
    ts_quad(s, q[0], q[1], q[2], q[3], m, up);
    /* One occupied voxel: its six faces, which see none of each other (a
     * convex cube), so F and T are all zero; the +z face emits the quad's
     * flux over the face, 1 W/m^2 x 4e-4 m^2 / 1 m^2. */
    radm_bake_result r;
    CHECK(bake(s, 1.0, RADM_BOUNCES_INFINITE, RADM_PRECISION_FLOAT32, 2, &r));
    CHECK_EQ_INT(r.patches.count, 6);
    uint32_t n1 = r.patches.count, nz = 0;
    for (size_t k = 0; k < (size_t)n1 * n1; k++) nz += r.F[k] != 0.0f;
    CHECK_EQ_INT(nz, 0);
    CHECK_EQ_INT(r.transfer.m, 0); /* no face sees another: none exchanges light */
    for (uint32_t i = 0; i < n1; i++) {
        const radm_bake_patch *P = &r.patches.patches[i];
        CHECK_NEAR(P->emission[0], P->axis == 4 ? 4e-4 : 0.0, 1e-9);
        CHECK_NEAR(P->area, 1.0, 0);
    }
    radm_bake_result_free(&r);
    ts_free(s);

    /* Two facing 0.25 m squares with 0.1 m voxels: faces of two 3 x 3 voxel
     * layers, an odd count (not a multiple of 4). */
    s = ts_new();
    m = ts_material(s, 0.5f, 0.5f, 0.5f, 0, 0, 0, 0);
    uint32_t l = ts_material(s, 0.5f, 0.5f, 0.5f, 2, 2, 2, 0);
    double a[4][3] = {{0, 0, 0}, {0.25, 0, 0}, {0.25, 0.25, 0}, {0, 0.25, 0}};
    double b[4][3] = {{0, 0, 0.3}, {0.25, 0, 0.3}, {0.25, 0.25, 0.3}, {0, 0.25, 0.3}};
    double c[4][3] = {{0.3, 0, 0.1}, {0.3, 0.05, 0.1}, {0.3, 0.05, 0.15}, {0.3, 0, 0.15}};
    double side[3] = {0, 0.1, 0.1};
    double down[3] = {0.1, 0.1, -5};
    ts_quad(s, a[0], a[1], a[2], a[3], m, up);
    ts_quad(s, b[0], b[1], b[2], b[3], l, down);
    ts_quad(s, c[0], c[1], c[2], c[3], m, side); /* one more voxel: six more faces */
    CHECK(bake(s, 0.1, 3, RADM_PRECISION_FLOAT32, 1, &r));
    fprintf(stderr, "  odd scene N=%u\n", r.patches.count);
    CHECK(r.patches.count % 4 != 0);
    CHECK(all_finite_f(r.transfer.T[0], (size_t)r.transfer.m * r.transfer.m));
    float *Df;
    double *D = emission_d(&r.patches, &Df), *B = malloc(sizeof(double) * 3 * r.patches.count),
           *Bref = malloc(sizeof(double) * 3 * r.patches.count);
    radm_error err = {0};
    CHECK_EQ_INT(radm_reference_solve(r.F, &r.patches, D, Bref, &err), RADM_OK);
    radm_transfer_apply(&r.transfer, Df, B);
    CHECK(max_rel(B, Bref, r.patches.count) < 1e-3); /* two facing squares: 3 bounces nearly all */
    free(D);
    free(Df);
    free(B);
    free(Bref);
    radm_bake_result_free(&r);
    ts_free(s);
}

static void test_threads_identical(void)
{
    radm_scene *s = ts_cornell(1e-3);
    for (int pass = 0; pass < 2; pass++) {
        radm_bake_result a, b;
        uint32_t bounces = pass ? RADM_BOUNCES_INFINITE : 3u;
        CHECK(bake(s, 0.07, bounces, RADM_PRECISION_FLOAT32, 1, &a));
        CHECK(bake(s, 0.07, bounces, RADM_PRECISION_FLOAT32, 2, &b));
        size_t nn = (size_t)a.patches.count * a.patches.count;
        CHECK_EQ_INT(a.patches.count, b.patches.count);
        CHECK(memcmp(a.F, b.F, nn * sizeof(float)) == 0);
        size_t mm = (size_t)a.transfer.m * a.transfer.m;
        CHECK_EQ_INT(a.transfer.m, b.transfer.m);
        for (int c = 0; c < a.transfer.channels; c++)
            CHECK_MSG(memcmp(a.transfer.T[c], b.transfer.T[c], mm * sizeof(float)) == 0,
                      "T channel %d differs between 1 and 2 threads (bounces %u)", c, bounces);
        CHECK_EQ_INT(a.transfer.spectral_radius == b.transfer.spectral_radius, 1);
        radm_bake_result_free(&a);
        radm_bake_result_free(&b);
    }
    ts_free(s);
}

static void test_memory_guard(void)
{
    radm_bake_options o = {0};
    radm_error err = {0};
    uint64_t need = 0, lim = 0;
    /* 10^6 patches: 4 TB of F alone; refused by arithmetic, nothing allocated. */
    CHECK_EQ_INT(radm_bake_check(1000000u, 1000000u, 100, 3, &o, &need, &lim, &err), RADM_ERROR_TOO_LARGE);
    CHECK(need > 4000000000000ull);
    CHECK(strstr(err.message, "MiB") != NULL);
    o.max_memory = 1u << 20;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_bake_check(1000u, 1000u, 100, 1, &o, &need, &lim, &err), RADM_ERROR_TOO_LARGE);
    CHECK_EQ_INT(lim, 1u << 20);
    CHECK(strstr(err.message, "max-memory") != NULL);
    o.max_memory = 0;
    CHECK_EQ_INT(radm_bake_check(1000u, 1000u, 100, 1, &o, &need, &lim, NULL), RADM_OK);
    /* Through the whole bake: refused after voxelising, before any N^2 buffer. */
    radm_scene *s = ts_cornell(1e-3);
    radm_bake_options bo = {0};
    bo.voxel_size = 0.05;
    bo.max_memory = 1u << 20;
    radm_bake_result r;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_bake_run(s, &bo, &r, &err), RADM_ERROR_TOO_LARGE);
    CHECK(r.F == NULL);
    CHECK(strstr(err.message, "max-memory") != NULL);
    radm_bake_result_free(&r);
    /* A target of 10^6 patches is refused before voxelising: no patches made. */
    bo.voxel_size = 0;
    bo.target_patches = 1000000;
    bo.max_memory = 0;
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_bake_run(s, &bo, &r, &err), RADM_ERROR_TOO_LARGE);
    CHECK_EQ_INT(r.patches.count, 0);
    CHECK_EQ_INT(r.stage_count, 0);
    radm_bake_result_free(&r);
    ts_free(s);
}

typedef struct prog_log {
    char names[64][16];
    double frac[64];
    int count;
} prog_log;

static void on_progress(void *user, const char *stage, double fraction)
{
    prog_log *l = user;
    if (l->count < 64) {
        snprintf(l->names[l->count], sizeof l->names[0], "%s", stage);
        l->frac[l->count++] = fraction;
    }
}

static void test_progress_and_stages(void)
{
    radm_scene *s = ts_cornell(1e-3);
    prog_log log;
    memset(&log, 0, sizeof log);
    radm_bake_options o = {0};
    o.target_patches = 400;
    o.bounces = 3; /* (the default is inf) */
    o.progress = on_progress;
    o.progress_user = &log;
    radm_bake_result r;
    radm_error err = {0};
    CHECK_EQ_INT(radm_bake_run(s, &o, &r, &err), RADM_OK);
    static const char *want[4] = {"voxelise", "form factors", "transfer", "analysis"};
    CHECK_EQ_INT(r.stage_count, 4);
    for (int k = 0; k < r.stage_count && k < 4; k++) {
        CHECK_EQ_STR(r.stages[k].name, want[k]);
        CHECK(r.stages[k].seconds >= 0 && r.stages[k].peak_rss > 0);
    }
    /* Every stage reports 0 first and 1 last, fractions never go back. */
    int stage = -1;
    double last = -1;
    for (int k = 0; k < log.count; k++) {
        if (log.frac[k] == 0.0) {
            stage++;
            CHECK(stage < 4);
            if (stage < 4) CHECK_EQ_STR(log.names[k], want[stage]);
            last = 0;
            continue;
        }
        CHECK(stage >= 0 && stage < 4);
        if (stage >= 0 && stage < 4) CHECK_EQ_STR(log.names[k], want[stage]);
        CHECK(log.frac[k] >= last && log.frac[k] <= 1.0);
        last = log.frac[k];
    }
    CHECK_EQ_INT(stage, 3);
    CHECK(r.patches.count > 300 && r.patches.count < 500);
    CHECK(r.transfer.truncation > RADM_TRUNCATION_WARN); /* Cornell at 3 bounces: warn */
    radm_bake_result_free(&r);
    ts_free(s);
}

/* A floor and ceiling slab running under the shared wall: the voxels the wall
 * fills are opaque whatever else passes through them, so the dark room stays
 * exactly dark (the old clipped-face model leaked 0.6% here). */
static void test_shared_slab_leak_bound(void)
{
    radm_scene *s = ts_new();
    uint32_t w = ts_material(s, 0.8f, 0.8f, 0.8f, 0, 0, 0, 0), l = ts_material(s, 0.8f, 0.8f, 0.8f, 5, 5, 5, 0);
    double c1[3] = {0.5, 0.5, 0.5}, c2[3] = {1.52, 0.5, 0.5};
    double fl[4][3] = {{0, 0, 0}, {2.02, 0, 0}, {2.02, 0, 1}, {0, 0, 1}};
    double ce[4][3] = {{0, 1, 0}, {2.02, 1, 0}, {2.02, 1, 1}, {0, 1, 1}};
    double bk[4][3] = {{0, 0, 1}, {2.02, 0, 1}, {2.02, 1, 1}, {0, 1, 1}};
    double fr[4][3] = {{0, 0, 0}, {2.02, 0, 0}, {2.02, 1, 0}, {0, 1, 0}};
    double x0[4][3] = {{0, 0, 0}, {0, 1, 0}, {0, 1, 1}, {0, 0, 1}};
    double x3[4][3] = {{2.02, 0, 0}, {2.02, 1, 0}, {2.02, 1, 1}, {2.02, 0, 1}};
    double wa[4][3] = {{1, 0, 0}, {1, 1, 0}, {1, 1, 1}, {1, 0, 1}};
    double wb[4][3] = {{1.02, 0, 0}, {1.02, 1, 0}, {1.02, 1, 1}, {1.02, 0, 1}};
    double li[4][3] = {{0.4, 0.99, 0.4}, {0.6, 0.99, 0.4}, {0.6, 0.99, 0.6}, {0.4, 0.99, 0.6}};
    double below[3] = {0.5, 0, 0.5};
    ts_quad(s, fl[0], fl[1], fl[2], fl[3], w, c1);
    ts_quad(s, ce[0], ce[1], ce[2], ce[3], w, c1);
    ts_quad(s, bk[0], bk[1], bk[2], bk[3], w, c1);
    ts_quad(s, fr[0], fr[1], fr[2], fr[3], w, c1);
    ts_quad(s, x0[0], x0[1], x0[2], x0[3], w, c1);
    ts_quad(s, x3[0], x3[1], x3[2], x3[3], w, c2);
    ts_quad(s, wa[0], wa[1], wa[2], wa[3], w, c1);
    ts_quad(s, wb[0], wb[1], wb[2], wb[3], w, c2);
    ts_quad(s, li[0], li[1], li[2], li[3], l, below);
    radm_bake_result r;
    CHECK(bake(s, 0.1, RADM_BOUNCES_INFINITE, RADM_PRECISION_FLOAT32, 2, &r));
    uint32_t n = r.patches.count;
    float *Df;
    double *D = emission_d(&r.patches, &Df), *B = malloc(sizeof(double) * 3 * n);
    radm_transfer_apply(&r.transfer, Df, B);
    double dmax = 0, lit = 0;
    int nl = 0;
    for (uint32_t i = 0; i < n; i++) {
        const radm_bake_patch *P = &r.patches.patches[i];
        if (P->point[0] > 1.03f)
            dmax = fmax(dmax, B[3 * i]);
        else if (P->point[0] < 0.99f && P->emission[0] == 0)
            lit += B[3 * i], nl++;
    }
    double ratio = nl ? dmax / (lit / nl) : 1;
    fprintf(stderr, "  shared slab: worst dark patch / lit mean = %.2e\n", ratio);
    CHECK_EQ_INT(ratio == 0.0, 1);
    CHECK(lit > 0);
    free(D);
    free(Df);
    free(B);
    radm_bake_result_free(&r);
    ts_free(s);
}

/* max |a - b| / max |b| over one channel's n x n matrix */
static double mat_rel(const float *a, const float *b, size_t nn)
{
    double mx = 0, d = 0;
    for (size_t k = 0; k < nn; k++) {
        mx = fmax(mx, fabs((double)b[k]));
        d = fmax(d, fabs((double)a[k] - (double)b[k]));
    }
    return mx > 0 ? d / mx : d;
}

/* Infinite bounces: the symmetric Cholesky form (the default) against the
 * LU with N right-hand sides and the float64 LU, on the Cornell box over
 * several 256-tiles (n not a multiple of 256), once as baked and once with
 * patches that reflect nothing in one channel or in all (their T columns
 * come from the product, their rows are 0). Then a stiff room at albedo
 * 0.999 and the singular one (albedo 1, closed): a clear error. */
static void test_inf_symmetric(void)
{
    radm_scene *s = ts_cornell(1e-3);
    radm_bake_result r;
    CHECK(bake(s, 0.045, RADM_BOUNCES_INFINITE, RADM_PRECISION_FLOAT32, 2, &r));
    uint32_t n = r.patches.count;
    CHECK_MSG(r.transfer.m > 3 * 256 && r.transfer.m % 256 != 0, "m = %u", r.transfer.m);
    for (int pass = 0; pass < 2; pass++) {
        radm_patch_set set = r.patches;
        set.patches = malloc(sizeof *set.patches * n);
        memcpy(set.patches, r.patches.patches, sizeof *set.patches * n);
        set.grey = 0;
        uint32_t zeroed = 0;
        for (uint32_t i = 0; pass && i < n; i++) {
            if (i % 7 == 3) set.patches[i].albedo[1] = 0.0f, zeroed++;
            if (i % 31 == 5) set.patches[i].albedo[0] = set.patches[i].albedo[1] = set.patches[i].albedo[2] = 0.0f;
        }
        radm_transfer sym, lu, t64;
        radm_transfer_options o = {0};
        o.bounces = RADM_BOUNCES_INFINITE;
        o.threads = 2;
        o.no_analysis = 1;
        o.force_rgb = 1;
        radm_error err = {0};
        CHECK_EQ_INT(radm_transfer_compute(r.F, &set, &o, &sym, &err), RADM_OK);
        o.force_lu = 1;
        CHECK_EQ_INT(radm_transfer_compute(r.F, &set, &o, &lu, &err), RADM_OK);
        o.force_lu = 0;
        o.precision = RADM_PRECISION_FLOAT64;
        CHECK_EQ_INT(radm_transfer_compute(r.F, &set, &o, &t64, &err), RADM_OK);
        for (int c = 0; c < 3; c++) {
            size_t mm = (size_t)sym.m * sym.m;
            double es = mat_rel(sym.T[c], t64.T[c], mm), el = mat_rel(lu.T[c], t64.T[c], mm);
            fprintf(stderr, "  cornell N=%u %s channel %d: symmetric vs float64 %.2e, LU vs float64 %.2e\n", n,
                    pass ? "(zeroed albedos)" : "", c, es, el);
            CHECK(es < 2e-6);
            /* the inverse rounds a few times more than the LU solve (1e-6 of max T,
             * far below the 8-bit log step of 0.3%), and never by much more */
            CHECK(es <= 8.0 * el + 1e-7);
        }
        if (pass) {
            /* a patch that reflects nothing in green has a zero green row */
            int zero_rows = 1, rows = 0;
            for (uint32_t a = 0; a < sym.m; a++) {
                if (sym.index[a] % 7 != 3) continue;
                rows++;
                for (uint32_t b = 0; b < sym.m; b++) zero_rows = zero_rows && sym.T[1][(size_t)a * sym.m + b] == 0.0f;
            }
            CHECK(zero_rows && rows > 50);
            CHECK(zeroed > 100);
        }
        radm_transfer_free(&sym);
        radm_transfer_free(&lu);
        radm_transfer_free(&t64);
        free(set.patches);
    }
    radm_bake_result_free(&r);
    ts_free(s);

    /* stiff and singular rooms */
    for (int pass = 0; pass < 2; pass++) {
        radm_scene *b = ts_new();
        float a = pass ? 1.0f : 0.999f;
        uint32_t w = ts_material(b, a, a, a, 0, 0, 0, 0);
        uint32_t l = ts_material(b, a, a, a, 1.0f, 1.0f, 1.0f, 0);
        double mn[3] = {0, 0, 0}, mx[3] = {1, 1, 1};
        ts_box(b, mn, mx, w, 1);
        double li[4][3] = {{0.4, 0.999, 0.4}, {0.6, 0.999, 0.4}, {0.6, 0.999, 0.6}, {0.4, 0.999, 0.6}};
        double below[3] = {0.5, 0, 0.5};
        ts_quad(b, li[0], li[1], li[2], li[3], l, below);
        radm_bake_options bo = {0};
        bo.voxel_size = 1.0 / 6.0;
        bo.bounces = RADM_BOUNCES_INFINITE;
        bo.threads = 2;
        radm_bake_result q;
        radm_error err = {0};
        radm_result rc = radm_bake_run(b, &bo, &q, &err);
        if (!pass) {
            CHECK_EQ_INT(rc, RADM_OK);
            if (rc == RADM_OK) {
                radm_transfer t64;
                radm_transfer_options o = {0};
                o.bounces = RADM_BOUNCES_INFINITE;
                o.precision = RADM_PRECISION_FLOAT64;
                o.no_analysis = 1;
                CHECK_EQ_INT(radm_transfer_compute(q.F, &q.patches, &o, &t64, &err), RADM_OK);
                double e = mat_rel(q.transfer.T[0], t64.T[0], (size_t)q.transfer.m * q.transfer.m);
                fprintf(stderr, "  closed room albedo 0.999 N=%u: symmetric vs float64 %.2e\n", q.patches.count, e);
                CHECK(e < 1e-3);
                radm_transfer_free(&t64);
            }
            radm_bake_result_free(&q);
        } else {
            fprintf(stderr, "  closed room albedo 1: %s: %s\n", radm_result_string(rc), err.message);
            CHECK(rc != RADM_OK);
            CHECK(strstr(err.message, "singular") != NULL || strstr(err.message, "converge") != NULL);
            radm_bake_result_free(&q); /* a failed bake keeps what it made so far */
        }
        ts_free(b);
    }
}

RADM_TESTS(test_stiff_box, test_progress_and_stages, test_series_precision, test_cornell_scales, test_sealed_rooms,
           test_shared_slab_leak_bound, test_black_scene, test_single_patch_and_odd_n, test_threads_identical,
           test_memory_guard, test_inf_symmetric)
