#include "train_options.hpp"

#include <algorithm>
#include <cstdlib>
#include <sstream>
#include <string>

#include "phasesync_sim/cli/engine_option.hpp"

namespace phasesync_train {

namespace {
// (0, hi]: CLI::Range(1e-8, hi) would print its low end as "0.000000".
CLI::Validator positive_up_to(double hi) {
  std::ostringstream hi_text;
  hi_text << hi;
  const std::string range = "(0, " + hi_text.str() + "]";
  return CLI::Validator(
      [hi, range](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (end == text.c_str() || *end != '\0' || !(v > 0 && v <= hi)) {
          return "expected a number in " + range + ", got '" + text + "'";
        }
        return "";
      },
      "FLOAT in " + range);
}
}  // namespace

// CLI11 declarations only, hence the length.
void add_options(CLI::App& app, Options& o) {
  app.option_defaults()->always_capture_default();
  app.add_option("--out", o.out, "Run directory (checkpoints, log.csv, policy.safetensors)")
      ->type_name("DIR");
  // Case-insensitive like phasesync-sim's --rule; the value is stored as the member's spelling.
  app.add_option("--curriculum", o.curriculum, "wfc or acc (any case)")
      ->type_name("CURRICULUM")
      ->check(CLI::IsMember({"wfc", "acc"}, CLI::ignore_case));
  app.add_option("--envs", o.envs, "Parallel environments")->check(CLI::Range(1, 65536));
  app.add_option("--threads", o.threads, "Threads stepping the simulators")
      ->check(CLI::Range(1, 256));
  app.add_option("--torch-threads", o.torch_threads, "torch::set_num_threads")
      ->check(CLI::Range(1, 256));
  // At least one: a run of 0 iterations would write only log.csv and exit 0.
  app.add_option("--iterations", o.iterations, "Total PPO iterations (a resumed run continues)")
      ->check(CLI::Range(1, 100000000));
  // -1 (the unset value) is not shown: it is outside the range a user may give.
  app.add_option("--curriculum-iterations", o.curriculum_iterations,
                 "Iterations over which the curriculum grows to the full range (default: the "
                 "paper's WFC 10000, ACC 5000)")
      ->default_str("")
      ->check(CLI::Range(1, 100000000));
  app.add_option("--steps", o.steps, "Rollout length per environment")
      ->check(CLI::Range(1, 100000));
  app.add_option("--epochs", o.epochs, "PPO epochs over each rollout")->check(CLI::Range(1, 1000));
  app.add_option("--minibatches", o.minibatches, "Minibatches per epoch")
      ->check(CLI::Range(1, 65536));
  app.add_option("--hidden", o.hidden, "GRU units")->check(CLI::Range(1, 4096));
  app.add_option("--mlp", o.mlp, "MLP widths, comma list")
      ->type_name("WIDTHS")
      ->delimiter(',')
      ->check(CLI::Range(1, 4096));
  // No "-1 means the default": the curriculum's default applies only when --lr is not given.
  app.add_option("--lr", o.lr, "Learning rate (default: WFC 1.5e-4, ACC 2e-4)")
      ->default_str("")
      ->check(positive_up_to(1.0));
  app.add_option("--entropy", o.entropy, "Entropy coefficient (default: WFC 0.004, ACC 0.003)")
      ->default_str("")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--schedule", o.schedule, "fixed or adaptive (KL)")
      ->type_name("SCHEDULE")
      ->check(CLI::IsMember({"fixed", "adaptive"}, CLI::ignore_case));
  app.add_option("--desired-kl", o.desired_kl,
                 "Target KL divergence of the adaptive learning-rate schedule")
      ->check(positive_up_to(1.0));
  app.add_option("--init-std", o.init_std, "Initial action standard deviation")
      ->check(positive_up_to(10.0));
  app.add_option("--checkpoint-every", o.checkpoint_every,
                 "Iterations between checkpoints (one is also written at the end)")
      ->check(CLI::Range(1, 100000000));
  app.add_option("--seed", o.seed, "Seed of the environments, the network and the minibatches");
  app.add_option("--bc-iterations", o.bc_iterations,
                 "Behaviour-cloning warm-start iterations (feed-through reference actions)")
      ->check(CLI::Range(0, 100000000));
  app.add_option("--rule", o.rule,
                 "Synchronizer rule in training: FC (aligned clocks) or HCA (any case)")
      ->type_name("RULE")
      ->check(CLI::IsMember({"FC", "HCA"}, CLI::ignore_case));
  app.add_option("--max-minutes", o.max_minutes,
                 "Stop with a checkpoint after this wall time (0: no limit)")
      ->check(CLI::Range(0.0, 1e7));
  app.add_flag("--no-randomization", o.no_randomization, "Train without domain randomization");
  phasesync_sim::add_engine_option(app, o.engine);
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
      ->type_name("GEMM")
      ->check(CLI::IsMember({"dnnl", "torch"}, CLI::ignore_case));
  app.add_flag("--quiet", o.quiet, "Print no progress lines (iterations, exports, resumption)");
  app.add_flag("--distributed", o.distributed,
               "Data-parallel PPO over Gloo: RANK, WORLD_SIZE, MASTER_ADDR, MASTER_PORT from the "
               "environment (or SLURM_PROCID, SLURM_NTASKS under srun); --envs is the total");
  app.add_option("--dist-timeout", o.dist_timeout_s,
                 "Seconds a rank waits for the others (joining, and each collective) before it "
                 "stops with an error")
      ->check(CLI::Range(1, 86400));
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
  ec.sim.engine = o.engine;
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
