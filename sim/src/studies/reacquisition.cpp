// Phase reacquisition (Section VIII-C, Table V, Fig. 9): FC continuation, FC reset and HCA on 80
// conditions with initially misaligned clocks (10 start phases x a human-only offset of
// -0.25/-0.15/+0.15/+0.25 cycle at the onset x cadence 0.9/1.1) plus 20 zero-offset shams;
// 2 s warm-up + 20 s. Rules are compared pairwise on the same conditions.
#include <sstream>

#include "phasesync_sim/report/summary.hpp"
#include "phasesync_sim/report/tables.hpp"
#include "phasesync_sim/studies/study.hpp"

namespace phasesync_sim {

namespace {

constexpr const char* kPanel = "Phase reacquisition (Table V)";

std::string jumps(const RuleSummary& s) {
  return std::to_string(s.trials_with_onset_jumps) + " / " +
         std::to_string(s.trials_with_backward_jumps);
}

void table_rows(std::ostringstream& md, const std::vector<RuleSummary>& sums) {
  rule_table_rows(md, sums,
                  {{"Human-clock phase MAE (°)", fixed_cell(&RuleSummary::phase_mae_deg, 2),
                    "72.02 / 9.70 / 13.90"},
                   {"Steady human phase MAE (°)", fixed_cell(&RuleSummary::steady_phase_mae_deg, 2),
                    "72.02 / 9.35 / 10.98"},
                   {"Hip RMSE to human (°)", fixed_cell(&RuleSummary::hip_rmse_to_human_deg, 2),
                    "10.29 / 3.39 / 4.00"},
                   {"0–2 s hip RMSE to ref. (°)",
                    fixed_cell(&RuleSummary::ref0to2s_hip_rmse_deg, 2), "3.29 / 4.23 / 3.27"},
                   {"Onset jumps / backward jumps", jumps, "0 / 0, 80 / 40, 0 / 0"},
                   {"Completed / falls", completed_and_falls, "80 / 0 each"}});
  sensed_human_rows(md, sums);
}

// HCA against each fixed clock: reductions of the means and pairwise improvements.
void comparisons(std::ostringstream& md, const std::vector<TrialRecord>& records,
                 const std::vector<RuleSummary>& sums, const RuleSummary* hca) {
  if (const RuleSummary* fc = find_rule(sums, "FC")) {
    const Paired p = paired(records, "HCA", "FC");
    md << "\nHCA vs FC cont.: phase MAE reduced by "
       << fixed(reduction_pct(fc->phase_mae_deg, hca->phase_mae_deg), 1)
       << " % (paper 80.7 %), steady MAE by "
       << fixed(reduction_pct(fc->steady_phase_mae_deg, hca->steady_phase_mae_deg), 1)
       << " % (paper 84.8 %); " << p.both_improved << "/" << p.pairs
       << " pairs improve in both phase MAE and hip RMSE to human (paper 80/80).\n";
  }
  if (const RuleSummary* reset = find_rule(sums, "FC-reset")) {
    const Paired p = paired(records, "HCA", "FC-reset");
    md << "\nHCA vs FC reset: 0–2 s hip RMSE to ref. reduced by "
       << fixed(reduction_pct(reset->ref0to2s_hip_rmse_deg, hca->ref0to2s_hip_rmse_deg), 1)
       << " % (paper 22.7 %); " << p.ref02_improved << "/" << p.pairs
       << " pairs improve (paper 69/80).\n";
  }
}

void sham_table(std::ostringstream& md, const std::vector<RuleSummary>& shams) {
  if (shams.empty()) return;
  md << "\n## Zero-offset shams (not in the table above)\n\n";
  rule_table_head(md, shams, true, nullptr);
  rule_table_rows(
      md, shams,
      {{"Trials", [](const RuleSummary& s) { return std::to_string(s.trials); }},
       {"Phase MAE (°)", fixed_cell(&RuleSummary::phase_mae_deg, 2)},
       {"Steady MAE (°)", fixed_cell(&RuleSummary::steady_phase_mae_deg, 2)},
       {"Hip RMSE to human (°)", fixed_cell(&RuleSummary::hip_rmse_to_human_deg, 2)},
       {"0–2 s hip RMSE to ref. (°)", fixed_cell(&RuleSummary::ref0to2s_hip_rmse_deg, 2)},
       {"Onset jumps",
        [](const RuleSummary& s) { return std::to_string(s.trials_with_onset_jumps); }},
       {"Completed / falls", completed_and_falls}});
}

class ReacquisitionStudy final : public TrialStudy {
 public:
  ReacquisitionStudy() : TrialStudy("reacquisition") {}
  std::string default_rules() const override { return "FC,FC-reset,HCA"; }
  std::string phase_error_panel() const override { return kPanel; }

  void make_trials(TrialList& trials) const override {
    long condition = 0;
    auto add = [&](int s, double offset, double cadence, bool sham) {
      for (const RuleSpec& rule : trials.rules()) {
        TrialSpec t = trials.start(rule);
        t.condition = condition;
        t.sham = sham;
        t.start_phase = 0.1 * s;
        t.human_offset = offset;
        t.cadence = t.cadence_after = cadence;
        t.name = "reacquisition_" + rule.label + (sham ? "_sham" : "") + "_s" + std::to_string(s) +
                 "_off" + signed_fixed(offset, 2) + "_cad" + fixed(cadence, 2);
        apply_timing_window(t, trials.options());
        trials.add(t);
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
  }

  void add_summary(Json& summary, const RunInfo&,
                   const std::vector<TrialRecord>& records) const override {
    Json& shams = summary["shams"] = Json::object();
    for (const RuleSummary& s : rule_summaries(records, true)) shams[s.rule] = rule_json(s);
    Json& pairs = summary["paired"] = Json::object();
    for (const char* other : {"FC", "FC-reset"}) {
      const Paired p = paired(records, "HCA", other);
      if (p.pairs == 0) continue;
      pairs[std::string("HCA_vs_") + other] = {{"pairs", p.pairs},
                                               {"phase_mae_improved", p.phase_improved},
                                               {"hip_rmse_to_human_improved", p.human_hip_improved},
                                               {"both_improved", p.both_improved},
                                               {"ref0to2s_hip_rmse_improved", p.ref02_improved}};
    }
  }

  std::string table(const RunInfo& info, const std::vector<TrialRecord>& records) const override {
    const std::vector<RuleSummary> sums = rule_summaries(records, false);
    std::ostringstream md;
    md << "# Table V. Phase reacquisition in initially misaligned clocks\n\n";
    md << harness_note(info) << "\n";
    rule_table_head(md, sums, true, "Paper (FC cont. / FC reset / HCA)");
    table_rows(md, sums);
    md << "\nTrials per rule: " << (sums.empty() ? 0 : sums.front().trials)
       << " matched conditions (paper: 80).";
    md << " Jumps count trials with at least one cursor jump after the onset.\n";
    if (const RuleSummary* hca = find_rule(sums, "HCA")) {
      comparisons(md, records, sums, hca);
      sham_table(md, rule_summaries(records, true));  // shown with the HCA comparisons
    }
    return md.str();
  }
};

}  // namespace

std::unique_ptr<Study> make_reacquisition_study() {
  return std::make_unique<ReacquisitionStudy>();
}

}  // namespace phasesync_sim
