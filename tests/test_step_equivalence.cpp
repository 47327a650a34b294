// The optimized PhaseSynchronizer::step against the pre-optimisation reference
// (tests/support/pre_issue17_reference.hpp), side by side on the paper's 17-variant bank over long
// runs: every rate rule, both human-phase-loss policies, nlerp and slerp, the parabolic refinement
// on and off, cadence changes, variant changes, human phase lost (flag and age), human-phase jumps
// (FC reset's assignments), dt jitter and refused inputs. Every output field is compared, and the
// state the two synchronizers report.
//
// Required: |new - old| <= 1e-12 in double and within float rounding in float on every field. In
// a build without FMA (the project's default: no -march) every field but the orientations is also
// required to be bit-identical, which is what the change is meant to keep: the same operations in
// the same order. The orientations are nlerps normalized as q * (1 / |q|) instead of q / |q|
// (frame_query.hpp): two roundings instead of one, so each coefficient (|c| <= 1) may move by up to
// 1.5 ulp of 1; required within 2 epsilons of the scalar (4.4e-16 in double, 2.4e-7 in float).
// They are outputs only: no state depends on them, so the runs stay in lockstep.
#include "support/allocation_guard.hpp"  // first: defines EIGEN_RUNTIME_NO_MALLOC before Eigen

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <random>
#include <string>

#include "phasesync/phase_synchronizer.hpp"
#include "support/paper_bank.hpp"
#include "support/pre_issue17_reference.hpp"

using namespace phasesync;

namespace {

// Calls f(name, new value, old value) for every scalar, integer and flag of the output.
template <typename S, typename F>
void for_each_field(const SynchronizerOutput<S>& a, const SynchronizerOutput<S>& b, F&& f) {
  // The fields a ReferenceFrame and a PreviewFrame share.
  auto joint_states = [&](const std::string& p, const auto& x, const auto& y) {
    f(p + ".cursor.cycle", double(x.cursor.cycle), double(y.cursor.cycle));
    f(p + ".cursor.frame", double(x.cursor.frame), double(y.cursor.frame));
    f(p + ".phase_cycles", double(x.phase_cycles), double(y.phase_cycles));
    f(p + ".playback_scale", double(x.playback_scale), double(y.playback_scale));
    for (int j = 0; j < kNumJoints; ++j) {
      f(p + ".joint_position_rad", double(x.joint_position_rad[j]),
        double(y.joint_position_rad[j]));
      f(p + ".joint_velocity_radps", double(x.joint_velocity_radps[j]),
        double(y.joint_velocity_radps[j]));
    }
  };
  auto frame = [&](const std::string& p, const ReferenceFrame<S>& x, const ReferenceFrame<S>& y) {
    joint_states(p, x, y);
    for (int c = 0; c < 4; ++c) {
      f(p + ".torso_orientation", double(x.torso_orientation.coeffs()[c]),
        double(y.torso_orientation.coeffs()[c]));
    }
    for (std::size_t i = 0; i < x.bodies.size(); ++i) {
      const BodyState<S>& u = x.bodies[i];
      const BodyState<S>& v = y.bodies[i];
      for (int c = 0; c < 3; ++c) {
        f(p + ".bodies.position_m", double(u.position_m[c]), double(v.position_m[c]));
        f(p + ".bodies.linear_velocity_mps", double(u.linear_velocity_mps[c]),
          double(v.linear_velocity_mps[c]));
        f(p + ".bodies.angular_velocity_radps", double(u.angular_velocity_radps[c]),
          double(v.angular_velocity_radps[c]));
      }
      for (int c = 0; c < 4; ++c) {
        f(p + ".bodies.orientation", double(u.orientation.coeffs()[c]),
          double(v.orientation.coeffs()[c]));
      }
    }
  };
  frame("current", a.current, b.current);
  joint_states("previews[0]", a.previews[0], b.previews[0]);
  joint_states("previews[1]", a.previews[1], b.previews[1]);
  f("descriptor.cadence_scale", double(a.descriptor.cadence_scale),
    double(b.descriptor.cadence_scale));
  f("descriptor.amplitude.hip", double(a.descriptor.amplitude.hip),
    double(b.descriptor.amplitude.hip));
  f("descriptor.amplitude.knee", double(a.descriptor.amplitude.knee),
    double(b.descriptor.amplitude.knee));
  f("descriptor.amplitude.ankle", double(a.descriptor.amplitude.ankle),
    double(b.descriptor.amplitude.ankle));
  f("applied_rule", double(int(a.applied_rule)), double(int(b.applied_rule)));
  f("human_phase_used", double(a.human_phase_used), double(b.human_phase_used));
  f("delta", double(a.delta), double(b.delta));
  f("playback_scale", double(a.playback_scale), double(b.playback_scale));
  f("delivered_phase_cycles", double(a.delivered_phase_cycles), double(b.delivered_phase_cycles));
  f("robot_phase_cycles", double(a.robot_phase_cycles), double(b.robot_phase_cycles));
  f("human_error_cycles", double(a.human_error_cycles), double(b.human_error_cycles));
  f("filtered_robot_error_cycles", double(a.filtered_robot_error_cycles),
    double(b.filtered_robot_error_cycles));
  f("raw_robot_offset_cycles", double(a.raw_robot_offset_cycles),
    double(b.raw_robot_offset_cycles));
  f("estimator_cost", double(a.estimator_cost), double(b.estimator_cost));
  f("saturated", double(a.saturated), double(b.saturated));
  f("jumped", double(a.jumped), double(b.jumped));
  f("jump_cycles", double(a.jump_cycles), double(b.jump_cycles));
  f("next_cursor.cycle", double(a.next_cursor.cycle), double(b.next_cursor.cycle));
  f("next_cursor.frame", double(a.next_cursor.frame), double(b.next_cursor.frame));
  f("diagnostics.steps", double(a.diagnostics.steps), double(b.diagnostics.steps));
  f("diagnostics.jumps", double(a.diagnostics.jumps), double(b.diagnostics.jumps));
  f("diagnostics.backward_jumps", double(a.diagnostics.backward_jumps),
    double(b.diagnostics.backward_jumps));
  f("diagnostics.human_phase_unavailable_steps",
    double(a.diagnostics.human_phase_unavailable_steps),
    double(b.diagnostics.human_phase_unavailable_steps));
  f("diagnostics.saturated_steps", double(a.diagnostics.saturated_steps),
    double(b.diagnostics.saturated_steps));
}

struct Comparison {
  std::map<std::string, double> max_abs_diff;     // per field name
  std::map<std::string, double> max_scaled_diff;  // |new - old| / max(1, |old|)
  long steps = 0;
  long refused = 0;
  long fields_not_bit_identical = 0;  // orientations left out (see the top of the file)
  long orientations_not_bit_identical = 0;
};

bool is_orientation(const std::string& name) {
  return name.find("orientation") != std::string::npos;
}

// One long run of one configuration. The human walks at a cadence that changes every few hundred
// steps, is lost for a while (flag or age), and sometimes jumps; the robot follows the delivered
// reference with a varying lag and encoder noise; the variant and dt change; some inputs are bad.
template <typename S>
void run_side_by_side(const SynchronizerConfig<S>& cfg, unsigned long long seed, int steps,
                      Comparison& cmp) {
  const MotionBankView<S> view = phasesync_test::paper_bank<S>().view();
  const int n = view.frames_per_cycle();
  PhaseSynchronizer<S> now;
  pre_issue17::PhaseSynchronizer<S> old;
  REQUIRE(now.init(view, cfg) == Result::Ok);
  REQUIRE(old.init(view, cfg) == Result::Ok);

  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 1.0);
  double human_phase = u01(rng);
  double cadence = 1.0;
  int variant = 9;
  int lost_left = 0;
  double lag_cycles = 0.0;
  SynchronizerOutput<S> out_now, out_old;
  for (int k = 0; k < steps; ++k) {
    if (k % 311 == 0) cadence = 0.6 + 1.0 * u01(rng);  // cadence change
    if (k % 877 == 0) variant = int(u01(rng) * view.num_variants()) % view.num_variants();
    if (k % 401 == 200) lost_left = 20 + int(u01(rng) * 120);  // human phase lost
    if (k % 613 == 300) human_phase += 0.15 + 0.6 * u01(rng);  // jump (FC reset assigns)
    if (k % 97 == 0) lag_cycles = -0.12 + 0.2 * u01(rng);      // robot lag or lead
    const double dt = (1.0 + 0.2 * (u01(rng) - 0.5)) / 60.0;

    SynchronizerInput<S> in;
    in.dt_s = S(dt);
    in.variant = variant;
    in.cadence_scale = S(cadence * (1.0 + 0.01 * noise(rng)));
    in.human_phase_cycles = S(human_phase + 0.005 * noise(rng));
    in.human_phase_valid = lost_left == 0 || (lost_left % 2 == 0 && k % 3 == 0) ? true : false;
    in.human_phase_age_s = S(lost_left > 0 && in.human_phase_valid ? 0.5 : 0.01 * u01(rng));
    in.encoder_age_s = S(0.004 * u01(rng));
    // The robot: the reference around the cursor it was sent, `lag_cycles` away, with noise.
    const PhaseCursor<S>& c = now.cursor();
    const S robot_frame = c.frame + S(lag_cycles * n + 0.3 * noise(rng));
    interpolate_joints(view, variant, robot_frame, S(cadence), in.joint_position_rad,
                       in.joint_velocity_radps);
    for (int j = 0; j < kNumJoints; ++j) {
      in.joint_position_rad[j] += S(0.01 * noise(rng));
      in.joint_velocity_radps[j] += S(0.05 * noise(rng));
    }
    // Refused inputs: both must refuse with the same code and change nothing.
    switch (k % 157) {
      case 11:
        in.joint_position_rad[2] = std::numeric_limits<S>::quiet_NaN();
        break;
      case 23:
        in.dt_s = S(-0.01);
        break;
      case 37:
        in.encoder_age_s = S(1);
        break;
      case 41:
        in.variant = view.num_variants();
        break;
      case 53:
        in.joint_velocity_radps[0] = S(1e9);
        break;
      case 67:
        in.cadence_scale = S(0);
        break;
      default:
        break;
    }

    const Result r_now = now.step(in, out_now);
    const Result r_old = old.step(in, out_old);
    REQUIRE(r_now == r_old);
    REQUIRE(now.cursor().cycle == old.cursor().cycle);
    REQUIRE(now.cursor().frame == old.cursor().frame);
    REQUIRE(now.estimator().filtered_offset_cycles() == old.estimator().filtered_offset_cycles());
    REQUIRE(now.held_cadence_scale() == old.held_cadence_scale());
    ++cmp.steps;
    if (is_error(r_now)) {
      ++cmp.refused;
      continue;  // `out` is unspecified after a refused step; the states are compared above
    }
    for_each_field(out_now, out_old, [&](const std::string& name, double a, double b) {
      const double d = std::fabs(a - b);
      double& m = cmp.max_abs_diff[name];
      if (d > m) m = d;
      double& s = cmp.max_scaled_diff[name];
      const double scaled = d / std::fmax(1.0, std::fabs(b));
      if (scaled > s) s = scaled;
      if (!(a == b)) {
        ++(is_orientation(name) ? cmp.orientations_not_bit_identical
                                : cmp.fields_not_bit_identical);
      }
    });
    if (lost_left > 0) --lost_left;
    human_phase += dt * cadence * double(view.nominal_cycle_frequency_hz());
  }
}

template <typename S>
Comparison run_all_configurations(int steps_per_configuration) {
  Comparison cmp;
  unsigned long long seed = 17;
  for (RateRule rule : {RateRule::FixedClock, RateRule::FixedClockReset, RateRule::RobotRelative,
                        RateRule::HumanClockAnchored}) {
    for (HumanPhaseLossPolicy loss :
         {HumanPhaseLossPolicy::ContinueRobotRelative, HumanPhaseLossPolicy::ContinueFixedClock}) {
      for (int variant_of_config = 0; variant_of_config < 3; ++variant_of_config) {
        SynchronizerConfig<S> cfg;
        cfg.rate.rule = rule;
        cfg.human_phase_loss = loss;
        cfg.initial_phase_cycles = S(0.37);
        if (variant_of_config == 1) {
          cfg.quaternion_interpolation = QuaternionInterpolation::Slerp;
          cfg.estimator.refine_parabolic = true;
          cfg.hold_cadence_on_loss = false;
        } else if (variant_of_config == 2) {
          cfg.estimator.scale_reference_velocity = false;
          cfg.estimator.num_candidates = 17;  // another candidate count
          cfg.preview_steps = {1, 9};
          cfg.rate.bound = S(0.05);  // saturation
        }
        run_side_by_side(cfg, seed++, steps_per_configuration, cmp);
      }
    }
  }
  return cmp;
}

template <typename S>
void report(const char* scalar, const Comparison& cmp) {
  double worst = 0.0;
  std::string worst_field = "(none)";
  for (const auto& [name, d] : cmp.max_abs_diff) {
    if (d > worst) {
      worst = d;
      worst_field = name;
    }
  }
  std::printf(
      "step equivalence, %s: %ld steps (%ld refused), %zu field groups, largest |new - old| "
      "%.3g (%s), %ld field values not bit-identical besides %ld orientation coefficients\n",
      scalar, cmp.steps, cmp.refused, cmp.max_abs_diff.size(), worst, worst_field.c_str(),
      cmp.fields_not_bit_identical, cmp.orientations_not_bit_identical);
}

}  // namespace

TEST_CASE("issue 17: step() equals the pre-issue-17 step in double",
          "[phase_synchronizer][issue17]") {
  const Comparison cmp = run_all_configurations<double>(4000);
  report<double>("double", cmp);
  REQUIRE(cmp.steps == 24 * 4000);
  REQUIRE(cmp.max_abs_diff.size() > 40);
  for (const auto& [name, d] : cmp.max_abs_diff) {
    INFO(name);
    CHECK(d <= 1e-12);
    if (is_orientation(name)) CHECK(d <= 2.0 * std::numeric_limits<double>::epsilon());
  }
#if !defined(__FMA__)
  CHECK(cmp.fields_not_bit_identical == 0);
#endif
}

TEST_CASE("issue 17: step() equals the pre-issue-17 step in float",
          "[phase_synchronizer][issue17]") {
  const Comparison cmp = run_all_configurations<float>(4000);
  report<float>("float", cmp);
  REQUIRE(cmp.steps == 24 * 4000);
  for (const auto& [name, d] : cmp.max_scaled_diff) {
    INFO(name);
    // Within float rounding (a few ulp of the value, or of 1 near 0), were the operations to
    // differ at all.
    CHECK(d <= 8.0 * double(std::numeric_limits<float>::epsilon()));
    if (is_orientation(name)) CHECK(d <= 2.0 * double(std::numeric_limits<float>::epsilon()));
  }
#if !defined(__FMA__)
  CHECK(cmp.fields_not_bit_identical == 0);
#endif
}
