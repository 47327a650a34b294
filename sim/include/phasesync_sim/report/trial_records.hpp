// The machine-readable record of a run (docs/summary-schema.md, "trials.csv"): trials.csv (a
// "# key=value" preamble with the RunInfo, then one row per trial with every metric) and
// curves.csv (one row per trial: index, rule, sham, then the Fig. 9 phase-error curve); and the
// merge of shard directories into one record.
#pragma once

#include <string>
#include <vector>

#include "phasesync_sim/report/report_vocabulary.hpp"

namespace phasesync_sim {

// Writes dir/trials.csv and dir/curves.csv (dir is created if missing).
void write_trials_files(const std::string& dir, const RunInfo& info,
                        const std::vector<TrialRecord>& records);
// Reads what write_trials_files wrote; throws std::runtime_error with file and line on errors.
void read_trials_files(const std::string& dir, RunInfo& info, std::vector<TrialRecord>& records);

// Merges shard directories of one study: checks that they share the configuration, that no trial
// appears twice and that together they cover all trials; returns records sorted by index.
// Throws std::runtime_error otherwise.
std::vector<TrialRecord> merge_shards(const std::vector<std::string>& dirs, RunInfo& merged);

}  // namespace phasesync_sim
