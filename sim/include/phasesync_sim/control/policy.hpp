// Policies that drive the simulated exoskeleton: reset() at the start of an episode, act(obs) ->
// a once per 60 Hz control step (docs/protocols.md). The caller clips a to
// [-action_clip(), action_clip()] before Eq. 7 and feeds the clipped a back as the previous action.
//
//  - FeedThroughPolicy: a = clip((q_ref - q0) / 0.5, -bound, bound), the inverse of Eq. 7 applied
//    to the current reference frame (read from the observation, whose first six entries are
//    q_ref - q0). It has no balance of its own: it is for harness mode and tests.
//  - ActorPolicy: the deployable recurrent actor (include/phasesync/recurrent_actor.hpp) loaded
//    from a safetensors file; its bound is the file's "action_clip" metadata (kLegacyActionClip
//    when absent), which RecurrentActor reads and clips to. It computes in double or in float
//    (ActorPrecision; float rounds the observation to float and widens the action back), always
//    through its batched form (batch_policy.hpp) with one column, so that a rollout alone and the
//    same rollout in a lockstep batch give the same numbers bit for bit.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <string>

#include "phasesync/actor_observation.hpp"
#include "phasesync/gait_controller.hpp"
#include "phasesync/recurrent_actor.hpp"
#include "phasesync_sim/physics/actuator.hpp"

namespace phasesync_sim {

using ActorObservation = Eigen::Matrix<double, phasesync::paper::kActorObservationDim, 1>;

class BatchPolicy;  // batch_policy.hpp

// The arithmetic of the recurrent actor (docs/decisions.md, "The simulator's actor in float").
enum class ActorPrecision { Double, Float };
// "double" / "float"; parse throws std::invalid_argument on anything else.
const char* to_string(ActorPrecision precision) noexcept;
ActorPrecision parse_actor_precision(const std::string& text);

class Policy {
 public:
  virtual ~Policy() = default;
  virtual void reset() = 0;
  // Writes the action for one control step; returns false if the policy could not act (the
  // rollout then counts the step as a policy failure and holds the neutral pose).
  virtual bool act(const ActorObservation& obs, JointVector& action) = 0;
  virtual std::string name() const = 0;
  // The action bound the policy was trained with (actuator.hpp, kActionClip).
  virtual double action_clip() const = 0;
  // The policy's own batched form with `capacity` fresh slots (batch_policy.hpp), or null when it
  // has none (the batch then holds independent instances).
  virtual std::unique_ptr<BatchPolicy> make_batch(int capacity) const;
};

class FeedThroughPolicy final : public Policy {
 public:
  explicit FeedThroughPolicy(double action_scale_rad = phasesync::paper::kActionScaleRad,
                             double action_clip = kActionClip)
      : action_scale_rad_(action_scale_rad), action_clip_(action_clip) {}
  void reset() override {}
  bool act(const ActorObservation& obs, JointVector& action) override;
  std::string name() const override { return "feed-through"; }
  double action_clip() const override { return action_clip_; }

 private:
  double action_scale_rad_;
  double action_clip_;
};

class ActorPolicy final : public Policy {
 public:
  // Loads the actor; throws std::runtime_error with the loader's message on failure.
  explicit ActorPolicy(const std::string& path, ActorPrecision precision = ActorPrecision::Double);
  // Takes an actor that is already loaded (e.g. built in memory for benchmarks).
  ActorPolicy(phasesync::RecurrentActor<double> actor, std::string label,
              ActorPrecision precision = ActorPrecision::Double);
  ~ActorPolicy() override;
  void reset() override;
  bool act(const ActorObservation& obs, JointVector& action) override;
  std::string name() const override { return "actor:" + path_; }
  double action_clip() const override { return actor_.action_clip(); }
  std::unique_ptr<BatchPolicy> make_batch(int capacity) const override;
  ActorPrecision precision() const noexcept { return precision_; }

 private:
  void check_loaded() const;

  std::string path_;
  phasesync::RecurrentActor<double> actor_;  // the weights as loaded
  ActorPrecision precision_;
  std::unique_ptr<BatchPolicy> single_;  // the one-column batch that act() runs
};

// A Policy seen as the actor of phasesync::GaitController (gait_controller.hpp), so the rollout
// and example 04 run the library's control step with any of the policies above. A policy that
// cannot act, or gives a non-finite action, is an ErrorNonFinite of the step.
class PolicyActor {
 public:
  explicit PolicyActor(Policy& policy) noexcept : policy_(&policy) {}
  int observation_size() const noexcept { return phasesync::paper::kActorObservationDim; }
  int action_size() const noexcept { return phasesync::kNumJoints; }
  double action_clip() const { return policy_->action_clip(); }
  void reset() { policy_->reset(); }
  phasesync::Result act(const Eigen::Ref<const phasesync::VectorX<double>>& obs,
                        Eigen::Ref<phasesync::VectorX<double>> action) {
    const ActorObservation o = obs;
    JointVector a = JointVector::Zero();
    if (!policy_->act(o, a) || !a.allFinite()) return phasesync::Result::ErrorNonFinite;
    action = a;
    return phasesync::Result::Ok;
  }

 private:
  Policy* policy_;
};

// Makes a fresh policy per rollout worker (policies hold recurrent state, so workers never share).
using PolicyFactory = std::function<std::unique_ptr<Policy>()>;

// The shipped frozen WFC walking policy (data/models/wfc_policy.md): models/wfc_policy.safetensors
// in default_data_dir() (paper_bank.hpp), or $PHASESYNC_POLICY_DIR/wfc_policy.safetensors.
std::string shipped_policy_path();

// Resolves a --policy value: "auto" is "feed-through" on the harness rig and the shipped walking
// policy in free mode; "wfc" is the shipped policy; "feed-through" and a path ending in
// .safetensors are returned unchanged; anything else throws std::invalid_argument naming the value
// and the allowed ones.
std::string resolve_policy_spec(const std::string& spec, bool harness);

// "feed-through", "wfc" or a path to a .safetensors actor (run in `precision`). Loads once to
// validate (throws with the loader's message), then returns a factory.
PolicyFactory make_policy_factory(const std::string& spec,
                                  ActorPrecision precision = ActorPrecision::Double);

}  // namespace phasesync_sim
