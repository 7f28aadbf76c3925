/* test_container_reference: the reference decoder written from SPEC.md alone
 * (formats/radm/reference/radm_ref.py, Python standard library only) decodes
 * every entry of real files; each must equal radm_decode_entry. */
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "radm/container.h"

/* Runs the reference's COMMAND on path into out, and parses path with the
 * library (fb then holds its bytes; NULL when it cannot be read). */
static radm_asset *run_both(const char *command, const char *path, const char *out, radm_file_bytes *fb)
{
    char cmd[12288];
    snprintf(cmd, sizeof cmd, "\"%s\" \"%s\" %s \"%s\" > \"%s\"", RADM_PYTHON, RADM_REFERENCE, command, path, out);
    CHECK_EQ_INT(system(cmd), 0);
    radm_error err = {0};
    CHECK_EQ_INT(radm_file_read(path, fb, &err), RADM_OK);
    radm_asset *a = calloc(1, sizeof *a);
    CHECK(a != NULL);
    if (a) CHECK_EQ_INT(radm_parse(fb->data, fb->size, a, &err), RADM_OK);
    return a;
}

static void compare_path(const char *path, const char *name)
{
    char out[4096];
    snprintf(out, sizeof out, "ref-%s.txt", name);
    radm_file_bytes fb;
    radm_asset *a = run_both("dump", path, out, &fb);
    if (!a) return;
    FILE *f = fopen(out, "r");
    CHECK(f != NULL);
    if (!f) return;
    const radm_meta *m = &a->meta;
    uint64_t want = (uint64_t)m->matrix_size * m->matrix_size * m->channel_count, seen = 0, exact = 0;
    double max_rel = 0;
    unsigned r, c, ch, pr, pc;
    double v;
    while (fscanf(f, "%u %u %u %u %u %lg", &r, &c, &ch, &pr, &pc, &v) == 6) {
        CHECK(r < m->matrix_size && c < m->matrix_size && ch < m->channel_count);
        if (!(r < m->matrix_size && c < m->matrix_size && ch < m->channel_count)) break;
        /* The reference prints patch order too: perm must agree. */
        CHECK(pr == a->perm[r] && pc == a->perm[c]);
        double lib = radm_decode_entry(a, r, c, ch);
        if (lib == v) exact++;
        double scale = fabs(lib) > fabs(v) ? fabs(lib) : fabs(v);
        double rel = scale > 0 ? fabs(lib - v) / scale : 0;
        if (rel > max_rel) max_rel = rel;
        CHECK_MSG(rel <= 1e-6, "%s: entry (%u, %u, %u): library %.9g, reference %.9g", name, r, c, ch, lib, v);
        seen++;
    }
    fclose(f);
    CHECK_EQ_INT(seen, want);
    fprintf(stderr, "%s: %llu entries, %llu bit-identical, max relative difference %.3g\n", name,
            (unsigned long long)seen, (unsigned long long)exact, max_rel);
    free(a);
    radm_file_release(&fb);
}

static void compare_file(const char *name)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/radm/%s", RADM_TEST_DATA, name);
    compare_path(path, name);
}

static void test_reference_agrees(void)
{
    compare_file("worked_example.radm");
    compare_file("valid_grey.radm");
    compare_file("valid_rgb.radm");
    compare_file("valid_unknown_optional.radm");
    compare_file("valid_receivers.radm");
}

/* The fine receivers (SPEC 11a) of valid_receivers.radm as the reference
 * reads them: every entry's receiver, slot, cell, direction, patch and
 * weight equal to the library's arrays, none missing or extra. */
static void test_reference_receivers(void)
{
    char path[4096], out[] = "ref-receivers.txt";
    snprintf(path, sizeof path, "%s/radm/valid_receivers.radm", RADM_TEST_DATA);
    radm_file_bytes fb;
    radm_asset *a = run_both("receivers", path, out, &fb);
    if (!a) return;
    FILE *f = fopen(out, "r");
    CHECK(f != NULL);
    unsigned subdiv = 0, rays = 0;
    CHECK(f && fscanf(f, "subdiv %u rays %u", &subdiv, &rays) == 2);
    CHECK_EQ_INT(subdiv, a->receiver_subdiv);
    CHECK_EQ_INT(rays, a->receiver_rays);
    CHECK(a->receiver_count == 5 && a->receiver_entries == 9);
    uint64_t rslot[5];
    uint32_t rfirst[6], rpatch[9];
    float rweight[9];
    if (a->receiver_count == 5 && a->receiver_entries == 9) radm_decode_receivers(a, rslot, rfirst, rpatch, rweight);
    const uint64_t X = (uint64_t)a->meta.grid_dims[0] * subdiv, Y = (uint64_t)a->meta.grid_dims[1] * subdiv;
    unsigned r, ci, cj, ck, dir, patch;
    unsigned long long slot;
    double w;
    uint32_t k = 0;
    while (f && fscanf(f, "%u %llu %u %u %u %u %u %lg", &r, &slot, &ci, &cj, &ck, &dir, &patch, &w) == 8) {
        CHECK(r < a->receiver_count && k < a->receiver_entries);
        if (!(r < a->receiver_count && k < a->receiver_entries)) break;
        CHECK(k >= rfirst[r] && k < rfirst[r + 1]);
        CHECK(slot == rslot[r]);
        CHECK(slot == ((ci + X * (cj + Y * (uint64_t)ck)) * 6 + dir));
        CHECK_EQ_INT(patch, rpatch[k]);
        CHECK((float)w == rweight[k]);
        k++;
    }
    CHECK_EQ_INT(k, a->receiver_entries);
    if (f) fclose(f);
    free(a);
    radm_file_release(&fb);
}

/* A file `radm bake` wrote (RADM_REFERENCE_TEST_FILE, set by ctest from the
 * small Cornell fixture): the spec must describe what the real writer makes. */
static void test_reference_agrees_on_baked(void)
{
    const char *path = getenv("RADM_REFERENCE_TEST_FILE");
    if (!REQUIRE(path && *path, "RADM_REFERENCE_TEST_FILE (a baked .radm)",
                 "run through ctest, which sets it to the baked Cornell fixture"))
        return;
    compare_path(path, "baked.radm");
}

RADM_TESTS(test_reference_agrees, test_reference_receivers, test_reference_agrees_on_baked)
