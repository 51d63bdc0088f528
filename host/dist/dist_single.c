/* SPDX-License-Identifier: MIT */
/* The process group of a render without MPI (GB_MPI off): one process of rank 0, every
 * collective a no-op, no MPI library linked. */
#include "dist/dist.h"

#include <assert.h>
#include <string.h>
#include <unistd.h>

#include "core/log.h"

static char g_node[256];

gb_status gb_dist_init(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    int tasks = 0;
    if (gb_dist_launched(&tasks) && tasks > 1)
        return gb_errorf(GB_USAGE,
                         "an MPI launcher started %d processes, but this gbgi was built without MPI: each would "
                         "render the whole image into the same file (build with MPI, -DGB_MPI=ON, or run one "
                         "process)",
                         tasks);
    return GB_OK;
}

void gb_dist_finalize(void) {}

int gb_dist_built(void) { return 0; }
int gb_dist_rank(void) { return 0; }
int gb_dist_size(void) { return 1; }
int gb_dist_local_rank(void) { return 0; }
int gb_dist_local_size(void) { return 1; }

const char *gb_dist_node(void)
{
    if (!g_node[0] && gethostname(g_node, sizeof g_node - 1) != 0)
        strcpy(g_node, "localhost");
    return g_node;
}

gb_status gb_dist_agree(gb_status st) { return st; }

void gb_dist_bcast(void *buf, size_t size)
{
    (void)buf;
    (void)size;
}

void gb_dist_allreduce_u64(uint64_t *v, int n, gb_dist_op op)
{
    (void)v;
    (void)n;
    (void)op;
}

/* One process has no peer to send to or receive from: the renderers only call these with
 * another rank, which does not exist here. */
void gb_dist_send_f64(int dst, int tag, const double *buf, size_t n)
{
    (void)dst;
    (void)tag;
    (void)buf;
    (void)n;
    assert(!"gb_dist_send_f64 without MPI");
}

void gb_dist_recv_f64(int src, int tag, double *buf, size_t n)
{
    (void)src;
    (void)tag;
    (void)buf;
    (void)n;
    assert(!"gb_dist_recv_f64 without MPI");
}

void gb_dist_gather(const void *mine, size_t size, void *all)
{
    if (all && all != mine)
        memcpy(all, mine, size);
}
