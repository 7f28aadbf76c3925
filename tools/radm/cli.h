/* cli.h: what every `radm` subcommand shares: exit codes, messages that name
 * the file and the place, option parsing helpers, progress and JSON output. */
#ifndef RADM_CLI_H
#define RADM_CLI_H

#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include "radm/result.h"

/* Exit statuses (docs/CLI.md). */
enum {
    RADM_EXIT_OK = 0,
    RADM_EXIT_REJECTED = 1,  /* input malformed, inconsistent or unhandled */
    RADM_EXIT_USAGE = 2,
    RADM_EXIT_RESOURCES = 3  /* refused for memory or disk, with the numbers */
};

typedef struct radm_command {
    const char *name;
    const char *summary;   /* one line for `radm --help` */
    int (*run)(int argc, char **argv); /* argv[0] is the subcommand name */
} radm_command;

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
int radm_cli_exec_helper(const char *cmd, const char *name, int argc, char **argv, const char *fix);

/* Seconds from a monotonic clock. */
double radm_cli_now(void);

#endif
