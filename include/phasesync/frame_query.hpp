// Synchronized frame query (Section VI-D, Eq. 6).
//
// The cursor selects the two adjacent frames of the chosen variant. Joint positions and velocities
// are interpolated linearly, body orientations by shortest-path normalized interpolation (nlerp;
// slerp on request), and every velocity is multiplied by the effective playback scale
// s_omega (1 + delta), the same factor that advances the cursor (Eq. 2), so positions and
// velocities stay consistent. Across the cycle boundary frame N-1 is followed by frame 0 of the
// next cycle, shifted forward by the variant's stride, so the query is seamless.
#pragma once

#include <cmath>

#include "phasesync/detail/inline.hpp"
#include "phasesync/motion_bank.hpp"
#include "phasesync/phase_cursor.hpp"
#include "phasesync/result.hpp"

namespace phasesync {

enum class QuaternionInterpolation : int { Nlerp = 0, Slerp = 1 };

// A reference frame as delivered to the controller.
template <typename S>
struct ReferenceFrame {
  PhaseCursor<S> cursor{};
  S phase_cycles = S(0);    // wrapped phase of the cursor, [0, 1)
  S playback_scale = S(1);  // s_omega (1 + delta) applied to all velocities
  JointVector<S> joint_position_rad = JointVector<S>::Zero();
  JointVector<S> joint_velocity_radps = JointVector<S>::Zero();
  Quat<S> torso_orientation = Quat<S>::Identity();
  BodyStates<S> bodies{};
};

namespace detail {

// Splits a cursor into the lower frame index, the upper one and the weight of the upper one.
template <typename S>
struct FramePair {
  int lower;
  int upper;
  S weight;    // in [0, 1)
  bool wraps;  // upper is frame 0 of the next cycle
};

template <typename S>
PHASESYNC_ALWAYS_INLINE FramePair<S> frame_pair(S frame, int n) noexcept {
  S fl = std::floor(frame);
  int i = static_cast<int>(fl);
  S w = frame - fl;
  // frame is in [0, n) for a normalized cursor; local estimator queries reach at most a fraction of
  // a cycle outside it. The integer division only runs then (it dominated the estimator's cost).
  if (i < 0 || i >= n) {
    i %= n;
    if (i < 0) i += n;
  }
  const int j = i + 1 == n ? 0 : i + 1;
  return {i, j, w, j == 0};
}

// frame_pair() for the estimator's local positions, a fraction of a cycle around a normalized
// cursor (in [-n, 2n)): the same split without a branch, so that the 29 candidates of a step
// overlap in the core (issue 17). floor() is the truncation minus one where that rounded up, exact
// for |frame| < 2^30; one turn added or taken back wraps the index as i % n did. Anything else
// (never from the estimator) takes frame_pair().
template <typename S>
PHASESYNC_ALWAYS_INLINE FramePair<S> local_frame_pair(S frame, int n) noexcept {
  const S limit = static_cast<S>(n);
  if (!(frame >= -limit && frame < S(2) * limit)) return frame_pair(frame, n);
  int i = static_cast<int>(frame);
  i -= static_cast<int>(static_cast<S>(i) > frame);
  const S w = frame - static_cast<S>(i);
  i += i < 0 ? n : 0;
  i -= i >= n ? n : 0;
  const int j = i + 1 == n ? 0 : i + 1;
  return {i, j, w, j == 0};
}

template <typename S>
PHASESYNC_ALWAYS_INLINE Quat<S> shortest_nlerp(const Quat<S>& a, Quat<S> b, S w) noexcept {
  if (a.coeffs().dot(b.coeffs()) < S(0)) b.coeffs() = -b.coeffs();
  Quat<S> r;
  r.coeffs() = (S(1) - w) * a.coeffs() + w * b.coeffs();
  r.normalize();
  return r;
}

}  // namespace detail

// Joint-only query at an arbitrary (local, possibly outside [0, N)) frame position: what the
// robot-phase estimator needs 29 times per step. No validation; the caller guarantees a valid
// variant and a finite position.
template <typename S>
void interpolate_joints(const MotionBankView<S>& bank, int variant, S frame_position,
                        S playback_scale, JointVector<S>& q_rad,
                        JointVector<S>& qd_radps) noexcept {
  const auto p = detail::frame_pair(frame_position, bank.frames_per_cycle());
  const MotionFrame<S>& a = bank.frame(variant, p.lower);
  const MotionFrame<S>& b = bank.frame(variant, p.upper);
  const S w0 = S(1) - p.weight;
  q_rad = w0 * a.joint_position_rad + p.weight * b.joint_position_rad;
  qd_radps = playback_scale * (w0 * a.joint_velocity_radps + p.weight * b.joint_velocity_radps);
}

namespace detail {

// The body of query_frame() without its checks, for callers that have validated the variant, the
// cursor (normalized, finite) and the playback scale: the synchronizer queries three frames per
// step (Eq. 6) after one validation of its input. `Interpolate` is the quaternion interpolation,
// chosen once per frame instead of per quaternion (8 per frame), so that the nlerp is inlined
// into the body loop (issue 17: it was an out-of-line call, 16 % of a step).
template <typename S, typename Interpolate>
PHASESYNC_ALWAYS_INLINE void interpolate_frame(const MotionBankView<S>& bank, int variant,
                                               const PhaseCursor<S>& cursor, S playback_scale,
                                               ReferenceFrame<S>& out,
                                               Interpolate interpolate) noexcept {
  const int n = bank.frames_per_cycle();
  const auto p = frame_pair(cursor.frame, n);
  const MotionFrame<S>& a = bank.frame(variant, p.lower);
  const MotionFrame<S>& b = bank.frame(variant, p.upper);
  const S w1 = p.weight;
  const S w0 = S(1) - w1;
  const S stride = bank.variant(variant).stride_length_m;
  // Forward offset of each frame: whole cycles done, plus one more stride if b is in the next one.
  const S x_a = static_cast<S>(cursor.cycle) * stride;
  const S x_b = x_a + (p.wraps ? stride : S(0));
  const S x_offset = w0 * x_a + w1 * x_b;  // the same for every body

  out.cursor = cursor;
  out.phase_cycles = cursor.phase_cycles(n);
  out.playback_scale = playback_scale;
  out.joint_position_rad = w0 * a.joint_position_rad + w1 * b.joint_position_rad;
  out.joint_velocity_radps =
      playback_scale * (w0 * a.joint_velocity_radps + w1 * b.joint_velocity_radps);
  for (int k = 0; k < kNumBodies; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const BodyState<S>& ba = a.bodies[i];
    const BodyState<S>& bb = b.bodies[i];
    BodyState<S>& o = out.bodies[i];
    o.position_m = w0 * ba.position_m + w1 * bb.position_m;
    o.position_m.x() += x_offset;
    o.orientation = interpolate(ba.orientation, bb.orientation, w1);
    o.linear_velocity_mps =
        playback_scale * (w0 * ba.linear_velocity_mps + w1 * bb.linear_velocity_mps);
    o.angular_velocity_radps =
        playback_scale * (w0 * ba.angular_velocity_radps + w1 * bb.angular_velocity_radps);
  }
  out.torso_orientation = interpolate(a.torso_orientation, b.torso_orientation, w1);
}

template <typename S>
void interpolate_frame(const MotionBankView<S>& bank, int variant, const PhaseCursor<S>& cursor,
                       S playback_scale, ReferenceFrame<S>& out,
                       QuaternionInterpolation mode) noexcept {
  if (mode == QuaternionInterpolation::Slerp) {
    // Eigen's slerp already takes the shortest path.
    interpolate_frame(bank, variant, cursor, playback_scale, out,
                      [](const Quat<S>& a, const Quat<S>& b, S w) { return a.slerp(w, b); });
  } else {
    interpolate_frame(
        bank, variant, cursor, playback_scale, out,
        [](const Quat<S>& a, const Quat<S>& b, S w) { return shortest_nlerp(a, b, w); });
  }
}

}  // namespace detail

// Full synchronized frame query (Eq. 6) at a cursor, with all velocities scaled by
// playback_scale = s_omega (1 + delta).
template <typename S>
Result query_frame(const MotionBankView<S>& bank, int variant, const PhaseCursor<S>& cursor,
                   S playback_scale, ReferenceFrame<S>& out,
                   QuaternionInterpolation mode = QuaternionInterpolation::Nlerp) noexcept {
  if (bank.empty()) return Result::ErrorNotInitialized;
  if (!bank.has_variant(variant)) return Result::ErrorIndexOutOfRange;
  if (!cursor.is_finite() || !is_finite(playback_scale)) return Result::ErrorNonFinite;
  const int n = bank.frames_per_cycle();
  if (cursor.frame < S(0) || cursor.frame >= static_cast<S>(n)) {
    return Result::ErrorIndexOutOfRange;
  }
  detail::interpolate_frame(bank, variant, cursor, playback_scale, out, mode);
  return Result::Ok;
}

}  // namespace phasesync
