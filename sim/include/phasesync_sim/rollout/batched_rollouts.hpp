// Lockstep batches of rollouts (docs/decisions.md, "Lockstep batch size"): one worker thread steps
// up to `capacity` rollouts together, one control step at a time: every rollout's begin_step()
// (synchronizer + observation), then one batched actor step over all their observations
// (BatchPolicy::act, matrix-matrix products), then every rollout's finish_step() (Eq. 7, physics,
// metrics). A rollout that ends leaves the batch, its result goes to the caller, and the next trial
// takes its slot.
//
// A rollout's numbers depend on its own configuration only, bit for bit: the physics, the
// synchronizer and the metrics of a rollout never see another, and the batched actor's columns are
// independent (batch_policy.hpp). So the batch size, the number of worker threads and the order in
// which trials arrive change nothing but the time (sim/tests/test_batched_rollouts.cpp).
#pragma once

#include <cstddef>
#include <functional>

#include "phasesync/motion_bank.hpp"
#include "phasesync_sim/control/batch_policy.hpp"
#include "phasesync_sim/rollout/rollout.hpp"

namespace phasesync_sim {

// Where the trials come from: sets `id` and returns the configuration of the next trial (which must
// stay valid until its result is handed back), or null when there are no more.
using NextRollout = std::function<const RolloutConfig*(std::size_t& id)>;
// Where the results go: the trial's id and its result, in the order the rollouts finish.
using RolloutDone = std::function<void(std::size_t id, RolloutResult&& result)>;

// Runs every trial `next` gives, up to policy.capacity() at a time, in the calling thread.
void run_batched_rollouts(const phasesync::MotionBankView<double>& bank, BatchPolicy& policy,
                          const NextRollout& next, const RolloutDone& done);

}  // namespace phasesync_sim
