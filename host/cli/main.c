/* SPDX-License-Identifier: MIT */
/* The only main() and exit(): dispatches sub-commands and maps their status to an exit code
 * (0 success, 1 runtime error, 2 usage error, 3 interrupted). */
#include <stdio.h>
#include <string.h>

#include "cli/commands.h"
#include "core/alloc.h"
#include "core/log.h"
#include "core/signal.h"
#include "dist/dist.h"

static const char help_text[] =
    "gbgi " GB_VERSION " - graph-based global illumination on OpenCL\n"
    "usage:\n"
    "  gbgi render [SCENE.gltf|SCENE.glb] -o OUT.exr [options]   render (see gbgi render --help)\n"
    "  gbgi compare A.exr REFERENCE.exr [--json]                image error metrics\n"
    "  gbgi devices                                             list OpenCL platforms and devices\n"
    "  gbgi bench kernels [--device SPEC] [--n N] [--json F]    graph kernel benchmark\n"
    "  gbgi bench converge SCENE --reference REF.exr [...]     error against time, pt vs gbgi\n"
    "  gbgi --help | --version\n"
    "exit codes: 0 success, 1 runtime error, 2 usage error,\n"
    "            3 interrupted (SIGINT/SIGTERM, under mpirun SIGUSR2 to mpirun: the image so far\n"
    "              and the checkpoint are written)\n";

static int exit_code(gb_status st)
{
    if (st == GB_OK)
        return 0;
    if (st == GB_INTERRUPTED)
        return 3;
    return st == GB_USAGE ? 2 : 1;
}

static int run_command(int argc, char **argv)
{
    if (argc < 2) {
        fputs(help_text, stderr);
        return 2;
    }
    const char *cmd = argv[1];
    if (!strcmp(cmd, "--help") || !strcmp(cmd, "-h") || !strcmp(cmd, "help")) {
        fputs(help_text, stdout);
        return 0;
    }
    if (!strcmp(cmd, "--version")) {
        printf("gbgi %s\n", GB_VERSION);
        return 0;
    }
    if (!strcmp(cmd, "render"))
        return exit_code(gb_cmd_render(argc - 1, argv + 1));
    if (!strcmp(cmd, "devices"))
        return exit_code(gb_cmd_devices(argc - 1, argv + 1));
    if (gb_dist_size() > 1 && (!strcmp(cmd, "compare") || !strcmp(cmd, "bench"))) {
        /* Every rank would run it whole and write the same files. */
        fprintf(stderr, "gbgi: '%s' runs in one process; under mpirun or srun only render and devices share "
                        "the ranks\n", cmd);
        return 2;
    }
    if (!strcmp(cmd, "compare"))
        return exit_code(gb_cmd_compare(argc - 1, argv + 1));
    if (!strcmp(cmd, "bench")) {
        if (argc >= 3 && !strcmp(argv[2], "kernels"))
            return exit_code(gb_cmd_bench_kernels(argc - 2, argv + 2));
        if (argc >= 3 && !strcmp(argv[2], "converge"))
            return exit_code(gb_cmd_bench_converge(argc - 2, argv + 2));
        fprintf(stderr, "gbgi bench: unknown benchmark '%s' (available: kernels, converge)\n", argc >= 3 ? argv[2] : "");
        return 2;
    }
    fprintf(stderr, "gbgi: unknown command '%s'\n\n%s", cmd, help_text);
    return 2;
}

int main(int argc, char **argv)
{
    gb_fault_init();
    /* Under mpirun or srun the process joins the job first (its rank decides what it prints),
     * then takes SIGINT/SIGTERM/SIGUSR2, which the launchers forward to every rank. */
    gb_status st = gb_dist_init(&argc, &argv);
    gb_interrupt_install();
    int rc = st ? exit_code(st) : run_command(argc, argv);
    gb_dist_finalize();
    return rc;
}
