// The trainer's products (the GRUs' and the MLPs', forward and backward) go
// through gemm(): oneDNN's sgemm where the process has it, else torch's (OpenBLAS). libtorch links
// oneDNN (libdnnl) itself, so the symbol is looked up at run time and nothing is added to the
// build. oneDNN picks its kernels from the CPU's instruction sets (AVX-512 on this Zen 5); OpenBLAS
// runs the kernels OPENBLAS_CORETYPE names when it is set (docs/training.md, "Threads, kernels and
// malloc"). --gemm torch keeps torch's own products; ONEDNN_MAX_CPU_ISA limits oneDNN's kernels.
#include "gemm.hpp"

#include <dlfcn.h>

#include <cstdint>
#include <stdexcept>
#include <string>

namespace phasesync_train {
namespace {

using SgemmFn = int (*)(char transa, char transb, std::int64_t m, std::int64_t n, std::int64_t k,
                        float alpha, const float* a, std::int64_t lda, const float* b,
                        std::int64_t ldb, float beta, float* c, std::int64_t ldc);
SgemmFn g_sgemm = nullptr;  // dnnl_sgemm, when selected and found

}  // namespace

bool select_gemm(const std::string& which) {
  g_sgemm = nullptr;
  if (which != "dnnl") return true;
  g_sgemm = reinterpret_cast<SgemmFn>(dlsym(RTLD_DEFAULT, "dnnl_sgemm"));
  return g_sgemm != nullptr;
}

bool gemm_uses_onednn() {
  return g_sgemm != nullptr;
}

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

torch::Tensor linear_rows(const torch::Tensor& x, const torch::Tensor& w,
                          const torch::Tensor& bias) {
  torch::Tensor out = bias.expand({x.size(0), w.size(0)}).contiguous();
  gemm(x, false, w, true, out, 1.0f);
  return out;
}

}  // namespace phasesync_train
