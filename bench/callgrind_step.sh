#!/usr/bin/env bash
# Instructions per synchronizer step under callgrind (deterministic: the count does not depend on
# the machine's load), new and pre-issue-17, double and float, on bench_step's input ring.
# Usage: bench/callgrind_step.sh [build-dir] [steps]   (build-dir defaults to build-bench)
# Writes <build-dir>/callgrind_step.out and prints a Markdown table.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
build="${1:-build-bench}"
steps="${2:-4096}"
cmake --build "$build" -j "${PHASESYNC_JOBS:-2}" --target bench_step_instructions >/dev/null
out="$build/callgrind_step.out"
valgrind --tool=callgrind --callgrind-out-file="$out" "$build/bench/bench_step_instructions" \
  "$steps" 2>/dev/null
callgrind_annotate --inclusive=yes "$out" 2>/dev/null | /usr/bin/env python3 -c '
import re, sys
steps = int(sys.argv[1])
rows = {}
for line in sys.stdin:
    m = re.match(r"\s*([\d,]+)\s.*run_steps_(new|pre_issue17)<(double|float)>", line)
    if m:
        rows[(m.group(2), m.group(3))] = int(m.group(1).replace(",", "")) / steps
print("| scalar | pre-issue-17 instructions/step | new instructions/step | old/new |")
print("|---|---:|---:|---:|")
for s in ("double", "float"):
    o, n = rows.get(("pre_issue17", s)), rows.get(("new", s))
    if o and n:
        print(f"| {s} | {o:,.0f} | {n:,.0f} | {o / n:.2f} |")
' "$steps"
