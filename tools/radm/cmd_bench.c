/* radm bench runtime: the CPU runtime's frame against classical radiosity and
 * the machine's own floor, in one run, on a synthetic .radm with the real
 * layout (radm_synth.h: random BC1 blocks, full tiles, a sparse part, a
 * permutation) at N patches:
 *
 *   runtime_ms          radm_runtime_solve (the AUTO kernel; every kernel the
 *                       processor runs is timed too)
 *   classical_ms        three Jacobi bounces over float32 F (OpenBLAS: the
 *                       baseline `radm report` times)
 *   float32_ms          one pass of an uncompressed float32 T, three N x N
 *                       matrices for three channels (what the compressed
 *                       matrix replaces): three passes over F with OpenBLAS
 *   bandwidth_floor_ms  a plain read of as many bytes as the runtime reads per
 *                       frame (radm_runtime_memory_bytes), by as many threads
 *   gl_ms               the GL runtime's frame (volume pass off), when a
 *                       headless context exists
 *   receivers_ms        with a file that has fine receivers (RCVR), their
 *                       per-frame pass: radm_volume_update_with after the
 *                       patches' irradiance (one thread; issue 29 compares it
 *                       with the patch solve at one thread), into the dense
 *                       volume; receivers_sparse_ms the same pass into a
 *                       sparse one (RADM_VOLUME_SPARSE: the cells alone, what
 *                       an engine uploads)
 *
 * per thread count, medians of K frames; runtime, floor and float32 frames
 * interleaved so that all three see the same machine, and each starts from
 * a cache swept by a 256 MiB read (the runtime's bytes come from memory
 * every frame, as in an engine doing other work between frames, and the
 * floor is the streaming read it is compared with). */
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "json.h"
#include "radm_classical.h"
#include "radm/container.h"
#include "radm/runtime.h"
#include "radm_synth.h"
#ifdef RADM_RENDER_HAVE_GL_CONTEXT
#include "gl_context.h"
#include "radm/runtime_gl.h"
#include "radm_common.h"
#endif

static const char usage[] =
    "radm bench runtime [--patches N | --file F.radm] [--frames K] [--threads T[,T...]] [--no-gl] [--json] [--quiet]";

#define BENCH_MAX_THREADS 8
#define BENCH_MAX_PATCHES 65536u /* the classical F: 16 GiB */
#define BENCH_MAX_FRAMES  101

/* ---- the floor: a plain parallel read -------------------------------------------- */

typedef struct floor_pool floor_pool;

typedef struct floor_arg {
    floor_pool *p;
    uint32_t index;
} floor_arg;

struct floor_pool {
    const uint64_t *data;
    size_t words;
    uint32_t threads;
    pthread_barrier_t start, done;
    pthread_mutex_t lock; /* the workers wait on ready until every one exists */
    pthread_cond_t ready_cond;
    int ready, quit;
    volatile uint64_t sink[BENCH_MAX_THREADS * 8];
    pthread_t tid[BENCH_MAX_THREADS];
    floor_arg arg[BENCH_MAX_THREADS]; /* each worker's, alive as long as it */
};

static void floor_read(floor_pool *p, uint32_t t)
{
    const size_t lo = p->words * t / p->threads, hi = p->words * (t + 1) / p->threads;
    uint64_t s0 = 0, s1 = 0, s2 = 0, s3 = 0;
    size_t i = lo;
    for (; i + 4 <= hi; i += 4) {
        s0 += p->data[i];
        s1 += p->data[i + 1];
        s2 += p->data[i + 2];
        s3 += p->data[i + 3];
    }
    for (; i < hi; i++) s0 += p->data[i];
    p->sink[t * 8] = s0 + s1 + s2 + s3;
}

static void *floor_worker(void *arg)
{
    floor_arg *a = arg;
    pthread_mutex_lock(&a->p->lock);
    while (!a->p->ready) pthread_cond_wait(&a->p->ready_cond, &a->p->lock);
    const int quit = a->p->quit;
    pthread_mutex_unlock(&a->p->lock);
    if (quit) return NULL;
    for (;;) {
        pthread_barrier_wait(&a->p->start);
        if (a->p->quit) return NULL;
        floor_read(a->p, a->index);
        pthread_barrier_wait(&a->p->done);
    }
}

/* ---- one thread count --------------------------------------------------------- */

typedef struct bench_run {
    uint32_t threads;
    double runtime_ms, classical_ms, float32_ms, floor_ms;
    double kernel_ms[4];                      /* by radm_runtime_kernel (AUTO unused); < 0 not run */
    double receivers_ms, receivers_sparse_ms; /* < 0: the file has no receivers */
} bench_run;

static int cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double median(double *v, int k)
{
    qsort(v, (size_t)k, sizeof *v, cmp_double);
    return v[k / 2];
}

typedef struct bench_data {
    uint32_t n;
    const char *path; /* the timed file, NULL: synthetic */
    radm_asset asset;
    const float *F, *albedo, *direct;
    float *out;
    const uint64_t *floor_bytes;
    size_t bytes;
    const uint64_t *sweep;   /* BENCH_SWEEP bytes read (untimed) before each timed frame */
    radm_volume *vol;        /* the file's fine receivers' volume, NULL: none */
    radm_volume *vol_sparse; /* the same, RADM_VOLUME_SPARSE */
    float *irr;              /* the patches' irradiance the receivers' pass takes */
} bench_data;

#define BENCH_SWEEP ((size_t)256 << 20)

static volatile uint64_t bench_sink;

static void sweep_cache(const bench_data *d)
{
    uint64_t s = 0;
    for (size_t i = 0; i < BENCH_SWEEP / 8; i += 8) s += d->sweep[i];
    bench_sink += s;
}

static const char *const kernel_names[4] = {"auto", "portable", "avx2", "avx512"};

/* The runtimes at `threads` threads (rt[0] the AUTO kernel, rt[1..3] each
 * kernel, NULL where the processor lacks it) and the classical solver. */
static int bench_open(const char *cmd, const bench_data *d, uint32_t threads, bench_run *run, radm_runtime *rt[4],
                      radm_classical **cl)
{
    radm_error err;
    memset(&err, 0, sizeof err);
    for (int k = 1; k < 4; k++) {
        radm_runtime_options o = {0};
        o.threads = threads;
        o.kernel = (radm_runtime_kernel)k;
        run->kernel_ms[k] = -1.0;
        if (radm_runtime_create(&d->asset, &o, &rt[k], &err) != RADM_OK) rt[k] = NULL; /* not on this processor */
    }
    radm_runtime_options ao = {0};
    ao.threads = threads;
    if (radm_runtime_create(&d->asset, &ao, &rt[0], &err) != RADM_OK ||
        radm_classical_create(d->F, d->n, d->albedo, threads, cl, &err) != RADM_OK)
        return radm_cli_report(cmd, &err);
    return RADM_EXIT_OK;
}

static void bench_close(radm_runtime *rt[4], radm_classical *cl)
{
    radm_classical_destroy(cl);
    for (int k = 0; k < 4; k++) radm_runtime_destroy(rt[k]);
}

/* The floor read's threads - 1 workers (the caller is thread 0), waiting at the
 * start barrier; NULL (printed) when they cannot all start. */
static floor_pool *floor_start(const char *cmd, const bench_data *d, uint32_t threads)
{
    floor_pool *p = calloc(1, sizeof *p);
    if (!p) {
        radm_cli_errorf(cmd, "out of memory");
        return NULL;
    }
    p->data = d->floor_bytes;
    p->words = d->bytes / 8;
    p->threads = threads;
    pthread_mutex_init(&p->lock, NULL);
    pthread_cond_init(&p->ready_cond, NULL);
    uint32_t started = 1;
    for (uint32_t t = 1; t < threads; t++, started++) {
        p->arg[t].p = p;
        p->arg[t].index = t;
        if (pthread_create(&p->tid[t], NULL, floor_worker, &p->arg[t]) != 0) break;
    }
    int ok = started == threads && pthread_barrier_init(&p->start, NULL, threads) == 0;
    if (ok && pthread_barrier_init(&p->done, NULL, threads) != 0) {
        pthread_barrier_destroy(&p->start);
        ok = 0;
    }
    pthread_mutex_lock(&p->lock);
    p->ready = 1;
    p->quit = !ok;
    pthread_cond_broadcast(&p->ready_cond);
    pthread_mutex_unlock(&p->lock);
    if (ok) return p;
    /* the workers that exist see quit and end */
    for (uint32_t t = 1; t < started; t++) pthread_join(p->tid[t], NULL);
    pthread_mutex_destroy(&p->lock);
    pthread_cond_destroy(&p->ready_cond);
    free(p);
    radm_cli_errorf(cmd, "could not start %u threads for the floor read", threads);
    return NULL;
}

static void floor_stop(floor_pool *p)
{
    p->quit = 1;
    pthread_barrier_wait(&p->start);
    for (uint32_t t = 1; t < p->threads; t++) pthread_join(p->tid[t], NULL);
    pthread_barrier_destroy(&p->start);
    pthread_barrier_destroy(&p->done);
    pthread_mutex_destroy(&p->lock);
    pthread_cond_destroy(&p->ready_cond);
    free(p);
}

/* The timed frames, each after a cache sweep: the runtime, the floor, the
 * float32 pass and every other kernel interleaved, then classical; the
 * medians go into run. */
static void time_frames(const bench_data *d, radm_runtime *const rt[4], radm_classical *cl, floor_pool *p, int frames,
                        bench_run *run)
{
    radm_error err;
    memset(&err, 0, sizeof err);
    double t_rt[BENCH_MAX_FRAMES], t_fl[BENCH_MAX_FRAMES], t_32[BENCH_MAX_FRAMES], t_cl[BENCH_MAX_FRAMES],
        t_k[4][BENCH_MAX_FRAMES], t_rv[BENCH_MAX_FRAMES], t_rs[BENCH_MAX_FRAMES];
    for (int f = -1; f < frames; f++) { /* frame -1 warms every path up */
        sweep_cache(d);
        double t0 = radm_monotonic_seconds();
        radm_runtime_solve(rt[0], d->direct, d->out, &err);
        const double a = radm_monotonic_seconds() - t0;
        sweep_cache(d);
        t0 = radm_monotonic_seconds();
        pthread_barrier_wait(&p->start);
        floor_read(p, 0);
        pthread_barrier_wait(&p->done);
        const double b = radm_monotonic_seconds() - t0;
        sweep_cache(d);
        t0 = radm_monotonic_seconds();
        for (int ch = 0; ch < 3; ch++) radm_classical_solve(cl, d->direct, NULL, 1, d->out); /* 3 N^2 floats */
        const double c = radm_monotonic_seconds() - t0;
        for (int k = 1; k < 4; k++) {
            if (!rt[k]) continue;
            sweep_cache(d);
            t0 = radm_monotonic_seconds();
            radm_runtime_solve(rt[k], d->direct, d->out, &err);
            if (f >= 0) t_k[k][f] = radm_monotonic_seconds() - t0;
        }
        if (d->vol) { /* the receivers' pass alone, on this frame's irradiance (untimed) */
            radm_runtime_irradiance(rt[0], d->direct, d->irr, &err);
            sweep_cache(d);
            t0 = radm_monotonic_seconds();
            radm_volume_update_with(d->vol, d->irr, d->direct, &err);
            if (f >= 0) t_rv[f] = radm_monotonic_seconds() - t0;
            sweep_cache(d);
            t0 = radm_monotonic_seconds();
            radm_volume_update_with(d->vol_sparse, d->irr, d->direct, &err);
            if (f >= 0) t_rs[f] = radm_monotonic_seconds() - t0;
        }
        if (f >= 0) {
            t_rt[f] = a;
            t_fl[f] = b;
            t_32[f] = c;
        }
    }
    for (int f = -1; f < frames; f++) {
        sweep_cache(d);
        const double t0 = radm_monotonic_seconds();
        radm_classical_solve(cl, d->direct, NULL, 3, d->out);
        if (f >= 0) t_cl[f] = radm_monotonic_seconds() - t0;
    }
    run->runtime_ms = 1e3 * median(t_rt, frames);
    run->floor_ms = 1e3 * median(t_fl, frames);
    run->float32_ms = 1e3 * median(t_32, frames);
    run->classical_ms = 1e3 * median(t_cl, frames);
    run->receivers_ms = d->vol ? 1e3 * median(t_rv, frames) : -1.0;
    run->receivers_sparse_ms = d->vol ? 1e3 * median(t_rs, frames) : -1.0;
    for (int k = 1; k < 4; k++)
        if (rt[k]) run->kernel_ms[k] = 1e3 * median(t_k[k], frames);
}

static int bench_threads(const char *cmd, const bench_data *d, uint32_t threads, int frames, bench_run *run)
{
    memset(run, 0, sizeof *run);
    run->threads = threads;
    radm_runtime *rt[4] = {NULL, NULL, NULL, NULL};
    radm_classical *cl = NULL;
    int status = bench_open(cmd, d, threads, run, rt, &cl);
    floor_pool *p = status == RADM_EXIT_OK ? floor_start(cmd, d, threads) : NULL;
    if (p) {
        time_frames(d, rt, cl, p, frames, run);
        floor_stop(p);
    } else if (status == RADM_EXIT_OK) {
        status = RADM_EXIT_RESOURCES;
    }
    bench_close(rt, cl);
    return status;
}

/* The GL runtime's frame (volume off: the same work as the CPU frame), or
 * < 0 without a context. */
static double bench_gl(const bench_data *d, int frames, char *renderer, size_t size)
{
    renderer[0] = 0;
#ifdef RADM_RENDER_HAVE_GL_CONTEXT
    radm_error err;
    radm_gl_context *ctx = NULL;
    if (radm_gl_context_create(&ctx, &err) != RADM_OK) return -1.0;
    void (*finish)(void) = NULL;
    void *fp = radm_gl_context_get_proc(NULL, "glFinish");
    memcpy(&finish, &fp, sizeof fp);
    radm_gl *gl = NULL;
    double t[BENCH_MAX_FRAMES], ms = -1.0;
    if (finish && radm_gl_create(&d->asset, radm_gl_context_get_proc, NULL, &gl, &err) == RADM_OK &&
        radm_gl_set_direct(gl, d->direct, &err) == RADM_OK) {
        snprintf(renderer, size, "%s", radm_gl_renderer(gl));
        radm_gl_volume_enable(gl, 0);
        int ok = 1;
        for (int f = -1; f < frames && ok; f++) {
            finish();
            const double t0 = radm_monotonic_seconds();
            ok = radm_gl_solve(gl, 0, NULL, &err) == RADM_OK;
            finish();
            if (f >= 0) t[f] = radm_monotonic_seconds() - t0;
        }
        if (ok) ms = 1e3 * median(t, frames);
    }
    radm_gl_destroy(gl);
    radm_gl_context_destroy(ctx);
    return ms;
#else
    (void)d;
    (void)frames;
    (void)size;
    return -1.0;
#endif
}

/* ---- the command ------------------------------------------------------------- */

static int parse_threads(const char *cmd, const char *list, uint32_t *out, uint32_t *count)
{
    *count = 0;
    for (const char *c = list; *c;) {
        char *end = NULL;
        const long v = strtol(c, &end, 10);
        if (end == c || v < 1 || v > BENCH_MAX_THREADS || *count >= 8)
            return radm_cli_usage(cmd, usage, "--threads takes up to 8 counts of 1 to %d, comma-separated, not '%s'",
                                  BENCH_MAX_THREADS, list);
        out[(*count)++] = (uint32_t)v;
        c = *end == ',' ? end + 1 : end;
        if (*end && *end != ',') return radm_cli_usage(cmd, usage, "--threads: '%s' is not a list of counts", list);
    }
    return *count ? 0 : radm_cli_usage(cmd, usage, "--threads: no count given");
}

static void print_table(const bench_run *runs, uint32_t count, const bench_data *d, double gl_ms, const char *renderer,
                        int frames)
{
    if (d->path)
        printf(
            "radm bench runtime: %s, %u patches (%u channel%s, tile %u), %zu bytes a frame reads, median of %d "
            "frames\n\n",
            d->path, d->n, d->asset.meta.channel_count, d->asset.meta.channel_count > 1 ? "s" : "",
            d->asset.meta.tile_size, d->bytes, frames);
    else
        printf(
            "radm bench runtime: %u patches (synthetic, 3 channels, tile 256, mesa rule), %zu bytes a frame reads, "
            "median of %d frames\n\n",
            d->n, d->bytes, frames);
    printf(
        "| threads | runtime ms | portable | avx2 | avx512 | classical ms (3 bounces) | float32 T ms | floor ms | "
        "vs classical | vs floor |\n| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
    for (uint32_t i = 0; i < count; i++) {
        const bench_run *r = &runs[i];
        printf("| %u | %.2f |", r->threads, r->runtime_ms);
        for (int k = 1; k < 4; k++)
            if (r->kernel_ms[k] >= 0)
                printf(" %.2f |", r->kernel_ms[k]);
            else
                printf(" - |");
        printf(" %.2f | %.2f | %.2f | %.1fx | %.2fx |\n", r->classical_ms, r->float32_ms, r->floor_ms,
               r->classical_ms / r->runtime_ms, r->runtime_ms / r->floor_ms);
    }
    if (d->vol) {
        printf("\nfine receivers' pass (%u receivers, %u weights; one thread), against the patch solve of each run:\n",
               d->asset.receiver_count, d->asset.receiver_entries);
        for (uint32_t i = 0; i < count; i++)
            printf("  %u thread%s: %.2f ms, %.2f of the solve's %.2f ms; sparse volume %.2f ms, %.2f\n",
                   runs[i].threads, runs[i].threads > 1 ? "s" : "", runs[i].receivers_ms,
                   runs[i].receivers_ms / runs[i].runtime_ms, runs[i].runtime_ms, runs[i].receivers_sparse_ms,
                   runs[i].receivers_sparse_ms / runs[i].runtime_ms);
    }
    if (gl_ms >= 0) printf("\nGL runtime (%s): %.2f ms a frame\n", renderer, gl_ms);
}

static void print_json(const bench_run *runs, uint32_t count, const bench_data *d, double gl_ms, const char *renderer,
                       int frames, const char *kernel)
{
    const bench_run *top = &runs[0];
    for (uint32_t i = 1; i < count; i++)
        if (runs[i].threads > top->threads) top = &runs[i];
    radm_json j;
    radm_json_begin(&j, stdout);
    radm_json_kuint(&j, "patches", d->n);
    if (d->path) radm_json_kstring(&j, "file", d->path);
    radm_json_kuint(&j, "frames", (uint64_t)frames);
    radm_json_kuint(&j, "bytes", d->bytes);
    radm_json_kstring(&j, "kernel", kernel);
    radm_json_kuint(&j, "threads", top->threads);
    radm_json_knumber(&j, "runtime_ms", top->runtime_ms);
    radm_json_knumber(&j, "classical_ms", top->classical_ms);
    radm_json_knumber(&j, "float32_ms", top->float32_ms);
    radm_json_knumber(&j, "bandwidth_floor_ms", top->floor_ms);
    if (gl_ms >= 0) {
        radm_json_knumber(&j, "gl_ms", gl_ms);
        radm_json_kstring(&j, "gl_renderer", renderer);
    }
    if (d->vol) {
        radm_json_kuint(&j, "receivers", d->asset.receiver_count);
        radm_json_kuint(&j, "receiver_weights", d->asset.receiver_entries);
        radm_json_knumber(&j, "receivers_ms", top->receivers_ms);
        radm_json_knumber(&j, "receivers_sparse_ms", top->receivers_sparse_ms);
    }
    radm_json_key(&j, "runs");
    radm_json_array(&j);
    for (uint32_t i = 0; i < count; i++) {
        const bench_run *r = &runs[i];
        radm_json_object(&j);
        radm_json_kuint(&j, "threads", r->threads);
        radm_json_knumber(&j, "runtime_ms", r->runtime_ms);
        radm_json_knumber(&j, "classical_ms", r->classical_ms);
        radm_json_knumber(&j, "float32_ms", r->float32_ms);
        radm_json_knumber(&j, "bandwidth_floor_ms", r->floor_ms);
        for (int k = 1; k < 4; k++) {
            char key[32];
            snprintf(key, sizeof key, "%s_ms", kernel_names[k]);
            if (r->kernel_ms[k] >= 0) radm_json_knumber(&j, key, r->kernel_ms[k]);
        }
        if (d->vol) {
            radm_json_knumber(&j, "receivers_ms", r->receivers_ms);
            radm_json_knumber(&j, "receivers_sparse_ms", r->receivers_sparse_ms);
        }
        radm_json_object_end(&j);
    }
    radm_json_array_end(&j);
    radm_json_end(&j);
}

/* The runtime's file: path (loaded into *fb), or a synthetic one of n
 * patches (into *file). */
static int bench_asset(const char *cmd, const char *path, uint32_t n, bench_data *d, uint8_t **file,
                       radm_file_bytes *fb)
{
    radm_error err;
    memset(&err, 0, sizeof err);
    if (path) {
        if (radm_file_load(path, fb, &d->asset, &err) != RADM_OK) return radm_cli_report(cmd, &err);
        d->path = path;
        d->n = d->asset.meta.patch_count;
        if (d->n > BENCH_MAX_PATCHES) {
            radm_cli_errorf(
                cmd,
                "%s: %u patches: the classical baseline's %u x %u float32 F would take %.0f GiB (at most %u patches)",
                path, d->n, d->n, d->n, (double)d->n * d->n * 4.0 / 1073741824.0, BENCH_MAX_PATCHES);
            return RADM_EXIT_RESOURCES;
        }
        return RADM_EXIT_OK;
    }
    radm_synth_options so = {.n = n,
                             .m = n,
                             .channels = 3,
                             .tile_size = 256,
                             .decoder = RADM_BC1_DECODER_MESA,
                             .feed = RADM_FEED_DIRECT,
                             .sparse = 1,
                             .seed = n};
    size_t size = 0;
    if (radm_synth_write(&so, file, &size, &err) != RADM_OK || radm_parse(*file, size, &d->asset, &err) != RADM_OK)
        return radm_cli_report(cmd, &err);
    d->n = n;
    return RADM_EXIT_OK;
}

/* The runtime's file (bench_asset), and F (rows summing to about 0.8: a
 * closed room), albedo and direct light for its N patches. */
static int bench_setup(const char *cmd, const char *path, uint32_t n_synth, bench_data *d, uint8_t **file,
                       radm_file_bytes *fb)
{
    memset(d, 0, sizeof *d);
    const int status = bench_asset(cmd, path, n_synth, d, file, fb);
    if (status != RADM_EXIT_OK) return status;
    const uint32_t n = d->n;
    float *F = malloc((size_t)n * n * sizeof(float)), *al = malloc((size_t)n * 3 * sizeof(float)),
          *dir = malloc((size_t)n * 3 * sizeof(float));
    d->out = malloc((size_t)n * 3 * sizeof(float));
    if (!F || !al || !dir || !d->out) {
        free(F);
        free(al);
        free(dir);
        radm_cli_errorf(cmd, "out of memory for the %u x %u float32 matrix of the classical baseline (%.0f MiB)", n, n,
                        (double)n * n * 4.0 / 1048576.0);
        return RADM_EXIT_RESOURCES;
    }
    uint32_t lcg = 1;
    const float scale = 1.6f / (float)n;
    for (size_t i = 0; i < (size_t)n * n; i++) {
        lcg = lcg * 1664525u + 1013904223u;
        F[i] = (float)(lcg >> 8) * (1.0f / 16777216.0f) * scale;
    }
    uint64_t rng = 3;
    for (size_t i = 0; i < (size_t)n * 3; i++) {
        dir[i] = (float)radm_synth_uniform(&rng);
        al[i] = 0.2f + 0.7f * (float)radm_synth_uniform(&rng);
    }
    d->F = F;
    d->albedo = al;
    d->direct = dir;
    if (d->asset.receiver_count) {
        radm_error err;
        memset(&err, 0, sizeof err);
        if (radm_volume_create(&d->asset, NULL, &d->vol, &err) != RADM_OK ||
            radm_volume_create_with(&d->asset, NULL, RADM_VOLUME_SPARSE, &d->vol_sparse, &err) != RADM_OK) {
            if (!err.file[0]) snprintf(err.file, sizeof err.file, "%s", path); /* the file it failed on */
            return radm_cli_report(cmd, &err);
        }
        d->irr = malloc((size_t)n * 3 * sizeof(float));
        if (!d->irr) {
            radm_cli_errorf(cmd, "out of memory");
            return RADM_EXIT_RESOURCES;
        }
    }
    return RADM_EXIT_OK;
}

static const char help[] =
    "Times the CPU runtime's frame on a synthetic .radm of N patches (the real\n"
    "layout: random BC1 blocks, a sparse part, a permutation), or on a baked\n"
    "file, against, in the same run: classical radiosity (three Jacobi bounces\n"
    "over float32 F with OpenBLAS), one pass of an uncompressed float32\n"
    "transfer (three N x N matrices, one per channel), and a plain read of as\n"
    "many bytes as the runtime's frame reads (the machine's floor for it); per\n"
    "thread count, every kernel the processor runs, and the GL runtime when a\n"
    "headless context exists.\n\n"
    "  --patches N      matrix size (default 8192; the classical F takes 4 N^2 bytes)\n"
    "  --file F.radm    time this file instead (its N patches; classical over a\n"
    "                   random F of that size, which costs what any F does)\n"
    "  --frames K       frames per measurement, the median is kept (default 9)\n"
    "  --threads LIST   thread counts, e.g. 1,2 (default: 1 and all processors)\n"
    "  --no-gl          leave out the GL runtime\n"
    "  --json           one JSON object on stdout: runtime_ms, classical_ms,\n"
    "                   float32_ms, bandwidth_floor_ms, bytes, threads (the\n"
    "                   largest count), runs[] per count, gl_ms; with a file\n"
    "                   that has fine receivers, receivers, receiver_weights\n"
    "                   receivers_ms (their pass, one thread; per run too) and\n"
    "                   receivers_sparse_ms (the same into a sparse volume)\n"
    "  --quiet          no progress\n\n"
    "exit status: 0 done, 1 the file does not load, 2 usage error, 3 out of memory\n";

typedef struct bench_args {
    long n, frames;
    const char *file;
    int json, quiet, no_gl;
    uint32_t threads[8], count;
} bench_args;

/* RADM_EXIT_OK, RADM_CLI_HELP or a usage error's status. The help is
 * `radm bench --help` (on stdout, and with exit 2 for a bare `radm bench`);
 * after `runtime` every argument is an option. */
static int parse_args(int argc, char **argv, bench_args *a)
{
    const char *cmd = "bench";
    if (argc < 2 || strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0) {
        printf("usage: %s\n\n%s", usage, help);
        return argc < 2 ? RADM_EXIT_USAGE : RADM_CLI_HELP;
    }
    if (strcmp(argv[1], "runtime") != 0)
        return radm_cli_usage(cmd, usage, "the benchmark is 'runtime', not '%s'", argv[1]);
    *a = (bench_args){.n = 8192, .frames = 9};
    const char *tlist = NULL;
    int patches_given = 0;
    const radm_cli_option options[] = {
        {"--json", .flag = &a->json},
        {"--quiet", .flag = &a->quiet},
        {"--no-gl", .flag = &a->no_gl},
        {"--patches", .integer = &a->n, .min = 16, .max = BENCH_MAX_PATCHES, .given = &patches_given},
        {"--file", .string = &a->file},
        {"--frames", .integer = &a->frames, .min = 1, .max = BENCH_MAX_FRAMES - 1},
        {"--threads", .string = &tlist},
    };
    const radm_cli_spec spec = {
        .cmd = cmd, .usage = usage, .options = options, .option_count = RADM_CLI_COUNT(options)};
    for (int i = 2; i < argc; i++) {
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) { /* radm bench runtime --help */
            printf("usage: %s\n\n%s", usage, help);
            return RADM_CLI_HELP;
        }
        const int r = radm_cli_parse_option(&spec, argc, argv, &i);
        if (r < 0) return RADM_EXIT_USAGE;
        if (r == 0) return radm_cli_usage(cmd, usage, "unknown option '%s'", argv[i]);
    }
    if (a->file && patches_given)
        return radm_cli_usage(cmd, usage, "--patches and --file: give one (a file has its N)");
    if (tlist) return parse_threads(cmd, tlist, a->threads, &a->count);
    uint32_t cpus = radm_online_processors();
    if (cpus > BENCH_MAX_THREADS) cpus = BENCH_MAX_THREADS;
    a->threads[a->count++] = 1;
    if (cpus > 1) a->threads[a->count++] = cpus;
    return RADM_EXIT_OK;
}

/* The bytes a frame reads (from a probe runtime), the kernel AUTO picks, and
 * the floor's and the sweep's buffers (freed by the caller). */
static int bench_buffers(const char *cmd, bench_data *d, const char **kernel, uint64_t **floor_bytes, uint64_t **sweep)
{
    radm_runtime *probe = NULL;
    radm_error err;
    if (radm_runtime_create(&d->asset, &(radm_runtime_options){.threads = 1}, &probe, &err) == RADM_OK) {
        d->bytes = radm_runtime_memory_bytes(probe);
        *kernel = kernel_names[radm_runtime_kernel_used(probe)];
    }
    radm_runtime_destroy(probe);
    *floor_bytes = malloc(d->bytes + 64);
    *sweep = malloc(BENCH_SWEEP);
    if (!*floor_bytes || !*sweep) {
        radm_cli_errorf(cmd, "out of memory");
        return RADM_EXIT_RESOURCES;
    }
    memset(*floor_bytes, 1, d->bytes + 64);
    memset(*sweep, 2, BENCH_SWEEP);
    d->floor_bytes = *floor_bytes;
    d->sweep = *sweep;
    return RADM_EXIT_OK;
}

static int run(int argc, char **argv)
{
    const char *cmd = "bench";
    bench_args a;
    int status = parse_args(argc, argv, &a);
    if (status != RADM_EXIT_OK) return status == RADM_CLI_HELP ? RADM_EXIT_OK : status;
    bench_data d;
    uint8_t *file = NULL;
    radm_file_bytes fb;
    memset(&fb, 0, sizeof fb);
    status = bench_setup(cmd, a.file, (uint32_t)a.n, &d, &file, &fb);
    bench_run runs[8];
    char renderer[128] = "";
    double gl_ms = -1.0;
    const char *kernel = "portable";
    uint64_t *floor_bytes = NULL, *sweep = NULL;
    if (status == RADM_EXIT_OK) status = bench_buffers(cmd, &d, &kernel, &floor_bytes, &sweep);
    for (uint32_t i = 0; status == RADM_EXIT_OK && i < a.count; i++) {
        if (!a.quiet)
            fprintf(stderr, "radm bench: %u patches, %u thread%s\n", d.n, a.threads[i], a.threads[i] > 1 ? "s" : "");
        status = bench_threads(cmd, &d, a.threads[i], (int)a.frames, &runs[i]);
    }
    if (status == RADM_EXIT_OK && !a.no_gl) gl_ms = bench_gl(&d, (int)a.frames, renderer, sizeof renderer);
    if (status == RADM_EXIT_OK) {
        if (a.json)
            print_json(runs, a.count, &d, gl_ms, renderer, (int)a.frames, kernel);
        else
            print_table(runs, a.count, &d, gl_ms, renderer, (int)a.frames);
    }
    free(floor_bytes);
    free(sweep);
    free((void *)d.F);
    free((void *)d.albedo);
    free((void *)d.direct);
    free(d.out);
    free(d.irr);
    radm_volume_destroy(d.vol);
    radm_volume_destroy(d.vol_sparse);
    free(file);
    radm_file_release(&fb);
    return status;
}

const radm_command radm_cmd_bench = {
    "bench",
    "benchmarks: `radm bench runtime` times the CPU runtime against classical radiosity and the machine's floor", run};
