// Human-clock consistency (Section VIII-C, Table IV, Fig. 9): FC, RRC and HCA on 40 conditions
// (10 start phases x a common shift of -0.15/+0.15 cycle x a cadence step 1.0 -> 0.9/1.1 at the
// onset) with initially coincident clocks; 2 s warm-up + 20 s.
//
// --cadence-to C,... replaces the step's targets 0.9/1.1, and with --sensed-human --cadence-ramp-s
// sets how long the kinematic human takes to change (human_sensing.hpp; the truth is then its own
// phase, so a slow ramp is scored exactly): the consistency of the rules while the walk changes
// (docs/changing-gait.md). The true clock without --sensed-human steps instantly, so the ramp is
// refused there.
//
// With --real-human (real_human.hpp, docs/real-data.md) the human clock is a real recording's
// heel-strike truth and the rules get the chain's estimate from its IMUs. The start phases and the
// cadence step do not apply to a person's clock (it has its own phase and cadence); the conditions
// become
// --real-starts start instants in the recording, 1.1 median strides apart from --real-human-start
// (so the start phase advances about 0.1 cycle per start, as the 10 start phases do, and the
// rollouts see different stretches of the walk), times the common shift -0.15/+0.15 cycle.
#include <CLI/CLI.hpp>
#include <cmath>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "phasesync/circular_phase.hpp"
#include "phasesync_sim/common/strict_number.hpp"
#include "phasesync_sim/report/tables.hpp"
#include "phasesync_sim/studies/study.hpp"

namespace phasesync_sim {

namespace {

constexpr const char* kPanel = "Human-clock consistency (Table IV)";

class ConsistencyStudy final : public TrialStudy {
 public:
  ConsistencyStudy() : TrialStudy("consistency") {}
  std::string default_rules() const override { return "FC,RRC,HCA"; }
  std::string phase_error_panel() const override { return kPanel; }

  void make_trials(TrialList& trials) const override {
    if (!trials.options().real_human.empty()) {
      make_real_trials(trials);
      return;
    }
    if (cadence_ramp_s_ && !trials.options().sensed_human) {
      throw std::invalid_argument(
          "--cadence-ramp-s: the ramp is the kinematic human's; add --sensed-human (the true "
          "clock steps instantly)");
    }
    long condition = 0;
    for (int s = 0; s < 10; ++s) {
      for (double shift : {-0.15, 0.15}) {
        for (double cadence_after : cadence_to_) {
          for (const RuleSpec& rule : trials.rules()) {
            TrialSpec t = trials.start(rule);
            t.condition = condition;
            t.start_phase = 0.1 * s;
            t.common_shift = shift;
            t.cadence = 1.0;
            t.cadence_after = cadence_after;
            if (cadence_ramp_s_) t.config.human_sensing.cadence_ramp_s = *cadence_ramp_s_;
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
    if (!config_value(info, "real_human").empty()) {
      md << "Real human clock: " << config_value(info, "real_human")
         << " replayed through the chain from " << config_value(info, "real_human_start_s")
         << " s into the recording (" << config_value(info, "real_starts")
         << " start instants x common shift -0.15/+0.15; no cadence step: the cadence is the "
            "person's). The paper's figures are for its simulated clock.\n\n";
    }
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
    md << "\nTrials per rule: " << (sums.empty() ? 0 : sums.front().trials) << " (paper: 40).\n";
    const RuleSummary* hca = find_rule(sums, "HCA");
    const RuleSummary* rrc = find_rule(sums, "RRC");
    if (hca && rrc) {
      md << "\nHCA vs RRC: phase MAE reduced by "
         << fixed(reduction_pct(rrc->phase_mae_deg, hca->phase_mae_deg), 1)
         << " % (paper 88.5 %).\n";
    }
    return md.str();
  }

  void describe(ConfigList& kv) const override {
    const EvaluationOptions& o = options();
    // Recorded only when changed, so the protocol's summaries stay as they were.
    if (cadence_to_ != kProtocolCadenceTo) {
      std::string list;
      for (double c : cadence_to_) list += (list.empty() ? "" : ",") + config_number(c);
      kv.emplace_back("cadence_to", list);
    }
    if (cadence_ramp_s_) kv.emplace_back("cadence_ramp_s", config_number(*cadence_ramp_s_));
    if (o.real_human.empty()) return;
    std::string files;
    for (const std::string& f : o.real_human) files += (files.empty() ? "" : ",") + f;
    kv.emplace_back("real_human", files);
    kv.emplace_back("real_human_start_s", config_number(o.real_human_start_s));
    kv.emplace_back("real_human_offset_cycles", o.real_human_offset_cycles
                                                    ? config_number(*o.real_human_offset_cycles)
                                                    : "calibrated on the other recordings");
    kv.emplace_back("real_starts", std::to_string(real_starts_));
  }

 protected:
  void add_study_options(CLI::App& sub) override {
    EvaluationOptions& o = options();
    sub.add_option("--real-human", o.real_human,
                   "real human clock: replay recording CSV(s) (data/real/walk_*.csv) through the "
                   "chain (--reconstructor, default the real-data model); the human clock is the "
                   "recording's heel-strike truth (docs/real-data.md)")
        ->type_name("CSV...");
    add_number_option(sub, "--real-human-offset", o.real_human_offset_cycles, -0.5, 0.5,
                      "phase offset removed from the chain's estimate (cycles; default: "
                      "calibrated on the other recordings next to the first --real-human file)")
        ->type_name("CYCLES");
    add_number_option(sub, "--real-human-start", o.real_human_start_s, 0.0, 3600.0,
                      "recording time of the first rollout's t = 0 (s; the estimator has then "
                      "converged)")
        ->type_name("SECONDS");
    add_number_option(sub, "--real-starts", real_starts_, 1, 100,
                      "start instants per recording with --real-human")
        ->type_name("COUNT");
    sub.add_option("--cadence-to", cadence_to_,
                   "cadences the human steps to at the onset, comma-separated (default 0.9,1.1; "
                   "not with --real-human)")
        ->type_name("LIST")
        ->delimiter(',')
        ->check(
            [](const std::string& text) {
              double v = 0;
              if (parse_number(std::string_view(text), v) && v >= 0.4 && v <= 2.0)
                return std::string();
              return "expected a number in [0.4, 2], got '" + text.substr(0, 64) + "'";
            },
            "CADENCE");
    add_number_option(sub, "--cadence-ramp-s", cadence_ramp_s_, 0.05, 30.0,
                      "with --sensed-human: the kinematic human's change of cadence takes this "
                      "long (default 1)")
        ->type_name("SECONDS");
  }

 private:
  void make_real_trials(TrialList& trials) const {
    const EvaluationOptions& o = trials.options();
    if (o.real_human_replays.size() != o.real_human.size()) {
      throw std::invalid_argument("real human: recordings not loaded (load_sensing_models)");
    }
    long condition = 0;
    for (const auto& replay : o.real_human_replays) {
      for (int s = 0; s < real_starts_; ++s) {
        const double start_s = o.real_human_start_s + 1.1 * replay->median_stride_s * s;
        for (double shift : {-0.15, 0.15}) {
          for (const RuleSpec& rule : trials.rules()) {
            TrialSpec t = trials.start(rule);
            t.condition = condition;
            apply_timing_window(t, o);
            const double end_s = start_s + t.config.warmup_s + t.config.duration_s;
            if (end_s > replay->duration_s()) {
              throw std::invalid_argument(
                  "--real-human: " + replay->path + ": a rollout would end at " + fixed(end_s, 1) +
                  " s, past the recording's " + fixed(replay->duration_s(), 1) +
                  " s (fewer --real-starts, an earlier --real-human-start or a shorter "
                  "--duration)");
            }
            // The warm-up's FC runs at the person's mean cadence over the warm-up, so that the
            // clocks still coincide at the onset; the cadence step does not apply.
            t.cadence = t.cadence_after =
                replay->mean_cadence(start_s, start_s + t.config.warmup_s);
            t.config.cadence = {t.cadence, t.cadence_after, t.config.warmup_s};
            t.common_shift = shift;
            t.start_phase = phasesync::wrap_unit_cycles(replay->truth_at(start_s) - shift);
            t.config.real_human = {replay, start_s};
            t.name = "consistency_real_" + replay->name + "_" + rule.label + "_t" +
                     fixed(start_s, 2) + "_shift" + signed_fixed(shift, 2);
            trials.add(t);
          }
          ++condition;
        }
      }
    }
  }

  int real_starts_ = 10;
  static inline const std::vector<double> kProtocolCadenceTo{0.9, 1.1};
  std::vector<double> cadence_to_ = kProtocolCadenceTo;
  std::optional<double> cadence_ramp_s_;
};

}  // namespace

std::unique_ptr<Study> make_consistency_study() {
  return std::make_unique<ConsistencyStudy>();
}

}  // namespace phasesync_sim
