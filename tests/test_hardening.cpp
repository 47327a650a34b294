// Hardening of the real-time calls (docs/decisions.md, "Bad input and lost human phase"): each case
// of the outside check gives an error that changes nothing (or a documented result), never NaN or
// Inf on an Ok result; then a seeded random walk over extreme finite inputs
// (PHASESYNC_HARDENING_STEPS steps per scalar type, default 10^5; the 10^7 run is reported
// in docs/results.md).
#include "support/allocation_guard.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <random>
#include <string>

#include "phasesync/phasesync.hpp"
#include "support/property.hpp"
#include "support/synthetic_bank.hpp"

using namespace phasesync;
using namespace phasesync_test;

namespace {

template <typename S>
struct Snapshot {
  PhaseCursor<S> cursor;
  SynchronizerDiagnostics<S> diagnostics;
  S filtered;
  bool estimator_initialized;
  S held;
  static Snapshot of(const PhaseSynchronizer<S>& s) {
    return {s.cursor(), s.diagnostics(), s.estimator().filtered_offset_cycles(),
            s.estimator().initialized(), s.held_cadence_scale()};
  }
  bool operator==(const Snapshot& o) const {
    return cursor.cycle == o.cursor.cycle && cursor.frame == o.cursor.frame &&
           diagnostics.steps == o.diagnostics.steps && diagnostics.jumps == o.diagnostics.jumps &&
           diagnostics.saturated_steps == o.diagnostics.saturated_steps &&
           diagnostics.human_phase_unavailable_steps ==
               o.diagnostics.human_phase_unavailable_steps &&
           filtered == o.filtered && estimator_initialized == o.estimator_initialized &&
           held == o.held;
  }
};

template <typename S>
bool frame_finite(const ReferenceFrame<S>& f) {
  bool ok = f.cursor.is_finite() && std::isfinite(f.phase_cycles) &&
            std::isfinite(f.playback_scale) && f.joint_position_rad.allFinite() &&
            f.joint_velocity_radps.allFinite() && f.torso_orientation.coeffs().allFinite();
  for (const auto& b : f.bodies) {
    ok = ok && b.position_m.allFinite() && b.orientation.coeffs().allFinite() &&
         b.linear_velocity_mps.allFinite() && b.angular_velocity_radps.allFinite();
  }
  return ok;
}

template <typename S>
bool frame_finite(const PreviewFrame<S>& f) {
  return f.cursor.is_finite() && std::isfinite(f.phase_cycles) && std::isfinite(f.playback_scale) &&
         f.joint_position_rad.allFinite() && f.joint_velocity_radps.allFinite();
}

template <typename S>
bool output_finite(const SynchronizerOutput<S>& o) {
  return frame_finite(o.current) && frame_finite(o.previews[0]) && frame_finite(o.previews[1]) &&
         std::isfinite(o.delta) && std::isfinite(o.playback_scale) &&
         std::isfinite(o.delivered_phase_cycles) && std::isfinite(o.robot_phase_cycles) &&
         std::isfinite(o.human_error_cycles) && std::isfinite(o.filtered_robot_error_cycles) &&
         std::isfinite(o.raw_robot_offset_cycles) && std::isfinite(o.estimator_cost) &&
         std::isfinite(o.jump_cycles) && o.next_cursor.is_finite() &&
         std::isfinite(o.descriptor.cadence_scale);
}

// A finite value drawn to hit the edges: ordinary, huge, tiny, subnormal, the largest finite,
// zero, any sign.
template <typename S>
S extreme(std::mt19937_64& rng, S ordinary_lo, S ordinary_hi) {
  using L = std::numeric_limits<S>;
  const int kind = int(rng() % 8);
  const S sign = (rng() & 1) ? S(1) : S(-1);
  switch (kind) {
    case 0:
    case 1:
    case 2:
      return uniform<S>(rng, ordinary_lo, ordinary_hi);
    case 3: {  // any exponent
      const int e = int(rng() % unsigned(L::max_exponent - L::min_exponent)) + L::min_exponent;
      return sign * std::ldexp(uniform<S>(rng, S(0.5), S(1)), e);
    }
    case 4:
      return sign * L::max();
    case 5:
      return sign * L::denorm_min();
    case 6:
      return S(0);
    default:
      return sign * std::nextafter(L::max(), S(0)) * uniform<S>(rng, S(0.5), S(1));
  }
}

}  // namespace

TEMPLATE_TEST_CASE("cursor advance refuses steps that would overflow the cycle counter",
                   "[hardening]", float, double) {
  using S = TestType;
  PhaseCursor<S> c = PhaseCursor<S>::from_phase(S(0.3), 62);
  const PhaseCursor<S> before = c;
  for (S delta : {S(5.8e20), S(-5.8e20), S(1e30), std::numeric_limits<S>::max(),
                  -std::numeric_limits<S>::max()}) {
    CHECK(c.advance(delta, 62) == Result::ErrorMagnitudeOutOfRange);
    CHECK(c.cycle == before.cycle);
    CHECK(c.frame == before.frame);
  }
  CHECK(c.advance(std::numeric_limits<S>::infinity(), 62) == Result::ErrorNonFinite);
  CHECK(c.advance(std::numeric_limits<S>::quiet_NaN(), 62) == Result::ErrorNonFinite);
  CHECK(c.frame == before.frame);
  // Near the limit of the counter itself.
  PhaseCursor<S> far;
  far.cycle = std::numeric_limits<std::int64_t>::max() - 1;
  CHECK(far.advance(S(200), 62) == Result::ErrorMagnitudeOutOfRange);
  CHECK(far.cycle == std::numeric_limits<std::int64_t>::max() - 1);
  // An ordinary large advance still works (and lands forward).
  CHECK(c.advance(S(6200), 62) == Result::Ok);
  CHECK(c.cycle == before.cycle + 100);
}

TEMPLATE_TEST_CASE("synchronizer: the outside check's cases are errors that change nothing",
                   "[hardening]", float, double) {
  using S = TestType;
  using L = std::numeric_limits<S>;
  auto bank = make_synthetic_bank<S>();
  PhaseSynchronizer<S> sync;
  REQUIRE(sync.init(bank->view(), SynchronizerConfig<S>{}) == Result::Ok);
  SynchronizerInput<S> good;
  SynchronizerOutput<S> out;
  for (int k = 0; k < 10; ++k) REQUIRE(sync.step(good, out) == Result::Ok);
  const Snapshot<S> before = Snapshot<S>::of(sync);

  auto expect = [&](SynchronizerInput<S> in, Result r) {
    CHECK(sync.step(in, out) == r);
    CHECK(Snapshot<S>::of(sync) == before);
  };
  // Cadence scale or dt large enough for a 5.7e20-frame advance, and values near the maximum.
  SynchronizerInput<S> in = good;
  in.cadence_scale = S(1e19);
  expect(in, Result::ErrorMagnitudeOutOfRange);
  in.cadence_scale = L::max();
  expect(in, Result::ErrorMagnitudeOutOfRange);
  in = good;
  in.dt_s = S(1e19);
  expect(in, Result::ErrorMagnitudeOutOfRange);
  in.dt_s = L::max();
  expect(in, Result::ErrorMagnitudeOutOfRange);
  in = good;
  in.dt_s = S(1.0001) * sync.config().max_dt_s;
  expect(in, Result::ErrorMagnitudeOutOfRange);
  // Joint angles whose squared error is +Inf: 1e20 in float, 1e155 in double.
  const S huge = sizeof(S) == 4 ? S(1e20) : S(1e155);
  in = good;
  in.joint_position_rad[3] = huge;
  expect(in, Result::ErrorMagnitudeOutOfRange);
  in = good;
  in.joint_velocity_radps[0] = -huge;
  expect(in, Result::ErrorMagnitudeOutOfRange);
  in = good;
  in.joint_position_rad[1] = L::max();
  expect(in, Result::ErrorMagnitudeOutOfRange);
  // A huge human phase is wrapped, not an error; the step is Ok and finite.
  in = good;
  in.human_phase_cycles = L::max();
  CHECK(sync.step(in, out) == Result::Ok);
  CHECK(output_finite(out));
}

TEST_CASE("float: an unwrapped human phase is wrapped before the error (Eq. 3)", "[hardening]") {
  // 10^4 and 10^6 cycles: the error was 0.18 deg and 11 deg off when computed before wrapping.
  auto bank = make_synthetic_bank<float>();
  for (float cycles : {1e4f, 1e6f}) {
    PhaseSynchronizer<float> a, b;
    REQUIRE(a.init(bank->view(), SynchronizerConfig<float>{}) == Result::Ok);
    REQUIRE(b.init(bank->view(), SynchronizerConfig<float>{}) == Result::Ok);
    SynchronizerInput<float> in;
    SynchronizerOutput<float> oa, ob;
    for (int k = 0; k < 200; ++k) {
      in.human_phase_cycles = 0.25f;
      REQUIRE(a.step(in, oa) == Result::Ok);
      in.human_phase_cycles = cycles + 0.25f;  // exact in float at both magnitudes
      REQUIRE(b.step(in, ob) == Result::Ok);
      REQUIRE(oa.human_error_cycles == ob.human_error_cycles);
      REQUIRE(oa.delivered_phase_cycles == ob.delivered_phase_cycles);
    }
  }
}

TEMPLATE_TEST_CASE("FC and FC reset keep delta = 0 while the human phase is lost", "[hardening]",
                   float, double) {
  using S = TestType;
  auto bank = make_synthetic_bank<S>();
  for (RateRule rule : {RateRule::FixedClock, RateRule::FixedClockReset}) {
    SynchronizerConfig<S> cfg;
    cfg.rate.rule = rule;
    cfg.human_phase_loss = HumanPhaseLossPolicy::ContinueRobotRelative;
    PhaseSynchronizer<S> sync;
    REQUIRE(sync.init(bank->view(), cfg) == Result::Ok);
    SynchronizerInput<S> in;
    in.joint_position_rad.setConstant(S(0.4));  // a robot far from the reference: e_r != 0
    SynchronizerOutput<S> out;
    in.human_phase_valid = false;
    for (int k = 0; k < 30; ++k) {
      REQUIRE(sync.step(in, out) == Result::HumanPhaseUnavailable);
      CHECK(out.applied_rule == RateRule::FixedClock);
      CHECK(out.delta == S(0));
    }
  }
  // HCA still falls back to the configured rule.
  SynchronizerConfig<S> cfg;
  PhaseSynchronizer<S> sync;
  REQUIRE(sync.init(bank->view(), cfg) == Result::Ok);
  SynchronizerInput<S> in;
  in.human_phase_valid = false;
  SynchronizerOutput<S> out;
  REQUIRE(sync.step(in, out) == Result::HumanPhaseUnavailable);
  CHECK(out.applied_rule == RateRule::RobotRelative);
}

TEMPLATE_TEST_CASE("estimators refuse huge joint angles instead of an infinite cost", "[hardening]",
                   float, double) {
  using S = TestType;
  const S huge = sizeof(S) == 4 ? S(1e20) : S(1e155);
  auto bank = make_synthetic_bank<S>();
  ProprioceptiveRobotPhaseEstimator<S> robot;
  RobotPhaseEstimatorInput<S> rin;
  RobotPhaseEstimatorOutput<S> rout;
  REQUIRE(robot.update(bank->view(), rin, rout) == Result::Ok);
  const S filtered = robot.filtered_offset_cycles();
  rin.joint_position_rad[2] = huge;
  CHECK(robot.update(bank->view(), rin, rout) == Result::ErrorMagnitudeOutOfRange);
  CHECK(robot.filtered_offset_cycles() == filtered);
  rin.joint_position_rad[2] = S(0);
  rin.delivered_cursor.frame = S(1e9);  // not a normalized cursor
  CHECK(robot.update(bank->view(), rin, rout) == Result::ErrorIndexOutOfRange);

  HumanPhaseEstimator<S> human;
  HumanPhaseEstimatorInput<S> hin;
  HumanPhaseEstimatorOutput<S> hout;
  REQUIRE_FALSE(is_error(human.step(hin, hout)));
  hin.hip_angle_rad = huge;
  CHECK(human.step(hin, hout) == Result::ErrorMagnitudeOutOfRange);
  hin.hip_angle_rad = S(0);
  hin.has_thigh_angular_velocity = true;
  hin.thigh_angular_velocity_radps = -huge;
  CHECK(human.step(hin, hout) == Result::ErrorMagnitudeOutOfRange);
}

TEMPLATE_TEST_CASE(
    "random steps with extreme finite inputs: Ok is always finite, errors change "
    "nothing",
    "[hardening]", float, double) {
  using S = TestType;
  long steps = 100000;
  if (const char* env = std::getenv("PHASESYNC_HARDENING_STEPS")) steps = std::atol(env);
  auto bank = make_synthetic_bank<S>();
  auto rng = seeded_rng(sizeof(S) == 4 ? 1401 : 1402);
  const RateRule rules[4] = {RateRule::FixedClock, RateRule::FixedClockReset,
                             RateRule::RobotRelative, RateRule::HumanClockAnchored};
  auto sync = std::make_unique<PhaseSynchronizer<S>>();
  SynchronizerOutput<S> out;
  HumanPhaseEstimator<S> human;
  HumanPhaseEstimatorOutput<S> hout;
  long ok = 0, refused = 0;
  for (long k = 0; k < steps; ++k) {
    if (k % 5000 == 0) {
      SynchronizerConfig<S> cfg;
      cfg.rate.rule = rules[(k / 5000) % 4];
      cfg.human_phase_loss = (k / 20000) % 2 ? HumanPhaseLossPolicy::ContinueFixedClock
                                             : HumanPhaseLossPolicy::ContinueRobotRelative;
      REQUIRE(sync->init(bank->view(), cfg) == Result::Ok);
    }
    SynchronizerInput<S> in;
    in.human_phase_cycles = extreme<S>(rng, S(-3), S(3));
    in.human_phase_valid = rng() % 7 != 0;
    in.human_phase_age_s = rng() % 11 == 0 ? extreme<S>(rng, S(0), S(0.2)) : S(0);
    in.cadence_scale =
        rng() % 3 == 0 ? extreme<S>(rng, S(0.3), S(3)) : uniform<S>(rng, S(0.5), S(2));
    in.dt_s = rng() % 3 == 0 ? extreme<S>(rng, S(1e-4), S(0.1)) : S(1) / S(60);
    in.variant = rng() % 50 == 0 ? int(rng() % 7) - 2 : int(rng() % 3);
    in.encoder_age_s = rng() % 13 == 0 ? extreme<S>(rng, S(0), S(0.1)) : S(0);
    const bool wild = rng() % 2 == 0;
    for (int j = 0; j < kNumJoints; ++j) {
      in.joint_position_rad[j] = wild ? extreme<S>(rng, S(-2), S(2)) : uniform<S>(rng, S(-1), S(1));
      in.joint_velocity_radps[j] =
          wild ? extreme<S>(rng, S(-20), S(20)) : uniform<S>(rng, S(-5), S(5));
    }
    const Snapshot<S> before = Snapshot<S>::of(*sync);
    const Result r = sync->step(in, out);
    if (is_error(r)) {
      ++refused;
      REQUIRE(Snapshot<S>::of(*sync) == before);
    } else {
      ++ok;
      REQUIRE(output_finite(out));
      REQUIRE(out.robot_phase_cycles >= S(0));
      REQUIRE(out.robot_phase_cycles < S(1));
      REQUIRE(sync->cursor().frame >= S(0));
      REQUIRE(sync->cursor().frame < S(62));
    }
    HumanPhaseEstimatorInput<S> hin;
    hin.hip_angle_rad = in.joint_position_rad[0];
    hin.has_thigh_angular_velocity = rng() % 2 == 0;
    hin.thigh_angular_velocity_radps = in.joint_velocity_radps[0];
    hin.dt_s = in.dt_s;
    if (!is_error(human.step(hin, hout))) {
      REQUIRE(std::isfinite(hout.phase_cycles));
      REQUIRE(std::isfinite(hout.cadence_scale));
      REQUIRE(std::isfinite(hout.frequency_hz));
      REQUIRE(std::isfinite(hout.confidence));
    }
  }
  WARN(steps << " random steps: " << ok << " Ok or degraded, all finite; " << refused
             << " refused, state unchanged");
  CHECK(ok > steps / 10);
  CHECK(refused > steps / 10);
}
