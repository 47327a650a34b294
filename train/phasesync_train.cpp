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
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <iostream>
#include <string>

#include "common/process_setup.hpp"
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
  phasesync_sim::WalkEnvConfig ec;
  // Before --fresh deletes anything.
  if (const std::string e = env_config(o, ec); !e.empty()) {
    std::cerr << "phasesync-train: " << e << "\n";
    return 2;
  }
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
  if (o.fresh) {
    fs::remove_all(ckpt);
    fs::remove(out / "log.csv");
  }
  fs::create_directories(out);

  // A resumed run re-seeds the environments with the iteration so it does not replay episodes.
  TrainState resumed;
  bool have_ckpt = false;
  if (const int rc = probe_checkpoint(o, ckpt, have_ckpt, resumed); rc != 0) return rc;
  if (have_ckpt) ec.seed = o.seed + std::uint64_t(resumed.iteration) * 1000003ull;
  OnPolicyRunner trainer(o, ec);
  if (have_ckpt) {
    load_checkpoint(ckpt, trainer.net(), trainer.adam(), trainer.state());
    if (o.schedule == "fixed") trainer.state().lr = o.lr;
    set_lr(trainer.adam(), trainer.state().lr);
    if (!o.quiet) {
      std::cout << "resumed " << ckpt << " at iteration " << trainer.state().iteration << " ("
                << trainer.state().samples << " samples)\n";
    }
  }
  if (o.selfcheck) return export_and_check(trainer, o, out / "policy.safetensors") ? 0 : 1;
  // --smoke's own verdict is the losses' and the export's (learn); train/tests/ check the run's
  // checkpoint and export further (trainer_smoke_outputs).
  const bool ok = learn(trainer, o, out, ckpt);
  if (o.smoke)
    std::cout << "smoke: " << (ok ? "OK" : "FAILED")
              << " (losses finite, export matches RecurrentActor)\n";
  return ok ? 0 : 1;
}
