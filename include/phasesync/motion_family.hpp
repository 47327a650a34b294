// Exact-FK motion family (Section V): amplitude variants of one source gait cycle, retargeted onto
// the exoskeleton model, and the paper's 17-variant bank (Section V, Table II).
//
// Pipeline for a variant with scales (s_h, s_k, s_a) (docs/motion-family.md gives the reasons):
//  1. joints:  q_v = q0 + s_g (q_src - q0) per bilateral group g, q0 = model.neutral_pose_rad;
//  2. root x:  x_v = (0.6 s_h + 0.4 s_k) x_src, stride likewise (Section V);
//  3. FK of the seven bodies with the source root height;
//  4. root height correction dz: the softmin-weighted (by source foot height) difference between
//     the source and the variant foot sole heights, smoothed by a periodic Gaussian and clipped to
//     +-bound; then FK again with z_v = z_src + dz;
//  5. velocities, periodic central differences f_s (y[i+1] - y[i-1]) / 2 for joints and root
//     (x unwrapped by the stride), body velocities by exact differential FK.
// The source root (x_src, z_src, pitch 0) is derived from the model by keeping the stance foot on
// the ground (derive_source_root).
//
// Set-up code: noexcept, no heap (fixed arrays sized by the bank's frame capacity), but it uses a
// few tens of kB of stack per variant (one cycle of MotionFrame). Computes in S.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include "phasesync/exoskeleton_model.hpp"
#include "phasesync/motion_bank.hpp"
#include "phasesync/paper_defaults.hpp"
#include "phasesync/result.hpp"
#include "phasesync/source_gait.hpp"

namespace phasesync {

template <typename S>
struct MotionFamilyConfig {
  S frame_rate_hz = S(paper::kFrameRateHz);  // f_s of the bank (Section III: 60 Hz)
  // Root forward displacement scale = hip_share * s_h + knee_share * s_k (Section V).
  S root_forward_hip_share = S(paper::kRootForwardHipShare);
  S root_forward_knee_share = S(paper::kRootForwardKneeShare);
  // Standard deviation, in frames, of the periodic Gaussian that smooths the height correction.
  // One frame removes the kink where the weight passes from one foot to the other in double
  // support, while keeping the stance foot within 3 mm of its source height
  // (docs/motion-family.md).
  S height_correction_smoothing_frames = S(1);
  // Safety bound on |dz|. With the paper's scale ranges the correction stays below 2 cm, so the
  // bound only catches scales far outside Table II.
  S height_correction_bound_m = S(0.06);
  // Temperature of the softmin over the two source foot heights: 5 mm makes the stance foot carry
  // > 95 % of the weight once the swing foot is 1.5 cm up (minimum toe clearance).
  S foot_softmin_temperature_m = S(0.005);

  Validation validate() const noexcept {
    const bool finite =
        is_finite(frame_rate_hz) && is_finite(root_forward_hip_share) &&
        is_finite(root_forward_knee_share) && is_finite(height_correction_smoothing_frames) &&
        is_finite(height_correction_bound_m) && is_finite(foot_softmin_temperature_m);
    if (!finite) return {Result::ErrorNonFinite, "motion family config has a NaN or Inf field"};
    if (!(frame_rate_hz > S(0))) return {Result::ErrorInvalidConfig, "frame_rate_hz must be > 0"};
    if (height_correction_smoothing_frames < S(0) || height_correction_smoothing_frames > S(8)) {
      return {Result::ErrorInvalidConfig, "height_correction_smoothing_frames must be in [0, 8]"};
    }
    if (height_correction_bound_m < S(0)) {
      return {Result::ErrorInvalidConfig, "height_correction_bound_m must be >= 0"};
    }
    if (!(foot_softmin_temperature_m > S(0))) {
      return {Result::ErrorInvalidConfig, "foot_softmin_temperature_m must be > 0"};
    }
    return {};
  }
};

// Source root trajectory (torso pitch 0 throughout): forward position x_m and height z_m per frame,
// x_m[0] = 0, and the stride (x advance over the whole cycle, wrap step N-1 -> 0 included).
template <typename S, int MaxFrames = paper::kFramesPerCycle>
struct SourceRoot {
  int frames_per_cycle = 0;
  std::array<S, MaxFrames> x_m{};
  std::array<S, MaxFrames> z_m{};
  S stride_length_m = S(0);
};

// Per-variant by-products that the tests and docs report (optional output).
template <typename S, int MaxFrames = paper::kFramesPerCycle>
struct MotionVariantDiagnostics {
  std::array<S, MaxFrames> raw_height_correction_m{};  // before smoothing and clipping
  std::array<S, MaxFrames> height_correction_m{};      // dz actually applied
  bool bound_active = false;                           // |smoothed dz| exceeded the bound
};

// Sole height of both feet (left, right) above z = 0 for a root and joint angles.
template <typename S>
std::array<S, 2> foot_sole_heights_m(const ExoskeletonModel<S>& model,
                                     const BodyStates<S>& bodies) noexcept {
  return {foot_sole_height_m(model, bodies[std::size_t(index(Body::LeftFoot))]),
          foot_sole_height_m(model, bodies[std::size_t(index(Body::RightFoot))])};
}

// Softmin weights of the two feet by height: the lower (stance) foot gets most of the weight, and
// in double support both share it smoothly.
template <typename S>
std::array<S, 2> stance_weights(const std::array<S, 2>& heights_m, S temperature_m) noexcept {
  const S lowest = std::min(heights_m[0], heights_m[1]);
  const S a = std::exp(-(heights_m[0] - lowest) / temperature_m);
  const S b = std::exp(-(heights_m[1] - lowest) / temperature_m);
  return {a / (a + b), b / (a + b)};
}

namespace detail {

template <typename S>
BodyStates<S> fk_pose(const ExoskeletonModel<S>& model, S x_m, S z_m,
                      const JointVector<S>& q) noexcept {
  RootState<S> root;
  root.x_m = x_m;
  root.z_m = z_m;
  BodyStates<S> bodies;
  forward_kinematics(model, root, q, JointVector<S>::Zero().eval(), bodies);
  return bodies;
}

// World centres of the 12 pads (left foot pads 0-5, right foot 6-11).
template <typename S>
std::array<Vec3<S>, 2 * kPadsPerFoot> pad_centers(const ExoskeletonModel<S>& model,
                                                  const BodyStates<S>& bodies) noexcept {
  std::array<Vec3<S>, 2 * kPadsPerFoot> pads;
  const int feet[2] = {index(Body::LeftFoot), index(Body::RightFoot)};
  for (int f = 0; f < 2; ++f) {
    for (int p = 0; p < kPadsPerFoot; ++p) {
      pads[std::size_t(f * kPadsPerFoot + p)] =
          pad_center_world(model, bodies[std::size_t(feet[f])], p);
    }
  }
  return pads;
}

inline int wrap_index(int i, int n) noexcept {
  return ((i % n) + n) % n;
}

// Periodic central difference of a cycle y[0..n-1] whose value grows by `period_offset` per cycle
// (the stride for x, 0 otherwise): f_s (y[i+1] - y[i-1]) / 2 with y[n] = y[0] + offset.
template <typename S, std::size_t N>
S periodic_central_difference(const std::array<S, N>& y, int i, int n, S period_offset,
                              S frame_rate_hz) noexcept {
  const S next = i + 1 < n ? y[std::size_t(i + 1)] : y[0] + period_offset;
  const S prev = i > 0 ? y[std::size_t(i - 1)] : y[std::size_t(n - 1)] - period_offset;
  return (next - prev) * frame_rate_hz * S(0.5);
}

}  // namespace detail

// Derives the source root from the model (Section V needs a root trajectory; the source holds
// joint angles only). Height: z(i) = -(lowest sole point of either foot relative to the root), so
// the lower foot touches z = 0. Forward: between frames i and i+1 (wrapping N-1 -> 0) the pad of
// either foot that is lowest over both frames (smallest sum of world heights) is pinned, so the
// root advances by minus that pad's forward motion relative to the root. x(0) = 0; the stride is
// the sum of all N steps.
template <typename S, int MaxFrames>
Validation derive_source_root(const ExoskeletonModel<S>& model,
                              const SourceGait<S, MaxFrames>& source,
                              SourceRoot<S, MaxFrames>& out) noexcept {
  const int n = source.frames_per_cycle;
  if (n < 3 || n > MaxFrames) {
    return {Result::ErrorIndexOutOfRange, "source gait frames_per_cycle outside [3, capacity]"};
  }
  for (int i = 0; i < n; ++i) {
    if (!source.frame(i).allFinite()) {
      return {Result::ErrorNonFinite, "source gait has a NaN or Inf joint angle"};
    }
  }
  SourceRoot<S, MaxFrames> r;
  r.frames_per_cycle = n;
  for (int i = 0; i < n; ++i) {
    const std::array<S, 2> h =
        foot_sole_heights_m(model, detail::fk_pose(model, S(0), S(0), source.frame(i)));
    r.z_m[std::size_t(i)] = -std::min(h[0], h[1]);
  }
  S x = S(0);
  for (int i = 0; i < n; ++i) {
    const int j = detail::wrap_index(i + 1, n);
    const auto a = detail::pad_centers(
        model, detail::fk_pose(model, S(0), r.z_m[std::size_t(i)], source.frame(i)));
    const auto b = detail::pad_centers(
        model, detail::fk_pose(model, S(0), r.z_m[std::size_t(j)], source.frame(j)));
    std::size_t pinned = 0;
    for (std::size_t p = 1; p < a.size(); ++p) {
      if (a[p].z() + b[p].z() < a[pinned].z() + b[pinned].z()) pinned = p;
    }
    r.x_m[std::size_t(i)] = x;
    x -= b[pinned].x() - a[pinned].x();
  }
  r.stride_length_m = x;
  out = r;
  return {};
}

// Builds one variant into frames[0..N-1] (N = source.frames_per_cycle) and its info.
template <typename S, int MaxFrames>
Validation build_motion_variant(
    const ExoskeletonModel<S>& model, const SourceGait<S, MaxFrames>& source,
    const SourceRoot<S, MaxFrames>& source_root, const AmplitudeScales<S>& scales, int id,
    const MotionFamilyConfig<S>& config, MotionFrame<S>* frames, MotionVariantInfo<S>& info,
    MotionVariantDiagnostics<S, MaxFrames>* diagnostics = nullptr) noexcept {
  const Validation cv = config.validate();
  if (!cv) return cv;
  const int n = source.frames_per_cycle;
  if (n < 3 || n > MaxFrames || source_root.frames_per_cycle != n || frames == nullptr) {
    return {Result::ErrorIndexOutOfRange, "source gait and source root disagree on the frames"};
  }
  if (!is_finite(scales.hip) || !is_finite(scales.knee) || !is_finite(scales.ankle)) {
    return {Result::ErrorNonFinite, "amplitude scale is NaN or Inf"};
  }
  if (!(scales.hip > S(0) && scales.knee > S(0) && scales.ankle > S(0))) {
    return {Result::ErrorInvalidConfig, "amplitude scales must be positive"};
  }
  const S group_scale[3] = {scales.hip, scales.knee, scales.ankle};
  const S forward_scale =
      config.root_forward_hip_share * scales.hip + config.root_forward_knee_share * scales.knee;

  // Steps 1-4: joint scaling, scaled root x, raw height correction.
  std::array<JointVector<S>, MaxFrames> q{};
  std::array<S, MaxFrames> x{}, z{}, raw{};
  const JointVector<S>& q0 = model.neutral_pose_rad;
  for (int i = 0; i < n; ++i) {
    const std::size_t k = std::size_t(i);
    for (int j = 0; j < kNumJoints; ++j) {
      q[k][j] = q0[j] + group_scale[int(joint_group(j))] * (source.frame(i)[j] - q0[j]);
    }
    x[k] = forward_scale * source_root.x_m[k];
    const std::array<S, 2> hs = foot_sole_heights_m(
        model, detail::fk_pose(model, S(0), source_root.z_m[k], source.frame(i)));
    const std::array<S, 2> hv =
        foot_sole_heights_m(model, detail::fk_pose(model, x[k], source_root.z_m[k], q[k]));
    const std::array<S, 2> w = stance_weights(hs, config.foot_softmin_temperature_m);
    raw[k] = w[0] * (hs[0] - hv[0]) + w[1] * (hs[1] - hv[1]);
  }
  // Periodic Gaussian smoothing (truncated at 3 sigma, renormalised), then the bound.
  const S sigma = config.height_correction_smoothing_frames;
  const int half_width = sigma > S(0) ? std::min(int(std::ceil(S(3) * sigma)), n / 2) : 0;
  bool bound_active = false;
  std::array<S, MaxFrames> dz{};
  for (int i = 0; i < n; ++i) {
    S sum = S(0), weight_sum = S(0);
    for (int o = -half_width; o <= half_width; ++o) {
      const S w = half_width == 0 ? S(1) : std::exp(-S(0.5) * S(o * o) / (sigma * sigma));
      sum += w * raw[std::size_t(detail::wrap_index(i + o, n))];
      weight_sum += w;
    }
    S c = sum / weight_sum;
    if (std::fabs(c) > config.height_correction_bound_m) {
      bound_active = true;
      c = std::copysign(config.height_correction_bound_m, c);
    }
    dz[std::size_t(i)] = c;
    z[std::size_t(i)] = source_root.z_m[std::size_t(i)] + c;
  }

  // Step 5: periodic velocities and the final exact FK with the corrected root.
  const S fs = config.frame_rate_hz;
  const S stride = forward_scale * source_root.stride_length_m;
  for (int i = 0; i < n; ++i) {
    const std::size_t k = std::size_t(i);
    const JointVector<S>& q_next = q[std::size_t(detail::wrap_index(i + 1, n))];
    const JointVector<S>& q_prev = q[std::size_t(detail::wrap_index(i - 1, n))];
    MotionFrame<S>& f = frames[i];
    f.joint_position_rad = q[k];
    f.joint_velocity_radps = (q_next - q_prev) * (fs * S(0.5));
    RootState<S> root;
    root.x_m = x[k];
    root.z_m = z[k];
    root.x_velocity_mps = detail::periodic_central_difference(x, i, n, stride, fs);
    root.z_velocity_mps = detail::periodic_central_difference(z, i, n, S(0), fs);
    forward_kinematics(model, root, f.joint_position_rad, f.joint_velocity_radps, f.bodies);
    f.torso_orientation = f.bodies[0].orientation;
  }
  info.id = id;
  info.scales = scales;
  info.stride_length_m = stride;
  if (diagnostics != nullptr) {
    diagnostics->raw_height_correction_m = raw;
    diagnostics->height_correction_m = dz;
    diagnostics->bound_active = bound_active;
  }
  return {};
}

// --- The paper's 17-variant design (Section V, Table II)
// ------------------------------------------

struct VariantDesignEntry {
  int id;
  double hip_scale;
  double knee_scale;
  double ankle_scale;
  bool acc_training;  // IDs 0-12 train ACC; 13-16 are held out (Section V)
};

// The paper does not list the triples; this is the project's deterministic design
// (docs/motion-family.md, "The 17 variants"), rounded to 3 decimals as the paper reports scales:
//  - ID 0: nominal (1, 1, 1);
//  - IDs 1-8: the 8 corners of the Table II box (hip 0.85-1.15, knee 0.80-1.20, ankle
//    0.90-1.10), binary order (hip, knee, ankle) = bits (2, 1, 0) of (ID - 1);
//  - ID 9: the only triple the paper reports, verbatim (Section VIII-B: 1.121/1.166/0.917);
//  - IDs 10-12: Halton points 1-3 (bases 2, 3, 5) over the full box;
//  - IDs 13-16 (held out): Halton points 4-7 over the central 80 % of each range, so held-out
//    references lie strictly inside the training set's hull (interpolation, not extrapolation).
inline constexpr VariantDesignEntry kPaperVariantDesign[paper::kNumAmplitudeVariants] = {
    {0, 1.000, 1.000, 1.000, true},   {1, 0.850, 0.800, 0.900, true},
    {2, 0.850, 0.800, 1.100, true},   {3, 0.850, 1.200, 0.900, true},
    {4, 0.850, 1.200, 1.100, true},   {5, 1.150, 0.800, 0.900, true},
    {6, 1.150, 0.800, 1.100, true},   {7, 1.150, 1.200, 0.900, true},
    {8, 1.150, 1.200, 1.100, true},   {9, 1.121, 1.166, 0.917, true},
    {10, 1.000, 0.933, 0.940, true},  {11, 0.925, 1.067, 0.980, true},
    {12, 1.075, 0.844, 1.020, true},  {13, 0.910, 0.982, 1.048, false},
    {14, 1.030, 1.089, 0.926, false}, {15, 0.970, 0.911, 0.958, false},
    {16, 1.090, 1.018, 0.990, false},
};

constexpr bool is_acc_training_variant(int id) noexcept {
  return id >= 0 && id < paper::kNumAccTrainingVariants;
}

// Builds one variant per design entry into `bank` (reset to the source's frame count first).
// On error the bank holds the variants built so far; check the result.
template <typename S, int MaxVariants, int MaxFrames>
Validation build_motion_bank(const ExoskeletonModel<S>& model,
                             const SourceGait<S, MaxFrames>& source,
                             const VariantDesignEntry* design, int num_variants,
                             MotionBank<S, MaxVariants, MaxFrames>& bank,
                             const MotionFamilyConfig<S>& config = {}) noexcept {
  if (design == nullptr || num_variants <= 0 || num_variants > MaxVariants) {
    return {Result::ErrorIndexOutOfRange, "variant design is empty or exceeds the bank capacity"};
  }
  const Validation cv = config.validate();
  if (!cv) return cv;
  SourceRoot<S, MaxFrames> root;
  const Validation rv = derive_source_root(model, source, root);
  if (!rv) return rv;
  if (is_error(bank.reset(source.frames_per_cycle, config.frame_rate_hz))) {
    return {Result::ErrorInvalidConfig, "bank rejected the frame count or frame rate"};
  }
  std::array<MotionFrame<S>, MaxFrames> frames;
  for (int v = 0; v < num_variants; ++v) {
    const VariantDesignEntry& e = design[v];
    const AmplitudeScales<S> scales{S(e.hip_scale), S(e.knee_scale), S(e.ankle_scale)};
    MotionVariantInfo<S> info;
    const Validation bv =
        build_motion_variant(model, source, root, scales, e.id, config, frames.data(), info);
    if (!bv) return bv;
    if (is_error(bank.add_variant(info, frames.data()))) {
      return {Result::ErrorIndexOutOfRange, "bank is full"};
    }
  }
  return {};
}

// The paper's 17-variant bank (IDs 0-16 at bank indices 0-16).
template <typename S>
Validation build_paper_motion_bank(const ExoskeletonModel<S>& model,
                                   const SourceGait<S, paper::kFramesPerCycle>& source,
                                   PaperMotionBank<S>& bank,
                                   const MotionFamilyConfig<S>& config = {}) noexcept {
  return build_motion_bank(model, source, kPaperVariantDesign, paper::kNumAmplitudeVariants, bank,
                           config);
}

}  // namespace phasesync
