// HeelContactCalibration (docs/changing-gait.md): the calibration walk's offset from heel
// contacts, for float and double: the learned offset, invalid contacts ignored, the walk's end,
// bad input refused without a state change, no allocation.
#include "support/allocation_guard.hpp"  // first: defines EIGEN_RUNTIME_NO_MALLOC

#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "phasesync/heel_contact_calibration.hpp"

using namespace phasesync;

TEMPLATE_TEST_CASE("heel contact calibration learns the offset of the first strides",
                   "[heel_contact_calibration]", float, double) {
  using S = TestType;
  HeelContactCalibration<S> cal;
  HeelContactCalibrationConfig<S> cfg;
  cfg.strides = 4;
  REQUIRE(cal.configure(cfg) == Result::Ok);
  CHECK(cal.offset_cycles() == S(0));
  // The estimate reads 0.5 + 0.07 at the contacts, with +-0.01 stride-to-stride scatter and the
  // wrap at 1 crossed by none (0.57 +- 0.01); an invalid contact in between is ignored.
  const S at_contact[] = {S(0.58), S(0.56), S(0.9), S(0.57), S(0.57)};
  const bool valid[] = {true, true, false, true, true};
  for (int i = 0; i < 5; ++i) REQUIRE(cal.add_contact(at_contact[i], valid[i]) == Result::Ok);
  CHECK(cal.done());
  CHECK(cal.contacts() == 4);
  CHECK(cal.offset_cycles() == Approx(0.07).margin(1e-5));
  // After the walk every contact is ignored: the device runs on the hip alone.
  REQUIRE(cal.add_contact(S(0.2), true) == Result::Ok);
  CHECK(cal.offset_cycles() == Approx(0.07).margin(1e-5));
  CHECK(cal.corrected(S(0.05)) == Approx(0.98).margin(1e-5));
}

TEMPLATE_TEST_CASE("heel contact calibration averages across the wrap",
                   "[heel_contact_calibration]", float, double) {
  using S = TestType;
  HeelContactCalibration<S> cal;
  HeelContactCalibrationConfig<S> cfg;
  cfg.strides = 2;
  cfg.contact_phase_cycles = S(0);
  REQUIRE(cal.configure(cfg) == Result::Ok);
  // 0.98 and 0.02 are both 0.02 from the contact phase 0: the circular mean is 0, not 0.5.
  cal.add_contact(S(0.98), true);
  cal.add_contact(S(0.02), true);
  CHECK(std::fabs(cal.offset_cycles()) < S(1e-5));
}

TEMPLATE_TEST_CASE("heel contact calibration refuses bad input and bad configs",
                   "[heel_contact_calibration]", float, double) {
  using S = TestType;
  HeelContactCalibration<S> cal;
  REQUIRE(cal.add_contact(S(0.6), true) == Result::Ok);
  const HeelContactCalibration<S> before = cal;
  CHECK(cal.add_contact(std::numeric_limits<S>::quiet_NaN(), true) == Result::ErrorNonFinite);
  CHECK(cal.add_contact(std::numeric_limits<S>::infinity(), false) == Result::ErrorNonFinite);
  CHECK(cal.same_state(before));
  CHECK(cal.corrected(std::numeric_limits<S>::quiet_NaN()) == S(0));

  HeelContactCalibrationConfig<S> bad;
  bad.strides = 0;
  CHECK(cal.configure(bad) == Result::ErrorInvalidConfig);
  bad.strides = 10;
  bad.contact_phase_cycles = S(1);
  CHECK(cal.configure(bad) == Result::ErrorInvalidConfig);
  bad.contact_phase_cycles = std::numeric_limits<S>::quiet_NaN();
  CHECK(cal.configure(bad) == Result::ErrorInvalidConfig);
  CHECK(cal.same_state(before));  // a refused configuration changes nothing either
}

TEMPLATE_TEST_CASE("heel contact calibration does not allocate", "[heel_contact_calibration]",
                   float, double) {
  using S = TestType;
  HeelContactCalibration<S> cal;
  phasesync_test::NoAllocationScope guard;
  for (int i = 0; i < 20; ++i) cal.add_contact(S(0.5) + S(0.001) * S(i), i % 3 != 0);
  S sink = cal.corrected(S(0.3)) + cal.offset_cycles();
  CHECK(std::isfinite(double(sink)));
  cal.reset();
  CHECK(guard.allocations() == 0);
}
