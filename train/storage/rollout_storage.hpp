// One rollout of T steps of N environments, as PPO learns from it, and its GAE (rsl_rl's
// RolloutStorage). The runner fills one step at a time (add_step); compute_returns then stacks the
// steps into [T, N, ...] tensors and computes the returns and the normalized advantages.
#pragma once

#include <torch/torch.h>

#include <Eigen/Core>
#include <vector>

#include "../distributed/process_group.hpp"

namespace phasesync_train {

struct RolloutStorage {
  // What the runner records at one step, every tensor with one row per environment.
  struct Step {
    torch::Tensor actor_obs;    // [N, 70] normalized actor observation
    torch::Tensor critic_obs;   // [N, 139] normalized critic observation
    torch::Tensor action;       // [N, A] the action taken
    torch::Tensor action_mean;  // [N, A] the policy's mean that drew it
    torch::Tensor log_prob;     // [N] its log-probability under the rollout's policy
    torch::Tensor value;        // [N] the critic's value of the observation
    torch::Tensor reward;       // [N] the reward, time-outs bootstrapped with gamma * value
    torch::Tensor done;         // [N] 1 where the episode ended at this step
    torch::Tensor bc_target;    // [N, A] the behaviour-cloning target (reference feed-through)
  };

  explicit RolloutStorage(int steps) : steps_(std::size_t(steps)) {}

  void add_step(int t, Step step) { steps_[std::size_t(t)] = std::move(step); }

  // Generalized advantage estimation (Schulman et al.) backwards over the steps, from the critic's
  // value of the observation after the last step; then the returns (advantages + values), the
  // advantages normalized over the whole rollout, the stacked steps and the episode masks. With a
  // distributed group, the rollout is every rank's: the mean and std are over all their steps.
  void compute_returns(const torch::Tensor& last_value, double gamma, double lambda,
                       ProcessGroup* group = nullptr);

  // Set by the runner before the first step.
  torch::Tensor actor_h0, critic_h0;  // [1, N, H] the GRU states at the rollout's start
  torch::Tensor action_std;           // [A] the policy's std that drew every action
  double reward_sum = 0;              // the environment's rewards (before bootstrapping), summed
  Eigen::VectorXd reward_term_sum;    // the same per reward term

  // Stacked by compute_returns, [T, N, ...] as in Step.
  torch::Tensor actor_obs, critic_obs, actions, action_means, log_probs, values, bc_targets;
  torch::Tensor returns;     // [T, N] advantages + values
  torch::Tensor advantages;  // [T, N] GAE, normalized to mean 0 and std 1
  torch::Tensor masks;       // [T, N, 1] multiplies the GRU state entering step t: 0 after a done

 private:
  std::vector<Step> steps_;
};

}  // namespace phasesync_train
