#!/usr/bin/env bash
# One shard of a phasesync-sim study, as one task of a Slurm job array (docs/scale-out.md).
#   sbatch --array=0-$((N - 1)) scripts/slurm/study-shards.sbatch N RUN_DIR SIM STUDY [OPTIONS...]
# Task K-1 runs `SIM STUDY OPTIONS... --shard K/N --out RUN_DIR/shard-K`. N is an argument, not
# SLURM_ARRAY_TASK_COUNT: a failed shard re-run alone (`--array=K-1`) is an array of one task that
# must still cut the study into N. The shard's output is complete or absent (phasesync-sim stages
# it in RUN_DIR/shard-K.incomplete and renames it when done), so a shard killed by the time limit,
# scancel or a node failure leaves nothing that `merge` accepts, and its re-run starts clean.
# The #SBATCH lines are defaults; options on the sbatch command line (the wrapper
# submit-study.sh passes --partition, --time, --cpus-per-task) override them.
#SBATCH --job-name=phasesync-shard
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --time=02:00:00
set -euo pipefail
if [ "$#" -lt 4 ] || [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
  echo "study-shards.sbatch: usage: sbatch --array=0-\$((N-1)) study-shards.sbatch N RUN_DIR SIM" \
    "STUDY [OPTIONS...]" >&2
  exit 2
fi
shards=$1 run_dir=$2 sim=$3
shift 3
shard=$((SLURM_ARRAY_TASK_ID + 1))
if [ "$shard" -gt "$shards" ]; then
  echo "study-shards.sbatch: array task $SLURM_ARRAY_TASK_ID is past the $shards shards" >&2
  exit 2
fi
# One worker thread per CPU Slurm gave the task: more would only share those CPUs.
exec "$sim" "$@" --quiet --threads "${SLURM_CPUS_PER_TASK:-1}" --shard "$shard/$shards" \
  --out "$run_dir/shard-$shard"
