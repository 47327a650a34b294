// WalkEnv: the batched training environment (docs/training.md). N independent ExoSim
// instances, each running the paper's closed loop (Section VI, the same one as rollout.hpp):
//
//   human clock (cadence of the episode) -> PhaseSynchronizer -> 70-D actor obs (sensors, with
//   the episode's DR bias/noise/delay) + 139-D critic obs (clean state) -> policy (outside) ->
//   Eq. 7 -> PD under the torque-speed envelope in Bullet (4 x 240 Hz per 60 Hz step).
//
// Episodes: 10 s at most (truncated), reference-state initialization (random start phase; the
// robot is put in the reference frame's state by initial_state_from_reference), early termination
// on falls and, optionally, on a large tracking error (DeepMimic). A finished environment resets
// itself inside step(); the observations returned are then those of the new episode (the rsl_rl /
// Isaac Lab convention), final_actor_obs()/final_critic_obs() keep those of the ending step, and
// `truncated` tells the trainer to bootstrap the time-out.
//
// Rewards (Section VI-F): five exponential tracking kernels against the synchronized reference
// frame plus six penalties; every weight and width is in RewardConfig and docs/training.md.
//
// Curricula (Section V): WFC (variant 0, cadence range growing from 10 % of [0.50, 1.60] around
// 1.0 to all of it) and ACC (variants 0-12 whose normalized amplitude distance from nominal is
// within a fraction growing 0.15 -> 1, cadence uniform in [0.75, 1.25]); progress in [0, 1] is
// set by the trainer.
//
// Determinism: every environment owns its simulator and its random streams, seeded from
// (config.seed, environment index); results do not depend on the number of threads.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "phasesync/motion_bank.hpp"
#include "phasesync/phase_synchronizer.hpp"
#include "phasesync_sim/physics/actuator.hpp"
#include "phasesync_sim/physics/exo_sim.hpp"

namespace phasesync_sim {

// Reward terms, in the order of WalkEnv::reward_terms columns.
enum class RewardTerm : int {
  BodyPosition = 0,
  BodyOrientation,
  BodyLinearVelocity,
  BodyAngularVelocity,
  JointTracking,
  ActionRate,
  Saturation,
  JointLimit,
  Contact,
  Torque,
  Power,
};
inline constexpr int kNumRewardTerms = 11;
const char* reward_term_name(RewardTerm term) noexcept;
const char* reward_term_name(int term) noexcept;

// Tracking terms are w * exp(-e / sigma^2) with e a mean squared error (so in [0, w], w at zero
// error); penalties are -w * p with p a normalized cost clipped to [0, 1].
struct RewardConfig {
  // Reference body position: e = mean over the six limb bodies of |(p_b - p_torso) -
  // (p*_b - p*_torso)|^2 plus (z_torso - z*_torso)^2, in m^2.
  double body_position_weight = 0.15;
  double body_position_sigma_m = 0.05;
  // Orientation: e = mean over the seven bodies of wrap(pitch_b - pitch*_b)^2, rad^2.
  double body_orientation_weight = 0.15;
  double body_orientation_sigma_rad = 0.2;
  // Linear velocity: e = mean over the seven bodies of |v_b - v*_b|^2 (world x, z), (m/s)^2.
  double body_linear_velocity_weight = 0.10;
  double body_linear_velocity_sigma_mps = 0.5;
  // Angular velocity: e = mean over the seven bodies of (w_b,y - w*_b,y)^2, (rad/s)^2.
  double body_angular_velocity_weight = 0.05;
  double body_angular_velocity_sigma_radps = 2.0;
  // Direct joint tracking: e = sum_j c_j (q_j - q*_j)^2 / sum_j c_j, hip and knee weighted more.
  double joint_tracking_weight = 0.35;
  double joint_tracking_sigma_rad = 0.15;
  double hip_weight = 1.0, knee_weight = 1.0, ankle_weight = 0.4;
  // Action rate: p = min(1, mean_j (a_t - a_{t-1})^2 / action_rate_scale).
  double action_rate_weight = 0.05;
  double action_rate_scale = 0.25;
  // Saturation: p = mean_j clip((|a_j| / bound - threshold) / (1 - threshold), 0, 1), with bound
  // the action clip (WalkEnvConfig::action_clip).
  double saturation_weight = 0.05;
  double saturation_threshold = 0.9;
  // Joint limits: p = mean_j clip((margin - distance to the nearer stop) / margin, 0, 1).
  double joint_limit_weight = 0.10;
  double joint_limit_margin_rad = 0.10;
  // Non-foot contact: p = 1 on a step where the torso, a thigh or a shank touched the ground
  // (the simulator then reports a fall, so the episode also terminates).
  double contact_weight = 1.0;
  // Torque: p = mean_j mean_substeps (tau_j / tau_stall,j)^2.
  double torque_weight = 0.02;
  // Power: p = min(1, mean_substeps sum_j max(0, tau_j qd_j) / power_scale_W) (positive
  // mechanical power only).
  double power_weight = 0.02;
  double power_scale_W = 100.0;
};

struct RewardTerms {
  std::array<double, kNumRewardTerms> value{};  // weighted, signed (penalties <= 0)
  double total() const noexcept;
};

// The reward of one control step: the state of `sim` after the step against the reference frame
// of the same instant, the action sent and the previous one.
RewardTerms evaluate_rewards(const RewardConfig& config, const ExoSim& sim,
                             const phasesync::ReferenceFrame<double>& reference,
                             const JointVector& action, const JointVector& previous_action,
                             double action_clip = kActionClip);

enum class Curriculum : int { Wfc = 0, Acc = 1 };
const char* curriculum_name(Curriculum c) noexcept;

struct CurriculumConfig {
  Curriculum kind = Curriculum::Wfc;
  // WFC: variant 0; cadence uniform in [1 - g (1 - min), 1 + g (max - 1)] with
  // g = initial + (1 - initial) * progress.
  int wfc_variant = 0;
  double wfc_cadence_min = 0.50, wfc_cadence_max = 1.60;
  double wfc_initial_fraction = 0.10;
  // ACC: variants 0..acc_num_variants-1 whose amplitude distance max(|s_h - 1| / 0.15,
  // |s_k - 1| / 0.20, |s_a - 1| / 0.10) is <= g, g = initial + (1 - initial) * progress; cadence
  // uniform in [acc_cadence_min, acc_cadence_max].
  int acc_num_variants = 13;
  double acc_initial_fraction = 0.15;
  double acc_cadence_min = 0.75, acc_cadence_max = 1.25;
  double hip_scale_half_range = 0.15, knee_scale_half_range = 0.20, ankle_scale_half_range = 0.10;
  // High-cadence oversampling (not in the paper; docs/training.md, "High-cadence oversampling").
  // With this probability an episode's cadence is drawn uniformly from
  // [max(lo, high_cadence_min), hi] instead of the whole current range [lo, hi]. 0 (the default)
  // is the paper's uniform draw and leaves the random streams of earlier runs unchanged.
  double high_cadence_probability = 0.0;
  double high_cadence_min = 1.30;
  // WFC amplitude mixing (not in the paper; docs/training.md, "WFC amplitude mixing"). With this
  // probability a WFC episode plays a variant drawn uniformly from IDs
  // 0..wfc_mix_num_variants-1 (the ACC training set by default, so IDs 13-16 stay held out)
  // instead of wfc_variant. 0 (the default) is the paper's nominal-only WFC and leaves the random
  // streams of earlier runs unchanged. Ignored by ACC.
  double wfc_mix_probability = 0.0;
  int wfc_mix_num_variants = 13;
};

struct TerminationConfig {
  bool on_fall = true;  // ExoSim's fall detection (torso height, pitch, non-foot contact)
  // DeepMimic-style early termination on tracking error (off when the threshold is <= 0).
  double max_body_position_error_m = 0.30;  // any limb body, relative to the torso
  double max_torso_height_error_m = 0.20;
};

// Mid-episode reference perturbations. Not in the paper's training description; added because the
// timing evaluations the same frozen policy must survive (docs/protocols.md) shift the delivered
// reference by up to 0.25 cycle at once (consistency's common shift, FC reset's jump) and step
// the cadence, while an unperturbed episode only ever shows a smooth reference
// (docs/training.md, "Reference perturbations"). Off by default, so the environment is the
// paper's; phasesync-train switches them on with --phase-shift-prob / --cadence-step-prob.
struct PerturbationConfig {
  // With this probability per episode, the human clock and the delivered cursor jump together
  // by +-U(min, max) cycles once, at a time uniform in [event_min_time_s, event_max_time_s].
  double phase_shift_probability = 0.0;
  double phase_shift_min_cycles = 0.05;
  double phase_shift_max_cycles = 0.25;
  // With this probability per episode, the cadence steps once to s (1 +- U(0, max_fraction)),
  // clipped to the curriculum's cadence range, at an independent time in the same window.
  double cadence_step_probability = 0.0;
  double cadence_step_max_fraction = 0.15;
  // With this probability per episode, every joint's torque capability (ExoSim::
  // set_torque_capability) drops to U(derating_min_scale, derating_max_scale) for
  // U(derating_min_duration_s, derating_max_duration_s), starting at an independent time in the
  // event window; the derating evaluation (docs/protocols.md) drops it to 0.5 for 4 s.
  double derating_probability = 0.0;
  double derating_min_scale = 0.5, derating_max_scale = 1.0;
  double derating_min_duration_s = 1.0, derating_max_duration_s = 4.0;
  double event_min_time_s = 1.0;
  double event_max_time_s = 6.0;
  // The tracking-error early termination is suspended this long after a phase jump, and during a
  // derating and this long after it: the jump itself moves the reference bodies by more than its
  // thresholds, a derated robot cannot track, and the point is to learn to catch up, not to end
  // the episode. Falls still end it.
  double tracking_grace_s = 1.5;
};

// Free mode with every randomization of Section VII-B on.
inline SimConfig training_sim_config() {
  SimConfig c;
  c.randomization.enable_all();
  return c;
}

// A prescribed start for every episode, in place of the curriculum's draw of cadence, variant and
// start phase (the perturbation draws still happen). It replays a phasesync-sim rollout's start
// (the Python environment's reset options, docs/python.md).
struct EpisodeStart {
  double start_phase_cycles = 0.0;
  double cadence_scale = 1.0;
  int variant = 0;
};

struct WalkEnvConfig {
  int num_envs = 64;
  int num_threads = 2;
  std::uint64_t seed = 1;
  // The index of this object's first environment among all of a data-parallel run's: environment
  // i is seeded as environment first_env_index + i, so that R processes of N environments step
  // exactly the environments of one process of R N (docs/scale-out.md).
  int first_env_index = 0;
  double episode_length_s = 10.0;
  // Synchronizer rule. Training default: FC with the human and delivered clocks aligned (same
  // start phase and cadence): the delivered reference is then exactly the human clock. HCA is
  // accepted too; RRC and FC-reset are rejected (they are evaluation rules only).
  phasesync::RateRule rule = phasesync::RateRule::FixedClock;
  SimConfig sim = training_sim_config();
  RewardConfig rewards{};
  CurriculumConfig curriculum{};
  TerminationConfig termination{};
  PerturbationConfig perturbation{};
  double action_scale_rad = phasesync::paper::kActionScaleRad;
  // Bound of the actor output before Eq. 7 (actuator.hpp, kActionClip). The trainer records it in
  // the exported policy's metadata; the first run used kLegacyActionClip until iteration 2,850.
  double action_clip = kActionClip;
  // Off (the default): the curriculum draws each episode's start. On: every episode starts here.
  bool use_fixed_start = false;
  EpisodeStart fixed_start{};
};

// Statistics of the episodes that ended since the last take_episode_stats().
struct EpisodeStats {
  long episodes = 0;
  long falls = 0;            // terminated by a fall
  long tracking_resets = 0;  // terminated by the tracking-error rule
  long timeouts = 0;         // reached episode_length_s
  double sum_length_steps = 0;
  double sum_return = 0;
  double mean_length_steps() const noexcept {
    return episodes ? sum_length_steps / double(episodes) : 0.0;
  }
  double mean_return() const noexcept { return episodes ? sum_return / double(episodes) : 0.0; }
  double fall_rate() const noexcept { return episodes ? double(falls) / double(episodes) : 0.0; }
};

class WalkEnv {
 public:
  // Builds the paper's 17-variant bank (build_paper_bank) unless one is given; a given bank must
  // outlive the environment. Throws std::invalid_argument for a bad configuration.
  explicit WalkEnv(const WalkEnvConfig& config,
                   const phasesync::MotionBankView<double>* bank = nullptr);
  ~WalkEnv();
  WalkEnv(const WalkEnv&) = delete;
  WalkEnv& operator=(const WalkEnv&) = delete;

  int num_envs() const noexcept;
  static constexpr int kActorObsDim = phasesync::paper::kActorObservationDim;
  static constexpr int kCriticObsDim = phasesync::paper::kCriticObservationDim;
  static constexpr int kActionDim = phasesync::paper::kNumActions;
  const WalkEnvConfig& config() const noexcept;

  // Starts a new episode in every environment and fills the observations.
  void reset_all();
  // One 60 Hz control step of every environment; actions are N x 6 (clipped to [-1, 1]).
  void step(const Eigen::MatrixXd& actions);

  // Outputs of the last reset_all()/step().
  const Eigen::MatrixXd& actor_obs() const noexcept;      // N x 70 (sensors: DR noise, delay)
  const Eigen::MatrixXd& critic_obs() const noexcept;     // N x 139 (clean)
  const Eigen::VectorXd& rewards() const noexcept;        // N
  const Eigen::MatrixXd& reward_terms() const noexcept;   // N x kNumRewardTerms
  const Eigen::VectorXi& dones() const noexcept;          // 1: the episode ended (and was reset)
  const Eigen::VectorXi& truncated() const noexcept;      // 1: ended by the time limit
  const Eigen::VectorXi& episode_steps() const noexcept;  // steps into the current episode
  // For the environments that ended in the last step (dones() == 1): the observations of the
  // ending step, built before the reset (what a trainer bootstraps a time-out from), and why it
  // ended (EndReason). Rows of the others are zero and their reason is None.
  enum class EndReason : int { None = 0, Fall = 1, Tracking = 2, TimeLimit = 3 };
  const Eigen::MatrixXd& final_actor_obs() const noexcept;   // N x 70
  const Eigen::MatrixXd& final_critic_obs() const noexcept;  // N x 139
  const Eigen::VectorXi& end_reasons() const noexcept;       // N, EndReason values

  // Curriculum progress in [0, 1] (clamped); takes effect at each environment's next reset.
  void set_curriculum_progress(double progress) noexcept;
  double curriculum_progress() const noexcept;
  // The sampling ranges at the current progress (for tests and logs).
  std::pair<double, double> cadence_range() const noexcept;
  std::vector<int> allowed_variants() const;
  // Cadence and variant of each environment's current episode.
  double episode_cadence(int env) const;
  int episode_variant(int env) const;

  EpisodeStats take_episode_stats() noexcept;
  const ExoSim& sim(int env) const;  // for tests

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Empty if `p` is usable, else which field is wrong and why. WalkEnv's constructor throws with it;
// callers that want to fail before any side effect (the trainer, before --fresh) call it first.
std::string perturbation_config_error(const PerturbationConfig& p);
// The same for a curriculum: empty when valid, else the field and the reason.
std::string curriculum_config_error(const CurriculumConfig& c);

// Normalized amplitude distance of a variant from nominal (the ACC curriculum's measure).
double amplitude_distance(const phasesync::AmplitudeScales<double>& s,
                          const CurriculumConfig& config) noexcept;

}  // namespace phasesync_sim
