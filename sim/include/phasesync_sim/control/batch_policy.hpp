// A policy for a lockstep batch of rollouts (sim/src/rollout/batched_rollouts.cpp):
// `capacity` slots, each with its own recurrent state, stepped together so that the actor's layers
// run as matrix-matrix products over the batch (linear_layer_batch): every weight read from memory
// then serves the whole batch instead of one rollout step, which is where the single-rollout actor
// spent its time (0.55 M multiply-adds and ~4.4 MB of double weights per step, Section VI-E).
//
// The per-column rule (recurrent_actor_forward_batch): a slot's actions depend on its own
// observations only, bit for bit, whatever the other slots hold and however many are stepped, so
// a trial's results do not depend on the batch size, the thread count or the shard.
//
//  - ActorBatchPolicy<S>: the recurrent actor in S (double, or float with the observation rounded
//    to float and the action widened back; docs/decisions.md says which the simulator uses).
//  - IndependentBatchPolicy: any Policy, one instance per slot, stepped column by column (the
//    feed-through policy, or a policy without a batched form).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "phasesync/recurrent_actor.hpp"
#include "phasesync_sim/control/policy.hpp"

namespace phasesync_sim {

using ObservationBatch =
    Eigen::Matrix<double, phasesync::paper::kActorObservationDim, Eigen::Dynamic>;
using ActionBatch = Eigen::Matrix<double, phasesync::kNumJoints, Eigen::Dynamic>;

class BatchPolicy {
 public:
  virtual ~BatchPolicy() = default;
  virtual int capacity() const = 0;
  // The bound of the actions (Policy::action_clip).
  virtual double action_clip() const = 0;
  // A new episode in one slot (Policy::reset).
  virtual void reset(int slot) = 0;
  // One step of `count` slots: column j of `obs` is slot slots[j]'s observation; column j of
  // `actions` and ok[j] are its action and whether the policy could act (Policy::act). The slots
  // are distinct; the columns of `obs` and `actions` must hold at least `count` columns.
  virtual void act(const int* slots, int count, const ObservationBatch& obs, ActionBatch& actions,
                   bool* ok) = 0;
};

template <typename S>
class ActorBatchPolicy final : public BatchPolicy {
 public:
  // Copies the actor's weights as S (float: the file's float32 values exactly when it was loaded
  // from a float32 safetensors file into a double actor).
  ActorBatchPolicy(const phasesync::RecurrentActor<double>& actor, int capacity);
  int capacity() const override { return capacity_; }
  double action_clip() const override { return double(actor_.action_clip()); }
  void reset(int slot) override { hidden_.col(slot).setZero(); }
  void act(const int* slots, int count, const ObservationBatch& obs, ActionBatch& actions,
           bool* ok) override;

 private:
  using Matrix = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
  void gather(const int* slots, int count, const ObservationBatch& obs);
  void scatter(const int* slots, int count, ActionBatch& actions, bool* ok);

  phasesync::RecurrentActor<S> actor_;
  int capacity_;
  Matrix hidden_;  // [H x capacity]: slot k's GRU state in column k
  // The packed columns of one step: observation, GRU state and action of column j = slots[j].
  Matrix obs_, h_, action_;
  // The forward pass's work buffers (recurrent_actor_view.hpp), [rows x capacity] each.
  Matrix x_, gi_, gh_, h_next_;
  std::vector<Matrix> layer_out_;
  std::vector<phasesync::Result> result_;
  phasesync::RecurrentActorBatchScratch<S> scratch_;
  // The actor's weights in the batch kernel's order (pack_actor_weights: the same bits, faster).
  std::vector<S> packed_storage_;
  phasesync::PackedActorWeights<S> packed_;
};

class IndependentBatchPolicy final : public BatchPolicy {
 public:
  IndependentBatchPolicy(const PolicyFactory& factory, int capacity);
  int capacity() const override { return int(slots_.size()); }
  double action_clip() const override { return slots_.front()->action_clip(); }
  void reset(int slot) override { slots_[std::size_t(slot)]->reset(); }
  void act(const int* slots, int count, const ObservationBatch& obs, ActionBatch& actions,
           bool* ok) override;

 private:
  std::vector<std::unique_ptr<Policy>> slots_;
};

// The batched form of a worker's policy: the policy's own (Policy::make_batch) when it has one,
// otherwise `capacity` independent instances from the factory.
std::unique_ptr<BatchPolicy> make_batch_policy(const PolicyFactory& factory, int capacity);

}  // namespace phasesync_sim
