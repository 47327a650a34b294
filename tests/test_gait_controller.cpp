// The composed control step (gait_controller.hpp) and Eq. 7 (joint_targets.hpp): the chain
// matches its parts run by hand, an error anywhere commits nothing, and a step never allocates.
#include "support/allocation_guard.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include "phasesync/phasesync.hpp"
#include "support/property.hpp"
#include "support/synthetic_bank.hpp"

using namespace phasesync;

namespace {
const std::string kPolicy =
    std::string(PHASESYNC_TEST_DATA_DIR) + "/../../data/models/test_policy.safetensors";
}

TEMPLATE_TEST_CASE("Eq. 7: clip the action, scale it around q0, clip to the joint limits",
                   "[gait_controller]", float, double) {
  using S = TestType;
  const ExoskeletonModel<S> model;
  const JointTargetMap<S> map = JointTargetMap<S>::from_model(model, S(4));
  REQUIRE(map.validate());
  JointVector<S> a;
  a << S(0.2), S(-7), S(100), S(-0.1), std::numeric_limits<S>::quiet_NaN(), S(3);
  const JointVector<S> q = action_to_joint_targets(map, a);
  CHECK(q[0] == model.neutral_pose_rad[0] + S(0.5) * S(0.2));
  CHECK(q[1] == std::max(model.joint_lower_rad[1], model.neutral_pose_rad[1] + S(0.5) * S(-4)));
  CHECK(q[2] == std::min(model.joint_upper_rad[2], model.neutral_pose_rad[2] + S(2)));
  CHECK(q[4] == model.neutral_pose_rad[4]);  // NaN -> q0
  CHECK(q.allFinite());
  for (int j = 0; j < kNumJoints; ++j) {
    CHECK(q[j] >= model.joint_lower_rad[j]);
    CHECK(q[j] <= model.joint_upper_rad[j]);
  }
  const JointVector<S> back = joint_targets_to_action(map, q);
  CHECK(std::fabs(back[0] - S(0.2)) < S(1e-5));
  JointTargetMap<S> bad = map;
  bad.action_clip = S(0);
  CHECK_FALSE(bad.validate());
}

TEMPLATE_TEST_CASE(
    "gait controller = synchronizer + observation + actor + Eq. 7, errors commit "
    "nothing, no allocation",
    "[gait_controller]", float, double) {
  using S = TestType;
  auto bank = phasesync_test::make_synthetic_bank<S>();
  std::string error;
  RecurrentActor<S> actor, reference_actor;
  REQUIRE(actor.load(kPolicy, &error));
  REQUIRE(reference_actor.load(kPolicy, &error));
  GaitControllerConfig<S> cfg;
  cfg.joint_targets = JointTargetMap<S>::from_model(ExoskeletonModel<S>{});
  auto control = std::make_unique<GaitController<S, RecurrentActor<S>>>();
  REQUIRE(control->init(bank->view(), cfg, &actor) == Result::Ok);
  PhaseSynchronizer<S> sync;
  REQUIRE(sync.init(bank->view(), cfg.synchronizer) == Result::Ok);
  JointVector<S> previous = JointVector<S>::Zero();

  auto rng = phasesync_test::seeded_rng(1400);
  GaitControllerInput<S> in;
  GaitControllerOutput<S> out;
  for (int k = 0; k < 300; ++k) {
    in.human.phase_cycles = phasesync_test::uniform<S>(rng, S(0), S(1));
    in.human.valid = k % 40 < 35;
    for (int j = 0; j < kNumJoints; ++j) {
      in.sensors.joint_position_rad[j] = phasesync_test::uniform<S>(rng, S(-0.4), S(0.6));
    }
    const bool corrupt = k % 29 == 7;
    if (corrupt) in.sensors.torso_angular_velocity_radps[1] = std::numeric_limits<S>::infinity();
    const PhaseCursor<S> cursor_before = control->synchronizer().cursor();
    const JointVector<S> previous_before = control->previous_action();
    Result r;
    {
      phasesync_test::NoAllocationScope guard;
      r = control->step(in, out);
      CHECK(guard.allocations() == 0);
    }
    if (corrupt) {
      CHECK(r == Result::ErrorNonFinite);
      CHECK(control->synchronizer().cursor().frame == cursor_before.frame);
      CHECK(control->previous_action() == previous_before);
      in.sensors.torso_angular_velocity_radps.setZero();
      continue;
    }
    REQUIRE_FALSE(is_error(r));
    // The same step by hand.
    SynchronizerOutput<S> ref;
    REQUIRE(sync.step(synchronizer_input(in), ref) == r);
    ActorObservation<S> obs;
    REQUIRE(observe(bank->view(), in.variant, ref, in.sensors, previous,
                    cfg.joint_targets.neutral_pose_rad, obs) == Result::Ok);
    JointVector<S> a;
    REQUIRE(reference_actor.act(obs, a) == Result::Ok);
    CHECK(obs == out.observation);
    CHECK(a == out.action);
    JointTargetMap<S> map = cfg.joint_targets;
    map.action_clip = actor.action_clip();
    CHECK(action_to_joint_targets(map, a) == out.joint_target_rad);
    previous = a;
  }
}

TEMPLATE_TEST_CASE(
    "gait controller split: prepare + the caller's actor + commit = step, and a failed "
    "prepare or a commit without one changes nothing",
    "[gait_controller]", float, double) {
  using S = TestType;
  auto bank = phasesync_test::make_synthetic_bank<S>();
  std::string error;
  RecurrentActor<S> actor_whole, actor_split;
  REQUIRE(actor_whole.load(kPolicy, &error));
  REQUIRE(actor_split.load(kPolicy, &error));
  GaitControllerConfig<S> cfg;
  cfg.joint_targets = JointTargetMap<S>::from_model(ExoskeletonModel<S>{});
  auto whole = std::make_unique<GaitController<S, RecurrentActor<S>>>();
  auto split = std::make_unique<GaitController<S, RecurrentActor<S>>>();
  REQUIRE(whole->init(bank->view(), cfg, &actor_whole) == Result::Ok);
  REQUIRE(split->init(bank->view(), cfg, &actor_split) == Result::Ok);

  auto rng = phasesync_test::seeded_rng(1701);
  GaitControllerInput<S> in;
  GaitControllerOutput<S> out_whole, out_split;
  // Nothing prepared yet: commit refuses and leaves everything as it was.
  CHECK(split->commit(JointVector<S>::Constant(S(0.5)), out_split) == Result::ErrorNotInitialized);
  CHECK(split->previous_action() == JointVector<S>::Zero());
  for (int k = 0; k < 200; ++k) {
    in.human.phase_cycles = phasesync_test::uniform<S>(rng, S(0), S(1));
    in.human.valid = k % 30 < 26;
    for (int j = 0; j < kNumJoints; ++j) {
      in.sensors.joint_position_rad[j] = phasesync_test::uniform<S>(rng, S(-0.4), S(0.6));
    }
    const bool corrupt = k % 23 == 5;
    if (corrupt) in.sensors.torso_angular_velocity_radps[0] = std::numeric_limits<S>::quiet_NaN();
    const Result r_whole = whole->step(in, out_whole);
    const PhaseCursor<S> cursor_before = split->synchronizer().cursor();
    const JointVector<S> previous_before = split->previous_action();
    Result r_split;
    {
      phasesync_test::NoAllocationScope guard;
      r_split = split->prepare(in);
      CHECK(guard.allocations() == 0);
    }
    CHECK(r_split == r_whole);
    if (corrupt) {
      CHECK(r_split == Result::ErrorNonFinite);
      CHECK(split->commit(JointVector<S>::Zero(), out_split) == Result::ErrorNotInitialized);
      CHECK(split->synchronizer().cursor().frame == cursor_before.frame);
      CHECK(split->previous_action() == previous_before);
      in.sensors.torso_angular_velocity_radps.setZero();
      continue;
    }
    REQUIRE_FALSE(is_error(r_split));
    // Staging only: the committed state is untouched until commit().
    CHECK(split->synchronizer().cursor().frame == cursor_before.frame);
    CHECK(split->previous_action() == previous_before);
    JointVector<S> a;
    REQUIRE(actor_split.act(split->staged_observation(), a) == Result::Ok);
    REQUIRE(split->commit(a, out_split) == Result::Ok);
    CHECK(out_split.observation == out_whole.observation);
    CHECK(out_split.action == out_whole.action);
    CHECK(out_split.joint_target_rad == out_whole.joint_target_rad);
    CHECK(out_split.reference.delivered_phase_cycles == out_whole.reference.delivered_phase_cycles);
    CHECK(split->previous_action() == whole->previous_action());
    // A second commit of the same staging is refused.
    CHECK(split->commit(a, out_split) == Result::ErrorNotInitialized);
  }
}

namespace {

// A controller over the synthetic bank and the test policy, for the hold tests.
template <typename S>
struct HoldFixture {
  decltype(phasesync_test::make_synthetic_bank<S>()) bank =
      phasesync_test::make_synthetic_bank<S>();
  RecurrentActor<S> actor;
  GaitControllerConfig<S> cfg;
  std::unique_ptr<GaitController<S, RecurrentActor<S>>> control =
      std::make_unique<GaitController<S, RecurrentActor<S>>>();
  explicit HoldFixture(int max_consecutive_errors) {
    std::string error;
    REQUIRE(actor.load(kPolicy, &error));
    cfg.joint_targets = JointTargetMap<S>::from_model(ExoskeletonModel<S>{});
    cfg.max_consecutive_errors = max_consecutive_errors;
    REQUIRE(control->init(bank->view(), cfg, &actor) == Result::Ok);
  }
};

}  // namespace

TEMPLATE_TEST_CASE(
    "step_or_hold: a rejected step holds the last targets, a good one after it says so, and "
    "the watchdog trips after the limit until the caller clears it",
    "[gait_controller][hold]", float, double) {
  using S = TestType;
  HoldFixture<S> f(4);
  auto& control = f.control;
  GaitControllerOutput<S> out;
  // Before any step a hold sends the neutral pose (a = 0 through Eq. 7).
  CHECK(control->held_joint_target() == control->joint_targets(JointVector<S>::Zero()));

  GaitControllerInput<S> in;
  S phase = S(0.2);
  auto good_step = [&](Result expected) {
    in.human.phase_cycles = phase;
    in.sensors.joint_velocity_radps.setZero();
    Result r;
    {
      phasesync_test::NoAllocationScope guard;
      r = control->step_or_hold(in, out);
      CHECK(guard.allocations() == 0);
    }
    CHECK(r == expected);
    CHECK(out.joint_target_rad == control->held_joint_target());
    phase += S(1) / S(60);
  };
  auto bad_step = [&](Result expected) {
    in.sensors.joint_velocity_radps[3] = std::numeric_limits<S>::quiet_NaN();
    const JointVector<S> held = control->held_joint_target();
    const PhaseCursor<S> cursor = control->synchronizer().cursor();
    out.joint_target_rad.setConstant(S(7));  // a stale value the hold must overwrite
    Result r;
    {
      phasesync_test::NoAllocationScope guard;
      r = control->step_or_hold(in, out);
      CHECK(guard.allocations() == 0);
    }
    CHECK(r == expected);
    CHECK(out.joint_target_rad == held);
    CHECK(control->synchronizer().cursor().frame == cursor.frame);
    CHECK(control->synchronizer().cursor().cycle == cursor.cycle);
  };
  for (int k = 0; k < 5; ++k) good_step(Result::Ok);
  // Three rejections (below the limit of 4): held, reported, then the resume is reported once.
  for (int k = 0; k < 3; ++k) bad_step(Result::ErrorNonFinite);
  CHECK(control->holding());
  CHECK(control->consecutive_errors() == 3);
  good_step(Result::ResumedAfterHold);
  good_step(Result::Ok);
  CHECK_FALSE(control->holding());
  // Four in a row trip the watchdog; from then on even a good input runs nothing.
  for (int k = 0; k < 3; ++k) bad_step(Result::ErrorNonFinite);
  bad_step(Result::ErrorWatchdogTripped);
  CHECK(control->watchdog_tripped());
  CHECK(control->last_error() == Result::ErrorNonFinite);
  const std::int64_t steps_before = control->synchronizer().diagnostics().steps;
  good_step(Result::ErrorWatchdogTripped);
  CHECK(control->synchronizer().diagnostics().steps == steps_before);
  // The caller's decision: clear, and the next good step resumes, reporting it.
  control->clear_watchdog();
  CHECK_FALSE(control->watchdog_tripped());
  good_step(Result::ResumedAfterHold);
  CHECK(control->synchronizer().diagnostics().steps == steps_before + 1);
  good_step(Result::Ok);
  // A stale encoder is held like a NaN; reset() clears everything.
  in.sensors.encoder_age_s = S(1);
  const JointVector<S> held = control->held_joint_target();
  CHECK(control->step_or_hold(in, out) == Result::ErrorStaleSensor);
  CHECK(out.joint_target_rad == held);
  in.sensors.encoder_age_s = S(0);
  control->reset(S(0.5));
  CHECK_FALSE(control->holding());
  CHECK(control->consecutive_errors() == 0);
  CHECK(control->held_joint_target() == control->joint_targets(JointVector<S>::Zero()));
  // A limit below one is refused at set-up.
  f.cfg.max_consecutive_errors = 0;
  CHECK(control->init(f.bank->view(), f.cfg, &f.actor) == Result::ErrorInvalidConfig);
}

TEMPLATE_TEST_CASE(
    "property: under injected sensor, timing and human-phase faults no step returns a "
    "non-error code with a NaN or Inf output",
    "[gait_controller][hold][property]", float, double) {
  using S = TestType;
  HoldFixture<S> f(6);
  auto& control = f.control;
  auto rng = phasesync_test::seeded_rng(3201);
  const S inf = std::numeric_limits<S>::infinity();
  const S nan = std::numeric_limits<S>::quiet_NaN();
  // The values a fault injects (docs/faults/): NaN, Inf, huge, zero, negative, spikes.
  const S wild[] = {nan, inf, -inf, S(1e30), S(-1e30), S(0), S(-1), S(1e4), S(3)};
  const long n = phasesync_test::property_cases(20000) / 10;
  GaitControllerInput<S> in;
  GaitControllerOutput<S> out;
  S phase = S(0);
  long good = 0, rejected = 0;
  for (long k = 0; k < n; ++k) {
    in = GaitControllerInput<S>{};
    in.human.phase_cycles = phase;
    for (int j = 0; j < kNumJoints; ++j) {
      in.sensors.joint_position_rad[j] = phasesync_test::uniform<S>(rng, S(-0.5), S(0.8));
      in.sensors.joint_velocity_radps[j] = phasesync_test::uniform<S>(rng, S(-4), S(4));
    }
    in.dt_s = S(1) / S(60) * phasesync_test::uniform<S>(rng, S(0.5), S(2));  // jitter
    const int family = int(k % 7);
    const S v = wild[std::size_t(rng() % (sizeof wild / sizeof wild[0]))];
    const int j = int(rng() % kNumJoints);
    switch (family) {
      case 0:  // phi_h: lost, jumped, garbage while flagged valid, stale
        in.human.valid = rng() % 2 == 0;
        in.human.phase_cycles = phase + phasesync_test::uniform<S>(rng, S(-0.45), S(0.45));
        if (rng() % 3 == 0) in.human.phase_cycles = v;
        if (rng() % 3 == 0) in.human.age_s = v;
        break;
      case 1:  // cadence spikes
        in.human.cadence_scale = rng() % 2 ? v : phasesync_test::uniform<S>(rng, S(0.1), S(12));
        break;
      case 2:  // encoder NaN, spike, stuck at a wild value
        in.sensors.joint_position_rad[j] = v;
        break;
      case 3:
        in.sensors.joint_velocity_radps[j] = v;
        break;
      case 4:  // stale or delayed encoders
        in.sensors.encoder_age_s = rng() % 2 ? v : phasesync_test::uniform<S>(rng, S(0), S(0.2));
        break;
      case 5:  // timing: a missed step (2 dt), zero, negative, huge
        in.dt_s = rng() % 2 ? v : S(2) / S(60);
        break;
      default:  // torso IMU
        in.sensors.torso_angular_velocity_radps[j % 3] = v;
        break;
    }
    const Result r = control->step_or_hold(in, out);
    CAPTURE(k, family, v, j, to_string(r));
    REQUIRE(out.joint_target_rad.allFinite());  // held or new: always finite
    if (r == Result::ErrorWatchdogTripped) control->clear_watchdog();
    if (is_error(r)) {
      ++rejected;
      continue;
    }
    ++good;
    REQUIRE(out.action.allFinite());
    REQUIRE(out.observation.allFinite());
    REQUIRE(std::isfinite(out.reference.delta));
    REQUIRE(std::isfinite(out.reference.human_error_cycles));
    REQUIRE(std::isfinite(out.reference.delivered_phase_cycles));
    REQUIRE(out.reference.current.joint_position_rad.allFinite());
    REQUIRE(out.reference.current.joint_velocity_radps.allFinite());
    for (const auto& p : out.reference.previews) REQUIRE(p.joint_position_rad.allFinite());
    phase += S(1) / S(60);
  }
  CHECK(good > n / 2);
  CHECK(rejected > n / 20);
}
