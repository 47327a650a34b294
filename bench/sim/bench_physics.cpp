// Raw physics throughput of ExoSim: physics substeps per second (240 Hz steps) for a walking-like
// rollout in free mode (reset after each fall) and in harness mode.
// Usage: phasesync_sim_bench_physics [simulated_seconds=60] [solver_iterations=20]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "phasesync_sim/physics/exo_sim.hpp"

namespace {

double run(bool harness, double sim_seconds, int iterations) {
  phasesync_sim::SimConfig cfg;
  cfg.solver_iterations = iterations;
  cfg.harness.enabled = harness;
  phasesync_sim::ExoSim sim(cfg);
  const auto& m = sim.model();
  const int steps = static_cast<int>(sim_seconds / phasesync_sim::kControlDt);
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < steps; ++i) {
    // A gait-like joint oscillation at 1 Hz (hip +-0.3, knee 0..0.6, ankle +-0.15 rad).
    const double ph = 2.0 * phasesync_sim::kPi * i * phasesync_sim::kControlDt;
    phasesync_sim::JointVector q = m.neutral_pose_rad;
    for (int s = 0; s < 2; ++s) {
      const double p = ph + s * phasesync_sim::kPi;
      q[0 + s] += 0.3 * std::sin(p);
      q[2 + s] += 0.3 * (1.0 - std::cos(p));
      q[4 + s] += 0.15 * std::sin(p);
    }
    sim.step(q);
    if (sim.fallen()) sim.reset_standing();
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return steps * phasesync_sim::kSubsteps / wall;
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 60.0;
  const int iterations = argc > 2 ? std::atoi(argv[2]) : 20;
  run(false, 2.0, iterations);  // warm-up
  const double free_rate = run(false, seconds, iterations);
  const double harness_rate = run(true, seconds, iterations);
  std::printf("solver iterations %d, %.0f s simulated per mode\n", iterations, seconds);
  std::printf(
      "physics substeps/s (240 Hz steps): free %.0f (%.0fx real time), harness %.0f (%.0fx)\n",
      free_rate, free_rate / 240.0, harness_rate, harness_rate / 240.0);
  return 0;
}
