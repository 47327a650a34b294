// Actuator derating (docs/protocols.md, "Actuator derating"; the paper's supplement): the torque
// capability of some joints drops for a while mid-walk (by default all joints to 50 % from 8 s to
// 12 s, HCA, 5 start phases); reported per window before, during and after the drop, with the time
// the hip tracking takes to recover.
#include "phasesync_sim/studies/derating.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <functional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include "phasesync/paper_defaults.hpp"
#include "phasesync_sim/common/strict_number.hpp"
#include "phasesync_sim/report/tables.hpp"
#include "phasesync_sim/studies/study.hpp"

namespace phasesync_sim {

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

namespace {

WindowMetrics DeratingResult::*const kWindows[3] = {
    &DeratingResult::before, &DeratingResult::during, &DeratingResult::after};

// One trials.csv column of the analysis and where it lives in a DeratingResult.
struct DeratingField {
  StudyColumn column;
  std::function<double(const DeratingResult&)> get;
  std::function<void(DeratingResult&, double)> set;
};

// In trials.csv order: the three windows, then the recovery figures.
const std::vector<DeratingField>& derating_fields() {
  static const std::vector<DeratingField> fields = [] {
    using Kind = StudyColumn::Kind;
    std::vector<DeratingField> f;
    const char* names[3] = {"before", "during", "after"};
    for (int w = 0; w < 3; ++w) {
      const auto m = kWindows[w];
      const std::string prefix = std::string("derating_") + names[w];
      f.push_back({{prefix + "_samples", Kind::Count},
                   [m](const DeratingResult& d) { return double((d.*m).samples); },
                   [m](DeratingResult& d, double v) { (d.*m).samples = long(v); }});
      const std::pair<const char*, double WindowMetrics::*> reals[3] = {
          {"_phase_mae_deg", &WindowMetrics::phase_mae_deg},
          {"_hip_rmse_to_ref_deg", &WindowMetrics::hip_rmse_to_ref_deg},
          {"_hip_rmse_to_human_deg", &WindowMetrics::hip_rmse_to_human_deg}};
      for (const auto& real : reals) {
        const auto field = real.second;
        f.push_back({{prefix + real.first, Kind::Real},
                     [m, field](const DeratingResult& d) { return (d.*m).*field; },
                     [m, field](DeratingResult& d, double v) { (d.*m).*field = v; }});
      }
    }
    f.push_back({{"derating_pre_level_deg", Kind::Real},
                 [](const DeratingResult& d) { return d.pre_level_deg; },
                 [](DeratingResult& d, double v) { d.pre_level_deg = v; }});
    f.push_back({{"derating_threshold_deg", Kind::Real},
                 [](const DeratingResult& d) { return d.threshold_deg; },
                 [](DeratingResult& d, double v) { d.threshold_deg = v; }});
    f.push_back({{"derating_recovery_time_s", Kind::Real},
                 [](const DeratingResult& d) { return d.recovery_time_s; },
                 [](DeratingResult& d, double v) { d.recovery_time_s = v; }});
    f.push_back({{"derating_walking_continues", Kind::Flag},
                 [](const DeratingResult& d) { return d.walking_continues ? 1.0 : 0.0; },
                 [](DeratingResult& d, double v) { d.walking_continues = v != 0; }});
    // A trial the analysis did not see reads as a default DeratingResult.
    for (DeratingField& field : f) field.column.unset = field.get(DeratingResult{});
    return f;
  }();
  return fields;
}

}  // namespace

std::vector<StudyColumn> derating_columns() {
  std::vector<StudyColumn> columns;
  for (const DeratingField& f : derating_fields()) columns.push_back(f.column);
  return columns;
}

void store_derating(const DeratingResult& result, StudyValues& values) {
  for (const DeratingField& f : derating_fields()) values[f.column.name] = f.get(result);
}

DeratingResult derating_of(const TrialRecord& record) {
  DeratingResult d;
  for (const DeratingField& f : derating_fields()) {
    const auto it = record.study_values.find(f.column.name);
    if (it != record.study_values.end()) f.set(d, it->second);
  }
  return d;
}

namespace {

struct DeratingOptions {
  double scale = 0.5;    // torque capability during the drop
  double start_s = 8.0;  // from t = 0 (the warm-up starts at 0, the onset is at 2 s)
  double end_s = 12.0;
  std::string joints = "all";  // "all", or a comma list of hip, knee, ankle or joint names
  int starts = 5;              // start phases k / starts, k = 0..starts-1
  double cadence = 1.0;
};

JointVector derating_scale(const DeratingOptions& d) {
  JointVector s = JointVector::Constant(1.0);
  for (const std::string& item : split_list(lowercase(d.joints))) {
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

std::string derating_table(const RunInfo& info, const std::vector<TrialRecord>& records) {
  std::ostringstream md;
  md << "# Actuator derating\n\n" << harness_note(info);
  md << "\nTorque capability of joints `" << config_value(info, "derating_joints") << "` scaled to "
     << config_value(info, "derating_scale")
     << " from t = " << config_value(info, "derating_start_s") << " s to "
     << config_value(info, "derating_end_s")
     << " s (warm-up 2 s, onset at 2 s). Windows: before = the 5 s before the drop (from the "
        "onset), during, after = drop end to the end of the run. Recovery: first time after the "
        "drop's end when the trailing 1-s hip RMSE to ref returns within max(110 %, +1°) of the "
        "before level.\n\n";
  md << "| Rule | Trials | Walking continues | Phase MAE before/during/after (°) | Hip RMSE to ref "
        "before/during/after (°) | Hip RMSE to human before/during/after (°) | Recovered | Mean "
        "recovery (s) |\n|---|---|---|---|---|---|---|---|\n";
  for (const std::string& rule : rules_in_order(records)) {
    auto t = select(records, [&](const TrialRecord& r) { return r.spec.rule == rule; });
    long walking = 0, recovered = 0;
    double rec_sum = 0;
    for (const TrialRecord* r : t) {
      walking += derating_of(*r).walking_continues;
      if (derating_of(*r).recovery_time_s >= 0) {
        ++recovered;
        rec_sum += derating_of(*r).recovery_time_s;
      }
    }
    auto three = [&](const std::function<double(const TrialRecord&)>& f0,
                     const std::function<double(const TrialRecord&)>& f1,
                     const std::function<double(const TrialRecord&)>& f2) {
      return fixed(mean_of(t, f0, false), 2) + " / " + fixed(mean_of(t, f1, false), 2) + " / " +
             fixed(mean_of(t, f2, false), 2);
    };
    md << "| " << rule << " | " << t.size() << " | " << walking << "/" << t.size() << " | "
       << three([](const TrialRecord& r) { return derating_of(r).before.phase_mae_deg; },
                [](const TrialRecord& r) { return derating_of(r).during.phase_mae_deg; },
                [](const TrialRecord& r) { return derating_of(r).after.phase_mae_deg; })
       << " | "
       << three([](const TrialRecord& r) { return derating_of(r).before.hip_rmse_to_ref_deg; },
                [](const TrialRecord& r) { return derating_of(r).during.hip_rmse_to_ref_deg; },
                [](const TrialRecord& r) { return derating_of(r).after.hip_rmse_to_ref_deg; })
       << " | "
       << three([](const TrialRecord& r) { return derating_of(r).before.hip_rmse_to_human_deg; },
                [](const TrialRecord& r) { return derating_of(r).during.hip_rmse_to_human_deg; },
                [](const TrialRecord& r) { return derating_of(r).after.hip_rmse_to_human_deg; })
       << " | " << recovered << "/" << t.size() << " | "
       << (recovered ? fixed(rec_sum / double(recovered), 2) : std::string("—")) << " |\n";
  }
  md << "\nThe paper's supplement reports that derating confirms continued walking but not a "
        "uniform accuracy or recovery gain; it gives no figures to compare.\n";
  return md.str();
}

// The mean over the trials of one window's figure, formatted.
using WindowField = double WindowMetrics::*;

class DeratingStudy final : public TrialStudy {
 public:
  DeratingStudy() : TrialStudy("derating") {}
  std::string default_rules() const override { return "HCA"; }

  void make_trials(TrialList& trials) const override {
    const DeratingOptions& d = d_;
    if (d.starts < 1) throw std::invalid_argument("derating: --starts must be >= 1");
    if (!(d.scale >= 0 && d.scale <= 1)) throw std::invalid_argument("derating: scale in [0,1]");
    if (!(d.end_s > d.start_s)) throw std::invalid_argument("derating: end must follow start");
    const JointVector scale = derating_scale(d);
    for (int s = 0; s < d.starts; ++s) {
      for (const RuleSpec& rule : trials.rules()) {
        TrialSpec t = trials.start(rule);
        t.condition = s;
        t.start_phase = double(s) / d.starts;
        t.cadence = t.cadence_after = d.cadence;
        t.name = "derating_" + rule.label + "_s" + std::to_string(s);
        apply_timing_window(t, trials.options());
        t.config.derating.enabled = true;
        t.config.derating.start_s = d.start_s;
        t.config.derating.end_s = d.end_s;
        t.config.derating.scale = scale;
        trials.add(t);
      }
    }
  }

  void describe(ConfigList& kv) const override {
    kv.emplace_back("derating_scale", config_number(d_.scale));
    kv.emplace_back("derating_start_s", config_number(d_.start_s));
    kv.emplace_back("derating_end_s", config_number(d_.end_s));
    kv.emplace_back("derating_joints", d_.joints);
    kv.emplace_back("derating_starts", std::to_string(d_.starts));
    kv.emplace_back("derating_cadence", config_number(d_.cadence));
  }

  void add_summary(Json& summary, const RunInfo&,
                   const std::vector<TrialRecord>& records) const override {
    Json& derating = summary["derating"] = Json::object();
    for (const std::string& rule : rules_in_order(records)) {
      derating[rule] =
          rule_summary(select(records, [&](const TrialRecord& r) { return r.spec.rule == rule; }));
    }
  }

  std::string table(const RunInfo& info, const std::vector<TrialRecord>& records) const override {
    return derating_table(info, records);
  }

  void analyse_trial(const TrialSpec& spec, const std::vector<RolloutSample>& samples,
                     bool completed, StudyValues& values) const override {
    if (spec.config.derating.enabled) {
      store_derating(analyse_derating(samples, spec.config, completed), values);
    }
  }

 protected:
  void add_study_options(CLI::App& sub) override {
    add_number_option(sub, "--derate-scale", d_.scale, 0.0, 1.0,
                      "torque capability during the drop")
        ->type_name("FRACTION");
    add_number_option(sub, "--derate-start", d_.start_s, 0.0, 3600.0, "drop start, s from t = 0")
        ->type_name("SECONDS");
    add_number_option(sub, "--derate-end", d_.end_s, 0.0, 3600.0, "drop end, s from t = 0")
        ->type_name("SECONDS");
    sub.add_option("--derate-joints", d_.joints, "all, or comma list of hip/knee/ankle/joint names")
        ->type_name("JOINTS")
        ->capture_default_str();
    add_number_option(sub, "--starts", d_.starts, 1, 1000, "start phases k/starts")
        ->type_name("COUNT");
    add_number_option(sub, "--cadence", d_.cadence, 0.1, 10.0, "cadence scale")->type_name("SCALE");
  }

 private:
  static Json rule_summary(const std::vector<const TrialRecord*>& t) {
    long walking = 0, recovered = 0;
    for (const TrialRecord* r : t) {
      walking += derating_of(*r).walking_continues;
      recovered += derating_of(*r).recovery_time_s >= 0;
    }
    Json j = {{"trials", long(t.size())},
              {"walking_continues", walking},
              {"recovered", recovered},
              {"recovery_time_s_mean", json_number(mean_of(
                                           t,
                                           [](const TrialRecord& r) {
                                             return derating_of(r).recovery_time_s >= 0
                                                        ? derating_of(r).recovery_time_s
                                                        : kNaN;
                                           },
                                           false))}};
    const char* names[3] = {"before", "during", "after"};
    for (int w = 0; w < 3; ++w) {
      const auto m = kWindows[w];
      auto mean = [&](WindowField field) {
        return json_number(mean_of(
            t, [m, field](const TrialRecord& r) { return (derating_of(r).*m).*field; }, false));
      };
      j[names[w]] = {{"phase_mae_deg", mean(&WindowMetrics::phase_mae_deg)},
                     {"hip_rmse_to_ref_deg", mean(&WindowMetrics::hip_rmse_to_ref_deg)},
                     {"hip_rmse_to_human_deg", mean(&WindowMetrics::hip_rmse_to_human_deg)}};
    }
    return j;
  }

  DeratingOptions d_;
};

}  // namespace

std::unique_ptr<Study> make_derating_study() {
  return std::make_unique<DeratingStudy>();
}

}  // namespace phasesync_sim
