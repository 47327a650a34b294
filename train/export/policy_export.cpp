#include "policy_export.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <limits>
#include <sstream>

#include "../modules/gru_sequence.hpp"
#include "phasesync/recurrent_actor.hpp"
#include "phasesync/safetensors.hpp"
#include "phasesync_sim/training/walk_env.hpp"

namespace phasesync_train {
namespace {

using phasesync_sim::WalkEnv;

std::vector<double> values_of(const torch::Tensor& t) {
  const torch::Tensor c = t.detach().to(torch::kFloat64).contiguous();
  return std::vector<double>(c.data_ptr<double>(), c.data_ptr<double>() + c.numel());
}
std::vector<std::int64_t> shape_of(const torch::Tensor& t) {
  return std::vector<std::int64_t>(t.sizes().begin(), t.sizes().end());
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

}  // namespace

Metadata export_metadata(const std::string& curriculum, double action_clip) {
  return {{"format", "rsl_rl ActorCriticRecurrent actor (phasesync-train)"},
          {"curriculum", curriculum},
          {"observation_layout", "phasesync actor obs v1 (docs/observations.md)"},
          {"action_clip", format_number(action_clip)}};
}

torch::Tensor pinned_std(const torch::Tensor& sd) {
  return torch::where(sd < kConstantInputStd, torch::full_like(sd, kPinnedStd), sd);
}

bool export_actor(ActorCritic& net, const std::string& path, const Metadata& metadata,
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
  std::filesystem::rename(tmp, path);
  return true;
}

// Runs the libtorch actor (mean action, clipped to `action_clip`) and RecurrentActor<double> loaded
// from `path` on the same observation sequences; returns the largest absolute difference (infinite
// when the file does not carry the same bound).
double selfcheck_export(ActorCritic& net, const std::string& path, double action_clip, int steps,
                        std::uint64_t seed, std::string* error, double* max_abs_action) {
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
  // A generator of its own: reseeding the global one here would replay the same exploration noise
  // after every checkpoint, and desynchronize the ranks of a data-parallel run (only rank 0
  // exports).
  at::Generator gen = at::detail::createCPUGenerator(seed);
  const int dim = WalkEnv::kActorObsDim;
  torch::Tensor h = torch::zeros({1, 1, net->hidden_size});
  const torch::Tensor mean = net->actor_norm->mean;
  const torch::Tensor sd = net->actor_norm->std_dev();
  double worst = 0;
  phasesync::VectorX<double> obs(dim), action(WalkEnv::kActionDim);
  for (int k = 0; k < steps; ++k) {
    const torch::Tensor x = mean + sd * torch::randn({dim}, gen) * 1.5;
    auto [y, hn] = gru_step(net->actor_rnn, net->actor_norm->normalize(x).unsqueeze(0), h);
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

}  // namespace phasesync_train
