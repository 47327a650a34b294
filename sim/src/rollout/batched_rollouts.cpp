#include "phasesync_sim/rollout/batched_rollouts.hpp"

#include <memory>
#include <utility>
#include <vector>

namespace phasesync_sim {

namespace {

// One rollout in the batch: its stepper, the caller's trial id and its policy slot.
struct InFlight {
  Rollout rollout;
  std::size_t id;
  int slot;
};

class LockstepBatch {
 public:
  LockstepBatch(const phasesync::MotionBankView<double>& bank, BatchPolicy& policy)
      : bank_(bank),
        policy_(policy),
        obs_(phasesync::paper::kActorObservationDim, policy.capacity()),
        actions_(phasesync::kNumJoints, policy.capacity()),
        slots_(std::size_t(policy.capacity())),
        column_(std::size_t(policy.capacity())),
        ok_(new bool[std::size_t(policy.capacity())]) {
    for (int k = policy.capacity() - 1; k >= 0; --k) free_slots_.push_back(k);
  }

  // Takes trials from `next` while there is a free slot.
  void fill(const NextRollout& next) {
    std::size_t id = 0;
    while (!free_slots_.empty()) {
      const RolloutConfig* config = next(id);
      if (config == nullptr) return;
      const int slot = free_slots_.back();
      free_slots_.pop_back();
      policy_.reset(slot);
      running_.push_back({Rollout(bank_, *config, policy_.action_clip()), id, slot});
    }
  }

  bool empty() const noexcept { return running_.empty(); }

  // One control step of every rollout in the batch.
  void step() {
    int count = 0;
    for (std::size_t r = 0; r < running_.size(); ++r) {
      column_[r] = -1;
      if (!running_[r].rollout.begin_step()) continue;
      obs_.col(count) = running_[r].rollout.observation();
      slots_[std::size_t(count)] = running_[r].slot;
      column_[r] = count++;
    }
    if (count > 0) policy_.act(slots_.data(), count, obs_, actions_, ok_.get());
    for (std::size_t r = 0; r < running_.size(); ++r) {
      const int c = column_[r];
      const bool acted = c >= 0 && ok_[std::size_t(c)];
      action_ = acted ? JointVector(actions_.col(c)) : JointVector::Zero();
      running_[r].rollout.finish_step(acted ? &action_ : nullptr);
    }
  }

  // Hands the finished rollouts' results to `done` and frees their slots.
  void retire(const RolloutDone& done) {
    std::size_t kept = 0;
    for (std::size_t r = 0; r < running_.size(); ++r) {
      if (!running_[r].rollout.finished()) {
        if (kept != r) running_[kept] = std::move(running_[r]);
        ++kept;
        continue;
      }
      free_slots_.push_back(running_[r].slot);
      done(running_[r].id, running_[r].rollout.take_result());
    }
    running_.erase(running_.begin() + long(kept), running_.end());
  }

 private:
  const phasesync::MotionBankView<double>& bank_;
  BatchPolicy& policy_;
  std::vector<InFlight> running_;
  std::vector<int> free_slots_;
  ObservationBatch obs_;
  ActionBatch actions_;
  std::vector<int> slots_;   // column -> policy slot of this step
  std::vector<int> column_;  // running rollout -> its column of this step (-1: no action)
  std::unique_ptr<bool[]> ok_;
  JointVector action_ = JointVector::Zero();
};

}  // namespace

void run_batched_rollouts(const phasesync::MotionBankView<double>& bank, BatchPolicy& policy,
                          const NextRollout& next, const RolloutDone& done) {
  LockstepBatch batch(bank, policy);
  batch.fill(next);
  while (!batch.empty()) {
    batch.step();
    batch.retire(done);
    batch.fill(next);
  }
}

}  // namespace phasesync_sim
