#include "phasesync_sim/report/summary.hpp"

#include <cmath>
#include <initializer_list>
#include <string>

#include "phasesync_sim/studies/study.hpp"

namespace phasesync_sim {

namespace {

// A figure of RuleSummary and its key; counts are written as integers, means through
// json_number().
struct Field {
  const char* key;
  long RuleSummary::*count = nullptr;
  double RuleSummary::*mean = nullptr;
};

void add_fields(Json& j, const RuleSummary& s, std::initializer_list<Field> fields) {
  for (const Field& f : fields) {
    if (f.count) {
      j[f.key] = s.*f.count;
    } else {
      j[f.key] = json_number(s.*f.mean);
    }
  }
}

}  // namespace

Json rule_json(const RuleSummary& s) {
  using S = RuleSummary;
  Json j = Json::object();
  add_fields(j, s,
             {{"trials", &S::trials},
              {"completed", &S::completed},
              {"falls", &S::falls},
              {"phase_mae_deg", nullptr, &S::phase_mae_deg},
              {"steady_phase_mae_deg", nullptr, &S::steady_phase_mae_deg},
              {"hip_rmse_to_human_deg", nullptr, &S::hip_rmse_to_human_deg},
              {"hip_rmse_to_ref_deg", nullptr, &S::hip_rmse_to_ref_deg},
              {"ref0to2s_hip_rmse_deg", nullptr, &S::ref0to2s_hip_rmse_deg},
              {"final_lag_cycles", nullptr, &S::final_lag_cycles},
              {"onset_jumps", &S::onset_jumps},
              {"backward_jumps", &S::backward_jumps}});
  if (std::isfinite(s.human_estimate_mae_deg)) {
    add_fields(j, s,
               {{"human_estimate_mae_deg", nullptr, &S::human_estimate_mae_deg},
                {"human_estimate_valid_fraction", nullptr, &S::human_estimate_valid_fraction},
                {"reconstructed_hip_rmse_deg", nullptr, &S::reconstructed_hip_rmse_deg}});
  }
  add_fields(j, s,
             {{"final_lag_abs_cycles", nullptr, &S::final_lag_abs_cycles},
              {"trials_with_onset_jumps", &S::trials_with_onset_jumps},
              {"trials_with_backward_jumps", &S::trials_with_backward_jumps},
              {"knee_rmse_to_ref_deg", nullptr, &S::knee_rmse_to_ref_deg},
              {"ankle_rmse_to_ref_deg", nullptr, &S::ankle_rmse_to_ref_deg},
              {"hip_correlation", nullptr, &S::hip_correlation},
              {"knee_correlation", nullptr, &S::knee_correlation},
              {"ankle_correlation", nullptr, &S::ankle_correlation},
              {"hip_amplitude_ratio", nullptr, &S::hip_amplitude_ratio},
              {"policy_failures", &S::policy_failures}});
  return j;
}

void add_tracking_json(Json& j, const RuleSummary& s) {
  using S = RuleSummary;
  add_fields(j, s,
             {{"trials", &S::trials},
              {"completed", &S::completed},
              {"hip_rmse_deg", nullptr, &S::hip_rmse_to_ref_deg},
              {"knee_rmse_deg", nullptr, &S::knee_rmse_to_ref_deg},
              {"ankle_rmse_deg", nullptr, &S::ankle_rmse_to_ref_deg},
              {"hip_correlation", nullptr, &S::hip_correlation},
              {"knee_correlation", nullptr, &S::knee_correlation},
              {"ankle_correlation", nullptr, &S::ankle_correlation},
              {"hip_amplitude_ratio", nullptr, &S::hip_amplitude_ratio}});
}

Json summary(const TrialStudy& study, const RunInfo& info,
             const std::vector<TrialRecord>& records) {
  Json j = Json::object();
  j["schema"] = "phasesync-sim-summary/1";
  j["version"] = info.version;
  j["evaluation"] = info.study;
  j["policy"] = config_value(info, "policy");
  j["harness"] = config_value(info, "harness") == "true";
  const std::string seed = config_value(info, "seed");
  j["seed"] = seed.empty() ? 0ull : std::stoull(seed);
  j["threads"] = info.threads;
  j["shards_merged"] = info.shards_merged;
  j["wall_time_s"] = json_number(info.wall_time_s);
  j["trials_total"] = info.total_trials;
  Json& configuration = j["configuration"] = Json::object();
  for (const auto& kv : info.config) configuration[kv.first] = kv.second;
  j["trials_file"] = "trials.csv";
  Json& rules = j["rules"] = Json::object();
  for (const RuleSummary& s : rule_summaries(records, false)) rules[s.rule] = rule_json(s);
  study.add_summary(j, info, records);
  return j;
}

std::string summary_json(const TrialStudy& study, const RunInfo& info,
                         const std::vector<TrialRecord>& records) {
  return json_text(summary(study, info, records));
}

}  // namespace phasesync_sim
