#!/usr/bin/env bash
# The test command (README, .ci/run). On a fresh Debian 12 machine, as root:  ./scripts/test.sh
#  1. build-test:    Debug (-O1), -Wall -Wextra -Wpedantic -Werror, address + undefined sanitizers;
#                    everything a top-level build enables but the benchmarks (the Catch2 suite, the
#                    examples, which register themselves as tests, the simulator's tests) plus the
#                    consumer builds.
#  2. build-release: Release, -Werror, no sanitizers, with tests, examples, benchmarks and the
#                    optional libtorch trainers forced ON; the same tests again at optimized speed,
#                    except the consumer builds, plus the trainers' smoke trainings (label
#                    trainer: a few iterations on small networks, losses finite, checkpoints and
#                    exported weights reload); then pytest over tests/python (docs/python.md).
#  3. build-fuzz:    clang, libFuzzer, ASan + UBSan: the six loader harnesses of tests/fuzz/, each
#                    replaying its regression inputs and then fuzzing for PHASESYNC_FUZZ_SECONDS
#                    (default 8; docs/fuzzing.md has the command for long runs).
# Environment: PHASESYNC_PROPERTY_CASES (random cases per property test in build-release, default
#              100000; build-test runs PHASESYNC_SANITIZED_PROPERTY_CASES, default 20000: the
#              sanitizers look for memory errors and undefined behaviour, which do not need the
#              optimized build's count, and each case costs about ten times as much there),
#              PHASESYNC_JOBS (parallel build and test jobs, default 2),
#              PHASESYNC_FUZZ_SECONDS (fuzzing time per loader harness, default 8).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

./scripts/install-deps.sh --trainer --python

property_cases="${PHASESYNC_PROPERTY_CASES:-100000}"
sanitized_property_cases="${PHASESYNC_SANITIZED_PROPERTY_CASES:-20000}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1}"
jobs="${PHASESYNC_JOBS:-2}"
# Every stage uses the interpreter whose packages install-deps.sh installed (Debian's), never the
# first python3 on PATH, which may lack numpy.
python=/usr/bin/python3
# A skip is not a pass: this script installs every test's precondition itself (numpy and scipy,
# the ARM toolchain, QEMU), so any skipped test fails the run. The one exception is a source this
# script cannot install: the TUM walks and their oscillator in ../shared (docs/real-data.md).
tum_source=../shared/data/real/tum-aries-walks
run_ctest() {
  local log rc skipped
  log=$(mktemp "${TMPDIR:-/tmp}/phasesync_ctest_$$.XXXXXX")
  set +e
  ctest "$@" 2>&1 | tee "$log"
  rc=${PIPESTATUS[0]}
  set -e
  skipped=$(grep -E '\((Skipped|Disabled|Not Run)\)$' "$log" || true)
  rm -f "$log"
  [ "$rc" -eq 0 ] || return "$rc"
  if [ ! -d "$tum_source" ]; then
    echo "test.sh: $tum_source is absent, so the TUM converter and oscillator checks may skip"
    skipped=$(grep -vE ' - (tum_walks_converter|tum_oscillator_baseline) ' <<<"$skipped" || true)
  fi
  if [ -n "$skipped" ]; then
    echo "test.sh: these tests were skipped although their preconditions are installed:" >&2
    echo "$skipped" >&2
    return 1
  fi
}
# Each stage prints its wall time, so a slow stage shows in the CI log.
stage_start=$SECONDS
stage_done() {
  echo "-- $1 took $((SECONDS - stage_start)) s (total $SECONDS s)"
  stage_start=$SECONDS
}

echo "== build-test: Debug, -Werror, sanitizers address,undefined =="
# -O1 keeps Eigen's assertions (no NDEBUG) and the sanitizers' reports exact, at a fraction of
# -O0's run time for the property tests. The Cortex-M7 cross build and its QEMU test run once, in
# build-release: they do not depend on the host's build type.
# The benchmarks are built and smoke-run once, in build-release, where their figures mean something.
cmake -S . -B build-test -DCMAKE_BUILD_TYPE=Debug "-DCMAKE_CXX_FLAGS_DEBUG=-g -O1" \
  -DPHASESYNC_WERROR=ON -DPHASESYNC_SANITIZE=address,undefined -DPHASESYNC_FIRMWARE_ARM=OFF \
  -DPHASESYNC_BUILD_BENCHMARKS=OFF "-DPython3_EXECUTABLE=$python"
cmake --build build-test -j "$jobs"
stage_done "build-test build"
PHASESYNC_PROPERTY_CASES="$sanitized_property_cases" \
  run_ctest --test-dir build-test --output-on-failure -j "$jobs"
stage_done "build-test tests"

echo "== build-release: Release, -Werror, examples, benchmarks and trainers =="
cmake -S . -B build-release -DCMAKE_BUILD_TYPE=Release -DPHASESYNC_WERROR=ON \
  -DPHASESYNC_SANITIZE= -DPHASESYNC_BUILD_TESTS=ON -DPHASESYNC_BUILD_EXAMPLES=ON \
  -DPHASESYNC_BUILD_BENCHMARKS=ON -DPHASESYNC_BUILD_TRAINER=ON \
  -DPHASESYNC_BUILD_PYTHON=ON "-DPython3_EXECUTABLE=$python"
cmake --build build-release -j "$jobs"
stage_done "build-release build"
# The consumer builds do not depend on the build type and already ran in build-test; pytest
# (label python) runs next, on its own.
PHASESYNC_PROPERTY_CASES="$property_cases" \
  run_ctest --test-dir build-release --output-on-failure -j "$jobs" --label-exclude "consumer|python"
stage_done "build-release tests"

echo "== pytest: the Python module (docs/python.md) =="
PYTHONPATH=build-release/python PHASESYNC_BUILD_DIR=build-release \
  "$python" -m pytest -q -p no:cacheprovider -rs tests/python
stage_done "pytest"

echo "== build-fuzz: clang, libFuzzer, ASan + UBSan: the loader harnesses =="
cmake -S tests/fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ \
  "-DPHASESYNC_FUZZ_SECONDS=${PHASESYNC_FUZZ_SECONDS:-8}"
cmake --build build-fuzz -j "$jobs"
run_ctest --test-dir build-fuzz --output-on-failure -j "$jobs"
stage_done "build-fuzz"

echo "== all tests passed =="
