#include "train_options.hpp"

#include <algorithm>

namespace phasesync_train {

// CLI11 declarations only, hence the length.
void add_options(CLI::App& app, Options& o) {
  app.option_defaults()->always_capture_default();
  app.add_option("--out", o.out, "Run directory (checkpoints, log.csv, policy.safetensors)");
  app.add_option("--curriculum", o.curriculum, "wfc or acc")->check(CLI::IsMember({"wfc", "acc"}));
  app.add_option("--envs", o.envs, "Parallel environments");
  app.add_option("--threads", o.threads, "Threads stepping the simulators");
  app.add_option("--torch-threads", o.torch_threads, "torch::set_num_threads");
  app.add_option("--iterations", o.iterations, "Total PPO iterations (a resumed run continues)");
  app.add_option("--curriculum-iterations", o.curriculum_iterations,
                 "Iterations over which the curriculum grows to the full range (default: the "
                 "paper's WFC 10000, ACC 5000)");
  app.add_option("--steps", o.steps, "Rollout length per environment");
  app.add_option("--epochs", o.epochs);
  app.add_option("--minibatches", o.minibatches);
  app.add_option("--hidden", o.hidden, "GRU units");
  app.add_option("--mlp", o.mlp, "MLP widths")->delimiter(',');
  app.add_option("--lr", o.lr, "Learning rate (default: WFC 1.5e-4, ACC 2e-4)");
  app.add_option("--entropy", o.entropy, "Entropy coefficient (default: WFC 0.004, ACC 0.003)");
  app.add_option("--schedule", o.schedule, "fixed or adaptive (KL)")
      ->check(CLI::IsMember({"fixed", "adaptive"}));
  app.add_option("--desired-kl", o.desired_kl);
  app.add_option("--init-std", o.init_std, "Initial action standard deviation");
  app.add_option("--checkpoint-every", o.checkpoint_every);
  app.add_option("--seed", o.seed);
  app.add_option("--bc-iterations", o.bc_iterations,
                 "Behaviour-cloning warm-start iterations (feed-through reference actions)");
  app.add_option("--rule", o.rule, "Synchronizer rule in training: FC (aligned clocks) or HCA")
      ->check(CLI::IsMember({"FC", "HCA"}));
  app.add_option("--max-minutes", o.max_minutes, "Stop with a checkpoint after this wall time");
  app.add_flag("--no-randomization", o.no_randomization, "Train without domain randomization");
  app.add_option("--phase-shift-prob", o.perturbation.phase_shift_probability,
                 "Per-episode probability of a common reference phase jump")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--phase-shift-min", o.perturbation.phase_shift_min_cycles,
                 "Smallest phase jump magnitude, cycles")
      ->check(CLI::Range(0.0, 0.5));
  app.add_option("--phase-shift-max", o.perturbation.phase_shift_max_cycles,
                 "Largest phase jump magnitude, cycles")
      ->check(CLI::Range(0.0, 0.5));
  app.add_option("--cadence-step-prob", o.perturbation.cadence_step_probability,
                 "Per-episode probability of a cadence step (up to +-15 %)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--derating-prob", o.perturbation.derating_probability,
                 "Per-episode probability of a torque-capability drop to U(--derating-min-scale, "
                 "--derating-max-scale) for 1-4 s")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--derating-min-scale", o.perturbation.derating_min_scale,
                 "Lowest torque capability of a drop")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--derating-max-scale", o.perturbation.derating_max_scale,
                 "Highest torque capability of a drop")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--high-cadence-prob", o.curriculum_cfg.high_cadence_probability,
                 "Per-episode probability of drawing the cadence from [--high-cadence-min, max] "
                 "instead of the whole curriculum range")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--high-cadence-min", o.curriculum_cfg.high_cadence_min,
                 "Lower end of the oversampled cadence range")
      ->check(CLI::Range(0.0, 10.0));
  app.add_option(
         "--wfc-mix-prob", o.curriculum_cfg.wfc_mix_probability,
         "WFC only: per-episode probability of playing a variant drawn uniformly from IDs "
         "0..--wfc-mix-variants-1 instead of the nominal one (0, the default, is the paper's)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--wfc-mix-variants", o.curriculum_cfg.wfc_mix_num_variants,
                 "Number of variants --wfc-mix-prob draws from (13, the ACC set, keeps 13-16 "
                 "held out)")
      ->check(CLI::Range(1, 17));
  app.add_option("--action-clip", o.action_clip,
                 "Bound of the actor output before Eq. 7, recorded in the export's metadata "
                 "(docs/actuation.md)")
      ->check(CLI::Range(phasesync::paper::kMinActionClip, phasesync::paper::kMaxActionClip));
  app.add_flag("--fresh", o.fresh, "Delete the run directory's checkpoint and start over");
  app.add_flag("--resume", o.resume,
               "Require a checkpoint in --out and continue it (without the flag an existing "
               "checkpoint is resumed too; a missing one starts a new run)");
  app.add_flag("--smoke", o.smoke, "CI smoke: 8 envs, GRU 32 / 64-32, 3 iterations, checks");
  app.add_flag("--selfcheck", o.selfcheck,
               "Export the (resumed or fresh) actor and compare RecurrentActor with libtorch");
  app.add_option("--gemm", o.gemm,
                 "Matrix products: dnnl (oneDNN's sgemm, from libtorch's own oneDNN) or torch")
      ->check(CLI::IsMember({"dnnl", "torch"}));
  app.add_flag("--quiet", o.quiet);
}

void apply_defaults(Options& o) {
  if (o.smoke) {
    o.envs = 8;
    o.hidden = 32;
    o.mlp = {64, 32};
    o.iterations = 3;
    o.checkpoint_every = 1;
    o.curriculum_iterations = 3;
    o.bc_iterations = std::min(o.bc_iterations, 1);
  }
  const bool acc = o.curriculum == "acc";
  if (o.lr <= 0) o.lr = acc ? 2e-4 : 1.5e-4;
  if (o.entropy < 0) o.entropy = acc ? 0.003 : 0.004;
  if (o.curriculum_iterations <= 0) o.curriculum_iterations = acc ? 5000 : 10000;
}

std::string env_config(const Options& o, phasesync_sim::WalkEnvConfig& ec) {
  ec.num_envs = o.envs;
  ec.num_threads = o.threads;
  ec.seed = o.seed;
  ec.rule =
      o.rule == "HCA" ? phasesync::RateRule::HumanClockAnchored : phasesync::RateRule::FixedClock;
  if (o.no_randomization) ec.sim.randomization = phasesync_sim::DomainRandomization{};
  ec.perturbation = o.perturbation;
  ec.action_clip = o.action_clip;
  ec.curriculum = o.curriculum_cfg;
  ec.curriculum.kind =
      o.curriculum == "acc" ? phasesync_sim::Curriculum::Acc : phasesync_sim::Curriculum::Wfc;
  for (const std::string& e : {phasesync_sim::perturbation_config_error(ec.perturbation),
                               phasesync_sim::curriculum_config_error(ec.curriculum)}) {
    if (!e.empty()) return e;
  }
  return "";
}

}  // namespace phasesync_train
