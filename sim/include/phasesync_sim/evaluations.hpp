// The paper's evaluations (Sections VII-VIII, Tables III-V, Figs. 6-9) as lists of rollouts, and a
// thread pool that runs them (docs/protocols.md fixes every parameter and metric).
//
//  - grid:          17 variants x 7 cadences x 3 starting frames, 10 s, RRC with b = 0.10, the
//                   first second left out of the statistics (Table III, Figs. 6-8);
//  - consistency:   FC, RRC, HCA x 40 conditions (10 starts x common shift +-0.15 x cadence step
//                   1.0 -> 0.9/1.1 at onset), 2 s warm-up + 20 s (Table IV, Fig. 9);
//  - reacquisition: FC continuation, FC reset, HCA x (80 conditions: 10 starts x human offset
//                   +-0.15/+-0.25 x cadence 0.9/1.1, plus 20 zero-offset shams), 2 s + 20 s
//                   (Table V, Fig. 9);
//  - derating:      a temporary drop of torque capability mid-walk (HCA by default);
//  - rollout:       one configurable rollout.
//
// Trials are numbered 0..N-1 in a fixed order (condition-major: all rules of condition 0 first),
// and each trial's seed derives from (seed, index) only, so the same seed gives the same numbers
// for any thread count or sharding. --shard K/N keeps the trials with index % N == K - 1.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "phasesync/motion_bank.hpp"
#include "phasesync_sim/policy.hpp"
#include "phasesync_sim/rollout.hpp"

namespace phasesync_sim {

enum class Evaluation { Grid, Consistency, Reacquisition, Derating, Rollout };
const char* evaluation_name(Evaluation kind) noexcept;
bool parse_evaluation(const std::string& name, Evaluation& kind) noexcept;

// A rate rule under test: its table label ("FC", "FC-reset", "RRC", "HCA") and the library rule.
struct RuleSpec {
  std::string label;
  phasesync::RateRule rule = phasesync::RateRule::HumanClockAnchored;
};
// Parses a comma-separated list of labels (case-insensitive; "FC-cont" = "FC"); throws
// std::invalid_argument on an unknown label or an empty list.
std::vector<RuleSpec> parse_rules(const std::string& list);
// The protocol's rules: grid RRC; consistency FC,RRC,HCA; reacquisition FC,FC-reset,HCA;
// derating and rollout HCA.
std::vector<RuleSpec> default_rules(Evaluation kind);

struct GainOverrides {
  std::optional<double> kh, kr, krrc, bound;
};

struct DeratingOptions {
  double scale = 0.5;    // torque capability during the drop
  double start_s = 8.0;  // from t = 0 (the warm-up starts at 0, the onset is at 2 s)
  double end_s = 12.0;
  std::string joints = "all";  // "all", or a comma list of hip, knee, ankle or joint names
  int starts = 5;              // start phases k / starts, k = 0..starts-1
  double cadence = 1.0;
};

struct SingleRolloutOptions {
  int variant = 0;
  double cadence = 1.0;
  std::optional<double> cadence_step_to;  // cadence after the onset (default: unchanged)
  double start_phase_cycles = 0.0;
  double human_offset_cycles = 0.0;  // reacquisition-style offset at onset
  double common_shift_cycles = 0.0;  // consistency-style common shift at onset
  double warmup_s = 2.0;
  double duration_s = 20.0;
};

struct EvaluationOptions {
  Evaluation kind = Evaluation::Consistency;
  std::string policy = "feed-through";  // resolved (resolve_policy_spec) before a run
  std::string rules;                    // empty: default_rules(kind)
  GainOverrides gains;
  bool harness = false;
  std::uint64_t seed = 0;
  int threads = 2;
  int shard_index = 1;               // K of --shard K/N (1-based)
  int shard_count = 1;               // N
  long trials_limit = -1;            // keep the first L trials of the list (before sharding)
  std::optional<double> duration_s;  // overrides the evaluation window length
  bool write_csv = true;             // per-rollout CSVs (figure trials are always written)
  bool quiet = false;
  std::string out_dir = "phasesync-sim-out";
  DeratingOptions derating;
  SingleRolloutOptions rollout;
  // End to end (issue 5): the rule under test gets phi_h from IMU -> reconstruction -> estimator
  // (human_sensing.hpp) instead of the true clock. `reconstructor` is the weights file; the
  // models are loaded once by load_sensing_models() before make_trials().
  bool sensed_human = false;
  std::string reconstructor;  // empty: default_reconstructor_path()
  HumanSensingModels human_sensing_models;
};

// Loads options.human_sensing_models when options.sensed_human (throws std::runtime_error with
// the loader's message naming the file).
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

// The whole trial list of an evaluation (before --trials-limit and --shard). Throws
// std::invalid_argument for bad options.
std::vector<TrialSpec> make_trials(const EvaluationOptions& options);
// Applies --trials-limit, then --shard.
std::vector<TrialSpec> select_trials(std::vector<TrialSpec> trials,
                                     const EvaluationOptions& options);
// Number of trials of the full evaluation after --trials-limit (what the shards together cover).
long total_trials(const EvaluationOptions& options);

// Called from the main thread about every 0.2 s and once at the end: (done, total, elapsed s).
using ProgressFn = std::function<void(long, long, double)>;

// Runs the trials on `options.threads` std::thread workers (each with its own policy from the
// factory) pulling indices from an atomic counter; writes rollouts/<name>.csv into out_dir when
// options.write_csv or spec.figure. Returns records in the order of `trials`. Rethrows the first
// worker exception.
std::vector<TrialRecord> run_trials(const std::vector<TrialSpec>& trials,
                                    const phasesync::MotionBankView<double>& bank,
                                    const PolicyFactory& factory, const EvaluationOptions& options,
                                    const ProgressFn& progress = {});

// Runs one trial in the calling thread (no CSV).
TrialRecord run_trial(const TrialSpec& spec, const phasesync::MotionBankView<double>& bank,
                      Policy& policy, std::vector<RolloutSample>* samples_out = nullptr);

// Derating analysis of a recorded rollout (exposed for tests).
DeratingResult analyse_derating(const std::vector<RolloutSample>& samples,
                                const RolloutConfig& config, bool completed);

// The run configuration as key/value pairs (kept in trials files and summary.json).
std::vector<std::pair<std::string, std::string>> describe_options(const EvaluationOptions& options);

}  // namespace phasesync_sim
