// The trials of the paper's evaluations (Sections VII-VIII, Tables III-V, Figs. 6-9): one trial's
// specification and record, its seed and the selection of a run's trials (docs/protocols.md fixes
// every parameter and metric). The studies that make the trial lists are in sim/src/studies/
// (study.hpp); the thread pool that runs them is trial_pool.hpp.
//
// Trials are numbered 0..N-1 in a fixed order (condition-major: all rules of condition 0 first),
// and each trial's seed derives from (seed, index) only, so the same seed gives the same numbers
// for any thread count or sharding. --shard K/N keeps the trials with index % N == K - 1.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "phasesync/motion_bank.hpp"
#include "phasesync_sim/control/policy.hpp"
#include "phasesync_sim/rollout/rollout.hpp"
#include "phasesync_sim/trials/evaluation_options.hpp"

namespace phasesync_sim {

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

// A per-trial figure that a study's own analysis (TrialStudy::analyse_trial) adds to a record.
// Every trials.csv carries the columns of every study, so all trials files share one layout and
// read back into any study; a trial its study did not analyse holds `unset` there.
struct StudyColumn {
  enum class Kind { Count, Real, Flag };
  std::string name;
  Kind kind = Kind::Real;
  double unset = 0.0;
};
// The columns of the built-in studies, in trials.csv order (sim/src/studies/registry.cpp).
const std::vector<StudyColumn>& study_columns();

// A study's per-trial figures by column name (counts and flags as exact doubles).
using StudyValues = std::map<std::string, double>;

struct TrialRecord {
  TrialSpec spec;
  RolloutMetrics metrics;
  StudyValues study_values;  // the study's own analysis (TrialStudy::analyse_trial), if any
  // |wrap(observer - human)| in degrees at every control step from the onset on (60 Hz grid, time
  // since onset k / 60 s); NaN where the observer has no estimate or after a fall.
  std::vector<float> phase_error_curve_deg;
};

std::uint64_t trial_seed(std::uint64_t seed, long index) noexcept;

// Applies --trials-limit, then --shard.
std::vector<TrialSpec> select_trials(std::vector<TrialSpec> trials,
                                     const EvaluationOptions& options);

// A study's own analysis of one finished rollout: its spec, its samples and whether it completed,
// into the record's study values.
using TrialAnalysis = std::function<void(const TrialSpec&, const std::vector<RolloutSample>&,
                                         bool completed, StudyValues&)>;

// The record of a finished rollout of `spec`, with `analyse` applied when given; its samples go to
// samples_out when given.
TrialRecord record_trial(const TrialSpec& spec, RolloutResult&& result,
                         std::vector<RolloutSample>* samples_out = nullptr,
                         const TrialAnalysis& analyse = {});

// Runs one trial in the calling thread (no CSV).
TrialRecord run_trial(const TrialSpec& spec, const phasesync::MotionBankView<double>& bank,
                      Policy& policy, std::vector<RolloutSample>* samples_out = nullptr,
                      const TrialAnalysis& analyse = {});

}  // namespace phasesync_sim
