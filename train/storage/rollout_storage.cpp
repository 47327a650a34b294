#include "rollout_storage.hpp"

#include <cmath>
#include <cstdint>

namespace phasesync_train {
namespace {

torch::Tensor stack_field(const std::vector<RolloutStorage::Step>& steps,
                          torch::Tensor RolloutStorage::Step::*field) {
  std::vector<torch::Tensor> v;
  v.reserve(steps.size());
  for (const RolloutStorage::Step& s : steps) v.push_back(s.*field);
  return torch::stack(v);
}

}  // namespace

void RolloutStorage::compute_returns(const torch::Tensor& last_value, double gamma, double lambda,
                                     ProcessGroup* group) {
  const auto T = std::int64_t(steps_.size());
  values = stack_field(steps_, &Step::value);  // [T, N]
  const std::int64_t N = values.size(1);
  const torch::Tensor rewards = stack_field(steps_, &Step::reward);
  const torch::Tensor dones = stack_field(steps_, &Step::done);
  torch::Tensor adv = torch::zeros({T, N});
  {
    torch::Tensor gae = torch::zeros({N});
    for (std::int64_t t = T - 1; t >= 0; --t) {
      const torch::Tensor next_v = t == T - 1 ? last_value : values[t + 1];
      const torch::Tensor nonterminal = 1.0 - dones[t];
      const torch::Tensor delta = rewards[t] + gamma * next_v * nonterminal - values[t];
      gae = delta + gamma * lambda * nonterminal * gae;
      adv[t] = gae;
    }
  }
  returns = adv + values;
  if (group != nullptr && group->distributed()) {
    // Two passes in double, as adv.mean() and adv.std() (unbiased) over every rank's steps.
    const torch::Tensor a = adv.to(torch::kFloat64);
    torch::Tensor sum = a.sum().reshape({1});
    group->all_reduce_sum(sum);
    const double n = double(adv.numel()) * group->world_size();
    const double mean = sum.item<double>() / n;
    torch::Tensor ss = (a - mean).pow(2).sum().reshape({1});
    group->all_reduce_sum(ss);
    const double sd = std::sqrt(ss.item<double>() / (n - 1.0));
    advantages = ((a - mean) / (sd + 1e-8)).to(torch::kFloat32);
  } else {
    advantages = (adv - adv.mean()) / (adv.std() + 1e-8);
  }
  actor_obs = stack_field(steps_, &Step::actor_obs);
  critic_obs = stack_field(steps_, &Step::critic_obs);
  actions = stack_field(steps_, &Step::action);
  log_probs = stack_field(steps_, &Step::log_prob);
  action_means = stack_field(steps_, &Step::action_mean);
  bc_targets = stack_field(steps_, &Step::bc_target);
  // masks[t] multiplies the hidden state entering step t: 0 after an episode ended at t - 1.
  masks = torch::cat({torch::ones({1, N}), 1.0 - dones.slice(0, 0, T - 1)}, 0).unsqueeze(-1);
}

}  // namespace phasesync_train
