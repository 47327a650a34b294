// The on-policy runner (rsl_rl's OnPolicyRunner): it owns the batched environment, the
// actor-critic, its optimizer and the PPO update, collects each rollout into RolloutStorage and
// runs the iterations (learn) with log.csv, checkpoints and exports.
#pragma once

#include <torch/torch.h>

#include <Eigen/Core>
#include <filesystem>

#include "../algorithms/ppo.hpp"
#include "../modules/actor_critic.hpp"
#include "../storage/rollout_storage.hpp"
#include "../train_options.hpp"
#include "checkpoint.hpp"
#include "phasesync_sim/training/walk_env.hpp"
#include "training_log.hpp"

namespace phasesync_train {

// The actor-critic of the sizes o asks for.
ActorCritic make_actor_critic(const Options& o);

class OnPolicyRunner {
 public:
  // env_cfg.num_envs is this rank's share of o.envs; group must outlive the runner.
  OnPolicyRunner(const Options& o, const phasesync_sim::WalkEnvConfig& env_cfg,
                 ProcessGroup& group);

  ActorCritic& net() { return net_; }
  torch::optim::Adam& adam() { return adam_; }
  TrainState& state() { return state_; }
  const TrainState& state() const { return state_; }
  ProcessGroup& group() { return group_; }
  // Rank 0's parameters and buffers (the normalizers) on every rank: the start of a data-parallel
  // run, fresh or resumed.
  void broadcast_from_rank0();
  // Throws unless every rank holds bit-identical parameters and buffers.
  void require_same_parameters();

  // Resets the environments and the GRU states for the first iteration.
  void start();
  // The curriculum's progress, iteration / --curriculum-iterations up to 1.
  double progress() const;
  // One PPO iteration (or a behaviour-cloning iteration when bc is true): collect T steps of every
  // environment, compute the advantages, learn, and log.
  IterationLog iterate(bool bc);

 private:
  RolloutStorage collect(bool bc, IterationLog& log);
  torch::Tensor noise_like(const torch::Tensor& mean);
  void update_normalizers(const torch::Tensor& xa, const torch::Tensor& xc);
  torch::Tensor last_value();
  void finish_log(const RolloutStorage& r, IterationLog& log);

  Options opt_;
  ProcessGroup& group_;
  phasesync_sim::WalkEnv env_;
  ActorCritic net_;
  torch::optim::Adam adam_;
  TrainState state_;
  torch::Tensor h_actor_, h_critic_;
  Ppo ppo_;
  Eigen::MatrixXd actions_;  // the step's actions, reused so that no step allocates them
};

// The iterations up to --iterations or --max-minutes, with log.csv, checkpoints in ckpt and the
// exports (rank 0 only: the other ranks write nothing); false on a non-finite loss or a failed
// export.
bool learn(OnPolicyRunner& runner, const Options& o, const std::filesystem::path& out,
           const std::filesystem::path& ckpt);
// Exports the actor to path with the runner's iteration and samples and checks RecurrentActor
// against libtorch on it.
bool export_and_check(OnPolicyRunner& runner, const Options& o, const std::filesystem::path& path);

}  // namespace phasesync_train
