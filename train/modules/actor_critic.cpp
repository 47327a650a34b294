#include "actor_critic.hpp"

#include <cmath>

namespace phasesync_train {

ActorCriticImpl::ActorCriticImpl(int actor_in, int critic_in, int actions, int hidden,
                                 const std::vector<int>& mlp, double init_std)
    : hidden_size(hidden), mlp_widths(mlp) {
  actor_norm = register_module("actor_norm", Normalizer(actor_in));
  critic_norm = register_module("critic_norm", Normalizer(critic_in));
  actor_rnn = register_module("actor_rnn", torch::nn::GRU(torch::nn::GRUOptions(actor_in, hidden)));
  critic_rnn =
      register_module("critic_rnn", torch::nn::GRU(torch::nn::GRUOptions(critic_in, hidden)));
  actor = register_module("actor", make_mlp(hidden, mlp, actions));
  critic = register_module("critic", make_mlp(hidden, mlp, 1));
  log_std = register_parameter("log_std", torch::full({actions}, std::log(init_std)));
  // Small last actor layer: the initial policy is close to the neutral pose.
  torch::NoGradGuard ng;
  auto last = actor->ptr(actor->size() - 1)->as<torch::nn::Linear>();
  last->weight.mul_(0.01);
  last->bias.zero_();
}

torch::Tensor gaussian_log_prob(const torch::Tensor& a, const torch::Tensor& mu,
                                const torch::Tensor& sigma) {
  const torch::Tensor z = (a - mu) / sigma;
  return (-0.5 * z * z - torch::log(sigma) - 0.5 * std::log(2.0 * M_PI)).sum(-1);
}

}  // namespace phasesync_train
