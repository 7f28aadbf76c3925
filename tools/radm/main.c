/* radm: the one command line. Dispatches to the subcommands in cmd_*.c.
 *
 * Built three ways (tools/radm/CMakeLists.txt):
 *   radm       (RADM_LEAN): `validate` and `info` of .radm files, on the
 *              container library alone, so a pipeline's per-asset check loads
 *              a handful of shared libraries; every other command, and those
 *              two for a .gltf/.glb, run radm-full in its place (execv);
 *   radm-full  every command (Embree, OpenImageIO, tinygltf, GL, ...);
 *   radm-mpi   radm-full inside MPI, for `radm bake --distributed`. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#ifdef RADM_LEAN
#include "commands_lean.inc"
#else
#include "commands.inc"
#endif
#include "radm/version.h"
#ifdef RADM_WITH_MPI
#include <mpi.h>
#endif

static void print_help(FILE *out)
{
    fprintf(out,
            "radm %s: precomputed multi-bounce radiosity as a compact BC1 transfer (.radm)\n"
            "\n"
            "usage: radm COMMAND [options]   (radm COMMAND --help for each)\n"
            "\n"
            "commands:\n",
            radm_version());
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

#ifdef RADM_LEAN
/* The lean radm runs a command itself only when it is one of its own and no
 * argument is a glTF file (their halves need tinygltf). */
static int runs_here(int argc, char **argv, const radm_command **cmd)
{
    *cmd = NULL;
    for (int i = 0; radm_commands[i]; i++)
        if (strcmp(radm_commands[i]->name, argv[1]) == 0) *cmd = radm_commands[i];
    if (!*cmd) return 0;
    for (int i = 2; i < argc; i++)
        if (radm_cli_has_ext(argv[i], ".gltf") || radm_cli_has_ext(argv[i], ".glb")) return 0;
    return 1;
}
#endif

static int dispatch(int argc, char **argv)
{
#ifdef RADM_LEAN
    if (argc >= 2 && strcmp(argv[1], "--version") == 0) {
        printf("radm %s\n", radm_version());
        return RADM_EXIT_OK;
    }
    const radm_command *own = NULL;
    if (argc >= 2 && runs_here(argc, argv, &own)) return own->run(argc - 1, argv + 1);
    /* the distributed bake straight to radm-mpi (radm-full would only pass it
     * on, after loading its libraries: every rank starts sooner) */
    if (argc >= 2 && strcmp(argv[1], "bake") == 0)
        for (int i = 2; i < argc; i++)
            if (strcmp(argv[i], "--distributed") == 0)
                return radm_cli_exec_helper("bake", "radm-mpi", argc - 1, argv + 1,
                                            "this radm was built without MPI: install libopenmpi-dev, openmpi-bin "
                                            "and libscalapack-openmpi-dev and rebuild (cmake -DRADM_MPI=ON)");
    return radm_cli_exec_helper(argc >= 2 ? argv[1] : "radm", "radm-full", argc - 1, argv + 1,
                                "it holds every command but validate and info of .radm files: rebuild, or "
                                "reinstall, radm (cmake --build, cmake --install)");
#endif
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
        printf("radm %s\n", radm_version());
        return RADM_EXIT_OK;
    }
    for (int i = 0; radm_commands[i]; i++) {
        if (strcmp(radm_commands[i]->name, name) == 0) return radm_commands[i]->run(argc - 1, argv + 1);
    }
    fprintf(stderr, "radm: unknown command '%s'\nusage: radm COMMAND [options]\n(see radm --help)\n", name);
    return RADM_EXIT_USAGE;
}
