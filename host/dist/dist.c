/* SPDX-License-Identifier: MIT */
/* What every process group shares, MPI or not: the default thread count of a rank. */
#include "dist/dist.h"

#include <omp.h>
#include <stdlib.h>
#include <unistd.h>

int gb_dist_default_threads(void)
{
    int local = gb_dist_local_size();
    const char *omp = getenv("OMP_NUM_THREADS");
    if (local <= 1 || (omp && *omp))
        return omp_get_max_threads();
    /* omp_get_num_procs() counts the processors this process may run on (its affinity mask):
     * all of the node when the launcher does not bind, one core each when mpirun binds 2
     * ranks to cores. Sharing the node's processors caps the unbound case. */
    long online = sysconf(_SC_NPROCESSORS_ONLN);
    int share = online > 0 ? (int)(online / local) : 1;
    int mine = omp_get_num_procs();
    int n = share < mine ? share : mine;
    return n > 0 ? n : 1;
}
