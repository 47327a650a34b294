#include "phasesync_sim/report/report_vocabulary.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "phasesync/motion_family.hpp"
#include "phasesync/paper_defaults.hpp"

namespace phasesync_sim {

std::string config_value(const RunInfo& info, const std::string& key) {
  for (const auto& kv : info.config) {
    if (kv.first == key) return kv.second;
  }
  return "";
}

std::vector<std::string> rules_in_order(const std::vector<TrialRecord>& records) {
  std::vector<std::string> rules;
  for (const TrialRecord& r : records) {
    if (std::find(rules.begin(), rules.end(), r.spec.rule) == rules.end()) {
      rules.push_back(r.spec.rule);
    }
  }
  return rules;
}

std::vector<const TrialRecord*> select(const std::vector<TrialRecord>& records,
                                       const TrialPredicate& keep) {
  std::vector<const TrialRecord*> out;
  for (const TrialRecord& r : records) {
    if (keep(r)) out.push_back(&r);
  }
  return out;
}

std::vector<const TrialRecord*> all_of(const std::vector<TrialRecord>& records) {
  return select(records, [](const TrialRecord&) { return true; });
}

double mean_of(const std::vector<const TrialRecord*>& trials, const TrialValue& f,
               bool completed_only) {
  double sum = 0;
  long n = 0;
  for (const TrialRecord* t : trials) {
    if (completed_only && !t->metrics.completed) continue;
    const double v = f(*t);
    if (!std::isfinite(v)) continue;
    sum += v;
    ++n;
  }
  return n ? sum / double(n) : kNaN;
}

RuleSummary summarize(const std::string& rule, const std::vector<const TrialRecord*>& trials) {
  RuleSummary s;
  s.rule = rule;
  for (const TrialRecord* t : trials) {
    const RolloutMetrics& m = t->metrics;
    ++s.trials;
    s.completed += m.completed;
    s.falls += m.fell;
    s.policy_failures += m.policy_failures;
    s.onset_jumps += m.onset_jumps;
    s.backward_jumps += m.backward_jumps;
    s.trials_with_onset_jumps += m.onset_jumps > 0;
    s.trials_with_backward_jumps += m.backward_jumps > 0;
  }
  auto mean = [&](double RolloutMetrics::*field) {
    return mean_of(trials, [field](const TrialRecord& r) { return r.metrics.*field; });
  };
  s.phase_mae_deg = mean(&RolloutMetrics::phase_mae_deg);
  s.steady_phase_mae_deg = mean(&RolloutMetrics::steady_phase_mae_deg);
  s.hip_rmse_to_human_deg = mean(&RolloutMetrics::hip_rmse_to_human_deg);
  s.hip_rmse_to_ref_deg = mean(&RolloutMetrics::hip_rmse_to_ref_deg);
  s.ref0to2s_hip_rmse_deg = mean(&RolloutMetrics::ref0to2s_hip_rmse_deg);
  s.knee_rmse_to_ref_deg = mean(&RolloutMetrics::knee_rmse_to_ref_deg);
  s.ankle_rmse_to_ref_deg = mean(&RolloutMetrics::ankle_rmse_to_ref_deg);
  s.hip_correlation = mean(&RolloutMetrics::hip_correlation);
  s.knee_correlation = mean(&RolloutMetrics::knee_correlation);
  s.ankle_correlation = mean(&RolloutMetrics::ankle_correlation);
  s.hip_amplitude_ratio = mean(&RolloutMetrics::hip_amplitude_ratio);
  s.human_estimate_mae_deg = mean(&RolloutMetrics::human_estimate_mae_deg);
  s.human_estimate_valid_fraction = mean(&RolloutMetrics::human_estimate_valid_fraction);
  s.reconstructed_hip_rmse_deg = mean(&RolloutMetrics::reconstructed_hip_rmse_deg);
  s.final_lag_cycles = mean(&RolloutMetrics::final_lag_cycles);
  s.final_lag_abs_cycles =
      mean_of(trials, [](const TrialRecord& r) { return std::fabs(r.metrics.final_lag_cycles); });
  return s;
}

std::vector<RuleSummary> rule_summaries(const std::vector<TrialRecord>& records, bool shams) {
  std::vector<RuleSummary> out;
  for (const std::string& rule : rules_in_order(records)) {
    const auto trials = select(
        records, [&](const TrialRecord& t) { return t.spec.rule == rule && t.spec.sham == shams; });
    if (shams && trials.empty()) continue;
    out.push_back(summarize(rule, trials));
  }
  return out;
}

const RuleSummary* find_rule(const std::vector<RuleSummary>& summaries, const std::string& rule) {
  for (const RuleSummary& s : summaries) {
    if (s.rule == rule) return &s;
  }
  return nullptr;
}

Paired paired(const std::vector<TrialRecord>& records, const std::string& a, const std::string& b) {
  std::map<long, const TrialRecord*> ra, rb;
  for (const TrialRecord& r : records) {
    if (r.spec.sham) continue;
    if (r.spec.rule == a) ra[r.spec.condition] = &r;
    if (r.spec.rule == b) rb[r.spec.condition] = &r;
  }
  Paired p;
  for (const auto& kv : ra) {
    auto it = rb.find(kv.first);
    if (it == rb.end()) continue;
    const RolloutMetrics& x = kv.second->metrics;
    const RolloutMetrics& y = it->second->metrics;
    ++p.pairs;
    const bool ph = x.phase_mae_deg < y.phase_mae_deg;
    const bool hh = x.hip_rmse_to_human_deg < y.hip_rmse_to_human_deg;
    p.phase_improved += ph;
    p.human_hip_improved += hh;
    p.both_improved += ph && hh;
    p.ref02_improved += x.ref0to2s_hip_rmse_deg < y.ref0to2s_hip_rmse_deg;
  }
  return p;
}

double reduction_pct(double from, double to) {
  return from != 0 && std::isfinite(from) && std::isfinite(to) ? 100.0 * (from - to) / from : kNaN;
}

double cycle_hz(double cadence) {
  return cadence * phasesync::paper::kFrameRateHz / phasesync::paper::kFramesPerCycle;
}

std::string fixed(double v, int decimals, const char* missing) {
  if (!std::isfinite(v)) return missing;
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

std::string signed_fixed(double v, int decimals) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%+.*f", decimals, v);
  return buf;
}

std::string g17(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string rule_title(const std::string& rule, bool reacquisition_labels) {
  return reacquisition_labels && rule == "FC" ? "FC cont." : rule;
}

std::string scales_label(int variant) {
  const auto& v = phasesync::kPaperVariantDesign[variant];
  char buf[64];
  std::snprintf(buf, sizeof buf, "%d: %.3f/%.3f/%.3f", variant, v.hip_scale, v.knee_scale,
                v.ankle_scale);
  return buf;
}

}  // namespace phasesync_sim
