// A study of phasesync-sim and the registry of studies (docs/architecture.md, "sim/").
//
// A study is one file in sim/src/studies/ (<name>.cpp; the `rollout` study is single_rollout.cpp,
// apart from the rollout layer's rollout.cpp) and one line in sim/src/studies/registry.cpp: its
// name and help text (a StudyEntry), its options, and either
//  - a TrialStudy: the rules it runs by default, its trial list, its own per-trial analysis, and
//    the study-specific parts of its summary.json, its table.md and its figures; the shared
//    machinery (common options, the thread pool, trials files, shards and merge, the output
//    directory) does the rest; or
//  - any other Study, which runs itself (the human-side chain: `human`).
// phasesync-sim builds one subcommand per registry entry; `paper` runs the entries marked
// in_paper and `merge` finds a shard's study by the name its trials file records.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "phasesync/motion_bank.hpp"
#include "phasesync_sim/report/json_output.hpp"
#include "phasesync_sim/report/report_vocabulary.hpp"
#include "phasesync_sim/trials/rule_list.hpp"
#include "phasesync_sim/trials/trial.hpp"

namespace CLI {
class App;
}

namespace phasesync_sim {

// What every study run gets from the program.
struct StudyContext {
  std::string version;  // "phasesync-sim <version>", written into every output
  const phasesync::MotionBankView<double>& bank;
};

class Study {
 public:
  virtual ~Study() = default;
  // Declares the study's options on its subcommand, bound to members of this object.
  virtual void add_options(CLI::App& command) = 0;
  // Runs the study as parsed; throws std::exception (with a message for the user) on failure.
  virtual void run(const StudyContext& context) = 0;
};

struct StudyEntry {
  std::string name;       // subcommand and output name
  std::string help;       // one line for --help
  bool in_paper = false;  // `phasesync-sim paper` runs it, in registry order, into OUT/<name>
  std::function<std::unique_ptr<Study>()> make;
};

// The registered studies in registry order (the built-in ones first).
const std::vector<StudyEntry>& study_registry();
// Adds a study after the built-in ones (a test's or a tool's own); throws std::invalid_argument
// when the name is taken.
void register_study(StudyEntry entry);
// The entry of that name, or nullptr.
const StudyEntry* find_study(const std::string& name);

// --- Studies made of trials ----------------------------------------------------------------------

// Collects a study's trials in their fixed order and gives each its index and seed.
class TrialList {
 public:
  TrialList(const EvaluationOptions& options, std::vector<RuleSpec> rules);
  const EvaluationOptions& options() const { return options_; }
  const std::vector<RuleSpec>& rules() const { return rules_; }
  // The only rule under test; throws std::invalid_argument naming the study otherwise.
  const RuleSpec& single_rule(const std::string& study) const;
  // A trial of `rule` with the run's synchronizer gains, harness and human sensing.
  TrialSpec start(const RuleSpec& rule) const;
  // Appends a trial: numbers it, derives its seed from (run seed, index) and mirrors the spec's
  // variant, start phase and onset offsets into its rollout configuration.
  void add(TrialSpec trial);
  long size() const { return long(trials_.size()); }
  std::vector<TrialSpec> take() { return std::move(trials_); }

 private:
  const EvaluationOptions& options_;
  std::vector<RuleSpec> rules_;
  std::vector<TrialSpec> trials_;
};

// The timing studies' window (Section VIII-C): 2 s fixed-clock warm-up at trial.cadence, then
// `duration_s` (default 20 s) at trial.cadence_after; statistics from the onset, the last 10 s
// steady, the first 2 s the acquisition window.
void apply_timing_window(TrialSpec& trial, const EvaluationOptions& options);

// What a study's figures are drawn from.
struct FigureInput {
  const std::string& out_dir;
  const RunInfo& info;
  const std::vector<TrialRecord>& records;
  const phasesync::MotionBankView<double>& bank;
  // Rollout time series are read from <dir>/rollouts/<name>.csv of the first dir that has them.
  const std::vector<std::string>& series_dirs;
};

class TrialStudy : public Study {
 public:
  explicit TrialStudy(std::string name) : name_(std::move(name)) {}
  const std::string& name() const { return name_; }

  // The common options (sim/src/studies/trial_study.cpp) and then add_study_options().
  void add_options(CLI::App& command) final;
  // Runs the trials into options().out_dir and writes the run's outputs (run_trial_study).
  void run(const StudyContext& context) final;
  // The options the common ones were parsed into (or are set by `paper` and by tests).
  EvaluationOptions& options() { return options_; }
  const EvaluationOptions& options() const { return options_; }

  // Comma list of the protocol's rules, used when --rule is not given.
  virtual std::string default_rules() const = 0;
  // The whole trial list (before --trials-limit and --shard), in the study's fixed order.
  // Throws std::invalid_argument for bad options.
  virtual void make_trials(TrialList& trials) const = 0;
  // The study's own options as configuration entries (after the common ones).
  virtual void describe(ConfigList& config) const { (void)config; }
  // The study's own sections of summary.json (after the common ones and "rules").
  virtual void add_summary(Json& summary, const RunInfo& info,
                           const std::vector<TrialRecord>& records) const {
    (void)summary, (void)info, (void)records;
  }
  // table.md without the closing line (trial count, wall time, version).
  virtual std::string table(const RunInfo& info, const std::vector<TrialRecord>& records) const = 0;
  // Writes the study's figures into in.out_dir; a figure that cannot be drawn adds a note to
  // table.md instead. By default: fig9_phase_error.svg when the study has a phase-error panel.
  virtual void write_figures(const FigureInput& in, std::vector<std::string>& notes) const;
  // The title of the study's Fig. 9 panel (its own and the combined one of `paper` and `merge`);
  // empty: the study has no Fig. 9.
  virtual std::string phase_error_panel() const { return ""; }
  // The study's own analysis of a finished trial, into the record's study values under the
  // study's trials.csv columns (study_columns()); none by default.
  virtual void analyse_trial(const TrialSpec& spec, const std::vector<RolloutSample>& samples,
                             bool completed, StudyValues& values) const {
    (void)spec, (void)samples, (void)completed, (void)values;
  }

 protected:
  virtual void add_study_options(CLI::App& command) { (void)command; }
  // True for a study of exactly one rollout (add_common_options).
  virtual bool single_trial() const { return false; }

 private:
  std::string name_;
  EvaluationOptions options_;
  std::string shard_text_ = "1/1";
};

// A new instance of the registered trial study `name`; throws std::invalid_argument when there is
// none.
std::unique_ptr<TrialStudy> make_trial_study(const std::string& name);

// The common options of every trial study and of `paper`, declared in one place; `shard_text`
// receives --shard K/N, which finish_common_options() parses and checks.
// single_trial: the study runs one rollout (rollout): --rule takes one rule, and there is no
// --shard or --trials-limit.
void add_common_options(CLI::App& command, EvaluationOptions& options, std::string& shard_text,
                        bool single_trial = false);
void finish_common_options(EvaluationOptions& options, const std::string& shard_text);

// The whole trial list of a study for these options (before --trials-limit and --shard).
std::vector<TrialSpec> make_trials(const TrialStudy& study, const EvaluationOptions& options);
// Number of trials of the full study after --trials-limit (what the shards together cover).
long total_trials(const TrialStudy& study, const EvaluationOptions& options);
// A number as a configuration value ("%.10g").
std::string config_number(double v);
// The run configuration as key/value pairs (kept in trials files and summary.json).
ConfigList describe_options(const TrialStudy& study, const EvaluationOptions& options);

// Runs a trial study into options.out_dir (the one place a run's output directory is written:
// write_run_directory) and returns its records and RunInfo. Progress goes to stderr unless
// options.quiet.
std::vector<TrialRecord> run_trial_study(const TrialStudy& study, const EvaluationOptions& options,
                                         const PolicyFactory& factory, const StudyContext& context,
                                         RunInfo& info);

// Writes a run's directory: trials.csv and curves.csv always, and summary.json, table.md and
// the figures when the records are the whole study (info.shard_count == 1).
void write_run_directory(const TrialStudy& study, const std::string& dir, const RunInfo& info,
                         const std::vector<TrialRecord>& records,
                         const phasesync::MotionBankView<double>& bank,
                         const std::vector<std::string>& series_dirs);

}  // namespace phasesync_sim
