#!/usr/bin/env bash
# The main job (README). On a fresh Debian 12 machine, as root:  ./scripts/run.sh [options]
# Builds phasesync in Release in build/ and runs the kinematic signal test, which compares FC,
# FC reset, RRC and HCA side by side (Section VI-C) and prints their table. Options are passed to
# the example (try --help).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

./scripts/install-deps.sh

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DPHASESYNC_BUILD_EXAMPLES=ON \
  -DPHASESYNC_BUILD_TESTS=OFF -DPHASESYNC_BUILD_BENCHMARKS=OFF
cmake --build build -j "${PHASESYNC_JOBS:-2}"

main_job=./build/examples/01_kinematic_signal_test
if [ ! -x "$main_job" ]; then
  echo "run.sh: $main_job was not built (is examples/CMakeLists.txt present?)" >&2
  exit 1
fi
exec "$main_job" "$@"
