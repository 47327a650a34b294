#!/usr/bin/env bash
# The fallback without Slurm (docs/scale-out.md): runs the N shards of a phasesync-sim study with
# GNU parallel, on this machine or on a few ssh hosts, then merges them. The shards and the merge
# are the same commands as the Slurm job array's (study-shards.sbatch, study-merge.sbatch).
#   scripts/slurm/parallel-shards.sh [--shards N] [--jobs J] [--sshlogin HOSTS] [--sim PATH]
#       RUN_DIR STUDY [STUDY OPTIONS...]
#   --shards N       shards (default: the number of CPUs here)
#   --jobs J         shards at a time on each host (default: its CPUs, parallel's 100%)
#   --sshlogin HOSTS parallel's --sshlogin, e.g. ":,node2,node3" (":" is this machine); RUN_DIR and
#                    the binary must then be at the same path on every host (a shared file system)
#   --sim PATH       the phasesync-sim binary (default as submit-study.sh)
# A failed shard stops the others (--halt soon,fail=1); the shards already complete stay, and a
# second call with the same arguments re-runs only the shards that are absent.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
shards=$(nproc) jobs=100% hosts=() sim=""
while [ "$#" -gt 0 ]; do
  case "$1" in
    --shards) shards=${2-}; shift 2 ;;
    --jobs) jobs=${2-}; shift 2 ;;
    --sshlogin) hosts=(--sshlogin "${2-}"); shift 2 ;;
    --sim) sim=${2-}; shift 2 ;;
    --*) echo "parallel-shards.sh: unknown option $1" >&2; exit 2 ;;
    *) break ;;
  esac
done
if [ "$#" -lt 2 ] || ! [[ "$shards" =~ ^[1-9][0-9]*$ ]]; then
  echo "usage: parallel-shards.sh [--shards N] [--jobs J] [--sshlogin HOSTS] [--sim PATH]" \
    "RUN_DIR STUDY [STUDY OPTIONS...]" >&2
  exit 2
fi
command -v parallel > /dev/null || { echo "parallel-shards.sh: GNU parallel is not installed" >&2; exit 2; }
run_dir=$1
shift
# shellcheck source=resolve-sim.sh
source "$here/resolve-sim.sh"
sim=$(resolve_sim parallel-shards.sh "$sim")
mkdir -p "$run_dir"
run_dir=$(realpath "$run_dir")
todo=()
for k in $(seq 1 "$shards"); do [ -f "$run_dir/shard-$k/COMPLETE" ] || todo+=("$k"); done
if [ "${#todo[@]}" -gt 0 ]; then
  # -q: the study options reach phasesync-sim as they are, spaces included, also over ssh.
  parallel -q --halt soon,fail=1 --jobs "$jobs" "${hosts[@]}" "$sim" "$@" --quiet --threads 1 \
    --shard "{}/$shards" --out "$run_dir/shard-{}" ::: "${todo[@]}"
fi
dirs=()
for k in $(seq 1 "$shards"); do dirs+=("$run_dir/shard-$k"); done
"$sim" merge --quiet --overwrite "${dirs[@]}" --out "$run_dir/merged"
echo "merged $shards shards -> $run_dir/merged"
