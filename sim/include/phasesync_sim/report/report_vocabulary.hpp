// The vocabulary of a study's outputs: the run and rule records and the helpers that every output
// (trials files, summary.json, table.md, figures) shares. The concern files (trial_records,
// summary, tables, figures) and the study files depend on this header and on nothing of each
// other's (docs/architecture.md, "sim/").
#pragma once

#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "phasesync_sim/trials/trial.hpp"

namespace phasesync_sim {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Key/value configuration of a run (describe_options()), kept in trials files and summary.json.
using ConfigList = std::vector<std::pair<std::string, std::string>>;

struct RunInfo {
  std::string study = "consistency";  // registry name (sim/src/studies/)
  ConfigList config;                  // describe_options()
  std::string version;
  int threads = 1;
  double wall_time_s = 0.0;  // merged: the sum over the shards
  long total_trials = 0;     // of the whole (unsharded) evaluation
  int shard_index = 1;       // of this file; 1/1 for an unsharded run
  int shard_count = 1;
  int shards_merged = 1;  // reports: how many trial files went into them
};

// The value of `key` in info.config, or "" when absent.
std::string config_value(const RunInfo& info, const std::string& key);

// Summary of one rule over a set of trials: counts, and means over the completed trials.
struct RuleSummary {
  std::string rule;
  long trials = 0, completed = 0, falls = 0, policy_failures = 0;
  double phase_mae_deg = 0, steady_phase_mae_deg = 0, hip_rmse_to_human_deg = 0;
  double hip_rmse_to_ref_deg = 0, ref0to2s_hip_rmse_deg = 0;
  double knee_rmse_to_ref_deg = 0, ankle_rmse_to_ref_deg = 0;
  double hip_correlation = 0, knee_correlation = 0, ankle_correlation = 0;
  double hip_amplitude_ratio = 0;
  double final_lag_cycles = 0, final_lag_abs_cycles = 0;
  // Human sensing runs only (NaN otherwise).
  double human_estimate_mae_deg = kNaN;
  double human_estimate_valid_fraction = kNaN;
  double reconstructed_hip_rmse_deg = kNaN;
  long onset_jumps = 0, backward_jumps = 0;
  long trials_with_onset_jumps = 0, trials_with_backward_jumps = 0;
};
RuleSummary summarize(const std::string& rule, const std::vector<const TrialRecord*>& trials);

// --- Selecting and averaging trials --------------------------------------------------------------
using TrialPredicate = std::function<bool(const TrialRecord&)>;
using TrialValue = std::function<double(const TrialRecord&)>;

// Rule labels in the order they first appear in the records.
std::vector<std::string> rules_in_order(const std::vector<TrialRecord>& records);
std::vector<const TrialRecord*> select(const std::vector<TrialRecord>& records,
                                       const TrialPredicate& keep);
std::vector<const TrialRecord*> all_of(const std::vector<TrialRecord>& records);
// Mean of the finite values of f (over the completed trials only unless completed_only is false);
// NaN when there is none.
double mean_of(const std::vector<const TrialRecord*>& trials, const TrialValue& f,
               bool completed_only = true);
// The summary of every rule over its non-sham trials (shams = false; every rule, even one without
// such trials) or over its shams (shams = true; rules without shams left out), in the order of
// rules_in_order().
std::vector<RuleSummary> rule_summaries(const std::vector<TrialRecord>& records, bool shams);
const RuleSummary* find_rule(const std::vector<RuleSummary>& summaries, const std::string& rule);

// Paired comparison of rule a against rule b on the same non-sham conditions: how many pairs a
// improves (a lower value than b).
struct Paired {
  long pairs = 0, phase_improved = 0, human_hip_improved = 0, both_improved = 0, ref02_improved = 0;
};
Paired paired(const std::vector<TrialRecord>& records, const std::string& a, const std::string& b);

// 100 (from - to) / from; NaN when undefined.
double reduction_pct(double from, double to);
// Gait-cycle frequency in Hz of a cadence scale (the paper's 62 frames at 60 Hz per cycle).
double cycle_hz(double cadence);

// --- Text
// ----------------------------------------------------------------------------------------- Fixed
// decimals for tables; `missing` for NaN or Inf.
std::string fixed(double v, int decimals, const char* missing = "—");
// The fields of one CSV line (no quoting; a trailing \r is dropped).
std::vector<std::string> split_csv(const std::string& line);
// Fixed decimals with a sign ("%+.*f").
std::string signed_fixed(double v, int decimals);
// Round-trip text of a double (trials files).
std::string g17(double v);
// "FC cont." for the fixed clock in the reacquisition study (Table V), else the label itself.
std::string rule_title(const std::string& rule, bool reacquisition_labels);
// "<variant>: hip/knee/ankle scales" of a paper amplitude variant.
std::string scales_label(int variant);

}  // namespace phasesync_sim
