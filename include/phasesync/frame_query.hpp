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
#include <cstddef>
#include <type_traits>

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

// A preview as delivered to the controller: the joint states of the reference frame at a future
// cursor, what the actor observes ("current and two preview joint states", Section V; two
// position/velocity pairs, 24 of the 70-D observation, Section VI-E). The synchronizer computes no
// bodies for a preview (docs/decisions.md): they were two thirds of its frame work and nothing read
// them. The whole frame at a preview's cursor is query_frame(bank, variant, p.cursor,
// p.playback_scale, frame): the same joint numbers, to the bit.
template <typename S>
struct PreviewFrame {
  PhaseCursor<S> cursor{};
  S phase_cycles = S(0);    // wrapped phase of the cursor, [0, 1)
  S playback_scale = S(1);  // s_omega (1 + delta) applied to the velocities
  JointVector<S> joint_position_rad = JointVector<S>::Zero();
  JointVector<S> joint_velocity_radps = JointVector<S>::Zero();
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
// overlap in the core. floor() is the truncation minus one where that rounded up, exact
// for |frame| < 2^30; one turn added or taken back wraps the index as i % n did. The caller
// guarantees the range (the estimator checks its first and last candidate).
template <typename S>
PHASESYNC_ALWAYS_INLINE FramePair<S> local_frame_pair(S frame, int n) noexcept {
  int i = static_cast<int>(frame);
  i -= static_cast<int>(static_cast<S>(i) > frame);
  const S w = frame - static_cast<S>(i);
  i += i < 0 ? n : 0;
  i -= i >= n ? n : 0;
  const int j = i + 1 == n ? 0 : i + 1;
  return {i, j, w, j == 0};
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

// frame_pair() of a normalized cursor (frame in [0, n)): floor is the truncation there, so the
// split needs no floor and no wrap. The same split as frame_pair().
template <typename S>
PHASESYNC_ALWAYS_INLINE FramePair<S> cursor_frame_pair(S frame, int n) noexcept {
  const int i = static_cast<int>(frame);
  const int j = i + 1 == n ? 0 : i + 1;
  return {i, j, frame - static_cast<S>(i), j == 0};
}

// A frame's joint row q* then q*_dot, and a body's velocity row v then omega: contiguous members
// (offsetof checked below), read and written as one 12- or 6-vector so that float fills whole
// packets. The operations on each scalar are those of the separate expressions.
template <typename S>
using Row12 = Eigen::Matrix<S, 2 * kNumJoints, 1>;
template <typename S>
using Row6 = Eigen::Matrix<S, 6, 1>;

// The address of member `offset` of f as a pointer to S, const when f is, taken from the whole
// object: a pointer from the first member's own data() may not reach the member after it, and GCC
// with -march=native exploited that in some inlining contexts (a -march=native build of tests/
// failed 12 synchronizer cases).
template <typename S, typename Object>
PHASESYNC_ALWAYS_INLINE auto member_scalars(Object& f, std::size_t offset) noexcept {
  using Byte = std::conditional_t<std::is_const_v<Object>, const unsigned char, unsigned char>;
  using Scalar = std::conditional_t<std::is_const_v<Object>, const S, S>;
  return reinterpret_cast<Scalar*>(reinterpret_cast<Byte*>(&f) + offset);
}

// v then omega of a body as one 6-vector.
template <typename S, typename Body>
PHASESYNC_ALWAYS_INLINE auto velocity_row(Body& b) noexcept {
  using B = std::remove_const_t<Body>;
  static_assert(
      offsetof(B, angular_velocity_radps) == offsetof(B, linear_velocity_mps) + 3 * sizeof(S),
      "v and omega are contiguous");
  using Row = std::conditional_t<std::is_const_v<Body>, const Row6<S>, Row6<S>>;
  return Eigen::Map<Row>(member_scalars<S>(b, offsetof(B, linear_velocity_mps)));
}
// q* then q*_dot of a frame as one 12-vector. Aligned loads where the frame type is packet-aligned
// and the row starts on a packet boundary (MotionFrame: always; ReferenceFrame<float>: not).
template <typename S, typename Frame>
PHASESYNC_ALWAYS_INLINE auto joint_row(Frame& f) noexcept {
  using F = std::remove_const_t<Frame>;
  static_assert(
      offsetof(F, joint_velocity_radps) == offsetof(F, joint_position_rad) + kNumJoints * sizeof(S),
      "q and q_dot are contiguous");
  constexpr int kAlignment = alignof(F) >= 16 && offsetof(F, joint_position_rad) % 16 == 0
                                 ? Eigen::Aligned16
                                 : Eigen::Unaligned;
  using Row = std::conditional_t<std::is_const_v<Frame>, const Row12<S>, Row12<S>>;
  return Eigen::Map<Row, kAlignment>(member_scalars<S>(f, offsetof(F, joint_position_rad)));
}

// The cursor, phase, playback scale and joint row of `out` (a ReferenceFrame or a PreviewFrame)
// between frames a and b with weights w0 and w1: the one code for both, so a preview's joints are
// a full query's to the bit. Velocities scaled by s_omega (1 + delta) (Eq. 6); positions by 1,
// which is exact.
template <typename S, typename Frame>
PHASESYNC_ALWAYS_INLINE void interpolate_joint_states(const MotionFrame<S>& a,
                                                      const MotionFrame<S>& b, S w0, S w1,
                                                      const PhaseCursor<S>& cursor, int n,
                                                      S playback_scale, Frame& out) noexcept {
  out.cursor = cursor;
  out.phase_cycles = cursor.phase_cycles(n);
  out.playback_scale = playback_scale;
  Row12<S> joint_scale;
  joint_scale << JointVector<S>::Ones(), JointVector<S>::Constant(playback_scale);
  joint_row<S>(out) = joint_scale.cwiseProduct(w0 * joint_row<S>(a) + w1 * joint_row<S>(b));
}

// A preview (the joint half of interpolate_frame()) under the same preconditions.
template <typename S>
void interpolate_preview(const MotionBankView<S>& bank, int variant, const PhaseCursor<S>& cursor,
                         S playback_scale, PreviewFrame<S>& out) noexcept {
  const int n = bank.frames_per_cycle();
  const auto p = cursor_frame_pair(cursor.frame, n);
  interpolate_joint_states(bank.frame(variant, p.lower), bank.frame(variant, p.upper),
                           S(1) - p.weight, p.weight, cursor, n, playback_scale, out);
}

// The body of query_frame() without its checks, for callers that have validated the variant, the
// cursor (normalized, finite) and the playback scale: the synchronizer queries its current frame
// (and, with interpolate_preview(), its two previews) after one validation of its input.
//
// Nlerp: the eight quaternions (seven bodies, torso) are blended first, then normalized
// together with one square root and one division each, as packets, instead of a square root and
// four divisions per quaternion, which queued on the one divider. q * (1 / |q|) differs from
// q / |q| by at most an ulp or so of each coefficient (the tolerance of
// tests/test_step_equivalence.cpp); every other output is the same operations as before. The
// shortest path flips the weight of b instead of b: w (-b) and (-w) b are the same number.
template <typename S>
void interpolate_frame(const MotionBankView<S>& bank, int variant, const PhaseCursor<S>& cursor,
                       S playback_scale, ReferenceFrame<S>& out,
                       QuaternionInterpolation mode) noexcept {
  const int n = bank.frames_per_cycle();
  const auto p = cursor_frame_pair(cursor.frame, n);
  const MotionFrame<S>& a = bank.frame(variant, p.lower);
  const MotionFrame<S>& b = bank.frame(variant, p.upper);
  const S w1 = p.weight;
  const S w0 = S(1) - w1;
  const S stride = bank.variant(variant).stride_length_m;
  // Forward offset of each frame: whole cycles done, plus one more stride if b is in the next one.
  const S x_a = static_cast<S>(cursor.cycle) * stride;
  const S x_b = x_a + (p.wraps ? stride : S(0));
  const S x_offset = w0 * x_a + w1 * x_b;  // the same for every body

  interpolate_joint_states(a, b, w0, w1, cursor, n, playback_scale, out);
  for (int k = 0; k < kNumBodies; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const BodyState<S>& ba = a.bodies[i];
    const BodyState<S>& bb = b.bodies[i];
    BodyState<S>& o = out.bodies[i];
    o.position_m = w0 * ba.position_m + w1 * bb.position_m;
    o.position_m.x() += x_offset;
    velocity_row<S>(o) = playback_scale * (w0 * velocity_row<S>(ba) + w1 * velocity_row<S>(bb));
  }

  auto quat = [](const MotionFrame<S>& f, int k) -> const Quat<S>& {
    return k < kNumBodies ? f.bodies[static_cast<std::size_t>(k)].orientation : f.torso_orientation;
  };
  auto target = [&out](int k) -> Quat<S>& {
    return k < kNumBodies ? out.bodies[static_cast<std::size_t>(k)].orientation
                          : out.torso_orientation;
  };
  constexpr int kQuats = kNumBodies + 1;
  if (mode == QuaternionInterpolation::Slerp) {
    // Eigen's slerp already takes the shortest path.
    for (int k = 0; k < kQuats; ++k) target(k) = quat(a, k).slerp(w1, quat(b, k));
    return;
  }
  Eigen::Matrix<S, 4, kQuats> blend;
  for (int k = 0; k < kQuats; ++k) {
    const auto& qa = quat(a, k).coeffs();
    const auto& qb = quat(b, k).coeffs();
    const S wb = qa.dot(qb) < S(0) ? -w1 : w1;
    blend.col(k) = w0 * qa + wb * qb;
  }
  Eigen::Array<S, kQuats, 1> norm2, norm;
  for (int k = 0; k < kQuats; ++k) {
    norm2(k) = blend.col(k).squaredNorm();
    // std::sqrt, correctly rounded: Eigen's packet sqrt is an approximation under its default
    // EIGEN_FAST_MATH (rsqrt and one Newton step in float, on SSE and AVX-512).
    norm(k) = std::sqrt(norm2(k));
  }
  const Eigen::Array<S, kQuats, 1> inv = norm.inverse();  // 1 / |q|, divisions in packets
  for (int k = 0; k < kQuats; ++k) {
    // Quat::normalize() leaves a zero blend as it is; so does a factor of 1.
    target(k).coeffs() = blend.col(k) * (norm2(k) > S(0) ? inv(k) : S(1));
  }
}

}  // namespace detail

// Full synchronized frame query (Eq. 6) at a cursor, with all velocities scaled by
// playback_scale = s_omega (1 + delta).
namespace detail {

// The checks of query_frame() and query_preview(): a bank, a variant in it, a finite playback
// scale and a finite, normalized cursor.
template <typename S>
Result check_frame_query(const MotionBankView<S>& bank, int variant, const PhaseCursor<S>& cursor,
                         S playback_scale) noexcept {
  if (bank.empty()) return Result::ErrorNotInitialized;
  if (!bank.has_variant(variant)) return Result::ErrorIndexOutOfRange;
  if (!cursor.is_finite() || !is_finite(playback_scale)) return Result::ErrorNonFinite;
  if (cursor.frame < S(0) || cursor.frame >= static_cast<S>(bank.frames_per_cycle())) {
    return Result::ErrorIndexOutOfRange;
  }
  return Result::Ok;
}

}  // namespace detail

template <typename S>
Result query_frame(const MotionBankView<S>& bank, int variant, const PhaseCursor<S>& cursor,
                   S playback_scale, ReferenceFrame<S>& out,
                   QuaternionInterpolation mode = QuaternionInterpolation::Nlerp) noexcept {
  if (const Result r = detail::check_frame_query(bank, variant, cursor, playback_scale);
      is_error(r)) {
    return r;
  }
  detail::interpolate_frame(bank, variant, cursor, playback_scale, out, mode);
  return Result::Ok;
}

// The joint states of query_frame() (a PreviewFrame) with the same checks: what the synchronizer
// computes for its previews, at any other cursor a caller wants to look ahead to.
template <typename S>
Result query_preview(const MotionBankView<S>& bank, int variant, const PhaseCursor<S>& cursor,
                     S playback_scale, PreviewFrame<S>& out) noexcept {
  if (const Result r = detail::check_frame_query(bank, variant, cursor, playback_scale);
      is_error(r)) {
    return r;
  }
  detail::interpolate_preview(bank, variant, cursor, playback_scale, out);
  return Result::Ok;
}

}  // namespace phasesync
