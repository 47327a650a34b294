#!/usr/bin/env bash
# Complete or absent (docs/summary-schema.md; sim/include/phasesync_sim/report/output_directory.hpp): interrupts a run
# with SIGINT and with SIGKILL at several points and checks that
#  - no --out exists afterwards unless the run had finished (then it is marked complete),
#  - `merge` refuses what the interrupted run left (the staging directory),
#  - a rerun into the same --out gives the same summary.json as an uninterrupted run (the run's
#    wall time and version aside),
#  - --out with an earlier run is refused without --overwrite and replaced with it.
#   interrupt_test.sh <phasesync-sim> <work dir>
set -euo pipefail
# Job control: without it a background job of a non-interactive shell ignores SIGINT.
set -m
sim="$1" work="$2"
rm -rf "$work"
mkdir -p "$work"
args=(consistency --harness --quiet --duration 2 --trials-limit 3 --threads 1 --seed 7)

# summary.json without the fields that depend on the machine or the moment.
# (summary.json has one key per line.)
summary() {
  grep -v -e '"wall_time_s"' -e '"version"' "$1/summary.json"
}

start=$(date +%s%N)
"$sim" "${args[@]}" --out "$work/reference"
run_ms=$((($(date +%s%N) - start) / 1000000))
reference=$(summary "$work/reference")
echo "uninterrupted run: ${run_ms} ms"

# The earlier run is refused, then replaced with --overwrite.
if "$sim" "${args[@]}" --out "$work/reference" 2> "$work/refused.txt"; then
  echo "FAIL: a second run into the same --out was accepted" >&2
  exit 1
fi
grep -q "holds an earlier run" "$work/refused.txt"
"$sim" "${args[@]}" --out "$work/reference" --overwrite
[ "$(summary "$work/reference")" = "$reference" ]

checked=0
for sig in INT KILL; do
  # "staged": the signal as soon as the staging directory exists, so that every run of this test
  # interrupts at least one run mid-way whatever the machine's load (the fractions of the
  # reference run's time can all miss on a loaded machine).
  for percent in staged 5 30 60 90; do
    out="$work/run_${sig}_${percent}"
    "$sim" "${args[@]}" --out "$out" &
    pid=$!
    if [ "$percent" = staged ]; then
      while kill -0 "$pid" 2> /dev/null && [ ! -d "$out.incomplete" ]; do sleep 0.005; done
    else
      delay_ms=$((run_ms * percent / 100))
      sleep "$(printf '%d.%03d' $((delay_ms / 1000)) $((delay_ms % 1000)))"
    fi
    kill -s "$sig" "$pid" 2> /dev/null || true
    wait "$pid" 2> /dev/null || true
    if [ -e "$out" ]; then
      # Finished before the signal: complete, and mergeable.
      [ -f "$out/COMPLETE" ] || { echo "FAIL: $out exists without COMPLETE" >&2; exit 1; }
      echo "SIG$sig at ${percent}: the run had finished"
    else
      left="$out.incomplete"
      if [ -d "$left" ]; then
        if "$sim" merge --quiet "$left" --out "$work/merged_${sig}_${percent}" \
          2> "$work/merge_${sig}_${percent}.txt"; then
          echo "FAIL: merge accepted the interrupted $left" >&2
          exit 1
        fi
        grep -q "not a complete run" "$work/merge_${sig}_${percent}.txt"
        [ ! -e "$work/merged_${sig}_${percent}" ]
        echo "SIG$sig at ${percent}: no --out; merge refuses the staging directory"
        checked=$((checked + 1))
      else
        echo "SIG$sig at ${percent}: no --out, nothing left"
      fi
      "$sim" "${args[@]}" --out "$out"
    fi
    [ "$(summary "$out")" = "$reference" ] || { echo "FAIL: $out differs" >&2; exit 1; }
    [ ! -e "$out.incomplete" ] || { echo "FAIL: $out.incomplete left behind" >&2; exit 1; }
  done
done
[ "$checked" -ge 2 ] || { echo "FAIL: only $checked interruptions hit a running run" >&2; exit 1; }
echo "interrupt test: $checked interrupted runs refused by merge, every rerun equal to the reference"
