/* test_container_golden: the committed bytes of tests/data/radm/ equal a
 * fresh build by the generator, and each file gets the verdict it is there
 * for (valid ones parse; each damaged one is refused with the problem id it
 * plants reported first). */
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "golden.h"
#include "radm/container.h"

typedef struct first_problem {
    size_t count;
    radm_problem_id first;
    uint64_t offset;
    char where[64];
} first_problem;

static void keep_first(void *user, const radm_problem *p)
{
    first_problem *f = user;
    if (f->count++ == 0) {
        f->first = p->id;
        f->offset = p->offset;
        snprintf(f->where, sizeof f->where, "%s", p->where);
    }
}

static void test_golden_files(void)
{
    for (size_t i = 0; i < golden_count(); i++) {
        const golden_file *g = golden_info(i);
        uint8_t *built = NULL;
        size_t built_size = 0;
        CHECK_MSG(golden_build(i, &built, &built_size) == 0, "%s: cannot build", g->name);
        char path[4096];
        snprintf(path, sizeof path, "%s/radm/%s", RADM_TEST_DATA, g->name);
        radm_file_bytes fb;
        radm_error err = {0};
        CHECK_MSG(radm_file_read(path, &fb, &err) == RADM_OK, "%s: %s", g->name, err.message);
        CHECK_MSG(fb.size == built_size && memcmp(fb.data, built, built_size) == 0,
                  "%s: committed bytes differ from the generator (regenerate with radm_container_gen_golden)", g->name);
        first_problem f = {0};
        size_t n = radm_validate(fb.data, fb.size, keep_first, &f);
        radm_asset *a = calloc(1, sizeof *a);
        memset(&err, 0, sizeof err);
        radm_result r = radm_parse(fb.data, fb.size, a, &err);
        if (g->valid) {
            CHECK_MSG(n == 0, "%s: %zu problems, first %s at %s byte %llu", g->name, n, radm_problem_name(f.first),
                      f.where, (unsigned long long)f.offset);
            CHECK_MSG(r == RADM_OK, "%s: parse says %s", g->name, err.message);
        } else {
            CHECK_MSG(n >= 1 && f.first == g->first, "%s: first problem %s, expected %s", g->name,
                      radm_problem_name(f.first), radm_problem_name(g->first));
            CHECK_MSG(r != RADM_OK, "%s: accepted by radm_parse", g->name);
            CHECK_MSG(err.where[0] != '\0' && err.message[0] != '\0', "%s: error names no place", g->name);
        }
        free(a);
        radm_file_release(&fb);
        free(built);
    }
}

static void test_unknown_sections(void)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/radm/valid_unknown_optional.radm", RADM_TEST_DATA);
    radm_file_bytes fb;
    radm_error err = {0};
    CHECK_EQ_INT(radm_file_map(path, &fb, &err), RADM_OK);
    radm_asset a;
    CHECK_EQ_INT(radm_parse(fb.data, fb.size, &a, &err), RADM_OK);
    const radm_section_info *x = radm_find_section(&a, RADM_FOURCC('X', 'T', 'R', 'A'));
    CHECK(x != NULL && x->size == 16);
    CHECK_EQ_INT(a.meta.patch_count, 40);
    radm_file_release(&fb);
    snprintf(path, sizeof path, "%s/radm/unknown_required.radm", RADM_TEST_DATA);
    CHECK_EQ_INT(radm_file_map(path, &fb, &err), RADM_OK);
    memset(&err, 0, sizeof err);
    CHECK_EQ_INT(radm_parse(fb.data, fb.size, &a, &err), RADM_ERROR_UNSUPPORTED);
    CHECK(strstr(err.message, "XTRA") != NULL);
    radm_file_release(&fb);
}

RADM_TESTS(test_golden_files, test_unknown_sections)
