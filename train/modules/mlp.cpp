#include "mlp.hpp"

#include <cstdint>
#include <vector>

#include "gemm.hpp"

namespace phasesync_train {
namespace {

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

}  // namespace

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

}  // namespace phasesync_train
