// WalkEnv (docs/training.md): dimensions, determinism across thread counts, falls end
// and auto-reset episodes, reward terms bounded and maximal at the reference, curriculum ranges.
#include <algorithm>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "phasesync/actor_observation.hpp"
#include "phasesync/frame_query.hpp"
#include "phasesync_sim/common/paper_bank.hpp"
#include "phasesync_sim/training/walk_env.hpp"

using namespace phasesync_sim;

namespace {
const phasesync::PaperMotionBank<double>& bank() {
  static const auto b = build_paper_bank();
  return *b;
}

WalkEnvConfig small_config(int envs, int threads) {
  WalkEnvConfig c;
  c.num_envs = envs;
  c.num_threads = threads;
  c.seed = 42;
  return c;
}

// Feed-through actions (inverse of Eq. 7 on the current reference) from the actor observation.
Eigen::MatrixXd feed_through(const Eigen::MatrixXd& actor_obs) {
  return (actor_obs.leftCols(6) / 0.5).cwiseMax(-1.0).cwiseMin(1.0);
}
}  // namespace

TEST_CASE("WalkEnv dimensions", "[walk_env]") {
  const auto view = bank().view();
  WalkEnv env(small_config(3, 2), &view);
  env.reset_all();
  CHECK(env.actor_obs().rows() == 3);
  CHECK(env.actor_obs().cols() == 70);
  CHECK(env.critic_obs().rows() == 3);
  CHECK(env.critic_obs().cols() == 139);
  env.step(Eigen::MatrixXd::Zero(3, 6));
  CHECK(env.rewards().size() == 3);
  CHECK(env.dones().size() == 3);
  CHECK(env.truncated().size() == 3);
  CHECK(env.reward_terms().rows() == 3);
  CHECK(env.reward_terms().cols() == kNumRewardTerms);
  CHECK(env.actor_obs().allFinite());
  CHECK(env.critic_obs().allFinite());
  for (int i = 0; i < 3; ++i) {
    CHECK(env.rewards()[i] == Approx(env.reward_terms().row(i).sum()));
  }
  CHECK_THROWS_AS(env.step(Eigen::MatrixXd::Zero(2, 6)), std::invalid_argument);

  // HCA is accepted for training; RRC and FC-reset are evaluation rules only.
  WalkEnvConfig hca = small_config(2, 1);
  hca.rule = phasesync::RateRule::HumanClockAnchored;
  WalkEnv with_hca(hca, &view);
  with_hca.reset_all();
  for (int k = 0; k < 10; ++k) with_hca.step(feed_through(with_hca.actor_obs()));
  CHECK(with_hca.actor_obs().allFinite());
  WalkEnvConfig rrc = small_config(1, 1);
  rrc.rule = phasesync::RateRule::RobotRelative;
  CHECK_THROWS_AS(WalkEnv(rrc, &view), std::invalid_argument);
  rrc.rule = phasesync::RateRule::FixedClockReset;
  CHECK_THROWS_AS(WalkEnv(rrc, &view), std::invalid_argument);
}

TEST_CASE("WalkEnv is deterministic per seed whatever the thread count", "[walk_env]") {
  const auto view = bank().view();
  WalkEnv one(small_config(5, 1), &view);
  WalkEnv two(small_config(5, 3), &view);
  one.reset_all();
  two.reset_all();
  for (int k = 0; k < 90; ++k) {
    REQUIRE(one.actor_obs() == two.actor_obs());
    REQUIRE(one.critic_obs() == two.critic_obs());
    const Eigen::MatrixXd a = feed_through(one.actor_obs()) * 0.9;
    one.step(a);
    two.step(a);
    REQUIRE(one.rewards() == two.rewards());
    REQUIRE(one.dones() == two.dones());
  }
  // Different seeds differ.
  WalkEnvConfig c = small_config(5, 1);
  c.seed = 43;
  WalkEnv other(c, &view);
  other.reset_all();
  CHECK(other.actor_obs() != one.actor_obs());
}

// A data-parallel trainer's rank steps a slice of the environments (docs/scale-out.md).
TEST_CASE("first_env_index: a slice of environments steps as those rows of the whole",
          "[walk_env]") {
  const auto view = bank().view();
  WalkEnv whole(small_config(5, 1), &view);
  WalkEnvConfig c = small_config(2, 1);
  c.first_env_index = 3;
  WalkEnv slice(c, &view);
  whole.reset_all();
  slice.reset_all();
  for (int k = 0; k < 90; ++k) {
    REQUIRE(slice.actor_obs() == whole.actor_obs().middleRows(3, 2));
    REQUIRE(slice.critic_obs() == whole.critic_obs().middleRows(3, 2));
    const Eigen::MatrixXd a = feed_through(whole.actor_obs()) * 0.9;
    whole.step(a);
    slice.step(a.middleRows(3, 2));
    REQUIRE(slice.rewards() == whole.rewards().segment(3, 2));
    REQUIRE(slice.dones() == whole.dones().segment(3, 2));
  }
}

TEST_CASE("A fall ends the episode and the environment resets itself", "[walk_env]") {
  const auto view = bank().view();
  WalkEnvConfig c = small_config(2, 2);
  c.termination.max_body_position_error_m = 0;  // falls only
  c.termination.max_torso_height_error_m = 0;
  WalkEnv env(c, &view);
  env.reset_all();
  // Full flexion of every joint: the exoskeleton collapses.
  const Eigen::MatrixXd crouch = Eigen::MatrixXd::Constant(2, 6, 1.0);
  bool ended = false;
  for (int k = 0; k < 600 && !ended; ++k) {
    env.step(crouch);
    if (env.dones()[0]) {
      ended = true;
      CHECK(env.truncated()[0] == 0);
      CHECK(env.episode_steps()[0] == 0);  // the new episode has started
      CHECK_FALSE(env.sim(0).fallen());
      CHECK(env.end_reasons()[0] == int(WalkEnv::EndReason::Fall));
      CHECK(env.final_actor_obs().row(0) != env.actor_obs().row(0));  // the ending step's
    } else {
      CHECK(env.end_reasons()[0] == int(WalkEnv::EndReason::None));
      CHECK(env.final_actor_obs().row(0).isZero());
    }
  }
  REQUIRE(ended);
  const EpisodeStats s = env.take_episode_stats();
  CHECK(s.episodes >= 1);
  CHECK(s.falls >= 1);
  CHECK(env.take_episode_stats().episodes == 0);
}

TEST_CASE("Time limit truncates the episode", "[walk_env]") {
  const auto view = bank().view();
  WalkEnvConfig c = small_config(1, 1);
  c.episode_length_s = 0.1;  // 6 steps
  c.sim.harness.enabled = true;
  c.sim.randomization = DomainRandomization{};
  WalkEnv env(c, &view);
  c.episode_length_s = 1.0;  // the same run, not ending at step 6
  WalkEnv twin(c, &view);
  env.reset_all();
  twin.reset_all();
  for (int k = 0; k < 5; ++k) {
    const Eigen::MatrixXd a = feed_through(env.actor_obs());
    env.step(a);
    twin.step(a);
    REQUIRE(env.dones()[0] == 0);
  }
  const Eigen::MatrixXd a = feed_through(env.actor_obs());
  env.step(a);
  twin.step(a);
  CHECK(env.dones()[0] == 1);
  CHECK(env.truncated()[0] == 1);
  CHECK(env.end_reasons()[0] == int(WalkEnv::EndReason::TimeLimit));
  // The observations of the ending step, as the twin produced them, bit for bit.
  CHECK(env.final_actor_obs() == twin.actor_obs());
  CHECK(env.final_critic_obs() == twin.critic_obs());
  CHECK(twin.dones()[0] == 0);
}

TEST_CASE("Reward terms are bounded and maximal when the robot equals the reference",
          "[walk_env]") {
  const auto view = bank().view();
  const RewardConfig rc;
  SimConfig sc;
  ExoSim sim(sc);
  phasesync::ReferenceFrame<double> f;
  phasesync::query_frame(view, 0, phasesync::PhaseCursor<double>::from_phase(0.3, 62), 1.0, f);
  // Robot in the reference state, ground contact not yet relevant.
  const InitialState s = initial_state_from_reference(sim.model(), f, false);
  sim.reset(s);
  const JointVector a = joint_targets_to_action(sim.model(), f.joint_position_rad);
  const RewardTerms at_ref = evaluate_rewards(rc, sim, f, a, a);
  const double maxima[5] = {rc.body_position_weight, rc.body_orientation_weight,
                            rc.body_linear_velocity_weight, rc.body_angular_velocity_weight,
                            rc.joint_tracking_weight};
  for (int k = 0; k < 5; ++k) {
    INFO(reward_term_name(k));
    CHECK(at_ref.value[std::size_t(k)] == Approx(maxima[k]).epsilon(1e-4));
  }
  for (int k = 5; k < kNumRewardTerms; ++k) {
    INFO(reward_term_name(k));
    CHECK(at_ref.value[std::size_t(k)] <= 0.0);
  }
  CHECK(at_ref.value[std::size_t(RewardTerm::ActionRate)] == 0.0);
  CHECK(at_ref.value[std::size_t(RewardTerm::Contact)] == 0.0);

  // Away from the reference: tracking terms drop, and every term stays within its bounds.
  phasesync::ReferenceFrame<double> g;
  phasesync::query_frame(view, 0, phasesync::PhaseCursor<double>::from_phase(0.8, 62), 1.0, g);
  const JointVector far = JointVector::Constant(kActionClip);
  const RewardTerms off = evaluate_rewards(rc, sim, g, far, -far);
  for (int k = 0; k < 5; ++k) {
    INFO(reward_term_name(k));
    CHECK(off.value[std::size_t(k)] < at_ref.value[std::size_t(k)]);
    CHECK(off.value[std::size_t(k)] >= 0.0);
  }
  const double penalty_weights[6] = {rc.action_rate_weight, rc.saturation_weight,
                                     rc.joint_limit_weight, rc.contact_weight,
                                     rc.torque_weight,      rc.power_weight};
  for (int k = 5; k < kNumRewardTerms; ++k) {
    INFO(reward_term_name(k));
    CHECK(off.value[std::size_t(k)] <= 0.0);
    CHECK(off.value[std::size_t(k)] >= -penalty_weights[k - 5] - 1e-12);
  }
  CHECK(off.value[std::size_t(RewardTerm::ActionRate)] == Approx(-rc.action_rate_weight));
  CHECK(off.value[std::size_t(RewardTerm::Saturation)] == Approx(-rc.saturation_weight));
  // Saturation is measured against the action bound: a = 1 saturates the legacy bound of 1 and
  // is far inside the default of 4.
  const JointVector one = JointVector::Constant(1.0);
  CHECK(evaluate_rewards(rc, sim, g, one, one, kLegacyActionClip)
            .value[std::size_t(RewardTerm::Saturation)] == Approx(-rc.saturation_weight));
  CHECK(evaluate_rewards(rc, sim, g, one, one).value[std::size_t(RewardTerm::Saturation)] == 0.0);
  // Beyond the bound an action counts as the bound.
  CHECK(evaluate_rewards(rc, sim, g, 2.0 * far, -far).value[std::size_t(RewardTerm::ActionRate)] ==
        Approx(-rc.action_rate_weight));
}

TEST_CASE("Curriculum ranges", "[walk_env]") {
  const auto view = bank().view();
  WalkEnvConfig c = small_config(16, 2);
  WalkEnv wfc(c, &view);
  wfc.set_curriculum_progress(0.0);
  auto [lo0, hi0] = wfc.cadence_range();
  CHECK(lo0 == Approx(1.0 - 0.1 * 0.5));
  CHECK(hi0 == Approx(1.0 + 0.1 * 0.6));
  CHECK(hi0 - lo0 == Approx(0.1 * (1.60 - 0.50)));
  wfc.set_curriculum_progress(1.0);
  auto [lo1, hi1] = wfc.cadence_range();
  CHECK(lo1 == Approx(0.50));
  CHECK(hi1 == Approx(1.60));
  wfc.set_curriculum_progress(7.0);
  CHECK(wfc.curriculum_progress() == 1.0);
  CHECK(wfc.allowed_variants() == std::vector<int>{0});
  wfc.set_curriculum_progress(0.0);
  wfc.reset_all();
  for (int i = 0; i < 16; ++i) {
    CHECK(wfc.episode_variant(i) == 0);
    CHECK(wfc.episode_cadence(i) >= lo0);
    CHECK(wfc.episode_cadence(i) <= hi0);
  }

  // High-cadence oversampling: every episode from [1.3, hi] at probability 1, clamped to the range
  // while the curriculum is still narrow.
  WalkEnvConfig h = c;
  h.curriculum.high_cadence_probability = 1.0;
  h.curriculum.high_cadence_min = 1.3;
  WalkEnv high(h, &view);
  high.set_curriculum_progress(1.0);
  high.reset_all();
  for (int i = 0; i < 16; ++i) {
    CHECK(high.episode_cadence(i) >= 1.3);
    CHECK(high.episode_cadence(i) <= 1.6);
  }
  high.set_curriculum_progress(0.0);
  high.reset_all();
  for (int i = 0; i < 16; ++i) CHECK(high.episode_cadence(i) == Approx(hi0));
  h.curriculum.high_cadence_probability = 1.5;
  CHECK_THROWS_WITH(WalkEnv(h, &view), Catch::Contains("high_cadence_probability"));

  // WFC amplitude mixing: at probability 1 every episode plays one of IDs 0..12, several distinct
  // ones, never a held-out ID; at 0 (the default, checked above) only the nominal variant.
  WalkEnvConfig m = c;
  m.curriculum.wfc_mix_probability = 1.0;
  WalkEnv mixed(m, &view);
  mixed.set_curriculum_progress(1.0);
  mixed.reset_all();
  std::vector<int> seen;
  for (int i = 0; i < 16; ++i) {
    CHECK(mixed.episode_variant(i) >= 0);
    CHECK(mixed.episode_variant(i) <= 12);
    seen.push_back(mixed.episode_variant(i));
  }
  std::sort(seen.begin(), seen.end());
  CHECK(std::unique(seen.begin(), seen.end()) - seen.begin() >= 4);
  m.curriculum.wfc_mix_num_variants = 99;  // clamped to the bank
  WalkEnv all17(m, &view);
  all17.reset_all();
  for (int i = 0; i < 16; ++i) CHECK(all17.episode_variant(i) < view.num_variants());
  m.curriculum.wfc_mix_num_variants = 0;
  CHECK_THROWS_WITH(WalkEnv(m, &view), Catch::Contains("wfc_mix_num_variants"));
  m.curriculum.wfc_mix_num_variants = 13;
  m.curriculum.wfc_mix_probability = -0.1;
  CHECK_THROWS_WITH(WalkEnv(m, &view), Catch::Contains("wfc_mix_probability"));
  WalkEnvConfig bad_clip = c;
  bad_clip.action_clip = 0.0;
  CHECK_THROWS_WITH(WalkEnv(bad_clip, &view), Catch::Contains("action_clip"));

  c.curriculum.kind = Curriculum::Acc;
  WalkEnv acc(c, &view);
  acc.set_curriculum_progress(0.0);
  CHECK(acc.cadence_range().first == Approx(0.75));
  CHECK(acc.cadence_range().second == Approx(1.25));
  const std::vector<int> start = acc.allowed_variants();
  for (int id : start)
    CHECK(amplitude_distance(view.variant(id).scales, c.curriculum) <= 0.15 + 1e-9);
  CHECK(start.front() == 0);
  acc.set_curriculum_progress(0.5);
  const std::vector<int> mid = acc.allowed_variants();
  CHECK(mid.size() > start.size());
  CHECK(mid.size() < 13);
  acc.set_curriculum_progress(1.0);
  const std::vector<int> all = acc.allowed_variants();
  REQUIRE(all.size() == 13);
  for (int k = 0; k < 13; ++k) CHECK(all[std::size_t(k)] == k);
  acc.reset_all();
  for (int i = 0; i < 16; ++i) {
    CHECK(acc.episode_variant(i) >= 0);
    CHECK(acc.episode_variant(i) <= 12);
    CHECK(acc.episode_cadence(i) >= 0.75);
    CHECK(acc.episode_cadence(i) <= 1.25);
  }
}

// Cost of one environment step (docs/training.md); hidden: run with "[walk_env_timing]".
TEST_CASE("WalkEnv step cost", "[.][walk_env_timing]") {
  const auto view = bank().view();
  for (int threads : {1, 2}) {
    for (bool harness : {false, true}) {
      WalkEnvConfig c = small_config(64, threads);
      c.sim.harness.enabled = harness;
      WalkEnv env(c, &view);
      env.reset_all();
      const auto t0 = std::chrono::steady_clock::now();
      for (int k = 0; k < 60; ++k) env.step(feed_through(env.actor_obs()));
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      auto st = env.take_episode_stats();
      printf("threads %d harness %d: %.1f us per env step, episodes %ld\n", threads, harness,
             s / (64 * 60) * 1e6, st.episodes);
    }
  }
}

TEST_CASE("Reference perturbations: a common phase jump and a cadence step at the scheduled step",
          "[walk_env]") {
  const auto view = bank().view();
  WalkEnvConfig c = small_config(1, 1);
  c.sim.harness.enabled = true;
  c.sim.randomization = DomainRandomization{};
  WalkEnvConfig p = c;
  p.perturbation.phase_shift_probability = 1.0;
  p.perturbation.phase_shift_min_cycles = 0.2;
  p.perturbation.phase_shift_max_cycles = 0.2;
  p.perturbation.cadence_step_probability = 1.0;
  p.perturbation.event_min_time_s = 0.5;  // both events at control step 30
  p.perturbation.event_max_time_s = 0.5;
  WalkEnv plain(c, &view), perturbed(p, &view);
  plain.reset_all();
  perturbed.reset_all();
  const double cadence0 = perturbed.episode_cadence(0);
  REQUIRE(plain.episode_cadence(0) == cadence0);  // the episode draws come first, unchanged
  const auto phase_of = [](const Eigen::MatrixXd& obs) {
    return std::atan2(obs(0, phasesync::actor_obs::kPhaseSin),
                      obs(0, phasesync::actor_obs::kPhaseCos)) /
           (2.0 * std::acos(-1.0));
  };
  for (int k = 1; k <= 40; ++k) {
    plain.step(feed_through(plain.actor_obs()));
    perturbed.step(feed_through(perturbed.actor_obs()));
    const double d = phasesync::wrap_signed_cycles(phase_of(perturbed.actor_obs()) -
                                                   phase_of(plain.actor_obs()));
    REQUIRE(perturbed.dones()[0] == 0);  // the jump is inside the tracking-termination grace
    if (k < 30) {
      REQUIRE(perturbed.actor_obs() == plain.actor_obs());
    } else if (k == 30) {
      // Jumped by exactly +-0.2 cycle on top of any difference the cadence step adds in one step.
      CHECK(std::fabs(std::fabs(d) - 0.2) < 0.01);
      CHECK(perturbed.actor_obs()(0, phasesync::actor_obs::kCadenceScale) !=
            plain.actor_obs()(0, phasesync::actor_obs::kCadenceScale));
    }
  }
}

TEST_CASE("Derating perturbation: capability drops for the drawn window and then returns",
          "[walk_env]") {
  const auto view = bank().view();
  WalkEnvConfig c = small_config(1, 1);
  c.sim.harness.enabled = true;
  c.sim.randomization = DomainRandomization{};
  c.perturbation.derating_probability = 1.0;
  c.perturbation.derating_min_scale = 0.6;
  c.perturbation.derating_max_scale = 0.6;
  c.perturbation.derating_min_duration_s = 0.25;  // 15 control steps
  c.perturbation.derating_max_duration_s = 0.25;
  c.perturbation.event_min_time_s = 0.5;  // starts at control step 30
  c.perturbation.event_max_time_s = 0.5;
  WalkEnv env(c, &view);
  env.reset_all();
  for (int k = 1; k <= 60; ++k) {
    env.step(feed_through(env.actor_obs()));
    REQUIRE(env.dones()[0] == 0);  // the harness holds it and the window is inside the grace
    const double expected = (k >= 30 && k < 45) ? 0.6 : 1.0;
    INFO("step " << k);
    CHECK(env.sim(0).torque_capability().minCoeff() == expected);
    CHECK(env.sim(0).torque_capability().maxCoeff() == expected);
  }
}

TEST_CASE("Perturbation ranges are validated at construction", "[walk_env]") {
  const auto view = bank().view();
  WalkEnvConfig c = small_config(1, 1);
  c.perturbation.derating_min_scale = 0.9;
  c.perturbation.derating_max_scale = 0.5;
  CHECK_THROWS_AS(WalkEnv(c, &view), std::invalid_argument);
  c = small_config(1, 1);
  c.perturbation.derating_max_scale = 1.5;
  CHECK_THROWS_AS(WalkEnv(c, &view), std::invalid_argument);
  c = small_config(1, 1);
  c.perturbation.phase_shift_min_cycles = 0.3;
  c.perturbation.phase_shift_max_cycles = 0.1;
  CHECK_THROWS_AS(WalkEnv(c, &view), std::invalid_argument);
  CHECK_THROWS_WITH(WalkEnv(c, &view), Catch::Contains("phase_shift_min_cycles"));
  CHECK(perturbation_config_error(c.perturbation) ==
        "perturbation: phase_shift_min_cycles exceeds phase_shift_max_cycles");
  CHECK(perturbation_config_error(PerturbationConfig{}).empty());
}
