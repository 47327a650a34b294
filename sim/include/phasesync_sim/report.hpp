// Outputs of an evaluation run (docs/summary-schema.md): the machine-readable trials file of a
// shard (trials.csv + curves.csv), merging shards, and the reports written from the trial records:
// summary.json, table.md (laid out like the paper's tables) and the SVG figures.
#pragma once

#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "phasesync/motion_bank.hpp"
#include "phasesync_sim/evaluations.hpp"

namespace phasesync_sim {

struct RunInfo {
  Evaluation kind = Evaluation::Consistency;
  std::vector<std::pair<std::string, std::string>> config;  // describe_options()
  std::string version;
  int threads = 1;
  double wall_time_s = 0.0;  // merged: the sum over the shards
  long total_trials = 0;     // of the whole (unsharded) evaluation
  int shard_index = 1;       // of this file; 1/1 for an unsharded run
  int shard_count = 1;
  int shards_merged = 1;  // reports: how many trial files went into them
};

// Writes dir/trials.csv (a "# key=value" preamble, then one row per trial with every metric) and
// dir/curves.csv (one row per trial: index, rule, sham, then the Fig. 9 phase-error curve).
void write_trials_files(const std::string& dir, const RunInfo& info,
                        const std::vector<TrialRecord>& records);
// Reads what write_trials_files wrote; throws std::runtime_error with file and line on errors.
void read_trials_files(const std::string& dir, RunInfo& info, std::vector<TrialRecord>& records);

// Merges shard directories of one evaluation: checks that they share the configuration, that no
// trial appears twice and that together they cover all trials; returns records sorted by index.
// Throws std::runtime_error otherwise.
std::vector<TrialRecord> merge_shards(const std::vector<std::string>& dirs, RunInfo& merged);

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
  double human_estimate_mae_deg = std::numeric_limits<double>::quiet_NaN();
  double human_estimate_valid_fraction = std::numeric_limits<double>::quiet_NaN();
  double reconstructed_hip_rmse_deg = std::numeric_limits<double>::quiet_NaN();
  long onset_jumps = 0, backward_jumps = 0;
  long trials_with_onset_jumps = 0, trials_with_backward_jumps = 0;
};
RuleSummary summarize(const std::string& rule, const std::vector<const TrialRecord*>& trials);

// Writes summary.json, table.md and the figures of the evaluation into out_dir. Time series for
// Figs. 7/8 are read from <dir>/rollouts/<name>.csv for the first of `series_dirs` that has them
// (figures whose series are missing are skipped with a note in table.md).
void write_reports(const std::string& out_dir, const RunInfo& info,
                   const std::vector<TrialRecord>& records,
                   const phasesync::MotionBankView<double>& bank,
                   const std::vector<std::string>& series_dirs);

// Fig. 9 with one panel per given evaluation (consistency and/or reacquisition records).
void write_fig9(const std::string& path,
                const std::vector<std::pair<std::string, const std::vector<TrialRecord>*>>& panels);

// The JSON text of summary.json (exposed for tests).
std::string summary_json(const RunInfo& info, const std::vector<TrialRecord>& records);

}  // namespace phasesync_sim
