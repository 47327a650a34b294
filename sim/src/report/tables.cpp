#include "phasesync_sim/report/tables.hpp"

#include <cmath>

namespace phasesync_sim {

std::string harness_note(const RunInfo& info) {
  const bool harness = config_value(info, "harness") == "true";
  const bool feed = config_value(info, "policy") == "feed-through";
  std::string s = "Policy `" + config_value(info, "policy") + "`, " +
                  (harness ? "harness (test rig)" : "free mode") + ", seed " +
                  config_value(info, "seed") + ".";
  const std::string human = config_value(info, "human_phase");
  if (!human.empty()) s += " Human phase given to the rules: " + human + ".";
  if (feed) {
    s += harness ? " Feed-through in the harness is a rig check of the protocol, not walking: the "
                   "harness carries the body and the robot plays the delivered reference."
                 : " The feed-through policy has no balance of its own: free-mode numbers with it "
                   "are not the paper's walking policy.";
  }
  // A run cut by the smoke-test options is not the protocol: say so where its numbers are read.
  // (A rollout has no protocol length; its --duration is its length.)
  const std::string limit = config_value(info, "trials_limit");
  const std::string duration = config_value(info, "duration_s");
  const bool cut_trials = !limit.empty() && limit != "-1";
  const bool cut_time = info.study != "rollout" && !duration.empty() && duration != "protocol";
  if (cut_trials || cut_time) {
    s += " **Shortened run:**";
    if (cut_trials)
      s += " only the first " + limit + " trials of the protocol's list (--trials-limit)";
    if (cut_trials && cut_time) s += ",";
    if (cut_time)
      s += " a " + duration + " s evaluation window instead of the protocol's (--duration)";
    s += "; not comparable with the paper's figures.";
  }
  return s + "\n";
}

void rule_table_head(std::ostringstream& md, const std::vector<RuleSummary>& rules,
                     bool reacquisition_labels, const char* paper) {
  md << "| Metric";
  // A rule without a completed trial has no means (sample_stats.hpp): its cells are "—", and
  // its title says why.
  for (const RuleSummary& s : rules) {
    md << " | " << rule_title(s.rule, reacquisition_labels)
       << (s.trials > 0 && s.completed == 0 ? " (no completed trial: no means)" : "");
  }
  if (paper) md << " | " << paper;
  md << " |\n|---";
  for (std::size_t i = 0; i < rules.size() + (paper ? 1 : 0); ++i) md << "|---";
  md << "|\n";
}

void rule_table_row(std::ostringstream& md, const std::string& metric,
                    const std::vector<RuleSummary>& rules, const RuleCell& cell,
                    const char* paper) {
  md << "| " << metric;
  for (const RuleSummary& s : rules) md << " | " << cell(s);
  if (paper) md << " | " << paper;
  md << " |\n";
}

std::string completed_and_falls(const RuleSummary& s) {
  return std::to_string(s.completed) + " / " + std::to_string(s.falls);
}

void rule_table_rows(std::ostringstream& md, const std::vector<RuleSummary>& rules,
                     const std::vector<RuleRow>& rows) {
  for (const RuleRow& row : rows) rule_table_row(md, row.metric, rules, row.cell, row.paper);
}

RuleCell fixed_cell(double RuleSummary::*field, int decimals) {
  return [field, decimals](const RuleSummary& s) { return fixed(s.*field, decimals); };
}

void sensed_human_rows(std::ostringstream& md, const std::vector<RuleSummary>& rules) {
  if (rules.empty() || !std::isfinite(rules.front().human_estimate_mae_deg)) return;
  rule_table_rows(md, rules,
                  {{"Estimated phi_h MAE to true (°)",
                    fixed_cell(&RuleSummary::human_estimate_mae_deg, 2), "–"},
                   {"Estimate valid (share of steps)",
                    fixed_cell(&RuleSummary::human_estimate_valid_fraction, 3), "–"},
                   {"Reconstructed hip RMSE (°)",
                    fixed_cell(&RuleSummary::reconstructed_hip_rmse_deg, 2), "5.03 (Table I)"}});
}

}  // namespace phasesync_sim
