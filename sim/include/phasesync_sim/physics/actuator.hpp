// Actuation model of the simulator as pure functions (Section VI-F, Eq. 7; docs/actuation.md):
// the action-to-target mapping (the library's, phasesync/joint_targets.hpp), the joint PD law and
// the torque-speed envelope of the motor modules.
//
// Envelope (per joint, output side, |omega| = |joint velocity|):
//   motoring quadrant (torque and velocity of the same sign): the limit is piecewise linear through
//     (0, stall), (rated speed, rated torque) and (no-load speed, 0), and 0 beyond no-load speed;
//   braking quadrant (torque opposes velocity, or velocity 0): the limit is the stall torque.
// A capability factor c in [0, 1] scales the torque axis (actuator derating); speeds are unchanged.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include "phasesync/exoskeleton_model.hpp"
#include "phasesync/joint_targets.hpp"
#include "phasesync/paper_defaults.hpp"

namespace phasesync_sim {

using JointVector = phasesync::JointVector<double>;
using ActuatorParameters = phasesync::ActuatorParameters<double>;

inline constexpr double kPi = 3.14159265358979323846;

constexpr double rpm_to_radps(double rpm) noexcept {
  return rpm * (2.0 * kPi / 60.0);
}

// Bound of the actor output before Eq. 7 (phasesync::paper::kActionClip, where the choice is
// explained) and the bound of policy files that do not record theirs.
inline constexpr double kActionClip = phasesync::paper::kActionClip;
inline constexpr double kLegacyActionClip = phasesync::paper::kLegacyActionClip;

// Eq. 7 and its action bound live in the library (phasesync/joint_targets.hpp); these overloads
// take the simulator's double model and forward to it, so the simulator and a firmware build run
// the same mapping.
inline JointVector clip_action(const JointVector& action, double bound) noexcept {
  return phasesync::clip_action(action, bound);
}

// Eq. 7: q_des = clip(q0 + scale * clip(a, -bound, bound), q_min, q_max). Non-finite actions map
// to q0.
inline JointVector action_to_joint_targets(const phasesync::ExoskeletonModel<double>& model,
                                           const JointVector& action,
                                           double action_scale = phasesync::paper::kActionScaleRad,
                                           double action_clip = kActionClip) noexcept {
  return phasesync::action_to_joint_targets(
      phasesync::JointTargetMap<double>::from_model(model, action_clip, action_scale), action);
}

// Inverse of Eq. 7 without the joint-limit clip: the action that asks for q_des (used by a
// reference feed-through policy), clipped to [-bound, bound].
inline JointVector joint_targets_to_action(const phasesync::ExoskeletonModel<double>& model,
                                           const JointVector& q_des,
                                           double action_scale = phasesync::paper::kActionScaleRad,
                                           double action_clip = kActionClip) noexcept {
  return phasesync::joint_targets_to_action(
      phasesync::JointTargetMap<double>::from_model(model, action_clip, action_scale), q_des);
}

// Largest torque magnitude the module can produce while motoring at speed |omega|.
inline double motoring_torque_limit(const ActuatorParameters& p, double speed_abs_radps) noexcept {
  const double w_rated = rpm_to_radps(p.rated_speed_rpm);
  const double w_free = rpm_to_radps(p.no_load_speed_rpm);
  const double w = speed_abs_radps < 0.0 ? -speed_abs_radps : speed_abs_radps;
  if (w >= w_free) return 0.0;
  if (w <= w_rated)
    return p.stall_torque_Nm + (p.rated_torque_Nm - p.stall_torque_Nm) * w / w_rated;
  return p.rated_torque_Nm * (w_free - w) / (w_free - w_rated);
}

// Torque bound for a commanded torque at joint velocity omega: the motoring curve when the torque
// would do positive work, the stall torque when it brakes (or the joint is at rest).
inline double torque_limit(const ActuatorParameters& p, double commanded_torque_Nm,
                           double velocity_radps, double capability = 1.0) noexcept {
  const bool motoring = commanded_torque_Nm * velocity_radps > 0.0;
  const double limit = motoring ? motoring_torque_limit(p, velocity_radps) : p.stall_torque_Nm;
  return std::max(0.0, capability) * limit;
}

inline double clip_torque(const ActuatorParameters& p, double commanded_torque_Nm,
                          double velocity_radps, double capability = 1.0) noexcept {
  const double limit = torque_limit(p, commanded_torque_Nm, velocity_radps, capability);
  return std::clamp(commanded_torque_Nm, -limit, limit);
}

// Joint PD gains per joint group (hip, knee, ankle); see docs/actuation.md for the choice.
struct PdGains {
  std::array<double, 3> kp_Nm_per_rad{200.0, 150.0, 80.0};
  std::array<double, 3> kd_Nms_per_rad{5.0, 3.0, 0.55};

  double kp(int joint) const noexcept {
    return kp_Nm_per_rad[static_cast<std::size_t>(phasesync::joint_group(joint))];
  }
  double kd(int joint) const noexcept {
    return kd_Nms_per_rad[static_cast<std::size_t>(phasesync::joint_group(joint))];
  }
};

// tau = kp (q_des - q) - kd qd (explicit: evaluated on the state at the start of a substep).
inline JointVector pd_torques(const PdGains& gains, const JointVector& q_des, const JointVector& q,
                              const JointVector& qd) noexcept {
  JointVector tau;
  for (int j = 0; j < phasesync::kNumJoints; ++j)
    tau[j] = gains.kp(j) * (q_des[j] - q[j]) - gains.kd(j) * qd[j];
  return tau;
}

// The envelope applied joint by joint with the model's actuator of each joint group.
inline JointVector clip_joint_torques(const phasesync::ExoskeletonModel<double>& model,
                                      const JointVector& commanded_Nm, const JointVector& qd,
                                      const JointVector& capability) noexcept {
  JointVector tau;
  for (int j = 0; j < phasesync::kNumJoints; ++j) {
    const auto& p = model.actuators[static_cast<std::size_t>(phasesync::joint_group(j))];
    tau[j] = clip_torque(p, commanded_Nm[j], qd[j], capability[j]);
  }
  return tau;
}

}  // namespace phasesync_sim
