/* The bake facade: stages, timings, the memory guard. */
#include "radm_bake.h"
#include "radm_common.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

uint64_t radm_peak_rss(void)
{
    struct rusage ru;
    if (getrusage(RUSAGE_SELF, &ru) != 0) return 0;
    return (uint64_t)ru.ru_maxrss * 1024u; /* Linux: kilobytes */
}

uint64_t radm_available_memory(void)
{
    FILE *f = fopen("/proc/meminfo", "r");
    if (f) {
        char line[256];
        unsigned long long kb = 0;
        int found = 0;
        while (fgets(line, sizeof line, f))
            if (sscanf(line, "MemAvailable: %llu kB", &kb) == 1) {
                found = 1;
                break;
            }
        fclose(f);
        if (found) return (uint64_t)kb * 1024u;
    }
    long pages = sysconf(_SC_PHYS_PAGES), psz = sysconf(_SC_PAGESIZE);
    if (pages > 0 && psz > 0) return (uint64_t)pages * (uint64_t)psz;
    return UINT64_MAX;
}

uint64_t radm_bake_bytes(uint32_t n, uint32_t m, uint32_t triangles, int channels, const radm_bake_options *opts)
{
    radm_transfer_options to = {0};
    if (opts) to.precision = opts->precision, to.bounces = opts->bounces;
    if (m > n) m = n;
    uint64_t nn = (uint64_t)n * n, mm = (uint64_t)m * m;
    uint64_t bytes = nn * 4u;                       /* F */
    bytes += radm_transfer_bytes(m, channels, &to); /* T + work, over the matrix */
    if (m < n && !(to.precision == RADM_PRECISION_FLOAT32 && (to.bounces == 0 || to.bounces == RADM_BOUNCES_INFINITE)))
        bytes += mm * 4u; /* the compacted F of the dense paths */
    /* what the analysis, then the compression, hold beside F and T: the
     * Lanczos basis, then the BC1 image (twice half a byte) and the log-range
     * fit's sample (every stride-th of the m^2 entries: 12 bytes each, and up
     * to 4 per channel for its per-channel copies) */
    const uint64_t lanczos = (uint64_t)n * 161u * 8u * (uint64_t)channels;
    const uint64_t stride = mm > 2000000u ? mm / 2000000u : 1u;
    const uint64_t compress = mm + (mm / stride + 1u) * (12u + 4u * (uint64_t)channels);
    bytes += lanczos > compress ? lanczos : compress;
    bytes += (uint64_t)n * (sizeof(radm_bake_patch) + 512u); /* patches, form-factor geometry */
    bytes += (uint64_t)triangles * 128u;                     /* voxel pieces while voxelising */
    return bytes;
}

/* "12.3 MiB", or the exact bytes below 1 MiB (a limit of "0.0 MiB" says nothing). */
static const char *format_bytes(uint64_t bytes, char *buf, size_t size)
{
    if (bytes < 1048576u)
        snprintf(buf, size, "%llu bytes", (unsigned long long)bytes);
    else
        snprintf(buf, size, "%.1f MiB", (double)bytes / 1048576.0);
    return buf;
}

radm_result radm_bake_check(uint32_t n, uint32_t m, uint32_t triangles, int channels, const radm_bake_options *opts,
                            uint64_t *needed, uint64_t *limit, radm_error *err)
{
    /* what the process holds already (libraries, the scene) plus the model,
     * against what it can reach: the memory available on top of that */
    uint64_t held = radm_peak_rss();
    uint64_t need = radm_bake_bytes(n, m, triangles, channels, opts) + held;
    uint64_t avail = radm_available_memory();
    uint64_t lim = avail > UINT64_MAX - held ? UINT64_MAX : avail + held;
    int from_opt = 0;
    if (opts && opts->max_memory && opts->max_memory < lim) {
        lim = opts->max_memory;
        from_opt = 1;
    }
    if (needed) *needed = need;
    if (limit) *limit = lim;
    if (need > lim) {
        char a[32], b[32];
        if (m == 0) /* F alone: the surface area's bound before the faces are counted, or none exchange light */
            return radm_error_set(err, RADM_ERROR_TOO_LARGE, "", "resource guard", UINT64_MAX,
                                  "%u patches x %d channel(s) need %s, over the %s of %s", n, channels,
                                  format_bytes(need, a, sizeof a), from_opt ? "--max-memory limit" : "available memory",
                                  format_bytes(lim, b, sizeof b));
        return radm_error_set(err, RADM_ERROR_TOO_LARGE, "", "resource guard", UINT64_MAX,
                              "%u patches (%u exchanging light) x %d channel(s) need %s, over the %s of %s", n, m,
                              channels, format_bytes(need, a, sizeof a),
                              from_opt ? "--max-memory limit" : "available memory", format_bytes(lim, b, sizeof b));
    }
    return RADM_OK;
}

static double cpu_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct stage_clock {
    radm_bake_result *r;
    const radm_bake_options *o;
    double t0, c0;
} stage_clock;

static void stage_begin(stage_clock *sc, const char *name)
{
    sc->t0 = radm_monotonic_seconds();
    sc->c0 = cpu_s();
    if (sc->o->progress) sc->o->progress(sc->o->progress_user, name, 0.0);
}

static void stage_end(stage_clock *sc, const char *name)
{
    radm_bake_result *r = sc->r;
    if (r->stage_count < RADM_BAKE_MAX_STAGES) {
        radm_bake_stage *s = &r->stages[r->stage_count++];
        s->name = name;
        s->seconds = radm_monotonic_seconds() - sc->t0;
        s->cpu_seconds = cpu_s() - sc->c0;
        s->peak_rss = radm_peak_rss();
        r->seconds_total += s->seconds;
    }
    if (sc->o->progress) sc->o->progress(sc->o->progress_user, name, 1.0);
}

typedef struct ff_progress {
    const radm_bake_options *o;
} ff_progress;

static int cancelled(const radm_bake_options *o) { return o->cancel && o->cancel(o->cancel_user); }

static int ff_progress_cb(void *user, double frac)
{
    ff_progress *p = user;
    if (p->o->progress && frac > 0 && frac < 1) p->o->progress(p->o->progress_user, "form factors", frac);
    return cancelled(p->o);
}

#define CHECK_CANCEL(o)                                                                                          \
    do {                                                                                                         \
        if (cancelled(o)) return radm_error_set(err, RADM_ERROR_CANCELLED, "", "bake", UINT64_MAX, "cancelled"); \
    } while (0)

static void tr_progress_cb(void *user, double frac)
{
    ff_progress *p = user;
    if (frac > 0 && frac < 1) p->o->progress(p->o->progress_user, "transfer", frac);
}

const char *const radm_bake_plan_stages[6] = {"voxelise", "form factors", "transfer", "analysis", "compress", "verify"};

/* The cost model: seconds per unit of work measured with 2 threads on the
 * 2-core development machine (docs/BENCHMARKS.md "Plan"), scaled by 2 /
 * threads for the stages that run in parallel. */
static void estimate(uint32_t n, uint32_t m, uint32_t triangles, int channels, uint32_t bounces, uint32_t threads,
                     double sec[6])
{
    const double N = n, N2 = N * N, M = m, M2 = M * M, M3 = M2 * M, k = 2.0 / (threads > 0 ? threads : 1u);
    const double flop = 1.0e-11; /* dense BLAS: 100 GFLOP/s (the tiles of a large inverse) */
    sec[0] = 3e-6 * triangles + 2e-5 * N;
    /* N x 2048 rays, then the areas and the reciprocity passes over F (N^2) */
    sec[1] = (2.6e-4 * N + 3.4e-8 * N2) * k;
    /* infinite: the symmetric inverse, M^3 per channel; n bounces: n - 1 half GEMMs of 2 M^3 */
    sec[2] = flop * M3 * channels *
             (bounces == RADM_BOUNCES_INFINITE ? 1.0 : 2.0 * (double)(bounces > 1 ? bounces - 1 : 0)) * k;
    sec[3] = 7e-9 * N2 * k; /* Lanczos: tens of products with F */
    sec[4] = 2.2e-7 * M2 * (channels == 1 ? 0.5 : 1.0) * k;
    sec[5] = bounces == RADM_BOUNCES_INFINITE ? 8e-9 * M2 * channels : flop * M3 * channels * k;
}

static double plan_total(const double sec[6])
{
    double t = 0;
    for (int k = 0; k < 6; k++) t += sec[k];
    return t;
}

/* Sparse part and row corrections per matrix entry, beyond the dense half byte. */
#define RADM_BAKE_SPARSE_BYTES 0.3

uint64_t radm_bake_file_bytes(uint32_t n, uint32_t m, int channels, uint32_t receivers)
{
    const double mp = (double)((m + 3u) & ~3u);
    (void)channels; /* BC1 holds three channels in a block as it holds one; the sparse budget is in bytes */
    /* RCVR: 74-454 bytes a patch at 2 cells a voxel edge on the Real scenes, as the cells' square beyond */
    const double rcvr = receivers ? 450.0 * n * (receivers / 2.0) * (receivers / 2.0) : 0.0;
    return (uint64_t)(8192.0 + 56.0 * n + 8.0 * m + 0.5 * mp * mp + RADM_BAKE_SPARSE_BYTES * (double)m * m + rcvr);
}

/* A voxel size that meets the scene's grid (radm_patch_walk_align), taken
 * over the one chosen for the target when its share of aligned surface is
 * at least RADM_BAKE_ALIGN_SHARE and RADM_BAKE_ALIGN_GAIN times the chosen
 * one's, within a fifth below to 5% above it, and its patches (estimated:
 * at a finer voxel the count can grow faster than the square) at most
 * RADM_BAKE_ALIGN_GROWTH times the plan's, memory and the time budget
 * allowing. Walls a size foreign to the grid cuts at every offset leave
 * their faces up to a voxel from them, by an amount that differs from wall
 * to wall (zdm2 on its 1.6 m grid: 1.087 of the path tracer's indirect light
 * at a quarter voxel off, 1.045 aligned, docs/BENCHMARKS.md "Real scenes"). */
#define RADM_BAKE_ALIGN_SHARE  0.5
#define RADM_BAKE_ALIGN_GAIN   1.5
#define RADM_BAKE_ALIGN_GROWTH 1.6

static radm_result align_voxel(const radm_scene *scene, const radm_bake_options *o, radm_patch_walk *w,
                               radm_bake_plan *plan, radm_error *err)
{
    const double h = plan->voxel_size;
    double best = h, share = 0.0, share_h = 0.0;
    radm_patch_walk_align(w, h, h / 1.25, h * 1.05, &best, &share, &share_h);
    plan->aligned_share = share_h;
    if (best == h || share < RADM_BAKE_ALIGN_SHARE || share < RADM_BAKE_ALIGN_GAIN * share_h) return RADM_OK;
    uint32_t count = 0, seeing = 0, dims[3];
    radm_result r = radm_patch_walk_estimate(w, scene, best, &count, &seeing, dims, err);
    if (r != RADM_OK || count == 0 || (double)count > RADM_BAKE_ALIGN_GROWTH * plan->patches) return r;
    double sec[6];
    estimate(count, seeing, scene->triangle_count, 3, plan->bounces, o->threads, sec);
    if (radm_bake_bytes(count, seeing, scene->triangle_count, 3, o) > plan->bytes_available ||
        plan_total(sec) > RADM_BAKE_TIME_BUDGET)
        return RADM_OK;
    plan->aligned_from = h;
    plan->aligned_from_share = share_h;
    plan->aligned_share = share;
    plan->voxel_size = best;
    plan->patches = count;
    plan->matrix_patches = seeing;
    for (int d = 0; d < 3; d++) plan->dims[d] = dims[d];
    return RADM_OK;
}

/* The plan on walk w (the caller's, or one of radm_bake_plan_make's own). */
static radm_result plan_on(const radm_scene *scene, const radm_bake_options *opts, radm_patch_walk *w,
                           radm_bake_plan *plan, radm_error *err)
{
    radm_bake_options o = *opts;
    plan->bounces = o.bounces ? o.bounces : RADM_BOUNCES_INFINITE;
    plan->bytes_available = radm_available_memory() + radm_peak_rss();
    if (o.max_memory && o.max_memory < plan->bytes_available) plan->bytes_available = o.max_memory;
    double bmin[3] = {1e300, 1e300, 1e300}, bmax[3] = {-1e300, -1e300, -1e300};
    for (uint32_t t = 0; t < scene->triangle_count; t++) {
        const float *p = scene->positions + 9 * (size_t)t;
        for (int v = 0; v < 3; v++)
            for (int d = 0; d < 3; d++) {
                bmin[d] = fmin(bmin[d], p[3 * v + d]);
                bmax[d] = fmax(bmax[d], p[3 * v + d]);
            }
        double e1[3] = {p[3] - p[0], p[4] - p[1], p[5] - p[2]}, e2[3] = {p[6] - p[0], p[7] - p[1], p[8] - p[2]};
        double c0 = e1[1] * e2[2] - e1[2] * e2[1], c1 = e1[2] * e2[0] - e1[0] * e2[2],
               c2 = e1[0] * e2[1] - e1[1] * e2[0];
        double a = 0.5 * sqrt(c0 * c0 + c1 * c1 + c2 * c2);
        if (isfinite(a)) plan->surface_area += a;
    }
    for (int d = 0; d < 3; d++) plan->extent[d] = scene->triangle_count ? bmax[d] - bmin[d] : 0.0;
    const int ch0 = o.force_rgb ? 3 : 1;
    radm_result r;
    if (o.voxel_size > 0) {
        plan->voxel_size = o.voxel_size;
        plan->reason = "voxel";
        /* the memory guard on the surface's own lower bound first (0.8 of
         * area / voxel^2 patches, F alone, as radm_bake checks it): counting
         * the faces of a voxel far too small for memory took 152 s to reach
         * the same refusal */
        double expect = plan->surface_area / (o.voxel_size * o.voxel_size);
        if (!(expect * 0.8 <= 4.0e9)) expect = 4.0e9 / 0.8;
        const uint32_t n0 = (uint32_t)(expect * 0.8);
        if (n0 > 1 && (r = radm_bake_check(n0, 0, scene->triangle_count, ch0, &o, NULL, NULL, err)) != RADM_OK)
            return r;
        r = radm_patch_walk_estimate(w, scene, o.voxel_size, &plan->patches, &plan->matrix_patches, plan->dims, err);
    } else {
        uint32_t target = o.target_patches;
        plan->reason = target ? "patches" : "default";
        if (!target) {
            /* the default: as many patches as memory and the time budget allow, up to the default */
            target = RADM_BAKE_DEFAULT_PATCHES;
            double sec[6];
            while (target > 256) {
                estimate(target, target, scene->triangle_count, 3, plan->bounces, o.threads, sec);
                int mem_ok = radm_bake_bytes(target, target, scene->triangle_count, 3, &o) <= plan->bytes_available;
                int time_ok = plan_total(sec) <= RADM_BAKE_TIME_BUDGET;
                if (mem_ok && time_ok) break;
                plan->reason = mem_ok ? "time" : "memory";
                target = (uint32_t)(target * 0.8);
            }
        }
        /* a byte budget: the patches whose file fits it, the matrix taken
         * as all of them first, then as the plan estimates it */
        const uint32_t top = target; /* what memory, time or --patches allow */
        if (o.max_bytes)
            while (target > 64 && radm_bake_file_bytes(target, target, 3, o.receivers) > o.max_bytes) {
                target = (uint32_t)(target * 0.95);
                plan->reason = "bytes";
            }
        /* then, on the plan's own estimate of the matrix, the largest
         * target (up to top) whose file fits: a few voxelisations */
        uint32_t fits = 0;
        for (int tries = 0;; tries++) {
            plan->target = target;
            r = radm_patch_walk_choose(w, scene, target, &plan->voxel_size, &plan->patches, err);
            if (r == RADM_OK && plan->voxel_size > 0)
                r = radm_patch_walk_estimate(w, scene, plan->voxel_size, &plan->patches, &plan->matrix_patches,
                                             plan->dims, err);
            if (r != RADM_OK || !o.max_bytes) break;
            const double ratio =
                (double)radm_bake_file_bytes(plan->patches, plan->matrix_patches, 3, o.receivers) / o.max_bytes;
            if (ratio <= 1.0) fits = target;
            if (tries == 6 || (ratio <= 1.0 && (ratio > 0.85 || target >= top)) || target <= 64) {
                if (ratio <= 1.0 || !fits) break;
                target = fits; /* the last that fitted, once more (its plan) */
                tries = 5;
                continue;
            }
            /* the file grows about as the matrix's square */
            const double next = target * fmin(1.25, 0.97 / sqrt(ratio));
            target = (uint32_t)fmax(64.0, fmin((double)top, next));
            plan->reason = "bytes";
        }
    }
    if (r == RADM_OK && plan->target && plan->voxel_size > 0 && !o.max_bytes) r = align_voxel(scene, &o, w, plan, err);
    if (r == RADM_OK && plan->aligned_from == 0.0) { /* the share at the size kept (given, or not moved) */
        double same, share;
        radm_patch_walk_align(w, plan->voxel_size, 0.0, 0.0, &same, &share, &plan->aligned_share);
    }
    if (r != RADM_OK) return r;
    if (plan->patches == 0 && plan->surface_area > 0)
        return radm_error_set(err, RADM_ERROR_SCENE, "", "voxel size", UINT64_MAX,
                              "at a voxel of %.3g m the surface fills the grid and leaves no exposed voxel face: "
                              "nothing to bake (a smaller --voxel, or more --patches)",
                              plan->voxel_size);
    /* the channels are known only after the materials are sampled: grey
     * scenes are rare, plan for 3 unless forced or the scene is grey */
    int grey = scene->colors == NULL;
    for (uint32_t m = 0; m < scene->material_count && grey; m++) {
        const radm_material *mt = &scene->materials[m];
        if (mt->albedo[0] != mt->albedo[1] || mt->albedo[0] != mt->albedo[2] || mt->albedo_texture.texture >= 0)
            grey = 0;
    }
    plan->channels = (grey && !o.force_rgb) ? 1 : 3;
    plan->largest_albedo = 0.0f;
    plan->largest_albedo_material = UINT32_MAX;
    float *amax = calloc((size_t)scene->material_count * 3 + 1, sizeof(float));
    uint8_t *used = calloc((size_t)scene->material_count + 1, 1);
    if (amax && used) {
        radm_scene_albedo_max(scene, amax);
        for (uint32_t t = 0; scene->material && t < scene->triangle_count; t++)
            if (scene->material[t] < scene->material_count) used[scene->material[t]] = 1;
        for (uint32_t m = 0; m < scene->material_count; m++)
            for (int c = 0; c < 3 && used[m]; c++)
                if (plan->largest_albedo_material == UINT32_MAX || amax[3 * (size_t)m + c] > plan->largest_albedo) {
                    plan->largest_albedo = amax[3 * (size_t)m + c];
                    plan->largest_albedo_material = m;
                }
    }
    free(amax);
    free(used);
    plan->largest_albedo_name[0] = 0;
    if (plan->largest_albedo_material != UINT32_MAX)
        snprintf(plan->largest_albedo_name, sizeof plan->largest_albedo_name, "%s",
                 scene->materials[plan->largest_albedo_material].name);
    plan->bytes = radm_bake_bytes(plan->patches, plan->matrix_patches, scene->triangle_count, plan->channels, &o) +
                  radm_peak_rss(); /* + what the process holds already */
    estimate(plan->patches, plan->matrix_patches, scene->triangle_count, plan->channels, plan->bounces, o.threads,
             plan->seconds);
    plan->seconds_total = plan_total(plan->seconds);
    plan->file_bytes = radm_bake_file_bytes(plan->patches, plan->matrix_patches, plan->channels, o.receivers);
    return RADM_OK;
}

/* The walk a plan or bake runs on: the caller's (o->walk), or *own, opened
 * here for the call (the caller closes it). */
static radm_result walk_of(const radm_scene *scene, const radm_bake_options *o, radm_patch_walk **own,
                           radm_patch_walk **w, radm_error *err)
{
    *own = NULL;
    *w = o->walk;
    if (*w) return RADM_OK;
    radm_result r = radm_patch_walk_open(scene, NULL, own, err);
    *w = *own;
    return r;
}

radm_result radm_bake_plan_make(const radm_scene *scene, const radm_bake_options *opts, radm_bake_plan *plan,
                                radm_error *err)
{
    memset(plan, 0, sizeof *plan);
    radm_bake_options o = {0};
    if (opts) o = *opts;
    o.threads = radm_threads_resolve(o.threads);
    if (!scene) return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "plan", UINT64_MAX, "no scene");
    radm_patch_walk *own = NULL, *w = NULL;
    radm_result r = walk_of(scene, &o, &own, &w, err);
    if (r == RADM_OK) r = plan_on(scene, &o, w, plan, err);
    radm_patch_walk_close(own);
    return r;
}

/* The bake on walk w (the caller's, or one of radm_bake_run's own). */
static radm_result run_on(const radm_scene *scene, const radm_bake_options *opts, radm_patch_walk *w,
                          radm_bake_result *out, radm_error *err);

radm_result radm_bake_run(const radm_scene *scene, const radm_bake_options *opts, radm_bake_result *out,
                          radm_error *err)
{
    memset(out, 0, sizeof *out);
    if (!scene) return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "bake", UINT64_MAX, "no scene");
    radm_bake_options o = {0};
    if (opts) o = *opts;
    radm_patch_walk *own = NULL, *w = NULL;
    radm_result r = walk_of(scene, &o, &own, &w, err);
    if (r == RADM_OK) r = run_on(scene, &o, w, out, err);
    radm_patch_walk_close(own);
    return r;
}

static radm_result run_on(const radm_scene *scene, const radm_bake_options *opts, radm_patch_walk *w,
                          radm_bake_result *out, radm_error *err)
{
    radm_bake_options o = *opts;
    o.threads = radm_threads_resolve(o.threads);
    stage_clock sc = {out, &o, 0, 0};
    radm_result r;
    if (!(o.voxel_size > 0)) {
        /* the plan's voxel size (for the target or the default, memory and
         * time allowing, on the scene's grid where it has one) */
        radm_bake_plan pl;
        memset(&pl, 0, sizeof pl);
        r = plan_on(scene, &o, w, &pl, err);
        if (r) return r;
        o.voxel_size = pl.voxel_size;
    }

    /* Guard before voxelising: the expected N is the target, or the surface
     * area over the voxel face area; refuse at once when even 80% of it would
     * not fit, instead of after minutes of work. */
    {
        double expect = o.target_patches ? (double)o.target_patches : (double)RADM_BAKE_DEFAULT_PATCHES;
        if (o.voxel_size > 0) {
            double area = 0;
            for (uint32_t t = 0; t < scene->triangle_count; t++) {
                const float *p = scene->positions + 9 * (size_t)t;
                double e1[3] = {p[3] - p[0], p[4] - p[1], p[5] - p[2]};
                double e2[3] = {p[6] - p[0], p[7] - p[1], p[8] - p[2]};
                double c0 = e1[1] * e2[2] - e1[2] * e2[1], c1 = e1[2] * e2[0] - e1[0] * e2[2],
                       c2 = e1[0] * e2[1] - e1[1] * e2[0];
                area += 0.5 * sqrt(c0 * c0 + c1 * c1 + c2 * c2);
            }
            expect = area / (o.voxel_size * o.voxel_size);
        }
        if (expect * 0.8 > 4.0e9) expect = 4.0e9 / 0.8;
        uint32_t n0 = (uint32_t)(expect * 0.8);
        int ch0 = o.force_rgb ? 3 : 1;
        if (n0 > 1) {
            /* a lower bound: F alone (which patches exchange light is not known yet) */
            r = radm_bake_check(n0, 0, scene->triangle_count, ch0, &o, &out->bytes_needed, &out->bytes_available, err);
            if (r) return r;
        }
    }

    CHECK_CANCEL(&o);
    stage_begin(&sc, "voxelise");
    double h = o.voxel_size;
    uint32_t expect = 0;
    r = h > 0 ? RADM_OK : radm_patch_walk_choose(w, scene, o.target_patches, &h, &expect, err);
    if (r == RADM_OK) r = radm_patch_walk_build(w, scene, h, &out->patches, err);
    stage_end(&sc, "voxelise");
    if (r) return r;
    uint32_t n = out->patches.count;
    int channels = (out->patches.grey && !o.force_rgb) ? 1 : 3;

    /* the estimate for the real N, with the faces that see some surface
     * (256 rays each) for the patches that will exchange light */
    uint32_t m_est = radm_patches_seeing(&out->patches);
    r = radm_bake_check(n, m_est, scene->triangle_count, channels, &o, &out->bytes_needed, &out->bytes_available, err);
    if (r) return r;

    CHECK_CANCEL(&o);
    stage_begin(&sc, "form factors");
    radm_ff_options fo = {0};
    fo.quality = o.ff_quality;
    radm_ff_context *ctx = NULL;
    r = radm_ff_context_create(scene, &out->patches, &fo, &ctx, err);
    if (r) return r;
    out->F = malloc((n ? (size_t)n * n : 1) * sizeof(float));
    if (!out->F) {
        radm_ff_context_destroy(ctx);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "form factors", UINT64_MAX, "%zu bytes for F",
                              (size_t)n * n * sizeof(float));
    }
    ff_progress fp = {&o};
    double *areas = malloc(sizeof(double) * (n ? n : 1));
    r = areas ? radm_formfactor_compute(ctx, o.threads, out->F, areas, &out->ff,
                                        (o.progress || o.cancel) ? ff_progress_cb : NULL, &fp, err)
              : radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, "", "form factors", UINT64_MAX, "out of memory");
    stage_end(&sc, "form factors");
    if (r == RADM_OK && o.receivers) {
        stage_begin(&sc, "receivers");
        radm_receivers_options ro = {o.receivers, o.receiver_rays, o.threads};
        r = radm_receivers_build(scene, &out->patches, ctx, &ro, &out->receivers, err);
        stage_end(&sc, "receivers");
    }
    radm_ff_context_destroy(ctx);
    /* the transfer weighs reciprocity by the surfaces' areas */
    const double face = out->patches.voxel_size * out->patches.voxel_size;
    for (uint32_t i = 0; r == RADM_OK && i < n; i++) out->patches.patches[i].area = (float)(areas[i] * face);
    free(areas);
    if (r) return r;

    CHECK_CANCEL(&o);
    stage_begin(&sc, "transfer");
    radm_transfer_options to = {0};
    to.bounces = o.bounces;
    to.precision = o.precision;
    to.threads = o.threads;
    to.force_rgb = o.force_rgb;
    to.no_analysis = 1;
    to.progress = o.progress ? tr_progress_cb : NULL;
    to.progress_user = &fp;
    r = radm_transfer_compute(out->F, &out->patches, &to, &out->transfer, err);
    stage_end(&sc, "transfer");
    if (r) return r;

    if (!o.no_analysis) {
        CHECK_CANCEL(&o);
        stage_begin(&sc, "analysis");
        radm_transfer *t = &out->transfer;
        r = radm_transfer_analyse(out->F, &out->patches, t->channels, t->bounces, o.threads, t->channel_radius,
                                  &t->spectral_radius, &t->truncation, &t->truncation_estimated,
                                  &t->truncation_uniform_d, err);
        stage_end(&sc, "analysis");
        if (r) return r;
    }
    return RADM_OK;
}

void radm_bake_result_free(radm_bake_result *r)
{
    if (!r) return;
    radm_patches_free(&r->patches);
    free(r->F);
    free(r->emitter_ff);
    radm_transfer_free(&r->transfer);
    radm_receivers_free(&r->receivers);
    r->F = NULL;
    r->emitter_ff = NULL;
}
