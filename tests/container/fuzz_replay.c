/* fuzz_replay: runs the libFuzzer entry point of formats/radm/fuzz/ on every
 * file of the given folders (the seeds, the saved crash inputs, the golden
 * files), so ctest in the normal build replays them, under ASan in CI. */
#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "radm/container.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int main(int argc, char **argv)
{
    size_t files = 0;
    for (int i = 1; i < argc; i++) {
        DIR *d = opendir(argv[i]);
        if (!d) continue; /* a folder with no saved inputs yet */
        for (struct dirent *e; (e = readdir(d));) {
            if (e->d_name[0] == '.') continue;
            char path[4096];
            snprintf(path, sizeof path, "%s/%s", argv[i], e->d_name);
            radm_file_bytes fb;
            radm_error err = {0};
            if (radm_file_read(path, &fb, &err) != RADM_OK) continue; /* e.g. a folder */
            LLVMFuzzerTestOneInput(fb.data, fb.size);
            radm_file_release(&fb);
            files++;
        }
        closedir(d);
    }
    printf("replayed %zu inputs\n", files);
    return files > 0 ? 0 : 1;
}
