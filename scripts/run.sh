#!/usr/bin/env bash
# The main job (README). On a fresh Debian 12 machine, as root:  ./scripts/run.sh [options]
# Builds phasesync and its Bullet simulator in Release in build/, then runs the paper's
# evaluations in free mode (no harness) with the shipped frozen WFC walking policy
# (data/models/wfc_policy.safetensors, model card data/models/wfc_policy.md):
#   - the amplitude-frequency grid, 357 trials (Table III, Figs. 6-8);
#   - FC, RRC and HCA on the 40 human-clock consistency conditions (Table IV);
#   - FC continuation, FC reset and HCA on the 80 + 20 phase-reacquisition conditions (Table V);
#   - the actuator derating (HCA, all joints at 50 % torque capability for 4 s);
#   - the consistency study again with the human phase estimated end to end from two simulated
#     IMUs (--sensed-human: IMU -> CNN-Transformer reconstruction -> human-phase estimator -> HCA);
#   - the consistency study on a real human clock (--real-human: the held-out walk_5's left-leg
#     IMUs replayed through the chain with the real-data reconstructor, the recording's heel-strike
#     truth as the human clock; docs/real-data.md), 5 start instants x 2 shifts x 3 rules;
#   - the human side on the eight real TUM walk recordings in data/real/ (phasesync-real-eval:
#     the estimator on the recorded hip, the 18-channel chain, the time-based baseline, against
#     the foot heel-strike truth; docs/real-data.md), and the TUM adaptive oscillator beside it
#     when its source (../shared/data/real/tum-aries-walks/src) is present.
#   - the paper's evaluations, the derating and the sensed-human consistency again in MuJoCo
#     (--engine mujoco, the exported MJCF of data/robot/; docs/engines.md), the policy unchanged.
# It prints the tables, the acceptance check of the shipped policy (tools/check_acceptance.py,
# the 11 criteria of docs/results.md) and the sim-to-sim table, Bullet beside MuJoCo
# (tools/sim_to_sim.py). Summaries (JSON), tables, SVG figures and per-trial CSVs
# land in out/paper/{grid,consistency,reacquisition}, out/derating, out/consistency-sensed,
# out/consistency-real, out/real, out/mujoco/ and out/sim-to-sim/ (table.md, sim_to_sim.json).
# Extra options go to every phasesync-sim run (e.g. --threads 2, --seed 1, --policy file.safetensors,
# or --harness for the test rig with the feed-through policy; see
# ./build/sim/phasesync-sim consistency --help).
# PHASESYNC_NATIVE=ON builds the simulator for this machine's instruction set (-march=native:
# AVX2/FMA or AVX-512 here), which makes the recurrent actor several times cheaper. Results then
# differ from the default portable build by rounding (fused multiply-adds), so the figures in
# docs/results.md, which are the portable build's, match within the stated tolerance rather than
# bit for bit (docs/building.md).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

# Only what this job builds and runs: no Cortex-M7 toolchain or QEMU (install-deps.sh --firmware,
# which test.sh passes), and no test binaries (PHASESYNC_BUILD_TESTS=OFF also turns off the
# simulator's tests).
./scripts/install-deps.sh

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DPHASESYNC_BUILD_SIM=ON \
  -DPHASESYNC_BUILD_EXAMPLES=ON -DPHASESYNC_BUILD_TESTS=OFF -DPHASESYNC_BUILD_BENCHMARKS=OFF \
  -DPHASESYNC_BUILD_FIRMWARE=OFF "-DPHASESYNC_NATIVE=${PHASESYNC_NATIVE:-OFF}"
cmake --build build -j "${PHASESYNC_JOBS:-2}"

sim=./build/sim/phasesync-sim
"$sim" paper --no-csv --overwrite --out out/paper "$@"
"$sim" derating --no-csv --overwrite --out out/derating "$@"
"$sim" consistency --no-csv --sensed-human --overwrite --out out/consistency-sensed "$@"
"$sim" consistency --no-csv --real-human data/real/walk_5_left.csv --real-starts 5 --overwrite \
  --out out/consistency-real "$@"
./build/sim/phasesync-real-eval data/real/walk_*.csv --quiet --overwrite --out out/real
# The same policy, unchanged, in the second physics engine (docs/engines.md): the evaluations the
# acceptance reads, and the sensed-human consistency, for the sim-to-sim table below.
"$sim" paper --no-csv --engine mujoco --overwrite --out out/mujoco/paper "$@"
"$sim" derating --no-csv --engine mujoco --overwrite --out out/mujoco/derating "$@"
"$sim" consistency --no-csv --sensed-human --engine mujoco --overwrite \
  --out out/mujoco/consistency-sensed "$@"
for dir in paper/grid paper/consistency paper/reacquisition derating consistency-sensed \
  consistency-real real; do
  echo
  cat "out/$dir/table.md"
done
# The interpreter whose packages install-deps.sh installed (python3-numpy, python3-scipy), not
# whichever python3 comes first on PATH.
python=/usr/bin/python3
if [ -x "$python" ]; then
  echo
  "$python" tools/tum_oscillator_baseline.py data/real/walk_*.csv --summary out/real/summary.json \
    --json out/real/tum_oscillator.json || true
fi
mkdir -p out/acceptance
ln -sfn ../paper/grid out/acceptance/grid
ln -sfn ../paper/consistency out/acceptance/consistency
ln -sfn ../paper/reacquisition out/acceptance/reacquisition
ln -sfn ../derating out/acceptance/derating
if [ -x "$python" ]; then
  echo
  echo "Acceptance (free mode, shipped policy):"
  "$python" tools/check_acceptance.py out/acceptance --json out/acceptance/acceptance.json || true
fi
# Sim-to-sim: each engine's outputs laid out as check_acceptance reads them.
for engine in bullet mujoco; do
  mkdir -p "out/sim-to-sim/$engine"
done
for study in grid consistency reacquisition; do
  ln -sfn "../../paper/$study" "out/sim-to-sim/bullet/$study"
  ln -sfn "../../mujoco/paper/$study" "out/sim-to-sim/mujoco/$study"
done
ln -sfn ../../derating out/sim-to-sim/bullet/derating
ln -sfn ../../consistency-sensed out/sim-to-sim/bullet/consistency-sensed
ln -sfn ../../mujoco/derating out/sim-to-sim/mujoco/derating
ln -sfn ../../mujoco/consistency-sensed out/sim-to-sim/mujoco/consistency-sensed
if [ -x "$python" ]; then
  echo
  echo "Sim-to-sim (the shipped policy unchanged, Bullet beside MuJoCo; docs/engines.md):"
  "$python" tools/sim_to_sim.py bullet=out/sim-to-sim/bullet mujoco=out/sim-to-sim/mujoco \
    --json out/sim-to-sim/sim_to_sim.json --md out/sim-to-sim/table.md || true
fi
