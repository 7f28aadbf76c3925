/* radm validate FILE...: every problem of every file, each numbered by the
 * spec section it breaks and the byte where it is (formats/radm/SPEC.md).
 * Exit 0 only when every file is valid. .gltf/.glb files go to the glTF
 * half (gltf_cli.h), which also validates the .radm they reference. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "json.h"
#include "radm/container.h"
#ifdef RADM_HAVE_GLTF_CLI
#include "cli_scene.h"
#include "gltf_cli.h"
#endif

static const char usage[] = "radm validate [--json] [--quiet] [glTF input options] FILE...";

typedef struct sink {
    radm_json *json; /* NULL: text on stderr */
    const char *file;
    size_t problems;
    int quiet;
} sink;

static void emit(sink *s, const char *file, const char *where, const char *message, const char *id)
{
    s->problems++;
    if (s->json) {
        radm_json_object(s->json);
        radm_json_kstring(s->json, "file", file);
        radm_json_kstring(s->json, "where", where);
        radm_json_kstring(s->json, "message", message);
        if (id) radm_json_kstring(s->json, "id", id);
        radm_json_object_end(s->json);
    } else {
        fprintf(stderr, "radm validate: %s: %s: %s%s%s%s\n", file, where, message, id ? " [" : "", id ? id : "",
                id ? "]" : "");
    }
}

static void on_problem(void *user, const radm_problem *p)
{
    sink *s = user;
    char where[160];
    if (p->offset != UINT64_MAX)
        snprintf(where, sizeof where, "spec %s, %s, byte %llu", p->spec[0] ? p->spec : "-", p->where,
                 (unsigned long long)p->offset);
    else
        snprintf(where, sizeof where, "spec %s, %s", p->spec[0] ? p->spec : "-", p->where);
    emit(s, s->file, where, p->message, p->name);
}

#ifdef RADM_HAVE_GLTF_CLI
static void on_gltf_problem(void *user, const char *file, const char *where, const char *message)
{
    emit(user, file, where, message, NULL);
}
#endif

static void validate_one(sink *s, const char *path)
{
    s->file = path;
    size_t before = s->problems;
    if (radm_cli_has_ext(path, ".gltf") || radm_cli_has_ext(path, ".glb")) {
#ifdef RADM_HAVE_GLTF_CLI
        radm_validate_gltf(path, on_gltf_problem, s);
#else
        emit(s, path, "file", "glTF support not built into this radm", NULL);
#endif
        if (s->problems == before && !s->json && !s->quiet) printf("%s: valid\n", path);
        return;
    }
    radm_file_bytes fb;
    radm_error err = {0};
    if (radm_file_map(path, &fb, &err) != RADM_OK) {
        emit(s, path, "file", err.message[0] ? err.message : radm_result_string(err.code), "io");
        return;
    }
    radm_validate(fb.data, fb.size, on_problem, s);
    radm_file_release(&fb);
    if (s->problems == before && !s->json && !s->quiet) printf("%s: valid\n", path);
}

static int run(int argc, char **argv)
{
    int json = 0, quiet = 0, files = 0;
    radm_cli_input input = {0};
    /* the FILE operands, in order (after "--" everything is one) */
    char **file = calloc((size_t)argc, sizeof *file);
    if (!file) return radm_cli_errorf("validate", "out of memory"), RADM_EXIT_RESOURCES;
    int status = RADM_EXIT_OK;
    for (int i = 1; i < argc && status == RADM_EXIT_OK; i++) {
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            printf(
                "usage: %s\n\n"
                "Checks .radm files against formats/radm/SPEC.md (every rule: sizes, checksums,\n"
                "reserved fields, padding, finite floats, sorted patches, the permutation, tiles,\n"
                "the sparse part) and .gltf/.glb files with the .radm they reference. Every\n"
                "problem is listed, each with the spec section and byte offset it concerns.\n\n"
                "  --json    one JSON object on stdout: {\"valid\", \"problems\": [{file, where, message, id}]}\n"
                "  --quiet   no \"FILE: valid\" lines\n"
                "glTF input (docs/CLI.md, \"Limits on glTF input\"):\n%s\n"
                "exit status: 0 all valid, 1 a problem was found, 2 usage error\n",
                usage, radm_cli_input_help);
            free(file);
            return RADM_EXIT_OK;
        }
        const int r = radm_cli_input_option(&input, argc, argv, &i);
        if (r < 0)
            status = radm_cli_usage("validate", usage, "%s", radm_cli_option_error());
        else if (r > 0)
            continue;
        else if (strcmp(argv[i], "--json") == 0)
            json = 1;
        else if (strcmp(argv[i], "--quiet") == 0)
            quiet = 1;
        else if (strcmp(argv[i], "--") == 0)
            while (++i < argc) file[files++] = argv[i];
        else if (argv[i][0] == '-' && argv[i][1] != '\0')
            status = radm_cli_usage("validate", usage, "unknown option '%s'", argv[i]);
        else
            file[files++] = argv[i];
    }
    if (status == RADM_EXIT_OK && files == 0) status = radm_cli_usage("validate", usage, "no FILE given");
#ifdef RADM_HAVE_GLTF_CLI
    if (status == RADM_EXIT_OK) status = radm_cli_apply_input("validate", &input);
#endif
    if (status != RADM_EXIT_OK) {
        free(file);
        return status;
    }
    radm_json j;
    sink s = {NULL, NULL, 0, quiet};
    if (json) {
        radm_json_begin(&j, stdout);
        radm_json_key(&j, "problems");
        radm_json_array(&j);
        s.json = &j;
    }
    for (int k = 0; k < files; k++) validate_one(&s, file[k]);
    free(file);
    if (json) {
        radm_json_array_end(&j);
        radm_json_kbool(&j, "valid", s.problems == 0);
        radm_json_kuint(&j, "files", (uint64_t)files);
        radm_json_kuint(&j, "problem_count", s.problems);
        radm_json_end(&j);
    }
    return s.problems ? RADM_EXIT_REJECTED : RADM_EXIT_OK;
}

const radm_command radm_cmd_validate = {"validate",
                                        "check .radm/.gltf/.glb files against the spec, listing every problem", run};
