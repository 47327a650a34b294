#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "phasesync/robot_phase_estimator.hpp"
#include "support/paper_bank.hpp"
#include "support/property.hpp"
#include "support/synthetic_bank.hpp"

using namespace phasesync;
using phasesync_test::make_synthetic_bank;
using phasesync_test::property_cases;
using phasesync_test::seeded_rng;
using phasesync_test::SyntheticGait;
using phasesync_test::uniform;

TEMPLATE_TEST_CASE("estimator defaults are the paper's figures", "[robot_phase_estimator]", float,
                   double) {
  using S = TestType;
  ProprioceptiveRobotPhaseEstimator<S> est;
  const auto& c = est.config();
  CHECK(c.num_candidates == 29);
  CHECK(c.search_half_width_cycles == S(0.22));
  CHECK(c.joint_weight(index(Joint::LeftHip)) == S(1.0));
  CHECK(c.joint_weight(index(Joint::RightKnee)) == S(1.25));
  CHECK(c.joint_weight(index(Joint::LeftAnkle)) == S(0.5));
  CHECK(c.position_scale_rad == S(0.30));
  CHECK(c.velocity_scale_radps == S(2.50));
  CHECK(c.ema_coefficient == S(0.2));
  CHECK(est.candidate_offset_cycles(0) == Approx(-0.22));
  CHECK(est.candidate_offset_cycles(14) == S(0));  // exactly: a tracking robot gives delta = 0
  CHECK(est.candidate_offset_cycles(28) == Approx(0.22));
  CHECK(c.candidate_spacing_cycles() == Approx(0.44 / 28));
}

TEMPLATE_TEST_CASE("estimator recovers a known robot offset at every cursor position",
                   "[robot_phase_estimator]", float, double) {
  using S = TestType;
  auto bank = make_synthetic_bank<S>();
  const auto view = bank->view();
  ProprioceptiveRobotPhaseEstimator<S> est;
  const S spacing = est.config().candidate_spacing_cycles();
  auto rng = seeded_rng(41);
  const long n = property_cases() / 4;
  for (long k = 0; k < n; ++k) {
    const int variant = int(k % 3);
    SyntheticGait<S> g;
    g.amplitude_scale = variant == 0 ? 1.0 : (variant == 1 ? 1.2 : 0.8);
    // Cursor positions cover the whole cycle; every 8th case sits within a frame of the boundary.
    PhaseCursor<S> cursor;
    cursor.cycle = long(k % 1000);
    cursor.frame = (k % 8 == 0) ? (k % 16 == 0 ? uniform<S>(rng, S(0), S(1))
                                               : uniform<S>(rng, S(61), S(61.999)))
                                : uniform<S>(rng, S(0), S(61.999));
    const double truth = uniform<double>(rng, -0.21, 0.21);
    const double playback = uniform<double>(rng, 0.5, 1.6);
    CAPTURE(k, variant, cursor.cycle, cursor.frame, truth, playback);
    MotionFrame<S> robot;
    g.state(double(cursor.frame) / 62.0 + truth, 60.0, robot);
    RobotPhaseEstimatorInput<S> in;
    in.variant = variant;
    in.delivered_cursor = cursor;
    in.playback_scale = S(playback);
    in.joint_position_rad = robot.joint_position_rad;
    in.joint_velocity_radps = S(playback) * robot.joint_velocity_radps;
    RobotPhaseEstimatorOutput<S> out;
    est.reset();
    REQUIRE(est.update(view, in, out) == Result::Ok);
    INFO("frame " << cursor.frame << " truth " << truth << " got " << out.raw_offset_cycles);
    REQUIRE(std::fabs(double(out.raw_offset_cycles) - truth) <= double(spacing));
    REQUIRE(std::fabs(double(circular_difference_cycles(
                out.robot_phase_cycles, S(cursor.frame / S(62) + S(truth))))) <= double(spacing));
  }
}

TEMPLATE_TEST_CASE("parabolic refinement narrows the error below the spacing",
                   "[robot_phase_estimator]", float, double) {
  using S = TestType;
  auto bank = make_synthetic_bank<S>();
  RobotPhaseEstimatorConfig<S> cfg;
  cfg.refine_parabolic = true;
  ProprioceptiveRobotPhaseEstimator<S> est;
  REQUIRE(est.configure(cfg) == Result::Ok);
  auto rng = seeded_rng(42);
  double worst = 0;
  for (int k = 0; k < 2000; ++k) {
    PhaseCursor<S> cursor;
    cursor.frame = uniform<S>(rng, S(0), S(61.99));
    const double truth = uniform<double>(rng, -0.2, 0.2);
    MotionFrame<S> robot;
    SyntheticGait<S>().state(double(cursor.frame) / 62.0 + truth, 60.0, robot);
    RobotPhaseEstimatorInput<S> in;
    in.delivered_cursor = cursor;
    in.joint_position_rad = robot.joint_position_rad;
    in.joint_velocity_radps = robot.joint_velocity_radps;
    S off, cost;
    int best;
    est.match(bank->view(), in, off, cost, best);
    worst = std::max(worst, std::fabs(double(off) - truth));
  }
  CHECK(worst < 0.5 * double(cfg.candidate_spacing_cycles()));
}

TEMPLATE_TEST_CASE("EMA filters the winning offset with coefficient 0.2", "[robot_phase_estimator]",
                   float, double) {
  using S = TestType;
  auto bank = make_synthetic_bank<S>();
  ProprioceptiveRobotPhaseEstimator<S> est;
  const S target = est.candidate_offset_cycles(20);  // an exact candidate
  RobotPhaseEstimatorInput<S> in;
  in.delivered_cursor.frame = S(30);
  MotionFrame<S> robot;
  SyntheticGait<S>().state(30.0 / 62.0 + double(target), 60.0, robot);
  in.joint_position_rad = robot.joint_position_rad;
  in.joint_velocity_radps = robot.joint_velocity_radps;
  est.reset(S(0), true);  // filter starts at 0
  RobotPhaseEstimatorOutput<S> out;
  S expect = S(0);
  for (int k = 0; k < 30; ++k) {
    REQUIRE(est.update(bank->view(), in, out) == Result::Ok);
    REQUIRE(out.raw_offset_cycles == target);
    expect = expect + S(0.2) * (target - expect);
    REQUIRE(out.filtered_offset_cycles == Approx(expect).epsilon(1e-5));
  }
}

TEMPLATE_TEST_CASE("estimator rejects bad input and keeps its state", "[robot_phase_estimator]",
                   float, double) {
  using S = TestType;
  auto bank = make_synthetic_bank<S>();
  ProprioceptiveRobotPhaseEstimator<S> est;
  est.reset(S(0.05), true);
  RobotPhaseEstimatorInput<S> in;
  RobotPhaseEstimatorOutput<S> out;
  out.raw_offset_cycles = S(0.7);
  in.joint_position_rad[3] = std::numeric_limits<S>::quiet_NaN();
  CHECK(est.update(bank->view(), in, out) == Result::ErrorNonFinite);
  in.joint_position_rad[3] = S(0);
  in.variant = 5;
  CHECK(est.update(bank->view(), in, out) == Result::ErrorIndexOutOfRange);
  CHECK(est.filtered_offset_cycles() == S(0.05));
  CHECK(out.raw_offset_cycles == S(0.7));

  RobotPhaseEstimatorConfig<S> bad;
  bad.num_candidates = 0;
  CHECK(est.configure(bad) == Result::ErrorInvalidConfig);
  bad = {};
  bad.ema_coefficient = S(0);
  CHECK_FALSE(ProprioceptiveRobotPhaseEstimator<S>::validate(bad));
  bad = {};
  bad.search_half_width_cycles = S(0.5);
  CHECK_FALSE(ProprioceptiveRobotPhaseEstimator<S>::validate(bad));
}

TEMPLATE_TEST_CASE("estimator recovers offsets on every variant of the paper bank",
                   "[robot_phase_estimator]", float, double) {
  using S = TestType;
  const auto& bank = phasesync_test::paper_bank<S>();
  const auto view = bank.view();
  ProprioceptiveRobotPhaseEstimator<S> est;
  const double spacing = double(est.config().candidate_spacing_cycles());
  auto rng = seeded_rng(43);
  const long n = property_cases() / 4;
  for (long k = 0; k < n; ++k) {
    const int variant = int(k % view.num_variants());
    PhaseCursor<S> cursor;
    cursor.frame = (k % 8 == 0) ? (k % 16 == 0 ? uniform<S>(rng, S(0), S(0.5))
                                               : uniform<S>(rng, S(61.5), S(61.999)))
                                : uniform<S>(rng, S(0), S(61.999));
    const double truth = uniform<double>(rng, -0.21, 0.21);
    const double playback = uniform<double>(rng, 0.5, 1.6);
    CAPTURE(k, variant, cursor.frame, truth, playback);
    // The robot plays the same bank, `truth` cycles ahead, at the same rate.
    RobotPhaseEstimatorInput<S> in;
    in.variant = variant;
    in.delivered_cursor = cursor;
    in.playback_scale = S(playback);
    interpolate_joints(view, variant, S(double(cursor.frame) + truth * 62.0), S(playback),
                       in.joint_position_rad, in.joint_velocity_radps);
    S offset, cost;
    int best;
    est.match(view, in, offset, cost, best);
    INFO("variant " << variant << " frame " << cursor.frame << " truth " << truth << " got "
                    << offset);
    REQUIRE(std::fabs(double(offset) - truth) <= spacing);
  }
}

// An estimator input on the synthetic walk at cursor frame `frame`: the robot up to
// +-max_offset_cycles away, at a random playback scale, its joint velocities times velocity_factor.
template <typename S, typename Rng>
RobotPhaseEstimatorInput<S> walk_input(Rng& rng, S frame, int variant, double max_offset_cycles,
                                       S velocity_factor = S(1)) {
  MotionFrame<S> robot;
  SyntheticGait<S>().state(
      double(frame) / 62.0 + uniform<double>(rng, -max_offset_cycles, max_offset_cycles), 60.0,
      robot);
  RobotPhaseEstimatorInput<S> in;
  in.variant = variant;
  in.delivered_cursor.frame = frame;
  in.playback_scale = uniform<S>(rng, S(0.6), S(1.5));
  in.joint_position_rad = robot.joint_position_rad;
  in.joint_velocity_radps = velocity_factor * robot.joint_velocity_radps;
  return in;
}

// candidate_cost(k) is the value match() compares for candidate k (issue 17: match() prunes by the
// position terms; candidate_cost() takes the general frame split): the winner's cost to the bit,
// and no candidate below it, across the cycle boundary too.
TEMPLATE_TEST_CASE("candidate_cost equals the costs match compares", "[robot_phase_estimator]",
                   float, double) {
  using S = TestType;
  auto bank = make_synthetic_bank<S>();
  const auto view = bank->view();
  ProprioceptiveRobotPhaseEstimator<S> est;
  const int count = est.config().num_candidates;
  auto rng = seeded_rng(43);
  for (int k = 0; k < 500; ++k) {
    const S frame =
        k % 5 == 0 ? uniform<S>(rng, S(61), S(61.999)) : uniform<S>(rng, S(0), S(61.999));
    const RobotPhaseEstimatorInput<S> in = walk_input(rng, frame, k % 3, 0.2);
    S offset, cost;
    int best;
    est.match(view, in, offset, cost, best);
    REQUIRE(best >= 0);
    REQUIRE(best < count);
    CHECK(est.candidate_cost(view, in, best) == cost);
    for (int c = 0; c < count; ++c) CHECK(est.candidate_cost(view, in, c) >= cost);
  }
}

// The pruned match (issue 17) against the full scan over candidate_cost(): the same winner and the
// same cost to the bit, whatever candidate it starts from (the filtered offset, set through
// reset(), NaN and out-of-range included) and however many candidates the bounds prune (encoder
// velocities 0, 1 or 100 times the walk's: at 100 none is pruned).
TEMPLATE_TEST_CASE("pruned match equals the full scan", "[robot_phase_estimator]", float, double) {
  using S = TestType;
  auto bank = make_synthetic_bank<S>();
  const auto view = bank->view();
  ProprioceptiveRobotPhaseEstimator<S> est;
  const int count = est.config().num_candidates;
  auto rng = seeded_rng(47);
  const S velocity_factor[] = {S(1), S(0), S(100)};
  for (int k = 0; k < 600; ++k) {
    const RobotPhaseEstimatorInput<S> in =
        walk_input(rng, uniform<S>(rng, S(0), S(61.999)), k % 3, 0.25, velocity_factor[k % 7 % 3]);
    const S start = k % 50 == 7   ? std::numeric_limits<S>::quiet_NaN()
                    : k % 50 == 9 ? S(1e30)
                                  : uniform<S>(rng, S(-0.3), S(0.3));
    est.reset(start, k % 4 != 0);
    int scan_best = 0;
    S scan_cost = est.candidate_cost(view, in, 0);
    for (int c = 1; c < count; ++c) {
      const S cost = est.candidate_cost(view, in, c);
      const bool nearer = std::fabs(est.candidate_offset_cycles(c)) <
                          std::fabs(est.candidate_offset_cycles(scan_best));
      if (cost < scan_cost || (cost == scan_cost && nearer)) {
        scan_best = c;
        scan_cost = cost;
      }
    }
    S offset, cost;
    int best;
    est.match(view, in, offset, cost, best);
    INFO("trial " << k);
    CHECK(best == scan_best);
    CHECK(cost == scan_cost);
    CHECK(offset == est.candidate_offset_cycles(scan_best));
  }
}
