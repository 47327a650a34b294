// Lockstep batches of rollouts (batched_rollouts.hpp): a rollout in a batch gives bit for
// bit what it gives alone, in double and in float, and a study's trial records do not depend on the
// batch size, the thread count or the shard.
#include <catch2/catch.hpp>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "phasesync_sim/common/paper_bank.hpp"
#include "phasesync_sim/control/batch_policy.hpp"
#include "phasesync_sim/rollout/batched_rollouts.hpp"
#include "phasesync_sim/studies/study.hpp"
#include "phasesync_sim/trials/trial.hpp"
#include "phasesync_sim/trials/trial_pool.hpp"

using namespace phasesync_sim;

namespace {

const phasesync::PaperMotionBank<double>& bank() {
  static const auto b = build_paper_bank();
  return *b;
}

// Bitwise equality (NaN equals NaN: the observer's "no estimate").
bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}
bool same_bits(const JointVector& a, const JointVector& b) {
  return std::memcmp(a.data(), b.data(), sizeof(double) * std::size_t(a.size())) == 0;
}

void require_same_rollout(const RolloutResult& a, const RolloutResult& b) {
  CHECK(a.metrics.steps == b.metrics.steps);
  CHECK(a.metrics.fell == b.metrics.fell);
  CHECK(a.metrics.policy_failures == b.metrics.policy_failures);
  CHECK(same_bits(a.metrics.phase_mae_deg, b.metrics.phase_mae_deg));
  CHECK(same_bits(a.metrics.hip_rmse_to_ref_deg, b.metrics.hip_rmse_to_ref_deg));
  CHECK(same_bits(a.metrics.final_lag_cycles, b.metrics.final_lag_cycles));
  REQUIRE(a.samples.size() == b.samples.size());
  for (std::size_t k = 0; k < a.samples.size(); ++k) {
    INFO("step " << k);
    const RolloutSample &x = a.samples[k], &y = b.samples[k];
    REQUIRE(same_bits(x.q_robot, y.q_robot));
    REQUIRE(same_bits(x.action, y.action));
    REQUIRE(same_bits(x.q_ref, y.q_ref));
    REQUIRE(same_bits(x.delivered_phase, y.delivered_phase));
    REQUIRE(same_bits(x.robot_phase_observer, y.robot_phase_observer));
  }
}

// Free-mode rollouts (the actor keeps the robot up) of different lengths and starts, so that the
// batch loses rollouts at different steps and refills.
std::vector<RolloutConfig> mixed_rollouts() {
  std::vector<RolloutConfig> configs;
  const double durations_s[] = {0.5, 1.0, 0.25, 0.8, 0.6, 0.4, 0.7};
  for (int i = 0; i < 7; ++i) {
    RolloutConfig c;
    c.warmup_s = 0.5;
    c.duration_s = durations_s[i];
    c.start_phase_cycles = 0.13 * i;
    c.variant = i % 3;
    c.synchronizer.rate.rule =
        i % 2 ? phasesync::RateRule::HumanClockAnchored : phasesync::RateRule::RobotRelative;
    c.onset_common_shift_cycles = i % 3 == 0 ? 0.2 : 0.0;
    c.sim.seed = std::uint64_t(100 + i);
    configs.push_back(c);
  }
  return configs;
}

std::map<std::size_t, RolloutResult> run_in_batches(const PolicyFactory& factory,
                                                    const std::vector<RolloutConfig>& configs,
                                                    int capacity) {
  std::unique_ptr<BatchPolicy> policy = make_batch_policy(factory, capacity);
  std::map<std::size_t, RolloutResult> results;
  std::size_t next = 0;
  run_batched_rollouts(
      bank().view(), *policy,
      [&](std::size_t& id) -> const RolloutConfig* {
        id = next;
        return next < configs.size() ? &configs[next++] : nullptr;
      },
      [&](std::size_t id, RolloutResult&& r) { results.emplace(id, std::move(r)); });
  return results;
}

void require_same_records(const std::vector<TrialRecord>& a, const std::vector<TrialRecord>& b) {
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    INFO("trial " << a[i].spec.index);
    CHECK(a[i].spec.index == b[i].spec.index);
    CHECK(a[i].metrics.steps == b[i].metrics.steps);
    CHECK(a[i].metrics.completed == b[i].metrics.completed);
    CHECK(same_bits(a[i].metrics.phase_mae_deg, b[i].metrics.phase_mae_deg));
    CHECK(same_bits(a[i].metrics.steady_phase_mae_deg, b[i].metrics.steady_phase_mae_deg));
    CHECK(same_bits(a[i].metrics.hip_rmse_to_ref_deg, b[i].metrics.hip_rmse_to_ref_deg));
    CHECK(same_bits(a[i].metrics.hip_rmse_to_human_deg, b[i].metrics.hip_rmse_to_human_deg));
    CHECK(same_bits(a[i].metrics.ankle_rmse_to_ref_deg, b[i].metrics.ankle_rmse_to_ref_deg));
    CHECK(same_bits(a[i].metrics.final_lag_cycles, b[i].metrics.final_lag_cycles));
    CHECK(a[i].phase_error_curve_deg == b[i].phase_error_curve_deg);
  }
}

}  // namespace

TEST_CASE("a rollout in a lockstep batch is bit-identical to the rollout alone, double and float",
          "[batched_rollouts]") {
  const std::vector<RolloutConfig> configs = mixed_rollouts();
  for (const ActorPrecision precision : {ActorPrecision::Double, ActorPrecision::Float}) {
    INFO("precision " << to_string(precision));
    const PolicyFactory factory = make_policy_factory("wfc", precision);
    std::vector<RolloutResult> alone;
    std::unique_ptr<Policy> policy = factory();
    for (const RolloutConfig& c : configs) alone.push_back(run_rollout(bank().view(), *policy, c));
    for (const int capacity : {1, 3, 8}) {
      INFO("batch " << capacity);
      const std::map<std::size_t, RolloutResult> batched =
          run_in_batches(factory, configs, capacity);
      REQUIRE(batched.size() == configs.size());
      for (std::size_t i = 0; i < configs.size(); ++i) {
        INFO("rollout " << i);
        require_same_rollout(alone[i], batched.at(i));
      }
    }
  }
  // A policy without a batched form (feed-through) runs as independent slots: the same rule.
  const PolicyFactory feed = make_policy_factory("feed-through");
  std::unique_ptr<Policy> one = feed();
  const std::map<std::size_t, RolloutResult> batched = run_in_batches(feed, configs, 4);
  for (std::size_t i = 0; i < configs.size(); ++i) {
    require_same_rollout(run_rollout(bank().view(), *one, configs[i]), batched.at(i));
  }
}

TEST_CASE("trial records do not depend on the batch size, the thread count or the shard",
          "[batched_rollouts]") {
  const PolicyFactory factory = make_policy_factory("wfc", ActorPrecision::Float);
  const auto study = make_trial_study("reacquisition");
  EvaluationOptions o;
  o.seed = 3;
  o.trials_limit = 9;
  o.duration_s = 0.5;
  o.write_csv = false;
  o.quiet = true;
  o.threads = 1;
  o.batch = 1;
  const std::vector<TrialSpec> trials = select_trials(make_trials(*study, o), o);
  REQUIRE(trials.size() == 9);
  const std::vector<TrialRecord> reference = run_trials(trials, bank().view(), factory, o);
  for (const auto& [threads, batch] : {std::pair{1, 4}, std::pair{2, 3}, std::pair{2, 16}}) {
    INFO("threads " << threads << ", batch " << batch);
    o.threads = threads;
    o.batch = batch;
    require_same_records(reference, run_trials(trials, bank().view(), factory, o));
  }
  // Shard 2/3 with a batch of 2 gives the reference's trials 1, 4, 7.
  o.shard_index = 2;
  o.shard_count = 3;
  o.batch = 2;
  const std::vector<TrialSpec> part = select_trials(make_trials(*study, o), o);
  REQUIRE(part.size() == 3);
  const std::vector<TrialRecord> sharded = run_trials(part, bank().view(), factory, o);
  require_same_records({reference[1], reference[4], reference[7]}, sharded);
}
