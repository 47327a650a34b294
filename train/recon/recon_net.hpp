// The causal CNN-Transformer joint-angle reconstructor of Section IV as a torch module, with the
// parameter names of the header's file layout (phasesync::JointAngleReconstructor).
#pragma once

#include <torch/torch.h>

#include <cmath>
#include <limits>

#include "phasesync/joint_angle_reconstructor.hpp"

namespace phasesync_train::recon {

using Dims = phasesync::ReconstructorDims;

constexpr int kC = Dims::channels, kW = Dims::window, kK = Dims::kernel, kD = Dims::model,
              kH = Dims::heads, kJ = Dims::joints;
const char* const kJointNames[kJ] = {"hip", "knee", "ankle"};
constexpr double kDeg = 180.0 / M_PI;

struct SelfAttentionImpl : torch::nn::Module {
  SelfAttentionImpl() {
    in_proj_weight = register_parameter("in_proj_weight", torch::empty({3 * kD, kD}));
    in_proj_bias = register_parameter("in_proj_bias", torch::zeros({3 * kD}));
    out_proj = register_module("out_proj", torch::nn::Linear(kD, kD));
    torch::nn::init::xavier_uniform_(in_proj_weight);  // as torch.nn.MultiheadAttention
    torch::NoGradGuard ng;
    out_proj->bias.zero_();
  }
  // y [B, W, D]; mask [W, W] true above the diagonal (future tokens).
  torch::Tensor forward(const torch::Tensor& y, const torch::Tensor& mask, double dropout) {
    const auto B = y.size(0), W = y.size(1);
    const int dh = kD / kH;
    auto qkv = torch::nn::functional::linear(y, in_proj_weight, in_proj_bias).chunk(3, -1);
    auto heads = [&](const torch::Tensor& t) { return t.reshape({B, W, kH, dh}).transpose(1, 2); };
    const torch::Tensor q = heads(qkv[0]), k = heads(qkv[1]), v = heads(qkv[2]);
    torch::Tensor scores = torch::matmul(q, k.transpose(-2, -1)) / std::sqrt(double(dh));
    scores = scores.masked_fill(mask, -std::numeric_limits<float>::infinity());
    torch::Tensor p = torch::softmax(scores, -1);
    p = torch::dropout(p, dropout, is_training());
    const torch::Tensor o = torch::matmul(p, v).transpose(1, 2).reshape({B, W, kD});
    return out_proj(o);
  }
  torch::Tensor in_proj_weight, in_proj_bias;
  torch::nn::Linear out_proj{nullptr};
};
TORCH_MODULE(SelfAttention);

// Pre-norm encoder layer: z += attn(norm1(z)); z += linear2(relu(linear1(norm2(z)))).
struct EncoderLayerImpl : torch::nn::Module {
  explicit EncoderLayerImpl(double dropout) : dropout_(dropout) {
    const auto ln = torch::nn::LayerNormOptions({kD}).eps(Dims::layer_norm_eps);
    norm1 = register_module("norm1", torch::nn::LayerNorm(ln));
    self_attn = register_module("self_attn", SelfAttention());
    norm2 = register_module("norm2", torch::nn::LayerNorm(ln));
    linear1 = register_module("linear1", torch::nn::Linear(kD, Dims::feedforward));
    linear2 = register_module("linear2", torch::nn::Linear(Dims::feedforward, kD));
  }
  torch::Tensor forward(torch::Tensor z, const torch::Tensor& mask) {
    const bool tr = is_training();
    z = z + torch::dropout(self_attn->forward(norm1(z), mask, dropout_), dropout_, tr);
    const torch::Tensor f = torch::dropout(torch::relu(linear1(norm2(z))), dropout_, tr);
    return z + torch::dropout(linear2(f), dropout_, tr);
  }
  double dropout_;
  torch::nn::LayerNorm norm1{nullptr}, norm2{nullptr};
  SelfAttention self_attn{nullptr};
  torch::nn::Linear linear1{nullptr}, linear2{nullptr};
};
TORCH_MODULE(EncoderLayer);

struct ReconNetImpl : torch::nn::Module {
  explicit ReconNetImpl(double dropout) {
    input_mean = register_buffer("input_mean", torch::zeros({kC}));
    input_std = register_buffer("input_std", torch::ones({kC}));
    target_mean = register_buffer("target_mean", torch::zeros({kJ}));
    target_std = register_buffer("target_std", torch::ones({kJ}));
    conv1 = register_module("conv1", torch::nn::Conv1d(kC, Dims::conv_channels, kK));
    conv2 = register_module("conv2", torch::nn::Conv1d(Dims::conv_channels, kD, kK));
    pos_embedding = register_parameter("pos_embedding", 0.02 * torch::randn({kW, kD}));
    layers = register_module("layers", torch::nn::ModuleList());
    for (int l = 0; l < Dims::layers; ++l) layers->push_back(EncoderLayer(dropout));
    final_norm = register_module(
        "final_norm",
        torch::nn::LayerNorm(torch::nn::LayerNormOptions({kD}).eps(Dims::layer_norm_eps)));
    head = register_module("head", torch::nn::Linear(kD, kJ));
    mask = torch::ones({kW, kW}, torch::kBool).triu(1);
  }
  // x [B, W, C] standardized -> [B, J] standardized angles at the last sample.
  torch::Tensor forward(const torch::Tensor& x) {
    namespace F = torch::nn::functional;
    torch::Tensor h = F::pad(x.transpose(1, 2), F::PadFuncOptions({kK - 1, 0}));
    h = torch::relu(conv1(h));
    h = torch::relu(conv2(F::pad(h, F::PadFuncOptions({kK - 1, 0}))));
    torch::Tensor z = h.transpose(1, 2) + pos_embedding;
    for (const auto& layer : *layers) z = layer->as<EncoderLayer>()->forward(z, mask);
    return head(final_norm(z.select(1, kW - 1)));
  }
  torch::Tensor input_mean, input_std, target_mean, target_std, pos_embedding, mask;
  torch::nn::Conv1d conv1{nullptr}, conv2{nullptr};
  torch::nn::ModuleList layers{nullptr};
  torch::nn::LayerNorm final_norm{nullptr};
  torch::nn::Linear head{nullptr};
};
TORCH_MODULE(ReconNet);

}  // namespace phasesync_train::recon
