// The analysis of the faults study (docs/faults/): each trial's windows before, during and after
// its fault, the reference jumps, the largest |delta|, the time the human clock takes to recover
// and the Result codes the loop saw, kept in the trial record's study values under the
// trials.csv columns fault_*.
#pragma once

#include <vector>

#include "phasesync_sim/rollout/rollout.hpp"
#include "phasesync_sim/trials/trial.hpp"

namespace phasesync_sim {

// A window's figures: the human-clock error of the delivered reference |wrap(phi_d - phi_h)| and
// the hip RMSE to the reference.
struct FaultWindow {
  double clock_mae_deg = 0.0;
  double hip_rmse_to_ref_deg = 0.0;
};

struct FaultTrialResult {
  double kind = -1, level = 0, magnitude = 0, duration_s = 0, onset_s = 0, target = 0;
  FaultWindow before, during, after;
  double reference_jumps = 0;    // steps where phi_d moved > kJumpCycles off its advance
  double max_jump_cycles = 0;    // the largest such departure
  double max_abs_delta = 0;      // from the onset of the fault to the end
  double held_steps = 0;         // steps with held targets (rejected or missed)
  double result_mask = 0;        // bit (code + 9) for every Result code seen
  double recovery_time_s = -1;   // -1: not recovered before the end (or fell)
  double walking_continues = 0;  // 1: no fall
};

// A delivered-phase step further than this from its nominal advance is a reference jump (about
// 18 deg; a held step, a step at the HCA bound or at 2x dt stays far below it).
inline constexpr double kJumpCycles = 0.05;
// The human clock has recovered when the trailing 1-s clock MAE is within this.
inline constexpr double kRecoveredDeg = 5.0;

FaultTrialResult analyse_fault_trial(const std::vector<RolloutSample>& samples,
                                     const RolloutConfig& config, bool completed);

std::vector<StudyColumn> fault_columns();
void store_fault_result(const FaultTrialResult& result, StudyValues& values);
FaultTrialResult fault_result_of(const TrialRecord& record);

}  // namespace phasesync_sim
