/* A program outside the project that uses the installed libraries: it must
 * compile against include/radm/ and link the container library and the CPU
 * runtime from the prefix, with nothing but what pkg-config or the CMake
 * package gives (the libraries bring their own libm and libpthread). */
#include <stdio.h>
#include <string.h>

#include <radm/result.h>
#include <radm/runtime.h>
#include <radm/version.h>

int main(void)
{
    const char *s = radm_result_string(RADM_ERROR_TRUNCATED);
    radm_error err = {0};
    radm_error_set(&err, RADM_ERROR_MALFORMED, "x.radm", "header", 12, "field %d", 3);
    char line[512];
    radm_error_format(&err, line, sizeof line);
    /* the runtime refuses what is not a parsed asset */
    radm_runtime *rt = NULL;
    radm_asset none;
    memset(&none, 0, sizeof none);
    radm_error rerr = {0};
    radm_result rr = radm_runtime_create(&none, NULL, &rt, &rerr);
    printf("radm %s (headers %s) | %s | %s | runtime on an empty asset: %s\n", radm_version(), RADM_VERSION_STRING, s,
           line, radm_result_string(rr));
    return strcmp(s, "truncated data") == 0 && err.code == RADM_ERROR_MALFORMED &&
                   radm_version_number() == RADM_VERSION_NUMBER && rr != RADM_OK && rt == NULL
               ? 0
               : 1;
}
