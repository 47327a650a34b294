// Matrix products for the trainer's networks (see gemm.cpp) and the per-thread kernel threads.
#pragma once

#include <ATen/Parallel.h>
#include <omp.h>
#include <torch/torch.h>

#include <algorithm>
#include <string>

namespace phasesync_train {

// Selects the products: "dnnl" (oneDNN's sgemm, looked up in the process) or "torch". Returns false
// when "dnnl" was asked for and is not there (the products are then torch's).
bool select_gemm(const std::string& which);
// True when the products go through oneDNN's sgemm.
bool gemm_uses_onednn();

// c [M, N] = op(a) op(b) + beta c, all float and contiguous (row-major); op(a) = a^T when ta, a
// then being [K, M], and likewise for b.
void gemm(const torch::Tensor& a, bool ta, const torch::Tensor& b, bool tb, torch::Tensor& c,
          float beta);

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

// x [M, K] w^T + bias (w [N, K]): the bias rows first, then the product added onto them.
torch::Tensor linear_rows(const torch::Tensor& x, const torch::Tensor& w,
                          const torch::Tensor& bias);

}  // namespace phasesync_train
