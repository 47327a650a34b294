// phasesync-train: PPO with GAE for the recurrent asymmetric actor-critic of Section VI-E, on the
// batched Bullet environment phasesync_sim::WalkEnv (issue 4; docs/training.md).
//
//   actor : 70 -> normalizer -> GRU H -> MLP (ELU) -> 6 means, learned state-independent log-std
//   critic: 139 -> normalizer -> GRU H -> MLP (ELU) -> 1
//
// Rollouts of T steps per environment; truncated BPTT over each rollout with the GRU states stored
// at its start and reset on episode ends; E epochs x M minibatches split by environments; clipped
// surrogate, clipped value loss, entropy bonus, global grad-norm clip. The actor exports as
// safetensors in the rsl_rl layout that phasesync::RecurrentActor loads.
#include <ATen/Parallel.h>
#include <dlfcn.h>
#include <malloc.h>
#include <omp.h>
#include <torch/torch.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "gru_kernels.hpp"
#include "phasesync/actor_observation.hpp"
#include "phasesync/recurrent_actor.hpp"
#include "phasesync/safetensors.hpp"
#include "phasesync_sim/walk_env.hpp"

namespace fs = std::filesystem;
using phasesync_sim::WalkEnv;

namespace {

// ------------------------------------------------------------------------------------------------
// Options

struct Options {
  std::string out = "runs/wfc";
  std::string curriculum = "wfc";
  int envs = 256;
  int threads = 2;
  int torch_threads = 2;
  int iterations = 40000;          // total target (a resumed run continues up to it)
  int curriculum_iterations = -1;  // progress = iteration / this; default WFC 10000, ACC 5000
  int steps = 24;
  int epochs = 5;
  int minibatches = 4;
  int hidden = 256;
  std::vector<int> mlp{512, 256, 128};
  double lr = -1;                  // default by curriculum: WFC 1.5e-4, ACC 2e-4
  double entropy = -1;             // default by curriculum: WFC 0.004, ACC 0.003
  std::string schedule = "fixed";  // or "adaptive" (rsl_rl's KL rule)
  double desired_kl = 0.01;
  double clip = 0.2, gamma = 0.99, lambda = 0.95;
  double value_coef = 1.0;
  double max_grad_norm = 1.0;
  double init_std = 0.3;
  int checkpoint_every = 50;
  int log_every = 1;
  std::uint64_t seed = 1;
  bool fresh = false;
  bool resume = false;
  bool smoke = false;
  bool selfcheck = false;
  bool check_gru = false;
  std::string gemm = "dnnl";  // or "torch"
  bool quiet = false;
  int bc_iterations = 0;  // behaviour-cloning warm start from the reference feed-through actions
  std::string rule = "FC";
  bool no_randomization = false;
  // The CLI binds straight to these, so their defaults are the environment's own
  // (docs/training.md, "Reference perturbations" and "High-cadence oversampling").
  phasesync_sim::PerturbationConfig perturbation{};
  phasesync_sim::CurriculumConfig curriculum_cfg{};
  double action_clip = phasesync_sim::kActionClip;  // WalkEnvConfig::action_clip
  double max_minutes = 0;  // stop (with a checkpoint) after this wall time; 0 = no limit
};

// ------------------------------------------------------------------------------------------------
// Networks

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
    const double n_old = count.item<double>();
    const double n_new = double(x.size(0));
    const double n = n_old + n_new;
    const torch::Tensor batch_mean = x.mean(0);
    const torch::Tensor batch_var = x.var(0, /*unbiased=*/false);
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

torch::nn::Sequential make_mlp(int in, const std::vector<int>& widths, int out) {
  torch::nn::Sequential s;
  int d = in;
  for (int w : widths) {
    s->push_back(torch::nn::Linear(d, w));
    s->push_back(torch::nn::ELU());
    d = w;
  }
  s->push_back(torch::nn::Linear(d, out));
  return s;
}

// ------------------------------------------------------------------------------------------------
// Matrix products. The trainer's products (the GRUs' and the MLPs', forward and backward) go
// through gemm(): oneDNN's sgemm where the process has it, else torch's (OpenBLAS). libtorch links
// oneDNN (libdnnl) itself, so the symbol is looked up at run time and nothing is added to the
// build. oneDNN picks its kernels from the CPU's instruction sets (AVX-512 on this Zen 5); OpenBLAS
// runs the kernels OPENBLAS_CORETYPE names when it is set (docs/training.md, "Threads, kernels and
// malloc"). --gemm torch keeps torch's own products; ONEDNN_MAX_CPU_ISA limits oneDNN's kernels.

using SgemmFn = int (*)(char transa, char transb, std::int64_t m, std::int64_t n, std::int64_t k,
                        float alpha, const float* a, std::int64_t lda, const float* b,
                        std::int64_t ldb, float beta, float* c, std::int64_t ldc);
SgemmFn g_sgemm = nullptr;  // dnnl_sgemm, when selected and found

// c [M, N] = op(a) op(b) + beta c, all float and contiguous (row-major); op(a) = a^T when ta, a
// then being [K, M], and likewise for b.
void gemm(const torch::Tensor& a, bool ta, const torch::Tensor& b, bool tb, torch::Tensor& c,
          float beta) {
  const std::int64_t m = c.size(0), n = c.size(1), k = ta ? a.size(0) : a.size(1);
  if (g_sgemm != nullptr && m > 0 && n > 0 && k > 0 && c.scalar_type() == torch::kFloat32) {
    TORCH_CHECK(a.is_contiguous() && b.is_contiguous() && c.is_contiguous(),
                "gemm: operands must be contiguous");
    const int status =
        g_sgemm(ta ? 'T' : 'N', tb ? 'T' : 'N', m, n, k, 1.0f, a.data_ptr<float>(), a.size(1),
                b.data_ptr<float>(), b.size(1), beta, c.data_ptr<float>(), n);
    if (status != 0) throw std::runtime_error("dnnl_sgemm failed: " + std::to_string(status));
    return;
  }
  const torch::Tensor op_a = ta ? a.t() : a, op_b = tb ? b.t() : b;
  if (beta == 0.0f) {
    torch::mm_out(c, op_a, op_b);
  } else {
    c.addmm_(op_a, op_b, beta, 1.0);
  }
}

// The number of threads torch's kernels and oneDNN's products use on the calling thread, for a
// scope. Both read OpenMP's per-thread setting (omp_get_max_threads), so a thread can run its
// kernels on fewer threads without changing anyone else's. at::get_num_threads() first runs
// torch's one-time set-up of the calling thread, which would otherwise overwrite the setting
// later. (at::init_num_threads() would run it again on every call, and each run re-creates
// torch's pthreadpool.)
class KernelThreads {
 public:
  explicit KernelThreads(int n) : previous_(at::get_num_threads()) {
    omp_set_num_threads(std::max(1, n));
  }
  ~KernelThreads() { omp_set_num_threads(previous_); }
  KernelThreads(const KernelThreads&) = delete;
  KernelThreads& operator=(const KernelThreads&) = delete;

 private:
  int previous_;
};

// One persistent thread that runs a task while its owner runs another. Persistent because torch
// sets up each new thread that calls it once, re-creating its pthreadpool: with a thread started
// per minibatch, the pool's spinning workers took 11 % of the process.
class HelperThread {
 public:
  HelperThread() : thread_([this] { loop(); }) {}
  ~HelperThread() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }
  HelperThread(const HelperThread&) = delete;
  HelperThread& operator=(const HelperThread&) = delete;

  void start(std::function<void()> task) {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      task_ = std::move(task);
      error_ = nullptr;
      done_ = false;
    }
    wake_.notify_all();
  }
  // Waits for the task; rethrows what it threw.
  void wait() {
    std::unique_lock<std::mutex> lock(mutex_);
    wake_.wait(lock, [this] { return done_; });
    if (error_) std::rethrow_exception(error_);
  }

 private:
  void loop() {
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      wake_.wait(lock, [this] { return stop_ || task_ != nullptr; });
      if (stop_) return;
      std::function<void()> task = std::move(task_);
      task_ = nullptr;
      lock.unlock();
      std::exception_ptr error;
      try {
        task();
      } catch (...) {
        error = std::current_exception();
      }
      lock.lock();
      error_ = error;
      done_ = true;
      wake_.notify_all();
    }
  }

  std::mutex mutex_;
  std::condition_variable wake_;
  std::function<void()> task_;
  std::exception_ptr error_;
  bool done_ = true, stop_ = false;
  std::thread thread_;  // last: it starts in the constructor and uses the members above
};

// x [M, K] w^T + bias (w [N, K]): the bias rows first, then the product added onto them.
torch::Tensor linear_rows(const torch::Tensor& x, const torch::Tensor& w,
                          const torch::Tensor& bias) {
  torch::Tensor out = bias.expand({x.size(0), w.size(0)}).contiguous();
  gemm(x, false, w, true, out, 1.0f);
  return out;
}

// torch::nn::Linear's function on its own parameters, with gemm() for the three products.
struct LinearFunction : torch::autograd::Function<LinearFunction> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x,
                               const torch::Tensor& w, const torch::Tensor& bias) {
    const torch::Tensor x2 = x.reshape({-1, x.size(-1)}).contiguous();
    const torch::Tensor w_c = w.contiguous();
    ctx->save_for_backward({x2, w_c});
    std::vector<std::int64_t> shape(x.sizes().begin(), x.sizes().end());
    shape.back() = w.size(0);
    return linear_rows(x2, w_c, bias).view(shape);
  }
  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad_outputs) {
    const torch::autograd::variable_list s = ctx->get_saved_variables();
    const torch::Tensor &x2 = s[0], &w = s[1];
    const torch::Tensor g = grad_outputs[0].reshape({-1, w.size(0)}).contiguous();
    torch::Tensor dx;
    if (ctx->needs_input_grad(0)) {
      std::vector<std::int64_t> shape(grad_outputs[0].sizes().begin(),
                                      grad_outputs[0].sizes().end());
      shape.back() = w.size(1);
      dx = torch::empty({g.size(0), w.size(1)}, g.options());
      gemm(g, false, w, false, dx, 0.0f);
      dx = dx.view(shape);
    }
    torch::Tensor dw = torch::empty_like(w);
    gemm(g, true, x2, false, dw, 0.0f);
    return {dx, dw, g.sum(0)};
  }
};

// The MLP of make_mlp, its Linear layers through LinearFunction.
torch::Tensor mlp_forward(torch::nn::Sequential& mlp, torch::Tensor x) {
  for (std::size_t i = 0; i < mlp->size(); ++i) {
    if (auto* lin = mlp->ptr(i)->as<torch::nn::Linear>()) {
      x = LinearFunction::apply(x, lin->weight, lin->bias);
    } else {
      x = mlp->ptr(i)->as<torch::nn::ELU>()->forward(x);
    }
  }
  return x;
}

// The GRU over a whole sequence with its backward written out (issue 17, item 3). The cell is
// torch::nn::GRU's (gates r, z, n; h' = n + z (h - n)) on the module's own parameters. What it
// saves over autograd:
//   - the input projection of all T steps is one product, and so are the weight gradients: the
//     gradients of W_ih and W_hh are one [3H, T*B] x [T*B, in] product each, where autograd
//     formed and summed T products with an inner dimension of B;
//   - each step is one product and one fused pass over its rows (gru_kernels.hpp) that writes the
//     gates into preallocated [T, ...] buffers: no temporaries, no graph nodes, no zero-filled
//     chunk gradients, and one parallel region where torch's operations took nine (eight back).
// masks[t] [B, 1] multiplies the state before step t (episode ends).
struct GruSequenceFunction : torch::autograd::Function<GruSequenceFunction> {
  // x [T, B, in], h0 [B, H], masks [T, B, 1] -> outputs [T, B, H].
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x,
                               const torch::Tensor& h0, const torch::Tensor& masks_in,
                               const torch::Tensor& w_ih, const torch::Tensor& w_hh,
                               const torch::Tensor& b_ih, const torch::Tensor& b_hh) {
    const std::int64_t T = x.size(0), B = x.size(1), H = w_hh.size(1);
    const torch::Tensor x2 = x.reshape({T * B, x.size(2)}).contiguous();
    const torch::Tensor masks = masks_in.contiguous();
    const torch::TensorOptions f = x.options();
    torch::Tensor gi = torch::empty({T * B, 3 * H}, f);  // x W_ih^T; the kernel adds b_ih
    gemm(x2, false, w_ih, true, gi, 0.0f);
    gi = gi.view({T, B, 3 * H});
    torch::Tensor hin = torch::empty({T, B, H}, f);     // the (masked) state entering step t
    torch::Tensor gh = torch::empty({T, B, 3 * H}, f);  // h W_hh^T; its n third + b_hn
    torch::Tensor rz = torch::empty({T, B, 2 * H}, f);  // the gates r and z
    torch::Tensor n = torch::empty({T, B, H}, f);       // the candidate n
    torch::Tensor y = torch::empty({T, B, H}, f);
    torch::Tensor hin_0 = hin[0];
    torch::mul_out(hin_0, h0, masks[0]);
    AT_DISPATCH_FLOATING_TYPES(x.scalar_type(), "gru_forward", [&] {
      const torch::Tensor b_ih_c = b_ih.contiguous(), b_hh_c = b_hh.contiguous();
      for (std::int64_t t = 0; t < T; ++t) {
        torch::Tensor gh_t = gh[t];
        gemm(hin[t], false, w_hh, true, gh_t, 0.0f);
        phasesync_train::GruForwardStep<scalar_t> k;
        k.gi = gi[t].data_ptr<scalar_t>();
        k.b_ih = b_ih_c.data_ptr<scalar_t>();
        k.gh = gh_t.data_ptr<scalar_t>();
        k.b_hh = b_hh_c.data_ptr<scalar_t>();
        k.hin = hin[t].data_ptr<scalar_t>();
        k.rz = rz[t].data_ptr<scalar_t>();
        k.n = n[t].data_ptr<scalar_t>();
        k.y = y[t].data_ptr<scalar_t>();
        if (t + 1 < T) {
          k.next_mask = masks[t + 1].data_ptr<scalar_t>();
          k.next_hin = hin[t + 1].data_ptr<scalar_t>();
        }
        k.hidden = H;
        at::parallel_for(0, B, kGruRowGrain, [&k](std::int64_t b0, std::int64_t b1) {
          phasesync_train::gru_forward_rows(k, b0, b1);
        });
      }
    });
    ctx->save_for_backward({x2, masks, w_ih, w_hh, hin, gh, rz, n});
    return y;
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad_outputs) {
    const torch::autograd::variable_list s = ctx->get_saved_variables();
    const torch::Tensor &x2 = s[0], &masks = s[1], &w_ih = s[2], &w_hh = s[3], &hin = s[4],
                        &gh = s[5], &rz = s[6], &n = s[7];
    const std::int64_t T = hin.size(0), B = hin.size(1), H = hin.size(2);
    const torch::Tensor dy = grad_outputs[0].contiguous();
    torch::Tensor dgh = torch::empty({T, B, 3 * H}, hin.options());  // d gh
    torch::Tensor dgi = torch::empty({T, B, 3 * H}, hin.options());  // d gi
    torch::Tensor dh = torch::empty({B, H}, hin.options());  // d of the state entering step t
    AT_DISPATCH_FLOATING_TYPES(hin.scalar_type(), "gru_backward", [&] {
      for (std::int64_t t = T - 1; t >= 0; --t) {
        torch::Tensor dgh_t = dgh[t];
        phasesync_train::GruBackwardStep<scalar_t> k;
        k.dy = dy[t].data_ptr<scalar_t>();
        k.dh = dh.data_ptr<scalar_t>();
        if (t + 1 < T) k.next_mask = masks[t + 1].data_ptr<scalar_t>();
        k.hin = hin[t].data_ptr<scalar_t>();
        k.rz = rz[t].data_ptr<scalar_t>();
        k.n = n[t].data_ptr<scalar_t>();
        k.gh = gh[t].data_ptr<scalar_t>();
        k.dgh = dgh_t.data_ptr<scalar_t>();
        k.dgi = dgi[t].data_ptr<scalar_t>();
        k.hidden = H;
        at::parallel_for(0, B, kGruRowGrain, [&k](std::int64_t b0, std::int64_t b1) {
          phasesync_train::gru_backward_rows(k, b0, b1);
        });
        gemm(dgh_t, false, w_hh, false, dh, 1.0f);
      }
    });
    const torch::Tensor dh0 = dh * masks[0];
    const torch::Tensor dgh2 = dgh.view({T * B, 3 * H});
    const torch::Tensor dgi2 = dgi.view({T * B, 3 * H});
    torch::Tensor dx;
    if (ctx->needs_input_grad(0)) {
      dx = torch::empty({T * B, x2.size(1)}, x2.options());
      gemm(dgi2, false, w_ih, false, dx, 0.0f);
      dx = dx.view({T, B, x2.size(1)});
    }
    torch::Tensor dw_ih = torch::empty_like(w_ih), dw_hh = torch::empty_like(w_hh);
    gemm(dgi2, true, x2, false, dw_ih, 0.0f);
    gemm(dgh2, true, hin.view({T * B, H}), false, dw_hh, 0.0f);
    return {dx, dh0, torch::Tensor(), dw_ih, dw_hh, dgi2.sum(0), dgh2.sum(0)};
  }

  // Rows per task of the step kernels: 8 rows of H = 256 are 8 KB of each input.
  static constexpr std::int64_t kGruRowGrain = 8;
};

struct ActorCriticImpl : torch::nn::Module {
  ActorCriticImpl(int actor_in, int critic_in, int actions, int hidden, const std::vector<int>& mlp,
                  double init_std)
      : hidden_size(hidden), mlp_widths(mlp) {
    actor_norm = register_module("actor_norm", Normalizer(actor_in));
    critic_norm = register_module("critic_norm", Normalizer(critic_in));
    actor_rnn =
        register_module("actor_rnn", torch::nn::GRU(torch::nn::GRUOptions(actor_in, hidden)));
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
  // One step: x [B, in] (normalized), h [1, B, H] -> (output [B, H], new h).
  static std::pair<torch::Tensor, torch::Tensor> gru_step(torch::nn::GRU& rnn,
                                                          const torch::Tensor& x,
                                                          const torch::Tensor& h) {
    auto [y, hn] = rnn->forward(x.unsqueeze(0), h);
    return {y.squeeze(0), hn};
  }
  // The GRU over a whole sequence x [T, B, in] from h [1, B, H], the state multiplied by
  // masks[t] [B, 1] before step t (episode ends); returns the outputs [T, B, H]
  // (GruSequenceFunction).
  static torch::Tensor gru_sequence(torch::nn::GRU& rnn, const torch::Tensor& x,
                                    const torch::Tensor& h, const torch::Tensor& masks) {
    const auto params = rnn->named_parameters();
    return GruSequenceFunction::apply(x, h.squeeze(0), masks, params["weight_ih_l0"].contiguous(),
                                      params["weight_hh_l0"].contiguous(), params["bias_ih_l0"],
                                      params["bias_hh_l0"]);
  }
  // One step of the GRU for the rollout, x [B, in] and h [1, B, H] -> (output [B, H], new h):
  // the same cell and products as gru_sequence (no episode mask; the caller applies it).
  static std::pair<torch::Tensor, torch::Tensor> gru_rollout_step(torch::nn::GRU& rnn,
                                                                  const torch::Tensor& x,
                                                                  const torch::Tensor& h) {
    const torch::Tensor y =
        gru_sequence(rnn, x.unsqueeze(0), h, torch::ones({1, x.size(0), 1}, x.options()))
            .squeeze(0);
    return {y, y.unsqueeze(0)};
  }
  torch::Tensor std() const { return torch::exp(log_std).clamp_min(1e-3); }

  int hidden_size;
  std::vector<int> mlp_widths;
  Normalizer actor_norm{nullptr}, critic_norm{nullptr};
  torch::nn::GRU actor_rnn{nullptr}, critic_rnn{nullptr};
  torch::nn::Sequential actor{nullptr}, critic{nullptr};
  torch::Tensor log_std;
};
TORCH_MODULE(ActorCritic);

// Largest |a - b| over the largest |b|, printed under `name`; false when above tol.
bool close_enough(const std::string& name, const torch::Tensor& a, const torch::Tensor& b,
                  double tol) {
  const double rel = ((a.to(torch::kFloat64) - b.to(torch::kFloat64)).abs().max() /
                      b.to(torch::kFloat64).abs().max().clamp_min(1e-300))
                         .item<double>();
  std::cout << "check-gru: " << name << " max relative difference " << rel << "\n";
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
      y = ActorCriticImpl::gru_sequence(rnn, x, h0.unsqueeze(0), masks);
    } else {
      std::vector<torch::Tensor> ys;
      torch::Tensor h = h0.unsqueeze(0);
      for (std::int64_t t = 0; t < T; ++t) {
        auto [yt, hn] = ActorCriticImpl::gru_step(rnn, x[t], h * masks[t].unsqueeze(0));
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
  phasesync_train::GruForwardStep<float> k;
  k.gi = gi.data();
  k.b_ih = b.data();
  k.gh = gh.data();
  k.b_hh = b.data();
  k.hin = h.data();
  k.rz = rz.data();
  k.n = n.data();
  k.y = y.data();
  k.hidden = H;
  phasesync_train::gru_forward_rows(k, 0, 1);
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
    sig_err =
        std::max(sig_err, err(phasesync_train::sigmoid_approx(x[j]), 1.0 / (1.0 + std::exp(-v))));
    tanh_err = std::max(tanh_err, err(phasesync_train::tanh_approx(x[j]), std::tanh(v)));
  }
  std::cout << "check-gru: float sigmoid max relative error " << sig_err << ", tanh " << tanh_err
            << " (" << H << " inputs)\n";
  return sig_err <= 3e-7 && tanh_err <= 3e-7;
}

// --check-gru: the kernels' activations (above), then the GRU sequence and the MLP with their
// hand-written backwards against torch's modules under autograd: in double to 1e-10 (torch's
// products), in float to 1e-4 (the products --gemm selects, oneDNN's by default).
bool check_products() {
  bool ok = check_activations();
  ok = check_gru_sequence(torch::kFloat64, 1e-10) && ok;
  ok = check_gru_sequence(torch::kFloat32, 1e-4) && ok;
  ok = check_mlp(1e-4) && ok;
  std::cout << "check-gru: " << (ok ? "OK" : "FAILED")
            << " (products: " << (g_sgemm != nullptr ? "oneDNN sgemm" : "torch") << ")\n";
  return ok;
}

torch::Tensor gaussian_log_prob(const torch::Tensor& a, const torch::Tensor& mu,
                                const torch::Tensor& sigma) {
  const torch::Tensor z = (a - mu) / sigma;
  return (-0.5 * z * z - torch::log(sigma) - 0.5 * std::log(2.0 * M_PI)).sum(-1);
}

// ------------------------------------------------------------------------------------------------
// Conversions between the environment's Eigen matrices (column-major, double) and tensors.

// Each conversion reads the Eigen buffer in place (from_blob) and writes the float tensor in one
// pass: converting first and making the transpose contiguous afterwards copied twice.
torch::Tensor to_tensor(const Eigen::MatrixXd& m) {
  torch::Tensor t = torch::empty({m.rows(), m.cols()}, torch::kFloat32);
  t.copy_(
      torch::from_blob(const_cast<double*>(m.data()), {m.cols(), m.rows()}, torch::kFloat64).t());
  return t;
}
torch::Tensor to_tensor(const Eigen::VectorXd& v) {
  return torch::from_blob(const_cast<double*>(v.data()), {v.size()}, torch::kFloat64)
      .to(torch::kFloat32);
}
torch::Tensor to_tensor(const Eigen::VectorXi& v) {
  return torch::from_blob(const_cast<int*>(v.data()), {v.size()}, torch::kInt32)
      .to(torch::kFloat32);
}
// Writes t [N, K] into m (resized to N x K): the tensor is read through a column-major view of
// m's own buffer, so the float-to-double conversion and the transpose are one copy.
void to_eigen(const torch::Tensor& t, Eigen::MatrixXd& m) {
  m.resize(t.size(0), t.size(1));
  torch::from_blob(m.data(), {m.cols(), m.rows()}, torch::kFloat64).t().copy_(t);
}

// ------------------------------------------------------------------------------------------------
// Export in the rsl_rl layout (docs/policy-format.md) and the self-check against RecurrentActor.

std::vector<double> values_of(const torch::Tensor& t) {
  const torch::Tensor c = t.detach().to(torch::kFloat64).contiguous();
  return std::vector<double>(c.data_ptr<double>(), c.data_ptr<double>() + c.numel());
}
std::vector<std::int64_t> shape_of(const torch::Tensor& t) {
  return std::vector<std::int64_t>(t.sizes().begin(), t.sizes().end());
}

// Inputs that never varied in training (WFC holds the three amplitude scales at 1) have a running
// std of 0, so (x - mean) / (std + 1e-2) would turn a 0.15 amplitude change at deployment into an
// input of 15, far outside anything the network saw (the first WFC run fell in 262 of 357 grid
// trials that way). Their exported std is set to kPinnedStd instead: the policy then sees those
// inputs at their training value. The training normalizer itself is left as it is; an input that
// starts varying later (ACC) is normalized as usual. docs/training.md, "Constant inputs".
constexpr double kConstantInputStd = 1e-6;
constexpr double kPinnedStd = 1e6;
torch::Tensor pinned_std(const torch::Tensor& sd) {
  return torch::where(sd < kConstantInputStd, torch::full_like(sd, kPinnedStd), sd);
}

bool export_actor(ActorCritic& net, const std::string& path,
                  const std::vector<std::pair<std::string, std::string>>& metadata,
                  std::string* error) {
  std::vector<phasesync::TensorToSave> tensors;
  auto add = [&tensors](const std::string& name, const torch::Tensor& t) {
    tensors.push_back({name, shape_of(t), values_of(t), phasesync::TensorDType::F32});
  };
  add("memory_a.rnn.weight_ih_l0", net->actor_rnn->named_parameters()["weight_ih_l0"]);
  add("memory_a.rnn.weight_hh_l0", net->actor_rnn->named_parameters()["weight_hh_l0"]);
  add("memory_a.rnn.bias_ih_l0", net->actor_rnn->named_parameters()["bias_ih_l0"]);
  add("memory_a.rnn.bias_hh_l0", net->actor_rnn->named_parameters()["bias_hh_l0"]);
  for (std::size_t i = 0; i < net->actor->size(); i += 2) {
    auto lin = net->actor->ptr(i)->as<torch::nn::Linear>();
    add("actor." + std::to_string(i) + ".weight", lin->weight);
    add("actor." + std::to_string(i) + ".bias", lin->bias);
  }
  add("actor_obs_normalizer._mean", net->actor_norm->mean.unsqueeze(0));
  add("actor_obs_normalizer._std", pinned_std(net->actor_norm->std_dev()).unsqueeze(0));
  add("std", net->std());
  const std::string tmp = path + ".tmp";
  if (!phasesync::save_safetensors(tmp, tensors, error, metadata)) return false;
  fs::rename(tmp, path);
  return true;
}

// Runs the libtorch actor (mean action, clipped to `action_clip`) and RecurrentActor<double> loaded
// from `path` on the same observation sequences; returns the largest absolute difference (infinite
// when the file does not carry the same bound).
double selfcheck_export(ActorCritic& net, const std::string& path, double action_clip, int steps,
                        std::uint64_t seed, std::string* error, double* max_abs_action = nullptr) {
  phasesync::RecurrentActor<double> actor;
  if (!actor.load(path, error)) return std::numeric_limits<double>::infinity();
  if (actor.action_clip() != action_clip) {
    if (error != nullptr) {
      *error = path + ": metadata action_clip " + std::to_string(actor.action_clip()) +
               ", trained with " + std::to_string(action_clip);
    }
    return std::numeric_limits<double>::infinity();
  }
  torch::NoGradGuard ng;
  torch::manual_seed(seed);
  const int dim = WalkEnv::kActorObsDim;
  torch::Tensor h = torch::zeros({1, 1, net->hidden_size});
  const torch::Tensor mean = net->actor_norm->mean;
  const torch::Tensor sd = net->actor_norm->std_dev();
  double worst = 0;
  phasesync::VectorX<double> obs(dim), action(WalkEnv::kActionDim);
  for (int k = 0; k < steps; ++k) {
    const torch::Tensor x = mean + sd * torch::randn({dim}) * 1.5;
    auto [y, hn] =
        ActorCriticImpl::gru_step(net->actor_rnn, net->actor_norm->normalize(x).unsqueeze(0), h);
    h = hn;
    const torch::Tensor mu = net->actor->forward(y).clamp(-action_clip, action_clip).squeeze(0);
    const std::vector<double> xv = values_of(x);
    for (int i = 0; i < dim; ++i) obs[i] = xv[std::size_t(i)];
    if (phasesync::is_error(actor.act(obs, action))) {
      if (error) *error = "RecurrentActor::act failed";
      return std::numeric_limits<double>::infinity();
    }
    const std::vector<double> mv = values_of(mu);
    for (int i = 0; i < WalkEnv::kActionDim; ++i) {
      worst = std::max(worst, std::fabs(mv[std::size_t(i)] - action[i]));
      if (max_abs_action) *max_abs_action = std::max(*max_abs_action, std::fabs(action[i]));
    }
  }
  return worst;
}

// ------------------------------------------------------------------------------------------------
// Checkpoints: model.pt (parameters and normalizer buffers), optim.pt, state.txt, in one
// generation directory <dir>/gen-<iteration>/, and the symlink <dir>/current naming the complete
// one. A save writes a new generation, then replaces `current` with one rename (atomic), then
// deletes the older generations; a kill at any point leaves `current` on the old or on the new
// generation, never on a mix of the two. (A checkpoint of the earlier layout, the three files in
// <dir> itself, still loads.)

struct TrainState {
  long iteration = 0;
  long samples = 0;
  double wall_s = 0;
  double lr = 0;
};

void save_checkpoint(const fs::path& dir, ActorCritic& net, torch::optim::Adam& opt,
                     const TrainState& st) {
  fs::create_directories(dir);
  const std::string gen = "gen-" + std::to_string(st.iteration);
  const fs::path tmp = dir / (gen + ".tmp");
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  torch::save(net, (tmp / "model.pt").string());
  torch::save(opt, (tmp / "optim.pt").string());
  {
    std::ofstream f(tmp / "state.txt");
    f << std::setprecision(17) << "iteration " << st.iteration << "\nsamples " << st.samples
      << "\nwall_s " << st.wall_s << "\nlr " << st.lr << "\n";
    f.close();
    if (!f) throw std::runtime_error("cannot write " + (tmp / "state.txt").string());
  }
  // A second save of the same iteration gets a fresh name: the generation `current` names is
  // never written to.
  fs::path final_dir = dir / gen;
  for (int k = 1; fs::exists(final_dir); ++k) final_dir = dir / (gen + "." + std::to_string(k));
  fs::rename(tmp, final_dir);
  const fs::path link_tmp = dir / "current.tmp";
  fs::remove(link_tmp);
  fs::create_directory_symlink(final_dir.filename(), link_tmp);
  fs::rename(link_tmp, dir / "current");  // the switch: atomic replace of the symlink
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    const bool generation = name.rfind("gen-", 0) == 0;
    const bool legacy = name == "model.pt" || name == "optim.pt" || name == "state.txt";
    if ((generation && name != final_dir.filename().string()) || legacy) fs::remove_all(e.path());
  }
}

bool load_checkpoint(const fs::path& dir_or_run, ActorCritic& net, torch::optim::Adam& opt,
                     TrainState& st) {
  const fs::path dir =
      fs::exists(dir_or_run / "current") ? fs::path(dir_or_run / "current") : dir_or_run;
  if (!fs::exists(dir / "state.txt") || !fs::exists(dir / "model.pt")) return false;
  torch::load(net, (dir / "model.pt").string());
  torch::load(opt, (dir / "optim.pt").string());
  std::ifstream f(dir / "state.txt");
  std::string key;
  while (f >> key) {
    if (key == "iteration")
      f >> st.iteration;
    else if (key == "samples")
      f >> st.samples;
    else if (key == "wall_s")
      f >> st.wall_s;
    else if (key == "lr")
      f >> st.lr;
  }
  return true;
}

void set_lr(torch::optim::Adam& opt, double lr) {
  for (auto& g : opt.param_groups()) static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
}

// ------------------------------------------------------------------------------------------------
// The trainer

// CPU time of the process, all threads (on a shared machine the wall time of a phase says more
// about the other jobs than about the trainer).
double process_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

struct IterationLog {
  double mean_reward = 0;
  std::array<double, phasesync_sim::kNumRewardTerms> terms{};
  double episode_length = 0, episode_return = 0, fall_rate = 0, tracking_rate = 0, timeout_rate = 0;
  long episodes = 0;
  double policy_loss = 0, value_loss = 0, entropy = 0, kl = 0, bc_loss = 0;
  double collect_s = 0, learn_s = 0, env_s = 0, gae_s = 0;
  // CPU seconds of the whole process (every thread): rollout, of it the environment, and update.
  double rollout_cpu_s = 0, env_cpu_s = 0, learn_cpu_s = 0;
};

class Trainer {
 public:
  Trainer(const Options& o, const phasesync_sim::WalkEnvConfig& env_cfg)
      : opt_(o),
        env_(env_cfg),
        net_(WalkEnv::kActorObsDim, WalkEnv::kCriticObsDim, WalkEnv::kActionDim, o.hidden, o.mlp,
             o.init_std),
        adam_(net_->parameters(), torch::optim::AdamOptions(o.lr)) {
    state_.lr = o.lr;
    const int n = env_.num_envs();
    h_actor_ = torch::zeros({1, n, o.hidden});
    h_critic_ = torch::zeros({1, n, o.hidden});
  }

  ActorCritic& net() { return net_; }
  torch::optim::Adam& adam() { return adam_; }
  TrainState& state() { return state_; }
  const TrainState& state() const { return state_; }
  WalkEnv& env() { return env_; }

  void start() {
    env_.set_curriculum_progress(progress());
    env_.reset_all();
    h_actor_.zero_();
    h_critic_.zero_();
  }

  double progress() const {
    return std::min(1.0, double(state_.iteration) / std::max(1, opt_.curriculum_iterations));
  }

  // One PPO iteration (or a behaviour-cloning iteration when bc is true): collect T steps of every
  // environment, compute the advantages, learn, and log.
  IterationLog iterate(bool bc) {
    IterationLog log;
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = process_cpu_s();
    env_.set_curriculum_progress(progress());
    net_->train();
    Rollout r = collect(bc, log);
    const auto t1 = std::chrono::steady_clock::now();
    const double c1 = process_cpu_s();
    advantages(r);
    const auto t2 = std::chrono::steady_clock::now();
    const double c2 = process_cpu_s();
    learn(r, bc, log);
    const auto t3 = std::chrono::steady_clock::now();
    log.rollout_cpu_s = c1 - c0;
    log.learn_cpu_s = process_cpu_s() - c2;
    // collect_s (log.csv) keeps its meaning, rollout and GAE; the printed line splits them.
    log.collect_s = std::chrono::duration<double>(t2 - t0).count();
    log.gae_s = std::chrono::duration<double>(t2 - t1).count();
    log.learn_s = std::chrono::duration<double>(t3 - t2).count();
    finish_log(r, log);
    return log;
  }

 private:
  // One rollout: per step t the normalized observations, actions, their log-probabilities and
  // the means that drew them, values, rewards, dones and the behaviour-cloning targets; then the
  // stacked tensors learning uses.
  struct Rollout {
    std::vector<torch::Tensor> obs_a, obs_c, act, logp, val, rew, done, mu_old, target;
    torch::Tensor h_a0, h_c0, sigma_old;
    double reward_sum = 0;
    Eigen::VectorXd term_sum;
    torch::Tensor values, returns, adv, masks, OA, OC, ACT, LOGP, MU, TGT;
  };

  Rollout collect(bool bc, IterationLog& log) {
    const int T = opt_.steps, N = env_.num_envs(), A = WalkEnv::kActionDim;
    const std::size_t steps = std::size_t(T);
    Rollout r;
    for (auto* v :
         {&r.obs_a, &r.obs_c, &r.act, &r.logp, &r.val, &r.rew, &r.done, &r.mu_old, &r.target}) {
      v->resize(steps);
    }
    r.h_a0 = h_actor_.clone();
    r.h_c0 = h_critic_.clone();
    r.term_sum = Eigen::VectorXd::Zero(phasesync_sim::kNumRewardTerms);
    torch::NoGradGuard ng;
    r.sigma_old = net_->std().detach().clone();
    const torch::Tensor& sigma_old = r.sigma_old;
    for (int t = 0; t < T; ++t) {
      const std::size_t i = std::size_t(t);
      const torch::Tensor xa_raw = to_tensor(env_.actor_obs());
      const torch::Tensor xc_raw = to_tensor(env_.critic_obs());
      net_->actor_norm->update(xa_raw);
      net_->critic_norm->update(xc_raw);
      const torch::Tensor xa = net_->actor_norm->normalize(xa_raw);
      const torch::Tensor xc = net_->critic_norm->normalize(xc_raw);
      auto [ya, ha] = ActorCriticImpl::gru_rollout_step(net_->actor_rnn, xa, h_actor_);
      auto [yc, hc] = ActorCriticImpl::gru_rollout_step(net_->critic_rnn, xc, h_critic_);
      h_actor_ = ha;
      h_critic_ = hc;
      const torch::Tensor mu = mlp_forward(net_->actor, ya);
      const torch::Tensor v = mlp_forward(net_->critic, yc).squeeze(-1);
      torch::Tensor a = mu + sigma_old * torch::randn_like(mu);
      // Behaviour cloning target: the reference feed-through action (q_ref - q0) / 0.5, i.e.
      // the first six raw observation entries divided by the action scale, within the bound.
      const double bound = env_.config().action_clip;
      const torch::Tensor ft =
          (xa_raw.slice(1, 0, A) / env_.config().action_scale_rad).clamp(-bound, bound);
      if (bc) a = ft + sigma_old * torch::randn_like(mu);
      r.obs_a[i] = xa;
      r.obs_c[i] = xc;
      r.act[i] = a;
      r.mu_old[i] = mu;
      r.target[i] = ft;
      r.logp[i] = gaussian_log_prob(a, mu, sigma_old);
      r.val[i] = v;
      const auto te0 = std::chrono::steady_clock::now();
      const double ce0 = process_cpu_s();
      to_eigen(a, actions_);
      env_.step(actions_);
      log.env_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - te0).count();
      log.env_cpu_s += process_cpu_s() - ce0;
      torch::Tensor rw = to_tensor(env_.rewards());
      const torch::Tensor d = to_tensor(env_.dones());
      const torch::Tensor tr = to_tensor(env_.truncated());
      r.reward_sum += rw.sum().item<double>();
      r.term_sum += env_.reward_terms().colwise().sum().transpose();
      rw = rw + opt_.gamma * v * tr;  // time-out bootstrap (rsl_rl)
      r.rew[i] = rw;
      r.done[i] = d;
      const torch::Tensor keep = (1.0 - d).view({1, N, 1});
      h_actor_ = h_actor_ * keep;
      h_critic_ = h_critic_ * keep;
    }
    return r;
  }

  // Bootstrap value, GAE, normalized advantages and the stacked rollout.
  void advantages(Rollout& r) {
    const int T = opt_.steps, N = env_.num_envs();
    torch::Tensor last_value;
    {
      torch::NoGradGuard ng;
      const torch::Tensor xc = net_->critic_norm->normalize(to_tensor(env_.critic_obs()));
      auto [yc, hc] = ActorCriticImpl::gru_rollout_step(net_->critic_rnn, xc, h_critic_);
      last_value = mlp_forward(net_->critic, yc).squeeze(-1);
    }
    r.values = torch::stack(r.val);  // [T, N]
    const torch::Tensor rewards = torch::stack(r.rew);
    const torch::Tensor dones = torch::stack(r.done);
    torch::Tensor adv = torch::zeros({T, N});
    {
      torch::Tensor gae = torch::zeros({N});
      for (int t = T - 1; t >= 0; --t) {
        const torch::Tensor next_v = t == T - 1 ? last_value : r.values[t + 1];
        const torch::Tensor nonterminal = 1.0 - dones[t];
        const torch::Tensor delta = rewards[t] + opt_.gamma * next_v * nonterminal - r.values[t];
        gae = delta + opt_.gamma * opt_.lambda * nonterminal * gae;
        adv[t] = gae;
      }
    }
    r.returns = adv + r.values;
    r.adv = (adv - adv.mean()) / (adv.std() + 1e-8);
    r.OA = torch::stack(r.obs_a);
    r.OC = torch::stack(r.obs_c);
    r.ACT = torch::stack(r.act);
    r.LOGP = torch::stack(r.logp);
    r.MU = torch::stack(r.mu_old);
    r.TGT = torch::stack(r.target);
    // masks[t] multiplies the hidden state entering step t: 0 after an episode ended at t - 1.
    r.masks = torch::cat({torch::ones({1, N}), 1.0 - dones.slice(0, 0, T - 1)}, 0).unsqueeze(-1);
  }

  // Learning: epochs x minibatches split by environments; truncated BPTT from the GRU states at
  // the rollout's start.
  void learn(const Rollout& r, bool bc, IterationLog& log) {
    const int N = env_.num_envs();
    const int M = std::max(1, std::min(opt_.minibatches, N));
    long updates = 0;
    for (int epoch = 0; epoch < opt_.epochs; ++epoch) {
      const torch::Tensor perm = torch::randperm(N, torch::kLong);
      for (int m = 0; m < M; ++m) {
        const long lo = long(m) * N / M, hi = long(m + 1) * N / M;
        const torch::Tensor idx = perm.slice(0, lo, hi);
        adam_.zero_grad();
        if (bc) {
          bc_loss(r, idx, log).backward();
        } else {
          actor_and_critic_gradients(r, idx, log);
        }
        torch::nn::utils::clip_grad_norm_(net_->parameters(), opt_.max_grad_norm);
        adam_.step();
        ++updates;
      }
    }
    const double u = double(std::max(1L, updates));
    log.policy_loss /= u;
    log.value_loss /= u;
    log.entropy /= u;
    log.kl /= u;
    log.bc_loss /= u;
  }

  // The gradients of the PPO loss (policy + value_coef value - entropy_coef entropy) for one
  // minibatch. The actor's terms and the critic's depend on disjoint parameters, so each backward
  // pass gives its parameters exactly the gradient of the whole loss. The two run side by side
  // (actor_and_critic): two independent streams of kernels, one core each, in place of one
  // stream whose every operation is split across the cores and joined again (issue 17, item 3).
  void actor_and_critic_gradients(const Rollout& r, const torch::Tensor& idx, IterationLog& log) {
    const torch::Tensor mk = r.masks.index_select(1, idx);
    const auto critic = [&] {
      const torch::Tensor yc = ActorCriticImpl::gru_sequence(
          net_->critic_rnn, r.OC.index_select(1, idx), r.h_c0.index_select(1, idx), mk);
      critic_loss(r, idx, yc, log).backward();
    };
    const auto actor = [&] { actor_loss(r, idx, replay_actor(r, idx, mk), log).backward(); };
    actor_and_critic(actor, critic);
  }

  // Runs `critic` on the helper thread while `actor` runs on this one, each with half the torch
  // threads, when there are two or more; else one after the other. The helper's task runs in
  // this thread's grad mode (a per-thread setting).
  void actor_and_critic(const std::function<void()>& actor, const std::function<void()>& critic) {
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
  torch::Tensor replay_actor(const Rollout& r, const torch::Tensor& idx, const torch::Tensor& mk) {
    const torch::Tensor ya = ActorCriticImpl::gru_sequence(
        net_->actor_rnn, r.OA.index_select(1, idx), r.h_a0.index_select(1, idx), mk);
    return mlp_forward(net_->actor, ya);
  }

  torch::Tensor bc_loss(const Rollout& r, const torch::Tensor& idx, IterationLog& log) {
    const torch::Tensor mu = replay_actor(r, idx, r.masks.index_select(1, idx));
    const torch::Tensor l = (mu - r.TGT.index_select(1, idx)).pow(2).mean();
    log.bc_loss += l.item<double>();
    return l;
  }

  // The actor's part of the PPO loss: the clipped surrogate less the entropy bonus. The KL to the
  // rollout's policy adapts the learning rate with --schedule adaptive (rsl_rl's rule).
  torch::Tensor actor_loss(const Rollout& r, const torch::Tensor& idx, const torch::Tensor& mu,
                           IterationLog& log) {
    const torch::Tensor sigma = net_->std();
    const torch::Tensor a_mb = r.ACT.index_select(1, idx);
    const torch::Tensor lp = gaussian_log_prob(a_mb, mu, sigma);
    const torch::Tensor ratio = torch::exp(lp - r.LOGP.index_select(1, idx));
    const torch::Tensor adv_mb = r.adv.index_select(1, idx);
    const torch::Tensor surr =
        -torch::min(ratio * adv_mb, torch::clamp(ratio, 1.0 - opt_.clip, 1.0 + opt_.clip) * adv_mb);
    const torch::Tensor policy_loss = surr.mean();
    const torch::Tensor entropy = (0.5 + 0.5 * std::log(2.0 * M_PI) + torch::log(sigma)).sum();
    log.policy_loss += policy_loss.item<double>();
    log.entropy += entropy.item<double>();
    {
      torch::NoGradGuard ng;
      const torch::Tensor mu_o = r.MU.index_select(1, idx);
      const torch::Tensor& sigma_old = r.sigma_old;
      const torch::Tensor kl =
          (torch::log(sigma / sigma_old) +
           (sigma_old.pow(2) + (mu_o - mu).pow(2)) / (2.0 * sigma.pow(2)) - 0.5)
              .sum(-1)
              .mean();
      const double k = kl.item<double>();
      log.kl += k;
      if (opt_.schedule == "adaptive") {
        if (k > 2.0 * opt_.desired_kl)
          state_.lr = std::max(1e-5, state_.lr / 1.5);
        else if (k < 0.5 * opt_.desired_kl && k > 0)
          state_.lr = std::min(1e-2, state_.lr * 1.5);
        set_lr(adam_, state_.lr);
      }
    }
    return policy_loss - opt_.entropy * entropy;
  }

  // The critic's part of the PPO loss: value_coef times the clipped value loss.
  torch::Tensor critic_loss(const Rollout& r, const torch::Tensor& idx, const torch::Tensor& yc,
                            IterationLog& log) {
    const torch::Tensor v = mlp_forward(net_->critic, yc).squeeze(-1);
    const torch::Tensor ret_mb = r.returns.index_select(1, idx);
    const torch::Tensor v_old = r.values.index_select(1, idx);
    const torch::Tensor v_clip = v_old + (v - v_old).clamp(-opt_.clip, opt_.clip);
    const torch::Tensor value_loss =
        torch::max((v - ret_mb).pow(2), (v_clip - ret_mb).pow(2)).mean();
    log.value_loss += value_loss.item<double>();
    return opt_.value_coef * value_loss;
  }

  // Rewards per step, reward terms, episode statistics; the iteration and sample counters.
  void finish_log(const Rollout& r, IterationLog& log) {
    const int T = opt_.steps, N = env_.num_envs();
    log.mean_reward = r.reward_sum / double(T * N);
    for (int k = 0; k < phasesync_sim::kNumRewardTerms; ++k)
      log.terms[std::size_t(k)] = r.term_sum[k] / double(T * N);
    const phasesync_sim::EpisodeStats es = env_.take_episode_stats();
    log.episodes = es.episodes;
    log.episode_length = es.mean_length_steps();
    log.episode_return = es.mean_return();
    log.fall_rate = es.fall_rate();
    if (es.episodes > 0) {
      log.tracking_rate = double(es.tracking_resets) / double(es.episodes);
      log.timeout_rate = double(es.timeouts) / double(es.episodes);
    }
    ++state_.iteration;
    state_.samples += long(T) * N;
    state_.wall_s += log.collect_s + log.learn_s;
  }

  Options opt_;
  WalkEnv env_;
  ActorCritic net_;
  torch::optim::Adam adam_;
  TrainState state_;
  torch::Tensor h_actor_, h_critic_;
  HelperThread helper_;      // the critic's half of each update (actor_and_critic_gradients)
  Eigen::MatrixXd actions_;  // the step's actions, reused so that no step allocates them
};

// ------------------------------------------------------------------------------------------------

std::string csv_header() {
  std::string h = "iteration,samples,wall_s,mean_reward";
  for (int k = 0; k < phasesync_sim::kNumRewardTerms; ++k) {
    h += std::string(",r_") + phasesync_sim::reward_term_name(k);
  }
  h += ",episodes,episode_length,episode_return,fall_rate,tracking_rate,timeout_rate,policy_loss,"
       "value_loss,entropy,kl,"
       "bc_loss,lr,curriculum_progress,action_std,collect_s,learn_s,steps_per_s";
  return h;
}

// Shortest decimal text that reads back as the same double (metadata values).
std::string format_number(double v) {
  std::string text;
  for (int p = 1; p <= 17; ++p) {  // 17 significant digits always round-trip
    std::ostringstream t;
    t << std::setprecision(p) << v;
    text = t.str();
    if (std::stod(text) == v) break;
  }
  return text;
}

std::string csv_row(const TrainState& st, const IterationLog& l, double progress, double std_mean,
                    long step_samples) {
  std::ostringstream s;
  s << std::setprecision(6) << st.iteration << ',' << st.samples << ',' << st.wall_s << ','
    << l.mean_reward;
  for (double t : l.terms) s << ',' << t;
  s << ',' << l.episodes << ',' << l.episode_length << ',' << l.episode_return << ',' << l.fall_rate
    << ',' << l.tracking_rate << ',' << l.timeout_rate << ',' << l.policy_loss << ','
    << l.value_loss << ',' << l.entropy << ',' << l.kl << ',' << l.bc_loss << ',' << st.lr << ','
    << progress << ',' << std_mean << ',' << l.collect_s << ',' << l.learn_s << ','
    << double(step_samples) / std::max(1e-9, l.collect_s + l.learn_s);
  return s.str();
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> f;
  std::stringstream ss(line);
  std::string x;
  while (std::getline(ss, x, ',')) f.push_back(x);
  return f;
}

// A log written by an older trainer (other columns) is rewritten under the current header, columns
// matched by name and missing ones left empty, so a resumed run keeps one consistent CSV.
void upgrade_log(const fs::path& path, const std::string& header) {
  std::ifstream in(path);
  std::string old_header;
  if (!in || !std::getline(in, old_header) || old_header == header) return;
  const std::vector<std::string> old_cols = split_csv(old_header), new_cols = split_csv(header);
  std::vector<int> from(new_cols.size(), -1);
  for (std::size_t i = 0; i < new_cols.size(); ++i) {
    for (std::size_t j = 0; j < old_cols.size(); ++j) {
      if (old_cols[j] == new_cols[i]) from[i] = int(j);
    }
  }
  const fs::path tmp = path.string() + ".tmp";
  std::ofstream out(tmp);
  out << header << "\n";
  for (std::string line; std::getline(in, line);) {
    const std::vector<std::string> v = split_csv(line);
    for (std::size_t i = 0; i < new_cols.size(); ++i) {
      if (i > 0) out << ',';
      if (from[i] >= 0 && std::size_t(from[i]) < v.size()) out << v[std::size_t(from[i])];
    }
    out << "\n";
  }
  out.close();
  in.close();
  fs::rename(path, path.string() + ".before_upgrade");
  fs::rename(tmp, path);
}

// Drops rows logged after the checkpoint a run resumes from (a run stopped between checkpoints
// repeats those iterations), so the log has one row per iteration.
void truncate_log(const fs::path& path, long iteration) {
  std::ifstream in(path);
  std::string header;
  if (!in || !std::getline(in, header)) return;
  std::vector<std::string> keep;
  bool dropped = false;
  for (std::string line; std::getline(in, line);) {
    if (std::atol(line.c_str()) <= iteration) {
      keep.push_back(line);
    } else {
      dropped = true;
    }
  }
  in.close();
  if (!dropped) return;
  const fs::path tmp = path.string() + ".tmp";
  std::ofstream out(tmp);
  out << header << "\n";
  for (const std::string& line : keep) out << line << "\n";
  out.close();
  fs::rename(tmp, path);
}

void tune_malloc() {
  // Issue 4 "Facts": glibc's default thresholds make libtorch's large temporaries go through
  // mmap/munmap and trims on every iteration; raise them (same as MALLOC_*_ environment vars).
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, std::numeric_limits<int>::max());
  mallopt(M_TOP_PAD, 256 << 20);
}

std::string plot_script() {
#ifdef PHASESYNC_TRAIN_SOURCE_DIR
  return std::string(PHASESYNC_TRAIN_SOURCE_DIR) + "/plot_log.py";
#else
  return "train/plot_log.py";
#endif
}

void plot(const fs::path& out) {
  const std::string script = plot_script();
  if (!fs::exists(script)) return;
  const std::string cmd = "python3 '" + script + "' '" + (out / "log.csv").string() + "' '" +
                          (out / "training_curve.svg").string() + "' > /dev/null 2>&1";
  if (std::system(cmd.c_str()) != 0) std::cerr << "note: plotting failed (" << cmd << ")\n";
}

// libtorch 1.13 has AVX-512 builds of its element-wise kernels but runs the AVX2 ones unless
// ATEN_CPU_CAPABILITY=avx512 asks for them, and it does not check that the CPU has AVX-512 when
// asked. Its AVX-512 kernels need F, BW, DQ and VL.
bool cpu_has_torch_avx512() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
         __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl");
}

// Settings read when the libraries load, so the trainer sets them (each unless the caller chose)
// and re-executes once (docs/training.md, "Threads, kernels and malloc"):
//   - OMP_WAIT_POLICY=ACTIVE with GOMP_SPINCOUNT=10000: a spin of about 0.2 ms before a torch
//     thread sleeps. libgomp's default (300,000 spins) made the two threads spin against the
//     simulator threads: measured 5-10x slower learning on 2 cores. A passive wait (no spin) puts
//     a futex sleep and wake between the update's many small kernels: on a quiet 2-core machine
//     the update took 3.29 s an iteration against 2.95 s with the short spin (issue 17);
//   - ATEN_CPU_CAPABILITY=avx512 where the CPU has it: sigmoid, tanh and ELU about 2x faster;
//   - glibc's malloc thresholds (tune_malloc).
// OPENBLAS_CORETYPE is left as it is found.
void reexec_with_bounded_openmp_wait(char** argv) {
  if (std::getenv("PHASESYNC_TRAIN_REEXEC") != nullptr) return;
  if (std::getenv("OMP_WAIT_POLICY") == nullptr && std::getenv("GOMP_SPINCOUNT") == nullptr) {
    setenv("OMP_WAIT_POLICY", "ACTIVE", 1);
    setenv("GOMP_SPINCOUNT", "10000", 1);
  }
  if (cpu_has_torch_avx512()) setenv("ATEN_CPU_CAPABILITY", "avx512", 0);
  setenv("MALLOC_MMAP_THRESHOLD_", "1073741824", 0);
  setenv("MALLOC_TRIM_THRESHOLD_", "4294967296", 0);
  setenv("MALLOC_TOP_PAD_", "268435456", 0);
  setenv("PHASESYNC_TRAIN_REEXEC", "1", 1);
  execv("/proc/self/exe", argv);  // returns only on failure: carry on in this process
}

// (0, hi]: CLI::Range(1e-8, hi) would print its low end as "0.000000".
CLI::Validator positive_up_to(double hi) {
  return CLI::Validator(
      [hi](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (end == text.c_str() || *end != '\0' || !(v > 0 && v <= hi)) {
          return "expected a number in (0, " + format_number(hi) + "], got '" + text + "'";
        }
        return "";
      },
      "FLOAT in (0, " + format_number(hi) + "]");
}

// The command line, bound to Options (CLI11 declarations only, hence the length).
void add_options(CLI::App& app, Options& o) {
  app.option_defaults()->always_capture_default();
  app.add_option("--out", o.out, "Run directory (checkpoints, log.csv, policy.safetensors)")
      ->type_name("DIR");
  // Case-insensitive like phasesync-sim's --rule; the value is stored as the member's spelling.
  app.add_option("--curriculum", o.curriculum, "wfc or acc (any case)")
      ->type_name("CURRICULUM")
      ->check(CLI::IsMember({"wfc", "acc"}, CLI::ignore_case));
  app.add_option("--envs", o.envs, "Parallel environments")->check(CLI::Range(1, 65536));
  app.add_option("--threads", o.threads, "Threads stepping the simulators")
      ->check(CLI::Range(1, 256));
  app.add_option("--torch-threads", o.torch_threads, "torch::set_num_threads")
      ->check(CLI::Range(1, 256));
  // At least one: a run of 0 iterations would write only log.csv and exit 0.
  app.add_option("--iterations", o.iterations, "Total PPO iterations (a resumed run continues)")
      ->check(CLI::Range(1, 100000000));
  // -1 (the unset value) is not shown: it is outside the range a user may give.
  app.add_option("--curriculum-iterations", o.curriculum_iterations,
                 "Iterations over which the curriculum grows to the full range (default: the "
                 "paper's WFC 10000, ACC 5000)")
      ->default_str("")
      ->check(CLI::Range(1, 100000000));
  app.add_option("--steps", o.steps, "Rollout length per environment")
      ->check(CLI::Range(1, 100000));
  app.add_option("--epochs", o.epochs, "PPO epochs over each rollout")->check(CLI::Range(1, 1000));
  app.add_option("--minibatches", o.minibatches, "Minibatches per epoch")
      ->check(CLI::Range(1, 65536));
  app.add_option("--hidden", o.hidden, "GRU units")->check(CLI::Range(1, 4096));
  app.add_option("--mlp", o.mlp, "MLP widths, comma list")
      ->type_name("WIDTHS")
      ->delimiter(',')
      ->check(CLI::Range(1, 4096));
  // No "-1 means the default": the curriculum's default applies only when --lr is not given.
  app.add_option("--lr", o.lr, "Learning rate (default: WFC 1.5e-4, ACC 2e-4)")
      ->default_str("")
      ->check(positive_up_to(1.0));
  app.add_option("--entropy", o.entropy, "Entropy coefficient (default: WFC 0.004, ACC 0.003)")
      ->default_str("")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--schedule", o.schedule, "fixed or adaptive (KL)")
      ->type_name("SCHEDULE")
      ->check(CLI::IsMember({"fixed", "adaptive"}, CLI::ignore_case));
  app.add_option("--desired-kl", o.desired_kl,
                 "Target KL divergence of the adaptive learning-rate schedule")
      ->check(positive_up_to(1.0));
  app.add_option("--init-std", o.init_std, "Initial action standard deviation")
      ->check(positive_up_to(10.0));
  app.add_option("--checkpoint-every", o.checkpoint_every,
                 "Iterations between checkpoints (one is also written at the end)")
      ->check(CLI::Range(1, 100000000));
  app.add_option("--seed", o.seed, "Seed of the environments, the network and the minibatches");
  app.add_option("--bc-iterations", o.bc_iterations,
                 "Behaviour-cloning warm-start iterations (feed-through reference actions)")
      ->check(CLI::Range(0, 100000000));
  app.add_option("--rule", o.rule,
                 "Synchronizer rule in training: FC (aligned clocks) or HCA (any case)")
      ->type_name("RULE")
      ->check(CLI::IsMember({"FC", "HCA"}, CLI::ignore_case));
  app.add_option("--max-minutes", o.max_minutes,
                 "Stop with a checkpoint after this wall time (0: no limit)")
      ->check(CLI::Range(0.0, 1e7));
  app.add_flag("--no-randomization", o.no_randomization, "Train without domain randomization");
  app.add_option("--phase-shift-prob", o.perturbation.phase_shift_probability,
                 "Per-episode probability of a common reference phase jump")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--phase-shift-min", o.perturbation.phase_shift_min_cycles,
                 "Smallest phase jump magnitude, cycles")
      ->check(CLI::Range(0.0, 0.5));
  app.add_option("--phase-shift-max", o.perturbation.phase_shift_max_cycles,
                 "Largest phase jump magnitude, cycles")
      ->check(CLI::Range(0.0, 0.5));
  app.add_option("--cadence-step-prob", o.perturbation.cadence_step_probability,
                 "Per-episode probability of a cadence step (up to +-15 %)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--derating-prob", o.perturbation.derating_probability,
                 "Per-episode probability of a torque-capability drop to U(--derating-min-scale, "
                 "--derating-max-scale) for 1-4 s")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--derating-min-scale", o.perturbation.derating_min_scale,
                 "Lowest torque capability of a drop")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--derating-max-scale", o.perturbation.derating_max_scale,
                 "Highest torque capability of a drop")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--high-cadence-prob", o.curriculum_cfg.high_cadence_probability,
                 "Per-episode probability of drawing the cadence from [--high-cadence-min, max] "
                 "instead of the whole curriculum range")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--high-cadence-min", o.curriculum_cfg.high_cadence_min,
                 "Lower end of the oversampled cadence range")
      ->check(CLI::Range(0.0, 10.0));
  app.add_option(
         "--wfc-mix-prob", o.curriculum_cfg.wfc_mix_probability,
         "WFC only: per-episode probability of playing a variant drawn uniformly from IDs "
         "0..--wfc-mix-variants-1 instead of the nominal one (0, the default, is the paper's)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--wfc-mix-variants", o.curriculum_cfg.wfc_mix_num_variants,
                 "Number of variants --wfc-mix-prob draws from (13, the ACC set, keeps 13-16 "
                 "held out)")
      ->check(CLI::Range(1, 17));
  app.add_option("--action-clip", o.action_clip,
                 "Bound of the actor output before Eq. 7, recorded in the export's metadata "
                 "(docs/actuation.md)")
      ->check(CLI::Range(phasesync::paper::kMinActionClip, phasesync::paper::kMaxActionClip));
  app.add_flag("--fresh", o.fresh, "Delete the run directory's checkpoint and start over");
  app.add_flag("--resume", o.resume,
               "Require a checkpoint in --out and continue it (without the flag an existing "
               "checkpoint is resumed too; a missing one starts a new run)");
  app.add_flag("--smoke", o.smoke, "CI smoke: 8 envs, GRU 32 / 64-32, 3 iterations, checks");
  app.add_flag("--selfcheck", o.selfcheck,
               "Export the (resumed or fresh) actor and compare RecurrentActor with libtorch");
  app.add_option("--gemm", o.gemm,
                 "Matrix products: dnnl (oneDNN's sgemm, from libtorch's own oneDNN) or torch")
      ->type_name("GEMM")
      ->check(CLI::IsMember({"dnnl", "torch"}, CLI::ignore_case));
  app.add_flag("--check-gru", o.check_gru,
               "Compare the trainer's GRU sequence and MLP, forward and backward, in double and "
               "float, with torch's own modules and exit");
  app.add_flag("--quiet", o.quiet, "Print no progress lines (iterations, exports, resumption)");
}

// --smoke's sizes and the curriculum's defaults for what the command line left unset.
void apply_defaults(Options& o) {
  if (o.smoke) {
    o.envs = 8;
    o.hidden = 32;
    o.mlp = {64, 32};
    o.iterations = 3;
    o.checkpoint_every = 1;
    o.curriculum_iterations = 3;
    o.bc_iterations = std::min(o.bc_iterations, 1);
  }
  const bool acc = o.curriculum == "acc";
  if (o.lr <= 0) o.lr = acc ? 2e-4 : 1.5e-4;
  if (o.entropy < 0) o.entropy = acc ? 0.003 : 0.004;
  if (o.curriculum_iterations <= 0) o.curriculum_iterations = acc ? 5000 : 10000;
}

// The environment's configuration; "" or the reason it is invalid.
std::string env_config(const Options& o, phasesync_sim::WalkEnvConfig& ec) {
  ec.num_envs = o.envs;
  ec.num_threads = o.threads;
  ec.seed = o.seed;
  ec.rule =
      o.rule == "HCA" ? phasesync::RateRule::HumanClockAnchored : phasesync::RateRule::FixedClock;
  if (o.no_randomization) ec.sim.randomization = phasesync_sim::DomainRandomization{};
  ec.perturbation = o.perturbation;
  ec.action_clip = o.action_clip;
  ec.curriculum = o.curriculum_cfg;
  ec.curriculum.kind =
      o.curriculum == "acc" ? phasesync_sim::Curriculum::Acc : phasesync_sim::Curriculum::Wfc;
  for (const std::string& e : {phasesync_sim::perturbation_config_error(ec.perturbation),
                               phasesync_sim::curriculum_config_error(ec.curriculum)}) {
    if (!e.empty()) return e;
  }
  return "";
}

// Loads the run directory's checkpoint into a probe network (the sizes must match) when there is
// one; returns 2 on an error (message printed), else 0.
int probe_checkpoint(const Options& o, const fs::path& ckpt, bool& have_ckpt, TrainState& resumed) {
  ActorCritic probe(WalkEnv::kActorObsDim, WalkEnv::kCriticObsDim, WalkEnv::kActionDim, o.hidden,
                    o.mlp, o.init_std);
  torch::optim::Adam probe_opt(probe->parameters(), torch::optim::AdamOptions(o.lr));
  try {
    have_ckpt = load_checkpoint(ckpt, probe, probe_opt, resumed);
  } catch (const std::exception& e) {
    std::cerr << "cannot load " << ckpt << " (different network sizes?): " << e.what() << "\n";
    return 2;
  }
  if (o.resume && !have_ckpt) {
    std::cerr << "--resume: no checkpoint in " << ckpt << "\n";
    return 2;
  }
  return 0;
}

// The trainer deletes (--fresh), prunes (save_checkpoint) and rewrites (upgrade_log,
// truncate_log) only what it wrote itself: a checkpoint folder holding nothing but checkpoint
// generations and the `current` link (or the legacy single files), and a log.csv with its own
// header. Anything else in their place is a user's, and the run is refused before it touches it
// (docs/decisions.md, "What --overwrite may replace"). Returns "" or the refusal.
std::string foreign_run_files(const fs::path& out, const fs::path& ckpt) {
  std::error_code ec;
  if (fs::exists(fs::symlink_status(ckpt, ec))) {
    if (!fs::is_directory(ckpt, ec)) return ckpt.string() + " is not a checkpoint folder";
    for (const fs::directory_entry& e : fs::directory_iterator(ckpt, ec)) {
      const std::string name = e.path().filename().string();
      const bool own = name.rfind("gen-", 0) == 0 || name == "current" || name == "current.tmp" ||
                       name == "model.pt" || name == "optim.pt" || name == "state.txt";
      if (!own) {
        return ckpt.string() + " holds '" + name + "', which no phasesync-train checkpoint has";
      }
    }
  }
  const fs::path log = out / "log.csv";
  if (fs::exists(fs::symlink_status(log, ec))) {
    std::ifstream in(log);
    std::string header;
    std::getline(in, header);
    if (header.rfind("iteration,samples,wall_s,", 0) != 0) {
      return log.string() + " is not a phasesync-train log (its first line is '" +
             header.substr(0, 60) + "')";
    }
  }
  return "";
}

using Metadata = std::vector<std::pair<std::string, std::string>>;

Metadata export_metadata(const Options& o) {
  return {{"format", "rsl_rl ActorCriticRecurrent actor (phasesync-train)"},
          {"curriculum", o.curriculum},
          {"observation_layout", "phasesync actor obs v1 (docs/observations.md)"},
          {"action_clip", format_number(o.action_clip)}};
}

// Exports the actor with the trainer's iteration and samples and checks RecurrentActor against
// libtorch on it.
bool export_and_check(Trainer& trainer, const Options& o, const fs::path& path) {
  std::string err;
  Metadata m = export_metadata(o);
  m.push_back({"iteration", std::to_string(trainer.state().iteration)});
  m.push_back({"samples", std::to_string(trainer.state().samples)});
  if (!export_actor(trainer.net(), path.string(), m, &err)) {
    std::cerr << "export failed: " << err << "\n";
    return false;
  }
  const double diff = selfcheck_export(trainer.net(), path.string(), o.action_clip, 64, 7, &err);
  if (!(diff < 1e-4)) {
    std::cerr << "selfcheck FAILED: max |libtorch - RecurrentActor| = " << diff << " " << err
              << "\n";
    return false;
  }
  if (!o.quiet) std::cout << "exported " << path << " (selfcheck max diff " << diff << ")\n";
  return true;
}

void print_iteration(const Trainer& trainer, const Options& o, const IterationLog& l, bool bc,
                     double std_mean) {
  std::cout << std::fixed << std::setprecision(4) << "it " << trainer.state().iteration
            << (bc ? " [bc]" : "") << " rew " << l.mean_reward << " eplen " << std::setprecision(1)
            << l.episode_length << " fall " << std::setprecision(2) << l.fall_rate << " pl "
            << std::setprecision(4) << l.policy_loss << " vl " << l.value_loss << " bc "
            << l.bc_loss << " std " << std_mean << " prog " << trainer.progress() << " "
            << std::setprecision(0) << double(o.steps) * o.envs / (l.collect_s + l.learn_s)
            << " steps/s (rollout " << std::setprecision(2) << l.collect_s - l.gae_s << " s (env "
            << l.env_s << " s) + GAE " << l.gae_s << " s + update " << l.learn_s << " s; CPU "
            << l.rollout_cpu_s << " s (env " << l.env_cpu_s << " s) + " << l.learn_cpu_s << " s)\n"
            << std::defaultfloat << std::flush;
}

// The PPO (or behaviour-cloning) iterations up to --iterations or --max-minutes, with log.csv,
// checkpoints and exports; false on a non-finite loss or a failed export.
bool train(Trainer& trainer, const Options& o, const fs::path& out, const fs::path& ckpt) {
  upgrade_log(out / "log.csv", csv_header());
  truncate_log(out / "log.csv", trainer.state().iteration);
  const bool new_log = !fs::exists(out / "log.csv");
  std::ofstream csv(out / "log.csv", std::ios::app);
  if (new_log) csv << csv_header() << "\n";
  trainer.start();
  const auto wall0 = std::chrono::steady_clock::now();
  bool ok = true;
  while (trainer.state().iteration < o.iterations) {
    const bool bc = trainer.state().iteration < o.bc_iterations;
    const IterationLog l = trainer.iterate(bc);
    const double std_mean = trainer.net()->std().mean().item<double>();
    csv << csv_row(trainer.state(), l, trainer.progress(), std_mean, long(o.steps) * o.envs)
        << "\n";
    csv.flush();
    const bool finite = std::isfinite(l.policy_loss) && std::isfinite(l.value_loss) &&
                        std::isfinite(l.entropy) && std::isfinite(l.bc_loss);
    if (!o.quiet && (trainer.state().iteration % o.log_every == 0 || o.smoke)) {
      print_iteration(trainer, o, l, bc, std_mean);
    }
    if (!finite) {
      std::cerr << "non-finite loss at iteration " << trainer.state().iteration << "\n";
      return false;
    }
    const double minutes =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count() / 60.0;
    const bool stop = o.max_minutes > 0 && minutes >= o.max_minutes;
    if (trainer.state().iteration % o.checkpoint_every == 0 ||
        trainer.state().iteration >= o.iterations || stop) {
      save_checkpoint(ckpt, trainer.net(), trainer.adam(), trainer.state());
      if (trainer.state().iteration % (o.checkpoint_every * 10) == 0) {
        save_checkpoint(out / ("checkpoint_" + std::to_string(trainer.state().iteration)),
                        trainer.net(), trainer.adam(), trainer.state());
      }
      ok = export_and_check(trainer, o, out / "policy.safetensors") && ok;
      plot(out);
    }
    if (stop) break;
  }
  return ok;
}

// --smoke: the checkpoint must reload into a fresh network with identical parameters and buffers.
bool smoke_checkpoint_reloads(Trainer& trainer, const Options& o, const fs::path& ckpt) {
  ActorCritic again(WalkEnv::kActorObsDim, WalkEnv::kCriticObsDim, WalkEnv::kActionDim, o.hidden,
                    o.mlp, o.init_std);
  torch::optim::Adam again_opt(again->parameters(), torch::optim::AdamOptions(o.lr));
  TrainState st;
  if (!load_checkpoint(ckpt, again, again_opt, st) || st.iteration != trainer.state().iteration) {
    std::cerr << "smoke: checkpoint did not reload\n";
    return false;
  }
  auto a = trainer.net()->named_parameters();
  auto b = again->named_parameters();
  for (const auto& p : a) {
    if (!torch::equal(p.value(), b[p.key()])) {
      std::cerr << "smoke: parameter " << p.key() << " differs after reload\n";
      return false;
    }
  }
  if (!torch::equal(trainer.net()->actor_norm->mean, again->actor_norm->mean)) {
    std::cerr << "smoke: normalizer differs after reload\n";
    return false;
  }
  return true;
}

// --smoke: the export on a network with O(1) outputs and a non-trivial normalizer.
bool smoke_o1_selfcheck(const Options& o, const fs::path& out) {
  bool ok = true;
  // The trained actor's outputs are still small after 3 iterations; check the export on a
  // network with O(1) outputs and a non-trivial normalizer too.
  {
    ActorCritic big(WalkEnv::kActorObsDim, WalkEnv::kCriticObsDim, WalkEnv::kActionDim, o.hidden,
                    o.mlp, o.init_std);
    torch::NoGradGuard ng;
    big->actor->ptr(big->actor->size() - 1)->as<torch::nn::Linear>()->weight.mul_(300.0);
    big->actor_norm->mean.copy_(torch::randn({WalkEnv::kActorObsDim}));
    big->actor_norm->var.copy_(torch::rand({WalkEnv::kActorObsDim}) * 4.0 + 0.01);
    std::string err;
    const std::string path = (out / "selfcheck_o1.safetensors").string();
    double max_action = 0;
    const bool exported = export_actor(big, path, export_metadata(o), &err);
    const double diff =
        exported ? selfcheck_export(big, path, o.action_clip, 64, 11, &err, &max_action) : 1e9;
    std::cout << "smoke: O(1) selfcheck max diff " << diff << ", max |action| " << max_action
              << "\n";
    if (!(diff < 1e-4) || !(max_action > 0.2)) {
      std::cerr << "smoke: O(1) selfcheck FAILED " << err << "\n";
      ok = false;
    }
  }
  return ok;
}

// --smoke: the exported policy pins the constant amplitude-scale inputs (see pinned_std).
bool smoke_constant_inputs_pinned(const fs::path& out) {
  bool ok = true;
  // WFC holds the amplitude scales constant: the export must pin them (see pinned_std).
  {
    phasesync::RecurrentActor<double> exported;
    std::string err;
    if (!exported.load((out / "policy.safetensors").string(), &err)) {
      std::cerr << "smoke: exported policy does not load: " << err << "\n";
      ok = false;
    } else {
      const double sd = exported.weights().normalizer_std[phasesync::actor_obs::kAmplitudeScales];
      std::cout << "smoke: exported std of the constant hip amplitude input " << sd << "\n";
      if (!(sd >= kPinnedStd)) {
        std::cerr << "smoke: constant input not pinned\n";
        ok = false;
      }
    }
  }
  return ok;
}

}  // namespace

int main(int argc, char** argv) {
  reexec_with_bounded_openmp_wait(argv);
  tune_malloc();
  Options o;
  CLI::App app{"phasesync-train: PPO for the PhaseSync-Exo recurrent walking policy"};
  add_options(app, o);
  CLI11_PARSE(app, argc, argv);
  apply_defaults(o);
  torch::set_num_threads(std::max(1, o.torch_threads));
  if (o.gemm == "dnnl") {
    g_sgemm = reinterpret_cast<SgemmFn>(dlsym(RTLD_DEFAULT, "dnnl_sgemm"));
    if (g_sgemm == nullptr) std::cerr << "note: dnnl_sgemm not found, --gemm torch\n";
  }
  if (o.check_gru) return check_products() ? 0 : 1;
  torch::manual_seed(o.seed);
  phasesync_sim::WalkEnvConfig ec;
  // Before --fresh deletes anything.
  if (const std::string e = env_config(o, ec); !e.empty()) {
    std::cerr << "phasesync-train: " << e << "\n";
    return 2;
  }
  const fs::path out(o.out);
  const fs::path ckpt = out / "checkpoint";
  if (o.fresh && o.resume) {
    std::cerr << "--fresh and --resume exclude each other\n";
    return 2;
  }
  if (const std::string foreign = foreign_run_files(out, ckpt); !foreign.empty()) {
    std::cerr << "phasesync-train: --out " << out.string() << ": " << foreign
              << "; it is left untouched, with or without --fresh (give another --out)\n";
    return 2;
  }
  if (o.fresh) {
    fs::remove_all(ckpt);
    fs::remove(out / "log.csv");
  }
  fs::create_directories(out);

  // A resumed run re-seeds the environments with the iteration so it does not replay episodes.
  TrainState resumed;
  bool have_ckpt = false;
  if (const int rc = probe_checkpoint(o, ckpt, have_ckpt, resumed); rc != 0) return rc;
  if (have_ckpt) ec.seed = o.seed + std::uint64_t(resumed.iteration) * 1000003ull;
  Trainer trainer(o, ec);
  if (have_ckpt) {
    load_checkpoint(ckpt, trainer.net(), trainer.adam(), trainer.state());
    if (o.schedule == "fixed") trainer.state().lr = o.lr;
    set_lr(trainer.adam(), trainer.state().lr);
    if (!o.quiet) {
      std::cout << "resumed " << ckpt << " at iteration " << trainer.state().iteration << " ("
                << trainer.state().samples << " samples)\n";
    }
  }
  if (o.selfcheck) return export_and_check(trainer, o, out / "policy.safetensors") ? 0 : 1;
  bool ok = train(trainer, o, out, ckpt);
  if (!ok && !o.smoke) return 1;
  if (o.smoke) {
    if (!smoke_checkpoint_reloads(trainer, o, ckpt)) return 1;
    ok = smoke_o1_selfcheck(o, out) && ok;
    ok = smoke_constant_inputs_pinned(out) && ok;
    std::cout << "smoke: " << (ok ? "OK" : "FAILED") << " (losses finite, checkpoint reloads, "
              << "export matches RecurrentActor)\n";
  }
  return ok ? 0 : 1;
}
