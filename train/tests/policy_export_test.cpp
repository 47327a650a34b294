// The actor's export (export/policy_export.cpp) on a network with O(1) outputs and a non-trivial
// normalizer: RecurrentActor loading the file acts as the libtorch actor does, to 1e-4. (A trained
// smoke actor's outputs are still small after 3 iterations, so this is checked on its own.)
// Exits 1 on a failure.
#include <torch/torch.h>

#include <filesystem>
#include <iostream>
#include <string>

#include "../export/policy_export.hpp"
#include "../modules/actor_critic.hpp"
#include "../runners/on_policy_runner.hpp"
#include "../train_options.hpp"
#include "phasesync_sim/training/walk_env.hpp"

int main(int argc, char** argv) {
  using namespace phasesync_train;
  using phasesync_sim::WalkEnv;
  if (argc != 2) {
    std::cerr << "usage: " << argv[0] << " OUTPUT_DIRECTORY\n";
    return 2;
  }
  const std::filesystem::path out(argv[1]);
  std::filesystem::create_directories(out);
  torch::manual_seed(11);
  Options o;  // --smoke's sizes
  o.smoke = true;
  apply_defaults(o);
  ActorCritic big = make_actor_critic(o);
  torch::NoGradGuard ng;
  big->actor->ptr(big->actor->size() - 1)->as<torch::nn::Linear>()->weight.mul_(300.0);
  big->actor_norm->mean.copy_(torch::randn({WalkEnv::kActorObsDim}));
  big->actor_norm->var.copy_(torch::rand({WalkEnv::kActorObsDim}) * 4.0 + 0.01);
  std::string err;
  const std::string path = (out / "selfcheck_o1.safetensors").string();
  double max_action = 0;
  const double clip = o.action_clip;
  const bool exported = export_actor(big, path, export_metadata("wfc", clip), &err);
  const double diff = exported ? selfcheck_export(big, path, clip, 64, 11, &err, &max_action) : 1e9;
  std::cout << "O(1) selfcheck max diff " << diff << ", max |action| " << max_action << "\n";
  if (!(diff < 1e-4) || !(max_action > 0.2)) {
    std::cerr << "O(1) selfcheck FAILED " << err << "\n";
    return 1;
  }
  return 0;
}
