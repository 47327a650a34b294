#!/usr/bin/env bash
# Runs the per-step benchmarks in Release and writes bench/results/step.json, then prints the
# Markdown summary (bench/summarize.py). Usage: bench/run.sh [build-dir] [extra benchmark options]
# The build dir defaults to build-bench; it is configured in Release if it does not exist yet.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
build="${1:-build-bench}"
shift || true

if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DPHASESYNC_BUILD_BENCHMARKS=ON \
    -DPHASESYNC_BUILD_TESTS=OFF -DPHASESYNC_BUILD_EXAMPLES=OFF
fi
if ! grep -q '^CMAKE_BUILD_TYPE:STRING=Release$' "$build/CMakeCache.txt"; then
  echo "bench/run.sh: $build is not a Release build; figures would be meaningless" >&2
  exit 1
fi
cmake --build "$build" -j "${PHASESYNC_JOBS:-2}" --target bench_step

mkdir -p bench/results
"$build/bench/bench_step" --benchmark_format=json --benchmark_out=bench/results/step.json \
  --benchmark_out_format=json --benchmark_enable_random_interleaving=true "$@" > /dev/null
python3 bench/summarize.py bench/results/step.json
