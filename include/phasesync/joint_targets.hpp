// Action -> joint position targets (Section VI-F, Eq. 7), with the action bound:
//
//   q_des = clip(q0 + s_a * clip(a, -b_a, b_a), q_min, q_max)
//
// q0 is the model's neutral pose, s_a the action scale (0.5 rad, paper::kActionScaleRad), b_a the
// bound the policy was trained with (paper::kActionClip; kLegacyActionClip for files that do not
// record one) and [q_min, q_max] the joint limits. A non-finite action component maps to 0, i.e.
// to q0 on that joint, so no NaN ever reaches the joint controller. Real-time: noexcept, no heap,
// float and double. The simulator (sim/include/phasesync_sim/physics/actuator.hpp) calls these
// functions.
#pragma once

#include <cmath>

#include "phasesync/exoskeleton_model.hpp"
#include "phasesync/paper_defaults.hpp"
#include "phasesync/result.hpp"

namespace phasesync {

template <typename S>
struct JointTargetMap {
  JointVector<S> neutral_pose_rad = JointVector<S>::Zero();  // q0
  JointVector<S> joint_lower_rad = JointVector<S>::Constant(S(-1));
  JointVector<S> joint_upper_rad = JointVector<S>::Constant(S(1));
  S action_scale_rad = S(paper::kActionScaleRad);  // s_a
  S action_clip = S(paper::kActionClip);           // b_a

  // q0 and the limits from the robot model (exoskeleton_model.hpp).
  static JointTargetMap from_model(const ExoskeletonModel<S>& model,
                                   S action_clip_bound = S(paper::kActionClip),
                                   S action_scale = S(paper::kActionScaleRad)) noexcept {
    JointTargetMap m;
    m.neutral_pose_rad = model.neutral_pose_rad;
    m.joint_lower_rad = model.joint_lower_rad;
    m.joint_upper_rad = model.joint_upper_rad;
    m.action_scale_rad = action_scale;
    m.action_clip = action_clip_bound;
    return m;
  }

  Validation validate() const noexcept {
    if (!neutral_pose_rad.allFinite() || !joint_lower_rad.allFinite() ||
        !joint_upper_rad.allFinite()) {
      return {Result::ErrorInvalidConfig, "joint targets: pose and limits must be finite"};
    }
    if (!(joint_lower_rad.array() <= joint_upper_rad.array()).all()) {
      return {Result::ErrorInvalidConfig, "joint targets: lower limit above upper limit"};
    }
    if (!(action_scale_rad > S(0)) || !std::isfinite(action_scale_rad)) {
      return {Result::ErrorInvalidConfig, "joint targets: action scale must be finite and > 0"};
    }
    if (!(action_clip >= S(paper::kMinActionClip)) || !(action_clip <= S(paper::kMaxActionClip))) {
      return {Result::ErrorInvalidConfig, "joint targets: action clip must be in [0.01, 100]"};
    }
    return {};
  }
};

namespace detail {
template <typename S>
constexpr S clamp_value(S x, S lo, S hi) noexcept {
  // The order of std::clamp: lo if x < lo, else hi if hi < x, else x.
  return x < lo ? lo : (hi < x ? hi : x);
}
}  // namespace detail

// clip(a, -bound, bound) per joint; a non-finite component maps to 0 (the neutral pose).
template <typename S>
JointVector<S> clip_action(const JointVector<S>& action, S bound) noexcept {
  JointVector<S> a;
  for (int j = 0; j < kNumJoints; ++j) {
    a[j] = std::isfinite(action[j]) ? detail::clamp_value(action[j], -bound, bound) : S(0);
  }
  return a;
}

// Eq. 7 with the action bound of the map.
template <typename S>
JointVector<S> action_to_joint_targets(const JointTargetMap<S>& map,
                                       const JointVector<S>& action) noexcept {
  const JointVector<S> a = clip_action(action, map.action_clip);
  JointVector<S> q_des;
  for (int j = 0; j < kNumJoints; ++j) {
    q_des[j] = detail::clamp_value(map.neutral_pose_rad[j] + map.action_scale_rad * a[j],
                                   map.joint_lower_rad[j], map.joint_upper_rad[j]);
  }
  return q_des;
}

// Inverse of Eq. 7 without the joint-limit clip: the action that asks for q_des (a reference
// feed-through policy), clipped to the bound.
template <typename S>
JointVector<S> joint_targets_to_action(const JointTargetMap<S>& map,
                                       const JointVector<S>& q_des) noexcept {
  JointVector<S> a = (q_des - map.neutral_pose_rad) / map.action_scale_rad;
  return a.cwiseMax(-map.action_clip).cwiseMin(map.action_clip);
}

}  // namespace phasesync
