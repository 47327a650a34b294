// Human-clock consistency (Section VIII-C, Table IV, Fig. 9): FC, RRC and HCA on 40 conditions
// (10 start phases x a common shift of -0.15/+0.15 cycle x a cadence step 1.0 -> 0.9/1.1 at the
// onset) with initially coincident clocks; 2 s warm-up + 20 s.
#include <sstream>

#include "phasesync_sim/study.hpp"
#include "phasesync_sim/tables.hpp"

namespace phasesync_sim {

namespace {

constexpr const char* kPanel = "Human-clock consistency (Table IV)";

class ConsistencyStudy final : public TrialStudy {
 public:
  ConsistencyStudy() : TrialStudy("consistency") {}
  std::string default_rules() const override { return "FC,RRC,HCA"; }
  std::string phase_error_panel() const override { return kPanel; }

  void make_trials(TrialList& trials) const override {
    long condition = 0;
    for (int s = 0; s < 10; ++s) {
      for (double shift : {-0.15, 0.15}) {
        for (double cadence_after : {0.9, 1.1}) {
          for (const RuleSpec& rule : trials.rules()) {
            TrialSpec t = trials.start(rule);
            t.condition = condition;
            t.start_phase = 0.1 * s;
            t.common_shift = shift;
            t.cadence = 1.0;
            t.cadence_after = cadence_after;
            t.name = "consistency_" + rule.label + "_s" + std::to_string(s) + "_shift" +
                     signed_fixed(shift, 2) + "_cad" + fixed(cadence_after, 2);
            apply_timing_window(t, trials.options());
            trials.add(t);
          }
          ++condition;
        }
      }
    }
  }

  std::string table(const RunInfo& info, const std::vector<TrialRecord>& records) const override {
    const std::vector<RuleSummary> sums = rule_summaries(records, false);
    std::ostringstream md;
    md << "# Table IV. Human-clock consistency in initially coincident clocks\n\n";
    md << harness_note(info) << "\n";
    rule_table_head(md, sums, false, "Paper (FC / RRC / HCA)");
    rule_table_rows(md, sums,
                    {{"Human-clock phase MAE (°)", fixed_cell(&RuleSummary::phase_mae_deg, 2),
                      "9.74 / 95.55 / 10.99"},
                     {"Hip RMSE to human (°)", fixed_cell(&RuleSummary::hip_rmse_to_human_deg, 2),
                      "3.37 / 13.00 / 3.44"},
                     {"Hip RMSE to delivered ref. (°)",
                      fixed_cell(&RuleSummary::hip_rmse_to_ref_deg, 2), "3.37 / 3.36 / 3.42"},
                     {"Mean final reference lag (cycle)",
                      fixed_cell(&RuleSummary::final_lag_cycles, 3), "0.000 / 0.905 / 0.018"},
                     {"Completed / falls", completed_and_falls, "40 / 0 each"}});
    sensed_human_rows(md, sums);
    md << "\nTrials per rule: " << (sums.empty() ? 0 : sums.front().trials) << " (paper: 40).";
    md << " Jumps count trials with at least one cursor jump after the onset.\n";
    const RuleSummary* hca = find_rule(sums, "HCA");
    const RuleSummary* rrc = find_rule(sums, "RRC");
    if (hca && rrc) {
      md << "\nHCA vs RRC: phase MAE reduced by "
         << fixed(reduction_pct(rrc->phase_mae_deg, hca->phase_mae_deg), 1)
         << " % (paper 88.5 %).\n";
    }
    return md.str();
  }
};

}  // namespace

std::unique_ptr<Study> make_consistency_study() {
  return std::make_unique<ConsistencyStudy>();
}

}  // namespace phasesync_sim
