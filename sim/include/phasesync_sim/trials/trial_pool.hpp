// The thread pool that runs a study's trials: std::thread workers, each stepping lockstep batches
// of rollouts (batched_rollouts.hpp), pulling trial indices from one atomic counter.
#pragma once

#include <functional>
#include <vector>

#include "phasesync/motion_bank.hpp"
#include "phasesync_sim/control/policy.hpp"
#include "phasesync_sim/trials/evaluation_options.hpp"
#include "phasesync_sim/trials/trial.hpp"

namespace phasesync_sim {

// Called from the main thread about every 0.2 s and once at the end: (done, total, elapsed s).
using ProgressFn = std::function<void(long, long, double)>;

// Runs the trials on `options.threads` std::thread workers (each with its own policy from the
// factory, in lockstep batches of `options.batch` rollouts) pulling indices from an atomic counter;
// writes rollouts/<name>.csv into out_dir when options.write_csv or spec.figure. Returns records in
// the order of `trials`, each with `analyse` applied when given. Rethrows the first worker
// exception.
std::vector<TrialRecord> run_trials(const std::vector<TrialSpec>& trials,
                                    const phasesync::MotionBankView<double>& bank,
                                    const PolicyFactory& factory, const EvaluationOptions& options,
                                    const ProgressFn& progress = {},
                                    const TrialAnalysis& analyse = {});

}  // namespace phasesync_sim
