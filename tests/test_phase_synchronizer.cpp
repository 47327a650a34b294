#include "support/allocation_guard.hpp"  // first: defines EIGEN_RUNTIME_NO_MALLOC before Eigen

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <limits>

#include "phasesync/phase_synchronizer.hpp"
#include "support/property.hpp"
#include "support/synthetic_bank.hpp"

using namespace phasesync;
using phasesync_test::make_synthetic_bank;
using phasesync_test::NoAllocationScope;
using phasesync_test::property_cases;
using phasesync_test::seeded_rng;
using phasesync_test::SyntheticGait;
using phasesync_test::uniform;

namespace {

// Encoders of a robot that is exactly `offset` cycles ahead of the delivered cursor.
template <typename S>
void robot_at_offset(const PhaseSynchronizer<S>& sync, double offset, double playback,
                     SynchronizerInput<S>& in) {
  MotionFrame<S> f;
  SyntheticGait<S>().state(double(sync.cursor().frame) / 62.0 + offset, 60.0, f);
  in.joint_position_rad = f.joint_position_rad;
  in.joint_velocity_radps = S(playback) * f.joint_velocity_radps;
}

template <typename S>
bool same_state(const PhaseSynchronizer<S>& a, const PhaseSynchronizer<S>& b) {
  return a.cursor().cycle == b.cursor().cycle && a.cursor().frame == b.cursor().frame &&
         a.estimator().filtered_offset_cycles() == b.estimator().filtered_offset_cycles() &&
         a.estimator().initialized() == b.estimator().initialized() &&
         a.diagnostics().steps == b.diagnostics().steps &&
         a.diagnostics().jumps == b.diagnostics().jumps &&
         a.held_cadence_scale() == b.held_cadence_scale();
}

}  // namespace

TEMPLATE_TEST_CASE("step() does not allocate, for every rule", "[phase_synchronizer][realtime]",
                   float, double) {
  using S = TestType;
  auto bank = make_synthetic_bank<S>();
  for (RateRule rule : {RateRule::FixedClock, RateRule::FixedClockReset, RateRule::RobotRelative,
                        RateRule::HumanClockAnchored}) {
    SynchronizerConfig<S> cfg;
    cfg.rate.rule = rule;
    PhaseSynchronizer<S> sync;
    REQUIRE(sync.init(bank->view(), cfg) == Result::Ok);
    SynchronizerInput<S> in;
    SynchronizerOutput<S> out;
    long allocations = 0;
    {
      NoAllocationScope guard;
      for (int k = 0; k < 600; ++k) {
        in.human_phase_cycles = S(0.3) + S(k) / S(62);
        in.human_phase_valid = (k / 100) % 2 == 0;  // exercise the loss path too
        in.joint_position_rad.setConstant(S(0.01) * S(k % 7));
        const Result r = sync.step(in, out);
        if (is_error(r)) break;
      }
      allocations = guard.allocations();
    }
    CHECK(allocations == 0);
    CHECK(sync.diagnostics().steps == 600);
  }
}

TEMPLATE_TEST_CASE("bad input returns a code and leaves state and output untouched",
                   "[phase_synchronizer]", float, double) {
  using S = TestType;
  auto bank = make_synthetic_bank<S>();
  PhaseSynchronizer<S> sync;
  SynchronizerInput<S> in;
  SynchronizerOutput<S> out;
  CHECK(sync.step(in, out) == Result::ErrorNotInitialized);
  REQUIRE(sync.init(bank->view(), SynchronizerConfig<S>{}) == Result::Ok);
  for (int k = 0; k < 20; ++k) REQUIRE(sync.step(in, out) == Result::Ok);
  const PhaseSynchronizer<S> before = sync;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const S inf = std::numeric_limits<S>::infinity();
  out.delta = S(42);

  struct Case {
    const char* name;
    Result expect;
    void (*mutate)(SynchronizerInput<S>&, S, S);
  };
  const Case cases[] = {
      {"NaN encoder", Result::ErrorNonFinite,
       [](SynchronizerInput<S>& i, S n, S) { i.joint_position_rad[2] = n; }},
      {"Inf velocity", Result::ErrorNonFinite,
       [](SynchronizerInput<S>& i, S, S f) { i.joint_velocity_radps[5] = -f; }},
      {"NaN human phase", Result::ErrorNonFinite,
       [](SynchronizerInput<S>& i, S n, S) { i.human_phase_cycles = n; }},
      {"Inf human phase", Result::ErrorNonFinite,
       [](SynchronizerInput<S>& i, S, S f) { i.human_phase_cycles = f; }},
      {"NaN dt", Result::ErrorNonFinite, [](SynchronizerInput<S>& i, S n, S) { i.dt_s = n; }},
      {"zero dt", Result::ErrorNonPositiveTimeStep,
       [](SynchronizerInput<S>& i, S, S) { i.dt_s = S(0); }},
      {"negative dt", Result::ErrorNonPositiveTimeStep,
       [](SynchronizerInput<S>& i, S, S) { i.dt_s = S(-0.01); }},
      {"zero cadence", Result::ErrorNonPositiveCadence,
       [](SynchronizerInput<S>& i, S, S) { i.cadence_scale = S(0); }},
      {"negative cadence", Result::ErrorNonPositiveCadence,
       [](SynchronizerInput<S>& i, S, S) { i.cadence_scale = S(-1); }},
      {"Inf cadence", Result::ErrorNonFinite,
       [](SynchronizerInput<S>& i, S, S f) { i.cadence_scale = f; }},
      {"variant out of range", Result::ErrorIndexOutOfRange,
       [](SynchronizerInput<S>& i, S, S) { i.variant = 3; }},
      {"negative variant", Result::ErrorIndexOutOfRange,
       [](SynchronizerInput<S>& i, S, S) { i.variant = -1; }},
      {"stale encoder", Result::ErrorStaleSensor,
       [](SynchronizerInput<S>& i, S, S) { i.encoder_age_s = S(0.5); }},
      {"NaN encoder age", Result::ErrorNonFinite,
       [](SynchronizerInput<S>& i, S n, S) { i.encoder_age_s = n; }},
  };
  for (const Case& c : cases) {
    SynchronizerInput<S> bad = in;
    c.mutate(bad, nan, inf);
    INFO(c.name);
    CHECK(sync.step(bad, out) == c.expect);
    CHECK(same_state(sync, before));
    CHECK(out.delta == S(42));
  }
  // While the human phase is flagged invalid its value is ignored: no error.
  SynchronizerInput<S> lost = in;
  lost.human_phase_valid = false;
  lost.human_phase_cycles = nan;
  CHECK(sync.step(lost, out) == Result::HumanPhaseUnavailable);
}

TEMPLATE_TEST_CASE("cursor never moves backward and advances within f_s dt s_omega (1 +- b)",
                   "[phase_synchronizer]", float, double) {
  using S = TestType;
  auto bank = make_synthetic_bank<S>();
  auto rng = seeded_rng(51);
  const long n = property_cases();
  const RateRule rules[4] = {RateRule::FixedClock, RateRule::FixedClockReset,
                             RateRule::RobotRelative, RateRule::HumanClockAnchored};
  long steps = 0, jumps = 0;
  for (int r = 0; r < 4; ++r) {
    SynchronizerConfig<S> cfg;
    cfg.rate.rule = rules[r];
    cfg.rate.bound = S(r % 2 ? 0.25 : 0.10);
    PhaseSynchronizer<S> sync;
    REQUIRE(sync.init(bank->view(), cfg) == Result::Ok);
    SynchronizerInput<S> in;
    SynchronizerOutput<S> out;
    for (long k = 0; k < n / 4; ++k) {
      // Any finite input: wild human phases, cadences, time steps, encoders, validity flags.
      in.human_phase_cycles = uniform<S>(rng, S(-1e3), S(1e3));
      in.human_phase_valid = (k % 5) != 0;
      in.cadence_scale = std::exp(uniform<S>(rng, S(-3), S(2)));
      in.dt_s = std::exp(uniform<S>(rng, S(-8), S(-1)));
      in.variant = int(k % 3);
      for (int j = 0; j < 6; ++j) {
        in.joint_position_rad[j] = uniform<S>(rng, S(-1e3), S(1e3));
        in.joint_velocity_radps[j] = uniform<S>(rng, S(-1e4), S(1e4));
      }
      CAPTURE(r, k, in.human_phase_cycles, in.human_phase_valid, in.cadence_scale, in.dt_s,
              in.variant, in.joint_position_rad.transpose(), in.joint_velocity_radps.transpose());
      const double u0 = sync.cursor().unwrapped_frames(62);
      const Result res = sync.step(in, out);
      REQUIRE_FALSE(is_error(res));
      const double u1 = sync.cursor().unwrapped_frames(62);
      const double cadence = double(out.descriptor.cadence_scale);
      const double nominal = 60.0 * double(in.dt_s) * cadence;
      const double b = double(cfg.rate.bound);
      double advance = u1 - u0;
      if (out.jumped) {
        ++jumps;
        REQUIRE(rules[r] == RateRule::FixedClockReset);
        advance -= double(out.jump_cycles) * 62.0;  // the assignment itself is reported
      }
      const double slack = 1e-4 * (1.0 + std::fabs(u0) * 1e-3) + 1e-6 * nominal;
      REQUIRE(advance > 0.0);
      REQUIRE(advance >= nominal * (1.0 - b) - slack);
      REQUIRE(advance <= nominal * (1.0 + b) + slack);
      ++steps;
    }
  }
  CHECK(steps == 4 * (n / 4));
  CHECK(jumps > 0);
}

TEMPLATE_TEST_CASE("HCA settles at e_h = -k_r c / k_h, and RRC drifts at the rate of Eqs. 1-2",
                   "[phase_synchronizer]", float, double) {
  using S = TestType;
  auto bank = make_synthetic_bank<S>();
  ProprioceptiveRobotPhaseEstimator<S> probe;
  const double c = double(probe.candidate_offset_cycles(10));  // robot lags by ~0.063 cycle
  const double cadence = 1.1;

  for (RateRule rule : {RateRule::HumanClockAnchored, RateRule::RobotRelative}) {
    SynchronizerConfig<S> cfg;
    cfg.rate.rule = rule;
    PhaseSynchronizer<S> sync;
    REQUIRE(sync.init(bank->view(), cfg) == Result::Ok);
    SynchronizerInput<S> in;
    SynchronizerOutput<S> out;
    in.cadence_scale = S(cadence);
    double human = 0.0;  // steady human clock, unwrapped cycles
    const double dt = 1.0 / 60.0;
    const double human_rate = cadence * 60.0 / 62.0;  // cycles/s
    double eh_start = 0, u_start = 0, h_start = 0;
    for (int k = 0; k < 3000; ++k) {
      in.human_phase_cycles = S(human - std::floor(human));
      robot_at_offset(sync, c, cadence * (1.0 + double(out.delta)), in);
      const double u_before = sync.cursor().unwrapped_frames(62);
      REQUIRE(sync.step(in, out) == Result::Ok);
      if (k == 2000) {
        eh_start = double(out.human_error_cycles);
        u_start = u_before;
        h_start = human;
      }
      human += human_rate * dt;
    }
    REQUIRE(double(out.filtered_robot_error_cycles) == Approx(c).margin(1e-5));
    if (rule == RateRule::HumanClockAnchored) {
      const double expect = -1.5 * c / 6.0;
      CHECK(double(out.human_error_cycles) == Approx(expect).margin(2e-5));
      CHECK(double(out.delta) == Approx(0.0).margin(2e-3));
      (void)eh_start;
    } else {
      const double delta = std::max(-0.1, std::min(0.1, 1.5 * c));
      CHECK(double(out.delta) == Approx(delta).margin(1e-5));
      // Over the last 999 steps the cursor advanced (1 + delta) times as fast as the human clock.
      const double du_cycles = (sync.cursor().unwrapped_frames(62) - u_start) / 62.0;
      const double dh = human - h_start;
      CHECK(du_cycles / dh == Approx(1.0 + delta).epsilon(1e-4));
      // So e_h drifts at -delta * cadence * f_s / N cycles per second.
      const double drift_per_s = -delta * human_rate;
      CHECK(drift_per_s > 0.0);
      CHECK(dh - du_cycles == Approx(-delta * dh).epsilon(1e-3));
    }
  }
}

TEMPLATE_TEST_CASE("FC reset records one jump and its direction", "[phase_synchronizer]", float,
                   double) {
  using S = TestType;
  auto bank = make_synthetic_bank<S>();
  for (double offset : {0.15, -0.25}) {
    SynchronizerConfig<S> cfg;
    cfg.rate.rule = RateRule::FixedClockReset;
    PhaseSynchronizer<S> sync;
    REQUIRE(sync.init(bank->view(), cfg) == Result::Ok);
    SynchronizerInput<S> in;
    SynchronizerOutput<S> out;
    double human = offset;
    for (int k = 0; k < 300; ++k) {
      in.human_phase_cycles = S(human - std::floor(human));
      REQUIRE(sync.step(in, out) == Result::Ok);
      if (k == 0) {
        CHECK(out.jumped);
        CHECK(double(out.jump_cycles) == Approx(offset).margin(1e-5));
        CHECK(double(out.delivered_phase_cycles) ==
              Approx(offset - std::floor(offset)).margin(1e-5));
      } else {
        CHECK_FALSE(out.jumped);
      }
      human += 1.0 / 62.0;
    }
    CHECK(sync.diagnostics().jumps == 1);
    CHECK(sync.diagnostics().backward_jumps == (offset < 0 ? 1 : 0));
  }
}

TEMPLATE_TEST_CASE("human-phase loss holds the cadence, falls back, and never jumps",
                   "[phase_synchronizer]", float, double) {
  using S = TestType;
  auto bank = make_synthetic_bank<S>();
  for (HumanPhaseLossPolicy policy :
       {HumanPhaseLossPolicy::ContinueRobotRelative, HumanPhaseLossPolicy::ContinueFixedClock}) {
    SynchronizerConfig<S> cfg;
    cfg.human_phase_loss = policy;
    PhaseSynchronizer<S> sync;
    REQUIRE(sync.init(bank->view(), cfg) == Result::Ok);
    SynchronizerInput<S> in;
    SynchronizerOutput<S> out;
    in.cadence_scale = S(1.2);
    double human = 0.3;
    for (int k = 0; k < 400; ++k) {
      const bool lost = k >= 100 && k < 200;
      in.human_phase_valid = !lost;
      in.human_phase_age_s = k >= 200 && k < 220 ? S(1) : S(0);  // stale: also unavailable
      in.cadence_scale = lost ? S(-5) : S(1.2);                  // garbage while lost: ignored
      in.human_phase_cycles = S(human - std::floor(human));
      const double u0 = sync.cursor().unwrapped_frames(62);
      const Result r = sync.step(in, out);
      const bool unavailable = lost || (k >= 200 && k < 220);
      REQUIRE(r == (unavailable ? Result::HumanPhaseUnavailable : Result::Ok));
      REQUIRE_FALSE(out.jumped);
      const double adv = sync.cursor().unwrapped_frames(62) - u0;
      REQUIRE(adv >= 1.2 * 0.9 - 1e-4);
      REQUIRE(adv <= 1.2 * 1.1 + 1e-4);
      if (unavailable) {
        REQUIRE(out.descriptor.cadence_scale == S(1.2));
        REQUIRE(out.applied_rule == (policy == HumanPhaseLossPolicy::ContinueFixedClock
                                         ? RateRule::FixedClock
                                         : RateRule::RobotRelative));
        REQUIRE_FALSE(out.human_phase_used);
      }
      human += 1.2 / 62.0;
    }
    CHECK(sync.diagnostics().human_phase_unavailable_steps == 120);
  }
}

TEMPLATE_TEST_CASE("previews sit +2 and +5 steps ahead at the corrected rate",
                   "[phase_synchronizer]", float, double) {
  using S = TestType;
  auto bank = make_synthetic_bank<S>();
  PhaseSynchronizer<S> sync;
  SynchronizerConfig<S> cfg;
  cfg.initial_phase_cycles = S(0.9);  // previews cross the cycle boundary
  REQUIRE(sync.init(bank->view(), cfg) == Result::Ok);
  SynchronizerInput<S> in;
  in.human_phase_cycles = S(0.95);
  in.cadence_scale = S(1.3);
  SynchronizerOutput<S> out;
  REQUIRE(sync.step(in, out) == Result::Ok);
  const double step_frames = 1.3 * (1.0 + double(out.delta));
  REQUIRE(double(out.delta) > 0.0);
  const double u = out.current.cursor.unwrapped_frames(62);
  CHECK(out.previews[0].cursor.unwrapped_frames(62) - u == Approx(2 * step_frames).epsilon(1e-5));
  CHECK(out.previews[1].cursor.unwrapped_frames(62) - u == Approx(5 * step_frames).epsilon(1e-5));
  CHECK(out.next_cursor.unwrapped_frames(62) - u == Approx(step_frames).epsilon(1e-5));
  CHECK(out.previews[1].cursor.cycle == 1);
  CHECK(out.previews[0].playback_scale == out.playback_scale);
  CHECK(out.current.playback_scale == S(1.3) * (S(1) + out.delta));
}

TEMPLATE_TEST_CASE("a preview is the joint half of the whole frame at its cursor",
                   "[phase_synchronizer]", float, double) {
  using S = TestType;
  auto bank = make_synthetic_bank<S>();
  PhaseSynchronizer<S> sync;
  SynchronizerConfig<S> cfg;
  cfg.initial_phase_cycles = S(0.8);  // the +5 preview crosses the cycle boundary early on
  REQUIRE(sync.init(bank->view(), cfg) == Result::Ok);
  SynchronizerInput<S> in;
  in.cadence_scale = S(1.2);
  SynchronizerOutput<S> out;
  int crossed = 0;
  for (int step = 0; step < 40; ++step) {
    in.human_phase_cycles = S(0.83) + S(step) * S(1.2 / 62.0);
    in.joint_position_rad = JointVector<S>::Constant(S(0.01) * S(step % 7));
    REQUIRE(sync.step(in, out) == Result::Ok);
    for (const PreviewFrame<S>& p : out.previews) {
      ReferenceFrame<S> whole;
      REQUIRE(query_frame(bank->view(), in.variant, p.cursor, p.playback_scale, whole) ==
              Result::Ok);
      // Bit for bit: the same code computes both (detail::interpolate_joint_states).
      CHECK(p.phase_cycles == whole.phase_cycles);
      CHECK(p.playback_scale == out.playback_scale);
      CHECK(p.joint_position_rad == whole.joint_position_rad);
      CHECK(p.joint_velocity_radps == whole.joint_velocity_radps);
      crossed += p.cursor.cycle > out.current.cursor.cycle ? 1 : 0;
    }
  }
  CHECK(crossed > 0);
}

TEMPLATE_TEST_CASE("invalid configurations are explained at set-up", "[phase_synchronizer]", float,
                   double) {
  using S = TestType;
  auto bank = make_synthetic_bank<S>();
  SynchronizerConfig<S> cfg;
  cfg.rate.bound = S(1.0);
  auto v = PhaseSynchronizer<S>::validate(bank->view(), cfg);
  CHECK(v.result == Result::ErrorInvalidConfig);
  CHECK(std::strstr(v.message, "bound") != nullptr);
  PhaseSynchronizer<S> sync;
  CHECK(sync.init(bank->view(), cfg) == Result::ErrorInvalidConfig);
  CHECK_FALSE(sync.initialized());
  CHECK_FALSE(PhaseSynchronizer<S>::validate(MotionBankView<S>{}, SynchronizerConfig<S>{}));
}

TEMPLATE_TEST_CASE(
    "a phi_h jump moves e_h by the jump at once, while HCA's bound keeps the cursor's rate "
    "within (1 +- b): the reference never jumps",
    "[phase_synchronizer][faults]", float, double) {
  using S = TestType;
  auto bank = make_synthetic_bank<S>();
  for (const double jump : {0.1, 0.25, 0.45, -0.1, -0.25, -0.45}) {
    SynchronizerConfig<S> cfg;  // HCA, paper gains, b = 0.10
    PhaseSynchronizer<S> sync;
    REQUIRE(sync.init(bank->view(), cfg) == Result::Ok);
    SynchronizerInput<S> in;
    SynchronizerOutput<S> out;
    double human = 0.0;
    double e_before = 0.0;
    int settled_after = -1;
    for (int k = 0; k < 1200; ++k) {
      if (k == 300) human += jump;  // the glitch: phi_h jumps and stays (a new clock)
      in.human_phase_cycles = S(human - std::floor(human));
      robot_at_offset(sync, 0.0, 1.0, in);
      const double u0 = sync.cursor().unwrapped_frames(62);
      REQUIRE(sync.step(in, out) == Result::Ok);
      const double adv = sync.cursor().unwrapped_frames(62) - u0;
      CAPTURE(jump, k);
      REQUIRE_FALSE(out.jumped);
      REQUIRE(std::fabs(double(out.delta)) <= double(cfg.rate.bound) + 1e-6);
      REQUIRE(adv >= 0.9 - 1e-4);
      REQUIRE(adv <= 1.1 + 1e-4);
      if (k == 299) e_before = double(out.human_error_cycles);
      if (k == 300) {
        // e_h takes the whole jump at once (Eq. 3), wrapped into [-0.5, 0.5).
        double expected = e_before + jump;
        expected -= std::floor(expected + 0.5);
        CHECK(std::fabs(double(out.human_error_cycles) - expected) < 1e-3);
      }
      if (k > 300 && settled_after < 0 && std::fabs(double(out.human_error_cycles)) < 5.0 / 360.0) {
        settled_after = k - 300;
      }
      human += 1.0 / 62.0;
    }
    // The rate bound sets the time: at most b cycles of catch-up per cycle, so a jump of |J|
    // takes at least |J| / b cycles (62 steps each) to absorb.
    CAPTURE(jump, settled_after);
    REQUIRE(settled_after > 0);
    CHECK(double(settled_after) >= (std::fabs(jump) - 5.0 / 360.0) / 0.1 * 62.0 - 2.0);
  }
}
