// ExoSim's private state (ExoSim::Impl), the engine-neutral part of the simulator, shared by the
// files that implement it, one concern each:
//   exo_randomization.cpp  the episode's domain randomization (Section VII-B)
//   exo_physics_step.cpp   one substep: PD torque, envelope, harness, push, contacts, falls
//   exo_state.cpp          the true state and the sensors (bias, noise, delay)
//   exo_sim.cpp            the ExoSim interface on top of these
// The physics itself is a PhysicsEngine (physics_engine.hpp: bullet/ or mujoco/, chosen by
// SimConfig::engine); this header includes no engine.
#pragma once

#include <array>
#include <memory>
#include <optional>

#include "phasesync_sim/physics/exo_sim.hpp"
#include "physics_engine.hpp"

namespace phasesync_sim {

struct ExoSim::Impl {
  SimConfig cfg;
  Rng rng;

  // The world, rebuilt at every reset so that no cache survives from one episode to the next.
  std::unique_ptr<exo_detail::PhysicsEngine> engine;

  // Episode.
  EpisodeParameters episode;
  std::array<Vec3, phasesync::kNumBodies> com_m{};  // realized COM offsets in the body frames
  double time_s = 0.0;
  long steps = 0;
  JointVector capability = JointVector::Ones();
  Vec3 pending_push_Ns = Vec3::Zero();
  double next_random_push_s = 0.0;
  double harness_x_anchor_m = 0.0;
  FallStatus fall;
  StepRecord record;
  std::array<FootContact, 2> feet{};
  std::array<SensorReading, kMaxSensingDelaySteps + 1> sensor_ring{};
  int sensor_head = 0;
  // bodies() of the current state, computed once: a control step reads it about six times
  // (sensors, IMU truth, observations, rewards), and each call walks every link's chain to the
  // base three times. Cleared wherever the state or the COM offsets change: set_state(),
  // substep(), build_world() and sample_episode().
  mutable std::optional<BodyStates> bodies_cache;

  explicit Impl(const SimConfig& c)
      : cfg(c), rng(c.seed), engine(exo_detail::make_physics_engine(c)) {
    record.commanded_torque_Nm.fill(JointVector::Zero());
    record.torque_Nm.fill(JointVector::Zero());
    record.position_rad.fill(JointVector::Zero());
    record.velocity_radps.fill(JointVector::Zero());
  }

  // ---- the world (the engine)
  void build_world() {
    engine->build(cfg, episode, com_m);
    bodies_cache.reset();
  }
  void set_state(const RootState& root, const JointVector& q, const JointVector& qd) {
    engine->set_state(root, q, qd);
    bodies_cache.reset();
  }

  // ---- the episode's randomization (exo_randomization.cpp)
  void sample_episode();

  // ---- true state and sensors (exo_state.cpp)
  JointVector q() const { return engine->q(); }
  JointVector qd() const { return engine->qd(); }
  RootState root() const { return engine->root(); }
  const BodyStates& bodies() const;  // cached in bodies_cache
  SensorReading make_reading();
  void push_reading();
  const SensorReading& delayed_reading() const;

  // ---- one physics substep (exo_physics_step.cpp)
  exo_detail::RootForce harness_force() const;
  void substep(int k, const JointVector& q_des, const Vec3& push_force_N);
  void scan_contacts();
  void check_falls();
};

}  // namespace phasesync_sim
