#include "phasesync_sim/evaluations.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <limits>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "phasesync/circular_phase.hpp"
#include "phasesync/paper_defaults.hpp"

namespace phasesync_sim {

namespace {

using phasesync::RateRule;

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep)) {
    const auto b = item.find_first_not_of(" \t");
    const auto e = item.find_last_not_of(" \t");
    if (b != std::string::npos) out.push_back(item.substr(b, e - b + 1));
  }
  return out;
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

JointVector derating_scale(const DeratingOptions& d) {
  JointVector s = JointVector::Constant(1.0);
  for (const std::string& item : split(lower(d.joints), ',')) {
    if (item == "all") {
      s.setConstant(d.scale);
      continue;
    }
    bool matched = false;
    for (int j = 0; j < phasesync::kNumJoints; ++j) {
      const std::string name = phasesync::joint_name(j);
      const std::string group = name.substr(name.find('_') + 1);
      if (item == name || item == group) {
        s[j] = d.scale;
        matched = true;
      }
    }
    if (!matched) throw std::invalid_argument("derating: unknown joint '" + item + "'");
  }
  return s;
}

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

std::string signed2(double v) {
  return fmt("%+.2f", v);
}

}  // namespace

const char* evaluation_name(Evaluation kind) noexcept {
  switch (kind) {
    case Evaluation::Grid:
      return "grid";
    case Evaluation::Consistency:
      return "consistency";
    case Evaluation::Reacquisition:
      return "reacquisition";
    case Evaluation::Derating:
      return "derating";
    case Evaluation::Rollout:
      return "rollout";
  }
  return "unknown";
}

bool parse_evaluation(const std::string& name, Evaluation& kind) noexcept {
  for (Evaluation k : {Evaluation::Grid, Evaluation::Consistency, Evaluation::Reacquisition,
                       Evaluation::Derating, Evaluation::Rollout}) {
    if (name == evaluation_name(k)) {
      kind = k;
      return true;
    }
  }
  return false;
}

std::vector<RuleSpec> parse_rules(const std::string& list) {
  std::vector<RuleSpec> rules;
  for (const std::string& item : split(list, ',')) {
    const std::string l = lower(item);
    if (l == "fc" || l == "fc-cont" || l == "fixed-clock") {
      rules.push_back({"FC", RateRule::FixedClock});
    } else if (l == "fc-reset" || l == "reset") {
      rules.push_back({"FC-reset", RateRule::FixedClockReset});
    } else if (l == "rrc") {
      rules.push_back({"RRC", RateRule::RobotRelative});
    } else if (l == "hca") {
      rules.push_back({"HCA", RateRule::HumanClockAnchored});
    } else {
      throw std::invalid_argument("unknown rule '" + item + "' (FC, FC-reset, RRC, HCA)");
    }
  }
  if (rules.empty()) throw std::invalid_argument("empty rule list");
  return rules;
}

std::vector<RuleSpec> default_rules(Evaluation kind) {
  switch (kind) {
    case Evaluation::Grid:
      return parse_rules("RRC");
    case Evaluation::Consistency:
      return parse_rules("FC,RRC,HCA");
    case Evaluation::Reacquisition:
      return parse_rules("FC,FC-reset,HCA");
    case Evaluation::Derating:
    case Evaluation::Rollout:
      break;
  }
  return parse_rules("HCA");
}

std::uint64_t trial_seed(std::uint64_t seed, long index) noexcept {
  // splitmix64 of the run seed combined with the trial index.
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (std::uint64_t(index) + 1ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

void load_sensing_models(EvaluationOptions& o, const phasesync::MotionBankView<double>& bank) {
  if (!o.sensed_human) return;
  const std::string path = o.reconstructor.empty() ? default_reconstructor_path() : o.reconstructor;
  o.human_sensing_models = load_human_sensing_models(bank, path);
}

std::vector<TrialSpec> make_trials(const EvaluationOptions& o) {
  const std::vector<RuleSpec> rules =
      o.rules.empty() ? default_rules(o.kind) : parse_rules(o.rules);
  if (o.duration_s && !(*o.duration_s > 0)) throw std::invalid_argument("--duration must be > 0");
  std::vector<TrialSpec> trials;
  const int n_frames = phasesync::paper::kFramesPerCycle;

  auto base = [&](const RuleSpec& rule) {
    TrialSpec t;
    t.rule = rule.label;
    t.config.synchronizer = rule_config(rule, o.gains);
    t.config.sim.harness.enabled = o.harness;
    t.config.record = true;
    if (o.sensed_human) {
      if (!o.human_sensing_models.human || !o.human_sensing_models.reconstructor) {
        throw std::invalid_argument("sensed human: models not loaded (load_sensing_models)");
      }
      t.config.human_sensing.enabled = true;
      t.config.human_sensing.models = o.human_sensing_models;
    }
    return t;
  };
  auto push = [&](TrialSpec t) {
    t.index = long(trials.size());
    t.seed = trial_seed(o.seed, t.index);
    t.config.sim.seed = t.seed;
    t.config.variant = t.variant;
    t.config.start_phase_cycles = t.start_phase;
    t.config.onset_common_shift_cycles = t.common_shift;
    t.config.onset_human_offset_cycles = t.human_offset;
    trials.push_back(std::move(t));
  };
  // The timing studies (VIII-C): 2 s common warm-up, then 20 s of evaluation.
  auto timing = [&](TrialSpec& t) {
    t.config.warmup_s = 2.0;
    t.config.duration_s = o.duration_s.value_or(20.0);
    t.config.stats_skip_s = 0.0;
    t.config.steady_window_s = std::min(10.0, t.config.duration_s);
    t.config.acquisition_window_s = 2.0;
    t.config.cadence = {t.cadence, t.cadence_after, t.config.warmup_s};
  };

  switch (o.kind) {
    case Evaluation::Grid: {
      if (rules.size() != 1) throw std::invalid_argument("grid: exactly one rule");
      long condition = 0;
      for (int v = 0; v < phasesync::paper::kNumAmplitudeVariants; ++v) {
        for (double cadence : phasesync::paper::kEvaluationCadences) {
          for (int frame : phasesync::paper::kGridStartFrames) {
            TrialSpec t = base(rules[0]);
            t.condition = condition;
            t.variant = v;
            t.cadence = t.cadence_after = cadence;
            t.start_frame = frame;
            t.start_phase = double(frame) / n_frames;
            t.name = "grid_v" + std::string(v < 10 ? "0" : "") + std::to_string(v) + "_c" +
                     fmt("%.2f", cadence) + "_f" + std::to_string(frame);
            t.figure = frame == 0 && ((v == 1 && cadence == 0.50) || (v == 0 && cadence == 1.00) ||
                                      (v == 8 && cadence == 1.60));
            t.config.warmup_s = 0.0;
            t.config.observe_robot_phase = false;  // the grid reports tracking, not timing
            t.config.duration_s = o.duration_s.value_or(10.0);
            t.config.stats_skip_s = std::min(1.0, 0.5 * t.config.duration_s);
            t.config.steady_window_s = t.config.duration_s;
            t.config.acquisition_window_s = 0.0;
            t.config.cadence = {cadence, cadence, 0.0};
            push(t);
          }
          ++condition;
        }
      }
      break;
    }
    case Evaluation::Consistency: {
      long condition = 0;
      for (int s = 0; s < 10; ++s) {
        for (double shift : {-0.15, 0.15}) {
          for (double cadence_after : {0.9, 1.1}) {
            for (const RuleSpec& rule : rules) {
              TrialSpec t = base(rule);
              t.condition = condition;
              t.start_phase = 0.1 * s;
              t.common_shift = shift;
              t.cadence = 1.0;
              t.cadence_after = cadence_after;
              t.name = "consistency_" + rule.label + "_s" + std::to_string(s) + "_shift" +
                       signed2(shift) + "_cad" + fmt("%.2f", cadence_after);
              timing(t);
              push(t);
            }
            ++condition;
          }
        }
      }
      break;
    }
    case Evaluation::Reacquisition: {
      long condition = 0;
      auto add = [&](int s, double offset, double cadence, bool sham) {
        for (const RuleSpec& rule : rules) {
          TrialSpec t = base(rule);
          t.condition = condition;
          t.sham = sham;
          t.start_phase = 0.1 * s;
          t.human_offset = offset;
          t.cadence = t.cadence_after = cadence;
          t.name = "reacquisition_" + rule.label + (sham ? "_sham" : "") + "_s" +
                   std::to_string(s) + "_off" + signed2(offset) + "_cad" + fmt("%.2f", cadence);
          timing(t);
          push(t);
        }
        ++condition;
      };
      for (int s = 0; s < 10; ++s) {
        for (double offset : {-0.25, -0.15, 0.15, 0.25}) {
          for (double cadence : {0.9, 1.1}) add(s, offset, cadence, false);
        }
      }
      for (int s = 0; s < 10; ++s) {
        for (double cadence : {0.9, 1.1}) add(s, 0.0, cadence, true);
      }
      break;
    }
    case Evaluation::Derating: {
      const DeratingOptions& d = o.derating;
      if (d.starts < 1) throw std::invalid_argument("derating: --starts must be >= 1");
      if (!(d.scale >= 0 && d.scale <= 1)) throw std::invalid_argument("derating: scale in [0,1]");
      if (!(d.end_s > d.start_s)) throw std::invalid_argument("derating: end must follow start");
      const JointVector scale = derating_scale(d);
      for (int s = 0; s < d.starts; ++s) {
        for (const RuleSpec& rule : rules) {
          TrialSpec t = base(rule);
          t.condition = s;
          t.start_phase = double(s) / d.starts;
          t.cadence = t.cadence_after = d.cadence;
          t.name = "derating_" + rule.label + "_s" + std::to_string(s);
          timing(t);
          t.config.derating.enabled = true;
          t.config.derating.start_s = d.start_s;
          t.config.derating.end_s = d.end_s;
          t.config.derating.scale = scale;
          push(t);
        }
      }
      break;
    }
    case Evaluation::Rollout: {
      const SingleRolloutOptions& r = o.rollout;
      if (rules.size() != 1) throw std::invalid_argument("rollout: exactly one rule");
      TrialSpec t = base(rules[0]);
      t.variant = r.variant;
      t.start_phase = r.start_phase_cycles;
      t.human_offset = r.human_offset_cycles;
      t.common_shift = r.common_shift_cycles;
      t.cadence = r.cadence;
      t.cadence_after = r.cadence_step_to.value_or(r.cadence);
      t.figure = true;
      t.name = "rollout_" + rules[0].label;
      t.config.warmup_s = r.warmup_s;
      t.config.duration_s = o.duration_s.value_or(r.duration_s);
      t.config.steady_window_s = std::min(10.0, t.config.duration_s);
      t.config.acquisition_window_s = std::min(2.0, t.config.duration_s);
      t.config.cadence = {t.cadence, t.cadence_after, r.warmup_s};
      push(t);
      break;
    }
  }
  return trials;
}

std::vector<TrialSpec> select_trials(std::vector<TrialSpec> trials, const EvaluationOptions& o) {
  if (o.shard_count < 1 || o.shard_index < 1 || o.shard_index > o.shard_count) {
    throw std::invalid_argument("--shard K/N needs 1 <= K <= N");
  }
  if (o.trials_limit >= 0 && long(trials.size()) > o.trials_limit) {
    trials.resize(std::size_t(o.trials_limit));
  }
  std::vector<TrialSpec> kept;
  for (TrialSpec& t : trials) {
    if (t.index % o.shard_count == o.shard_index - 1) kept.push_back(std::move(t));
  }
  return kept;
}

long total_trials(const EvaluationOptions& o) {
  const long n = long(make_trials(o).size());
  return o.trials_limit >= 0 ? std::min(n, o.trials_limit) : n;
}

DeratingResult analyse_derating(const std::vector<RolloutSample>& samples, const RolloutConfig& c,
                                bool completed) {
  DeratingResult d;
  const double t_end = c.warmup_s + c.duration_s;
  const double pre_start = std::max(c.warmup_s, c.derating.start_s - 5.0);
  d.before = window_metrics(samples, pre_start, c.derating.start_s);
  d.during = window_metrics(samples, c.derating.start_s, c.derating.end_s);
  d.after = window_metrics(samples, c.derating.end_s, t_end);
  d.walking_continues = completed;
  d.pre_level_deg = d.before.hip_rmse_to_ref_deg;
  d.threshold_deg = std::max(1.10 * d.pre_level_deg, d.pre_level_deg + 1.0);
  // Trailing 1-s window of the bilateral hip error, from prefix sums over the samples.
  const long w = std::lround(1.0 / kControlDt);
  std::vector<double> prefix(samples.size() + 1, 0.0);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    double e2 = 0;
    for (int side = 0; side < 2; ++side) {
      const int j = phasesync::joint_index(phasesync::JointGroup::Hip, phasesync::Side(side));
      const double e = samples[i].q_robot[j] - samples[i].q_ref[j];
      e2 += e * e;
    }
    prefix[i + 1] = prefix[i] + e2;
  }
  constexpr double kRadToDeg = 180.0 / kPi;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const double t_window_end = samples[i].time_s + kControlDt;  // window [t_end - 1 s, t_end)
    if (t_window_end < c.derating.end_s - 1e-9 || long(i) + 1 < w) continue;
    const double rmse =
        std::sqrt((prefix[i + 1] - prefix[i + 1 - std::size_t(w)]) / (2.0 * w)) * kRadToDeg;
    if (rmse <= d.threshold_deg) {
      d.recovery_time_s = std::max(0.0, t_window_end - c.derating.end_s);
      break;
    }
  }
  return d;
}

TrialRecord run_trial(const TrialSpec& spec, const phasesync::MotionBankView<double>& bank,
                      Policy& policy, std::vector<RolloutSample>* samples_out) {
  TrialRecord rec;
  rec.spec = spec;
  RolloutResult r = run_rollout(bank, policy, spec.config);
  rec.metrics = r.metrics;
  const long onset = std::lround(spec.config.warmup_s / kControlDt);
  const long total = onset + std::lround(spec.config.duration_s / kControlDt);
  rec.phase_error_curve_deg.assign(std::size_t(total - onset),
                                   std::numeric_limits<float>::quiet_NaN());
  for (std::size_t k = std::size_t(onset); k < r.samples.size(); ++k) {
    const RolloutSample& s = r.samples[k];
    if (!std::isfinite(s.robot_phase_observer)) continue;
    const double e = phasesync::wrap_signed_cycles(s.robot_phase_observer - s.human_phase);
    rec.phase_error_curve_deg[k - std::size_t(onset)] = float(std::fabs(e) * 360.0);
  }
  if (spec.config.derating.enabled) {
    rec.derating = analyse_derating(r.samples, spec.config, r.metrics.completed);
  }
  if (samples_out) *samples_out = std::move(r.samples);
  return rec;
}

std::vector<TrialRecord> run_trials(const std::vector<TrialSpec>& trials,
                                    const phasesync::MotionBankView<double>& bank,
                                    const PolicyFactory& factory, const EvaluationOptions& o,
                                    const ProgressFn& progress) {
  std::vector<TrialRecord> records(trials.size());
  std::atomic<std::size_t> next{0};
  std::atomic<long> done{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  const std::string rollout_dir = o.out_dir + "/rollouts";
  bool need_dir = false;
  for (const TrialSpec& t : trials) need_dir = need_dir || o.write_csv || t.figure;
  if (need_dir) std::filesystem::create_directories(rollout_dir);

  auto worker = [&]() {
    try {
      std::unique_ptr<Policy> policy = factory();
      std::vector<RolloutSample> samples;
      for (;;) {
        const std::size_t i = next.fetch_add(1);
        if (i >= trials.size() || failed.load()) break;
        const TrialSpec& spec = trials[i];
        const bool csv = o.write_csv || spec.figure;
        records[i] = run_trial(spec, bank, *policy, &samples);
        if (csv) {
          RolloutResult r;
          r.config = spec.config;
          r.metrics = records[i].metrics;
          r.samples = std::move(samples);
          write_rollout_csv(rollout_dir + "/" + spec.name + ".csv", r);
          samples = std::move(r.samples);
        }
        done.fetch_add(1);
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      failed.store(true);
    }
  };

  const int n_threads =
      std::max(1, std::min<int>(o.threads, int(std::max<std::size_t>(1, trials.size()))));
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  std::vector<std::thread> pool;
  for (int k = 0; k < n_threads; ++k) pool.emplace_back(worker);
  const long total = long(trials.size());
  while (progress && done.load() < total && !failed.load()) {
    progress(done.load(), total, elapsed());
    // Poll at 5 Hz; a worker finishing a trial is never blocked by this.
    for (int k = 0; k < 20 && done.load() < total && !failed.load(); ++k) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  for (std::thread& t : pool) t.join();
  if (progress) progress(done.load(), total, elapsed());
  if (error) std::rethrow_exception(error);
  return records;
}

std::vector<std::pair<std::string, std::string>> describe_options(const EvaluationOptions& o) {
  std::vector<std::pair<std::string, std::string>> kv;
  auto num = [](double v) { return fmt("%.10g", v); };
  std::string rules;
  for (const RuleSpec& r : o.rules.empty() ? default_rules(o.kind) : parse_rules(o.rules)) {
    rules += (rules.empty() ? "" : ",") + r.label;
  }
  const phasesync::RateRuleConfig<double> defaults;
  kv.emplace_back("evaluation", evaluation_name(o.kind));
  kv.emplace_back("policy", o.policy);
  kv.emplace_back("rules", rules);
  kv.emplace_back("kh", num(o.gains.kh.value_or(defaults.human_gain)));
  kv.emplace_back("kr", num(o.gains.kr.value_or(defaults.robot_gain)));
  kv.emplace_back("krrc", num(o.gains.krrc.value_or(defaults.rrc_gain)));
  kv.emplace_back("bound", num(o.gains.bound.value_or(defaults.bound)));
  kv.emplace_back("harness", o.harness ? "true" : "false");
  kv.emplace_back("human_phase", o.sensed_human ? "estimated from IMUs (" +
                                                      (o.reconstructor.empty()
                                                           ? std::string("shipped reconstructor")
                                                           : o.reconstructor) +
                                                      ")"
                                                : "true clock");
  kv.emplace_back("seed", std::to_string(o.seed));
  kv.emplace_back("trials_limit", std::to_string(o.trials_limit));
  kv.emplace_back("duration_s", o.duration_s ? num(*o.duration_s) : "protocol");
  if (o.kind == Evaluation::Derating) {
    kv.emplace_back("derating_scale", num(o.derating.scale));
    kv.emplace_back("derating_start_s", num(o.derating.start_s));
    kv.emplace_back("derating_end_s", num(o.derating.end_s));
    kv.emplace_back("derating_joints", o.derating.joints);
    kv.emplace_back("derating_starts", std::to_string(o.derating.starts));
    kv.emplace_back("derating_cadence", num(o.derating.cadence));
  }
  if (o.kind == Evaluation::Rollout) {
    const SingleRolloutOptions& r = o.rollout;
    kv.emplace_back("variant", std::to_string(r.variant));
    kv.emplace_back("cadence", num(r.cadence));
    kv.emplace_back("cadence_step_to", num(r.cadence_step_to.value_or(r.cadence)));
    kv.emplace_back("start_phase_cycles", num(r.start_phase_cycles));
    kv.emplace_back("human_offset_cycles", num(r.human_offset_cycles));
    kv.emplace_back("common_shift_cycles", num(r.common_shift_cycles));
    kv.emplace_back("warmup_s", num(r.warmup_s));
    kv.emplace_back("rollout_duration_s", num(r.duration_s));
  }
  return kv;
}

}  // namespace phasesync_sim
