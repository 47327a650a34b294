// The observation normalizer of rsl_rl's EmpiricalNormalization, as a torch module whose buffers
// (mean, var, count) are saved with the checkpoint and exported with the actor.
#pragma once

#include <torch/torch.h>

namespace phasesync_train {

struct NormalizerImpl : torch::nn::Module {
  // rsl_rl EmpiricalNormalization: running mean and variance; y = (x - mean) / (std + eps).
  explicit NormalizerImpl(int dim) {
    mean = register_buffer("mean", torch::zeros({dim}));
    var = register_buffer("var", torch::ones({dim}));
    count = register_buffer("count", torch::zeros({1}, torch::kFloat64));
  }
  torch::Tensor normalize(const torch::Tensor& x) const {
    return (x - mean) / (torch::sqrt(var) + 1e-2);
  }
  void update(const torch::Tensor& x) {  // x [B, dim]
    torch::NoGradGuard ng;
    update_moments(double(x.size(0)), x.mean(0), x.var(0, /*unbiased=*/false));
  }
  // The same update from a batch's size, mean and (biased) variance: a data-parallel run's are
  // those of every rank's rows together (OnPolicyRunner::update_normalizers).
  void update_moments(double n_new, const torch::Tensor& batch_mean,
                      const torch::Tensor& batch_var) {
    torch::NoGradGuard ng;
    const double n_old = count.item<double>();
    const double n = n_old + n_new;
    const torch::Tensor delta = batch_mean - mean;
    const double r = n_new / n;
    mean.add_(delta * r);
    var.copy_(var * (n_old / n) + batch_var * r + delta * delta * (r * (n_old / n)));
    count.fill_(n);
  }
  torch::Tensor std_dev() const { return torch::sqrt(var); }
  torch::Tensor mean, var, count;
};
TORCH_MODULE(Normalizer);

}  // namespace phasesync_train
