/* synth_write OUT.radm N M: a synthetic .radm of N patches, M of them in the
 * matrix (radm_synth.h), for the command-line tests that need a file of a
 * given size (bench_cli.cmake: a file over `radm bench runtime`'s limit). */
#include <stdio.h>
#include <stdlib.h>

#include "radm_synth.h"

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: synth_write OUT.radm N M\n");
        return 2;
    }
    const unsigned long n = strtoul(argv[2], NULL, 10), m = strtoul(argv[3], NULL, 10);
    if (n == 0 || m == 0 || m > n || n > 1u << 24) {
        fprintf(stderr, "synth_write: need 0 < M <= N <= 2^24\n");
        return 2;
    }
    radm_synth_options o = {.n = (uint32_t)n,
                            .m = (uint32_t)m,
                            .channels = 3,
                            .tile_size = 64,
                            .decoder = RADM_BC1_DECODER_MESA,
                            .feed = RADM_FEED_DIRECT,
                            .seed = n};
    uint8_t *bytes = NULL;
    size_t size = 0;
    radm_error err;
    if (radm_synth_write(&o, &bytes, &size, &err) != RADM_OK) {
        fprintf(stderr, "synth_write: %s\n", err.message);
        return 1;
    }
    FILE *f = fopen(argv[1], "wb");
    int ok = f && fwrite(bytes, 1, size, f) == size;
    if (f && fclose(f) != 0) ok = 0;
    free(bytes);
    if (!ok) fprintf(stderr, "synth_write: %s: cannot write\n", argv[1]);
    return ok ? 0 : 1;
}
