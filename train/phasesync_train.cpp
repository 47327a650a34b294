// phasesync-train: PPO with GAE for the recurrent asymmetric actor-critic of Section VI-E, on the
// batched Bullet environment phasesync_sim::WalkEnv (docs/training.md; the layout of train/ is in
// docs/architecture.md, "train/").
//
// Rollouts of T steps per environment (runners/on_policy_runner.cpp) into RolloutStorage with its
// GAE (storage/); the PPO update (algorithms/ppo.cpp) on the actor-critic (modules/); checkpoints
// (runners/checkpoint.cpp); the actor's export as safetensors in the rsl_rl layout that
// phasesync::RecurrentActor loads (export/). This file: the process set-up, the run directory
// (--fresh, --resume), --selfcheck and --smoke.
#include <torch/torch.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>

#include "common/process_setup.hpp"
#include "distributed/process_group.hpp"
#include "modules/gemm.hpp"
#include "runners/checkpoint.hpp"
#include "runners/on_policy_runner.hpp"
#include "train_options.hpp"

namespace fs = std::filesystem;
using namespace phasesync_train;

namespace {

// libtorch 1.13 has AVX-512 builds of its element-wise kernels but runs the AVX2 ones unless
// ATEN_CPU_CAPABILITY=avx512 asks for them, and it does not check that the CPU has AVX-512 when
// asked. Its AVX-512 kernels need F, BW, DQ and VL.
bool cpu_has_torch_avx512() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
         __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl");
}

// Settings read when the libraries load, so the trainer sets them (each unless the caller chose)
// and re-executes once (docs/training.md, "Threads, kernels and malloc"):
//   - OMP_WAIT_POLICY=ACTIVE with GOMP_SPINCOUNT=10000: a spin of about 0.2 ms before a torch
//     thread sleeps. libgomp's default (300,000 spins) made the two threads spin against the
//     simulator threads: measured 5-10x slower learning on 2 cores. A passive wait (no spin) puts
//     a futex sleep and wake between the update's many small kernels: on a quiet 2-core machine
//     the update took 3.29 s an iteration against 2.95 s with the short spin;
//   - ATEN_CPU_CAPABILITY=avx512 where the CPU has it: sigmoid, tanh and ELU about 2x faster;
//   - glibc's malloc thresholds (tune_malloc).
// OPENBLAS_CORETYPE is left as it is found.
void set_library_environment() {
  if (std::getenv("OMP_WAIT_POLICY") == nullptr && std::getenv("GOMP_SPINCOUNT") == nullptr) {
    setenv("OMP_WAIT_POLICY", "ACTIVE", 1);
    setenv("GOMP_SPINCOUNT", "10000", 1);
  }
  if (cpu_has_torch_avx512()) setenv("ATEN_CPU_CAPABILITY", "avx512", 0);
  setenv("MALLOC_MMAP_THRESHOLD_", "1073741824", 0);
  setenv("MALLOC_TRIM_THRESHOLD_", "4294967296", 0);
  setenv("MALLOC_TOP_PAD_", "268435456", 0);
}

// Loads the run directory's checkpoint into a probe network (the sizes must match) when there is
// one; returns 2 on an error (message printed), else 0.
int probe_checkpoint(const Options& o, const fs::path& ckpt, bool& have_ckpt, TrainState& resumed) {
  ActorCritic probe = make_actor_critic(o);
  torch::optim::Adam probe_opt(probe->parameters(), torch::optim::AdamOptions(o.lr));
  try {
    have_ckpt = load_checkpoint(ckpt, probe, probe_opt, resumed);
  } catch (const std::exception& e) {
    std::cerr << "cannot load " << ckpt << " (different network sizes?): " << e.what() << "\n";
    return 2;
  }
  if (o.resume && !have_ckpt) {
    std::cerr << "--resume: no checkpoint in " << ckpt << "\n";
    return 2;
  }
  return 0;
}

// What every rank of a data-parallel run must agree on: the network's sizes, the total number of
// environments and the rest of the run's configuration (a mismatch would all-reduce gradients of
// different shapes, or train different problems under one log).
std::uint64_t config_hash(const Options& o) {
  std::ostringstream s;
  s << "envs=" << o.envs << " hidden=" << o.hidden << " mlp=";
  for (int w : o.mlp) s << w << ',';
  s << " steps=" << o.steps << " epochs=" << o.epochs << " minibatches=" << o.minibatches
    << " seed=" << o.seed << " curriculum=" << o.curriculum << " rule=" << o.rule
    << " iterations=" << o.iterations << " bc=" << o.bc_iterations << " lr=" << o.lr
    << " entropy=" << o.entropy << " schedule=" << o.schedule << " init_std=" << o.init_std
    << " action_clip=" << o.action_clip << " randomization=" << !o.no_randomization;
  const std::string text = s.str();
  return fnv1a(text.data(), text.size());
}

// The process group of --distributed (world size 1 without it); nullptr after printing the
// one-line reason.
std::unique_ptr<ProcessGroup> join_group(const Options& o) {
  DistributedConfig dc;
  if (o.distributed) {
    if (const std::string e = distributed_config_from_env(dc); !e.empty()) {
      std::cerr << "phasesync-train: " << e << "\n";
      return nullptr;
    }
    dc.timeout = std::chrono::seconds(o.dist_timeout_s);
    if (o.envs % dc.world_size != 0) {
      std::cerr << "phasesync-train: --envs " << o.envs << " is not a multiple of the world size "
                << dc.world_size << "\n";
      return nullptr;
    }
  }
  try {
    auto group = std::make_unique<ProcessGroup>(dc);
    group->require_same(config_hash(o),
                        "their configuration (--envs, --hidden, --mlp, --steps, --seed, ...: give "
                        "every rank the same options)");
    return group;
  } catch (const std::exception& e) {
    std::cerr << "phasesync-train: rank " << dc.rank << ": " << e.what() << "\n";
    return nullptr;
  }
}

int run(const Options& o, ProcessGroup& group);

}  // namespace

int main(int argc, char** argv) {
  reexec_once(argv, set_library_environment);
  tune_malloc();
  Options o;
  CLI::App app{"phasesync-train: PPO for the PhaseSync-Exo recurrent walking policy"};
  add_options(app, o);
  CLI11_PARSE(app, argc, argv);
  apply_defaults(o);
  torch::set_num_threads(std::max(1, o.torch_threads));
  if (!select_gemm(o.gemm)) std::cerr << "note: dnnl_sgemm not found, --gemm torch\n";
  torch::manual_seed(o.seed);
  const std::unique_ptr<ProcessGroup> group = join_group(o);
  if (!group) return 2;
  try {
    return run(o, *group);
  } catch (const std::exception& e) {
    // A collective that failed: a peer died or stalled past --dist-timeout.
    std::cerr << "phasesync-train: rank " << group->rank() << ": " << e.what() << "\n";
    return 1;
  }
}

namespace {

int run(const Options& o, ProcessGroup& group) {
  const bool writer = group.rank() == 0;
  phasesync_sim::WalkEnvConfig ec;
  // Before --fresh deletes anything.
  if (const std::string e = env_config(o, ec); !e.empty()) {
    std::cerr << "phasesync-train: " << e << "\n";
    return 2;
  }
  ec.num_envs = o.envs / group.world_size();
  ec.first_env_index = ec.num_envs * group.rank();
  const fs::path out(o.out);
  const fs::path ckpt = out / "checkpoint";
  if (o.fresh && o.resume) {
    std::cerr << "--fresh and --resume exclude each other\n";
    return 2;
  }
  if (const std::string foreign = foreign_run_files(out, ckpt); !foreign.empty()) {
    std::cerr << "phasesync-train: --out " << out.string() << ": " << foreign
              << "; it is left untouched, with or without --fresh (give another --out)\n";
    return 2;
  }
  if (o.fresh && writer) {
    fs::remove_all(ckpt);
    fs::remove(out / "log.csv");
  }
  if (writer) fs::create_directories(out);
  // The other ranks read the checkpoint after rank 0's --fresh (a barrier).
  group.require_same(0, "nothing (a barrier)");

  // A resumed run re-seeds the environments with the iteration so it does not replay episodes.
  TrainState resumed;
  bool have_ckpt = false;
  if (const int rc = probe_checkpoint(o, ckpt, have_ckpt, resumed); rc != 0) return rc;
  group.require_same(have_ckpt ? std::uint64_t(resumed.iteration) + 1 : 0,
                     "the checkpoint they resume from (--out must be on a file system every rank "
                     "sees)");
  if (have_ckpt) ec.seed = o.seed + std::uint64_t(resumed.iteration) * 1000003ull;
  OnPolicyRunner trainer(o, ec, group);
  if (have_ckpt) {
    load_checkpoint(ckpt, trainer.net(), trainer.adam(), trainer.state());
    if (o.schedule == "fixed") trainer.state().lr = o.lr;
    set_lr(trainer.adam(), trainer.state().lr);
    if (!o.quiet && writer) {
      std::cout << "resumed " << ckpt << " at iteration " << trainer.state().iteration << " ("
                << trainer.state().samples << " samples)\n";
    }
  }
  trainer.broadcast_from_rank0();
  if (!o.quiet && writer && group.distributed()) {
    std::cout << "data parallel: " << group.world_size() << " ranks of " << ec.num_envs
              << " environments\n";
  }
  if (o.selfcheck) {
    return !writer || export_and_check(trainer, o, out / "policy.safetensors") ? 0 : 1;
  }
  // --smoke's own verdict is the losses' and the export's (learn); train/tests/ check the run's
  // checkpoint and export further (trainer_smoke_outputs).
  const bool ok = learn(trainer, o, out, ckpt);
  if (o.smoke && writer)
    std::cout << "smoke: " << (ok ? "OK" : "FAILED")
              << " (losses finite, export matches RecurrentActor)\n";
  return ok ? 0 : 1;
}

}  // namespace
