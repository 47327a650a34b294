// The true state read back from Bullet (its link COM frames converted to the library's body frames
// at the proximal joints) and the sensors a policy sees: encoders and torso IMU with the episode's
// bias, per-reading noise and delay.
#include "exo_sim_impl.hpp"

#include <cstddef>

namespace phasesync_sim {

using namespace exo_detail;

JointVector ExoSim::Impl::q() const {
  JointVector v;
  for (int j = 0; j < kNumJoints; ++j) v[j] = body->getJointPos(link_of_joint(j));
  return v;
}

JointVector ExoSim::Impl::qd() const {
  JointVector v;
  for (int j = 0; j < kNumJoints; ++j) v[j] = body->getJointVel(link_of_joint(j));
  return v;
}

RootState ExoSim::Impl::root() const {
  RootState r;
  r.x_m = body->getJointPos(kLinkX);
  r.z_m = body->getJointPos(kLinkZ);
  r.pitch_rad = body->getJointPos(kLinkTorso);
  r.x_velocity_mps = body->getJointVel(kLinkX);
  r.z_velocity_mps = body->getJointVel(kLinkZ);
  r.pitch_velocity_radps = body->getJointVel(kLinkTorso);
  return r;
}

const BodyStates& ExoSim::Impl::bodies() const {
  if (!bodies_cache) bodies_cache = compute_bodies();
  return *bodies_cache;
}

BodyStates ExoSim::Impl::compute_bodies() const {
  std::array<btVector3, kNumLinks + 1> omega;
  std::array<btVector3, kNumLinks + 1> vel;
  body->compTreeLinkVelocities(omega.data(), vel.data());  // link (COM) frames
  BodyStates out;
  for (int b = 0; b < kNumBodies; ++b) {
    const int link = link_of_body(b);
    const Vec3& com = com_m[static_cast<std::size_t>(b)];
    const btMatrix3x3 basis = body->localFrameToWorld(link, btMatrix3x3::getIdentity());
    Eigen::Matrix3d r;
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) r(i, k) = basis[i][k];
    const Vec3 com_world = to_eigen(body->localPosToWorld(link, btVector3(0, 0, 0)));
    const Vec3 w = r * to_eigen(omega[static_cast<std::size_t>(link + 1)]);
    const Vec3 v_com = r * to_eigen(vel[static_cast<std::size_t>(link + 1)]);
    BodyState& s = out[static_cast<std::size_t>(b)];
    const Vec3 com_to_origin = -(r * com);
    s.position_m = com_world + com_to_origin;
    s.orientation = Quat(r).normalized();
    s.linear_velocity_mps = v_com + w.cross(com_to_origin);
    s.angular_velocity_radps = w;
  }
  return out;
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
