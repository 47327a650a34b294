// One configurable rollout with its CSV time series (rollouts/rollout_<rule>.csv), joint traces
// and filmstrip: a chosen variant, cadence (and a step after the onset), start phase and onset
// offsets, FC warm-up and evaluation length.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>

#include "phasesync_sim/common/strict_number.hpp"
#include "phasesync_sim/report/figures.hpp"
#include "phasesync_sim/report/tables.hpp"
#include "phasesync_sim/studies/study.hpp"

namespace phasesync_sim {

namespace {

struct SingleRolloutOptions {
  int variant = 0;
  double cadence = 1.0;
  std::optional<double> cadence_step_to;  // cadence after the onset (default: unchanged)
  double start_phase_cycles = 0.0;
  double human_offset_cycles = 0.0;  // reacquisition-style offset at onset
  double common_shift_cycles = 0.0;  // consistency-style common shift at onset
  double warmup_s = 2.0;
  double duration_s = 20.0;
};

std::string rollout_table(const RunInfo& info, const std::vector<TrialRecord>& records) {
  std::ostringstream md;
  md << "# Single rollout\n\n" << harness_note(info) << "\n| Metric | Value |\n|---|---|\n";
  for (const TrialRecord& r : records) {
    const RolloutMetrics& m = r.metrics;
    md << "| Rule | " << r.spec.rule << " |\n| Completed | " << (m.completed ? "yes" : "no")
       << (m.fell ? " (" + m.fall_reason + " at " + fixed(m.fall_time_s, 2) + " s)" : "")
       << " |\n| Phase MAE (°) | " << fixed(m.phase_mae_deg, 2) << " |\n| Steady phase MAE (°) | "
       << fixed(m.steady_phase_mae_deg, 2) << " |\n| Hip RMSE to human (°) | "
       << fixed(m.hip_rmse_to_human_deg, 2) << " |\n| Hip RMSE to ref (°) | "
       << fixed(m.hip_rmse_to_ref_deg, 2) << " |\n| Knee / ankle RMSE to ref (°) | "
       << fixed(m.knee_rmse_to_ref_deg, 2) << " / " << fixed(m.ankle_rmse_to_ref_deg, 2)
       << " |\n| 0–2 s hip RMSE to ref (°) | " << fixed(m.ref0to2s_hip_rmse_deg, 2)
       << " |\n| Final lag (cycles) | " << fixed(m.final_lag_cycles, 3)
       << " |\n| Onset / backward jumps | " << m.onset_jumps << " / " << m.backward_jumps << " |\n";
    if (std::isfinite(m.human_estimate_mae_deg)) {
      md << "| Estimated phi_h MAE to true (°) | " << fixed(m.human_estimate_mae_deg, 2)
         << " |\n| Estimate valid (share of steps) | " << fixed(m.human_estimate_valid_fraction, 3)
         << " |\n| Reconstructed hip RMSE (°) | " << fixed(m.reconstructed_hip_rmse_deg, 2)
         << " |\n";
    }
    md << "| Time series | rollouts/" << r.spec.name << ".csv |\n";
  }
  // Where a figure is "—", say why (sample_stats.hpp: a figure over no sample is NaN).
  for (const TrialRecord& r : records) {
    const RolloutMetrics& m = r.metrics;
    if (m.evaluated_steps == 0) {
      md << "\n— : no step of the evaluation window was simulated"
         << (m.fell ? " (the rollout fell at " + fixed(m.fall_time_s, 2) + " s, before it began)"
                    : "")
         << ", so there is no mean, RMSE or correlation to give.\n";
    } else if (!std::isfinite(m.phase_mae_deg) || !std::isfinite(m.steady_phase_mae_deg)) {
      md << "\n— (phase MAE): the robot-phase observer had no estimate in "
         << (std::isfinite(m.phase_mae_deg) ? "the steady window" : "the evaluation window")
         << ".\n";
    }
  }
  return md.str();
}

class RolloutStudy final : public TrialStudy {
 public:
  RolloutStudy() : TrialStudy("rollout") {}
  std::string default_rules() const override { return "HCA"; }

  void make_trials(TrialList& trials) const override {
    const SingleRolloutOptions& r = r_;
    const RuleSpec& rule = trials.single_rule(name());
    TrialSpec t = trials.start(rule);
    t.variant = r.variant;
    t.start_phase = r.start_phase_cycles;
    t.human_offset = r.human_offset_cycles;
    t.common_shift = r.common_shift_cycles;
    t.cadence = r.cadence;
    t.cadence_after = r.cadence_step_to.value_or(r.cadence);
    t.figure = true;
    t.name = "rollout_" + rule.label;
    t.config.warmup_s = r.warmup_s;
    t.config.duration_s = trials.options().duration_s.value_or(r.duration_s);
    t.config.steady_window_s = std::min(10.0, t.config.duration_s);
    t.config.acquisition_window_s = std::min(2.0, t.config.duration_s);
    t.config.cadence = {t.cadence, t.cadence_after, r.warmup_s};
    trials.add(t);
  }

  void describe(ConfigList& kv) const override {
    const SingleRolloutOptions& r = r_;
    kv.emplace_back("variant", std::to_string(r.variant));
    kv.emplace_back("cadence", config_number(r.cadence));
    kv.emplace_back("cadence_step_to", config_number(r.cadence_step_to.value_or(r.cadence)));
    kv.emplace_back("start_phase_cycles", config_number(r.start_phase_cycles));
    kv.emplace_back("human_offset_cycles", config_number(r.human_offset_cycles));
    kv.emplace_back("common_shift_cycles", config_number(r.common_shift_cycles));
    kv.emplace_back("warmup_s", config_number(r.warmup_s));
    // The length the rollout ran: the common --duration, when given, overrides --length
    // (make_trials); describe_options() has already recorded it as duration_s.
    std::string length = config_number(r.duration_s);
    for (const auto& entry : kv) {
      if (entry.first == "duration_s" && entry.second != "protocol") length = entry.second;
    }
    kv.emplace_back("rollout_duration_s", length);
  }

  std::string table(const RunInfo& info, const std::vector<TrialRecord>& records) const override {
    return rollout_table(info, records);
  }

  void write_figures(const FigureInput& in, std::vector<std::string>&) const override {
    for (const TrialRecord& r : in.records) {
      Series series;
      if (!find_series(in.series_dirs, r.spec.name, series)) continue;
      write_traces(in.out_dir + "/rollout_traces.svg",
                   "Rollout " + r.spec.rule + ": robot, delivered reference and human",
                   {{r.spec.name, series}}, series.t.front(), series.t.back(), true);
      const double period = 1.0 / (r.spec.cadence_after * in.bank.nominal_cycle_frequency_hz());
      write_fig8(in.out_dir + "/fig8_filmstrip.svg", series, r.spec, in.bank,
                 std::max(0.0, series.t.back() - period));
    }
  }

 protected:
  void add_study_options(CLI::App& sub) override {
    SingleRolloutOptions& r = r_;
    add_number_option(sub, "--variant", r.variant, 0, 16, "motion variant")->type_name("VARIANT");
    add_number_option(sub, "--cadence", r.cadence, 0.1, 10.0, "cadence scale")->type_name("SCALE");
    add_number_option(sub, "--cadence-step-to", r.cadence_step_to, 0.1, 10.0,
                      "cadence after the onset")
        ->type_name("SCALE");
    add_number_option(sub, "--start-phase", r.start_phase_cycles, -1.0, 1.0,
                      "phase at t = 0 (cycles)")
        ->type_name("CYCLES");
    add_number_option(sub, "--offset", r.human_offset_cycles, -1.0, 1.0,
                      "human-only offset at onset (cycles)")
        ->type_name("CYCLES");
    add_number_option(sub, "--shift", r.common_shift_cycles, -1.0, 1.0,
                      "common shift at onset (cycles)")
        ->type_name("CYCLES");
    add_number_option(sub, "--warmup", r.warmup_s, 0.0, 600.0, "FC warm-up before the onset (s)")
        ->type_name("SECONDS");
    add_number_option(sub, "--length", r.duration_s, 0.1, 3600.0,
                      "evaluation length after the onset (s)")
        ->type_name("SECONDS");
  }
  bool single_trial() const override { return true; }

 private:
  SingleRolloutOptions r_;
};

}  // namespace

std::unique_ptr<Study> make_rollout_study() {
  return std::make_unique<RolloutStudy>();
}

}  // namespace phasesync_sim
