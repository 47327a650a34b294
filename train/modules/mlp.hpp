// The multilayer perceptrons of the actor and the critic: Linear layers with ELU between them,
// run through gemm() (gemm.hpp) with their backward written out.
#pragma once

#include <torch/torch.h>

#include <vector>

namespace phasesync_train {

// Linear(in, widths[0]), ELU, ..., Linear(widths.back(), out).
torch::nn::Sequential make_mlp(int in, const std::vector<int>& widths, int out);
// The MLP of make_mlp, its Linear layers through LinearFunction (mlp.cpp): the same function as
// mlp->forward(x), with gemm() for every product.
torch::Tensor mlp_forward(torch::nn::Sequential& mlp, torch::Tensor x);

}  // namespace phasesync_train
