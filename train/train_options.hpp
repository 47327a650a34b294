// phasesync-train's options: the command line (add_options), --smoke's sizes and the curricula's
// defaults (apply_defaults) and the environment's configuration they give (env_config).
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>
#include <vector>

#include "phasesync_sim/physics/engine.hpp"
#include "phasesync_sim/training/walk_env.hpp"

namespace phasesync_train {

struct Options {
  std::string out = "runs/wfc";
  std::string curriculum = "wfc";
  int envs = 256;
  int threads = 2;
  int torch_threads = 2;
  int iterations = 40000;          // total target (a resumed run continues up to it)
  int curriculum_iterations = -1;  // progress = iteration / this; default WFC 10000, ACC 5000
  int steps = 24;
  int epochs = 5;
  int minibatches = 4;
  int hidden = 256;
  std::vector<int> mlp{512, 256, 128};
  double lr = -1;                  // default by curriculum: WFC 1.5e-4, ACC 2e-4
  double entropy = -1;             // default by curriculum: WFC 0.004, ACC 0.003
  std::string schedule = "fixed";  // or "adaptive" (rsl_rl's KL rule)
  double desired_kl = 0.01;
  double clip = 0.2, gamma = 0.99, lambda = 0.95;
  double value_coef = 1.0;
  double max_grad_norm = 1.0;
  double init_std = 0.3;
  int checkpoint_every = 50;
  int log_every = 1;
  std::uint64_t seed = 1;
  bool fresh = false;
  bool resume = false;
  bool smoke = false;
  bool selfcheck = false;
  std::string gemm = "dnnl";  // or "torch"
  bool quiet = false;
  int bc_iterations = 0;  // behaviour-cloning warm start from the reference feed-through actions
  std::string rule = "FC";
  bool no_randomization = false;
  phasesync_sim::Engine engine = phasesync_sim::Engine::Bullet;  // docs/engines.md
  // The CLI binds straight to these, so their defaults are the environment's own
  // (docs/training.md, "Reference perturbations" and "High-cadence oversampling").
  phasesync_sim::PerturbationConfig perturbation{};
  phasesync_sim::CurriculumConfig curriculum_cfg{};
  double action_clip = phasesync_sim::kActionClip;  // WalkEnvConfig::action_clip
  double max_minutes = 0;  // stop (with a checkpoint) after this wall time; 0 = no limit
  // Data parallel over c10d/Gloo (distributed/process_group.hpp): --envs is then the total over
  // the ranks, each stepping --envs / WORLD_SIZE of them.
  bool distributed = false;
  int dist_timeout_s = 60;  // Gloo's timeout: a peer gone or stalled longer stops every rank
};

// The command line, bound to Options.
void add_options(CLI::App& app, Options& o);
// --smoke's sizes and the curriculum's defaults for what the command line left unset.
void apply_defaults(Options& o);
// The environment's configuration; "" or the reason it is invalid.
std::string env_config(const Options& o, phasesync_sim::WalkEnvConfig& ec);

}  // namespace phasesync_train
