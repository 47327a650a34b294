#!/usr/bin/env bash
# The test command (README, .ci/run). On a fresh Debian 12 machine, as root:  ./scripts/test.sh
#  0. clang-format: every tracked C++ file is formatted (clang-format --dry-run -Werror).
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

./scripts/install-deps.sh --firmware --checks --trainer --python

property_cases="${PHASESYNC_PROPERTY_CASES:-100000}"
sanitized_property_cases="${PHASESYNC_SANITIZED_PROPERTY_CASES:-20000}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1}"
jobs="${PHASESYNC_JOBS:-2}"
# Every stage uses the interpreter whose packages install-deps.sh installed (Debian's), never the
# first python3 on PATH, which may lack numpy.
python=/usr/bin/python3
# A skip is not a pass: this script installs every test's precondition itself (numpy and scipy,
# the ARM toolchain, QEMU, check_urdf), so any skipped test fails the run. The exceptions are
# sources this script cannot install: the TUM walks and their oscillator in ../shared
# (docs/real-data.md), and rsl_rl 2.3.3 in ../shared/vendor (the pytest stage).
tum_source=../shared/data/real/tum-aries-walks
# run_no_skips SKIP_PATTERN SOURCE EXEMPT_PATTERN COMMAND...: runs COMMAND (output teed) and fails
# when it fails or when an output line matches SKIP_PATTERN (a skipped test), except the lines
# matching EXEMPT_PATTERN while SOURCE, which this script cannot install, is absent.
run_no_skips() {
  local pattern=$1 source=$2 exempt=$3 log rc skipped
  shift 3
  log=$(mktemp "${TMPDIR:-/tmp}/phasesync_tests_$$.XXXXXX")
  set +e
  "$@" 2>&1 | tee "$log"
  rc=${PIPESTATUS[0]}
  set -e
  skipped=$(grep -E "$pattern" "$log" || true)
  rm -f "$log"
  [ "$rc" -eq 0 ] || return "$rc"
  if [ ! -d "$source" ]; then
    echo "test.sh: $source is absent, so the tests that need it may skip"
    skipped=$(grep -vE "$exempt" <<<"$skipped" || true)
  fi
  if [ -n "$skipped" ]; then
    echo "test.sh: these tests were skipped although their preconditions are installed:" >&2
    echo "$skipped" >&2
    return 1
  fi
}
run_ctest() {
  run_no_skips '\((Skipped|Disabled|Not Run)\)$' "$tum_source" \
    ' - (tum_walks_converter|tum_oscillator_baseline) ' ctest "$@"
}
# Each stage prints its wall time, so a slow stage shows in the CI log.
stage_start=$SECONDS
stage_done() {
  echo "-- $1 took $((SECONDS - stage_start)) s (total $SECONDS s)"
  stage_start=$SECONDS
}

echo "== clang-format: every tracked C++ file against .clang-format =="
# The house style (CONTRIBUTING.md): a file that clang-format would change fails here, with the
# file and line; `clang-format -i FILE` fixes it.
if git rev-parse --is-inside-work-tree > /dev/null 2>&1; then
  git ls-files -z '*.cpp' '*.hpp' '*.h' '*.cc'
else  # a source tree without .git: every C++ file outside the build folders
  find . \( -path './build*' -o -path './out' \) -prune -o -type f \
    \( -name '*.cpp' -o -name '*.hpp' -o -name '*.h' -o -name '*.cc' \) -print0
fi | xargs -0 clang-format --dry-run -Werror
stage_done "clang-format"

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
# The same rule as run_ctest: a skip fails the run. The one exception is the rsl_rl round trip
# (tests/python/test_rsl_rl.py) when ../shared/vendor/rsl_rl-2.3.3, which this script cannot
# install, is absent; then it says that those tests skipped.
run_no_skips '^SKIPPED' ../shared/vendor/rsl_rl-2.3.3 'test_rsl_rl\.py.*rsl_rl 2\.3\.3 not found' \
  env PYTHONPATH=build-release/python PHASESYNC_BUILD_DIR=build-release \
  "$python" -m pytest -q -p no:cacheprovider -rs tests/python
stage_done "pytest"

echo "== build-fuzz: clang, libFuzzer, ASan + UBSan: the loader harnesses =="
cmake -S tests/fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ \
  "-DPHASESYNC_FUZZ_SECONDS=${PHASESYNC_FUZZ_SECONDS:-8}"
cmake --build build-fuzz -j "$jobs"
run_ctest --test-dir build-fuzz --output-on-failure -j "$jobs"
stage_done "build-fuzz"

echo "== all tests passed =="
