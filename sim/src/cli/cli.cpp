#include "phasesync_sim/cli/cli.hpp"

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <vector>

#include "phasesync_sim/common/paper_bank.hpp"
#include "phasesync_sim/report/figures.hpp"
#include "phasesync_sim/report/output_directory.hpp"
#include "phasesync_sim/report/trial_records.hpp"
#include "phasesync_sim/studies/study.hpp"

namespace phasesync_sim {

namespace {

const phasesync::PaperMotionBank<double>& bank() {
  static const auto b = build_paper_bank();
  return *b;
}

// `paper`: every in_paper study with the same common options into OUT/<name>, then the combined
// Fig. 9 of those that have a phase-error panel.
struct PaperCommand {
  EvaluationOptions options;
  std::string shard_text = "1/1";

  void run(const StudyContext& context) {
    const auto t0 = std::chrono::steady_clock::now();
    if (!options.rules.empty()) throw CLI::ValidationError("--rule", "not for paper");
    finish_common_options(options, shard_text);
    const PolicyFactory factory = make_policy_factory(options.policy, options.actor_precision);
    // OUT as a whole is complete or absent; each OUT/<study> also carries its own mark, so a
    // shard's OUT/<study> can be merged on its own.
    StagedOutput root(options.out_dir, options.overwrite);
    std::vector<std::pair<std::string, std::vector<TrialRecord>>> panels;
    for (const StudyEntry& entry : study_registry()) {
      if (!entry.in_paper) continue;
      const std::unique_ptr<TrialStudy> study = make_trial_study(entry.name);
      EvaluationOptions o = options;
      o.out_dir = root.path() + "/" + entry.name;
      o.overwrite = false;
      RunInfo info;
      std::vector<TrialRecord> records = run_trial_study(*study, o, factory, context, info);
      if (!study->phase_error_panel().empty()) {
        panels.emplace_back(study->phase_error_panel(), std::move(records));
      }
    }
    if (options.shard_count == 1) write_combined_fig9(root.path(), panels);
    root.commit(context.version + ": paper");
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("paper evaluation: %.1f s wall on %d thread(s)\n", wall, options.threads);
  }

  static void write_combined_fig9(
      const std::string& root,
      const std::vector<std::pair<std::string, std::vector<TrialRecord>>>& panels) {
    std::vector<PhaseErrorPanel> p;
    for (const auto& kv : panels) p.push_back({kv.first, &kv.second});
    if (p.size() > 1) write_fig9(root + "/fig9_phase_error.svg", p);
  }
};

// `merge`: groups the shard directories by study and merges each group into OUT (one study) or
// OUT/<study> (several), then the combined Fig. 9 when there are several.
struct MergeCommand {
  std::vector<std::string> dirs;
  std::string out = "phasesync-sim-out";
  bool quiet = false;
  bool overwrite = false;

  void check_inputs() const {
    std::error_code ec;
    const std::filesystem::path target = std::filesystem::weakly_canonical(out, ec);
    for (const std::string& d : dirs) {
      if (std::filesystem::weakly_canonical(d, ec) == target) {
        throw std::runtime_error("merge: --out " + out + " is one of the inputs");
      }
      require_complete_output(d);
    }
  }

  void run(const StudyContext& context) const {
    check_inputs();
    StagedOutput root(out, overwrite);
    std::map<std::string, std::vector<std::string>> groups;
    for (const std::string& d : dirs) {
      RunInfo info;
      std::vector<TrialRecord> recs;
      read_trials_files(d, info, recs);
      groups[info.study].push_back(d);
    }
    const std::size_t studies = groups.size();
    std::string study_names;  // "consistency: a, b; reacquisition: c"
    for (const auto& g : groups) {
      study_names += (study_names.empty() ? "" : "; ") + g.first + ":";
      for (const std::string& d : g.second) study_names += " " + d;
    }
    std::vector<std::pair<std::string, std::vector<TrialRecord>>> panels;
    for (const StudyEntry& entry : study_registry()) {  // registry order, as `paper`
      const auto g = groups.find(entry.name);
      if (g == groups.end()) continue;
      const std::unique_ptr<TrialStudy> study = make_trial_study(entry.name);
      RunInfo info;
      std::vector<TrialRecord> recs;
      try {
        recs = merge_shards(g->second, info);
      } catch (const std::runtime_error& e) {
        // Shards of different studies are grouped apart, so each group looks incomplete; say
        // that the inputs mix studies rather than only counting trials.
        if (studies == 1) throw;
        throw std::runtime_error(std::string(e.what()) + " of " + entry.name +
                                 "; the inputs come from " + std::to_string(studies) +
                                 " studies (" + study_names +
                                 "), and each study's shards must all be given");
      }
      info.version = context.version;
      if (studies == 1) {
        write_run_directory(*study, root.path(), info, recs, context.bank, g->second);
      } else {
        StagedOutput sub(root.path() + "/" + entry.name, false);
        write_run_directory(*study, sub.path(), info, recs, context.bank, g->second);
        sub.commit(context.version + ": merged " + entry.name);
      }
      const std::string dir = studies == 1 ? out : out + "/" + entry.name;
      if (!quiet) {
        std::fprintf(stderr, "merged %zu shard(s), %zu %s trials -> %s/summary.json\n",
                     g->second.size(), recs.size(), entry.name.c_str(), dir.c_str());
      }
      if (!study->phase_error_panel().empty()) {
        panels.emplace_back(study->phase_error_panel(), std::move(recs));
      }
      groups.erase(g);
    }
    if (!groups.empty()) {
      throw std::runtime_error("merge: " + groups.begin()->second.front() +
                               " is from an unknown study '" + groups.begin()->first + "'");
    }
    if (studies > 1) PaperCommand::write_combined_fig9(root.path(), panels);
    root.commit(context.version + ": merged");
  }
};

}  // namespace

int run_command_line(int argc, const char* const* argv, const std::string& version) {
  CLI::App app{"phasesync-sim: the PhaseSync-Exo evaluations in the Bullet reference simulator"};
  app.set_version_flag("--version", version);
  app.require_subcommand(1);
  std::string subcommands;  // "consistency, reacquisition, ..., paper, merge"
  // One line per error, naming the option and what it accepts (strict_number.hpp).
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return "phasesync-sim: " + std::string(e.what()) + " (--help lists the options)\n";
  });

  std::vector<std::pair<CLI::App*, std::unique_ptr<Study>>> studies;
  for (const StudyEntry& entry : study_registry()) {
    CLI::App* sub = app.add_subcommand(entry.name, entry.help);
    studies.emplace_back(sub, entry.make());
    studies.back().second->add_options(*sub);
  }
  CLI::App* paper_cmd = app.add_subcommand("paper", "the paper's studies into OUT/<study>");
  CLI::App* merge_cmd = app.add_subcommand("merge", "combine shard outputs into reports");
  bool known_subcommand = argc <= 1 || argv[1][0] == '-';
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
    subcommands += (subcommands.empty() ? "" : ", ") + sub->get_name();
    if (!known_subcommand) known_subcommand = sub->check_name(argv[1]);
  }
  PaperCommand paper;
  add_common_options(*paper_cmd, paper.options, paper.shard_text);
  MergeCommand merge;
  merge_cmd->add_option("dirs", merge.dirs, "shard output directories")
      ->type_name("DIR...")
      ->required()
      ->check(CLI::ExistingDirectory);
  merge_cmd->add_option("--out", merge.out, "output directory")
      ->type_name("DIR")
      ->capture_default_str();
  merge_cmd->add_flag("--quiet", merge.quiet, "no messages");
  merge_cmd->add_flag("--overwrite", merge.overwrite, "replace an earlier run in --out");

  try {
    // CLI11 reports a mistyped subcommand as "A subcommand is required"; name the word instead.
    if (!known_subcommand) {
      throw std::runtime_error("unknown subcommand '" + std::string(argv[1]).substr(0, 64) +
                               "' (expected one of " + subcommands + ")");
    }
    app.parse(argc, argv);
    const StudyContext context{version, bank().view()};
    if (merge_cmd->parsed()) merge.run(context);
    if (paper_cmd->parsed()) paper.run(context);
    for (auto& s : studies) {
      if (s.first->parsed()) s.second->run(context);
    }
  } catch (const CLI::Error& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "phasesync-sim: %s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace phasesync_sim
