// The GRU cell's per-element work of one step, forward and backward, fused into one pass over a
// block of rows (docs/training.md, "Threads, kernels and malloc"). GruSequenceFunction
// (gru_sequence.cpp) runs the products between them through gemm(); these kernels do everything
// else of a step, which torch did as nine separate operations forward and eight backward, each a
// pass over memory and a parallel region of its own.
//
// The cell is torch::nn::GRU's: r = sigmoid(gi_r + gh_r), z = sigmoid(gi_z + gh_z),
// n = tanh(gi_n + r gh_n), h' = n + z (h - n), with gi = x W_ih^T + b_ih and gh = h W_hh^T + b_hh.
// The float kernels evaluate sigmoid and tanh with the approximations below (about 2 ulp); the
// double kernels use std::exp and std::tanh, so that the test trainer_gru_backward
// (tests/gru_products_test.cpp) can compare the written-out backward with autograd to 1e-10 in
// double.
#pragma once

#include <cstdint>

namespace phasesync_train {

// One forward step for rows [b0, b1) of a batch; every matrix is row-major, one row per sequence.
template <class S>
struct GruForwardStep {
  const S* gi = nullptr;         // [B, 3H]: x W_ih^T of this step, without its bias
  const S* b_ih = nullptr;       // [3H]
  S* gh = nullptr;               // [B, 3H]: h W_hh^T; on return the n third holds gh_n + b_hn,
                                 // the one part of gh the backward reads
  const S* b_hh = nullptr;       // [3H]
  const S* hin = nullptr;        // [B, H]: the (masked) state entering the step
  S* rz = nullptr;               // [B, 2H]: the gates r and z
  S* n = nullptr;                // [B, H]: the candidate
  S* y = nullptr;                // [B, H]: the new state n + z (hin - n)
  const S* next_mask = nullptr;  // [B]: the mask of step t + 1; null at the last step
  S* next_hin = nullptr;         // [B, H]: y next_mask, the state entering step t + 1
  std::int64_t hidden = 0;       // H
};

// One backward step, from the gradient of y at step t and of the state entering step t + 1.
template <class S>
struct GruBackwardStep {
  const S* dy = nullptr;         // [B, H]: the gradient of y from the layers above
  S* dh = nullptr;               // [B, H]: in, the gradient of step t + 1's input state (g z +
                                 // d gh W_hh, unmasked); out, g z (the caller adds d gh W_hh)
  const S* next_mask = nullptr;  // [B]: the mask of step t + 1; null at the last step (no carry)
  const S* hin = nullptr;        // the forward's hin, rz, n and gh (its n third) of step t
  const S* rz = nullptr;
  const S* n = nullptr;
  const S* gh = nullptr;
  S* dgh = nullptr;  // [B, 3H]: the gradient of gh (r, z, n)
  S* dgi = nullptr;  // [B, 3H]: the gradient of gi (r, z, n); r and z equal dgh's
  std::int64_t hidden = 0;
};

void gru_forward_rows(const GruForwardStep<float>& s, std::int64_t b0, std::int64_t b1);
void gru_forward_rows(const GruForwardStep<double>& s, std::int64_t b0, std::int64_t b1);
void gru_backward_rows(const GruBackwardStep<float>& s, std::int64_t b0, std::int64_t b1);
void gru_backward_rows(const GruBackwardStep<double>& s, std::int64_t b0, std::int64_t b1);

// The float approximations the kernels use, built for the baseline instruction set, for the
// accuracy check of tests/gru_products_test.cpp.
float sigmoid_approx(float x);
float tanh_approx(float x);

}  // namespace phasesync_train
