/* SPDX-License-Identifier: MIT */
/* What every process group shares, MPI or not: how a launcher is recognised, and the default
 * thread count of a rank. */
#include "dist/dist.h"

#include <omp.h>
#include <stdlib.h>
#include <unistd.h>

/* The variables that MPI launchers give the processes they start: Open MPI's mpirun
 * (OMPI_COMM_WORLD_SIZE), PMI-1/2 launchers (PMI_SIZE: MPICH's hydra, srun --mpi=pmi2), PMIx
 * launchers (PMIX_RANK: srun --mpi=pmix, prterun; no size), and srun itself
 * (SLURM_STEP_NUM_TASKS, which only a job step of srun has). */
int gb_dist_launched(int *tasks)
{
    static const char *const sizes[] = {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "SLURM_STEP_NUM_TASKS"};
    int launched = 0;
    *tasks = 0;
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; i++) {
        const char *v = getenv(sizes[i]);
        int n = v && *v ? atoi(v) : 0;
        if (n > *tasks)
            *tasks = n;
        /* srun also starts plain programs: only a step of several tasks needs MPI. */
        if (n > 0 && (i < 2 || n > 1))
            launched = 1;
    }
    const char *pmix = getenv("PMIX_RANK");
    return launched || (pmix && *pmix);
}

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
