// PRE-OPTIMISATION REFERENCE: a verbatim copy of the synchronizer step as it was before its
// optimisation (docs/history/step-optimisation.md)
// (commit 5a79f44, include/phasesync/{frame_query,robot_phase_estimator,phase_synchronizer}.hpp),
// kept only so that tests/test_step_equivalence.cpp and bench/bench_step.cpp can run the old and
// the new step side by side. Not part of the library; do not include it from include/phasesync/.
// The value types (configs, inputs, outputs, frames, the bank view) are the library's own, so
// the two implementations read and write the same structs.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include "phasesync/phase_synchronizer.hpp"

namespace phasesync {
namespace pre_issue17 {

// Old interpolation helpers (frame_query.hpp).
namespace old_detail {

// Splits a cursor into the lower frame index, the upper one and the weight of the upper one.
template <typename S>
struct FramePair {
  int lower;
  int upper;
  S weight;    // in [0, 1)
  bool wraps;  // upper is frame 0 of the next cycle
};

template <typename S>
FramePair<S> frame_pair(S frame, int n) noexcept {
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

template <typename S>
Quat<S> shortest_nlerp(const Quat<S>& a, Quat<S> b, S w) noexcept {
  if (a.coeffs().dot(b.coeffs()) < S(0)) b.coeffs() = -b.coeffs();
  Quat<S> r;
  r.coeffs() = (S(1) - w) * a.coeffs() + w * b.coeffs();
  r.normalize();
  return r;
}

template <typename S>
Quat<S> interpolate_orientation(const Quat<S>& a, const Quat<S>& b, S w,
                                QuaternionInterpolation mode) noexcept {
  // Eigen's slerp already takes the shortest path.
  return mode == QuaternionInterpolation::Slerp ? a.slerp(w, b) : shortest_nlerp(a, b, w);
}

}  // namespace old_detail

template <typename S>
void interpolate_joints(const MotionBankView<S>& bank, int variant, S frame_position,
                        S playback_scale, JointVector<S>& q_rad,
                        JointVector<S>& qd_radps) noexcept {
  const auto p = old_detail::frame_pair(frame_position, bank.frames_per_cycle());
  const MotionFrame<S>& a = bank.frame(variant, p.lower);
  const MotionFrame<S>& b = bank.frame(variant, p.upper);
  const S w0 = S(1) - p.weight;
  q_rad = w0 * a.joint_position_rad + p.weight * b.joint_position_rad;
  qd_radps = playback_scale * (w0 * a.joint_velocity_radps + p.weight * b.joint_velocity_radps);
}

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

  const auto p = old_detail::frame_pair(cursor.frame, n);
  const MotionFrame<S>& a = bank.frame(variant, p.lower);
  const MotionFrame<S>& b = bank.frame(variant, p.upper);
  const S w1 = p.weight;
  const S w0 = S(1) - w1;
  const S stride = bank.variant(variant).stride_length_m;
  // Forward offset of each frame: whole cycles done, plus one more stride if b is in the next one.
  const S x_a = static_cast<S>(cursor.cycle) * stride;
  const S x_b = x_a + (p.wraps ? stride : S(0));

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
    o.position_m.x() += w0 * x_a + w1 * x_b;
    o.orientation = old_detail::interpolate_orientation(ba.orientation, bb.orientation, w1, mode);
    o.linear_velocity_mps =
        playback_scale * (w0 * ba.linear_velocity_mps + w1 * bb.linear_velocity_mps);
    o.angular_velocity_radps =
        playback_scale * (w0 * ba.angular_velocity_radps + w1 * bb.angular_velocity_radps);
  }
  out.torso_orientation =
      old_detail::interpolate_orientation(a.torso_orientation, b.torso_orientation, w1, mode);
  return Result::Ok;
}

// Old estimator (robot_phase_estimator.hpp).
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
    const S spacing = config_.candidate_spacing_cycles();
    for (int k = 0; k < config_.num_candidates; ++k) {
      // Symmetric about 0, so the middle candidate is exactly 0 for an odd count.
      offsets_cycles_[static_cast<std::size_t>(k)] =
          spacing * (S(k) - S(0.5) * static_cast<S>(config_.num_candidates - 1));
    }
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
  S candidate_offset_cycles(int k) const noexcept {
    return offsets_cycles_[static_cast<std::size_t>(k)];
  }

  // Pure part of the estimate: the winning offset for one measurement; no state is touched.
  // Input must be valid (finite, variant in range): the caller validates.
  void match(const MotionBankView<S>& bank, const RobotPhaseEstimatorInput<S>& in, S& offset,
             S& cost, int& best) const noexcept {
    best = 0;
    cost = candidate_cost(bank, in, 0);
    for (int k = 1; k < config_.num_candidates; ++k) {
      const S c = candidate_cost(bank, in, k);
      // Ties go to the candidate nearest the delivered cursor, so the result is deterministic.
      if (c < cost || (c == cost && std::fabs(offsets_cycles_[std::size_t(k)]) <
                                        std::fabs(offsets_cycles_[std::size_t(best)]))) {
        best = k;
        cost = c;
      }
    }
    offset = offsets_cycles_[std::size_t(best)];
    if (config_.refine_parabolic && best > 0 && best + 1 < config_.num_candidates) {
      const S cm = candidate_cost(bank, in, best - 1);
      const S cp = candidate_cost(bank, in, best + 1);
      const S denom = cm - S(2) * cost + cp;
      if (denom > S(0)) {
        const S shift = S(0.5) * (cm - cp) / denom;  // in candidate spacings, |shift| <= 0.5
        offset += shift * config_.candidate_spacing_cycles();
      }
    }
  }

  // Weighted, normalized squared error of candidate k (Section VI-B).
  S candidate_cost(const MotionBankView<S>& bank, const RobotPhaseEstimatorInput<S>& in,
                   int k) const noexcept {
    const S n = static_cast<S>(bank.frames_per_cycle());
    const S vel_scale = config_.scale_reference_velocity ? in.playback_scale : S(1);
    JointVector<S> q_ref, qd_ref;
    const S local_frame = in.delivered_cursor.frame + offsets_cycles_[std::size_t(k)] * n;
    pre_issue17::interpolate_joints(bank, in.variant, local_frame, vel_scale, q_ref, qd_ref);
    return (position_weight_.array() * (in.joint_position_rad - q_ref).array().square() +
            velocity_weight_.array() * (in.joint_velocity_radps - qd_ref).array().square())
        .sum();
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
  RobotPhaseEstimatorConfig<S> config_{};
  std::array<S, MaxCandidates> offsets_cycles_{};
  JointVector<S> position_weight_ = JointVector<S>::Zero();
  JointVector<S> velocity_weight_ = JointVector<S>::Zero();
  S filtered_offset_cycles_ = S(0);
  bool initialized_ = false;
};

// Old synchronizer (phase_synchronizer.hpp).
template <typename S, int MaxCandidates = 64>
class PhaseSynchronizer {
 public:
  using Estimator = ProprioceptiveRobotPhaseEstimator<S, MaxCandidates>;

  // Set-up validation with an explanation (run once, before the loop).
  static Validation validate(const MotionBankView<S>& bank,
                             const SynchronizerConfig<S>& c) noexcept {
    if (const Validation v = bank.validate(); !v) return v;
    if (const Validation v = c.rate.validate(); !v) return v;
    if (const Validation v = Estimator::validate(c.estimator); !v) return v;
    for (int k : c.preview_steps) {
      if (k < 0 || k > 1000) {
        return {Result::ErrorInvalidConfig, "synchronizer: preview steps must be in [0, 1000]"};
      }
    }
    if (!(c.max_human_phase_age_s >= S(0)) || !(c.max_encoder_age_s >= S(0))) {
      return {Result::ErrorInvalidConfig, "synchronizer: sensor age limits must be >= 0"};
    }
    if (!is_finite(c.initial_phase_cycles)) {
      return {Result::ErrorInvalidConfig, "synchronizer: initial phase must be finite"};
    }
    if (!(c.initial_cadence_scale > S(0)) || !is_finite(c.initial_cadence_scale)) {
      return {Result::ErrorInvalidConfig, "synchronizer: initial cadence must be positive"};
    }
    if (!(c.max_dt_s > S(0)) || !(c.max_dt_s <= S(60)) || !(c.max_cadence_scale > S(0)) ||
        !(c.max_cadence_scale <= S(100)) || !(c.initial_cadence_scale <= c.max_cadence_scale)) {
      return {Result::ErrorInvalidConfig,
              "synchronizer: max_dt_s must be in (0, 60] s and max_cadence_scale in (0, 100], "
              "at least the initial cadence"};
    }
    return {};
  }

  PhaseSynchronizer() noexcept = default;

  // Binds a bank and a configuration and resets the state. The bank's storage must outlive the
  // synchronizer (only a view is kept).
  Result init(const MotionBankView<S>& bank, const SynchronizerConfig<S>& config) noexcept {
    if (const Validation v = validate(bank, config); !v) return v.result;
    bank_ = bank;
    config_ = config;
    estimator_.configure(config_.estimator);
    reset(config_.initial_phase_cycles);
    initialized_ = true;
    return Result::Ok;
  }

  // Restarts at a delivered phase, with fresh estimator, counters and held cadence.
  void reset(S phase_cycles) noexcept {
    cursor_ = PhaseCursor<S>::from_phase(phase_cycles, bank_.frames_per_cycle() > 0
                                                           ? bank_.frames_per_cycle()
                                                           : paper::kFramesPerCycle);
    estimator_.reset();
    held_cadence_ = config_.initial_cadence_scale;
    last_delta_ = S(0);
    diagnostics_ = SynchronizerDiagnostics<S>{};
  }

  // Checks an input without running a step (what step() would reject).
  Result check_input(const SynchronizerInput<S>& in) const noexcept {
    if (!initialized_) return Result::ErrorNotInitialized;
    if (!is_finite(in.dt_s) || !is_finite(in.encoder_age_s) || !is_finite(in.human_phase_age_s) ||
        !in.joint_position_rad.allFinite() || !in.joint_velocity_radps.allFinite()) {
      return Result::ErrorNonFinite;
    }
    if (!(in.dt_s > S(0))) return Result::ErrorNonPositiveTimeStep;
    if (in.dt_s > config_.max_dt_s) return Result::ErrorMagnitudeOutOfRange;
    if (!estimator_.encoders_in_range(in.joint_position_rad, in.joint_velocity_radps)) {
      return Result::ErrorMagnitudeOutOfRange;
    }
    if (!bank_.has_variant(in.variant)) return Result::ErrorIndexOutOfRange;
    if (in.encoder_age_s > config_.max_encoder_age_s || in.encoder_age_s < S(0)) {
      return Result::ErrorStaleSensor;
    }
    if (human_available(in)) {
      if (!is_finite(in.human_phase_cycles)) return Result::ErrorNonFinite;
    }
    if (human_available(in) || !config_.hold_cadence_on_loss) {
      if (!is_finite(in.cadence_scale)) return Result::ErrorNonFinite;
      if (!(in.cadence_scale > S(0))) return Result::ErrorNonPositiveCadence;
      if (in.cadence_scale > config_.max_cadence_scale) return Result::ErrorMagnitudeOutOfRange;
    }
    return Result::Ok;
  }

  Result step(const SynchronizerInput<S>& in, SynchronizerOutput<S>& out) noexcept {
    if (const Result r = check_input(in); is_error(r)) return r;
    const int n = bank_.frames_per_cycle();
    const bool human = human_available(in);
    const S cadence = (human || !config_.hold_cadence_on_loss) ? in.cadence_scale : held_cadence_;

    // Robot phase around the cursor the robot was tracking (Section VI-B), with the reference
    // velocities at the rate they were played at. The EMA is committed below, after the step.
    RobotPhaseEstimatorInput<S> est_in;
    est_in.variant = in.variant;
    est_in.delivered_cursor = cursor_;
    est_in.playback_scale = cadence * (S(1) + last_delta_);
    est_in.joint_position_rad = in.joint_position_rad;
    est_in.joint_velocity_radps = in.joint_velocity_radps;
    S raw_offset, cost;
    int best;
    estimator_.match(bank_, est_in, raw_offset, cost, best);
    S e_r = estimator_.filtered(raw_offset);

    const RateRule rule = human ? config_.rate.rule : rule_without_human_phase();
    PhaseCursor<S> cursor = cursor_;
    S e_h = S(0);
    S jump = S(0);
    if (human) {
      // Wrapped before the difference (Eq. 3), so an unwrapped phi_h keeps full precision.
      const S phi_h = wrap_unit_cycles(in.human_phase_cycles);
      e_h = circular_difference_cycles(phi_h, cursor.phase_cycles(n));
      if (rule == RateRule::FixedClockReset) {
        jump = reset_jump_cycles(config_.rate, e_h);
        if (jump != S(0)) {
          if (const Result r = cursor.advance(jump * static_cast<S>(n), n); is_error(r)) return r;
          e_h = circular_difference_cycles(phi_h, cursor.phase_cycles(n));
          // Keep the robot-error filter relative to the new cursor.
          const S h = config_.estimator.search_half_width_cycles;
          e_r = clip(e_r - jump, -h, h);
        }
      }
    }
    const S delta = rate_correction(config_.rate, rule, e_h, e_r);
    const S playback = cadence * (S(1) + delta);
    const S advance = cursor_advance_frames(bank_.frame_rate_hz(), in.dt_s, cadence, delta);

    // With the input limits above nothing below can fail; the checks keep a failure from ever
    // committing a NaN cursor or returning Ok with stale frames (the state is written last).
    // The fallible parts run before `out` is written.
    if (!is_finite(e_r) || !is_finite(delta) || !is_finite(cost) || !is_finite(playback)) {
      return Result::ErrorNonFinite;
    }
    PhaseCursor<S> next = cursor;
    if (const Result r = next.advance(advance, n); is_error(r)) return r;
    std::array<PhaseCursor<S>, kNumPreviews> previews;
    for (int k = 0; k < kNumPreviews; ++k) {
      const auto i = static_cast<std::size_t>(k);
      previews[i] = cursor;
      if (const Result r =
              previews[i].advance(advance * static_cast<S>(config_.preview_steps[i]), n);
          is_error(r)) {
        return r;
      }
    }
    // Cannot fail now: variant checked, cursors normalized and finite, playback finite.
    pre_issue17::query_frame(bank_, in.variant, cursor, playback, out.current,
                             config_.quaternion_interpolation);
    // The old step queried whole frames for the previews; SynchronizerOutput now carries only
    // their joint states, so those are what is kept (the cost stays the old one).
    for (int k = 0; k < kNumPreviews; ++k) {
      const auto i = static_cast<std::size_t>(k);
      ReferenceFrame<S> full;
      pre_issue17::query_frame(bank_, in.variant, previews[i], playback, full,
                               config_.quaternion_interpolation);
      PreviewFrame<S>& p = out.previews[i];
      p.cursor = full.cursor;
      p.phase_cycles = full.phase_cycles;
      p.playback_scale = full.playback_scale;
      p.joint_position_rad = full.joint_position_rad;
      p.joint_velocity_radps = full.joint_velocity_radps;
    }

    // Commit the state.
    estimator_.reset(e_r, true);
    cursor_ = next;
    last_delta_ = delta;
    if (human) held_cadence_ = cadence;
    const bool saturated =
        (rule == RateRule::RobotRelative || rule == RateRule::HumanClockAnchored) &&
        config_.rate.bound > S(0) && std::fabs(delta) >= config_.rate.bound;
    ++diagnostics_.steps;
    if (jump != S(0)) {
      ++diagnostics_.jumps;
      if (jump < S(0)) ++diagnostics_.backward_jumps;
    }
    if (!human) ++diagnostics_.human_phase_unavailable_steps;
    if (saturated) ++diagnostics_.saturated_steps;

    const MotionVariantInfo<S>& info = bank_.variant(in.variant);
    out.descriptor.cadence_scale = cadence;
    out.descriptor.amplitude = info.scales;
    out.applied_rule = rule;
    out.human_phase_used = human;
    out.delta = delta;
    out.playback_scale = playback;
    out.delivered_phase_cycles = cursor.phase_cycles(n);
    out.robot_phase_cycles = wrap_unit_cycles(out.delivered_phase_cycles + e_r);
    out.human_error_cycles = e_h;
    out.filtered_robot_error_cycles = e_r;
    out.raw_robot_offset_cycles = raw_offset;
    out.estimator_cost = cost;
    out.saturated = saturated;
    out.jumped = jump != S(0);
    out.jump_cycles = jump;
    out.next_cursor = cursor_;
    out.diagnostics = diagnostics_;
    return human ? Result::Ok : Result::HumanPhaseUnavailable;
  }

  bool initialized() const noexcept { return initialized_; }
  const PhaseCursor<S>& cursor() const noexcept { return cursor_; }
  const SynchronizerConfig<S>& config() const noexcept { return config_; }
  const MotionBankView<S>& bank() const noexcept { return bank_; }
  const Estimator& estimator() const noexcept { return estimator_; }
  const SynchronizerDiagnostics<S>& diagnostics() const noexcept { return diagnostics_; }
  S held_cadence_scale() const noexcept { return held_cadence_; }

 private:
  // Section VI-C: FC and FC reset run at delta = 0 whatever the human phase does; the configured
  // fallback replaces the rules whose rate uses it.
  RateRule rule_without_human_phase() const noexcept {
    if (config_.rate.rule == RateRule::FixedClock ||
        config_.rate.rule == RateRule::FixedClockReset) {
      return RateRule::FixedClock;
    }
    return config_.human_phase_loss == HumanPhaseLossPolicy::ContinueFixedClock
               ? RateRule::FixedClock
               : RateRule::RobotRelative;
  }

  bool human_available(const SynchronizerInput<S>& in) const noexcept {
    return in.human_phase_valid && in.human_phase_age_s <= config_.max_human_phase_age_s &&
           in.human_phase_age_s >= S(0);
  }

  MotionBankView<S> bank_{};
  SynchronizerConfig<S> config_{};
  Estimator estimator_{};
  PhaseCursor<S> cursor_{};
  S held_cadence_ = S(1);
  S last_delta_ = S(0);
  SynchronizerDiagnostics<S> diagnostics_{};
  bool initialized_ = false;
};

}  // namespace pre_issue17
}  // namespace phasesync
