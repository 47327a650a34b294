#!/usr/bin/env bash
# Runs one loader fuzz harness (docs/fuzzing.md):
#   run.sh <harness binary> <seconds> <regression dir> <seed file or dir>... [-- <libFuzzer flags>]
# 1. Replays every file of <regression dir> once (the defects found so far; each must pass).
# 2. Fuzzes for <seconds> (0: replay only) starting from the regressions and the seeds, with a
#    10 s per-input timeout (a hang fails) and a 2 GB RSS limit (unbounded allocation fails).
#    New inputs go to a scratch corpus that is deleted afterwards; a crashing input is kept as
#    ./crash-<sha1> in the current directory, and this script exits nonzero.
set -euo pipefail
harness="$1" seconds="$2" regressions="$3"
shift 3
seeds=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do seeds+=("$1"); shift; done
[ "${1:-}" = "--" ] && shift
flags=(-timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=2048 -print_final_stats=1 "$@")

name="$(basename "$harness")"
mapfile -t cases < <(find "$regressions" -type f | sort)
if [ "${#cases[@]}" -gt 0 ]; then
  echo "== $name: ${#cases[@]} regression inputs =="
  "$harness" "${flags[@]}" "${cases[@]}"
fi
[ "$seconds" -gt 0 ] || exit 0

scratch="$(mktemp -d "${TMPDIR:-/tmp}/phasesync_fuzz_corpus.XXXXXX")"
trap 'rm -rf "$scratch"' EXIT
inputs=("$regressions")
for s in "${seeds[@]}"; do
  if [ -d "$s" ]; then inputs+=("$s"); else cp "$s" "$scratch/"; fi
done
echo "== $name: fuzzing for $seconds s =="
start=$(date +%s%N)
"$harness" "${flags[@]}" -max_total_time="$seconds" "$scratch" "${inputs[@]}"
echo "== $name: done in $((($(date +%s%N) - start) / 1000000)) ms =="
