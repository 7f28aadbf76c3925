#include "cli.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

void radm_cli_warning(void *user, const char *path, const char *message)
{
    (void)user;
    fprintf(stderr, "radm: warning: %s: %s\n", path, message);
}

void radm_cli_errorf(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "radm %s: ", cmd);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
}

int radm_cli_exit_status(radm_result code)
{
    switch (code) {
    case RADM_OK: return RADM_EXIT_OK;
    case RADM_ERROR_INVALID_ARGUMENT: return RADM_EXIT_USAGE;
    case RADM_ERROR_OUT_OF_MEMORY:
    case RADM_ERROR_TOO_LARGE: return RADM_EXIT_RESOURCES;
    default: return RADM_EXIT_REJECTED;
    }
}

int radm_cli_report(const char *cmd, const radm_error *err)
{
    char line[1024];
    radm_error_format(err, line, sizeof line);
    fprintf(stderr, "radm %s: %s\n", cmd, line);
    int status = radm_cli_exit_status(err->code);
    return status == RADM_EXIT_USAGE ? RADM_EXIT_REJECTED : status;
}

int radm_cli_usage(const char *cmd, const char *usage, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "radm %s: ", cmd);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    fprintf(stderr, "usage: %s\n(see radm %s --help)\n", usage, cmd);
    return RADM_EXIT_USAGE;
}

int radm_cli_flag(char **argv, int *i, const char *name) { return strcmp(argv[*i], name) == 0; }

/* Why the last option failed to parse, for the usage error its caller
 * prints (the low-level readers know no command). */
static char option_error[256];

const char *radm_cli_option_error(void) { return option_error; }

/* Matches "--name" (value in the next argument) or "--name=value". */
static int take_value(int argc, char **argv, int *i, const char *name, const char **value)
{
    size_t n = strlen(name);
    const char *arg = argv[*i];
    if (strncmp(arg, name, n) != 0) return 0;
    if (arg[n] == '=') {
        *value = arg + n + 1;
        return 1;
    }
    if (arg[n] != '\0') return 0;
    if (*i + 1 >= argc) {
        snprintf(option_error, sizeof option_error, "option %s needs a value", name);
        return -1;
    }
    *value = argv[++*i];
    return 1;
}

int radm_cli_string(int argc, char **argv, int *i, const char *name, const char **out)
{
    return take_value(argc, argv, i, name, out);
}

int radm_cli_int(int argc, char **argv, int *i, const char *name, long min, long max, long *out)
{
    const char *v = NULL;
    int r = take_value(argc, argv, i, name, &v);
    if (r <= 0) return r;
    char *end = NULL;
    errno = 0;
    long x = strtol(v, &end, 10);
    if (errno || end == v || *end != '\0' || x < min || x > max) {
        snprintf(option_error, sizeof option_error, "option %s wants an integer in %ld..%ld, got '%.64s'", name, min,
                 max, v);
        return -1;
    }
    *out = x;
    return 1;
}

int radm_cli_double(int argc, char **argv, int *i, const char *name, double min, double max, double *out)
{
    const char *v = NULL;
    int r = take_value(argc, argv, i, name, &v);
    if (r <= 0) return r;
    char *end = NULL;
    errno = 0;
    double x = strtod(v, &end);
    if (errno || end == v || *end != '\0' || !isfinite(x) || x < min || x > max) {
        snprintf(option_error, sizeof option_error, "option %s wants a number in %g..%g, got '%.64s'", name, min, max,
                 v);
        return -1;
    }
    *out = x;
    return 1;
}

const char radm_cli_input_help[] =
    "  --asset-root DIR        the folder the glTF's buffer, image and .radm URIs must stay in\n"
    "                          (default: the glTF's own folder)\n"
    "  --max-json-depth N      JSON nesting (default 256, at most 4096)\n"
    "  --max-nodes N           nodes (default 1048576, at most 2^24)\n"
    "  --max-primitives N      primitives drawn (default 524288, at most 2^24)\n"
    "  --max-image-texels N    texels of one image (default 2^26, at most 2^30)\n"
    "  --max-texels N          texels of the textures the materials use (default 2^27, at most 2^32)\n";

/* The maxima are radm_gltf_limits.h's (the lean radm does not include it;
 * cli_scene.c checks they agree). */
int radm_cli_input_option(radm_cli_input *in, int argc, char **argv, int *i)
{
    const radm_cli_option rows[] = {
        {"--asset-root", .string = &in->root, .given = &in->given},
        {"--max-json-depth", .integer = &in->json_depth, .min = 1, .max = 4096, .given = &in->given},
        {"--max-nodes", .integer = &in->nodes, .min = 1, .max = 1L << 24, .given = &in->given},
        {"--max-primitives", .integer = &in->primitives, .min = 1, .max = 1L << 24, .given = &in->given},
        {"--max-image-texels", .integer = &in->image_texels, .min = 1, .max = 1L << 30, .given = &in->given},
        {"--max-texels", .integer = &in->texels, .min = 1, .max = (double)(1LL << 32), .given = &in->given},
    };
    const radm_cli_spec spec = {.options = rows, .option_count = RADM_CLI_COUNT(rows)};
    return radm_cli_parse_option(&spec, argc, argv, i);
}

int radm_cli_parse_option(const radm_cli_spec *spec, int argc, char **argv, int *i)
{
    for (size_t k = 0; k < spec->option_count; k++) {
        const radm_cli_option *o = &spec->options[k];
        int r;
        if (o->flag)
            r = radm_cli_flag(argv, i, o->name);
        else if (o->string)
            r = radm_cli_string(argc, argv, i, o->name, o->string);
        else if (o->integer)
            r = radm_cli_int(argc, argv, i, o->name, (long)o->min, (long)o->max, o->integer);
        else
            r = radm_cli_double(argc, argv, i, o->name, o->min, o->max, o->number);
        if (r == 0) continue;
        if (r < 0) {
            if (spec->cmd) radm_cli_usage(spec->cmd, spec->usage, "%s", o->bad ? o->bad : option_error);
            return -1;
        }
        if (o->flag) *o->flag = 1;
        if (o->given) *o->given = 1;
        return 1;
    }
    const int r = spec->input ? radm_cli_input_option(spec->input, argc, argv, i) : 0;
    if (r < 0 && spec->cmd) radm_cli_usage(spec->cmd, spec->usage, "%s", option_error);
    return r;
}

int radm_cli_parse(const radm_cli_spec *spec, int argc, char **argv)
{
    for (int i = 1; i < argc; i++) {
        const char *arg = argv[i];
        if (spec->help && (strcmp(arg, "--help") == 0 || strcmp(arg, "-h") == 0)) {
            printf("usage: %s\n\n%s", spec->usage, spec->help);
            if (spec->input) printf("\nglTF input (docs/CLI.md, \"Limits on glTF input\"):\n%s", radm_cli_input_help);
            return RADM_CLI_HELP;
        }
        int r = radm_cli_parse_option(spec, argc, argv, &i);
        if (r == 0 && spec->other) r = spec->other(spec->user, argc, argv, &i);
        if (r < 0) return RADM_EXIT_USAGE;
        if (r > 0) continue;
        if (arg[0] == '-' && arg[1] != '\0') return radm_cli_usage(spec->cmd, spec->usage, "unknown option '%s'", arg);
        if (!spec->operand) return radm_cli_usage(spec->cmd, spec->usage, "unexpected argument '%s'", arg);
        if (*spec->operand) return radm_cli_usage(spec->cmd, spec->usage, "one %s only", spec->operand_name);
        *spec->operand = arg;
    }
    if (spec->operand && !*spec->operand)
        return radm_cli_usage(spec->cmd, spec->usage, "no %s given", spec->operand_name);
    return RADM_EXIT_OK;
}

int radm_cli_has_ext(const char *path, const char *ext)
{
    size_t n = strlen(path), m = strlen(ext);
    return n >= m && strcasecmp(path + n - m, ext) == 0;
}

int radm_cli_make_dirs(const char *path)
{
    char buf[4096];
    size_t n = strlen(path);
    if (n == 0 || n >= sizeof buf) {
        errno = ENAMETOOLONG;
        return -1;
    }
    memcpy(buf, path, n + 1);
    for (size_t i = 1; i <= n; i++) {
        if (buf[i] != '/' && buf[i] != 0) continue;
        char c = buf[i];
        buf[i] = 0;
        if (mkdir(buf, 0777) != 0 && errno != EEXIST) return -1;
        buf[i] = c;
    }
    struct stat st;
    if (stat(path, &st) != 0) return -1;
    if (!S_ISDIR(st.st_mode)) {
        errno = ENOTDIR;
        return -1;
    }
    return 0;
}

int radm_cli_make_parent_dirs(const char *file_path)
{
    const char *slash = strrchr(file_path, '/');
    if (!slash || slash == file_path) return 0;
    char buf[4096];
    size_t n = (size_t)(slash - file_path);
    if (n >= sizeof buf) {
        errno = ENAMETOOLONG;
        return -1;
    }
    memcpy(buf, file_path, n);
    buf[n] = 0;
    return radm_cli_make_dirs(buf);
}

int radm_cli_self_dir(char *buf, size_t size)
{
    if (size < 2) return 0;
    const ssize_t len = readlink("/proc/self/exe", buf, size - 1);
    if (len <= 0) return 0;
    buf[len] = '\0';
    char *slash = strrchr(buf, '/');
    if (!slash) return 0;
    slash[1] = '\0';
    return 1;
}

int radm_cli_exec_helper(const char *cmd, const char *name, int argc, char **argv, const char *fix)
{
    char self[4096];
    if (!radm_cli_self_dir(self, sizeof self)) {
        radm_cli_errorf(cmd, "needs %s, but cannot find this executable (%s)", name, strerror(errno));
        return RADM_EXIT_REJECTED;
    }
    char **args = calloc((size_t)argc + 2, sizeof *args);
    if (!args) {
        radm_cli_errorf(cmd, "out of memory");
        return RADM_EXIT_REJECTED;
    }
    for (int i = 0; i < argc; i++) args[i + 1] = argv[i];
    /* beside this executable (the build tree; radm-full and radm-mpi side by
     * side in libexec/radm/), then the installed bin/radm -> libexec/radm/NAME */
    static const char *const places[] = {"", "../libexec/radm/"};
    char path[2][4096 + 64];
    int err[2] = {0, 0};
    for (int k = 0; k < 2; k++) {
        snprintf(path[k], sizeof path[k], "%s%s%s", self, places[k], name);
        args[0] = path[k];
        execv(path[k], args);
        err[k] = errno;
    }
    radm_cli_errorf(cmd, "needs %s (%s: %s; %s: %s); %s", name, path[0], strerror(err[0]), path[1], strerror(err[1]),
                    fix);
    free(args);
    return RADM_EXIT_REJECTED;
}
