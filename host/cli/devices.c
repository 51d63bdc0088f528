/* SPDX-License-Identifier: MIT */
/* `gbgi devices` and `gbgi bench kernels` (issue 3). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench/bench_kernels.h"
#include "cl/device.h"
#include "cli/commands.h"
#include "core/alloc.h"
#include "core/log.h"
#include "dist/dist.h"

/* One line for rank 0's table: where this rank runs and the device a render there takes. */
static void rank_line(char *line, size_t size)
{
    char spec[64];
    cl_platform_id p;
    cl_device_id d;
    gb_cl_device_info info;
    int n = snprintf(line, size, "rank %-4d %-24.24s local %d/%d  ", gb_dist_rank(), gb_dist_node(),
                     gb_dist_local_rank(), gb_dist_local_size());
    if (n < 0 || (size_t)n >= size)
        return;
    if (gb_cl_device_rank_spec(NULL, (unsigned)gb_dist_local_rank(), spec, sizeof spec) != GB_OK ||
        gb_cl_device_find(spec[0] ? spec : NULL, &p, &d, &info) != GB_OK)
        snprintf(line + n, size - (size_t)n, "no device (%.96s)", gb_log_last_error());
    else
        snprintf(line + n, size - (size_t)n, "%u:%u %.96s", info.platform_index, info.device_index, info.name);
}

gb_status gb_cmd_devices(int argc, char **argv)
{
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "--help") == 0) {
            printf("usage: gbgi devices\n  Lists every OpenCL platform and device (P:D for --device); under\n"
                   "  mpirun or srun also which device each rank renders on.\n");
            return GB_OK;
        }
        fprintf(stderr, "usage: gbgi devices\n");
        return gb_errorf(GB_USAGE, "devices: unknown argument '%s'", argv[i]);
    }
    const int rank = gb_dist_rank(), ranks = gb_dist_size();
    gb_status st = rank == 0 ? gb_cl_device_list(stdout) : GB_OK;
    if (ranks == 1)
        return st;
    /* Under MPI: every rank's choice (GBGI_DEVICE, else GPU number local rank mod GPUs, else
     * the shared default device), gathered to rank 0 in rank order. */
    enum { LINE = 256 };
    char mine[LINE];
    rank_line(mine, sizeof mine);
    char *all = rank == 0 ? gb_malloc_array((size_t)ranks, LINE) : NULL;
    gb_status ok = gb_dist_agree(rank == 0 && !all ? gb_errorf(GB_NOMEM, "devices: out of host memory for %d ranks",
                                                                  ranks)
                                                      : GB_OK);
    if (ok)
        return ok;
    gb_dist_gather(mine, LINE, all);
    if (rank == 0) {
        printf("# %d MPI ranks: the device each renders on (--device or GBGI_DEVICE overrides)\n", ranks);
        for (int r = 0; r < ranks; r++)
            printf("%s\n", all + (size_t)r * LINE);
        gb_free(all);
    }
    return st;
}

static const char bench_usage[] =
    "usage: gbgi bench kernels [--device SPEC] [--n N] [--json OUT.json] [--local L] [--reps R]\n"
    "  Measures the graph kernels against the device's copy bandwidth and a C + OpenMP reference.\n"
    "  --device SPEC  P:D, a name substring, cpu or gpu (default: GBGI_DEVICE, else first GPU, else CPU)\n"
    "  --n N          records (1024 .. 67108864, default 4194304): N/2 voxel keys, each twice\n"
    "  --json PATH    also write the figures as JSON\n"
    "  --local L      work-group size, a power of two up to 256 (default 64)\n"
    "  --reps R       timed repetitions, the best is kept (default 5)\n";

static int parse_u32(const char *s, unsigned long max, unsigned long *out)
{
    char *end = NULL;
    if (!s || !*s)
        return 0;
    unsigned long v = strtoul(s, &end, 10);
    if (*end != '\0' || v > max)
        return 0;
    *out = v;
    return 1;
}

gb_status gb_cmd_bench_kernels(int argc, char **argv)
{
    gb_bench_kernels_opts opts = {0};
    int i = 1;
    /* main() may pass "bench kernels ..." or "kernels ...". */
    if (argc > 1 && strcmp(argv[0], "bench") == 0 && strcmp(argv[1], "kernels") == 0)
        i = 2;
    for (; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        unsigned long num = 0;
        if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            fputs(bench_usage, stdout);
            return GB_OK;
        } else if (strcmp(a, "--device") == 0 && v) {
            opts.device = v;
        } else if (strcmp(a, "--json") == 0 && v) {
            opts.json_path = v;
        } else if (strcmp(a, "--n") == 0 && parse_u32(v, 1ul << 26, &num)) {
            opts.n = (uint32_t)num;
        } else if (strcmp(a, "--local") == 0 && parse_u32(v, 256, &num)) {
            opts.local_size = num;
        } else if (strcmp(a, "--reps") == 0 && parse_u32(v, 100, &num)) {
            opts.reps = (int)num;
        } else {
            fputs(bench_usage, stderr);
            return gb_errorf(GB_USAGE, "bench kernels: bad or incomplete argument '%s'", a);
        }
        i++;
    }
    return gb_bench_kernels_run(&opts, stdout);
}
