// Raw physics throughput of ExoSim: physics substeps per second (240 Hz steps) for a walking-like
// rollout in free mode (reset after each fall) and in harness mode, for every engine of the build
// in the same run (docs/engines.md). solver_iterations is Bullet's; MuJoCo keeps the MJCF's solver.
// Usage: phasesync_sim_bench_physics [simulated_seconds=60] [solver_iterations=20] [engine=all]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "phasesync_sim/physics/exo_sim.hpp"

namespace {

double run(phasesync_sim::Engine engine, bool harness, double sim_seconds, int iterations) {
  phasesync_sim::SimConfig cfg;
  cfg.engine = engine;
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
  const std::string only = argc > 3 ? argv[3] : "all";
  if (only != "all" && !phasesync_sim::parse_engine(only)) {
    std::fprintf(stderr, "engine: expected all, bullet or mujoco, got '%s'\n", only.c_str());
    return 2;
  }
  std::printf("solver iterations %d (Bullet), %.0f s simulated per mode\n", iterations, seconds);
  for (const phasesync_sim::Engine engine : phasesync_sim::kEngines) {
    if (!phasesync_sim::engine_available(engine)) continue;
    if (only != "all" && only != phasesync_sim::engine_name(engine)) continue;
    run(engine, false, 2.0, iterations);  // warm-up
    const double free_rate = run(engine, false, seconds, iterations);
    const double harness_rate = run(engine, true, seconds, iterations);
    std::printf(
        "%-6s physics substeps/s (240 Hz steps): free %.0f (%.0fx real time), harness %.0f "
        "(%.0fx)\n",
        phasesync_sim::engine_name(engine), free_rate, free_rate / 240.0, harness_rate,
        harness_rate / 240.0);
  }
  return 0;
}
