// The sensed human of the end-to-end run (human_sensing.hpp): its phase equals the rollout's
// human clock, the thigh gyro reaches the estimator with the hip angle's sign, the chain stays
// invalid through the reconstructor's warm-up, and a rollout with it reports the estimate metrics.
#include <catch2/catch.hpp>
#include <cmath>

#include "phasesync/circular_phase.hpp"
#include "phasesync_sim/evaluations.hpp"
#include "phasesync_sim/human_sensing.hpp"
#include "phasesync_sim/paper_bank.hpp"
#include "phasesync_sim/policy.hpp"

using namespace phasesync_sim;

namespace {
const phasesync::PaperMotionBank<double>& bank() {
  static const auto b = build_paper_bank();
  return *b;
}

// The shipped random-weight test model: good enough to drive the plumbing, not to estimate.
const HumanSensingModels& test_models() {
  const std::string here = __FILE__;  // <root>/sim/tests/test_human_sensing.cpp
  static const HumanSensingModels m =
      load_human_sensing_models(bank().view(), here.substr(0, here.rfind("/sim/tests/")) +
                                                   "/tests/data/test_reconstructor.safetensors");
  return m;
}

HumanSensingConfig noiseless_config() {
  HumanSensingConfig c;
  c.enabled = true;
  c.models = test_models();
  c.imu = ImuModelConfig::noiseless();
  c.preroll_s = 4.0;
  return c;
}
}  // namespace

TEST_CASE("Sensed human: its phase is the rollout's human clock", "[human_sensing]") {
  const double f = bank().view().nominal_cycle_frequency_hz();
  SensedHuman h(noiseless_config(), 0, 0.3, 1.1, 1.1, 0.0, 6.0, 7);
  for (double t : {0.0, 0.5, 1.0, 2.5, 5.0}) {
    const HumanPhaseEstimate e = h.update(t);
    CHECK(e.true_phase_unwrapped == Approx(0.3 + 1.1 * f * t).margin(1e-3));
  }
}

TEST_CASE("Sensed human: the thigh gyro reaches the estimator as d(hip)/dt", "[human_sensing]") {
  SensedHuman h(noiseless_config(), 0, 0.0, 1.0, 1.0, 0.0, 6.0, 3);
  const phasesync::ImuRecording& r = h.recording();
  REQUIRE(r.size() > 100);
  // Pearson correlation between the hip angle's centred difference and sign * thigh gyro y.
  double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  long n = 0;
  for (std::size_t k = 1; k + 1 < r.size(); ++k) {
    const double dq =
        (r.angles_rad[k + 1][0] - r.angles_rad[k - 1][0]) / (r.time_s[k + 1] - r.time_s[k - 1]);
    const double g = h.thigh_gyro_sign() * r.imu[k][4];
    sx += dq;
    sy += g;
    sxx += dq * dq;
    syy += g * g;
    sxy += dq * g;
    ++n;
  }
  const double cov = sxy - sx * sy / double(n);
  const double corr = cov / std::sqrt((sxx - sx * sx / double(n)) * (syy - sy * sy / double(n)));
  CHECK(corr > 0.95);
}

TEST_CASE("Sensed human: invalid through the reconstructor's 32-sample warm-up",
          "[human_sensing]") {
  HumanSensingConfig c = noiseless_config();
  c.preroll_s = 0.0;
  SensedHuman h(c, 0, 0.0, 1.0, 1.0, 0.0, 4.0, 1);
  // 32 samples at 19.75 Hz take 1.57 s; the estimator needs cycles more on top.
  for (double t = 0.0; t < 1.5; t += 1.0 / 60.0) CHECK_FALSE(h.update(t).valid);
}

TEST_CASE("Rollout with a sensed human reports the estimate metrics", "[human_sensing]") {
  RolloutConfig cfg;
  cfg.sim.harness.enabled = true;
  cfg.duration_s = 2.0;
  cfg.human_sensing = noiseless_config();
  FeedThroughPolicy policy;
  const RolloutResult r = run_rollout(bank().view(), policy, cfg);
  CHECK(r.metrics.completed);
  CHECK(std::isfinite(r.metrics.human_estimate_mae_deg));
  CHECK(r.metrics.human_estimate_valid_fraction >= 0.0);
  CHECK(r.metrics.human_estimate_valid_fraction <= 1.0);
  CHECK(std::isfinite(r.metrics.reconstructed_hip_rmse_deg));
  // The metrics use the true phase: human_phase follows the clock, whatever the estimate says.
  const double f = bank().view().nominal_cycle_frequency_hz();
  const RolloutSample& last = r.samples.back();
  CHECK(phasesync::circular_difference_cycles(last.human_phase,
                                              phasesync::wrap_unit_cycles(f * last.time_s)) ==
        Approx(0.0).margin(2e-3));
}

TEST_CASE("Sensed human with the shipped reconstructor: the estimate becomes valid and stays so",
          "[human_sensing]") {
  const std::string here = __FILE__;
  HumanSensingConfig c;
  c.enabled = true;
  c.models = load_human_sensing_models(bank().view(),
                                       here.substr(0, here.rfind("/sim/tests/")) +
                                           "/data/models/joint_angle_reconstructor.safetensors");
  RolloutConfig cfg;
  cfg.sim.harness.enabled = true;
  cfg.duration_s = 6.0;
  cfg.human_sensing = c;  // the default IMU noise and the 12-s pre-roll
  FeedThroughPolicy policy;
  const RolloutResult r = run_rollout(bank().view(), policy, cfg);
  REQUIRE(r.metrics.completed);
  long first_valid = -1, valid = 0;
  for (std::size_t k = 0; k < r.samples.size(); ++k) {
    if (!r.samples[k].human_phase_valid) continue;
    if (first_valid < 0) first_valid = long(k);
    ++valid;
  }
  INFO("first valid sample " << first_valid << ", valid " << valid << " of " << r.samples.size()
                             << ", evaluation-window share "
                             << r.metrics.human_estimate_valid_fraction);
  // After the 12-s pre-roll the estimator is locked from the first step on (measured: 480 of 480
  // steps valid, estimate MAE 0.77 deg). Before the onset the rule gets the true clock, so the
  // evaluation window's share is what tests the estimate.
  CHECK(first_valid == 0);
  CHECK(r.metrics.human_estimate_valid_fraction >= 0.95);
  CHECK(double(valid) >= 0.95 * double(r.samples.size()));
  CHECK(r.metrics.human_estimate_mae_deg < 5.0);
}
