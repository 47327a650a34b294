#!/usr/bin/env bash
# Submits a phasesync-sim study to Slurm as a job array of N shards plus a merge job that waits
# for all of them (--dependency=afterok), and prints both job ids (docs/scale-out.md).
#   scripts/slurm/submit-study.sh [OPTIONS] RUN_DIR STUDY [STUDY OPTIONS...]
# Options (each also has a Slurm default, in the #SBATCH lines of the two .sbatch files):
#   --shards N        shards of the study (default 8); the array is 0..N-1, shard K = task K-1
#   --only K          re-run shard K alone (a shard that failed or was killed) and merge again
#   --partition P     Slurm partition of both jobs (default: the cluster's default partition)
#   --time T          time limit of each shard, Slurm format (default 02:00:00)
#   --cpus C          CPUs per shard, passed to phasesync-sim as --threads (default 1)
#   --merge-time T    time limit of the merge (default 00:30:00)
#   --sim PATH        the phasesync-sim binary, on a file system every node sees (default:
#                     phasesync-sim on PATH, else build-release/sim/phasesync-sim of this checkout)
#   --sbatch ARG      one more sbatch option for both jobs (repeatable), e.g. --sbatch=--account=x
# RUN_DIR gets shard-1 ... shard-N, merged/ and logs/; it must be on a shared file system. The
# study options are phasesync-sim's (for example --harness --trials-limit 40); --shard, --out,
# --threads and --quiet are set here. Prints "shards: job ID ..." and "merge: job ID ...".
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
shards=8 only="" cpus=1 time_limit="" merge_time="" sim="" common=()
usage() {
  echo "usage: submit-study.sh [--shards N] [--only K] [--partition P] [--time T] [--cpus C]" \
    "[--merge-time T] [--sim PATH] [--sbatch ARG]... RUN_DIR STUDY [STUDY OPTIONS...]" >&2
  exit 2
}
need_count() {  # need_count NAME VALUE: a whole number >= 1
  [[ "$2" =~ ^[1-9][0-9]*$ ]] || { echo "submit-study.sh: $1 must be a whole number >= 1, got '$2'" >&2; exit 2; }
}
while [ "$#" -gt 0 ]; do
  case "$1" in
    --shards) need_count --shards "${2-}"; shards=$2; shift 2 ;;
    --only) need_count --only "${2-}"; only=$2; shift 2 ;;
    --partition) common+=("--partition=${2-}"); shift 2 ;;
    --time) time_limit=${2-}; shift 2 ;;
    --cpus) need_count --cpus "${2-}"; cpus=$2; shift 2 ;;
    --merge-time) merge_time=${2-}; shift 2 ;;
    --sim) sim=${2-}; shift 2 ;;
    --sbatch) common+=("${2-}"); shift 2 ;;
    --sbatch=*) common+=("${1#--sbatch=}"); shift ;;
    -h | --help) usage ;;
    --*) echo "submit-study.sh: unknown option $1" >&2; usage ;;
    *) break ;;
  esac
done
[ "$#" -ge 2 ] || usage
run_dir=$1
shift
if [ -n "$only" ] && [ "$only" -gt "$shards" ]; then
  echo "submit-study.sh: --only $only is past the $shards shards" >&2
  exit 2
fi
# shellcheck source=resolve-sim.sh
source "$here/resolve-sim.sh"
sim=$(resolve_sim submit-study.sh "$sim")
mkdir -p "$run_dir/logs"
run_dir=$(realpath "$run_dir")

array="0-$((shards - 1))"
[ -n "$only" ] && array=$((only - 1))
shard_opts=(--array="$array" --cpus-per-task="$cpus" -o "$run_dir/logs/shard-%a.out")
[ -n "$time_limit" ] && shard_opts+=(--time="$time_limit")
merge_opts=(-o "$run_dir/logs/merge.out")
[ -n "$merge_time" ] && merge_opts+=(--time="$merge_time")

shard_job=$(sbatch --parsable "${common[@]}" "${shard_opts[@]}" "$here/study-shards.sbatch" \
  "$shards" "$run_dir" "$sim" "$@")
shard_job=${shard_job%%;*}  # "ID;cluster" on a federation
# kill_invalid_depend: if a shard fails, the merge is cancelled instead of pending for ever.
merge_job=$(sbatch --parsable "${common[@]}" "${merge_opts[@]}" \
  --dependency="afterok:$shard_job" --kill-on-invalid-dep=yes "$here/study-merge.sbatch" \
  "$shards" "$run_dir" "$sim")
merge_job=${merge_job%%;*}
echo "shards: job $shard_job (array $array of $shards) -> $run_dir/shard-K"
echo "merge: job $merge_job (afterok:$shard_job) -> $run_dir/merged"
