// Fault models (faults/fault_injector.hpp, docs/faults/): each model changes what it says and
// nothing else, inside its window only, deterministically for a seed; and a rollout under an
// encoder fault longer than the watchdog takes the hold path, trips, resumes and reports each.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <set>

#include "phasesync/result.hpp"
#include "phasesync_sim/common/paper_bank.hpp"
#include "phasesync_sim/common/random.hpp"
#include "phasesync_sim/control/policy.hpp"
#include "phasesync_sim/faults/fault_injector.hpp"
#include "phasesync_sim/human/human_sensing.hpp"
#include "phasesync_sim/physics/exo_sim.hpp"
#include "phasesync_sim/rollout/rollout.hpp"
#include "phasesync_sim/studies/faults.hpp"

using namespace phasesync_sim;

namespace {

FaultSchedule one(FaultKind kind, double onset, double duration, double magnitude, int target = 0) {
  FaultSchedule s;
  s.faults.push_back({kind, onset, duration, magnitude, target});
  s.seed = 7;
  return s;
}

phasesync::ControlSensors<double> sensors_at(double t) {
  phasesync::ControlSensors<double> s;
  for (int j = 0; j < phasesync::kNumJoints; ++j) {
    s.joint_position_rad[j] = 0.1 * j + t;
    s.joint_velocity_radps[j] = 1.0 + j;
  }
  return s;
}

}  // namespace

TEST_CASE("fault names parse back, and every kind has a family", "[faults]") {
  for (int k = 0; k < kFaultKinds; ++k) {
    const FaultKind kind = FaultKind(k);
    CHECK(parse_fault_kind(fault_kind_name(kind)) == kind);
    CHECK(std::string(fault_family_name(family_of(kind))) != "unknown");
  }
  CHECK_THROWS_WITH(parse_fault_kind("gremlins"), Catch::Contains("human_phase_lost"));
}

TEST_CASE("human-phase faults: lost, jump, frozen, stale, cadence spike, in their window only",
          "[faults]") {
  auto sample = [](double phase) {
    phasesync::HumanPhaseSample<double> h;
    h.phase_cycles = phase;
    h.cadence_scale = 1.1;
    return h;
  };
  {
    FaultInjector f(one(FaultKind::HumanPhaseLost, 1.0, 0.5, 0));
    auto h = sample(0.3);
    f.human(0.99, h);
    CHECK(h.valid);
    f.human(1.2, h);
    CHECK_FALSE(h.valid);
    h = sample(0.3);
    f.human(1.5, h);  // the window is [onset, onset + duration)
    CHECK(h.valid);
  }
  {
    FaultInjector f(one(FaultKind::HumanPhaseJump, 1.0, 2.0, -0.45));
    auto h = sample(0.3);
    f.human(1.0, h);
    CHECK(h.phase_cycles == Approx(0.85));
  }
  {
    FaultInjector f(one(FaultKind::HumanPhaseFrozen, 1.0, 1.0, 0));
    auto h = sample(0.3);
    f.human(1.0, h);
    h = sample(0.6);
    h.cadence_scale = 2.0;
    f.human(1.5, h);
    CHECK(h.phase_cycles == 0.3);
    CHECK(h.cadence_scale == 1.1);
  }
  {
    FaultInjector f(one(FaultKind::HumanPhaseStale, 1.0, 1.0, 0.2));
    auto h = sample(0.3);
    f.human(1.0, h);
    CHECK(h.age_s == 0.2);
    CHECK(h.phase_cycles == 0.3);
  }
  {
    FaultInjector f(one(FaultKind::CadenceSpike, 1.0, 1.0, 3.0));
    auto h = sample(0.3);
    f.human(1.0, h);
    CHECK(h.cadence_scale == Approx(3.3));
  }
}

TEST_CASE("encoder faults: stale, NaN, stuck, a one-step spike, and a sensing-delay spike",
          "[faults]") {
  {
    FaultInjector f(one(FaultKind::EncoderNaN, 1.0, 0.1, 0, 2));
    auto s = sensors_at(1.0);
    f.sensors(1.0, s);
    CHECK(std::isnan(s.joint_position_rad[2]));
    CHECK(std::isnan(s.joint_velocity_radps[2]));
    CHECK(s.joint_position_rad[1] == sensors_at(1.0).joint_position_rad[1]);
  }
  {
    FaultInjector f(one(FaultKind::EncoderStuck, 1.0, 1.0, 0, 0));
    auto s = sensors_at(1.0);
    f.sensors(1.0, s);
    s = sensors_at(1.5);
    f.sensors(1.5, s);
    CHECK(s.joint_position_rad[0] == sensors_at(1.0).joint_position_rad[0]);
    CHECK(s.joint_velocity_radps[0] == 0.0);
  }
  {
    FaultInjector f(one(FaultKind::EncoderSpike, 1.0, 1.0, 0.5, 3));
    auto s = sensors_at(1.0);
    f.sensors(1.0, s);
    CHECK(s.joint_position_rad[3] == Approx(sensors_at(1.0).joint_position_rad[3] + 0.5));
    s = sensors_at(1.1);
    f.sensors(1.1, s);  // one step only
    CHECK(s.joint_position_rad[3] == sensors_at(1.1).joint_position_rad[3]);
  }
  {
    FaultInjector f(one(FaultKind::EncoderStale, 1.0, 1.0, 0.1));
    auto s = sensors_at(1.0);
    f.sensors(1.0, s);
    CHECK(s.encoder_age_s == 0.1);
  }
  {
    FaultInjector f(one(FaultKind::SensingDelaySpike, 1.0, 1.0, 3));
    for (int k = 0; k < 60; ++k) {
      const double t = k * kControlDt;
      auto s = sensors_at(t);
      f.sensors(t, s);
      if (t >= 1.0) {
        CHECK(s.joint_position_rad[0] ==
              Approx(sensors_at(t - 3 * kControlDt).joint_position_rad[0]));
        CHECK(s.encoder_age_s == Approx(3 * kControlDt));
      }
    }
  }
}

TEST_CASE("timing faults: dt jitter within [1/m, m] and seeded, a missed step and its catch-up",
          "[faults]") {
  FaultInjector a(one(FaultKind::DtJitter, 0.0, 10.0, 2.0));
  FaultInjector b(one(FaultKind::DtJitter, 0.0, 10.0, 2.0));
  double lo = 1e9, hi = 0;
  for (int k = 0; k < 600; ++k) {
    const double da = a.control_dt(k * kControlDt, kControlDt);
    CHECK(da == b.control_dt(k * kControlDt, kControlDt));
    lo = std::min(lo, da / kControlDt);
    hi = std::max(hi, da / kControlDt);
  }
  CHECK(lo >= 0.5);
  CHECK(lo < 0.6);
  CHECK(hi <= 2.0);
  CHECK(hi > 1.8);
  FaultInjector m(one(FaultKind::MissedStep, 1.0, 3 * kControlDt, 0));
  CHECK_FALSE(m.missed_step(1.0 - kControlDt));
  int missed = 0;
  double after = 0;
  for (int k = 55; k < 70; ++k) {
    const double t = k * kControlDt + 1e-9;
    const double dt = m.control_dt(t, kControlDt);
    if (m.missed_step(t)) ++missed;
    if (!m.missed_step(t) && missed == 3 && after == 0) after = dt;
  }
  CHECK(missed == 3);
  CHECK(after == Approx(4 * kControlDt));
}

TEST_CASE("actuator faults: one joint's torque lost, one joint driven to its stop", "[faults]") {
  const phasesync::ExoskeletonModel<double> model;
  FaultSchedule s = one(FaultKind::TorqueLost, 1.0, 1.0, 0, 0);
  s.faults.push_back({FaultKind::VelocityRunaway, 1.0, 1.0, -1, 3});
  FaultInjector f(s);
  JointVector cap = JointVector::Constant(0.5), q = JointVector::Zero();
  f.actuators(1.5, model, cap, q);
  CHECK(cap[0] == 0.0);
  CHECK(cap[1] == 0.5);
  CHECK(q[3] == model.joint_lower_rad[3]);
  CHECK(q[2] == 0.0);
  cap.setConstant(1.0);
  q.setZero();
  f.actuators(2.5, model, cap, q);
  CHECK(cap == JointVector::Constant(1.0));
  CHECK(q == JointVector::Zero());
}

TEST_CASE("IMU faults: dropped, saturated, stuck channel, bias step, the rate halved", "[faults]") {
  std::array<double, phasesync::kImuChannels> imu{};
  auto fill = [&](double v) {
    for (std::size_t c = 0; c < imu.size(); ++c) imu[c] = v + double(c);
  };
  FaultSchedule s = one(FaultKind::ImuChannelDropped, 1.0, 1.0, 0, 1);
  s.faults.push_back({FaultKind::ImuChannelSaturated, 1.0, 1.0, 2.5, 4});
  s.faults.push_back({FaultKind::ImuChannelStuck, 1.0, 1.0, 0, 5});
  s.faults.push_back({FaultKind::ImuBiasStep, 1.0, 1.0, 0.25, 6});
  s.faults.push_back({FaultKind::ImuRateHalved, 1.0, 1.0, 0, 0});
  FaultInjector f(s);
  fill(1.0);
  CHECK(f.imu_sample(0.5, imu));
  CHECK(imu[1] == 2.0);
  fill(1.0);
  const bool first = f.imu_sample(1.0, imu);
  CHECK(imu[1] == 0.0);
  CHECK(imu[4] == 2.5);
  CHECK(imu[6] == Approx(7.25));
  fill(2.0);
  const bool second = f.imu_sample(1.05, imu);
  CHECK(imu[5] == 6.0);    // stuck at its onset value (1 + 5)
  CHECK(first != second);  // every other sample is lost
}

TEST_CASE(
    "a rollout under an encoder NaN longer than the watchdog holds, trips, resumes and "
    "keeps walking, and the analysis sees it",
    "[faults][rollout]") {
  static const auto bank = build_paper_bank();
  FeedThroughPolicy policy;
  RolloutConfig c;
  c.warmup_s = 2.0;
  c.duration_s = 4.0;
  c.sim.harness.enabled = true;
  c.faults = one(FaultKind::EncoderNaN, 3.0, 0.25, 0, 0);  // 15 steps > 6
  const RolloutResult r = run_rollout(bank->view(), policy, c);
  CHECK(r.metrics.completed);
  std::set<int> codes;
  long held = 0;
  for (const RolloutSample& s : r.samples) {
    codes.insert(s.result);
    held += s.held;
    if (s.held) CHECK(s.q_ref == s.q_ref);  // finite reference
  }
  using phasesync::Result;
  CHECK(codes.count(int(Result::ErrorNonFinite)) == 1);
  CHECK(codes.count(int(Result::ErrorWatchdogTripped)) == 1);
  CHECK(codes.count(int(Result::ResumedAfterHold)) == 1);
  CHECK(held == 15);
  const FaultTrialResult a = analyse_fault_trial(r.samples, c, r.metrics.completed);
  CHECK(a.held_steps == 15);
  CHECK(a.walking_continues == 1);
  CHECK(a.reference_jumps == 0);
  CHECK(long(a.result_mask) & (1L << (int(Result::ErrorWatchdogTripped) + 9)));
  // The held cursor: the human ran 0.25 s ahead, which HCA takes back within its bound.
  CHECK(a.during.clock_mae_deg > a.before.clock_mae_deg);
  CHECK(a.max_abs_delta <= 0.10 + 1e-12);
}

TEST_CASE(
    "IMU faults reach the reconstruction chain: identical before the onset, different "
    "during",
    "[faults][human_sensing]") {
  static const auto bank = build_paper_bank();
  const std::string here = __FILE__;  // <root>/sim/tests/test_faults.cpp
  HumanSensingConfig c;
  c.enabled = true;
  c.models =
      load_human_sensing_models(bank->view(), here.substr(0, here.rfind("/sim/tests/")) +
                                                  "/tests/data/test_reconstructor.safetensors");
  c.imu = ImuModelConfig::noiseless();
  SensedHuman clean(c, 0, 0.0, 1.0, 1.0, 0.0, 8.0, 1), faulted(c, 0, 0.0, 1.0, 1.0, 0.0, 8.0, 1);
  FaultSchedule s;
  for (int ch = 0; ch < phasesync::kImuChannels; ++ch) {
    s.faults.push_back({FaultKind::ImuChannelStuck, 4.0, 2.0, 0, ch});
  }
  FaultInjector f(s);
  faulted.set_faults(&f);
  long differ = 0;
  for (double t = 0.0; t < 6.0; t += 1.0 / 60.0) {
    const HumanPhaseEstimate a = clean.update(t), b = faulted.update(t);
    if (t < 4.0) {
      REQUIRE(a.reconstructed_hip_rad == b.reconstructed_hip_rad);
      REQUIRE(a.phase_cycles == b.phase_cycles);
    } else {
      differ += a.reconstructed_hip_rad != b.reconstructed_hip_rad;
    }
  }
  CHECK(differ > 60);
}

TEST_CASE(
    "property: under random composed fault schedules no step the controller ran returns "
    "a non-error code with a NaN or Inf reference",
    "[faults][rollout][property]") {
  static const auto bank = build_paper_bank();
  FeedThroughPolicy policy;
  Rng rng(3202);
  long ran = 0, rejected = 0;
  for (int trial = 0; trial < 12; ++trial) {
    RolloutConfig c;
    c.warmup_s = 1.0;
    c.duration_s = 3.0;
    c.sim.harness.enabled = true;
    c.synchronizer.rate.rule =
        trial % 2 ? phasesync::RateRule::HumanClockAnchored : phasesync::RateRule::FixedClockReset;
    c.faults.seed = std::uint64_t(trial);
    for (int k = 0; k < 4; ++k) {
      Fault f;
      f.kind = FaultKind(rng.uniform_int(0, kFaultKinds - 1));
      f.onset_s = rng.uniform(1.0, 3.5);
      f.duration_s = rng.uniform(0.0, 0.6);
      const double wild[] = {0.45, -0.45, 3.0, 0.2, 2.0, 12.0, -1.0, 1e6};
      f.magnitude = wild[rng.uniform_int(0, 7)];
      f.target = int(rng.uniform_int(0, 17));
      c.faults.faults.push_back(f);
    }
    const RolloutResult r = run_rollout(bank->view(), policy, c);
    for (const RolloutSample& s : r.samples) {
      if (phasesync::is_error(phasesync::Result(s.result)) || s.held) {
        ++rejected;
        REQUIRE(s.q_ref.allFinite());  // the reference held is the last good one
        continue;
      }
      ++ran;
      CAPTURE(trial, s.time_s, s.result);
      REQUIRE(s.q_ref.allFinite());
      REQUIRE(std::isfinite(s.delta));
      REQUIRE(std::isfinite(s.delivered_phase));
      REQUIRE(std::isfinite(s.human_error));
      REQUIRE(std::isfinite(s.filtered_robot_error));
    }
  }
  CHECK(ran > 1000);
  CHECK(rejected > 0);
}
