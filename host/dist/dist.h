/* SPDX-License-Identifier: MIT */
#ifndef GB_DIST_DIST_H
#define GB_DIST_DIST_H

#include <stddef.h>
#include <stdint.h>

#include "core/status.h"

/* The processes of one render (issue 24): MPI ranks when gbgi was built with MPI (GB_MPI) and
 * started by mpirun or srun, else one process. The renderers call only this interface;
 * host/dist/dist_mpi.c implements it on MPI, host/dist/dist_single.c for one process (every
 * collective a no-op, no MPI library linked).
 *
 * Every collective below must be called by every rank in the same order. An MPI failure takes
 * MPI's default handler (MPI_ERRORS_ARE_FATAL): the job ends with MPI's message, since a
 * collective that failed on one rank leaves the others nothing consistent to go on with; the
 * last checkpoint stays as it was (round.c writes it whole or not at all). */

/* Joins the job when an MPI launcher started this process (Open MPI's mpirun, a PMI or PMIx
 * launcher, srun); otherwise, or without GB_MPI, it is one process of rank 0 and touches no
 * MPI library. GB_USAGE when a launcher started several processes that MPI does not see as
 * one job (srun without an MPI plugin: the message says --mpi=pmix), or that a build without
 * GB_MPI cannot join (each would render the whole image into the same file). With several
 * ranks on a node it sets POCL_MAX_PTHREAD_COUNT (unless set) to gb_dist_default_threads(),
 * before any OpenCL call. Non-zero ranks then log errors only, as "rank R: error: ...". Call
 * once, from main(), before any other gb_dist_ function. */
gb_status gb_dist_init(int *argc, char ***argv);

/* 1 when an MPI launcher started this process (the variables that mpirun, mpiexec, PMI and
 * PMIx launchers, or srun with several tasks set); *tasks is the number of processes it says
 * it started, 0 when it does not say. For the two implementations of gb_dist_init. */
int gb_dist_launched(int *tasks);

/* Leaves the job (MPI_Finalize); nothing for one process. */
void gb_dist_finalize(void);

/* 1 when gbgi was built with MPI (GB_MPI), whether or not this process runs under it. */
int gb_dist_built(void);

/* This process's rank and the job's size (0 and 1 for one process), its rank among the ranks
 * on the same node and their number (MPI_Comm_split_type(MPI_COMM_TYPE_SHARED)), and the
 * node's name (MPI_Get_processor_name, else gethostname). */
int gb_dist_rank(void);
int gb_dist_size(void);
int gb_dist_local_rank(void);
int gb_dist_local_size(void);
const char *gb_dist_node(void);

/* Collective: the job's verdict on a step that each rank ended with status st. Returns st
 * where it failed here; else GB_PEER when another rank failed (that rank logs its own
 * message), GB_INTERRUPTED when another rank was interrupted and none failed, GB_OK when all
 * are GB_OK. */
gb_status gb_dist_agree(gb_status st);

/* Collective: rank 0's size bytes at buf are copied to buf on every rank. */
void gb_dist_bcast(void *buf, size_t size);

typedef enum gb_dist_op { GB_DIST_MIN, GB_DIST_MAX, GB_DIST_SUM } gb_dist_op;

/* Collective: v[0..n) becomes, on every rank, the element-wise op over all ranks' v. */
void gb_dist_allreduce_u64(uint64_t *v, int n, gb_dist_op op);

/* Point to point: n doubles from this rank to rank dst, received whole by rank src's matching
 * call (same tag, same n). Blocking. tag in [0, 32767] (the least MPI_TAG_UB MPI allows); n
 * below 2^31 (a 16384² film has 8.1e8 values). */
void gb_dist_send_f64(int dst, int tag, const double *buf, size_t n);
void gb_dist_recv_f64(int src, int tag, double *buf, size_t n);

/* Collective: each rank's size bytes at mine are written to all + rank·size on rank 0 (all is
 * ignored elsewhere and may be NULL there). */
void gb_dist_gather(const void *mine, size_t size, void *all);

/* Host threads a rank uses by default: the OpenMP default for one process, or when the user
 * set OMP_NUM_THREADS; with several ranks on a node, the node's processors shared among them,
 * at most those this rank may run on (mpirun binds each of 2 ranks to a core), at least 1.
 * (gb_dist_init caps PoCL's worker threads, POCL_MAX_PTHREAD_COUNT, the same way unless the
 * user set it, so that the ranks of a node do not oversubscribe its cores.) */
int gb_dist_default_threads(void);

#endif
