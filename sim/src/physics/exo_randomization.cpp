// The episode's domain randomization (Section VII-B), sampled at reset from the simulator's seeded
// Rng in a fixed order. See DomainRandomization in exo_sim.hpp and docs/model.md.
#include "exo_sim_impl.hpp"

#include <algorithm>

namespace phasesync_sim {

using namespace exo_detail;

void ExoSim::Impl::sample_episode() {
  const DomainRandomization& dr = cfg.randomization;
  EpisodeParameters e;
  e.static_friction = e.dynamic_friction = cfg.ground.friction;
  e.restitution = cfg.ground.restitution;
  if (dr.friction) {
    e.static_friction = rng.uniform(dr.static_friction_min, dr.static_friction_max);
    e.dynamic_friction = rng.uniform(dr.dynamic_friction_min, dr.dynamic_friction_max);
  }
  e.coulomb_friction = std::min(e.static_friction, e.dynamic_friction);
  if (dr.restitution) e.restitution = rng.uniform(dr.restitution_min, dr.restitution_max);
  if (dr.torso_com_offset)
    for (int a = 0; a < 3; ++a)
      e.torso_com_offset_m[a] =
          rng.uniform(-dr.torso_com_offset_max_m[a], dr.torso_com_offset_max_m[a]);
  if (dr.motor_zero_offset)
    for (int j = 0; j < kNumJoints; ++j)
      e.motor_zero_offset_rad[j] =
          rng.uniform(-dr.motor_zero_offset_max_rad, dr.motor_zero_offset_max_rad);
  if (dr.encoder_bias)
    for (int j = 0; j < kNumJoints; ++j)
      e.encoder_bias_rad[j] = rng.uniform(-dr.encoder_bias_max_rad, dr.encoder_bias_max_rad);
  if (dr.imu_bias) {
    e.imu_pitch_bias_rad = rng.uniform(-dr.imu_pitch_bias_max_rad, dr.imu_pitch_bias_max_rad);
    for (int a = 0; a < 3; ++a)
      e.gyro_bias_radps[a] = rng.uniform(-dr.gyro_bias_max_radps, dr.gyro_bias_max_radps);
  }
  if (dr.sensing_delay)
    e.sensing_delay_steps =
        rng.uniform_int(0, std::clamp(dr.sensing_delay_max_steps, 0, kMaxSensingDelaySteps));
  next_random_push_s =
      dr.pushes ? rng.uniform(dr.push_interval_min_s, dr.push_interval_max_s) : 0.0;
  episode = e;
  for (int b = 0; b < kNumBodies; ++b)
    com_m[static_cast<std::size_t>(b)] = cfg.model.segments[static_cast<std::size_t>(b)].com_m;
  com_m[0] += e.torso_com_offset_m;
  bodies_cache.reset();  // the body frames depend on the COM offsets
}

}  // namespace phasesync_sim
