/* SPDX-License-Identifier: MIT */
/* The process group of a render on MPI (GB_MPI): the ranks of MPI_COMM_WORLD when an MPI
 * launcher started gbgi, else one process that never calls MPI_Init (so that a plain `gbgi
 * render` starts no MPI runtime and behaves as a build without MPI). */
#include "dist/dist.h"

#include <limits.h>
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/log.h"

static int g_active; /* MPI_Init was called here */
static int g_rank, g_size = 1, g_local_rank, g_local_size = 1;
static char g_node[MPI_MAX_PROCESSOR_NAME + 1];

gb_status gb_dist_init(int *argc, char ***argv)
{
    int tasks = 0;
    if (!gb_dist_launched(&tasks))
        return GB_OK;
    int provided = 0;
    /* Only the main thread calls MPI; OpenMP and PoCL threads never do. */
    MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
    g_active = 1;
    MPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
    MPI_Comm_size(MPI_COMM_WORLD, &g_size);
    MPI_Comm node;
    MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, g_rank, MPI_INFO_NULL, &node);
    MPI_Comm_rank(node, &g_local_rank);
    MPI_Comm_size(node, &g_local_size);
    MPI_Comm_free(&node);
    int len = 0;
    MPI_Get_processor_name(g_node, &len);
    g_node[len < 0 ? 0 : len] = '\0';
    if (g_rank != 0) {
        /* Rank 0 speaks for the job (progress, summary, warnings); the others only report
         * their own faults, saying whose they are. */
        char prefix[32];
        snprintf(prefix, sizeof prefix, "rank %d: ", g_rank);
        gb_log_set_prefix(prefix);
        gb_log_set_level(GB_LOG_ERROR);
    }
    if (provided < MPI_THREAD_FUNNELED)
        gb_warnf("MPI gives thread level %d, below MPI_THREAD_FUNNELED: OpenMP threads may not be safe beside it",
                 provided);
    if (g_size == 1 && tasks > 1)
        return gb_errorf(GB_USAGE,
                         "the launcher started %d processes but MPI sees each as a job of its own (each would "
                         "render the whole image into the same file): under srun use --mpi=pmix (see `srun "
                         "--mpi=list`)",
                         tasks);
    if (g_local_size > 1 && !getenv("POCL_MAX_PTHREAD_COUNT")) {
        /* PoCL starts a worker per processor in each process; ranks that share a node share
         * its processors (read when the OpenCL platform starts, after this). */
        char n[16];
        snprintf(n, sizeof n, "%d", gb_dist_default_threads());
        setenv("POCL_MAX_PTHREAD_COUNT", n, 0);
    }
    return GB_OK;
}

void gb_dist_finalize(void)
{
    int finalized = 0;
    if (g_active && MPI_Finalized(&finalized) == MPI_SUCCESS && !finalized)
        MPI_Finalize();
    g_active = 0;
}

int gb_dist_built(void) { return 1; }
int gb_dist_rank(void) { return g_rank; }
int gb_dist_size(void) { return g_size; }
int gb_dist_local_rank(void) { return g_local_rank; }
int gb_dist_local_size(void) { return g_local_size; }

const char *gb_dist_node(void)
{
    if (!g_node[0] && gethostname(g_node, sizeof g_node - 1) != 0)
        strcpy(g_node, "localhost");
    return g_node;
}

gb_status gb_dist_agree(gb_status st)
{
    if (g_size == 1)
        return st;
    /* 0: done, 1: interrupted, 2: failed; the job takes the worst. */
    int mine = st == GB_OK ? 0 : (st == GB_INTERRUPTED ? 1 : 2), worst = mine;
    MPI_Allreduce(&mine, &worst, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    if (mine == 2)
        return st;
    return worst == 2 ? GB_PEER : (worst == 1 ? GB_INTERRUPTED : GB_OK);
}

static int count_of(size_t n)
{
    /* Every message the renderers send is below 2^31 elements (dist.h); a larger one is a bug. */
    if (n > (size_t)INT_MAX) {
        gb_errorf(GB_RANGE, "MPI message of %zu elements exceeds MPI's int count", n);
        MPI_Abort(MPI_COMM_WORLD, 1);
    }
    return (int)n;
}

void gb_dist_bcast(void *buf, size_t size)
{
    if (g_size > 1)
        MPI_Bcast(buf, count_of(size), MPI_BYTE, 0, MPI_COMM_WORLD);
}

static MPI_Op op_of(gb_dist_op op)
{
    return op == GB_DIST_MIN ? MPI_MIN : (op == GB_DIST_MAX ? MPI_MAX : MPI_SUM);
}

void gb_dist_allreduce_u64(uint64_t *v, int n, gb_dist_op op)
{
    if (g_size > 1)
        MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_UINT64_T, op_of(op), MPI_COMM_WORLD);
}

void gb_dist_send_f64(int dst, int tag, const double *buf, size_t n)
{
    MPI_Send(buf, count_of(n), MPI_DOUBLE, dst, tag, MPI_COMM_WORLD);
}

void gb_dist_recv_f64(int src, int tag, double *buf, size_t n)
{
    MPI_Recv(buf, count_of(n), MPI_DOUBLE, src, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
}

void gb_dist_gather(const void *mine, size_t size, void *all)
{
    if (g_size == 1) {
        if (all && all != mine)
            memcpy(all, mine, size);
        return;
    }
    MPI_Gather(mine, count_of(size), MPI_BYTE, all, count_of(size), MPI_BYTE, 0, MPI_COMM_WORLD);
}
