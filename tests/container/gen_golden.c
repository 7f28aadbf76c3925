/* gen_golden: writes the golden files of tests/data/radm/ (usage:
 * radm_container_gen_golden OUTDIR). Regenerate after a deliberate format
 * change and commit the bytes; test_container_golden checks them. */
#include <stdio.h>
#include <stdlib.h>

#include "golden.h"

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: radm_container_gen_golden OUTDIR\n");
        return 2;
    }
    for (size_t i = 0; i < golden_count(); i++) {
        const golden_file *g = golden_info(i);
        uint8_t *bytes = NULL;
        size_t size = 0;
        if (golden_build(i, &bytes, &size) != 0) {
            fprintf(stderr, "cannot build %s\n", g->name);
            return 1;
        }
        char path[4096];
        snprintf(path, sizeof path, "%s/%s", argv[1], g->name);
        radm_error err = {0};
        if (radm_write_file_atomic(path, bytes, size, &err) != RADM_OK) {
            char line[1024];
            fprintf(stderr, "%s\n", radm_error_format(&err, line, sizeof line));
            free(bytes);
            return 1;
        }
        printf("%-30s %6zu bytes  %s\n", g->name, size, g->what);
        free(bytes);
    }
    return 0;
}
