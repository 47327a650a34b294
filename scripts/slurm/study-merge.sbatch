#!/usr/bin/env bash
# The merge of a sharded phasesync-sim study (docs/scale-out.md), submitted by submit-study.sh with
# --dependency=afterok on the shards' job array, so it starts only when every shard succeeded.
#   sbatch study-merge.sbatch N RUN_DIR SIM
# Merges RUN_DIR/shard-1 ... RUN_DIR/shard-N into RUN_DIR/merged. `merge` refuses a shard that is
# absent or not marked COMPLETE with a one-line message and writes no RUN_DIR/merged; an earlier
# RUN_DIR/merged (a merge before a shard was re-run) is replaced.
#SBATCH --job-name=phasesync-merge
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --time=00:30:00
set -euo pipefail
if [ "$#" -ne 3 ]; then
  echo "study-merge.sbatch: usage: sbatch study-merge.sbatch N RUN_DIR SIM" >&2
  exit 2
fi
shards=$1 run_dir=$2 sim=$3
dirs=()
for k in $(seq 1 "$shards"); do dirs+=("$run_dir/shard-$k"); done
exec "$sim" merge --quiet --overwrite "${dirs[@]}" --out "$run_dir/merged"
