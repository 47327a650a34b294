// The deployable 70-D actor observation (Section VI-E), built by one function that training,
// evaluation and firmware all call, so they cannot disagree. The layout is written down in
// docs/observations.md; the offsets below are its single source in code.
//
//   [0, 6)    reference joint positions minus the neutral pose q0 (current frame)
//   [6, 12)   reference joint velocities (current frame, already scaled by s_omega (1 + delta))
//   [12, 18)  reference-to-torso orientation: the first two columns, column-major, of
//             R_ref^T R_torso (R_ref = current frame torso orientation, R_torso = IMU world<-torso)
//   [18, 21)  torso angular velocity in the torso frame, rad/s
//   [21, 27)  encoder positions minus q0
//   [27, 33)  encoder velocities
//   [33, 39)  previous action a_{t-1}                                  -- the 39-D base
//   [39, 51)  preview +2 steps: q - q0 (6), q_dot (6)
//   [51, 63)  preview +5 steps: q - q0 (6), q_dot (6)
//   [63]      sin(2 pi phi_d)      [64] cos(2 pi phi_d)      (phi_d = delivered phase, cycles)
//   [65]      cadence scale s_omega
//   [66, 69)  amplitude scales hip, knee, ankle
//   [69]      desired forward speed, m/s = stride length * nominal cycle frequency * playback scale
//
// Joint order inside every 6-block is the paper's: left/right hip, left/right knee, left/right
// ankle (exoskeleton_model.hpp). Real-time: noexcept, no allocation, no I/O; float and double.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

#include "phasesync/circular_phase.hpp"
#include "phasesync/exoskeleton_model.hpp"
#include "phasesync/paper_defaults.hpp"
#include "phasesync/phase_synchronizer.hpp"
#include "phasesync/result.hpp"

namespace phasesync {

namespace actor_obs {
inline constexpr int kReferenceJointPosition = 0;
inline constexpr int kReferenceJointVelocity = 6;
inline constexpr int kReferenceToTorsoOrientation = 12;  // 6-D
inline constexpr int kTorsoAngularVelocity = 18;         // 3-D
inline constexpr int kEncoderPosition = 21;
inline constexpr int kEncoderVelocity = 27;
inline constexpr int kPreviousAction = 33;
inline constexpr int kBaseSize = 39;
// Preview k (k = 0 for +2 steps, 1 for +5 steps) starts at kPreview[k]; inside it the positions
// come first, then the velocities.
inline constexpr int kPreview[kNumPreviews] = {39, 51};
inline constexpr int kPreviewPosition = 0;
inline constexpr int kPreviewVelocity = 6;
inline constexpr int kPreviewSize = 12;
inline constexpr int kPhaseSin = 63;
inline constexpr int kPhaseCos = 64;
inline constexpr int kCadenceScale = 65;
inline constexpr int kAmplitudeScales = 66;  // hip, knee, ankle
inline constexpr int kDesiredSpeed = 69;
inline constexpr int kSize = 70;

static_assert(kSize == paper::kActorObservationDim, "actor observation is 70-D (Section VI-E)");
static_assert(kBaseSize == paper::kActorBaseObservationDim, "the base interface is 39-D");
static_assert(kPreviousAction + kNumJoints == kBaseSize, "base blocks tile [0, 39)");
static_assert(kPreview[0] == kBaseSize && kPreview[1] == kPreview[0] + kPreviewSize &&
                  kPhaseSin == kPreview[1] + kPreviewSize,
              "two 12-D previews follow the base");
static_assert(kPreviewVelocity + kNumJoints == kPreviewSize, "preview = position + velocity");
static_assert(kDesiredSpeed + 1 == kSize && kAmplitudeScales + 3 == kDesiredSpeed,
              "the descriptor block ends the vector");
}  // namespace actor_obs

template <typename S>
using ActorObservation = Eigen::Matrix<S, actor_obs::kSize, 1>;

template <typename S>
struct ActorObservationInput {
  // The synchronizer's output of this step: current frame, previews, delivered phase, playback
  // scale and descriptor are read from it. Must not be null; it is only read during the call.
  const SynchronizerOutput<S>* reference = nullptr;
  Quat<S> torso_orientation = Quat<S>::Identity();         // IMU, world <- torso (normalized here)
  Vec3<S> torso_angular_velocity_radps = Vec3<S>::Zero();  // in the torso frame
  JointVector<S> joint_position_rad = JointVector<S>::Zero();  // encoders
  JointVector<S> joint_velocity_radps = JointVector<S>::Zero();
  JointVector<S> previous_action = JointVector<S>::Zero();   // a_{t-1}, as sent (clipped)
  JointVector<S> neutral_pose_rad = JointVector<S>::Zero();  // q0 = model.neutral_pose_rad
  S stride_length_m = S(0);                                  // bank.variant(v).stride_length_m
  S nominal_cycle_frequency_hz = S(0);                       // bank.nominal_cycle_frequency_hz()
};

namespace detail {

template <typename S>
bool quaternion_usable(const Quat<S>& q) noexcept {
  if (!q.coeffs().allFinite()) return false;
  return q.coeffs().squaredNorm() > S(1e-12);
}

}  // namespace detail

// Fills `out` with the 70-D observation. Returns ErrorNotInitialized if input.reference is null,
// ErrorNonFinite if any field read is NaN or Inf or a quaternion has (near) zero norm; on error
// `out` is left untouched.
template <typename S>
Result build_actor_observation(const ActorObservationInput<S>& in,
                               Eigen::Matrix<S, actor_obs::kSize, 1>& out) noexcept {
  namespace o = actor_obs;
  if (in.reference == nullptr) return Result::ErrorNotInitialized;
  const SynchronizerOutput<S>& ref = *in.reference;
  const ReferenceFrame<S>& cur = ref.current;

  bool finite = cur.joint_position_rad.allFinite() && cur.joint_velocity_radps.allFinite() &&
                in.torso_angular_velocity_radps.allFinite() && in.joint_position_rad.allFinite() &&
                in.joint_velocity_radps.allFinite() && in.previous_action.allFinite() &&
                in.neutral_pose_rad.allFinite() && is_finite(ref.delivered_phase_cycles) &&
                is_finite(ref.playback_scale) && is_finite(ref.descriptor.cadence_scale) &&
                is_finite(ref.descriptor.amplitude.hip) &&
                is_finite(ref.descriptor.amplitude.knee) &&
                is_finite(ref.descriptor.amplitude.ankle) && is_finite(in.stride_length_m) &&
                is_finite(in.nominal_cycle_frequency_hz) &&
                detail::quaternion_usable(cur.torso_orientation) &&
                detail::quaternion_usable(in.torso_orientation);
  for (int k = 0; k < kNumPreviews; ++k) {
    finite = finite && ref.previews[std::size_t(k)].joint_position_rad.allFinite() &&
             ref.previews[std::size_t(k)].joint_velocity_radps.allFinite();
  }
  if (!finite) return Result::ErrorNonFinite;
  const S speed = in.stride_length_m * in.nominal_cycle_frequency_hz * ref.playback_scale;
  if (!is_finite(speed)) return Result::ErrorNonFinite;

  const JointVector<S>& q0 = in.neutral_pose_rad;
  out.template segment<kNumJoints>(o::kReferenceJointPosition) = cur.joint_position_rad - q0;
  out.template segment<kNumJoints>(o::kReferenceJointVelocity) = cur.joint_velocity_radps;

  const Eigen::Matrix<S, 3, 3> r_ref = cur.torso_orientation.normalized().toRotationMatrix();
  const Eigen::Matrix<S, 3, 3> r_torso = in.torso_orientation.normalized().toRotationMatrix();
  const Eigen::Matrix<S, 3, 3> rel = r_ref.transpose() * r_torso;
  out.template segment<3>(o::kReferenceToTorsoOrientation) = rel.col(0);
  out.template segment<3>(o::kReferenceToTorsoOrientation + 3) = rel.col(1);

  out.template segment<3>(o::kTorsoAngularVelocity) = in.torso_angular_velocity_radps;
  out.template segment<kNumJoints>(o::kEncoderPosition) = in.joint_position_rad - q0;
  out.template segment<kNumJoints>(o::kEncoderVelocity) = in.joint_velocity_radps;
  out.template segment<kNumJoints>(o::kPreviousAction) = in.previous_action;

  for (int k = 0; k < kNumPreviews; ++k) {
    const PreviewFrame<S>& p = ref.previews[std::size_t(k)];
    out.template segment<kNumJoints>(o::kPreview[k] + o::kPreviewPosition) =
        p.joint_position_rad - q0;
    out.template segment<kNumJoints>(o::kPreview[k] + o::kPreviewVelocity) = p.joint_velocity_radps;
  }

  // Wrapped first, so a long-running unwrapped phase keeps full precision in float.
  const S angle = cycles_to_rad(wrap_unit_cycles(ref.delivered_phase_cycles));
  out[o::kPhaseSin] = std::sin(angle);
  out[o::kPhaseCos] = std::cos(angle);
  out[o::kCadenceScale] = ref.descriptor.cadence_scale;
  out[o::kAmplitudeScales + 0] = ref.descriptor.amplitude.hip;
  out[o::kAmplitudeScales + 1] = ref.descriptor.amplitude.knee;
  out[o::kAmplitudeScales + 2] = ref.descriptor.amplitude.ankle;
  out[o::kDesiredSpeed] = speed;
  return Result::Ok;
}

}  // namespace phasesync
