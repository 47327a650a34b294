#include "ppo.hpp"

#include <algorithm>
#include <cmath>

#include "../modules/gemm.hpp"
#include "../modules/gru_sequence.hpp"
#include "../modules/mlp.hpp"
#include "../runners/checkpoint.hpp"

namespace phasesync_train {

PpoLosses Ppo::update(const RolloutStorage& r, bool bc, double& lr) {
  PpoLosses log;
  const long n_local = r.actions.size(1);
  const long offset = n_local * group_.rank();
  const long N = n_local * group_.world_size();  // every rank steps as many environments
  const int M = int(std::max(1L, std::min(long(opt_.minibatches), N)));
  long updates = 0;
  for (int epoch = 0; epoch < opt_.epochs; ++epoch) {
    // The same permutation on every rank: the ranks' generators draw the same numbers (collect).
    const torch::Tensor perm = torch::randperm(N, torch::kLong);
    for (int m = 0; m < M; ++m) {
      const long lo = long(m) * N / M, hi = long(m + 1) * N / M;
      torch::Tensor idx = perm.slice(0, lo, hi);
      if (group_.distributed()) {
        idx = idx.masked_select((idx >= offset) & (idx < offset + n_local)) - offset;
      }
      share_ = double(idx.numel()) / double(hi - lo);
      mb_kl_ = 0;
      adam_.zero_grad();
      if (idx.numel() > 0) {
        if (bc) {
          bc_loss(r, idx, log).backward();
        } else {
          actor_and_critic_gradients(r, idx, log);
        }
      }
      all_reduce_gradients();
      if (!bc) adapt_lr(lr);
      torch::nn::utils::clip_grad_norm_(net_->parameters(), opt_.max_grad_norm);
      adam_.step();
      ++updates;
    }
  }
  torch::Tensor sums = torch::tensor(
      {log.policy_loss, log.value_loss, log.entropy, log.kl, log.bc_loss}, torch::kFloat64);
  group_.all_reduce_sum(sums);
  const double u = double(std::max(1L, updates));
  log.policy_loss = sums[0].item<double>() / u;
  log.value_loss = sums[1].item<double>() / u;
  log.entropy = sums[2].item<double>() / u;
  log.kl = sums[3].item<double>() / u;
  log.bc_loss = sums[4].item<double>() / u;
  return log;
}

// rsl_rl's KL rule on the minibatch's KL to the rollout's policy (over every rank's share).
void Ppo::adapt_lr(double& lr) {
  if (opt_.schedule != "adaptive") return;
  double k = mb_kl_;
  if (group_.distributed()) {
    torch::Tensor t = torch::full({1}, k, torch::kFloat64);
    group_.all_reduce_sum(t);
    k = t.item<double>();
  }
  if (k > 2.0 * opt_.desired_kl)
    lr = std::max(1e-5, lr / 1.5);
  else if (k < 0.5 * opt_.desired_kl && k > 0)
    lr = std::min(1e-2, lr * 1.5);
  set_lr(adam_, lr);
}

// The sum over the ranks of every parameter's gradient, in one flat buffer (rsl_rl's
// reduce_parameters, with sums: each rank's loss is already weighted by its share). A gradient
// no rank computed stays undefined, so Adam skips it as in one process (the critic in
// behaviour cloning); one computed elsewhere is defined here too.
void Ppo::all_reduce_gradients() {
  if (!group_.distributed()) return;
  const std::vector<torch::Tensor> params = net_->parameters();
  std::vector<torch::Tensor> flat;
  flat.reserve(params.size());
  for (const torch::Tensor& p : params) {
    flat.push_back(p.grad().defined() ? p.grad().reshape({-1}) : torch::zeros({p.numel()}));
  }
  torch::Tensor all = torch::cat(flat);
  group_.all_reduce_sum(all);
  long at = 0;
  for (torch::Tensor p : params) {
    const long n = p.numel();
    const torch::Tensor g = all.slice(0, at, at + n).view_as(p);
    at += n;
    if (p.grad().defined()) {
      p.mutable_grad().copy_(g);
    } else if (g.abs().max().item<float>() > 0) {
      p.mutable_grad() = g.clone();
    }
  }
}

// The gradients of the PPO loss (policy + value_coef value - entropy_coef entropy) for one
// minibatch. The actor's terms and the critic's depend on disjoint parameters, so each backward
// pass gives its parameters exactly the gradient of the whole loss. The two run side by side
// (actor_and_critic): two independent streams of kernels, one core each, in place of one
// stream whose every operation is split across the cores and joined again
// (docs/training.md, "Threads, kernels and malloc").
void Ppo::actor_and_critic_gradients(const RolloutStorage& r, const torch::Tensor& idx,
                                     PpoLosses& log) {
  const torch::Tensor mk = r.masks.index_select(1, idx);
  const auto critic = [&] {
    const torch::Tensor yc = gru_sequence(net_->critic_rnn, r.critic_obs.index_select(1, idx),
                                          r.critic_h0.index_select(1, idx), mk);
    critic_loss(r, idx, yc, log).backward();
  };
  const auto actor = [&] { actor_loss(r, idx, replay_actor(r, idx, mk), log).backward(); };
  actor_and_critic(actor, critic);
}

// Runs `critic` on the helper thread while `actor` runs on this one, each with half the torch
// threads, when there are two or more; else one after the other. The helper's task runs in
// this thread's grad mode (a per-thread setting).
void Ppo::actor_and_critic(const std::function<void()>& actor,
                           const std::function<void()>& critic) {
  const int threads = std::max(1, opt_.torch_threads);
  if (threads < 2) {
    actor();
    critic();
    return;
  }
  const bool grad = torch::GradMode::is_enabled();
  helper_.start([&] {
    const torch::AutoGradMode mode(grad);
    const KernelThreads kt(threads / 2);
    critic();
  });
  try {
    const KernelThreads kt(threads - threads / 2);
    actor();
  } catch (...) {
    helper_.wait();  // the task refers to this frame
    throw;
  }
  helper_.wait();
}

// The actor's means [T, B, A] of a minibatch, mk its episode masks.
torch::Tensor Ppo::replay_actor(const RolloutStorage& r, const torch::Tensor& idx,
                                const torch::Tensor& mk) {
  const torch::Tensor ya = gru_sequence(net_->actor_rnn, r.actor_obs.index_select(1, idx),
                                        r.actor_h0.index_select(1, idx), mk);
  return mlp_forward(net_->actor, ya);
}

torch::Tensor Ppo::bc_loss(const RolloutStorage& r, const torch::Tensor& idx, PpoLosses& log) {
  const torch::Tensor mu = replay_actor(r, idx, r.masks.index_select(1, idx));
  const torch::Tensor l = (mu - r.bc_targets.index_select(1, idx)).pow(2).mean() * share_;
  log.bc_loss += l.item<double>();
  return l;
}

// The actor's part of the PPO loss: the clipped surrogate less the entropy bonus. The KL to the
// rollout's policy adapts the learning rate with --schedule adaptive (adapt_lr).
torch::Tensor Ppo::actor_loss(const RolloutStorage& r, const torch::Tensor& idx,
                              const torch::Tensor& mu, PpoLosses& log) {
  const torch::Tensor sigma = net_->std();
  const torch::Tensor a_mb = r.actions.index_select(1, idx);
  const torch::Tensor lp = gaussian_log_prob(a_mb, mu, sigma);
  const torch::Tensor ratio = torch::exp(lp - r.log_probs.index_select(1, idx));
  const torch::Tensor adv_mb = r.advantages.index_select(1, idx);
  const torch::Tensor surr =
      -torch::min(ratio * adv_mb, torch::clamp(ratio, 1.0 - opt_.clip, 1.0 + opt_.clip) * adv_mb);
  const torch::Tensor policy_loss = surr.mean() * share_;
  const torch::Tensor entropy =
      (0.5 + 0.5 * std::log(2.0 * M_PI) + torch::log(sigma)).sum() * share_;
  log.policy_loss += policy_loss.item<double>();
  log.entropy += entropy.item<double>();
  {
    torch::NoGradGuard ng;
    const torch::Tensor mu_o = r.action_means.index_select(1, idx);
    const torch::Tensor& sigma_old = r.action_std;
    const torch::Tensor kl = (torch::log(sigma / sigma_old) +
                              (sigma_old.pow(2) + (mu_o - mu).pow(2)) / (2.0 * sigma.pow(2)) - 0.5)
                                 .sum(-1)
                                 .mean();
    mb_kl_ = kl.item<double>() * share_;
    log.kl += mb_kl_;
  }
  return policy_loss - opt_.entropy * entropy;
}

// The critic's part of the PPO loss: value_coef times the clipped value loss.
torch::Tensor Ppo::critic_loss(const RolloutStorage& r, const torch::Tensor& idx,
                               const torch::Tensor& yc, PpoLosses& log) {
  const torch::Tensor v = mlp_forward(net_->critic, yc).squeeze(-1);
  const torch::Tensor ret_mb = r.returns.index_select(1, idx);
  const torch::Tensor v_old = r.values.index_select(1, idx);
  const torch::Tensor v_clip = v_old + (v - v_old).clamp(-opt_.clip, opt_.clip);
  const torch::Tensor value_loss =
      torch::max((v - ret_mb).pow(2), (v_clip - ret_mb).pow(2)).mean() * share_;
  log.value_loss += value_loss.item<double>();
  return opt_.value_coef * value_loss;
}

}  // namespace phasesync_train
