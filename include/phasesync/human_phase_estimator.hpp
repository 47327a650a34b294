// Online human-phase estimator (docs/human-phase.md; the paper's phi_h, "estimated
// online from wearable sensing", Sections IV and VI-C): the wearer's gait phase phi_h in cycles,
// the cadence and a validity flag, from the sagittal hip angle (reconstructed or measured) and,
// optionally, the thigh IMU's sagittal angular velocity. docs/human-phase.md has the equations,
// the defaults and the measured figures.
//
// Method, a combination of two published estimators with a fallback between them:
//  1. Normalizer. Running (EMA) mean m and variance of the hip angle theta; x = (theta - m) / A
//     with A = sqrt(2) sigma (the amplitude of a sinusoid of that variance), clipped to +-3.
//  2. Phase portrait (the thigh phase variable of Quintero & Gregg 2018): psi = atan2(y, x) with
//     the quadrature channel y = omega * integral(theta - m) / A (leaky integral), or
//     y = -theta_dot / (omega A) when the thigh angular velocity is given. It reacts within a
//     sample to any change of cadence but is distorted by the hip curve's harmonics and by a wrong
//     omega, so it is the fallback, not the primary output.
//  3. Adaptive oscillator (the adaptive frequency oscillator of Righetti et al. 2006 with the
//     learned Fourier shape of Ronsse et al. 2011, who used it for gait assistance):
//     x_hat = a0 + a1 cos(phi) + sum_{h=2..4} (a_h cos(h phi) + b_h sin(h phi)), F = x - x_hat,
//     phi_dot = omega - K F sin(phi), omega_dot = -eta F sin(phi), LMS updates of the a and b.
//     It locks phi to the fundamental of x (x ~ a1 cos(phi) + harmonics) and learns omega, so its
//     phase advances smoothly and linearly in time; the cadence is omega / (2 pi f_nom). It is
//     bootstrapped at the second upward zero crossing of x (omega from the crossing period, phi =
//     -pi/2 at the crossing); every later crossing pulls omega towards 2 pi / T, and re-seeds it
//     when they differ by more than reseed_ratio, so a 1.3x cadence step does not have to be
//     learned by the slow omega loop alone.
//  4. Offset calibration (phi_h = 0 at the reference's phase 0). The reference hip curve has the
//     fundamental theta_ref(phi) ~ m + a cos(2 pi phi + psi_ref), psi_ref = arg of the curve's
//     first Fourier coefficient (reference_fundamental_phase_cycles(), computed from the bank).
//     A lock-in demodulation c = LP{x e^{-i phi}} (two cascaded EMAs) gives
//     arg c = 2 pi phi_true + psi_ref - phi, so phi_h = (phi + arg c - psi_ref) / 2 pi. The offset
//     adapts slowly (calibration_time_constant_s) and also absorbs the oscillator's steady lag.
//     The portrait gets its own offset, a circular EMA of (phi_h - psi) while the oscillator is
//     locked, so the fallback is aligned to the same reference.
//  5. Fallback and blend. The output is psi_cal + w wrap(phi_osc_cal - psi_cal), where w slews to
//     1 while the oscillator is locked and to 0 while it is not (omega still moving after a cadence
//     change), so switching never jumps. The portrait is used only after its offset has followed a
//     locked oscillator for portrait_min_calibration_s.
// Validity: invalid until min_cycles upward crossings since (re)start and a locked oscillator (or a
// calibrated portrait fallback); at
// standstill (amplitude below min_amplitude_rad, or no crossing for standstill_timeout_s or 1.5
// periods, whichever is longer), after a sample gap longer than max_gap_s, and on bad input.
// Invalid steps return Result::HumanPhaseUnavailable and a phase that still never jumps or goes
// NaN; PhaseSynchronizer then follows its documented human-phase-loss fallback.
//
// D67 (Shushtari & Arami 2022) reports 1.74 % phase RMSE on a treadmill with a learned estimator;
// that is the published anchor the measured figures in docs/human-phase.md are set beside.
//
// Real time: step() is noexcept and allocation-free; bad input (NaN/Inf, dt <= 0) returns an error
// and leaves the state untouched. Builds with -fno-exceptions -fno-rtti.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include "phasesync/circular_phase.hpp"
#include "phasesync/frame_query.hpp"
#include "phasesync/motion_bank.hpp"
#include "phasesync/paper_defaults.hpp"
#include "phasesync/result.hpp"

namespace phasesync {

// Defaults of the estimator (none is a figure of the paper; each is a design choice explained in
// docs/human-phase.md and overridable in HumanPhaseEstimatorConfig).
namespace human_phase_defaults {
// f_nom = f_s / N = 60 / 62 Hz: cadence scale 1 is the bank's own cycle rate (Section VI-A).
inline constexpr double kNominalFrequencyHz = paper::kFrameRateHz / paper::kFramesPerCycle;
// Normalizer EMA: about two nominal cycles, long enough to average a cycle's shape, short enough to
// follow amplitude changes between strides.
inline constexpr double kNormalizerTimeConstantS = 2.0;
// Leak of the portrait's integral: removes drift of the integrated mean error; 4 s keeps its phase
// bias at nominal cadence below 0.04 rad (calibrated away by the portrait offset anyway).
inline constexpr double kIntegralLeakTimeConstantS = 4.0;
// Oscillator gains: averaged phase-error dynamics e'' = -(K/2) e' - (eta/2) e for a unit
// fundamental, so K = 4, eta = 2 is critically damped with natural frequency 1 rad/s, a time
// constant of about one stride (docs/decisions.md, "Changing gait": the earlier 0.5 rad/s, K = 2,
// eta = 0.5, lagged every cadence change; on the simulator's ramps and steps 2.6-3.6 % RMSE).
inline constexpr double kCouplingGain = 4.0;
inline constexpr double kFrequencyGain = 2.0;
// Faster frequency adaptation while the walk changes (docs/decisions.md, "Changing gait"): after a
// change is seen (a crossing period more than frequency_stability_tolerance away from omega, or
// omega off its trend) the loop's natural frequency is multiplied by this boost, K by the boost
// and eta by its square so the loop stays critically damped (omega_n 1.5 rad/s instead of 1), and
// the boost fades linearly back to 1 over the hold. In steady walking the slower loop keeps its
// lower noise (a fixed 2x boost raised the steady TUM walks' error by 0.1-0.2 % of a cycle).
inline constexpr double kChangeGainBoost = 1.5;
// About four strides: the boosted loop settles within 3-4 s.
inline constexpr double kChangeBoostHoldS = 4.0;
// Share of the gap between the crossing-period frequency and omega closed at every crossing.
inline constexpr double kPeriodPullGain = 0.2;
// Learning rate of the shape's Fourier coefficients (LMS; time constant 2 / rate = 2 s).
inline constexpr double kShapeLearningRate = 1.0;
// Cadence range the oscillator may take (scale of f_nom); the paper evaluates 0.5-1.6.
inline constexpr double kMinCadenceScale = 0.3;
inline constexpr double kMaxCadenceScale = 2.5;
// Re-seed omega from the crossing period when 2 pi / T and omega differ by more than 8 %.
inline constexpr double kReseedRatio = 0.08;
// Lock-in offset calibration, two cascaded EMAs of 10 s each (ripple at 2 omega below 0.1 %).
inline constexpr double kCalibrationTimeConstantS = 10.0;
// Portrait offset calibration (circular EMA while the oscillator is locked).
inline constexpr double kPortraitCalibrationTimeConstantS = 2.0;
// Zero-crossing hysteresis on x (in units of the amplitude) against noise double-counting.
inline constexpr double kCrossingHysteresis = 0.3;
// Converged: this many upward crossings since (re)start (the second gives the first measured
// period and bootstraps the oscillator), ... Two, not three: valid again within 3 s after a
// standstill even at 0.6x cadence (1.7 s strides; docs/decisions.md, "Changing gait").
inline constexpr int kMinCycles = 2;
// ... and omega within 4 % of its 1 s average (a cadence change unlocks it).
inline constexpr double kFrequencyStabilityTolerance = 0.04;
inline constexpr double kFrequencyAverageTimeConstantS = 1.0;
// The portrait is a fallback only once its offset has followed a locked oscillator this long.
// 10 s: the leaky integral and its mean settle in about that long after a (re)start, and the
// portrait is distorted until then.
inline constexpr double kPortraitMinCalibrationS = 10.0;
// Oscillator and usable portrait further apart than 0.2 cycle unlock the oscillator, for at most
// 4 s. On recorded hips (turns, speed changes) the portrait's own error reaches 0.1 cycle, and at
// 0.1 it unlocked a well-locked oscillator onto a worse portrait (docs/decisions.md, "Real-data
// estimator configuration"; was 0.1, twice the portrait's distortion on the synthetic hip).
inline constexpr double kDisagreementCycles = 0.2;
inline constexpr double kMaxDisagreementS = 4.0;
// Blend weight slew: 0.5 s from portrait to oscillator or back.
inline constexpr double kBlendTimeS = 0.5;
// Standstill: amplitude below 4 deg (walking hip amplitude is about 20 deg), or no crossing for
// 2.5 s (longer than the 2.07 s cycle at the slowest evaluated cadence 0.5).
inline constexpr double kMinAmplitudeRad = 4.0 * 3.141592653589793 / 180.0;
inline constexpr double kStandstillTimeoutS = 2.5;
// A sample gap longer than this restarts convergence (a dropout).
inline constexpr double kMaxGapS = 0.25;
}  // namespace human_phase_defaults

template <typename S>
struct HumanPhaseEstimatorConfig {
  S nominal_frequency_hz = S(human_phase_defaults::kNominalFrequencyHz);
  // psi_ref / 2 pi: phase of the reference hip curve's fundamental (see the header comment). The
  // default is the shipped paper bank's left hip (0.5197 for every variant: amplitude scaling
  // does not move it; the right hip is half a cycle away, 0.0197); the function
  // reference_fundamental_phase_cycles() computes it for any bank, variant and joint.
  S reference_fundamental_phase_cycles = S(0.5197);
  S normalizer_time_constant_s = S(human_phase_defaults::kNormalizerTimeConstantS);
  S integral_leak_time_constant_s = S(human_phase_defaults::kIntegralLeakTimeConstantS);
  S coupling_gain = S(human_phase_defaults::kCouplingGain);
  S frequency_gain = S(human_phase_defaults::kFrequencyGain);
  S min_cadence_scale = S(human_phase_defaults::kMinCadenceScale);
  S max_cadence_scale = S(human_phase_defaults::kMaxCadenceScale);
  S reseed_ratio = S(human_phase_defaults::kReseedRatio);
  S period_pull_gain = S(human_phase_defaults::kPeriodPullGain);
  S change_gain_boost = S(human_phase_defaults::kChangeGainBoost);
  S change_boost_hold_s = S(human_phase_defaults::kChangeBoostHoldS);
  S shape_learning_rate = S(human_phase_defaults::kShapeLearningRate);
  S calibration_time_constant_s = S(human_phase_defaults::kCalibrationTimeConstantS);
  S portrait_calibration_time_constant_s =
      S(human_phase_defaults::kPortraitCalibrationTimeConstantS);
  S crossing_hysteresis = S(human_phase_defaults::kCrossingHysteresis);
  int min_cycles = human_phase_defaults::kMinCycles;
  S frequency_stability_tolerance = S(human_phase_defaults::kFrequencyStabilityTolerance);
  S frequency_average_time_constant_s = S(human_phase_defaults::kFrequencyAverageTimeConstantS);
  S blend_time_s = S(human_phase_defaults::kBlendTimeS);
  S portrait_min_calibration_s = S(human_phase_defaults::kPortraitMinCalibrationS);
  S disagreement_cycles = S(human_phase_defaults::kDisagreementCycles);
  S max_disagreement_s = S(human_phase_defaults::kMaxDisagreementS);
  S min_amplitude_rad = S(human_phase_defaults::kMinAmplitudeRad);
  S standstill_timeout_s = S(human_phase_defaults::kStandstillTimeoutS);
  S max_gap_s = S(human_phase_defaults::kMaxGapS);
  // Off: only the oscillator's phase is output once locked (no portrait fallback while unlocked;
  // the estimate is then reported invalid instead).
  bool portrait_fallback = true;
  // Input limits (not paper figures; docs/decisions.md): a larger hip angle or thigh rate is
  // refused with ErrorMagnitudeOutOfRange (its square would overflow the normalizer in float).
  S max_hip_angle_rad = S(1e4);
  S max_thigh_angular_velocity_radps = S(1e5);

  Validation validate() const noexcept {
    const auto pos = [](S v) { return is_finite(v) && v > S(0); };
    if (!pos(nominal_frequency_hz)) {
      return {Result::ErrorInvalidConfig, "human phase: nominal_frequency_hz must be > 0"};
    }
    if (!is_finite(reference_fundamental_phase_cycles)) {
      return {Result::ErrorInvalidConfig, "human phase: reference phase must be finite"};
    }
    if (!pos(normalizer_time_constant_s) || !pos(integral_leak_time_constant_s) ||
        !pos(calibration_time_constant_s) || !pos(portrait_calibration_time_constant_s) ||
        !pos(frequency_average_time_constant_s) || !pos(blend_time_s)) {
      return {Result::ErrorInvalidConfig, "human phase: time constants must be > 0"};
    }
    if (!pos(coupling_gain) || !pos(frequency_gain) || !(shape_learning_rate >= S(0)) ||
        !is_finite(shape_learning_rate)) {
      return {Result::ErrorInvalidConfig, "human phase: oscillator gains must be > 0"};
    }
    if (!pos(min_cadence_scale) || !pos(max_cadence_scale) ||
        !(min_cadence_scale < max_cadence_scale)) {
      return {Result::ErrorInvalidConfig, "human phase: need 0 < min_cadence < max_cadence"};
    }
    if (!pos(reseed_ratio) || !pos(frequency_stability_tolerance)) {
      return {Result::ErrorInvalidConfig, "human phase: tolerances must be > 0"};
    }
    if (!(change_gain_boost >= S(1)) || !(change_gain_boost <= S(10)) ||
        !pos(change_boost_hold_s)) {
      return {Result::ErrorInvalidConfig,
              "human phase: change_gain_boost in [1, 10], change_boost_hold_s > 0"};
    }
    if (!(period_pull_gain >= S(0)) || !(period_pull_gain <= S(1))) {
      return {Result::ErrorInvalidConfig, "human phase: period_pull_gain must be in [0, 1]"};
    }
    if (!(crossing_hysteresis >= S(0)) || !(crossing_hysteresis < S(1))) {
      return {Result::ErrorInvalidConfig, "human phase: crossing_hysteresis must be in [0, 1)"};
    }
    if (min_cycles < 2 || min_cycles > 1000) {
      return {Result::ErrorInvalidConfig, "human phase: min_cycles must be in [2, 1000]"};
    }
    if (!pos(disagreement_cycles) || !(disagreement_cycles < S(0.5)) ||
        !(max_disagreement_s >= S(0)) || !is_finite(max_disagreement_s)) {
      return {Result::ErrorInvalidConfig,
              "human phase: disagreement_cycles in (0, 0.5), max_disagreement_s >= 0"};
    }
    if (!(portrait_min_calibration_s >= S(0)) || !is_finite(portrait_min_calibration_s)) {
      return {Result::ErrorInvalidConfig, "human phase: portrait_min_calibration_s must be >= 0"};
    }
    if (!pos(min_amplitude_rad) || !pos(standstill_timeout_s) || !pos(max_gap_s)) {
      return {Result::ErrorInvalidConfig, "human phase: standstill and gap limits must be > 0"};
    }
    if (!pos(max_hip_angle_rad) || !(max_hip_angle_rad <= S(1e6)) ||
        !pos(max_thigh_angular_velocity_radps) || !(max_thigh_angular_velocity_radps <= S(1e7))) {
      return {Result::ErrorInvalidConfig,
              "human phase: input limits must be in (0, 1e6] rad and (0, 1e7] rad/s"};
    }
    return {};
  }
};

// Phase of the fundamental of one joint's reference curve, psi_ref / 2 pi in [0, 1): the value of
// HumanPhaseEstimatorConfig::reference_fundamental_phase_cycles for that bank. Set-up call;
// returns 0 for an invalid bank, variant or joint.
template <typename S>
S reference_fundamental_phase_cycles(const MotionBankView<S>& bank, int variant,
                                     int joint = index(Joint::LeftHip)) noexcept {
  if (!bank.validate() || !bank.has_variant(variant) || joint < 0 || joint >= kNumJoints) {
    return S(0);
  }
  const int n = bank.frames_per_cycle();
  double re = 0.0, im = 0.0;
  for (int i = 0; i < n; ++i) {
    const double q = static_cast<double>(bank.frame(variant, i).joint_position_rad[joint]);
    const double a = 2.0 * 3.141592653589793238 * double(i) / double(n);
    re += q * std::cos(a);
    im -= q * std::sin(a);
  }
  // theta(phi) ~ |C| cos(2 pi phi + arg C) with C = sum q e^{-i 2 pi phi}.
  return wrap_unit_cycles(static_cast<S>(std::atan2(im, re) / (2.0 * 3.141592653589793238)));
}

template <typename S>
struct HumanPhaseEstimatorInput {
  S hip_angle_rad = S(0);  // sagittal hip angle, flexion positive (the bank's convention)
  S thigh_angular_velocity_radps = S(0);  // sagittal thigh angular velocity; used only if flagged
  bool has_thigh_angular_velocity = false;
  S dt_s = S(1) / S(paper::kControlRateHz);  // time since the previous sample
};

enum class HumanPhaseMode : int {
  Invalid = 0,        // converging, standstill, gap
  Oscillator = 1,     // locked oscillator (blend weight 1)
  PhasePortrait = 2,  // fallback: oscillator unlocked, calibrated portrait (or blending to it)
};

constexpr const char* to_string(HumanPhaseMode m) noexcept {
  switch (m) {
    case HumanPhaseMode::Invalid:
      return "Invalid";
    case HumanPhaseMode::Oscillator:
      return "Oscillator";
    case HumanPhaseMode::PhasePortrait:
      return "PhasePortrait";
  }
  return "Unknown";
}

template <typename S>
struct HumanPhaseDiagnostics {
  HumanPhaseMode mode = HumanPhaseMode::Invalid;
  S oscillator_phase_cycles = S(0);  // calibrated oscillator phase
  S portrait_phase_cycles = S(0);    // calibrated portrait phase
  S raw_portrait_phase_cycles = S(0);
  S blend_weight = S(0);       // w: 1 = oscillator, 0 = portrait
  S amplitude_rad = S(0);      // A = sqrt(2) sigma
  S mean_rad = S(0);           // m
  S lock_coherence = S(0);     // |c|; about 0.5 for a sinusoid locked to the oscillator
  S crossing_period_s = S(0);  // last period between upward crossings (0 before two)
  S time_since_crossing_s = S(0);
  int cycles_since_start = 0;  // upward crossings since (re)start
  std::int64_t restarts = 0;   // standstills and gaps
  std::int64_t reseeds = 0;    // omega re-seeded from the crossing period
  bool standstill = false;
  bool gap = false;
};

template <typename S>
struct HumanPhaseEstimatorOutput {
  S phase_cycles = S(0);   // phi_h in [0, 1); continuous, never NaN
  S cadence_scale = S(1);  // s_omega = f / f_nom
  S frequency_hz = S(0);
  bool valid = false;
  S confidence = S(0);  // [0, 1]: 0 invalid, 0.5 portrait fallback, up to 1 locked oscillator
  HumanPhaseDiagnostics<S> diagnostics{};
};

template <typename S>
class HumanPhaseEstimator {
 public:
  // Harmonics of the learned shape (Ronsse et al. 2011 use a small Fourier series too).
  static constexpr int kHarmonics = 4;
  using Config = HumanPhaseEstimatorConfig<S>;
  using Input = HumanPhaseEstimatorInput<S>;
  using Output = HumanPhaseEstimatorOutput<S>;

  HumanPhaseEstimator() noexcept { reset(); }

  Result configure(const Config& config) noexcept {
    const Validation v = config.validate();
    if (!v) return v.result;
    config_ = config;
    reset();
    return Result::Ok;
  }
  const Config& config() const noexcept { return config_; }

  // Forget everything but the configuration; the next samples start a new convergence.
  void reset() noexcept {
    State s;
    s.omega = S(2) * kPi<S> * config_.nominal_frequency_hz;
    s.omega_average = s.omega;
    s.omega_average2 = s.omega;
    state_ = s;
  }

  Result check_input(const Input& in) const noexcept {
    if (!is_finite(in.hip_angle_rad) || !is_finite(in.dt_s)) return Result::ErrorNonFinite;
    if (in.has_thigh_angular_velocity && !is_finite(in.thigh_angular_velocity_radps)) {
      return Result::ErrorNonFinite;
    }
    if (!(in.dt_s > S(0))) return Result::ErrorNonPositiveTimeStep;
    if (std::fabs(in.hip_angle_rad) > config_.max_hip_angle_rad ||
        (in.has_thigh_angular_velocity &&
         std::fabs(in.thigh_angular_velocity_radps) > config_.max_thigh_angular_velocity_radps)) {
      return Result::ErrorMagnitudeOutOfRange;
    }
    return Result::Ok;
  }

  // One sample: the five stages of the header comment on a copy of the state, committed at the
  // end (a rejected input leaves the state untouched).
  Result step(const Input& in, Output& out) noexcept {
    if (const Result r = check_input(in); is_error(r)) return r;
    State s = state_;
    Step k = begin_step(s, in.dt_s);
    normalize(s, k, in.hip_angle_rad);
    phase_portrait(s, k, in);
    oscillate(s, k);
    calibrate_offsets(s, k);
    blend(s, k, out);
    state_ = s;
    return k.valid ? Result::Ok : Result::HumanPhaseUnavailable;
  }

  // The state a test can compare before and after a rejected call.
  bool same_state(const HumanPhaseEstimator& o) const noexcept { return state_.equals(o.state_); }

 private:
  struct State {
    bool started = false;
    S mean = S(0);
    S variance = S(0);
    S integral = S(0);
    S integral_mean = S(0);
    S last_x = S(0);
    S time_since_crossing = S(0);
    S period = S(0);
    int crossings = 0;
    bool armed = false;
    bool bootstrapped = false;
    S phi = S(0);
    S omega = S(0);
    S omega_average = S(0);
    S omega_average2 = S(0);  // EMA of omega_average (Brown's double smoothing, assess_lock)
    S since_change = S(0);    // time since the last cadence change seen (gain boost)
    S c1_re = S(0), c1_im = S(0), c2_re = S(0), c2_im = S(0);
    bool portrait_calibrated = false;
    S p_re = S(1), p_im = S(0);
    S weight = S(0);
    S locked_time = S(0);
    S disagree_time = S(0);
    S last_output = S(0);
    // Learned shape: [0] offset, [1] fundamental amplitude ([2] unused: the fundamental has no
    // sine term), [2h - 1] and [2h] the cos and sin of harmonic h = 2..kHarmonics.
    std::array<S, 2 * kHarmonics + 1> harmonic{};
    std::int64_t restarts = 0;
    std::int64_t reseeds = 0;

    bool equals(const State& o) const noexcept {
      return started == o.started && mean == o.mean && variance == o.variance &&
             integral == o.integral && integral_mean == o.integral_mean && last_x == o.last_x &&
             time_since_crossing == o.time_since_crossing && period == o.period &&
             crossings == o.crossings && armed == o.armed && bootstrapped == o.bootstrapped &&
             phi == o.phi && omega == o.omega && omega_average == o.omega_average &&
             omega_average2 == o.omega_average2 && since_change == o.since_change &&
             c1_re == o.c1_re && c1_im == o.c1_im && c2_re == o.c2_re && c2_im == o.c2_im &&
             portrait_calibrated == o.portrait_calibrated && p_re == o.p_re && p_im == o.p_im &&
             weight == o.weight && locked_time == o.locked_time &&
             disagree_time == o.disagree_time && harmonic == o.harmonic &&
             last_output == o.last_output && restarts == o.restarts && reseeds == o.reseeds;
    }
  };

  // What the stages of one step hand on to each other.
  struct Step {
    S dt = S(0);
    bool gap = false;
    S theta = S(0);      // hip angle
    S a_norm = S(0);     // the normalizer's EMA factor of this step
    S amplitude = S(0);  // A = sqrt(2) sigma
    S divisor = S(0);    // A, floored
    S x = S(0);          // normalized hip angle
    S psi = S(0);        // portrait angle, rad
    bool crossed = false;
    S omega_min = S(0), omega_max = S(0);
    S osc_cal = S(0), coherence = S(0), psi_cycles = S(0), portrait_cal = S(0);
    bool standstill = false, converged = false, portrait_usable = false, locked = false;
    bool valid = false;
  };

  // The step's time: after a sample gap longer than max_gap_s the oscillator cannot be propagated
  // honestly across it, so everything starts over at one control period.
  Step begin_step(State& s, S dt_s) const noexcept {
    const Config& c = config_;
    Step k;
    k.dt = dt_s;
    if (k.dt > c.max_gap_s) {
      const std::int64_t restarts = s.restarts + 1;
      s = State{};
      s.omega = two_pi_ * c.nominal_frequency_hz;
      s.omega_average = s.omega;
      s.omega_average2 = s.omega;
      s.restarts = restarts;
      k.gap = true;
      k.dt = S(1) / S(paper::kControlRateHz);
    }
    return k;
  }

  // 1. Normalizer: EMA mean and variance of theta; x = (theta - m) / A, clipped to +-3.
  void normalize(State& s, Step& k, S theta) const noexcept {
    const Config& c = config_;
    k.theta = theta;
    if (!s.started) {
      s.started = true;
      s.mean = theta;
      s.variance = S(0);
      s.last_x = S(0);
    }
    const S a_norm = S(1) - std::exp(-k.dt / c.normalizer_time_constant_s);
    const S dev = theta - s.mean;
    s.mean += a_norm * dev;
    s.variance += a_norm * (dev * dev - s.variance);
    k.amplitude = std::sqrt(S(2) * s.variance);
    // Floor the divisor at half the standstill amplitude so noise at rest does not explode x.
    k.divisor = std::fmax(k.amplitude, S(0.5) * c.min_amplitude_rad);
    S x = (theta - s.mean) / k.divisor;
    k.x = std::fmin(std::fmax(x, S(-3)), S(3));
    k.a_norm = a_norm;
  }

  // 2. Phase portrait (Quintero & Gregg 2018): psi = atan2(y, x), and the upward zero crossings
  // of x that bootstrap and pull the oscillator.
  void phase_portrait(State& s, Step& k, const Input& in) const noexcept {
    const Config& c = config_;
    // The integral is centred by its own EMA: an off-centre portrait distorts psi badly.
    s.integral += k.dt * (k.theta - s.mean) - k.dt * s.integral / c.integral_leak_time_constant_s;
    s.integral_mean += k.a_norm * (s.integral - s.integral_mean);
    S y;
    if (in.has_thigh_angular_velocity) {
      y = -in.thigh_angular_velocity_radps / (s.omega * k.divisor);
    } else {
      y = s.omega * (s.integral - s.integral_mean) / k.divisor;
    }
    k.psi = std::atan2(y, k.x);  // rad; increases with time

    // Upward zero crossings of x with hysteresis; crossing time interpolated within the step. Only
    // the time since the last crossing is kept (bounded by the standstill restart), never an
    // absolute clock, so a float estimator keeps its resolution however long it runs.
    s.time_since_crossing += k.dt;
    // Below the standstill amplitude x is mostly sensor noise: no crossing is counted.
    const bool moving = k.amplitude >= c.min_amplitude_rad;
    const S x = k.x;
    if (x < -c.crossing_hysteresis && moving) s.armed = true;
    if (s.armed && moving && s.last_x < S(0) && x >= S(0)) {
      const S frac = (x - s.last_x) > S(0) ? -s.last_x / (x - s.last_x) : S(1);
      const S after = (S(1) - frac) * k.dt;  // from the crossing to this sample
      if (s.crossings > 0) s.period = s.time_since_crossing - after;
      s.time_since_crossing = after;
      ++s.crossings;
      s.armed = false;
      k.crossed = true;
    }
    s.last_x = x;
  }

  // 3. Adaptive frequency oscillator (Righetti et al. 2006; Ronsse et al. 2011), then the
  // crossing period: bootstrap at the second crossing, re-seed omega on a large difference, else
  // pull omega towards it.
  void oscillate(State& s, Step& k) const noexcept {
    const Config& c = config_;
    const S two_pi = two_pi_;
    k.omega_min = two_pi * c.nominal_frequency_hz * c.min_cadence_scale;
    k.omega_max = two_pi * c.nominal_frequency_hz * c.max_cadence_scale;
    if (s.bootstrapped) propagate_oscillator(s, k);
    if (!k.crossed || s.crossings < 2) return;
    const S omega_t = two_pi / s.period;
    if (!(omega_t >= k.omega_min && omega_t <= k.omega_max)) return;
    if (!s.bootstrapped) {
      s.bootstrapped = true;
      s.omega = omega_t;
      s.omega_average = omega_t;
      s.omega_average2 = omega_t;
      // x crosses zero upward where its fundamental cos(phi) does: phi = -pi/2 there, plus
      // the time since the interpolated crossing. (The portrait angle would do as well once
      // the normalizer has settled, but it is distorted while the running mean converges.)
      s.phi = -S(0.5) * kPi<S> + omega_t * s.time_since_crossing;
      s.harmonic = {};
      s.harmonic[1] = S(1);  // x is normalized: a sinusoid has amplitude 1
      s.c1_re = s.c2_re = S(0.5);
      s.c1_im = s.c2_im = S(0);
      return;
    }
    if (std::fabs(omega_t - s.omega) > c.frequency_stability_tolerance * s.omega) {
      s.since_change = S(0);
    }
    if (std::fabs(omega_t - s.omega) > c.reseed_ratio * s.omega) {
      s.omega = omega_t;
      ++s.reseeds;
    } else {
      // Event-based frequency correction beside the AFO's own learning: the crossing period
      // is an unbiased (if once-per-cycle) measure of omega, the AFO's a smooth but slow one.
      s.omega += c.period_pull_gain * (omega_t - s.omega);
    }
  }

  // The oscillator's phase, frequency and learned shape over one step.
  void propagate_oscillator(State& s, const Step& k) const noexcept {
    const Config& c = config_;
    const S dt = k.dt;
    // Predict to this sample's time first, so the coupling compares x and phi at the same
    // instant (coupling the previous phi biases the lock by omega dt, 1/62 cycle at 60 Hz).
    const S phi_pred = s.phi + dt * s.omega;
    // Ronsse et al. 2011: the oscillator learns the signal's shape as a Fourier series in phi
    // and is driven by the residual F = x - x_hat, not by x itself. Driving by x (Righetti's
    // plain AFO) ripples the phase at 2 omega by K / (4 omega), 1.4 % of a cycle at K = 2 even
    // for a pure sinusoid; the residual vanishes once the shape is learned, and so does the
    // ripple. As in Ronsse's formulation the fundamental has a learned amplitude only (a cos
    // phi, no sine term), so a phase error cannot be absorbed by the shape: it stays in F and
    // the coupling corrects phi. Harmonics h >= 2 have cos and sin terms.
    S x_hat = s.harmonic[0] + s.harmonic[1] * std::cos(phi_pred);
    for (int h = 2; h <= kHarmonics; ++h) {
      x_hat += s.harmonic[2 * h - 1] * std::cos(S(h) * phi_pred) +
               s.harmonic[2 * h] * std::sin(S(h) * phi_pred);
    }
    const S residual = k.x - x_hat;
    // The boost fades linearly from change_gain_boost to 1 over change_boost_hold_s.
    s.since_change += dt;
    const S boost = S(1) + (c.change_gain_boost - S(1)) *
                               std::fmax(S(0), S(1) - s.since_change / c.change_boost_hold_s);
    const S eta = c.shape_learning_rate * dt;
    s.harmonic[0] += eta * residual;
    s.harmonic[1] += S(2) * eta * residual * std::cos(phi_pred);
    for (int h = 2; h <= kHarmonics; ++h) {
      s.harmonic[2 * h - 1] += S(2) * eta * residual * std::cos(S(h) * phi_pred);
      s.harmonic[2 * h] += S(2) * eta * residual * std::sin(S(h) * phi_pred);
    }
    const S drive = -residual * std::sin(phi_pred);
    s.phi = phi_pred + dt * boost * c.coupling_gain * drive;
    s.omega += dt * boost * boost * c.frequency_gain * drive;
    s.omega = std::fmin(std::fmax(s.omega, k.omega_min), k.omega_max);
    s.phi = std::remainder(s.phi, two_pi_);  // keep it bounded; only its circle matters
  }

  // 4. Offset calibration: the lock-in demodulation gives the oscillator's offset to the
  // reference; then standstill, convergence and lock; the portrait's offset follows a locked
  // oscillator.
  void calibrate_offsets(State& s, Step& k) const noexcept {
    const Config& c = config_;
    const S two_pi = two_pi_;
    const S dt = k.dt;
    const S a_freq = S(1) - std::exp(-dt / c.frequency_average_time_constant_s);
    s.omega_average += a_freq * (s.omega - s.omega_average);
    s.omega_average2 += a_freq * (s.omega_average - s.omega_average2);
    if (s.bootstrapped) {
      const S a_cal = S(1) - std::exp(-dt / c.calibration_time_constant_s);
      s.c1_re += a_cal * (k.x * std::cos(s.phi) - s.c1_re);
      s.c1_im += a_cal * (-k.x * std::sin(s.phi) - s.c1_im);
      s.c2_re += a_cal * (s.c1_re - s.c2_re);
      s.c2_im += a_cal * (s.c1_im - s.c2_im);
      k.coherence = std::sqrt(s.c2_re * s.c2_re + s.c2_im * s.c2_im);
      const S arg_c = k.coherence > S(0) ? std::atan2(s.c2_im, s.c2_re) : S(0);
      // x = theta - EMA(theta) is theta through the high-pass s tau / (1 + s tau), which leads
      // the fundamental by atan(1 / (omega tau)) (0.013 cycle at nominal cadence, tau = 2 s);
      // the lock-in sees the same x, so that lead is taken out here, analytically.
      const S lead = std::atan(S(1) / (s.omega * c.normalizer_time_constant_s));
      k.osc_cal =
          wrap_unit_cycles((s.phi + arg_c - lead) / two_pi - c.reference_fundamental_phase_cycles);
    }
    k.psi_cycles = wrap_unit_cycles(k.psi / two_pi);
    const S portrait_offset = s.portrait_calibrated ? std::atan2(s.p_im, s.p_re) / two_pi : S(0);
    k.portrait_cal = wrap_unit_cycles(k.psi_cycles + portrait_offset);
    assess_lock(s, k);
    if (k.locked) follow_portrait_offset(s, k);
  }

  // Standstill (which loses the convergence), convergence and lock.
  void assess_lock(State& s, Step& k) const noexcept {
    const Config& c = config_;
    const S period_now = two_pi_ / s.omega;
    const S timeout = std::fmax(c.standstill_timeout_s, S(1.5) * period_now);
    k.standstill =
        s.time_since_crossing > timeout || (s.crossings > 0 && k.amplitude < c.min_amplitude_rad);
    if (k.standstill && s.crossings > 0) lose_convergence(s, k.x);
    // Stable: omega follows a locally linear trend. Brown's double exponential smoothing,
    // 2 EMA - EMA(EMA), estimates the trend's current level without the lag tau * d(omega)/dt
    // a single EMA has, so a steady cadence ramp (walking faster over several strides) keeps the
    // oscillator locked, while a step still unlocks it until omega settles (docs/decisions.md,
    // "Changing gait").
    const S omega_trend = S(2) * s.omega_average - s.omega_average2;
    const bool frequency_stable =
        std::fabs(s.omega - omega_trend) <= c.frequency_stability_tolerance * s.omega_average;
    if (!frequency_stable) s.since_change = S(0);
    k.converged = s.bootstrapped && s.crossings >= c.min_cycles && !k.standstill;
    // A calibrated portrait that disagrees with the oscillator by more than disagreement_cycles
    // means the oscillator is lagging a cadence change it has not yet seen in omega (the portrait
    // reacts within a sample): unlock at once. For at most max_disagreement_s, so a portrait whose
    // own calibration went wrong cannot hold the oscillator off for ever.
    k.portrait_usable = s.portrait_calibrated && s.locked_time >= c.portrait_min_calibration_s;
    const bool disagree =
        k.portrait_usable &&
        std::fabs(circular_difference_cycles(k.osc_cal, k.portrait_cal)) > c.disagreement_cycles;
    s.disagree_time = disagree ? s.disagree_time + k.dt : S(0);
    k.locked =
        k.converged && frequency_stable && !(disagree && s.disagree_time <= c.max_disagreement_s);
  }

  // Lose the convergence; keep the normalizer so a restart is seen at once.
  void lose_convergence(State& s, S x) const noexcept {
    const State keep = s;
    s = State{};
    s.started = true;
    s.mean = keep.mean;
    s.variance = keep.variance;
    s.integral = keep.integral;
    s.integral_mean = keep.integral_mean;
    s.last_x = x;
    s.omega = two_pi_ * config_.nominal_frequency_hz;
    s.omega_average = s.omega;
    s.omega_average2 = s.omega;
    s.restarts = keep.restarts + 1;
    s.reseeds = keep.reseeds;
    s.portrait_calibrated = false;
    s.last_output = keep.last_output;
  }

  // The portrait's offset: a circular EMA of (oscillator - portrait) while the oscillator is
  // locked.
  void follow_portrait_offset(State& s, const Step& k) const noexcept {
    const S target = two_pi_ * circular_difference_cycles(k.osc_cal, k.psi_cycles);
    if (!s.portrait_calibrated) {
      s.p_re = std::cos(target);
      s.p_im = std::sin(target);
      s.portrait_calibrated = true;
    } else {
      const S a_p = S(1) - std::exp(-k.dt / config_.portrait_calibration_time_constant_s);
      s.p_re += a_p * (std::cos(target) - s.p_re);
      s.p_im += a_p * (std::sin(target) - s.p_im);
    }
  }

  // 5. Fallback and blend: the weight slews towards the oscillator while it is locked and towards
  // the portrait while it falls back; the output never jumps. Then the output and diagnostics.
  void blend(State& s, Step& k, Output& out) const noexcept {
    const Config& c = config_;
    const S slew = k.dt / c.blend_time_s;
    if (k.locked) s.locked_time += k.dt;
    const bool fallback = c.portrait_fallback && k.converged && k.portrait_usable && !k.locked;
    if (k.locked) {
      s.weight = std::fmin(S(1), s.weight + slew);
    } else if (fallback) {
      s.weight = std::fmax(S(0), s.weight - slew);
    }
    k.valid = k.locked || fallback;
    S phase = s.last_output;
    if (k.converged) {
      // The portrait enters the output only once it is usable (its offset has followed a locked
      // oscillator for portrait_min_calibration_s), and then with its offset as updated above.
      // A freshly calibrated portrait carries its harmonic distortion at that one instant (up to
      // 0.15 cycle on the hip curve) until its EMA averages it out, so blending it in at once
      // would put that error into the first valid seconds.
      const S w = k.portrait_usable ? s.weight : S(1);
      const S base = k.portrait_usable
                         ? wrap_unit_cycles(k.psi_cycles + std::atan2(s.p_im, s.p_re) / two_pi_)
                         : k.osc_cal;
      phase = wrap_unit_cycles(base + w * circular_difference_cycles(k.osc_cal, base));
    } else if (s.bootstrapped) {
      phase = k.osc_cal;
    }
    s.last_output = phase;
    write_output(s, k, phase, out);
  }

  void write_output(const State& s, const Step& k, S phase, Output& out) const noexcept {
    const Config& c = config_;
    out.phase_cycles = phase;
    const S omega_out = s.bootstrapped ? s.omega : two_pi_ * c.nominal_frequency_hz;
    out.frequency_hz = omega_out / two_pi_;
    out.cadence_scale = out.frequency_hz / c.nominal_frequency_hz;
    out.valid = k.valid;
    out.confidence =
        !k.valid ? S(0)
                 : (k.locked ? S(0.5) + S(0.5) * std::fmin(S(1), S(2) * k.coherence) * s.weight
                             : S(0.5));
    HumanPhaseDiagnostics<S>& d = out.diagnostics;
    d.mode = !k.valid ? HumanPhaseMode::Invalid
                      : (k.locked && s.weight >= S(1) ? HumanPhaseMode::Oscillator
                                                      : HumanPhaseMode::PhasePortrait);
    d.oscillator_phase_cycles = k.osc_cal;
    d.portrait_phase_cycles = k.portrait_cal;
    d.raw_portrait_phase_cycles = k.psi_cycles;
    d.blend_weight = s.weight;
    d.amplitude_rad = k.amplitude;
    d.mean_rad = s.mean;
    d.lock_coherence = k.coherence;
    d.crossing_period_s = s.period;
    d.time_since_crossing_s = s.time_since_crossing;
    d.cycles_since_start = s.crossings;
    d.restarts = s.restarts;
    d.reseeds = s.reseeds;
    d.standstill = k.standstill;
    d.gap = k.gap;
  }

  static constexpr S two_pi_ = S(2) * kPi<S>;

  Config config_{};
  State state_{};
};

}  // namespace phasesync
