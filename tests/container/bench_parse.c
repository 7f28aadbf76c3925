/* bench_parse: parse and validate time of a .radm with a large DENS payload
 * (usage: radm_container_bench_parse [MiB], default 64). Prints MiB/s; the
 * cost is the CRC-32 and the per-record checks, linear in the file. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "radm/container.h"
#include "synth.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    size_t mib = argc > 1 ? (size_t)atoi(argv[1]) : 64;
    synth s;
    synth_params p = {3, 40, 0, 3, 4, 1, 0, 0, 0, 0, 0};
    if (synth_make(&s, &p) != 0) return 1;
    /* A big unknown optional section stands in for a big DENS: same CRC work. */
    size_t extra_size = mib << 20;
    uint8_t *extra = malloc(extra_size);
    if (!extra) return 3;
    for (size_t i = 0; i < extra_size; i++) extra[i] = (uint8_t)(i * 2654435761u >> 13);
    radm_extra_section e = {RADM_FOURCC('B', 'I', 'G', '0'), 0, extra, extra_size};
    s.desc.extra_count = 1;
    s.desc.extras = &e;
    uint8_t *bytes = NULL;
    size_t size = 0;
    radm_error err = {0};
    if (radm_write_memory(&s.desc, &bytes, &size, &err) != RADM_OK) return 1;
    radm_asset *a = calloc(1, sizeof *a);
    double t0 = now();
    radm_result r = radm_parse(bytes, size, a, &err);
    double t1 = now();
    size_t n = radm_validate(bytes, size, NULL, NULL);
    double t2 = now();
    printf("%zu bytes: radm_parse %.1f ms (%.0f MiB/s, result %d), radm_validate %.1f ms (%zu problems)\n", size,
           (t1 - t0) * 1e3, (double)size / (1 << 20) / (t1 - t0), r, (t2 - t1) * 1e3, n);
    free(a);
    free(bytes);
    free(extra);
    synth_free(&s);
    return r == RADM_OK ? 0 : 1;
}
