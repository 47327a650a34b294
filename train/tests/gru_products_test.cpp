// The trainer's hand-written GRU and MLP against torch's own modules under autograd, and the float
// GRU kernels' activations against double (modules/). Exits 1 when any is outside its tolerance.
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <string>
#include <vector>

#include "../modules/gemm.hpp"
#include "../modules/gru_kernels.hpp"
#include "../modules/gru_sequence.hpp"
#include "../modules/mlp.hpp"

namespace {

using namespace phasesync_train;

// Largest |a - b| over the largest |b|, printed under `name`; false when above tol.
bool close_enough(const std::string& name, const torch::Tensor& a, const torch::Tensor& b,
                  double tol) {
  const double rel = ((a.to(torch::kFloat64) - b.to(torch::kFloat64)).abs().max() /
                      b.to(torch::kFloat64).abs().max().clamp_min(1e-300))
                         .item<double>();
  std::cout << "gru products: " << name << " max relative difference " << rel << "\n";
  return rel <= tol;
}

// GruSequenceFunction against stepping torch::nn::GRU under autograd on a sequence with episode
// ends: the outputs and the gradients of the four parameters, the initial state and the input.
bool check_gru_sequence(torch::Dtype dtype, double tol) {
  torch::manual_seed(3);
  const std::int64_t T = 7, B = 33, I = 19, H = 40;
  const torch::TensorOptions d = torch::TensorOptions().dtype(dtype);
  torch::nn::GRU rnn(torch::nn::GRUOptions(I, H));
  rnn->to(dtype);
  const torch::Tensor x0 = torch::randn({T, B, I}, d);
  const torch::Tensor h00 = torch::randn({B, H}, d);
  const torch::Tensor masks = (torch::rand({T, B, 1}, d) > 0.25).to(dtype);
  const torch::Tensor w = torch::randn({T, B, H}, d);  // loss = sum(w * y)
  auto grads = [&](bool fused) {
    const torch::Tensor x = x0.clone().requires_grad_(true);
    const torch::Tensor h0 = h00.clone().requires_grad_(true);
    rnn->zero_grad();
    torch::Tensor y;
    if (fused) {
      y = gru_sequence(rnn, x, h0.unsqueeze(0), masks);
    } else {
      std::vector<torch::Tensor> ys;
      torch::Tensor h = h0.unsqueeze(0);
      for (std::int64_t t = 0; t < T; ++t) {
        auto [yt, hn] = gru_step(rnn, x[t], h * masks[t].unsqueeze(0));
        ys.push_back(yt);
        h = hn;
      }
      y = torch::stack(ys);
    }
    (w * y).sum().backward();
    std::vector<torch::Tensor> out{y.detach(), x.grad(), h0.grad()};
    for (const auto& p : rnn->named_parameters()) out.push_back(p.value().grad().clone());
    return out;
  };
  const std::vector<torch::Tensor> a = grads(true), b = grads(false);
  const char* names[] = {"output",      "d input",   "d h0",     "d weight_ih",
                         "d weight_hh", "d bias_ih", "d bias_hh"};
  bool ok = a.size() == b.size() && a.size() == 7;
  const std::string prefix = dtype == torch::kFloat64 ? "double GRU " : "float GRU ";
  for (std::size_t i = 0; ok && i < a.size(); ++i) {
    ok = close_enough(prefix + names[i], a[i], b[i], tol) && ok;
  }
  return ok;
}

// mlp_forward (LinearFunction, gemm()) against the Sequential's own forward, in float: the
// output and the gradients of the input and of every parameter.
bool check_mlp(double tol) {
  torch::manual_seed(5);
  torch::nn::Sequential mlp = make_mlp(40, {64, 32}, 6);
  const torch::Tensor x0 = torch::randn({7, 33, 40});
  const torch::Tensor w = torch::randn({7, 33, 6});
  auto grads = [&](bool ours) {
    const torch::Tensor x = x0.clone().requires_grad_(true);
    mlp->zero_grad();
    const torch::Tensor y = ours ? mlp_forward(mlp, x) : mlp->forward(x);
    (w * y).sum().backward();
    std::vector<torch::Tensor> out{y.detach(), x.grad()};
    for (const auto& p : mlp->parameters()) out.push_back(p.grad().clone());
    return out;
  };
  const std::vector<torch::Tensor> a = grads(true), b = grads(false);
  bool ok = a.size() == b.size();
  for (std::size_t i = 0; ok && i < a.size(); ++i) {
    ok = close_enough("float MLP " + std::string(i == 0 ? "output" : "gradient ") +
                          (i == 0 ? "" : std::to_string(i)),
                      a[i], b[i], tol) &&
         ok;
  }
  return ok;
}

// The float GRU kernels' sigmoid and tanh (gru_kernels.cpp), through the kernel itself so that
// the clone this CPU runs is the one measured (one row with gh = 0 and zero biases gives r = z =
// sigmoid(x) and n = tanh(x)), and their baseline builds. Against double on [-90, 90] in steps
// of 1e-4 and at signed zeros, tiny and huge inputs: the relative error where the result is
// above 1e-30, else the absolute.
bool check_activations() {
  std::vector<float> x;
  for (double v = -90.0; v <= 90.0; v += 1e-4) x.push_back(static_cast<float>(v));
  for (float v : {0.0f, -0.0f, 1e-30f, -1e-30f, 1e-10f, 0.6249999f, 0.625f, -0.625f, 88.7f, -88.7f,
                  1e30f, -1e30f}) {
    x.push_back(v);
  }
  const std::int64_t H = static_cast<std::int64_t>(x.size());
  std::vector<float> gh(3 * H, 0.0f), b(3 * H, 0.0f), gi(3 * H), h(H, 0.0f), rz(2 * H), n(H), y(H);
  for (std::int64_t j = 0; j < H; ++j) gi[j] = gi[H + j] = gi[2 * H + j] = x[j];
  GruForwardStep<float> k;
  k.gi = gi.data();
  k.b_ih = b.data();
  k.gh = gh.data();
  k.b_hh = b.data();
  k.hin = h.data();
  k.rz = rz.data();
  k.n = n.data();
  k.y = y.data();
  k.hidden = H;
  gru_forward_rows(k, 0, 1);
  double sig_err = 0.0, tanh_err = 0.0;
  auto err = [](double got, double want) {
    return std::abs(want) > 1e-30 ? std::abs(got - want) / std::abs(want) : std::abs(got - want);
  };
  for (std::int64_t j = 0; j < H; ++j) {
    const double v = x[j];
    sig_err = std::max({sig_err, err(rz[j], 1.0 / (1.0 + std::exp(-v))),
                        err(rz[H + j], 1.0 / (1.0 + std::exp(-v)))});
    tanh_err = std::max(tanh_err, err(n[j], std::tanh(v)));
    // The baseline build of the same functions (no FMA), as the "default" clone computes them.
    sig_err = std::max(sig_err, err(sigmoid_approx(x[j]), 1.0 / (1.0 + std::exp(-v))));
    tanh_err = std::max(tanh_err, err(tanh_approx(x[j]), std::tanh(v)));
  }
  std::cout << "gru products: float sigmoid max relative error " << sig_err << ", tanh " << tanh_err
            << " (" << H << " inputs)\n";
  return sig_err <= 3e-7 && tanh_err <= 3e-7;
}

}  // namespace

// The kernels' activations, then the GRU sequence and the MLP with their hand-written backwards
// against torch's modules under autograd: in double to 1e-10 (torch's products), in float to 1e-4
// (oneDNN's products where the process has them, as phasesync-train's default --gemm dnnl).
int main() {
  select_gemm("dnnl");
  bool ok = check_activations();
  ok = check_gru_sequence(torch::kFloat64, 1e-10) && ok;
  ok = check_gru_sequence(torch::kFloat32, 1e-4) && ok;
  ok = check_mlp(1e-4) && ok;
  std::cout << "gru products: " << (ok ? "OK" : "FAILED")
            << " (products: " << (gemm_uses_onednn() ? "oneDNN sgemm" : "torch") << ")\n";
  return ok ? 0 : 1;
}
