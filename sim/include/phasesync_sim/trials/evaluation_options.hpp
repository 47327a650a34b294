// The options every trial study shares (--policy, --rules, gains, --seed, --threads, --shard,
// the human-phase source, ...), and the loading of the human-sensing models they name.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "phasesync/motion_bank.hpp"
#include "phasesync_sim/control/policy.hpp"
#include "phasesync_sim/human/human_sensing.hpp"
#include "phasesync_sim/human/real_human.hpp"
#include "phasesync_sim/physics/engine.hpp"

namespace phasesync_sim {

struct GainOverrides {
  std::optional<double> kh, kr, krrc, bound;
};

// The lockstep batch of a worker when --batch is not given (docs/decisions.md, measured).
inline constexpr int kDefaultBatch = 8;

// The options every trial study shares (sim/src/studies/trial_study.cpp declares them on the
// command line); a study's own options are members of its study object
// (sim/src/studies/<name>.cpp).
struct EvaluationOptions {
  std::string policy = "feed-through";  // resolved (resolve_policy_spec) before a run
  std::string rules;                    // empty: the study's default_rules()
  GainOverrides gains;
  bool harness = false;
  Engine engine = Engine::Bullet;  // the physics of every rollout (docs/engines.md)
  // The contact a sweep varies (docs/engines.md, "Contact parameters"): the pad-ground friction
  // in either engine, MuJoCo's solref/solimp with --engine mujoco only. Unset: the defaults.
  std::optional<double> ground_friction;
  std::optional<MujocoContact> mujoco_contact;
  std::uint64_t seed = 0;
  int threads = 2;
  // Rollouts each worker steps in lockstep (batched_rollouts.hpp): time only, never the numbers.
  int batch = kDefaultBatch;
  // The recurrent actor's arithmetic (policy.hpp): float, whose tables stay within the tolerance
  // of docs/decisions.md ("The simulator's actor in float") and which runs the batched actor about
  // 1.35x faster than double on this SSE2 build; summaries record it.
  ActorPrecision actor_precision = ActorPrecision::Float;
  int shard_index = 1;               // K of --shard K/N (1-based)
  int shard_count = 1;               // N
  long trials_limit = -1;            // keep the first L trials of the list (before sharding)
  std::optional<double> duration_s;  // overrides the evaluation window length
  bool write_csv = true;             // per-rollout CSVs (figure trials are always written)
  bool quiet = false;
  std::string out_dir = "phasesync-sim-out";
  bool overwrite = false;  // replace an earlier run in out_dir (output_directory.hpp)
  // End to end (human_sensing.hpp): the rule under test gets phi_h from IMU -> reconstruction ->
  // estimator (human_sensing.hpp) instead of the true clock. `reconstructor` is the weights file;
  // the models are loaded once by load_sensing_models() before the trial list is made.
  bool sensed_human = false;
  std::string reconstructor;  // empty: default_reconstructor_path()
  HumanSensingModels human_sensing_models;
  // A real human clock (real_human.hpp): recordings replayed through the chain
  // (`reconstructor`, default the real-data model), the offset calibrated on the other
  // recordings next to the first (or given), the rollout starting `real_human_start_s` into the
  // recording. Loaded by load_sensing_models().
  std::vector<std::string> real_human;
  std::optional<double> real_human_offset_cycles;
  double real_human_start_s = 15.0;
  std::vector<std::shared_ptr<const RealHumanReplay>> real_human_replays;
};

// Loads options.human_sensing_models when options.sensed_human, and options.real_human_replays
// when options.real_human is set (throws std::runtime_error with the loader's message naming the
// file).
void load_sensing_models(EvaluationOptions& options, const phasesync::MotionBankView<double>& bank);

}  // namespace phasesync_sim
