// The GRU over a whole sequence with its backward written out (gru_sequence.cpp), and one step of
// torch::nn::GRU itself.
#pragma once

#include <torch/torch.h>

#include <utility>

namespace phasesync_train {

// The GRU over a whole sequence x [T, B, in] from h [1, B, H], the state multiplied by
// masks[t] [B, 1] before step t (episode ends); returns the outputs [T, B, H]. The same function as
// stepping torch::nn::GRU, with its products through gemm() and its backward written out.
torch::Tensor gru_sequence(torch::nn::GRU& rnn, const torch::Tensor& x, const torch::Tensor& h,
                           const torch::Tensor& masks);
// One step of the GRU for the rollout, x [B, in] and h [1, B, H] -> (output [B, H], new h):
// the same cell and products as gru_sequence (no episode mask; the caller applies it).
std::pair<torch::Tensor, torch::Tensor> gru_rollout_step(torch::nn::GRU& rnn,
                                                         const torch::Tensor& x,
                                                         const torch::Tensor& h);
// One step of torch::nn::GRU's own forward: x [B, in] (normalized), h [1, B, H] -> (output [B, H],
// new h). The reference the export check and the tests compare against.
std::pair<torch::Tensor, torch::Tensor> gru_step(torch::nn::GRU& rnn, const torch::Tensor& x,
                                                 const torch::Tensor& h);

}  // namespace phasesync_train
