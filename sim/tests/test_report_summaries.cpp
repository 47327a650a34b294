// The arithmetic behind every table and summary.json (report_vocabulary.hpp): summarize,
// rule_summaries and paired on hand-built trial records whose expected figures are worked out by
// hand below, so that a change in what is counted or averaged fails here and not only in a study.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "phasesync_sim/report_vocabulary.hpp"

using namespace phasesync_sim;

namespace {

TrialRecord record(const std::string& rule, long condition, bool completed, double phase_mae,
                   double hip_human, double ref02) {
  TrialRecord r;
  r.spec.rule = rule;
  r.spec.condition = condition;
  r.metrics.completed = completed;
  r.metrics.fell = !completed;
  r.metrics.phase_mae_deg = phase_mae;
  r.metrics.hip_rmse_to_human_deg = hip_human;
  r.metrics.ref0to2s_hip_rmse_deg = ref02;
  return r;
}

// Three HCA trials (one fell) and three RRC trials on conditions 0-2, plus one HCA sham.
std::vector<TrialRecord> records() {
  std::vector<TrialRecord> v;
  v.push_back(record("HCA", 0, true, 2.0, 4.0, 1.0));
  v.push_back(record("HCA", 1, true, 4.0, 8.0, 5.0));
  v.push_back(record("HCA", 2, false, 100.0, 100.0, 0.5));  // fell: left out of the means
  v.push_back(record("RRC", 0, true, 10.0, 3.0, 2.0));
  v.push_back(record("RRC", 1, true, 1.0, 9.0, 6.0));
  v.push_back(record("RRC", 2, true, 20.0, 20.0, 1.0));
  TrialRecord sham = record("HCA", 0, true, 7.0, 7.0, 7.0);
  sham.spec.sham = true;
  v.push_back(sham);
  v[0].metrics.onset_jumps = 2;
  v[0].metrics.backward_jumps = 1;
  v[1].metrics.onset_jumps = 1;
  v[1].metrics.final_lag_cycles = -0.25;
  v[0].metrics.final_lag_cycles = 0.05;
  v[1].metrics.policy_failures = 3;
  return v;
}

}  // namespace

TEST_CASE("summarize: counts over every trial, means over the completed ones", "[report]") {
  const std::vector<TrialRecord> v = records();
  const std::vector<RuleSummary> s = rule_summaries(v, false);
  REQUIRE(s.size() == 2);
  const RuleSummary& hca = s[0];
  CHECK(hca.rule == "HCA");
  CHECK(hca.trials == 3);
  CHECK(hca.completed == 2);
  CHECK(hca.falls == 1);
  CHECK(hca.policy_failures == 3);
  CHECK(hca.onset_jumps == 3);
  CHECK(hca.backward_jumps == 1);
  CHECK(hca.trials_with_onset_jumps == 2);
  CHECK(hca.trials_with_backward_jumps == 1);
  CHECK(hca.phase_mae_deg == 3.0);                            // (2 + 4) / 2: the fall is left out
  CHECK(hca.hip_rmse_to_human_deg == 6.0);                    // (4 + 8) / 2
  CHECK(hca.ref0to2s_hip_rmse_deg == 3.0);                    // (1 + 5) / 2
  CHECK(hca.final_lag_cycles == Approx(-0.1).margin(1e-15));  // (0.05 - 0.25) / 2
  CHECK(hca.final_lag_abs_cycles == Approx(0.15).margin(1e-15));  // (0.05 + 0.25) / 2
  // Human sensing figures stay NaN (not measured) on runs without it.
  CHECK(std::isnan(hca.human_estimate_mae_deg));
  const RuleSummary& rrc = s[1];
  CHECK(rrc.rule == "RRC");
  CHECK(rrc.trials == 3);
  CHECK(rrc.completed == 3);
  CHECK(rrc.falls == 0);
  CHECK(rrc.phase_mae_deg == Approx(31.0 / 3.0).epsilon(1e-15));
  CHECK(rrc.hip_rmse_to_human_deg == Approx(32.0 / 3.0).epsilon(1e-15));
}

TEST_CASE("rule_summaries: shams apart, rules in order of appearance", "[report]") {
  const std::vector<TrialRecord> v = records();
  const std::vector<RuleSummary> shams = rule_summaries(v, true);
  REQUIRE(shams.size() == 1);  // RRC has no sham: left out
  CHECK(shams[0].rule == "HCA");
  CHECK(shams[0].trials == 1);
  CHECK(shams[0].phase_mae_deg == 7.0);
  CHECK(rules_in_order(v) == std::vector<std::string>{"HCA", "RRC"});
  REQUIRE(find_rule(shams, "HCA") == &shams[0]);
  CHECK(find_rule(shams, "RRC") == nullptr);
}

TEST_CASE("mean_of: NaN values are skipped, no value at all is NaN", "[report]") {
  std::vector<TrialRecord> v = records();
  v[0].metrics.phase_mae_deg = std::nan("");
  const std::vector<const TrialRecord*> hca =
      select(v, [](const TrialRecord& r) { return r.spec.rule == "HCA" && !r.spec.sham; });
  const TrialValue phase = [](const TrialRecord& r) { return r.metrics.phase_mae_deg; };
  CHECK(mean_of(hca, phase) == 4.0);          // only condition 1 remains
  CHECK(mean_of(hca, phase, false) == 52.0);  // (4 + 100) / 2 with the fall
  const std::vector<const TrialRecord*> none;
  CHECK(std::isnan(mean_of(none, phase)));
  const std::vector<const TrialRecord*> fallen = {&v[2]};
  CHECK(std::isnan(mean_of(fallen, phase)));  // a fall only: nothing measured
}

TEST_CASE("paired: conditions matched across rules, shams and unmatched trials left out",
          "[report]") {
  std::vector<TrialRecord> v = records();
  v.push_back(record("HCA", 9, true, 0.0, 0.0, 0.0));  // no RRC partner
  const Paired p = paired(v, "HCA", "RRC");
  // Condition 0: phase 2 < 10 yes, hip 4 < 3 no, ref 1 < 2 yes.
  // Condition 1: phase 4 < 1 no, hip 8 < 9 yes, ref 5 < 6 yes.
  // Condition 2: phase 100 < 20 no, hip 100 < 20 no, ref 0.5 < 1 yes.
  CHECK(p.pairs == 3);
  CHECK(p.phase_improved == 1);
  CHECK(p.human_hip_improved == 1);
  CHECK(p.both_improved == 0);
  CHECK(p.ref02_improved == 3);
  const Paired q = paired(v, "RRC", "HCA");
  CHECK(q.pairs == 3);
  CHECK(q.phase_improved == 2);
  CHECK(q.human_hip_improved == 2);
  CHECK(q.both_improved == 1);  // condition 2
  CHECK(q.ref02_improved == 0);
}

TEST_CASE("reduction_pct and cycle_hz", "[report]") {
  CHECK(reduction_pct(95.6, 11.0) == Approx(100.0 * 84.6 / 95.6).epsilon(1e-15));
  CHECK(std::isnan(reduction_pct(0.0, 1.0)));
  CHECK(std::isnan(reduction_pct(std::nan(""), 1.0)));
  CHECK(cycle_hz(1.0) == Approx(60.0 / 62.0).epsilon(1e-15));
}
