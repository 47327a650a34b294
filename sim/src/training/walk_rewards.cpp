// The rewards of the walking environment (Section V-C, Table II): the weighted terms of one
// control step and their names, and the amplitude distance the ACC curriculum grows.
#include <algorithm>
#include <cmath>

#include "phasesync_sim/training/walk_env.hpp"

namespace phasesync_sim {

namespace {

constexpr const char* kRewardTermNames[kNumRewardTerms] = {"body_position",
                                                           "body_orientation",
                                                           "body_linear_velocity",
                                                           "body_angular_velocity",
                                                           "joint_tracking",
                                                           "action_rate",
                                                           "saturation",
                                                           "joint_limit",
                                                           "contact",
                                                           "torque",
                                                           "power"};

double wrap_angle(double a) noexcept {
  return std::remainder(a, 2.0 * kPi);
}
double clip01(double x) noexcept {
  return std::clamp(x, 0.0, 1.0);
}
double kernel(double e, double sigma) noexcept {
  return std::exp(-e / (sigma * sigma));
}

}  // namespace

const char* reward_term_name(int term) noexcept {
  return term >= 0 && term < kNumRewardTerms ? kRewardTermNames[term] : "?";
}
const char* reward_term_name(RewardTerm term) noexcept {
  return reward_term_name(int(term));
}

double RewardTerms::total() const noexcept {
  double s = 0;
  for (double v : value) s += v;
  return s;
}

double amplitude_distance(const phasesync::AmplitudeScales<double>& s,
                          const CurriculumConfig& c) noexcept {
  return std::max({std::fabs(s.hip - 1.0) / c.hip_scale_half_range,
                   std::fabs(s.knee - 1.0) / c.knee_scale_half_range,
                   std::fabs(s.ankle - 1.0) / c.ankle_scale_half_range});
}

RewardTerms evaluate_rewards(const RewardConfig& c, const ExoSim& sim,
                             const phasesync::ReferenceFrame<double>& reference,
                             const JointVector& action, const JointVector& previous_action,
                             double action_clip) {
  using phasesync::kNumBodies;
  using phasesync::kNumJoints;
  RewardTerms r;
  auto set = [&r](RewardTerm t, double v) { r.value[std::size_t(t)] = v; };
  const BodyStates bodies = sim.body_states();
  const BodyStates& ref = reference.bodies;

  double e_pos = 0, e_ori = 0, e_lin = 0, e_ang = 0;
  for (int b = 0; b < kNumBodies; ++b) {
    const BodyState& x = bodies[std::size_t(b)];
    const BodyState& y = ref[std::size_t(b)];
    if (b > 0) {
      const Vec3 rel = x.position_m - bodies[0].position_m;
      const Vec3 ref_rel = y.position_m - ref[0].position_m;
      e_pos += (Vec3(rel.x(), 0, rel.z()) - Vec3(ref_rel.x(), 0, ref_rel.z())).squaredNorm();
    }
    e_ori += std::pow(
        wrap_angle(pitch_from_quaternion(x.orientation) - pitch_from_quaternion(y.orientation)), 2);
    const Vec3 dv = x.linear_velocity_mps - y.linear_velocity_mps;
    e_lin += dv.x() * dv.x() + dv.z() * dv.z();
    e_ang += std::pow(x.angular_velocity_radps.y() - y.angular_velocity_radps.y(), 2);
  }
  e_pos = e_pos / double(kNumBodies - 1) +
          std::pow(bodies[0].position_m.z() - ref[0].position_m.z(), 2);
  set(RewardTerm::BodyPosition, c.body_position_weight * kernel(e_pos, c.body_position_sigma_m));
  set(RewardTerm::BodyOrientation,
      c.body_orientation_weight * kernel(e_ori / kNumBodies, c.body_orientation_sigma_rad));
  set(RewardTerm::BodyLinearVelocity,
      c.body_linear_velocity_weight * kernel(e_lin / kNumBodies, c.body_linear_velocity_sigma_mps));
  set(RewardTerm::BodyAngularVelocity,
      c.body_angular_velocity_weight *
          kernel(e_ang / kNumBodies, c.body_angular_velocity_sigma_radps));

  const JointVector q = sim.joint_positions();
  const Model& model = sim.model();
  double e_joint = 0, w_sum = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    const int group = j / 2;  // hip 0-1, knee 2-3, ankle 4-5
    const double w = group == 0 ? c.hip_weight : group == 1 ? c.knee_weight : c.ankle_weight;
    e_joint += w * std::pow(q[j] - reference.joint_position_rad[j], 2);
    w_sum += w;
  }
  set(RewardTerm::JointTracking, c.joint_tracking_weight * kernel(e_joint / std::max(w_sum, 1e-12),
                                                                  c.joint_tracking_sigma_rad));

  // Penalties, each a cost normalized to [0, 1].
  const double bound = std::max(action_clip, 1e-12);
  const JointVector a = clip_action(action, bound);
  const JointVector a_prev = clip_action(previous_action, bound);
  set(RewardTerm::ActionRate,
      -c.action_rate_weight *
          clip01((a - a_prev).squaredNorm() / kNumJoints / std::max(c.action_rate_scale, 1e-12)));
  double sat = 0, lim = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    sat += clip01((std::fabs(a[j]) / bound - c.saturation_threshold) /
                  std::max(1.0 - c.saturation_threshold, 1e-12));
    const double distance =
        std::min(q[j] - model.joint_lower_rad[j], model.joint_upper_rad[j] - q[j]);
    lim +=
        clip01((c.joint_limit_margin_rad - distance) / std::max(c.joint_limit_margin_rad, 1e-12));
  }
  set(RewardTerm::Saturation, -c.saturation_weight * sat / kNumJoints);
  set(RewardTerm::JointLimit, -c.joint_limit_weight * lim / kNumJoints);
  const FallStatus& fall = sim.fall_status();
  set(RewardTerm::Contact,
      -c.contact_weight * (fall.fallen && fall.reason == FallReason::NonFootContact ? 1.0 : 0.0));

  const StepRecord& rec = sim.last_step();
  double torque = 0, power = 0;
  for (int k = 0; k < kSubsteps; ++k) {
    double p = 0;
    for (int j = 0; j < kNumJoints; ++j) {
      const double tau = rec.torque_Nm[std::size_t(k)][j];
      const double stall = model.actuators[std::size_t(j / 2)].stall_torque_Nm;
      torque += std::pow(tau / stall, 2);
      p += std::max(0.0, tau * rec.velocity_radps[std::size_t(k)][j]);
    }
    power += p;
  }
  set(RewardTerm::Torque, -c.torque_weight * clip01(torque / (kSubsteps * kNumJoints)));
  set(RewardTerm::Power,
      -c.power_weight * clip01(power / kSubsteps / std::max(c.power_scale_W, 1e-12)));
  return r;
}

}  // namespace phasesync_sim
