#!/usr/bin/env bash
# The main job (README). On a fresh Debian 12 machine, as root:  ./scripts/run.sh [options]
# Builds phasesync and its Bullet simulator in Release in build/, then runs the simulated timing
# comparison of the paper (Section VIII-C): FC, RRC and HCA on the 40 human-clock consistency
# conditions (Table IV), and FC continuation, FC reset and HCA on the 80 + 20 phase-reacquisition
# conditions (Table V), and then the consistency study again with the human phase estimated end to
# end from two simulated IMUs (--sensed-human: IMU -> CNN-Transformer reconstruction -> human-phase
# estimator -> HCA; docs/results.md). It prints the three tables; summaries, per-rollout CSVs and
# SVG figures land in out/consistency, out/reacquisition and out/consistency-sensed.
#
# Until the trained walking policy ships (issue 4) the exoskeleton is driven by the reference
# feed-through policy in harness mode: a test rig that carries the body, not walking. Extra
# options go to both phasesync-sim runs (e.g. --threads 2, --seed 1, --policy file.safetensors;
# see ./build/sim/phasesync-sim consistency --help).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

./scripts/install-deps.sh

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DPHASESYNC_BUILD_SIM=ON \
  -DPHASESYNC_BUILD_EXAMPLES=ON -DPHASESYNC_BUILD_TESTS=OFF -DPHASESYNC_BUILD_BENCHMARKS=OFF
cmake --build build -j "${PHASESYNC_JOBS:-2}"

sim=./build/sim/phasesync-sim
for study in consistency reacquisition; do
  "$sim" "$study" --harness --no-csv --out "out/$study" "$@"
done
"$sim" consistency --harness --no-csv --sensed-human --out out/consistency-sensed "$@"
for dir in consistency reacquisition consistency-sensed; do
  echo
  cat "out/$dir/table.md"
done
