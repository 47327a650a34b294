#!/usr/bin/env bash
# Data-parallel phasesync-train on several nodes (docs/scale-out.md): one rank per Slurm task,
# srun starting them all; rank 0 (the first task) serves the rendezvous and writes the run.
#   sbatch --nodes=4 --ntasks-per-node=1 --cpus-per-task=16 scripts/slurm/train-distributed.sbatch \
#     /shared/bin/phasesync-train --envs 1024 --out /shared/runs/wfc [OPTIONS...]
# Each rank reads SLURM_PROCID and SLURM_NTASKS (phasesync-train --distributed); MASTER_ADDR is
# the first node of the allocation, MASTER_PORT a port derived from the job id unless set. --envs
# is the total over the ranks (a multiple of the task count); --threads and --torch-threads
# default to the task's CPUs split between the simulators and torch. --out must be on a file
# system every node sees (rank 0 writes, every rank reads the checkpoint it resumes from).
#SBATCH --job-name=phasesync-train
#SBATCH --nodes=2
#SBATCH --ntasks-per-node=1
#SBATCH --cpus-per-task=16
#SBATCH --time=24:00:00
set -euo pipefail
if [ "$#" -lt 1 ] || [ -z "${SLURM_JOB_ID:-}" ]; then
  echo "train-distributed.sbatch: usage: sbatch [SLURM OPTIONS] train-distributed.sbatch" \
    "PHASESYNC_TRAIN [OPTIONS...]" >&2
  exit 2
fi
train=$1
shift
MASTER_ADDR=$(scontrol show hostnames "$SLURM_JOB_NODELIST" | head -n 1)
MASTER_PORT=${MASTER_PORT:-$((20000 + SLURM_JOB_ID % 20000))}
export MASTER_ADDR MASTER_PORT
cpus=${SLURM_CPUS_PER_TASK:-2}
sim_threads=$(((cpus + 1) / 2)) torch_threads=$((cpus / 2 > 0 ? cpus / 2 : 1))
# --kill-on-bad-exit: a rank that fails ends the step at once; the others' Gloo collectives would
# also stop them within --dist-timeout.
exec srun --kill-on-bad-exit=1 "$train" --distributed --threads "$sim_threads" \
  --torch-threads "$torch_threads" "$@"
