#!/bin/bash
# SPDX-License-Identifier: MIT
# Example Slurm batch script (issue 24): one gbgi render across the GPUs of several nodes, one
# MPI rank per GPU. The ranks share the render's rounds; rank 0 writes the image, the stats and
# a checkpoint after every step, and the image is the same bytes as one process would make with
# the same options. Submit with
#   sbatch --export=ALL,SCENE=room.glb,OUT=room.exr,SPP=4096 tools/slurm-render.sh
# Edit the #SBATCH lines for the cluster (partition, account, GPUs per node).
#
# Time limit: Slurm sends SIGTERM 5 minutes before it (--signal); every rank finishes the round
# it is on, rank 0 adds the finished rounds and writes the image so far (exit code 3), and the
# job requeues itself to continue from the checkpoint (--resume) with whatever nodes it gets
# next: another rank count gives the same bytes. Keep a round well under those 5 minutes
# (--round-spp) on a slow machine.
#SBATCH --job-name=gbgi
#SBATCH --nodes=2
#SBATCH --ntasks-per-node=4
#SBATCH --gpus-per-node=4
#SBATCH --cpus-per-task=8
#SBATCH --time=02:00:00
#SBATCH --signal=TERM@300
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=gbgi-%j.log
set -euo pipefail

SCENE="${SCENE:?set SCENE to the glTF file (every node must read it)}"
OUT="${OUT:-render.exr}"
SPP="${SPP:-1024}"
GBGI="${GBGI:-gbgi}"
EXTRA="${EXTRA:-}" # more render options, the same on every submission (they decide the image)

resume=()
[ -f "$OUT.ckpt" ] && resume=(--resume)

# Each rank sees all GPUs of its node and takes number (local rank mod GPUs); with
# --gpu-bind=single:1 it sees one, and takes it. Pass 1 (Embree) runs on the rank's CPUs.
# --kill-on-bad-exit: a rank that fails ends the job at once (the checkpoint stays whole).
# --mpi=pmix: Open MPI's ranks find each other through Slurm (`srun --mpi=list`); without an
# MPI plugin gbgi refuses to start, since each task would render the whole image alone.
set +e
# shellcheck disable=SC2086
srun --mpi=pmix --kill-on-bad-exit=1 --cpu-bind=cores \
  "$GBGI" render "$SCENE" -o "$OUT" --spp "$SPP" --threads "${SLURM_CPUS_PER_TASK:-1}" \
  --stats "$OUT.json" "${resume[@]}" $EXTRA
rc=$?
set -e
if [ "$rc" -eq 3 ] && [ -n "${SLURM_JOB_ID:-}" ]; then
  echo "gbgi: interrupted with the checkpoint written; requeueing job $SLURM_JOB_ID to resume"
  scontrol requeue "$SLURM_JOB_ID"
fi
exit "$rc"
