// phasesync-sim: the paper's simulated evaluations (docs/protocols.md) from the command line.
//
//   phasesync-sim consistency   --harness --out out/consistency      (Table IV, Fig. 9)
//   phasesync-sim reacquisition --harness --out out/reacquisition    (Table V, Fig. 9)
//   phasesync-sim grid          --harness --out out/grid             (Table III, Figs. 6-8)
//   phasesync-sim derating      --harness --out out/derating
//   phasesync-sim rollout       --rule RRC --cadence 1.1 --out out/one
//   phasesync-sim paper         --harness --out out/paper            (grid + consistency +
//                                                                      reacquisition)
//   phasesync-sim human         --repeats 5 --out out/human          (IMU -> reconstruction ->
//                                                                      phi_h vs the true clock)
//   phasesync-sim grid --shard 2/8 --out out/grid-2   ...then   phasesync-sim merge out/grid-*
//   --out out/grid
//
// Every run writes trials.csv + curves.csv (machine-readable, one row per trial) and, unless it is
// one shard of several, summary.json, table.md and the figures (docs/summary-schema.md).
#include <unistd.h>
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "phasesync_sim/evaluations.hpp"
#include "phasesync_sim/human_eval.hpp"
#include "phasesync_sim/paper_bank.hpp"
#include "phasesync_sim/report.hpp"

#ifndef PHASESYNC_SIM_VERSION
#define PHASESYNC_SIM_VERSION "0.1.0"
#endif

namespace {

using namespace phasesync_sim;

const std::string kVersion = std::string("phasesync-sim ") + PHASESYNC_SIM_VERSION;

std::string clock_text(double s) {
  if (!(s >= 0) || s > 360000) return "--:--";
  const long t = long(s + 0.5);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%02ld:%02ld", t / 60, t % 60);
  return buf;
}

// Progress bar on stderr: trials done/total, elapsed, ETA. Redrawn in place on a terminal; on a
// pipe or file, one line per 10 % so logs stay short.
ProgressFn progress_bar(const std::string& label, bool quiet) {
  if (quiet) return {};
  const bool tty = isatty(STDERR_FILENO) != 0;
  auto last_decile = std::make_shared<long>(-1);
  return [label, tty, last_decile](long done, long total, double elapsed) {
    const double frac = total ? double(done) / double(total) : 1.0;
    const double eta = done ? elapsed * double(total - done) / double(done) : -1.0;
    const int width = 30;
    const int filled = int(frac * width + 0.5);
    char line[256];
    std::snprintf(line, sizeof line, "%-14s [%s%s] %ld/%ld  elapsed %s  ETA %s", label.c_str(),
                  std::string(std::size_t(filled), '#').c_str(),
                  std::string(std::size_t(width - filled), '.').c_str(), done, total,
                  clock_text(elapsed).c_str(), clock_text(eta).c_str());
    if (tty) {
      std::fprintf(stderr, "\r%s", line);
      if (done == total) std::fprintf(stderr, "\n");
    } else {
      const long decile = long(frac * 10);
      if (decile != *last_decile) {
        *last_decile = decile;
        std::fprintf(stderr, "%s\n", line);
      }
    }
    std::fflush(stderr);
  };
}

struct Cli {
  EvaluationOptions o;
  std::string shard = "1/1";
  std::optional<double> kh, kr, krrc, bound, duration, cadence_step_to;
};

void add_common(CLI::App* app, Cli& c) {
  c.o.policy = "auto";
  app->add_option("--policy", c.o.policy,
                  "auto (feed-through with --harness, else the shipped walking policy), wfc (the "
                  "shipped sim/policies/wfc_policy.safetensors), feed-through, or a .safetensors "
                  "actor file")
      ->capture_default_str();
  app->add_option("--rule", c.o.rules,
                  "rule(s) under test, comma list of FC, FC-reset, RRC, HCA (default: the "
                  "protocol's)");
  app->add_option("--kh", c.kh, "HCA human gain k_h (default 6)");
  app->add_option("--kr", c.kr, "HCA robot gain k_r (default 1.5)");
  app->add_option("--krrc", c.krrc, "RRC gain (default 1.5)");
  app->add_option("--bound", c.bound, "rate bound b (default 0.10)");
  app->add_flag("--harness", c.o.harness, "test rig: body-weight support and pitch springs");
  app->add_flag("--sensed-human", c.o.sensed_human,
                "end to end: phi_h estimated from two simulated IMUs (reconstruction + estimator) "
                "instead of the true clock");
  app->add_option("--reconstructor", c.o.reconstructor,
                  "reconstructor weights for --sensed-human (default: the shipped "
                  "data/models/joint_angle_reconstructor.safetensors)");
  app->add_option("--seed", c.o.seed, "run seed; trial seeds derive from (seed, trial index)")
      ->capture_default_str();
  app->add_option("--threads", c.o.threads, "worker threads")
      ->capture_default_str()
      ->check(CLI::Range(1, 256));
  app->add_option("--out", c.o.out_dir, "output directory")->capture_default_str();
  app->add_option("--shard", c.shard, "run only trials with index % N == K-1 (K/N, 1-based)")
      ->capture_default_str();
  app->add_option("--trials-limit", c.o.trials_limit,
                  "keep only the first L trials of the list (smoke tests)");
  app->add_option("--duration", c.duration, "evaluation window length in s (smoke tests)");
  app->add_flag(
      "--no-csv", [&c](std::int64_t) { c.o.write_csv = false; },
      "skip per-rollout CSVs (figure trials are still written)");
  app->add_flag("--quiet", c.o.quiet, "no progress bar");
}

void finish_options(Cli& c, Evaluation kind) {
  c.o.kind = kind;
  c.o.policy = resolve_policy_spec(c.o.policy, c.o.harness);
  c.o.gains = {c.kh, c.kr, c.krrc, c.bound};
  c.o.duration_s = c.duration;
  c.o.rollout.cadence_step_to = c.cadence_step_to;
  if (std::sscanf(c.shard.c_str(), "%d/%d", &c.o.shard_index, &c.o.shard_count) != 2 ||
      c.o.shard_count < 1 || c.o.shard_index < 1 || c.o.shard_index > c.o.shard_count) {
    throw CLI::ValidationError("--shard", "expected K/N with 1 <= K <= N, got " + c.shard);
  }
}

const phasesync::PaperMotionBank<double>& bank() {
  static const auto b = build_paper_bank();
  return *b;
}

// Runs one evaluation into o.out_dir; returns its records (for the paper command's Fig. 9).
std::vector<TrialRecord> run_evaluation(const EvaluationOptions& o, const PolicyFactory& factory,
                                        RunInfo& info) {
  const auto t0 = std::chrono::steady_clock::now();
  // Fail before the sweep, not after it, when the output folder cannot be made.
  std::filesystem::create_directories(o.out_dir);
  EvaluationOptions with_models = o;
  load_sensing_models(with_models, bank().view());
  std::vector<TrialSpec> all = make_trials(with_models);
  const long total =
      o.trials_limit >= 0 ? std::min<long>(long(all.size()), o.trials_limit) : long(all.size());
  const std::vector<TrialSpec> trials = select_trials(std::move(all), o);
  std::vector<TrialRecord> records = run_trials(trials, bank().view(), factory, with_models,
                                                progress_bar(evaluation_name(o.kind), o.quiet));
  info.kind = o.kind;
  info.config = describe_options(o);
  info.version = kVersion;
  info.threads = o.threads;
  info.total_trials = total;
  info.shard_index = o.shard_index;
  info.shard_count = o.shard_count;
  info.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  write_trials_files(o.out_dir, info, records);
  if (o.shard_count == 1) {
    write_reports(o.out_dir, info, records, bank().view(), {o.out_dir});
    if (!o.quiet) {
      std::fprintf(stderr, "%s: %zu trials in %.1f s -> %s/summary.json, table.md\n",
                   evaluation_name(o.kind), records.size(), info.wall_time_s, o.out_dir.c_str());
    }
  } else if (!o.quiet) {
    std::fprintf(stderr, "%s shard %d/%d: %zu trials in %.1f s -> %s/trials.csv (merge next)\n",
                 evaluation_name(o.kind), o.shard_index, o.shard_count, records.size(),
                 info.wall_time_s, o.out_dir.c_str());
  }
  return records;
}

int merge(const std::vector<std::string>& dirs, const std::string& out, bool quiet) {
  // Group the inputs by evaluation; each group is merged on its own.
  std::map<int, std::vector<std::string>> groups;
  for (const std::string& d : dirs) {
    RunInfo info;
    std::vector<TrialRecord> recs;
    read_trials_files(d, info, recs);
    groups[int(info.kind)].push_back(d);
  }
  std::map<int, std::vector<TrialRecord>> merged;
  for (const auto& g : groups) {
    RunInfo info;
    std::vector<TrialRecord> recs = merge_shards(g.second, info);
    info.version = kVersion;
    const std::string dir =
        groups.size() == 1 ? out : out + "/" + evaluation_name(Evaluation(g.first));
    write_reports(dir, info, recs, bank().view(), g.second);
    write_trials_files(dir, info, recs);
    if (!quiet) {
      std::fprintf(stderr, "merged %zu shard(s), %zu %s trials -> %s/summary.json\n",
                   g.second.size(), recs.size(), evaluation_name(Evaluation(g.first)), dir.c_str());
    }
    merged[g.first] = std::move(recs);
  }
  const auto c = merged.find(int(Evaluation::Consistency));
  const auto r = merged.find(int(Evaluation::Reacquisition));
  if (groups.size() > 1 && c != merged.end() && r != merged.end()) {
    write_fig9(out + "/fig9_phase_error.svg", {{"Human-clock consistency (Table IV)", &c->second},
                                               {"Phase reacquisition (Table V)", &r->second}});
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"phasesync-sim: the PhaseSync-Exo evaluations in the Bullet reference simulator"};
  app.set_version_flag("--version", kVersion);
  app.require_subcommand(1);

  struct Sub {
    Evaluation kind;
    const char* help;
  };
  const Sub subs[] = {
      {Evaluation::Grid, "amplitude-frequency grid: 357 trials (Table III, Figs. 6-8)"},
      {Evaluation::Consistency, "human-clock consistency: FC/RRC/HCA x 40 (Table IV, Fig. 9)"},
      {Evaluation::Reacquisition,
       "phase reacquisition: FC cont./FC reset/HCA x (80 + 20 shams) (Table V, Fig. 9)"},
      {Evaluation::Derating, "temporary actuator derating mid-walk"},
      {Evaluation::Rollout, "one configurable rollout with its CSV time series"},
  };
  std::map<CLI::App*, std::pair<Evaluation, std::unique_ptr<Cli>>> commands;
  for (const Sub& s : subs) {
    CLI::App* sub = app.add_subcommand(evaluation_name(s.kind), s.help);
    auto cli = std::make_unique<Cli>();
    add_common(sub, *cli);
    if (s.kind == Evaluation::Derating) {
      DeratingOptions& d = cli->o.derating;
      sub->add_option("--derate-scale", d.scale, "torque capability during the drop")
          ->capture_default_str();
      sub->add_option("--derate-start", d.start_s, "drop start, s from t = 0")
          ->capture_default_str();
      sub->add_option("--derate-end", d.end_s, "drop end, s from t = 0")->capture_default_str();
      sub->add_option("--derate-joints", d.joints,
                      "all, or comma list of hip/knee/ankle/joint names")
          ->capture_default_str();
      sub->add_option("--starts", d.starts, "start phases k/starts")->capture_default_str();
      sub->add_option("--cadence", d.cadence, "cadence scale")->capture_default_str();
    }
    if (s.kind == Evaluation::Rollout) {
      SingleRolloutOptions& r = cli->o.rollout;
      sub->add_option("--variant", r.variant, "motion variant 0-16")->capture_default_str();
      sub->add_option("--cadence", r.cadence, "cadence scale")->capture_default_str();
      sub->add_option("--cadence-step-to", cli->cadence_step_to, "cadence after the onset");
      sub->add_option("--start-phase", r.start_phase_cycles, "phase at t = 0 (cycles)")
          ->capture_default_str();
      sub->add_option("--offset", r.human_offset_cycles, "human-only offset at onset (cycles)")
          ->capture_default_str();
      sub->add_option("--shift", r.common_shift_cycles, "common shift at onset (cycles)")
          ->capture_default_str();
      sub->add_option("--warmup", r.warmup_s, "FC warm-up before the onset (s)")
          ->capture_default_str();
      sub->add_option("--length", r.duration_s, "evaluation length after the onset (s)")
          ->capture_default_str();
    }
    commands[sub] = {s.kind, std::move(cli)};
  }
  CLI::App* paper = app.add_subcommand(
      "paper", "grid + consistency + reacquisition into OUT/{grid,consistency,reacquisition}");
  Cli paper_cli;
  add_common(paper, paper_cli);
  CLI::App* merge_cmd = app.add_subcommand("merge", "combine shard outputs into reports");
  std::vector<std::string> merge_dirs;
  std::string merge_out = "phasesync-sim-out";
  bool merge_quiet = false;
  merge_cmd->add_option("dirs", merge_dirs, "shard output directories")
      ->required()
      ->check(CLI::ExistingDirectory);
  merge_cmd->add_option("--out", merge_out, "output directory")->capture_default_str();
  merge_cmd->add_flag("--quiet", merge_quiet, "no messages");

  CLI::App* human_cmd = app.add_subcommand(
      "human",
      "the human-side chain alone: kinematic human -> two IMUs -> reconstruction -> phase "
      "estimator (and a time-based baseline) against the true clock (docs/human-phase.md)");
  HumanEvalOptions human_o;
  human_cmd
      ->add_option("--reconstructor", human_o.reconstructor_path,
                   "reconstructor weights (default: the shipped "
                   "data/models/joint_angle_reconstructor.safetensors)")
      ->check(CLI::ExistingFile);
  human_cmd->add_option("--variant", human_o.variant, "amplitude variant 0-16")
      ->capture_default_str();
  human_cmd->add_option("--seed", human_o.seed, "run seed; IMU seeds derive from (seed, repeat)")
      ->capture_default_str();
  human_cmd->add_option("--repeats", human_o.repeats, "repeats with different IMU seeds")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  human_cmd->add_flag(
      "--no-gyro", [&human_o](std::int64_t) { human_o.use_thigh_gyro = false; },
      "do not give the thigh gyro to the estimator");
  human_cmd->add_option("--out", human_o.out_dir, "output directory")->capture_default_str();
  human_cmd->add_flag("--quiet", human_o.quiet, "print nothing");

  CLI11_PARSE(app, argc, argv);
  try {
    if (merge_cmd->parsed()) return merge(merge_dirs, merge_out, merge_quiet);
    if (human_cmd->parsed()) {
      const HumanEvalResult r = run_human_eval(human_o, bank().view());
      write_human_eval_outputs(human_o, r);
      if (!human_o.quiet) {
        std::printf("%s", human_eval_table_md(human_o, r).c_str());
        std::fprintf(stderr, "human: %d repeat(s) in %.1f s -> %s/summary.json, table.md\n",
                     human_o.repeats, r.wall_time_s, human_o.out_dir.c_str());
      }
      return 0;
    }
    if (paper->parsed()) {
      const auto t0 = std::chrono::steady_clock::now();
      const std::string root = paper_cli.o.out_dir;
      std::map<int, std::vector<TrialRecord>> recs;
      if (!paper_cli.o.rules.empty()) throw CLI::ValidationError("--rule", "not for paper");
      finish_options(paper_cli, Evaluation::Grid);
      const PolicyFactory factory = make_policy_factory(paper_cli.o.policy);
      for (Evaluation kind :
           {Evaluation::Grid, Evaluation::Consistency, Evaluation::Reacquisition}) {
        EvaluationOptions o = paper_cli.o;
        o.kind = kind;
        o.out_dir = root + "/" + evaluation_name(kind);
        RunInfo info;
        recs[int(kind)] = run_evaluation(o, factory, info);
      }
      if (paper_cli.o.shard_count == 1) {
        write_fig9(root + "/fig9_phase_error.svg",
                   {{"Human-clock consistency (Table IV)", &recs[int(Evaluation::Consistency)]},
                    {"Phase reacquisition (Table V)", &recs[int(Evaluation::Reacquisition)]}});
      }
      const double wall =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::printf("paper evaluation: %.1f s wall on %d thread(s)\n", wall, paper_cli.o.threads);
      return 0;
    }
    for (auto& kv : commands) {
      if (!kv.first->parsed()) continue;
      Cli& c = *kv.second.second;
      finish_options(c, kv.second.first);
      const PolicyFactory factory = make_policy_factory(c.o.policy);
      RunInfo info;
      run_evaluation(c.o, factory, info);
      return 0;
    }
  } catch (const CLI::Error& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "phasesync-sim: %s\n", e.what());
    return 1;
  }
  return 0;
}
