// The analysis of the derating study (docs/protocols.md, "Actuator derating"): each trial's
// windows before, during and after the torque drop and the time the hip tracking takes to recover,
// kept in the trial record's study values under the trials.csv columns derating_*.
#pragma once

#include <vector>

#include "phasesync_sim/rollout/rollout.hpp"
#include "phasesync_sim/trials/trial.hpp"

namespace phasesync_sim {

// Derating analysis of one rollout.
struct DeratingResult {
  WindowMetrics before, during, after;
  double pre_level_deg = 0.0;     // hip RMSE to ref over `before`
  double threshold_deg = 0.0;     // max(1.10 * pre_level, pre_level + 1 deg)
  double recovery_time_s = -1.0;  // -1: not recovered before the end
  bool walking_continues = false;
};

// Derating analysis of a recorded rollout (exposed for tests).
DeratingResult analyse_derating(const std::vector<RolloutSample>& samples,
                                const RolloutConfig& config, bool completed);

// The study's trials.csv columns (study_columns()), and a result into and out of a record's values.
std::vector<StudyColumn> derating_columns();
void store_derating(const DeratingResult& result, StudyValues& values);
DeratingResult derating_of(const TrialRecord& record);

}  // namespace phasesync_sim
