// The machinery every trial study shares: its trial list, its common options and its
// configuration entries (study.hpp).
#include "phasesync_sim/studies/study.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "phasesync/paper_defaults.hpp"
#include "phasesync_sim/cli/engine_option.hpp"
#include "phasesync_sim/common/strict_number.hpp"
#include "phasesync_sim/report/figures.hpp"

namespace phasesync_sim {

namespace {

// The synchronizer configuration of one rule with the command-line gain overrides.
phasesync::SynchronizerConfig<double> rule_config(const RuleSpec& rule, const GainOverrides& g) {
  phasesync::SynchronizerConfig<double> c;
  c.rate.rule = rule.rule;
  if (g.kh) c.rate.human_gain = *g.kh;
  if (g.kr) c.rate.robot_gain = *g.kr;
  if (g.krrc) c.rate.rrc_gain = *g.krrc;
  if (g.bound) c.rate.bound = *g.bound;
  return c;
}

std::vector<RuleSpec> study_rules(const TrialStudy& study, const EvaluationOptions& o) {
  return parse_rules(o.rules.empty() ? study.default_rules() : o.rules);
}

}  // namespace

TrialList::TrialList(const EvaluationOptions& options, std::vector<RuleSpec> rules)
    : options_(options), rules_(std::move(rules)) {}

const RuleSpec& TrialList::single_rule(const std::string& study) const {
  if (rules_.size() != 1) throw std::invalid_argument(study + ": exactly one rule");
  return rules_.front();
}

TrialSpec TrialList::start(const RuleSpec& rule) const {
  const EvaluationOptions& o = options_;
  TrialSpec t;
  t.rule = rule.label;
  t.config.synchronizer = rule_config(rule, o.gains);
  t.config.sim.harness.enabled = o.harness;
  t.config.sim.engine = o.engine;
  if (o.ground_friction) t.config.sim.ground.friction = *o.ground_friction;
  if (o.mujoco_contact) t.config.sim.mujoco_contact = *o.mujoco_contact;
  t.config.record = true;
  if (o.sensed_human) {
    if (!o.human_sensing_models.human || !o.human_sensing_models.reconstructor) {
      throw std::invalid_argument("sensed human: models not loaded (load_sensing_models)");
    }
    t.config.human_sensing.enabled = true;
    t.config.human_sensing.models = o.human_sensing_models;
  }
  return t;
}

void TrialList::add(TrialSpec t) {
  t.index = long(trials_.size());
  t.seed = trial_seed(options_.seed, t.index);
  t.config.sim.seed = t.seed;
  t.config.variant = t.variant;
  t.config.start_phase_cycles = t.start_phase;
  t.config.onset_common_shift_cycles = t.common_shift;
  t.config.onset_human_offset_cycles = t.human_offset;
  trials_.push_back(std::move(t));
}

void apply_timing_window(TrialSpec& t, const EvaluationOptions& o) {
  t.config.warmup_s = 2.0;
  t.config.duration_s = o.duration_s.value_or(20.0);
  t.config.stats_skip_s = 0.0;
  t.config.steady_window_s = std::min(10.0, t.config.duration_s);
  t.config.acquisition_window_s = 2.0;
  t.config.cadence = {t.cadence, t.cadence_after, t.config.warmup_s};
}

std::unique_ptr<TrialStudy> make_trial_study(const std::string& name) {
  const StudyEntry* entry = find_study(name);
  if (!entry) throw std::invalid_argument("unknown study '" + name + "'");
  std::unique_ptr<Study> study = entry->make();
  auto* trial_study = dynamic_cast<TrialStudy*>(study.get());
  if (!trial_study) throw std::invalid_argument("study '" + name + "' is not made of trials");
  study.release();
  return std::unique_ptr<TrialStudy>(trial_study);
}

void add_common_options(CLI::App& app, EvaluationOptions& o, std::string& shard_text,
                        bool single_trial) {
  o.policy = "auto";
  app.add_option("--policy", o.policy,
                 "auto (feed-through with --harness, else the shipped walking policy), wfc (the "
                 "shipped data/models/wfc_policy.safetensors), feed-through, or a .safetensors "
                 "actor file")
      ->type_name("POLICY")
      ->capture_default_str();
  app.add_option_function<std::string>(
         "--rule",
         [&o, single_trial](const std::string& text) {
           // parse_rules names an unknown rule; an empty list or an empty item is refused here.
           if (single_trial && text.find(',') != std::string::npos) {
             throw CLI::ValidationError("--rule", "expected one of FC, FC-reset, RRC, HCA, got '" +
                                                      text.substr(0, 64) + "'");
           }
           if (text.empty() || text.front() == ',' || text.back() == ',' ||
               text.find(",,") != std::string::npos) {
             throw CLI::ValidationError("--rule",
                                        "expected a comma list of FC, FC-reset, RRC, "
                                        "HCA, got '" +
                                            text.substr(0, 64) + "'");
           }
           try {
             parse_rules(text);
           } catch (const std::exception& e) {
             throw CLI::ValidationError("--rule", e.what());
           }
           o.rules = text;
         },
         single_trial ? "the rule under test, one of FC, FC-reset, RRC, HCA (default HCA)"
                      : "rule(s) under test, comma list of FC, FC-reset, RRC, HCA (default: the "
                        "protocol's)")
      ->type_name(single_trial ? "RULE" : "RULES");
  // Gains: non-negative and well inside what keeps the rate rule's arithmetic finite; the bound
  // must be below 1 so the cursor always moves forward (reference_rate.hpp).
  add_number_option(app, "--kh", o.gains.kh, 0.0, 1000.0, "HCA human gain k_h (default 6)")
      ->type_name("GAIN");
  add_number_option(app, "--kr", o.gains.kr, 0.0, 1000.0, "HCA robot gain k_r (default 1.5)")
      ->type_name("GAIN");
  add_number_option(app, "--krrc", o.gains.krrc, 0.0, 1000.0, "RRC gain (default 1.5)")
      ->type_name("GAIN");
  add_number_option(app, "--bound", o.gains.bound, 0.0, 0.99, "rate bound b (default 0.10)")
      ->type_name("FRACTION");
  app.add_flag("--harness", o.harness, "test rig: body-weight support and pitch springs");
  add_engine_option(app, o.engine);
  add_contact_options(app, o.ground_friction, o.mujoco_contact);
  app.add_flag("--sensed-human", o.sensed_human,
               "end to end: phi_h estimated from two simulated IMUs (reconstruction + estimator) "
               "instead of the true clock");
  app.add_option("--reconstructor", o.reconstructor,
                 "reconstructor weights for --sensed-human (default: the shipped "
                 "data/models/joint_angle_reconstructor.safetensors) or for consistency's "
                 "--real-human (default: data/models/joint_angle_reconstructor_real.safetensors)")
      ->type_name("FILE");
  add_number_option(app, "--seed", o.seed, std::uint64_t(0),
                    std::numeric_limits<std::uint64_t>::max(),
                    "run seed; trial seeds derive from (seed, trial index)")
      ->type_name("SEED");
  add_number_option(app, "--threads", o.threads, 1, 256, "worker threads")->type_name("THREADS");
  // Time only: a trial's numbers do not depend on the batch (batched_rollouts.hpp), so summaries
  // do not record it.
  add_number_option(app, "--batch", o.batch, 1, 256,
                    "rollouts each worker steps in lockstep, its actor as one matrix-matrix "
                    "product (default " +
                        std::to_string(kDefaultBatch) + "; changes the time only)")
      ->type_name("ROLLOUTS");
  app.add_option(
         "--actor-precision",
         [&o](const CLI::results_t& values) {
           try {
             o.actor_precision = parse_actor_precision(values.front());
           } catch (const std::exception& e) {
             throw CLI::ValidationError("--actor-precision", e.what());
           }
           return true;
         },
         std::string("the recurrent actor's arithmetic: double or float (default ") +
             to_string(EvaluationOptions{}.actor_precision) + "; docs/decisions.md)")
      ->type_name("PRECISION");
  app.add_option("--out", o.out_dir,
                 "output directory; written complete or not at all, refused when it holds an "
                 "earlier run unless --overwrite")
      ->type_name("DIR")
      ->capture_default_str();
  app.add_flag("--overwrite", o.overwrite, "replace the earlier run in --out");
  // One rollout has no trial list to shard or cut (rollout.cpp).
  if (!single_trial) {
    app.add_option("--shard", shard_text, "run only trials with index % N == K-1 (K/N, 1-based)")
        ->type_name("K/N")
        ->capture_default_str();
    // No default shown: "-1" (all trials) is the unset value, outside the range a user may give.
    add_number_option(app, "--trials-limit", o.trials_limit, 1L, 1000000L,
                      "keep only the first L trials of the list (default: all; smoke tests)")
        ->type_name("L")
        ->default_str("");
  }
  add_number_option(app, "--duration", o.duration_s, 0.1, 3600.0,
                    single_trial ? "evaluation length after the onset in s (default: --length)"
                                 : "evaluation window length in s (default: the protocol's; "
                                   "smoke tests)")
      ->type_name("SECONDS");
  app.add_flag(
      "--no-csv", [&o](std::int64_t) { o.write_csv = false; },
      "skip per-rollout CSVs (figure trials are still written)");
  app.add_flag("--quiet", o.quiet, "no progress bar");
}

void finish_common_options(EvaluationOptions& o, const std::string& shard_text) {
  o.policy = resolve_policy_spec(o.policy, o.harness);
  parse_shard(shard_text, o.shard_index, o.shard_count);
  if (o.mujoco_contact && o.engine != Engine::Mujoco) {
    throw std::invalid_argument(
        "--mujoco-solref/--mujoco-solimp: MuJoCo's contact; add --engine "
        "mujoco");
  }
}

void TrialStudy::add_options(CLI::App& command) {
  add_common_options(command, options_, shard_text_, single_trial());
  add_study_options(command);
}

void TrialStudy::run(const StudyContext& context) {
  finish_common_options(options_, shard_text_);
  RunInfo info;
  run_trial_study(*this, options_, make_policy_factory(options_.policy, options_.actor_precision),
                  context, info);
}

void TrialStudy::write_figures(const FigureInput& in, std::vector<std::string>&) const {
  const std::string panel = phase_error_panel();
  if (!panel.empty()) write_fig9(in.out_dir + "/fig9_phase_error.svg", {{panel, &in.records}});
}

std::vector<TrialSpec> make_trials(const TrialStudy& study, const EvaluationOptions& o) {
  if (o.duration_s && !(*o.duration_s > 0)) throw std::invalid_argument("--duration must be > 0");
  TrialList trials(o, study_rules(study, o));
  study.make_trials(trials);
  return trials.take();
}

long total_trials(const TrialStudy& study, const EvaluationOptions& o) {
  const long n = long(make_trials(study, o).size());
  return o.trials_limit >= 0 ? std::min(n, o.trials_limit) : n;
}

std::string config_number(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

ConfigList describe_options(const TrialStudy& study, const EvaluationOptions& o) {
  ConfigList kv;
  std::string rules;
  for (const RuleSpec& r : study_rules(study, o)) rules += (rules.empty() ? "" : ",") + r.label;
  const phasesync::RateRuleConfig<double> defaults;
  const std::string reconstructor =
      o.reconstructor.empty() ? std::string("shipped reconstructor") : o.reconstructor;
  kv.emplace_back("evaluation", study.name());
  kv.emplace_back("policy", o.policy);
  kv.emplace_back("actor_precision", to_string(o.actor_precision));
  kv.emplace_back("rules", rules);
  kv.emplace_back("kh", config_number(o.gains.kh.value_or(defaults.human_gain)));
  kv.emplace_back("kr", config_number(o.gains.kr.value_or(defaults.robot_gain)));
  kv.emplace_back("krrc", config_number(o.gains.krrc.value_or(defaults.rrc_gain)));
  kv.emplace_back("bound", config_number(o.gains.bound.value_or(defaults.bound)));
  kv.emplace_back("harness", o.harness ? "true" : "false");
  kv.emplace_back("engine", engine_name(o.engine));
  // Recorded only when set, so the default runs' summaries stay as they were.
  if (o.ground_friction) kv.emplace_back("ground_friction", config_number(*o.ground_friction));
  if (o.mujoco_contact) {
    const MujocoContact& c = *o.mujoco_contact;
    kv.emplace_back("mujoco_solref",
                    config_number(c.solref_timeconst_s) + "," + config_number(c.solref_dampratio));
    kv.emplace_back("mujoco_solimp", config_number(c.solimp_d0) + "," +
                                         config_number(c.solimp_dmax) + "," +
                                         config_number(c.solimp_width_m));
  }
  const std::string real_reconstructor =
      o.reconstructor.empty() ? std::string("real-data reconstructor") : o.reconstructor;
  kv.emplace_back("human_phase", !o.real_human.empty()
                                     ? "estimated from a real recording's IMUs (" +
                                           real_reconstructor +
                                           "); the human clock is the recording's heel-strike truth"
                                 : o.sensed_human ? "estimated from IMUs (" + reconstructor + ")"
                                                  : "true clock");
  kv.emplace_back("seed", std::to_string(o.seed));
  kv.emplace_back("trials_limit", std::to_string(o.trials_limit));
  kv.emplace_back("duration_s", o.duration_s ? config_number(*o.duration_s) : "protocol");
  study.describe(kv);
  return kv;
}

}  // namespace phasesync_sim
