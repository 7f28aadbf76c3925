/* radm: the one command line. Dispatches to the subcommands in cmd_*.c. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "commands.inc"
#ifdef RADM_WITH_MPI
#include <mpi.h>
#endif

#ifndef RADM_VERSION_STRING
#define RADM_VERSION_STRING "unknown"
#endif

static void print_help(FILE *out)
{
    fprintf(out,
            "radm %s: precomputed multi-bounce radiosity as a compact BC1 transfer (.radm)\n"
            "\n"
            "usage: radm COMMAND [options]   (radm COMMAND --help for each)\n"
            "\n"
            "commands:\n",
            RADM_VERSION_STRING);
    for (int i = 0; radm_commands[i]; i++)
        fprintf(out, "  %-10s %s\n", radm_commands[i]->name, radm_commands[i]->summary);
    fprintf(out,
            "\n"
            "options:\n"
            "  --help       this text\n"
            "  --version    the version\n"
            "\n"
            "exit status: 0 success, 1 input rejected, 2 usage error, 3 refused for resources\n");
}

static int dispatch(int argc, char **argv);

/* radm-mpi (RADM_WITH_MPI): the same commands inside MPI, for the ranks of
 * `mpirun -n P radm bake --distributed` (the plain radm runs it for them). */
int main(int argc, char **argv)
{
#ifdef RADM_WITH_MPI
    int provided = 0;
    if (MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS) {
        fprintf(stderr, "radm: MPI did not start\n");
        return RADM_EXIT_REJECTED;
    }
    int status = dispatch(argc, argv);
    MPI_Finalize();
    return status;
#else
    return dispatch(argc, argv);
#endif
}

static int dispatch(int argc, char **argv)
{
    if (argc < 2) {
        print_help(stderr);
        return RADM_EXIT_USAGE;
    }
    const char *name = argv[1];
    if (strcmp(name, "--help") == 0 || strcmp(name, "-h") == 0 || strcmp(name, "help") == 0) {
        print_help(stdout);
        return RADM_EXIT_OK;
    }
    if (strcmp(name, "--version") == 0) {
        printf("radm %s\n", RADM_VERSION_STRING);
        return RADM_EXIT_OK;
    }
    for (int i = 0; radm_commands[i]; i++) {
        if (strcmp(radm_commands[i]->name, name) == 0)
            return radm_commands[i]->run(argc - 1, argv + 1);
    }
    fprintf(stderr, "radm: unknown command '%s'\nusage: radm COMMAND [options] (radm --help lists the commands)\n", name);
    return RADM_EXIT_USAGE;
}
