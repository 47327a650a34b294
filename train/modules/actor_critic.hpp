// The recurrent asymmetric actor-critic of Section VI-E (rsl_rl's ActorCriticRecurrent):
//
//   actor : 70 -> normalizer -> GRU H -> MLP (ELU) -> 6 means, learned state-independent log-std
//   critic: 139 -> normalizer -> GRU H -> MLP (ELU) -> 1
//
// The GRUs run through gru_sequence.hpp and the MLPs through mlp.hpp; the module holds the
// parameters, which the checkpoint saves and export/ writes in the rsl_rl layout.
#pragma once

#include <torch/torch.h>

#include <vector>

#include "mlp.hpp"
#include "normalizer.hpp"

namespace phasesync_train {

struct ActorCriticImpl : torch::nn::Module {
  ActorCriticImpl(int actor_in, int critic_in, int actions, int hidden, const std::vector<int>& mlp,
                  double init_std);
  torch::Tensor std() const { return torch::exp(log_std).clamp_min(1e-3); }

  int hidden_size;
  std::vector<int> mlp_widths;
  Normalizer actor_norm{nullptr}, critic_norm{nullptr};
  torch::nn::GRU actor_rnn{nullptr}, critic_rnn{nullptr};
  torch::nn::Sequential actor{nullptr}, critic{nullptr};
  torch::Tensor log_std;
};
TORCH_MODULE(ActorCritic);

// The log-density of actions a under the diagonal Gaussian N(mu, sigma^2), summed over the last
// dimension.
torch::Tensor gaussian_log_prob(const torch::Tensor& a, const torch::Tensor& mu,
                                const torch::Tensor& sigma);

}  // namespace phasesync_train
