// The true body states (read from the engine once per state) and the sensors a policy sees:
// encoders and torso IMU with the episode's bias, per-reading noise and delay.
#include "exo_sim_impl.hpp"

#include <cstddef>

namespace phasesync_sim {

using namespace exo_detail;

const BodyStates& ExoSim::Impl::bodies() const {
  if (!bodies_cache) bodies_cache = engine->bodies();
  return *bodies_cache;
}

SensorReading ExoSim::Impl::make_reading() {
  const DomainRandomization& dr = cfg.randomization;
  SensorReading s;
  s.time_s = time_s;
  s.joint_position_rad = q() + episode.encoder_bias_rad;
  s.joint_velocity_radps = qd();
  if (dr.encoder_noise)
    for (int j = 0; j < kNumJoints; ++j) {
      s.joint_position_rad[j] += rng.normal(dr.encoder_position_noise_rad);
      s.joint_velocity_radps[j] += rng.normal(dr.encoder_velocity_noise_radps);
    }
  const BodyState torso = bodies()[0];
  double pitch_error = episode.imu_pitch_bias_rad;
  Vec3 gyro =
      torso.orientation.conjugate() * torso.angular_velocity_radps + episode.gyro_bias_radps;
  if (dr.imu_noise) {
    pitch_error += rng.normal(dr.imu_pitch_noise_rad);
    for (int a = 0; a < 3; ++a) gyro[a] += rng.normal(dr.gyro_noise_radps);
  }
  s.imu_orientation = (torso.orientation * phasesync::pitch_quaternion(pitch_error)).normalized();
  s.imu_angular_velocity_radps = gyro;
  return s;
}

void ExoSim::Impl::push_reading() {
  sensor_head = (sensor_head + 1) % static_cast<int>(sensor_ring.size());
  sensor_ring[static_cast<std::size_t>(sensor_head)] = make_reading();
}

const SensorReading& ExoSim::Impl::delayed_reading() const {
  const int n = static_cast<int>(sensor_ring.size());
  const int i = ((sensor_head - episode.sensing_delay_steps) % n + n) % n;
  return sensor_ring[static_cast<std::size_t>(i)];
}

}  // namespace phasesync_sim
