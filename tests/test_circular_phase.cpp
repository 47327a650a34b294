#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "phasesync/circular_phase.hpp"
#include "support/property.hpp"

using namespace phasesync;
using phasesync_test::property_cases;
using phasesync_test::seeded_rng;
using phasesync_test::uniform;

TEMPLATE_TEST_CASE("wrap lands in range, exact edges included", "[circular_phase]", float, double) {
  using S = TestType;
  CHECK(wrap_signed_cycles(S(0.5)) == S(-0.5));
  CHECK(wrap_signed_cycles(S(-0.5)) == S(-0.5));
  CHECK(wrap_signed_cycles(S(1.5)) == S(-0.5));
  CHECK(wrap_signed_cycles(S(0)) == S(0));
  CHECK(wrap_unit_cycles(S(1)) == S(0));
  CHECK(wrap_unit_cycles(S(0)) == S(0));
  CHECK(wrap_unit_cycles(S(-1)) == S(0));
  CHECK(wrap_unit_cycles(S(-0.25)) == Approx(0.75));
  // Values a hair away from the edges: the naive formulas return exactly 0.5 / 1.0 here.
  const S tiny = std::numeric_limits<S>::denorm_min();
  CHECK(wrap_unit_cycles(-tiny) < S(1));
  CHECK(wrap_unit_cycles(-tiny) >= S(0));
  const S below = std::nextafter(S(-0.5), S(-1));
  CHECK(wrap_signed_cycles(below) < S(0.5));
  CHECK(wrap_signed_cycles(below) >= S(-0.5));

  auto rng = seeded_rng(11);
  const long n = property_cases();
  for (long i = 0; i < n; ++i) {
    // Mix of wide values and values within a few ulps of half-integers.
    S x = i % 3 == 0 ? uniform<S>(rng, S(-1e4), S(1e4))
                     : S(std::floor(uniform<S>(rng, S(-50), S(50)))) * S(0.5);
    if (i % 3 == 2) x = std::nextafter(x, i % 2 ? S(1e9) : S(-1e9));
    CAPTURE(i, x);
    const S s = wrap_signed_cycles(x);
    const S u = wrap_unit_cycles(x);
    REQUIRE(s >= S(-0.5));
    REQUIRE(s < S(0.5));
    REQUIRE(u >= S(0));
    REQUIRE(u < S(1));
    // Same point on the circle.
    REQUIRE(std::fabs(wrap_signed_cycles(s - u)) <=
            S(8) * std::numeric_limits<S>::epsilon() * std::max(S(1), std::fabs(x)));
  }
}

TEMPLATE_TEST_CASE("circular difference is antisymmetric and shortest", "[circular_phase]", float,
                   double) {
  using S = TestType;
  auto rng = seeded_rng(12);
  const long n = property_cases();
  for (long i = 0; i < n; ++i) {
    const S a = uniform<S>(rng, S(-3), S(3));
    const S b = uniform<S>(rng, S(-3), S(3));
    const S d = circular_difference_cycles(a, b);
    const S e = circular_difference_cycles(b, a);
    CAPTURE(i, a, b);
    REQUIRE(d >= S(-0.5));
    REQUIRE(d < S(0.5));
    if (d != S(-0.5)) {
      REQUIRE(d == -e);  // exact: a - b and b - a are exact negatives in IEEE arithmetic
    } else {
      REQUIRE(e == S(-0.5));  // the one antipodal point maps to -0.5 both ways
    }
  }
  CHECK(circular_difference_cycles(S(0.05), S(0.95)) == Approx(0.1).margin(1e-6));
  CHECK(circular_difference_cycles(S(0.95), S(0.05)) == Approx(-0.1).margin(1e-6));
}

TEMPLATE_TEST_CASE("unit conversions", "[circular_phase]", float, double) {
  using S = TestType;
  CHECK(cycles_to_deg(S(0.25)) == Approx(90));
  CHECK(cycles_to_rad(S(0.5)) == Approx(3.14159265));
  CHECK(rad_to_cycles(cycles_to_rad(S(0.3))) == Approx(0.3));
  CHECK(deg_to_cycles(S(36)) == Approx(0.1));
  CHECK(rad_to_deg(deg_to_rad(S(12.5))) == Approx(12.5));
}

TEMPLATE_TEST_CASE("unwrapper reconstructs a continuous stream", "[circular_phase]", float,
                   double) {
  using S = TestType;
  auto rng = seeded_rng(13);
  for (int trial = 0; trial < 50; ++trial) {
    PhaseUnwrapper<S> un;
    double truth = uniform<double>(rng, -5, 5);
    const double start = truth;
    for (int k = 0; k < 2000; ++k) {
      const double step = uniform<double>(rng, -0.45, 0.45);
      if (k > 0) truth += step;
      const S got = un.update(S(truth - std::floor(truth)));
      // First sample defines turn zero: the unwrapped stream equals truth minus the start turns.
      const double expect = truth - std::floor(start);
      REQUIRE(std::fabs(double(got) - expect) < 1e-3);
    }
  }
  PhaseUnwrapper<S> u;
  u.update(S(0.9));
  CHECK(u.update(S(0.1)) == Approx(1.1));
  CHECK(u.turns() == 1);
  CHECK(u.update(S(0.8)) == Approx(0.8));
  CHECK(u.turns() == 0);
}

TEMPLATE_TEST_CASE("circular error statistics", "[circular_phase]", float, double) {
  using S = TestType;
  CircularErrorStats<S> st;
  st.add(S(0.05), S(0.95));  // +0.1
  st.add(S(0.90), S(0.0));   // -0.1
  st.add(S(0.25), S(0.25));  // 0
  st.add(S(0.20), S(0.0));   // +0.2
  REQUIRE(st.count() == 4);
  CHECK(st.mae_cycles() == Approx(0.1).margin(1e-6));
  CHECK(st.rmse_cycles() == Approx(std::sqrt(0.06 / 4)).margin(1e-6));
  CHECK(st.mae_deg() == Approx(36).margin(1e-3));
  CHECK(st.mean_cycles() == Approx(0.05).margin(1e-6));
  st.reset();
  CHECK(st.count() == 0);
  CHECK(st.mae_cycles() == S(0));
}
