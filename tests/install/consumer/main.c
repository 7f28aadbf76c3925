/* A program outside the project that uses the installed libradm: it must
 * compile against include/radm/result.h and link libradm from the prefix. */
#include <stdio.h>
#include <string.h>

#include <radm/result.h>

int main(void)
{
    const char *s = radm_result_string(RADM_ERROR_TRUNCATED);
    radm_error err = {0};
    radm_error_set(&err, RADM_ERROR_MALFORMED, "x.radm", "header", 12, "field %d", 3);
    char line[512];
    radm_error_format(&err, line, sizeof line);
    printf("%s | %s\n", s, line);
    return strcmp(s, "truncated data") == 0 && err.code == RADM_ERROR_MALFORMED ? 0 : 1;
}
