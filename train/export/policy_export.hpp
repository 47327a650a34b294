// The actor's export in the rsl_rl layout (docs/policy-format.md) that phasesync::RecurrentActor
// loads, and the check that the loaded file acts as the libtorch actor does.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "../modules/actor_critic.hpp"

namespace phasesync_train {

using Metadata = std::vector<std::pair<std::string, std::string>>;

// Inputs that never varied in training (WFC holds the three amplitude scales at 1) have a running
// std of 0, so (x - mean) / (std + 1e-2) would turn a 0.15 amplitude change at deployment into an
// input of 15, far outside anything the network saw (the first WFC run fell in 262 of 357 grid
// trials that way). Their exported std is set to kPinnedStd instead: the policy then sees those
// inputs at their training value. The training normalizer itself is left as it is; an input that
// starts varying later (ACC) is normalized as usual. docs/training.md, "Constant inputs".
constexpr double kConstantInputStd = 1e-6;
constexpr double kPinnedStd = 1e6;

// The export's metadata: format, curriculum, observation layout, action_clip.
Metadata export_metadata(const std::string& curriculum, double action_clip);

// The exported std: the running std, kPinnedStd where it is below kConstantInputStd.
torch::Tensor pinned_std(const torch::Tensor& sd);

// Writes the actor (GRU, MLP, normalizer, action std) to path (through path.tmp and a rename).
bool export_actor(ActorCritic& net, const std::string& path, const Metadata& metadata,
                  std::string* error);

// Runs the libtorch actor (mean action, clipped to `action_clip`) and RecurrentActor<double> loaded
// from `path` on the same observation sequences; returns the largest absolute difference (infinite
// when the file does not carry the same bound).
double selfcheck_export(ActorCritic& net, const std::string& path, double action_clip, int steps,
                        std::uint64_t seed, std::string* error, double* max_abs_action = nullptr);

}  // namespace phasesync_train
