#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <limits>

#include "phasesync/phase_cursor.hpp"
#include "phasesync/reference_rate.hpp"
#include "support/property.hpp"

using namespace phasesync;
using phasesync_test::property_cases;
using phasesync_test::seeded_rng;
using phasesync_test::uniform;

TEMPLATE_TEST_CASE("rate rules follow Eqs. 1 and 5 with the paper's figures", "[reference_rate]",
                   float, double) {
  using S = TestType;
  RateRuleConfig<S> c;
  CHECK(c.human_gain == S(6));
  CHECK(c.robot_gain == S(1.5));
  CHECK(c.rrc_gain == S(1.5));
  CHECK(c.bound == S(0.1));
  CHECK(c.validate());
  CHECK(rate_correction(c, RateRule::FixedClock, S(0.3), S(0.2)) == S(0));
  CHECK(rate_correction(c, RateRule::FixedClockReset, S(0.3), S(0.2)) == S(0));
  CHECK(rate_correction(c, RateRule::RobotRelative, S(0.3), S(0.04)) == Approx(0.06));
  CHECK(rate_correction(c, RateRule::RobotRelative, S(0.0), S(-0.2)) == Approx(-0.1));
  CHECK(rate_correction(c, RateRule::HumanClockAnchored, S(0.01), S(-0.02)) == Approx(0.06 - 0.03));
  CHECK(rate_correction(c, RateRule::HumanClockAnchored, S(0.2), S(0.0)) == Approx(0.1));
  CHECK(rate_correction(c, RateRule::HumanClockAnchored, S(-0.2), S(0.0)) == Approx(-0.1));
}

TEMPLATE_TEST_CASE("set-up validation guarantees forward progression", "[reference_rate]", float,
                   double) {
  using S = TestType;
  RateRuleConfig<S> c;
  c.bound = S(1);
  CHECK_FALSE(c.validate());
  CHECK(c.validate().result == Result::ErrorInvalidConfig);
  c.bound = S(-0.1);
  CHECK_FALSE(c.validate());
  c.bound = std::numeric_limits<S>::quiet_NaN();
  CHECK_FALSE(c.validate());
  c.bound = S(0.25);
  CHECK(c.validate());
  c.human_gain = std::numeric_limits<S>::infinity();
  CHECK_FALSE(c.validate());
}

TEMPLATE_TEST_CASE("FC reset jumps only beyond its threshold, with the sign of e_h",
                   "[reference_rate]", float, double) {
  using S = TestType;
  RateRuleConfig<S> c;
  c.rule = RateRule::FixedClockReset;
  CHECK(reset_jump_cycles(c, S(0.001)) == S(0));
  CHECK(reset_jump_cycles(c, S(0.15)) == S(0.15));
  CHECK(reset_jump_cycles(c, S(-0.25)) == S(-0.25));
}

TEMPLATE_TEST_CASE("cursor advance stays within f_s dt s_omega (1 +- b) for any finite errors",
                   "[reference_rate]", float, double) {
  using S = TestType;
  auto rng = seeded_rng(21);
  const long n = property_cases();
  const RateRule rules[3] = {RateRule::FixedClock, RateRule::RobotRelative,
                             RateRule::HumanClockAnchored};
  for (long i = 0; i < n; ++i) {
    RateRuleConfig<S> c;
    c.bound = uniform<S>(rng, S(0), S(0.99));
    c.human_gain = uniform<S>(rng, S(-50), S(50));
    c.robot_gain = uniform<S>(rng, S(-50), S(50));
    c.rrc_gain = uniform<S>(rng, S(-50), S(50));
    const S e_h = wrap_signed_cycles(uniform<S>(rng, S(-1e3), S(1e3)));
    const S e_r = uniform<S>(rng, S(-1e6), S(1e6));
    const S cadence = std::exp(uniform<S>(rng, S(-5), S(3)));
    const S dt = std::exp(uniform<S>(rng, S(-9), S(0)));
    CAPTURE(i, c.bound, c.human_gain, c.robot_gain, c.rrc_gain, e_h, e_r, cadence, dt);
    const S fs = S(60);
    for (RateRule r : rules) {
      const S d = rate_correction(c, r, e_h, e_r);
      REQUIRE(std::fabs(d) <= c.bound);
      const S adv = cursor_advance_frames(fs, dt, cadence, d);
      const S nominal = fs * dt * cadence;
      REQUIRE(adv > S(0));
      REQUIRE(adv >= nominal * (S(1) - c.bound) * (S(1) - S(1e-5)));
      REQUIRE(adv <= nominal * (S(1) + c.bound) * (S(1) + S(1e-5)));
    }
  }
}

TEMPLATE_TEST_CASE("phase cursor keeps a normalized frame and an exact cycle count",
                   "[phase_cursor]", float, double) {
  using S = TestType;
  const int n = 62;
  auto c = PhaseCursor<S>::from_phase(S(-0.25), n);
  CHECK(c.cycle == 0);
  CHECK(c.frame == Approx(46.5));
  c.advance(S(20), n);
  CHECK(c.cycle == 1);
  CHECK(c.frame == Approx(4.5));
  c.advance(S(-10), n);
  CHECK(c.cycle == 0);
  CHECK(c.frame == Approx(56.5));
  CHECK(c.unwrapped_frames(n) == Approx(56.5));

  // Long float runs keep sub-frame resolution: 10 million steps of 1.25 frames.
  PhaseCursor<S> lc;
  for (int k = 0; k < 10000000; ++k) lc.advance(S(1.25), n);
  CHECK(lc.unwrapped_frames(n) == Approx(12500000.0).margin(1e-3));
  CHECK(lc.frame >= S(0));
  CHECK(lc.frame < S(n));

  auto rng = seeded_rng(22);
  const long m = property_cases();
  PhaseCursor<S> p;
  for (long i = 0; i < m; ++i) {
    const S d = uniform<S>(rng, S(-200), S(200));
    CAPTURE(i, d, p.cycle, p.frame);
    const double before = p.unwrapped_frames(n);
    p.advance(d, n);
    REQUIRE(p.frame >= S(0));
    REQUIRE(p.frame < S(n));
    REQUIRE(p.unwrapped_frames(n) - before ==
            Approx(double(d)).margin(1e-3 * (1.0 + std::fabs(before) * 1e-4)));
  }
}

namespace {

// PhaseCursor::advance() as it was before its in-cycle shortcut (issue 17): always the division.
template <typename S>
PhaseCursor<S> advance_by_division(PhaseCursor<S> c, S delta_frames, int frames_per_cycle) {
  const S n = static_cast<S>(frames_per_cycle);
  S f = c.frame + delta_frames;
  const S turns = std::floor(f / n);
  f -= turns * n;
  std::int64_t cycle = c.cycle + static_cast<std::int64_t>(turns);
  if (f >= n) {
    f -= n;
    ++cycle;
  }
  if (f < S(0)) {
    f += n;
    --cycle;
  }
  if (f >= n) f = S(0);
  c.frame = f;
  c.cycle = cycle;
  return c;
}

}  // namespace

TEMPLATE_TEST_CASE("advance without a division inside the cycle gives the division's bits",
                   "[phase_cursor]", float, double) {
  using S = TestType;
  auto rng = seeded_rng(23);
  const S below_one = std::nextafter(S(1), S(0));
  for (const int n : {1, 3, 62, 100, 1000}) {
    const S ns = S(n);
    // Edges: just below the cycle's end, zeros of both signs, tiny steps, whole cycles.
    const S frames[] = {S(0),           S(-0.0),
                        ns * below_one, std::nextafter(ns, S(0)),
                        ns / S(2),      std::numeric_limits<S>::denorm_min(),
                        S(0.5)};
    const S deltas[] = {S(0), S(-0.0), std::numeric_limits<S>::denorm_min(),  S(1.1), S(-1.1),
                        ns,   -ns,     std::nextafter(ns, S(0)) - ns * S(0.5)};
    long checked = 0;
    auto check = [&](S frame, S delta) {
      if (!(frame >= S(0) && frame < ns)) return;  // a normalized cursor only
      PhaseCursor<S> c;
      c.cycle = 7;
      c.frame = frame;
      const PhaseCursor<S> expected = advance_by_division(c, delta, n);
      REQUIRE(c.advance(delta, n) == Result::Ok);
      INFO("n " << n << " frame " << double(frame) << " delta " << double(delta));
      REQUIRE(std::signbit(c.frame) == std::signbit(expected.frame));
      REQUIRE(c.frame == expected.frame);
      REQUIRE(c.cycle == expected.cycle);
      ++checked;
    };
    for (const S f : frames) {
      for (const S d : deltas) check(f, d);
    }
    for (long i = 0; i < 20000; ++i) check(uniform<S>(rng, S(0), ns), uniform<S>(rng, -ns, ns));
    CHECK(checked > 20000);
  }
}
