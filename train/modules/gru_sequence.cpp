#include "gru_sequence.hpp"

#include <ATen/Parallel.h>

#include <cstdint>

#include "gemm.hpp"
#include "gru_kernels.hpp"

namespace phasesync_train {
namespace {

// The GRU over a whole sequence with its backward written out (docs/history/training.md, "Fused GRU
// steps"). The cell is torch::nn::GRU's (gates r, z, n; h' = n + z (h - n)) on the module's own
// parameters. What it saves over autograd:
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
        GruForwardStep<scalar_t> k;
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
        at::parallel_for(0, B, kGruRowGrain,
                         [&k](std::int64_t b0, std::int64_t b1) { gru_forward_rows(k, b0, b1); });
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
        GruBackwardStep<scalar_t> k;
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
        at::parallel_for(0, B, kGruRowGrain,
                         [&k](std::int64_t b0, std::int64_t b1) { gru_backward_rows(k, b0, b1); });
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

}  // namespace

torch::Tensor gru_sequence(torch::nn::GRU& rnn, const torch::Tensor& x, const torch::Tensor& h,
                           const torch::Tensor& masks) {
  const auto params = rnn->named_parameters();
  return GruSequenceFunction::apply(x, h.squeeze(0), masks, params["weight_ih_l0"].contiguous(),
                                    params["weight_hh_l0"].contiguous(), params["bias_ih_l0"],
                                    params["bias_hh_l0"]);
}

std::pair<torch::Tensor, torch::Tensor> gru_rollout_step(torch::nn::GRU& rnn,
                                                         const torch::Tensor& x,
                                                         const torch::Tensor& h) {
  const torch::Tensor y =
      gru_sequence(rnn, x.unsqueeze(0), h, torch::ones({1, x.size(0), 1}, x.options())).squeeze(0);
  return {y, y.unsqueeze(0)};
}

std::pair<torch::Tensor, torch::Tensor> gru_step(torch::nn::GRU& rnn, const torch::Tensor& x,
                                                 const torch::Tensor& h) {
  auto [y, hn] = rnn->forward(x.unsqueeze(0), h);
  return {y.squeeze(0), hn};
}

}  // namespace phasesync_train
