// The trials of the paper's evaluations (Sections VII-VIII, Tables III-V, Figs. 6-9) and a thread
// pool that runs them (docs/protocols.md fixes every parameter and metric). The studies that make
// the trial lists are in sim/src/studies/ (study.hpp).
//
// Trials are numbered 0..N-1 in a fixed order (condition-major: all rules of condition 0 first),
// and each trial's seed derives from (seed, index) only, so the same seed gives the same numbers
// for any thread count or sharding. --shard K/N keeps the trials with index % N == K - 1.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "phasesync/motion_bank.hpp"
#include "phasesync_sim/control/policy.hpp"
#include "phasesync_sim/rollout/rollout.hpp"

namespace phasesync_sim {

// A rate rule under test: its table label ("FC", "FC-reset", "RRC", "HCA") and the library rule.
struct RuleSpec {
  std::string label;
  phasesync::RateRule rule = phasesync::RateRule::HumanClockAnchored;
};
// Parses a comma-separated list of labels (case-insensitive; "FC-cont" = "FC"); throws
// std::invalid_argument on an unknown label or an empty list.
std::vector<RuleSpec> parse_rules(const std::string& list);
// The items of a comma-separated list, trimmed of blanks; empty items are dropped.
std::vector<std::string> split_list(const std::string& list);
std::string lowercase(std::string text);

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
  // End to end (issue 5): the rule under test gets phi_h from IMU -> reconstruction -> estimator
  // (human_sensing.hpp) instead of the true clock. `reconstructor` is the weights file; the
  // models are loaded once by load_sensing_models() before the trial list is made.
  bool sensed_human = false;
  std::string reconstructor;  // empty: default_reconstructor_path()
  HumanSensingModels human_sensing_models;
  // A real human clock (issue 13, real_human.hpp): recordings replayed through the chain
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

// One rollout of an evaluation and the condition it belongs to.
struct TrialSpec {
  long index = 0;
  long condition = 0;  // trials of different rules on the same condition share it (pairing)
  std::string name;    // file stem of its CSV
  std::string rule;    // RuleSpec label
  bool sham = false;
  bool figure = false;  // its time series feeds a figure (Fig. 7/8): CSV always written
  int variant = 0;
  double cadence = 1.0;        // during the warm-up (grid: the whole run)
  double cadence_after = 1.0;  // after the onset
  int start_frame = -1;        // grid: starting frame (of 62); -1 elsewhere
  double start_phase = 0.0;    // cycles, at t = 0
  double common_shift = 0.0;
  double human_offset = 0.0;
  std::uint64_t seed = 0;
  RolloutConfig config;  // not persisted in trials files
};

// Derating analysis of one rollout (docs/protocols.md, "Actuator derating").
struct DeratingResult {
  WindowMetrics before, during, after;
  double pre_level_deg = 0.0;     // hip RMSE to ref over `before`
  double threshold_deg = 0.0;     // max(1.10 * pre_level, pre_level + 1 deg)
  double recovery_time_s = -1.0;  // -1: not recovered before the end
  bool walking_continues = false;
};

struct TrialRecord {
  TrialSpec spec;
  RolloutMetrics metrics;
  DeratingResult derating;  // derating evaluation only
  // |wrap(observer - human)| in degrees at every control step from the onset on (60 Hz grid, time
  // since onset k / 60 s); NaN where the observer has no estimate or after a fall.
  std::vector<float> phase_error_curve_deg;
};

std::uint64_t trial_seed(std::uint64_t seed, long index) noexcept;

// Applies --trials-limit, then --shard.
std::vector<TrialSpec> select_trials(std::vector<TrialSpec> trials,
                                     const EvaluationOptions& options);

// Called from the main thread about every 0.2 s and once at the end: (done, total, elapsed s).
using ProgressFn = std::function<void(long, long, double)>;

// Runs the trials on `options.threads` std::thread workers (each with its own policy from the
// factory, in lockstep batches of `options.batch` rollouts) pulling indices from an atomic counter;
// writes rollouts/<name>.csv into out_dir when options.write_csv or spec.figure. Returns records in
// the order of `trials`. Rethrows the first worker exception.
std::vector<TrialRecord> run_trials(const std::vector<TrialSpec>& trials,
                                    const phasesync::MotionBankView<double>& bank,
                                    const PolicyFactory& factory, const EvaluationOptions& options,
                                    const ProgressFn& progress = {});

// The record of a finished rollout of `spec`; its samples go to samples_out when given.
TrialRecord record_trial(const TrialSpec& spec, RolloutResult&& result,
                         std::vector<RolloutSample>* samples_out = nullptr);

// Runs one trial in the calling thread (no CSV).
TrialRecord run_trial(const TrialSpec& spec, const phasesync::MotionBankView<double>& bank,
                      Policy& policy, std::vector<RolloutSample>* samples_out = nullptr);

// Derating analysis of a recorded rollout (exposed for tests).
DeratingResult analyse_derating(const std::vector<RolloutSample>& samples,
                                const RolloutConfig& config, bool completed);

}  // namespace phasesync_sim
