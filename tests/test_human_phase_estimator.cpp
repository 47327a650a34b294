// HumanPhaseEstimator (docs/human-phase.md): convergence, accuracy, cadence steps, standstill, bad
// input and allocation, on synthetic hip signals from the paper bank at a known true phase. The
// bounds are the measured figures (docs/human-phase.md) with a margin; see each test for both.
#include "support/allocation_guard.hpp"  // first: defines EIGEN_RUNTIME_NO_MALLOC

#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "phasesync/frame_query.hpp"
#include "phasesync/human_phase_estimator.hpp"
#include "support/paper_bank.hpp"
#include "support/property.hpp"

using namespace phasesync;

namespace {

// Synthetic wearer: the bank's left hip at a true unwrapped phase advancing at s(t) f_nom, with
// optional Gaussian angle noise from a fixed seed. hold() keeps the hip at its last angle.
template <typename S>
class SyntheticHip {
 public:
  explicit SyntheticHip(double noise_deg = 0.0, unsigned seed = 7)
      : view_(phasesync_test::paper_bank<S>().view()),
        rng_(seed),
        noise_(0.0, noise_deg * 3.141592653589793 / 180.0),
        noisy_(noise_deg > 0.0) {}

  const MotionBankView<S>& view() const { return view_; }
  double true_phase() const { return wrap_unit_cycles(phase_); }
  double dt() const { return 1.0 / paper::kControlRateHz; }

  // Sample at the current true phase, then advance it by one step at cadence s.
  HumanPhaseEstimatorInput<S> walk(double s) {
    JointVector<S> q, qd;
    interpolate_joints(view_, 0, S(wrap_unit_cycles(phase_) * view_.frames_per_cycle()), S(s), q,
                       qd);
    last_hip_ = double(q[index(Joint::LeftHip)]);
    HumanPhaseEstimatorInput<S> in;
    in.hip_angle_rad = S(last_hip_ + (noisy_ ? noise_(rng_) : 0.0));
    in.thigh_angular_velocity_radps = qd[index(Joint::LeftHip)];
    in.dt_s = S(dt());
    sampled_phase_ = wrap_unit_cycles(phase_);
    phase_ += s * double(view_.nominal_cycle_frequency_hz()) * dt();
    return in;
  }
  HumanPhaseEstimatorInput<S> hold() {
    HumanPhaseEstimatorInput<S> in;
    in.hip_angle_rad = S(last_hip_ + (noisy_ ? noise_(rng_) : 0.0));
    in.dt_s = S(dt());
    sampled_phase_ = wrap_unit_cycles(phase_);
    return in;
  }
  // True phase of the last sample returned.
  double sampled_phase() const { return sampled_phase_; }

 private:
  MotionBankView<S> view_;
  std::mt19937 rng_;
  std::normal_distribution<double> noise_;
  bool noisy_;
  double phase_ = 0.0;
  double sampled_phase_ = 0.0;
  double last_hip_ = 0.0;
};

template <typename S>
HumanPhaseEstimator<S> make_estimator(const MotionBankView<S>& view) {
  HumanPhaseEstimatorConfig<S> c;
  c.reference_fundamental_phase_cycles = reference_fundamental_phase_cycles(view, 0);
  HumanPhaseEstimator<S> e;
  REQUIRE(e.configure(c) == Result::Ok);
  return e;
}

template <typename S>
void check_finite(const HumanPhaseEstimatorOutput<S>& out) {
  REQUIRE(std::isfinite(double(out.phase_cycles)));
  REQUIRE(out.phase_cycles >= S(0));
  REQUIRE(out.phase_cycles < S(1));
  REQUIRE(std::isfinite(double(out.cadence_scale)));
  REQUIRE(std::isfinite(double(out.frequency_hz)));
  REQUIRE(std::isfinite(double(out.confidence)));
}

// Walks at cadence s for `seconds`; returns the time of the last step that was invalid or off by
// more than band_cycles (relative to the start of the walk; -1 if none), and accumulates the error
// of valid steps after `settle_s` in stats.
template <typename S>
double walk(HumanPhaseEstimator<S>& est, SyntheticHip<S>& hip, double s, double seconds,
            double band_cycles, double settle_s, CircularErrorStats<double>* stats = nullptr,
            HumanPhaseEstimatorOutput<S>* last = nullptr) {
  const long steps = std::lround(seconds / hip.dt());
  double last_bad = -1.0;
  HumanPhaseEstimatorOutput<S> out;
  for (long k = 0; k < steps; ++k) {
    const double t = double(k) * hip.dt();
    const Result r = est.step(hip.walk(s), out);
    REQUIRE(!is_error(r));
    REQUIRE((r == Result::Ok) == out.valid);
    check_finite(out);
    const double e = circular_difference_cycles(double(out.phase_cycles), hip.sampled_phase());
    if (!out.valid || std::fabs(e) > band_cycles) last_bad = t;
    if (stats && out.valid && t >= settle_s) stats->add_error(e);
  }
  if (last) *last = out;
  return last_bad;
}

}  // namespace

TEMPLATE_TEST_CASE("human phase estimator: defaults validate and match the shipped bank",
                   "[human_phase_estimator]", float, double) {
  using S = TestType;
  HumanPhaseEstimatorConfig<S> c;
  CHECK(bool(c.validate()));
  CHECK(c.nominal_frequency_hz == Approx(60.0 / 62.0));
  const auto view = phasesync_test::paper_bank<S>().view();
  // The documented default is the bank's left-hip fundamental phase, for every variant.
  for (int v : {0, 8, 16}) {
    CHECK(double(c.reference_fundamental_phase_cycles) ==
          Approx(double(reference_fundamental_phase_cycles(view, v))).margin(1e-4));
  }
  // A shifted curve shifts the phase of its fundamental by the same amount (sign check).
  CHECK(double(reference_fundamental_phase_cycles(view, 0, index(Joint::RightHip))) ==
        Approx(wrap_unit_cycles(double(c.reference_fundamental_phase_cycles) - 0.5)).margin(2e-3));

  HumanPhaseEstimatorConfig<S> bad = c;
  bad.coupling_gain = S(0);
  CHECK(bad.validate().result == Result::ErrorInvalidConfig);
  bad = c;
  bad.min_cadence_scale = S(3);
  CHECK(bad.validate().result == Result::ErrorInvalidConfig);
  bad = c;
  bad.nominal_frequency_hz = std::numeric_limits<S>::quiet_NaN();
  CHECK(bad.validate().result == Result::ErrorInvalidConfig);
  bad = c;
  bad.min_cycles = 1;
  CHECK(bad.validate().result == Result::ErrorInvalidConfig);
  HumanPhaseEstimator<S> e;
  CHECK(e.configure(bad) == Result::ErrorInvalidConfig);
}

TEMPLATE_TEST_CASE("human phase estimator converges on a sinusoid", "[human_phase_estimator]",
                   float, double) {
  using S = TestType;
  // theta = 0.3 cos(2 pi phi): the fundamental's phase is 0, so phi_h must equal phi.
  HumanPhaseEstimatorConfig<S> c;
  c.reference_fundamental_phase_cycles = S(0);
  HumanPhaseEstimator<S> est;
  REQUIRE(est.configure(c) == Result::Ok);
  const double dt = 1.0 / 60.0;
  const double f = 0.9;  // Hz, not nominal: the oscillator has to learn it
  HumanPhaseEstimatorOutput<S> out;
  CircularErrorStats<double> stats;
  double first_valid = -1.0;
  for (int k = 0; k < 60 * 30; ++k) {
    const double t = k * dt;
    const double phi = f * t;
    HumanPhaseEstimatorInput<S> in;
    in.hip_angle_rad = S(0.1 + 0.3 * std::cos(2.0 * 3.141592653589793 * phi));
    in.dt_s = S(dt);
    est.step(in, out);
    if (out.valid && first_valid < 0) first_valid = t;
    if (t > 15.0) {
      REQUIRE(out.valid);
      stats.add(double(out.phase_cycles), phi);
    }
  }
  // Measured: valid at about 3.5 s, RMSE 0.1 % of a cycle.
  CHECK(first_valid > 0.0);
  CHECK(first_valid < 6.0);
  CHECK(stats.rmse_cycles() < 0.004);
  CHECK(double(out.frequency_hz) == Approx(f).epsilon(0.01));
}

TEMPLATE_TEST_CASE("human phase estimator converges on gait and tracks it",
                   "[human_phase_estimator]", float, double) {
  using S = TestType;
  SyntheticHip<S> hip(0.5);  // 0.5 deg hip noise, fixed seed
  auto est = make_estimator(hip.view());
  CircularErrorStats<double> stats;
  HumanPhaseEstimatorOutput<S> out;
  const double last_bad = walk(est, hip, 1.0, 40.0, 0.05, 10.0, &stats, &out);
  // Measured (example 03): valid and within 5 % after 3.7 s; steady RMSE 0.46 % of a cycle.
  CHECK(last_bad >= 0.0);  // it did start invalid
  CHECK(last_bad < 6.0);
  CHECK(stats.count() > 60 * 25);
  CHECK(100.0 * stats.rmse_cycles() < 1.0);
  CHECK(std::fabs(stats.mean_cycles()) < 0.005);
  CHECK(double(out.cadence_scale) == Approx(1.0).epsilon(0.03));
  CHECK(out.diagnostics.mode == HumanPhaseMode::Oscillator);
  CHECK(out.confidence > S(0.5));
}

TEMPLATE_TEST_CASE("human phase estimator tracks cadence steps", "[human_phase_estimator]", float,
                   double) {
  using S = TestType;
  for (double target : {0.9, 1.1, 1.3}) {
    CAPTURE(target);
    SyntheticHip<S> hip(0.5);
    auto est = make_estimator(hip.view());
    walk(est, hip, 1.0, 20.0, 0.05, 0.0);
    CircularErrorStats<double> stats;
    HumanPhaseEstimatorOutput<S> out;
    const double last_bad = walk(est, hip, target, 20.0, 0.05, 8.0, &stats, &out);
    // Measured (example 03): back within 5 % for good 0.7-2.8 s after the step; bound 6 s. RMSE
    // 8-20 s after the step: 1.01 % at 1.3x (the lock-in offset is still settling), below 1 % at
    // 0.9x and 1.1x; bound 1.5 %.
    CHECK(last_bad < 6.0);
    CHECK(100.0 * stats.rmse_cycles() < 1.5);
    CHECK(double(out.cadence_scale) == Approx(target).epsilon(0.03));
    CHECK(double(out.frequency_hz) ==
          Approx(target * double(hip.view().nominal_cycle_frequency_hz())).epsilon(0.03));
  }
}

// A steady cadence ramp (docs/changing-gait.md): 0.7 -> 1.3 over 10 s, linear. A single-EMA
// stability test unlocked the oscillator for the whole ramp (omega runs ahead of its 1 s average
// by tau d(omega)/dt, 6 % here) and left most of the ramp to the portrait; the trend-aware test
// keeps it locked.
TEMPLATE_TEST_CASE("human phase estimator stays locked through a cadence ramp",
                   "[human_phase_estimator]", float, double) {
  using S = TestType;
  SyntheticHip<S> hip(0.5);
  auto est = make_estimator(hip.view());
  walk(est, hip, 0.7, 20.0, 0.05, 0.0);
  CircularErrorStats<double> stats;
  HumanPhaseEstimatorOutput<S> out;
  const long steps = std::lround(10.0 / hip.dt());
  long valid = 0, oscillator = 0;
  for (long k = 0; k < steps; ++k) {
    const double s = 0.7 + 0.6 * double(k) / double(steps);
    REQUIRE(!is_error(est.step(hip.walk(s), out)));
    check_finite(out);
    if (!out.valid) continue;
    ++valid;
    oscillator += out.diagnostics.mode == HumanPhaseMode::Oscillator ? 1 : 0;
    stats.add_error(circular_difference_cycles(double(out.phase_cycles), hip.sampled_phase()));
  }
  // Measured (float and double): valid at every ramp sample, in Oscillator mode at 95 % of them,
  // RMSE 1.94 %; with the single-EMA lock test instead, Oscillator mode at 22 % and RMSE 2.57 %.
  // Bounds 90 %, 2.3 %.
  INFO("valid " << valid << ", oscillator " << oscillator << " of " << steps);
  CHECK(double(valid) / double(steps) > 0.9);
  CHECK(double(oscillator) / double(steps) > 0.9);
  CHECK(100.0 * stats.rmse_cycles() < 2.3);
}

TEMPLATE_TEST_CASE("human phase estimator goes invalid at standstill and recovers",
                   "[human_phase_estimator]", float, double) {
  using S = TestType;
  SyntheticHip<S> hip(0.5);
  auto est = make_estimator(hip.view());
  HumanPhaseEstimatorOutput<S> out;
  walk(est, hip, 1.0, 15.0, 0.05, 0.0, nullptr, &out);
  REQUIRE(out.valid);
  const std::int64_t restarts = out.diagnostics.restarts;
  // Stop: hip held (with sensor noise) for 8 s.
  double first_invalid = -1.0;
  S last_phase = out.phase_cycles;
  for (int k = 0; k < 8 * 60; ++k) {
    const double t = k * hip.dt();
    const Result r = est.step(hip.hold(), out);
    REQUIRE(!is_error(r));
    check_finite(out);
    if (!out.valid && first_invalid < 0) first_invalid = t;
    if (first_invalid >= 0) {
      // Once invalid it stays so, and the phase it reports no longer moves.
      REQUIRE(!out.valid);
      REQUIRE(r == Result::HumanPhaseUnavailable);
      REQUIRE(out.confidence == S(0));
      if (t > first_invalid + 0.5) REQUIRE(out.phase_cycles == last_phase);
    }
    last_phase = out.phase_cycles;
  }
  // Timeout 2.5 s after the last crossing, which is at most one cycle before the stop.
  CHECK(first_invalid >= 0.0);
  CHECK(first_invalid < 3.6);
  CHECK(out.diagnostics.restarts == restarts + 1);
  // Go: valid and within 5 % again after at most 6 s (measured 3.4 s).
  const double last_bad = walk(est, hip, 1.0, 20.0, 0.05, 0.0, nullptr, &out);
  CHECK(last_bad >= 0.0);
  CHECK(last_bad < 6.0);
  CHECK(out.valid);
}

TEMPLATE_TEST_CASE("human phase estimator rejects bad input and leaves its state untouched",
                   "[human_phase_estimator]", float, double) {
  using S = TestType;
  SyntheticHip<S> hip;
  auto est = make_estimator(hip.view());
  walk(est, hip, 1.0, 10.0, 0.05, 0.0);
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const S inf = std::numeric_limits<S>::infinity();
  struct Case {
    S hip, gyro, dt;
    bool has_gyro;
    Result expected;
  };
  const Case cases[] = {
      {nan, S(0), S(1) / S(60), false, Result::ErrorNonFinite},
      {inf, S(0), S(1) / S(60), false, Result::ErrorNonFinite},
      {S(0.1), nan, S(1) / S(60), true, Result::ErrorNonFinite},
      {S(0.1), -inf, S(1) / S(60), true, Result::ErrorNonFinite},
      {S(0.1), S(0), nan, false, Result::ErrorNonFinite},
      {S(0.1), S(0), S(0), false, Result::ErrorNonPositiveTimeStep},
      {S(0.1), S(0), S(-0.01), false, Result::ErrorNonPositiveTimeStep},
  };
  for (const Case& c : cases) {
    const HumanPhaseEstimator<S> before = est;
    HumanPhaseEstimatorOutput<S> out;
    out.phase_cycles = S(0.25);
    HumanPhaseEstimatorInput<S> in;
    in.hip_angle_rad = c.hip;
    in.thigh_angular_velocity_radps = c.gyro;
    in.has_thigh_angular_velocity = c.has_gyro;
    in.dt_s = c.dt;
    CHECK(est.step(in, out) == c.expected);
    CHECK(est.same_state(before));
    CHECK(out.phase_cycles == S(0.25));  // output untouched too
  }
  // A NaN gyro that is not flagged as present is not read.
  HumanPhaseEstimatorInput<S> in = hip.walk(1.0);
  in.thigh_angular_velocity_radps = nan;
  HumanPhaseEstimatorOutput<S> out;
  CHECK(!is_error(est.step(in, out)));
  check_finite(out);
}

TEMPLATE_TEST_CASE("human phase estimator: a sample gap restarts convergence",
                   "[human_phase_estimator]", float, double) {
  using S = TestType;
  SyntheticHip<S> hip;
  auto est = make_estimator(hip.view());
  HumanPhaseEstimatorOutput<S> out;
  walk(est, hip, 1.0, 15.0, 0.05, 0.0, nullptr, &out);
  REQUIRE(out.valid);
  HumanPhaseEstimatorInput<S> in = hip.walk(1.0);
  in.dt_s = S(1.0);  // a 1 s dropout, above max_gap_s = 0.25 s
  CHECK(est.step(in, out) == Result::HumanPhaseUnavailable);
  CHECK(!out.valid);
  CHECK(out.diagnostics.gap);
  check_finite(out);
  const double last_bad = walk(est, hip, 1.0, 15.0, 0.05, 0.0, nullptr, &out);
  CHECK(last_bad < 6.0);
  CHECK(out.valid);
}

TEMPLATE_TEST_CASE("human phase estimator with the thigh angular velocity",
                   "[human_phase_estimator]", float, double) {
  using S = TestType;
  SyntheticHip<S> hip(0.5);
  auto est = make_estimator(hip.view());
  CircularErrorStats<double> stats;
  HumanPhaseEstimatorOutput<S> out;
  const long steps = 40 * 60;
  for (long k = 0; k < steps; ++k) {
    HumanPhaseEstimatorInput<S> in = hip.walk(1.0);
    in.has_thigh_angular_velocity = true;
    REQUIRE(!is_error(est.step(in, out)));
    if (k * hip.dt() > 10.0 && out.valid) {
      stats.add(double(out.phase_cycles), hip.sampled_phase());
    }
  }
  CHECK(out.valid);
  CHECK(100.0 * stats.rmse_cycles() < 2.0);
}

TEMPLATE_TEST_CASE("human phase estimator never outputs NaN on arbitrary finite input",
                   "[human_phase_estimator]", float, double) {
  using S = TestType;
  auto rng = phasesync_test::seeded_rng(55);
  HumanPhaseEstimator<S> est;
  HumanPhaseEstimatorOutput<S> out;
  const long n = phasesync_test::property_cases(20000);
  for (long k = 0; k < n; ++k) {
    HumanPhaseEstimatorInput<S> in;
    const int kind = int(k / 997) % 3;
    in.hip_angle_rad = kind == 0   ? phasesync_test::uniform<S>(rng, S(-1e3), S(1e3))
                       : kind == 1 ? phasesync_test::uniform<S>(rng, S(-0.5), S(0.5))
                                   : S(0.2);
    in.thigh_angular_velocity_radps = phasesync_test::uniform<S>(rng, S(-50), S(50));
    in.has_thigh_angular_velocity = (k % 2) == 0;
    in.dt_s = phasesync_test::uniform<S>(rng, S(1e-4), S(0.3));
    CAPTURE(k, in.hip_angle_rad, in.thigh_angular_velocity_radps, in.has_thigh_angular_velocity,
            in.dt_s);
    REQUIRE(!is_error(est.step(in, out)));
    check_finite(out);
    REQUIRE(out.cadence_scale >= est.config().min_cadence_scale * S(0.999));
    REQUIRE(out.cadence_scale <= est.config().max_cadence_scale * S(1.001));
  }
}

TEMPLATE_TEST_CASE("human phase estimator step does not allocate", "[human_phase_estimator]", float,
                   double) {
  using S = TestType;
  SyntheticHip<S> hip(0.5);
  auto est = make_estimator(hip.view());
  HumanPhaseEstimatorOutput<S> out;
  std::vector<HumanPhaseEstimatorInput<S>> inputs;
  for (int k = 0; k < 1200; ++k) inputs.push_back(hip.walk(k < 600 ? 1.0 : 1.3));
  for (int k = 0; k < 300; ++k) inputs.push_back(hip.hold());
  phasesync_test::NoAllocationScope guard;
  for (const auto& in : inputs) est.step(in, out);
  est.reset();
  CHECK(guard.allocations() == 0);
}

TEMPLATE_TEST_CASE("human phase estimator keeps its accuracy over a two-hour walk",
                   "[human_phase_estimator]", float, double) {
  using S = TestType;
  // No absolute clock is kept (only the time since the last crossing), so a float estimator must
  // be as good after two hours as after one minute.
  SyntheticHip<S> hip(0.5);
  auto est = make_estimator(hip.view());
  walk(est, hip, 1.0, 2.0 * 3600.0, 1.0, 1e9);
  CircularErrorStats<double> stats;
  HumanPhaseEstimatorOutput<S> out;
  const double last_bad = walk(est, hip, 1.0, 60.0, 0.05, 0.0, &stats, &out);
  CHECK(last_bad < 0.0);  // valid and within 5 % throughout
  CHECK(100.0 * stats.rmse_cycles() < 1.0);
  CHECK(double(out.cadence_scale) == Approx(1.0).epsilon(0.03));
}

// Regression: the portrait enters the output only once it is usable. Before the fix, the first
// locked sample blended with the uncalibrated portrait (0.4 cycle off for one sample on the
// simulator's reconstructed hip), and the next seconds with a portrait calibrated at a single
// instant (0.15 cycle off here).
TEMPLATE_TEST_CASE("human phase estimator: no outlier at the first valid sample",
                   "[human_phase_estimator]", float, double) {
  using S = TestType;
  for (double noise_deg : {0.0, 0.5}) {
    SyntheticHip<S> hip(noise_deg);
    auto est = make_estimator(hip.view());
    HumanPhaseEstimatorOutput<S> out;
    double worst = 0.0, worst_t = 0.0, first_t = -1.0, first_err = 0.0;
    int valid_samples = 0;
    for (int k = 0; k < 20 * 60; ++k) {
      REQUIRE(!is_error(est.step(hip.walk(1.0), out)));
      if (!out.valid) continue;
      ++valid_samples;
      const double e =
          std::fabs(circular_difference_cycles(double(out.phase_cycles), hip.sampled_phase()));
      if (first_t < 0) {
        first_t = k * hip.dt();
        first_err = e;
      }
      if (e > worst) {
        worst = e;
        worst_t = k * hip.dt();
      }
    }
    INFO("noise " << noise_deg << " deg, worst valid error " << worst << " cycle at " << worst_t
                  << " s; first valid at " << first_t << " s, error " << first_err);
    REQUIRE(valid_samples > 10 * 60);
    // Measured 0.052 for both noise levels since min_cycles is 2 (docs/changing-gait.md): the first
    // valid sample is the bootstrap crossing's phase, before the lock-in offset has settled (3e-4
    // and 2.5e-3 with min_cycles 3, one stride later). Bound 0.06, inside the 5 % band plus
    // margin; the outliers this test guards against were 0.15-0.4 cycle.
    CHECK(first_err < 0.06);
    CHECK(worst < 0.08);  // measured 0.038 (no noise) and 0.044 (0.5 deg); 0.15 and 0.17 before
  }
}
