#include <catch2/catch.hpp>
#include <cmath>

#include "phasesync/frame_query.hpp"
#include "support/property.hpp"
#include "support/synthetic_bank.hpp"

using namespace phasesync;
using phasesync_test::make_synthetic_bank;
using phasesync_test::property_cases;
using phasesync_test::seeded_rng;
using phasesync_test::uniform;

namespace {
template <typename S>
S tol() {
  return std::is_same<S, float>::value ? S(2e-5) : S(1e-12);
}
}  // namespace

TEMPLATE_TEST_CASE("frame query is exact at frame times", "[frame_query]", float, double) {
  using S = TestType;
  auto bank = make_synthetic_bank<S>();
  const auto view = bank->view();
  ReferenceFrame<S> out;
  for (int v = 0; v < 3; ++v) {
    for (int i = 0; i < 62; ++i) {
      PhaseCursor<S> c;
      c.cycle = 3;
      c.frame = S(i);
      REQUIRE(query_frame(view, v, c, S(1), out) == Result::Ok);
      const MotionFrame<S>& f = bank->frame(v, i);
      REQUIRE((out.joint_position_rad - f.joint_position_rad).cwiseAbs().maxCoeff() <= tol<S>());
      REQUIRE((out.joint_velocity_radps - f.joint_velocity_radps).cwiseAbs().maxCoeff() <=
              tol<S>());
      for (int b = 0; b < kNumBodies; ++b) {
        Vec3<S> p = f.bodies[std::size_t(b)].position_m;
        p.x() += S(3) * bank->variant(v).stride_length_m;
        REQUIRE((out.bodies[std::size_t(b)].position_m - p).norm() <= S(10) * tol<S>());
        REQUIRE(std::fabs(std::fabs(out.bodies[std::size_t(b)].orientation.coeffs().dot(
                              f.bodies[std::size_t(b)].orientation.coeffs())) -
                          S(1)) <= S(10) * tol<S>());
      }
    }
  }
}

TEMPLATE_TEST_CASE("frame query is continuous across the cycle boundary", "[frame_query]", float,
                   double) {
  using S = TestType;
  auto bank = make_synthetic_bank<S>();
  const auto view = bank->view();
  ReferenceFrame<S> before, after;
  PhaseCursor<S> c;
  c.cycle = 7;
  c.frame = S(62) - S(1e-3);
  REQUIRE(query_frame(view, 0, c, S(1), before) == Result::Ok);
  c.advance(S(2e-3), 62);
  REQUIRE(c.cycle == 8);
  REQUIRE(query_frame(view, 0, c, S(1), after) == Result::Ok);
  // A step of 2e-3 frame moves the reference by at most velocity * 2e-3 / 60 s.
  CHECK((before.joint_position_rad - after.joint_position_rad).cwiseAbs().maxCoeff() < S(1e-3));
  for (int b = 0; b < kNumBodies; ++b) {
    CHECK((before.bodies[std::size_t(b)].position_m - after.bodies[std::size_t(b)].position_m)
              .norm() < S(1e-3));
  }
  // The stored cycle ends one stride ahead of where it starts.
  PhaseCursor<S> start;
  start.cycle = 8;
  ReferenceFrame<S> s8;
  REQUIRE(query_frame(view, 0, start, S(1), s8) == Result::Ok);
  CHECK(s8.bodies[0].position_m.x() == Approx(8 * 1.1).epsilon(1e-5));
}

TEMPLATE_TEST_CASE("interpolated quaternions are unit and on the shortest path", "[frame_query]",
                   float, double) {
  using S = TestType;
  auto bank = make_synthetic_bank<S>();
  // Flip the sign of every other stored quaternion: the same rotations, but a naive lerp between
  // q and -q would pass near zero and rotate the long way.
  for (int i = 0; i < 62; i += 2) {
    for (auto& b : bank->mutable_frame(0, i).bodies) b.orientation.coeffs() *= S(-1);
  }
  const auto view = bank->view();
  auto rng = seeded_rng(31);
  const long n = property_cases() / 10;
  for (QuaternionInterpolation mode :
       {QuaternionInterpolation::Nlerp, QuaternionInterpolation::Slerp}) {
    for (long k = 0; k < n; ++k) {
      PhaseCursor<S> c;
      c.frame = uniform<S>(rng, S(0), S(61.999));
      CAPTURE(k, int(mode), c.frame);
      ReferenceFrame<S> out;
      REQUIRE(query_frame(view, 0, c, S(1), out, mode) == Result::Ok);
      const int i = int(std::floor(c.frame));
      const int j = (i + 1) % 62;
      for (int b = 0; b < kNumBodies; ++b) {
        const Quat<S>& q = out.bodies[std::size_t(b)].orientation;
        REQUIRE(std::fabs(q.norm() - S(1)) < S(1e-5));
        const Quat<S>& qa = bank->frame(0, i).bodies[std::size_t(b)].orientation;
        const Quat<S>& qb = bank->frame(0, j).bodies[std::size_t(b)].orientation;
        // On the shortest arc the result is no farther from either end than the ends are apart.
        const S ab = qa.angularDistance(qb);
        REQUIRE(q.angularDistance(qa) <= ab + S(1e-4));
        REQUIRE(q.angularDistance(qb) <= ab + S(1e-4));
      }
    }
  }
}

TEMPLATE_TEST_CASE("reference velocities scale with s_omega (1 + delta) (Eq. 6)", "[frame_query]",
                   float, double) {
  using S = TestType;
  auto bank = make_synthetic_bank<S>();
  const auto view = bank->view();
  auto rng = seeded_rng(32);
  for (int k = 0; k < 2000; ++k) {
    PhaseCursor<S> c;
    c.frame = uniform<S>(rng, S(0), S(61.99));
    const S scale = uniform<S>(rng, S(0.3), S(2.0));
    ReferenceFrame<S> one, scaled;
    REQUIRE(query_frame(view, 1, c, S(1), one) == Result::Ok);
    REQUIRE(query_frame(view, 1, c, scale, scaled) == Result::Ok);
    REQUIRE((scaled.joint_position_rad - one.joint_position_rad).cwiseAbs().maxCoeff() == S(0));
    REQUIRE(
        (scaled.joint_velocity_radps - scale * one.joint_velocity_radps).cwiseAbs().maxCoeff() <=
        S(1e-5));
    for (int b = 0; b < kNumBodies; ++b) {
      REQUIRE((scaled.bodies[std::size_t(b)].linear_velocity_mps -
               scale * one.bodies[std::size_t(b)].linear_velocity_mps)
                  .norm() <= S(1e-5));
      REQUIRE((scaled.bodies[std::size_t(b)].angular_velocity_radps -
               scale * one.bodies[std::size_t(b)].angular_velocity_radps)
                  .norm() <= S(1e-5));
    }
    REQUIRE(scaled.playback_scale == scale);
  }
}

TEMPLATE_TEST_CASE("frame query rejects bad input", "[frame_query]", float, double) {
  using S = TestType;
  auto bank = make_synthetic_bank<S>();
  const auto view = bank->view();
  ReferenceFrame<S> out;
  out.phase_cycles = S(0.123);
  PhaseCursor<S> c;
  CHECK(query_frame(view, 3, c, S(1), out) == Result::ErrorIndexOutOfRange);
  CHECK(query_frame(view, -1, c, S(1), out) == Result::ErrorIndexOutOfRange);
  CHECK(query_frame(view, 0, c, std::numeric_limits<S>::quiet_NaN(), out) ==
        Result::ErrorNonFinite);
  c.frame = S(62);
  CHECK(query_frame(view, 0, c, S(1), out) == Result::ErrorIndexOutOfRange);
  CHECK(query_frame(MotionBankView<S>{}, 0, PhaseCursor<S>{}, S(1), out) ==
        Result::ErrorNotInitialized);
  CHECK(out.phase_cycles == S(0.123));  // untouched

  // query_preview() takes the same checks.
  PreviewFrame<S> preview;
  preview.phase_cycles = S(0.456);
  PhaseCursor<S> p;
  CHECK(query_preview(view, 3, p, S(1), preview) == Result::ErrorIndexOutOfRange);
  CHECK(query_preview(view, 0, p, std::numeric_limits<S>::infinity(), preview) ==
        Result::ErrorNonFinite);
  p.frame = S(-0.5);
  CHECK(query_preview(view, 0, p, S(1), preview) == Result::ErrorIndexOutOfRange);
  CHECK(query_preview(MotionBankView<S>{}, 0, PhaseCursor<S>{}, S(1), preview) ==
        Result::ErrorNotInitialized);
  CHECK(preview.phase_cycles == S(0.456));
  p.frame = S(10.25);
  REQUIRE(query_preview(view, 0, p, S(1), preview) == Result::Ok);
  CHECK(preview.phase_cycles == p.phase_cycles(62));
}
