/* cli.h: what every `radm` subcommand shares: exit codes, messages that name
 * the file and the place, option parsing helpers, progress and JSON output. */
#ifndef RADM_CLI_H
#define RADM_CLI_H

#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include "radm/result.h"
#include "radm_common.h" /* radm_monotonic_seconds */

/* Exit statuses (docs/CLI.md). */
enum {
    RADM_EXIT_OK = 0,
    RADM_EXIT_REJECTED = 1, /* input malformed, inconsistent or unhandled */
    RADM_EXIT_USAGE = 2,
    RADM_EXIT_RESOURCES = 3 /* refused for memory or disk, with the numbers */
};

typedef struct radm_command {
    const char *name;
    const char *summary;               /* one line for `radm --help` */
    int (*run)(int argc, char **argv); /* argv[0] is the subcommand name */
} radm_command;

/* The glTF importer's warning callback (radm_scene_load_options.warning):
 * "radm: warning: PATH: MESSAGE" on stderr. */
void radm_cli_warning(void *user, const char *path, const char *message);

/* "radm NAME: message\n" on stderr. */
void radm_cli_errorf(const char *cmd, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
/* Prints err as one line ("radm CMD: FILE: WHERE (byte N): message") and
 * returns the exit status its code calls for (1, or 3 for resources). */
int radm_cli_report(const char *cmd, const radm_error *err);
/* The exit status for a result code: 0, 1, 2 (invalid argument) or 3. */
int radm_cli_exit_status(radm_result code);

/* Usage error: prints "radm CMD: message" and "usage: ..." and returns 2. */
int radm_cli_usage(const char *cmd, const char *usage, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* Option helpers. Each returns 1 when argv[*i] is the option (advancing *i
 * past its value), 0 when it is not, -1 on a missing or bad value (after
 * printing a usage message). Values may be given as "--opt V" or "--opt=V". */
int radm_cli_flag(char **argv, int *i, const char *name);
int radm_cli_string(int argc, char **argv, int *i, const char *name, const char **out);
int radm_cli_int(int argc, char **argv, int *i, const char *name, long min, long max, long *out);
int radm_cli_double(int argc, char **argv, int *i, const char *name, double min, double max, double *out);

/* Option tables: the same helpers driven by one row per option, so that a
 * command lists its options once instead of one parsing call each. A row
 * names the option and where its value goes: exactly one of flag, string,
 * integer and number is set (the compiler then checks the variable's type).
 * Written with designated fields:
 *   {"--width", .integer = &width, .min = 1, .max = 16384},
 *   {"--camera", .integer = &camera, .min = 0, .max = 1 << 20, .given = &camera_given},
 * A value is stored only when it is good, so a variable keeps its default
 * until the option is given. */
typedef struct radm_cli_option {
    const char *name;    /* "--width", "-o" */
    int *flag;           /* takes no value; set to 1 */
    const char **string; /* the value as given (radm_cli_string) */
    long *integer;       /* a whole number in min..max (radm_cli_int) */
    double *number;      /* a finite number in min..max (radm_cli_double) */
    double min, max;     /* integer and number ranges, both ends included */
    int *given;          /* when not NULL: set to 1 once the option is read */
    const char *bad;     /* when not NULL: a usage error with this message follows a missing or bad value */
} radm_cli_option;

#define RADM_CLI_COUNT(table) (sizeof(table) / sizeof((table)[0]))

/* The glTF input policy every command that reads glTF takes (docs/CLI.md,
 * "Limits on glTF input"): --asset-root DIR, --max-json-depth N,
 * --max-nodes N, --max-primitives N, --max-image-texels N, --max-texels N.
 * 0 / NULL: the default. Applied with radm_cli_apply_input (cli_scene.h). */
typedef struct radm_cli_input {
    const char *root;
    long json_depth, nodes, primitives, image_texels, texels;
    int given; /* one of them was given */
} radm_cli_input;

/* The lines --help prints for them. */
extern const char radm_cli_input_help[];

/* argv[*i] against the input options, in radm_cli_string's protocol. */
int radm_cli_input_option(radm_cli_input *in, int argc, char **argv, int *i);

/* Why the last radm_cli_string / _int / _double / _input_option returning -1
 * failed ("option --spp wants an integer in 1..1048576, got 'x'"): they
 * print nothing; radm_cli_parse_option prints it as its command's usage
 * error, other callers pass it to radm_cli_usage. */
const char *radm_cli_option_error(void);

/* What radm_cli_parse needs of a command. */
typedef struct radm_cli_spec {
    const char *cmd;   /* "render": the name in messages */
    const char *usage; /* the usage text usage errors print */
    const char *help;  /* printed after "usage: USAGE" and a blank line for --help and -h; NULL: no --help */
    const radm_cli_option *options;
    size_t option_count;
    /* The options a row cannot hold (a value checked where it is read, so
     * that the first bad argument is the one reported), in radm_cli_string's
     * protocol: 1 taken, 0 not one of them, -1 usage error printed. NULL: none. */
    int (*other)(void *user, int argc, char **argv, int *i);
    void *user;
    radm_cli_input *input;    /* not NULL: the command reads glTF and takes the input options */
    const char **operand;     /* the one operand (NULL until given); NULL: the command takes none */
    const char *operand_name; /* "SCENE": "one SCENE only", "no SCENE given" */
} radm_cli_spec;

/* radm_cli_parse's status after --help: the command returns RADM_EXIT_OK. */
#define RADM_CLI_HELP (-1)

/* argv[*i] against spec's rows: 1 when it is one of them (its value stored,
 * *given set, *i past the value), 0 when none, -1 on a missing or bad value
 * (after printing the message, and spec's usage error when the row has bad). */
int radm_cli_parse_option(const radm_cli_spec *spec, int argc, char **argv, int *i);
/* The whole command line argv[1 .. argc), in order: --help (-h) when spec
 * has help, the rows, spec->other, then the operand; anything else starting
 * with '-' (but "-" itself) is an unknown option. RADM_EXIT_OK when parsed
 * (and the operand given), RADM_CLI_HELP after printing the help, or
 * RADM_EXIT_USAGE after printing why. */
int radm_cli_parse(const radm_cli_spec *spec, int argc, char **argv);

/* True when the path ends with ext (case-insensitive, ext includes the dot). */
int radm_cli_has_ext(const char *path, const char *ext);
/* mkdir -p: creates path and its missing parents. 0 when path is a folder
 * afterwards, -1 otherwise (errno set). */
int radm_cli_make_dirs(const char *path);
/* Creates the folder a file path will be written into (mkdir -p of its
 * dirname; nothing for a bare name). 0 on success, -1 with errno. */
int radm_cli_make_parent_dirs(const char *file_path);

/* Runs the helper executable `name` in this process's place (execv) with
 * argv[0 .. argc) as its arguments after its own name: the one beside this
 * executable, else PREFIX/libexec/radm/name for an installed bin/radm. Returns
 * only when neither runs, after printing "radm CMD: ... needs NAME (PATH):
 * reason; fix" with `fix`; the status is then 1. */
/* The folder this executable lies in, with its trailing '/' (from
 * /proc/self/exe), into buf; 0 when it cannot be found. */
int radm_cli_self_dir(char *buf, size_t size);
int radm_cli_exec_helper(const char *cmd, const char *name, int argc, char **argv, const char *fix);


#endif
