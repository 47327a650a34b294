// The PPO update (rsl_rl's PPO.update): E epochs x M minibatches split by environments, truncated
// BPTT over each rollout from the GRU states at its start, clipped surrogate, clipped value loss,
// entropy bonus, global grad-norm clip; or, in the warm-start iterations, behaviour cloning of the
// reference feed-through actions. docs/training.md, "Algorithm and hyper-parameters".
#pragma once

#include <torch/torch.h>

#include <functional>

#include "../distributed/process_group.hpp"
#include "../modules/actor_critic.hpp"
#include "../storage/rollout_storage.hpp"
#include "../train_options.hpp"
#include "helper_thread.hpp"

namespace phasesync_train {

// The update's losses, each the mean over its minibatches.
struct PpoLosses {
  double policy_loss = 0, value_loss = 0, entropy = 0, kl = 0, bc_loss = 0;
};

class Ppo {
 public:
  // net, adam and group must outlive the Ppo.
  Ppo(const Options& o, ActorCritic& net, torch::optim::Adam& adam, ProcessGroup& group)
      : opt_(o), net_(net), adam_(adam), group_(group) {}

  // Learns from one rollout (behaviour cloning when bc). `lr` is the learning rate, which
  // --schedule adaptive changes after each minibatch by the KL to the rollout's policy.
  // Data parallel, r holds this rank's environments and every rank draws the same minibatches of
  // all the ranks' environments: each computes its own environments' share of the minibatch's
  // loss (its mean times the share), and the gradients, summed over the ranks, are the whole
  // minibatch's (docs/decisions.md, "Data-parallel PPO: one minibatch over the ranks").
  PpoLosses update(const RolloutStorage& r, bool bc, double& lr);

 private:
  void actor_and_critic_gradients(const RolloutStorage& r, const torch::Tensor& idx,
                                  PpoLosses& log);
  void actor_and_critic(const std::function<void()>& actor, const std::function<void()>& critic);
  torch::Tensor replay_actor(const RolloutStorage& r, const torch::Tensor& idx,
                             const torch::Tensor& mk);
  torch::Tensor bc_loss(const RolloutStorage& r, const torch::Tensor& idx, PpoLosses& log);
  torch::Tensor actor_loss(const RolloutStorage& r, const torch::Tensor& idx,
                           const torch::Tensor& mu, PpoLosses& log);
  torch::Tensor critic_loss(const RolloutStorage& r, const torch::Tensor& idx,
                            const torch::Tensor& yc, PpoLosses& log);
  void adapt_lr(double& lr);
  void all_reduce_gradients();

  Options opt_;
  ActorCritic& net_;
  torch::optim::Adam& adam_;
  ProcessGroup& group_;
  double share_ = 1;     // this rank's part of the minibatch's environments
  double mb_kl_ = 0;     // this rank's share of the minibatch's KL
  HelperThread helper_;  // the critic's half of each update (actor_and_critic_gradients)
};

}  // namespace phasesync_train
