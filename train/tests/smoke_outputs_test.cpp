// The files of the smoke run (trainer_smoke, --smoke's sizes): its checkpoint reloads into a fresh
// network that acts as the exported policy.safetensors does (the export was written from the
// trained network at the same iteration), and the export pins the amplitude-scale inputs that WFC
// holds constant (export/policy_export.hpp, pinned_std). Exits 1 on a failure.
#include <torch/torch.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "../export/policy_export.hpp"
#include "../runners/checkpoint.hpp"
#include "../runners/on_policy_runner.hpp"
#include "phasesync/actor_observation.hpp"
#include "phasesync/recurrent_actor.hpp"
#include "phasesync/safetensors.hpp"

namespace {

// The file's tensor `name` holds exactly the float values of t.
bool same_as_file(const phasesync::SafetensorsFile& file, const std::string& name,
                  const torch::Tensor& t) {
  std::vector<float> v;
  std::string err;
  if (!file.read_tensor(name, v, &err)) {
    std::cerr << "smoke: " << err << "\n";
    return false;
  }
  const torch::Tensor c = t.detach().to(torch::kFloat32).contiguous().view({-1});
  const bool same =
      std::size_t(c.numel()) == v.size() && std::equal(v.begin(), v.end(), c.data_ptr<float>());
  if (!same) std::cerr << "smoke: checkpoint and export differ in " << name << "\n";
  return same;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace phasesync_train;
  if (argc != 2) {
    std::cerr << "usage: " << argv[0] << " SMOKE_RUN_DIRECTORY\n";
    return 2;
  }
  const std::filesystem::path run(argv[1]);
  Options o;
  o.smoke = true;
  apply_defaults(o);
  ActorCritic net = make_actor_critic(o);
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(o.lr));
  TrainState st;
  if (!load_checkpoint(run / "checkpoint", net, opt, st) || st.iteration != o.iterations) {
    std::cerr << "smoke: checkpoint did not reload at iteration " << o.iterations << "\n";
    return 1;
  }
  std::string err;
  const std::string policy = (run / "policy.safetensors").string();
  // The reloaded parameters and normalizer are the exported ones, exactly.
  phasesync::SafetensorsFile file;
  if (!file.load(policy, &err)) {
    std::cerr << "smoke: " << err << "\n";
    return 1;
  }
  auto rnn = net->actor_rnn->named_parameters();
  bool same = true;
  for (const char* p : {"weight_ih_l0", "weight_hh_l0", "bias_ih_l0", "bias_hh_l0"}) {
    same = same_as_file(file, std::string("memory_a.rnn.") + p, rnn[p]) && same;
  }
  for (std::size_t i = 0; i < net->actor->size(); i += 2) {
    auto lin = net->actor->ptr(i)->as<torch::nn::Linear>();
    same = same_as_file(file, "actor." + std::to_string(i) + ".weight", lin->weight) && same;
    same = same_as_file(file, "actor." + std::to_string(i) + ".bias", lin->bias) && same;
  }
  same = same_as_file(file, "actor_obs_normalizer._mean", net->actor_norm->mean) && same;
  if (!same) return 1;
  const double diff = selfcheck_export(net, policy, o.action_clip, 64, 7, &err);
  std::cout << "smoke: reloaded checkpoint vs exported policy max diff " << diff << "\n";
  if (!(diff < 1e-4)) {
    std::cerr << "smoke: the reloaded checkpoint does not act as the exported policy " << err
              << "\n";
    return 1;
  }
  phasesync::RecurrentActor<double> exported;
  if (!exported.load(policy, &err)) {
    std::cerr << "smoke: exported policy does not load: " << err << "\n";
    return 1;
  }
  const double sd = exported.weights().normalizer_std[phasesync::actor_obs::kAmplitudeScales];
  std::cout << "smoke: exported std of the constant hip amplitude input " << sd << "\n";
  if (!(sd >= kPinnedStd)) {
    std::cerr << "smoke: constant input not pinned\n";
    return 1;
  }
  return 0;
}
