// Proprioceptive robot-phase estimate (Section VI-B).
//
// The robot's phase is found by matching the encoder joint positions and velocities against the
// reference around the delivered cursor: 29 candidate offsets evenly spread over +-0.22 cycle, a
// weighted, normalized squared error per candidate (hip/knee/ankle weights 1.0/1.25/0.5, 0.30 rad
// and 2.50 rad/s normalisation), the winning offset in cycles, and an EMA with coefficient 0.2.
// Candidates are queried at local unwrapped frame positions (delivered cursor + offset), and the
// joint query wraps frame indices, so the search is seamless across the cycle boundary.
//
// Decision (docs/decisions.md): candidate reference velocities are scaled by the playback scale
// s_omega (1 + delta) at which the reference was being played, because that is the velocity the
// robot was asked to track (Eq. 6); matching unscaled library velocities would bias the estimate
// at any cadence other than 1. The synchronizer passes s_omega,t (1 + delta_{t-1}): this step's
// cadence input with the previous step's correction. Set scale_reference_velocity = false for the
// unscaled variant.
//
// Centre of the search (docs/decisions.md): the synchronizer centres it on u_t, the frame it
// delivers at this step. Every frame is the reference for the instant it is delivered at (the
// frame at u_t is q*(t)), and the encoders are sampled at t, so a robot that follows the reference
// with zero lag matches u_t and reads e_r = 0. A robot that reaches each command one control
// period later (a position servo one step behind, as in example 02) reads about -1 advance
// (-0.016 cycle at s_omega = 1): that is its real lag, and RRC (Eq. 1) is meant to act on it.
#pragma once

#include <array>
#include <cmath>
#include <type_traits>

#include "phasesync/circular_phase.hpp"
#include "phasesync/detail/inline.hpp"
#include "phasesync/frame_query.hpp"
#include "phasesync/motion_bank.hpp"
#include "phasesync/paper_defaults.hpp"
#include "phasesync/result.hpp"

namespace phasesync {

template <typename S>
struct RobotPhaseEstimatorConfig {
  int num_candidates = paper::kEstimatorCandidates;
  S search_half_width_cycles = S(paper::kEstimatorSearchHalfWidthCycles);
  S hip_weight = S(paper::kEstimatorHipWeight);
  S knee_weight = S(paper::kEstimatorKneeWeight);
  S ankle_weight = S(paper::kEstimatorAnkleWeight);
  S position_scale_rad = S(paper::kEstimatorPositionScaleRad);
  S velocity_scale_radps = S(paper::kEstimatorVelocityScaleRadPerS);
  S ema_coefficient = S(paper::kEstimatorEmaCoefficient);  // weight of the newest winner
  bool scale_reference_velocity = true;
  // Off (paper): the winner is a candidate offset. On: a parabola through the winner and its two
  // neighbours refines it below the candidate spacing.
  bool refine_parabolic = false;
  // Input limits (not paper figures; docs/decisions.md): larger encoder readings are refused with
  // ErrorMagnitudeOutOfRange. They keep every squared error finite in float (the cost of a 1e20
  // rad reading would be +Inf; at the limits it is below 1e10) and are far outside any joint.
  S max_joint_position_rad = S(1e4);
  S max_joint_velocity_radps = S(1e5);
  S max_playback_scale = S(100);  // update() only; the synchronizer bounds s_omega (1 + delta)

  S joint_weight(int joint) const noexcept {
    switch (joint_group(joint)) {
      case JointGroup::Hip:
        return hip_weight;
      case JointGroup::Knee:
        return knee_weight;
      case JointGroup::Ankle:
      default:
        return ankle_weight;
    }
  }
  // Spacing of the candidate offsets: 0.44 / 28 = 0.0157 cycle (0.97 frame) by default.
  S candidate_spacing_cycles() const noexcept {
    return num_candidates > 1 ? S(2) * search_half_width_cycles / static_cast<S>(num_candidates - 1)
                              : S(0);
  }
};

template <typename S>
struct RobotPhaseEstimatorInput {
  int variant = 0;
  PhaseCursor<S> delivered_cursor{};
  S playback_scale = S(1);  // s_omega (1 + delta) at which the reference was being played
  JointVector<S> joint_position_rad = JointVector<S>::Zero();
  JointVector<S> joint_velocity_radps = JointVector<S>::Zero();
};

template <typename S>
struct RobotPhaseEstimatorOutput {
  S raw_offset_cycles = S(0);       // winning candidate offset, robot minus delivered
  S filtered_offset_cycles = S(0);  // e_r bar of Eqs. 1 and 5
  S robot_phase_cycles = S(0);      // phi_r hat = wrap(phi_d + e_r bar), [0, 1)
  S best_cost = S(0);
  int best_candidate = 0;
};

template <typename S, int MaxCandidates = 64>
class ProprioceptiveRobotPhaseEstimator {
 public:
  static constexpr int kMaxCandidates = MaxCandidates;

  // Set-up validation with an explanation.
  static Validation validate(const RobotPhaseEstimatorConfig<S>& c) noexcept {
    if (c.num_candidates < 1 || c.num_candidates > MaxCandidates) {
      return {Result::ErrorInvalidConfig,
              "estimator: num_candidates must be in [1, MaxCandidates]"};
    }
    if (!(c.search_half_width_cycles >= S(0)) || !(c.search_half_width_cycles < S(0.5))) {
      return {Result::ErrorInvalidConfig,
              "estimator: search_half_width_cycles must be in [0, 0.5) cycle"};
    }
    if (!(c.hip_weight >= S(0)) || !(c.knee_weight >= S(0)) || !(c.ankle_weight >= S(0)) ||
        !is_finite(c.hip_weight + c.knee_weight + c.ankle_weight) ||
        !(c.hip_weight + c.knee_weight + c.ankle_weight > S(0))) {
      return {Result::ErrorInvalidConfig,
              "estimator: joint weights must be finite, non-negative and not all zero"};
    }
    if (!(c.position_scale_rad > S(0)) || !(c.velocity_scale_radps > S(0)) ||
        !is_finite(c.position_scale_rad) || !is_finite(c.velocity_scale_radps)) {
      return {Result::ErrorInvalidConfig, "estimator: normalisation scales must be positive"};
    }
    if (!(c.ema_coefficient > S(0)) || !(c.ema_coefficient <= S(1))) {
      return {Result::ErrorInvalidConfig, "estimator: ema_coefficient must be in (0, 1]"};
    }
    if (!(c.max_joint_position_rad > S(0)) || !(c.max_joint_position_rad <= S(1e6)) ||
        !(c.max_joint_velocity_radps > S(0)) || !(c.max_joint_velocity_radps <= S(1e7)) ||
        !(c.max_playback_scale > S(0)) || !(c.max_playback_scale <= S(1e3))) {
      return {Result::ErrorInvalidConfig,
              "estimator: input limits must be in (0, 1e6] rad, (0, 1e7] rad/s, (0, 1e3]"};
    }
    return {};
  }

  Result configure(const RobotPhaseEstimatorConfig<S>& config) noexcept {
    const Validation v = validate(config);
    if (!v) return v.result;
    config_ = config;
    spacing_cycles_ = config_.candidate_spacing_cycles();
    centre_index_ = S(0.5) * static_cast<S>(config_.num_candidates - 1);
    for (int j = 0; j < kNumJoints; ++j) {
      const S w = config_.joint_weight(j);
      position_weight_[j] = w / (config_.position_scale_rad * config_.position_scale_rad);
      velocity_weight_[j] = w / (config_.velocity_scale_radps * config_.velocity_scale_radps);
    }
    reset();
    return Result::Ok;
  }

  // Encoder readings within the configured magnitudes (finite ones; NaN fails too).
  bool encoders_in_range(const JointVector<S>& q_rad,
                         const JointVector<S>& qd_radps) const noexcept {
    return (q_rad.array().abs() <= config_.max_joint_position_rad).all() &&
           (qd_radps.array().abs() <= config_.max_joint_velocity_radps).all();
  }

  // Forget the filter state; the next update initializes the EMA with its raw winner.
  void reset(S filtered_offset_cycles = S(0), bool initialized = false) noexcept {
    filtered_offset_cycles_ = filtered_offset_cycles;
    initialized_ = initialized;
  }

  const RobotPhaseEstimatorConfig<S>& config() const noexcept { return config_; }
  S filtered_offset_cycles() const noexcept { return filtered_offset_cycles_; }
  bool initialized() const noexcept { return initialized_; }
  // Offset of candidate k, symmetric about 0, so the middle candidate is exactly 0 for an odd
  // count. Computed where it is used (one subtraction and one product, the same operations as a
  // table filled at configure) instead of stored: a table of MaxCandidates scalars was half of
  // the synchronizer object.
  S candidate_offset_cycles(int k) const noexcept {
    return spacing_cycles_ * (S(k) - centre_index_);
  }

  // Pure part of the estimate: the winning offset for one measurement; no state is touched.
  // Input must be valid (finite, variant in range): the caller validates.
  //
  // Every cost is the same operations in the same order as the per-candidate query it replaces,
  // and the winner is that of the running minimum over all candidates, so the result is
  // the full scan's to the bit. With SIMD (SSE2, NEON) pruned_match() skips the candidates
  // whose position terms alone exceed the best cost. Without SIMD (the Cortex-M7) one pass over
  // all candidates: the pruning's tables would be 1.2 kB of stack in float, against the
  // firmware's 2 KiB budget.
  void match(const MotionBankView<S>& bank, const RobotPhaseEstimatorInput<S>& in, S& offset,
             S& cost, int& best) const noexcept {
    const int count = config_.num_candidates;
    Winner w;
    if constexpr (kPrunedMatch) {
      pruned_match(bank, in, w);
    } else {
      const int n = bank.frames_per_cycle();
      const MotionFrame<S>* frames = &bank.frame(in.variant, 0);
      const S n_frames = static_cast<S>(n);
      const S cursor = in.delivered_cursor.frame;
      const S vs = velocity_scale(in);
      const bool local = splits_are_local(cursor, n_frames);
      for (int k = 0; k < count; ++k) {
        const S frame = cursor + candidate_offset_cycles(k) * n_frames;
        const auto p = local ? detail::local_frame_pair(frame, n) : detail::frame_pair(frame, n);
        w.offer(k, cost_at(in, vs, frames[p.lower], frames[p.upper], p.weight),
                std::fabs(candidate_offset_cycles(k)));
      }
    }
    best = w.k;
    cost = w.cost;
    offset = candidate_offset_cycles(best);
    if (config_.refine_parabolic && best > 0 && best + 1 < count) {
      const S cm = candidate_cost(bank, in, best - 1);
      const S cp = candidate_cost(bank, in, best + 1);
      const S denom = cm - S(2) * cost + cp;
      if (denom > S(0)) {
        const S shift = S(0.5) * (cm - cp) / denom;  // in candidate spacings, |shift| <= 0.5
        offset += shift * config_.candidate_spacing_cycles();
      }
    }
  }

  // Weighted, normalized squared error of candidate k (Section VI-B): the value match() compares
  // (frame_pair() splits as local_frame_pair() does in range).
  S candidate_cost(const MotionBankView<S>& bank, const RobotPhaseEstimatorInput<S>& in,
                   int k) const noexcept {
    const int n = bank.frames_per_cycle();
    const auto p = detail::frame_pair(
        in.delivered_cursor.frame + candidate_offset_cycles(k) * static_cast<S>(n), n);
    return cost_at(in, velocity_scale(in), bank.frame(in.variant, p.lower),
                   bank.frame(in.variant, p.upper), p.weight);
  }

  // The EMA value that a new winning offset would give (Section VI-B); no state is touched.
  S filtered(S raw_offset_cycles) const noexcept {
    return initialized_
               ? filtered_offset_cycles_ +
                     config_.ema_coefficient * (raw_offset_cycles - filtered_offset_cycles_)
               : raw_offset_cycles;
  }

  // One estimator step: match, then EMA-filter the winning offset (Section VI-B).
  Result update(const MotionBankView<S>& bank, const RobotPhaseEstimatorInput<S>& in,
                RobotPhaseEstimatorOutput<S>& out) noexcept {
    if (bank.empty()) return Result::ErrorNotInitialized;
    if (!bank.has_variant(in.variant)) return Result::ErrorIndexOutOfRange;
    if (!in.delivered_cursor.is_finite() || !is_finite(in.playback_scale) ||
        !in.joint_position_rad.allFinite() || !in.joint_velocity_radps.allFinite()) {
      return Result::ErrorNonFinite;
    }
    if (in.delivered_cursor.frame < S(0) ||
        in.delivered_cursor.frame >= static_cast<S>(bank.frames_per_cycle())) {
      return Result::ErrorIndexOutOfRange;  // not a normalized cursor
    }
    if (!encoders_in_range(in.joint_position_rad, in.joint_velocity_radps) ||
        !(std::fabs(in.playback_scale) <= config_.max_playback_scale)) {
      return Result::ErrorMagnitudeOutOfRange;
    }
    S offset, cost;
    int best;
    match(bank, in, offset, cost, best);
    filtered_offset_cycles_ = filtered(offset);
    initialized_ = true;
    out.raw_offset_cycles = offset;
    out.filtered_offset_cycles = filtered_offset_cycles_;
    out.robot_phase_cycles = wrap_unit_cycles(
        in.delivered_cursor.phase_cycles(bank.frames_per_cycle()) + filtered_offset_cycles_);
    out.best_cost = cost;
    out.best_candidate = best;
    return Result::Ok;
  }

  ProprioceptiveRobotPhaseEstimator() noexcept { configure(RobotPhaseEstimatorConfig<S>{}); }

 private:
  static constexpr bool kPrunedMatch = Eigen::internal::packet_traits<S>::Vectorizable;
#if defined(__AVX__)
  static constexpr bool kSplitLoopVectorizes = true;  // local_splits()
#else
  static constexpr bool kSplitLoopVectorizes = std::is_same_v<S, float>;
#endif

  // The running minimum over the candidates offered. Ties go to the candidate nearest the
  // delivered cursor, then to the lower index: a total order (cost, |offset|, index), so the
  // winner does not depend on the order of the offers (pruned_match() offers them out of order).
  // GCC compiles the rule to branches; a branch-free form (the costs' bits compared as integers,
  // selected with masks) ran 45 ns slower a step: one dependency chain through 29 candidates.
  struct Winner {
    int k = -1;
    S cost = S(0);
    S abs_offset = S(0);
    void offer(int candidate, S c, S abs_o) noexcept {
      const bool wins =
          k < 0 || c < cost ||
          (c == cost && (abs_o < abs_offset || (abs_o == abs_offset && candidate < k)));
      k = wins ? candidate : k;
      cost = wins ? c : cost;
      abs_offset = wins ? abs_o : abs_offset;
    }
  };

  // The positions grow with k, so the first and the last bound them all: inside [-n, 2n) (always,
  // for a normalized cursor and a half-width under half a cycle) every split takes the
  // branch-free local_frame_pair(); anything else (never from a normalized cursor) takes
  // frame_pair().
  bool splits_are_local(S cursor, S n_frames) const noexcept {
    return cursor + candidate_offset_cycles(0) * n_frames >= -n_frames &&
           cursor + candidate_offset_cycles(config_.num_candidates - 1) * n_frames <
               S(2) * n_frames;
  }

  // match() with SIMD, in three passes:
  //   1. the frame splits of all candidates (local_splits(): in packets, without control flow);
  //   2. each candidate's position terms pw_j (q*_j - q_j)^2 and their sum, a lower bound of its
  //      cost: the velocity terms are non-negative and IEEE addition is monotone, so
  //      fl(p_j + v_j) >= p_j and the cost's sum, in the same order, is >= the bound's;
  //   3. the whole cost, first of likely_winner(), then of every candidate whose bound does not
  //      exceed the best cost so far. A skipped candidate's cost exceeds the winner's, so the
  //      winner and its cost are those of all 29 costs, to the bit.
  // A cost is the same operations as candidate_cost()'s. On bench_step's walk 1.5 candidates a
  // step get their velocity terms (docs/decisions.md); at worst all 29 do, once each. The tables
  // take 4.6 kB of stack in double at the default MaxCandidates.
  void pruned_match(const MotionBankView<S>& bank, const RobotPhaseEstimatorInput<S>& in,
                    Winner& w) const noexcept {
    const int n = bank.frames_per_cycle();
    const int count = config_.num_candidates;
    const MotionFrame<S>* frames = &bank.frame(in.variant, 0);
    const S n_frames = static_cast<S>(n);
    const S cursor = in.delivered_cursor.frame;
    std::array<int, MaxCandidates> lower, upper;
    Eigen::Array<S, MaxCandidates, 1> weight;
    std::array<S, MaxCandidates> bound;
    std::array<JointVector<S>, MaxCandidates> position;
    if (splits_are_local(cursor, n_frames)) {
      local_splits(cursor, n_frames, n, lower, upper, weight);
    } else {
      for (int k = 0; k < count; ++k) {
        const auto p = detail::frame_pair(cursor + candidate_offset_cycles(k) * n_frames, n);
        lower[static_cast<std::size_t>(k)] = p.lower;
        upper[static_cast<std::size_t>(k)] = p.upper;
        weight[k] = p.weight;
      }
    }
    for (int k = 0; k < count; ++k) {
      const auto i = static_cast<std::size_t>(k);
      position[i] =
          position_terms(in.joint_position_rad, frames[lower[i]], frames[upper[i]], weight[i]);
      bound[i] = position[i].sum();
    }
    const S vs = velocity_scale(in);
    auto evaluate = [&](int k) {
      const auto i = static_cast<std::size_t>(k);
      const S c = (position[i] + velocity_terms(in.joint_velocity_radps, vs, frames[lower[i]],
                                                frames[upper[i]], weight[i]))
                      .sum();
      w.offer(k, c, std::fabs(candidate_offset_cycles(k)));
    };
    const int first = likely_winner();
    evaluate(first);
    for (int k = 0; k < count; ++k) {
      if (k != first && !(bound[static_cast<std::size_t>(k)] > w.cost)) evaluate(k);
    }
  }

  // local_frame_pair() of every candidate. GCC vectorizes its truncation form in float (SSE2 and
  // NEON convert packets of floats to integers and back) and, with AVX, in double. Otherwise (SSE2
  // double) the scalar split (a truncation, a conversion back, a compare) was a third of the
  // estimator's time, so there the floors and the weights are taken in packets (SSE2 has no packed
  // floor; Eigen's pfloor does it exactly with adds); with AVX-512 that form ran 35 ns a step
  // slower than the vectorized loop. The positions are candidate_offset_cycles(k) * N + cursor, k
  // exact in LinSpaced; floor(x) is the integer local_frame_pair() subtracts, so the weights
  // x - floor(x) and the wrapped indices are its own.
  PHASESYNC_ALWAYS_INLINE void local_splits(
      S cursor, S n_frames, int n, std::array<int, MaxCandidates>& lower,
      std::array<int, MaxCandidates>& upper,
      Eigen::Array<S, MaxCandidates, 1>& weight) const noexcept {
    const int count = config_.num_candidates;
    if constexpr (kSplitLoopVectorizes) {
      for (int k = 0; k < count; ++k) {
        const auto p = detail::local_frame_pair(cursor + candidate_offset_cycles(k) * n_frames, n);
        lower[static_cast<std::size_t>(k)] = p.lower;
        upper[static_cast<std::size_t>(k)] = p.upper;
        weight[k] = p.weight;
      }
    } else {
      using Candidates = Eigen::Array<S, Eigen::Dynamic, 1>;
      Eigen::Array<S, MaxCandidates, 1> position, whole;
      position.head(count) = (Candidates::LinSpaced(count, S(0), S(count - 1)) - centre_index_) *
                                 spacing_cycles_ * n_frames +
                             cursor;
      whole.head(count) = position.head(count).floor();
      weight.head(count) = position.head(count) - whole.head(count);
      for (int k = 0; k < count; ++k) {
        int i = static_cast<int>(whole[k]);  // exact: an integer in [-n, 2n)
        i += i < 0 ? n : 0;
        i -= i >= n ? n : 0;
        lower[static_cast<std::size_t>(k)] = i;
        upper[static_cast<std::size_t>(k)] = i + 1 == n ? 0 : i + 1;
      }
    }
  }

  // The candidate nearest the filtered offset, where the winner usually is: pruned_match()
  // evaluates it first. Any candidate gives the same winner; a near one prunes the most. (An
  // arg-min of the bounds instead was one dependency chain through the 29 candidates: 30 % of the
  // estimator's time.)
  int likely_winner() const noexcept {
    const int last = config_.num_candidates - 1;
    S index = last > 0 ? filtered_offset_cycles_ / spacing_cycles_ + centre_index_ : S(0);
    if (!(index >= S(0))) index = S(0);  // NaN too: reset() takes any offset
    if (!(index <= static_cast<S>(last))) index = static_cast<S>(last);
    return static_cast<int>(index + S(0.5));  // the nearest, in [0, last]
  }

  // s, the factor of the reference velocities: the playback scale, or 1 without
  // scale_reference_velocity.
  S velocity_scale(const RobotPhaseEstimatorInput<S>& in) const noexcept {
    return config_.scale_reference_velocity ? in.playback_scale : S(1);
  }

  // The weighted, normalized squared error of Section VI-B of a candidate between frames a and b,
  // with weight w of b, is per joint j
  //   pw_j (((1 - w) a_j + w b_j) - q_j)^2 + vw_j (s ((1 - w) c_j + w d_j) - qd_j)^2,
  // summed over the joints by JointVector::sum(): the position terms, the velocity terms, and
  // cost_at() their sum. ((ref - q)^2 is (q - ref)^2 to the bit.)
  PHASESYNC_ALWAYS_INLINE JointVector<S> position_terms(const JointVector<S>& q,
                                                        const MotionFrame<S>& fa,
                                                        const MotionFrame<S>& fb,
                                                        S w1) const noexcept {
    const S w0 = S(1) - w1;
    return position_weight_.cwiseProduct(
        (w0 * fa.joint_position_rad + w1 * fb.joint_position_rad - q).cwiseAbs2());
  }
  PHASESYNC_ALWAYS_INLINE JointVector<S> velocity_terms(const JointVector<S>& qd, S vs,
                                                        const MotionFrame<S>& fa,
                                                        const MotionFrame<S>& fb,
                                                        S w1) const noexcept {
    const S w0 = S(1) - w1;
    return velocity_weight_.cwiseProduct(
        (vs * (w0 * fa.joint_velocity_radps + w1 * fb.joint_velocity_radps) - qd).cwiseAbs2());
  }
  PHASESYNC_ALWAYS_INLINE S cost_at(const RobotPhaseEstimatorInput<S>& in, S vs,
                                    const MotionFrame<S>& fa, const MotionFrame<S>& fb,
                                    S w1) const noexcept {
    return (position_terms(in.joint_position_rad, fa, fb, w1) +
            velocity_terms(in.joint_velocity_radps, vs, fa, fb, w1))
        .sum();
  }

  RobotPhaseEstimatorConfig<S> config_{};
  S spacing_cycles_ = S(0);  // candidate spacing (cycles)
  S centre_index_ = S(0);    // (num_candidates - 1) / 2: the index of offset 0
  // pw and vw: each joint's weight over the squared normalisation scale.
  JointVector<S> position_weight_ = JointVector<S>::Zero();
  JointVector<S> velocity_weight_ = JointVector<S>::Zero();
  S filtered_offset_cycles_ = S(0);
  bool initialized_ = false;
};

}  // namespace phasesync
