// The per-step object a firmware loop holds (Sections VI-A to VI-D; data flow in
// docs/architecture.md).
//
// One call of step() per control step (60 Hz in the paper):
//   1. validate the input; on error return a negative Result and touch nothing;
//   2. phi_d = delivered phase of the cursor u_t;
//   3. proprioceptive robot phase: match encoders around u_t, EMA -> e_r bar (Section VI-B);
//   4. e_h = wrap(phi_h - phi_d) (Eq. 3), when the human phase is available;
//   5. delta from the rate rule (Eqs. 1, 5), or the FC-reset assignment of the cursor;
//   6. current frame at u_t and the previews' joint states at u_t + k f_s dt s_omega (1 + delta),
//      k = 2, 5, with velocities scaled by s_omega (1 + delta) (Eq. 6, Section VI-D);
//   7. u_{t+1} = u_t + f_s dt s_omega (1 + delta) (Eq. 2).
//
// Human phase unavailable (flag false, or older than max_human_phase_age_s): the step still runs,
// returns Result::HumanPhaseUnavailable, and follows `human_phase_loss` (robot-relative or fixed
// clock) with the cadence held at its last available value. Nothing jumps: HCA's attraction
// resumes smoothly when the human phase returns (FC reset, by its nature, re-assigns then). The
// fallback applies to the rules that use the human phase for their rate (HCA); FC and FC reset
// have delta = 0 by definition (Section VI-C) and keep it while the human phase is lost.
//
// Input limits (docs/decisions.md, "Input limits of the real-time calls"): besides NaN/Inf, a
// finite input beyond a documented magnitude is refused with ErrorMagnitudeOutOfRange and changes
// nothing: dt > max_dt_s, s_omega > max_cadence_scale, |q| > estimator.max_joint_position_rad,
// |q_dot| > estimator.max_joint_velocity_radps. Together they bound the advance of Eq. 2 (under
// 10^3 frames a step) and keep the estimator's cost finite in float. The human phase may be any
// finite value (a firmware counting cycles for hours): it is wrapped to [0, 1) before any
// difference.
#pragma once

#include <array>
#include <cstdint>

#include "phasesync/circular_phase.hpp"
#include "phasesync/frame_query.hpp"
#include "phasesync/motion_bank.hpp"
#include "phasesync/paper_defaults.hpp"
#include "phasesync/phase_cursor.hpp"
#include "phasesync/reference_rate.hpp"
#include "phasesync/result.hpp"
#include "phasesync/robot_phase_estimator.hpp"

namespace phasesync {

inline constexpr int kNumPreviews = 2;

enum class HumanPhaseLossPolicy : int {
  ContinueRobotRelative = 0,  // run RRC (Eq. 1) on the held cadence
  ContinueFixedClock = 1,     // run FC continuation on the held cadence
};

template <typename S>
struct SynchronizerConfig {
  RateRuleConfig<S> rate{};
  RobotPhaseEstimatorConfig<S> estimator{};
  std::array<int, kNumPreviews> preview_steps{paper::kPreviewSteps[0], paper::kPreviewSteps[1]};
  QuaternionInterpolation quaternion_interpolation = QuaternionInterpolation::Nlerp;
  HumanPhaseLossPolicy human_phase_loss = HumanPhaseLossPolicy::ContinueRobotRelative;
  bool hold_cadence_on_loss = true;
  S max_human_phase_age_s = S(0.1);  // older human phase counts as unavailable
  S max_encoder_age_s = S(0.05);     // older encoder sample is an error (stale sensor)
  S initial_phase_cycles = S(0);
  S initial_cadence_scale = S(1);  // cadence held if the human phase is lost before first use
  // Input limits (not paper figures; docs/decisions.md): far outside any gait, well inside what
  // float arithmetic carries through the estimator's squared errors.
  S max_dt_s = S(1);            // 60 control periods
  S max_cadence_scale = S(10);  // 10x the nominal cadence
  // The encoder limits are the estimator's (estimator.max_joint_position_rad, ..._velocity_radps).
};

template <typename S>
struct SynchronizerInput {
  S human_phase_cycles = S(0);  // phi_h, any real (wrapped internally)
  bool human_phase_valid = true;
  S human_phase_age_s = S(0);
  S cadence_scale = S(1);  // s_omega, > 0; ignored while held during human-phase loss
  int variant = 0;         // amplitude variant of the bank
  JointVector<S> joint_position_rad = JointVector<S>::Zero();
  JointVector<S> joint_velocity_radps = JointVector<S>::Zero();
  S encoder_age_s = S(0);
  S dt_s = S(1) / S(paper::kControlRateHz);
};

template <typename S>
struct SynchronizerDiagnostics {
  std::int64_t steps = 0;
  std::int64_t jumps = 0;           // FC-reset assignments
  std::int64_t backward_jumps = 0;  // ... of which went backward
  std::int64_t human_phase_unavailable_steps = 0;
  std::int64_t saturated_steps = 0;  // |delta| at the bound
};

template <typename S>
struct SynchronizerOutput {
  ReferenceFrame<S> current{};
  std::array<PreviewFrame<S>, kNumPreviews> previews{};  // joint states only (frame_query.hpp)
  GaitDescriptor<S> descriptor{};  // theta = [s_omega, s_h, s_k, s_a] actually used
  RateRule applied_rule = RateRule::HumanClockAnchored;
  bool human_phase_used = false;
  S delta = S(0);                        // rate correction of this step
  S playback_scale = S(1);               // s_omega (1 + delta)
  S delivered_phase_cycles = S(0);       // phi_d of the current frame (after any reset)
  S robot_phase_cycles = S(0);           // phi_r hat
  S human_error_cycles = S(0);           // e_h (Eq. 3); 0 when the human phase is unavailable
  S filtered_robot_error_cycles = S(0);  // e_r bar
  S raw_robot_offset_cycles = S(0);      // estimator winner before the EMA
  S estimator_cost = S(0);
  bool saturated = false;
  bool jumped = false;           // FC reset assigned the cursor this step
  S jump_cycles = S(0);          // signed size of that assignment
  PhaseCursor<S> next_cursor{};  // u_{t+1}
  SynchronizerDiagnostics<S> diagnostics{};
};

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
    // The range check fails for NaN and Inf too (its limits are finite, configure() checks), so
    // the encoders' finiteness is only looked at when it fails: the same codes, in the same order.
    const bool encoders_in_range =
        estimator_.encoders_in_range(in.joint_position_rad, in.joint_velocity_radps);
    if (!is_finite(in.dt_s) || !is_finite(in.encoder_age_s) || !is_finite(in.human_phase_age_s) ||
        (!encoders_in_range &&
         !(in.joint_position_rad.allFinite() && in.joint_velocity_radps.allFinite()))) {
      return Result::ErrorNonFinite;
    }
    if (!(in.dt_s > S(0))) return Result::ErrorNonPositiveTimeStep;
    if (in.dt_s > config_.max_dt_s) return Result::ErrorMagnitudeOutOfRange;
    if (!encoders_in_range) return Result::ErrorMagnitudeOutOfRange;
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
    // Cannot fail now: variant checked, cursors normalized and finite, playback finite, so the
    // frame and the previews skip query_frame()'s checks.
    detail::interpolate_frame(bank_, in.variant, cursor, playback, out.current,
                              config_.quaternion_interpolation);
    for (int k = 0; k < kNumPreviews; ++k) {
      const auto i = static_cast<std::size_t>(k);
      detail::interpolate_preview(bank_, in.variant, previews[i], playback, out.previews[i]);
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

}  // namespace phasesync
