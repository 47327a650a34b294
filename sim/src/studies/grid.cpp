// The amplitude-frequency grid (Section VIII-B, Table III, Figs. 6-8): 17 amplitude variants x 7
// cadences x 3 starting frames = 357 trials of 10 s under RRC with b = 0.10, the first second left
// out of the statistics; the grid reports tracking (robot vs delivered reference), not timing.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "phasesync/motion_family.hpp"
#include "phasesync/paper_defaults.hpp"
#include "phasesync_sim/report/figures.hpp"
#include "phasesync_sim/report/summary.hpp"
#include "phasesync_sim/report/svg_plot.hpp"
#include "phasesync_sim/report/tables.hpp"
#include "phasesync_sim/studies/study.hpp"

namespace phasesync_sim {

namespace {

using svg::Document;

// Grid cells: one per (variant, cadence) condition.
struct GridCell {
  int variant = 0;
  double cadence = 1.0;
  std::vector<const TrialRecord*> trials;
  RuleSummary s;
};

std::vector<GridCell> grid_cells(const std::vector<TrialRecord>& records) {
  std::map<long, GridCell> cells;
  for (const TrialRecord& r : records) {
    GridCell& c = cells[r.spec.condition];
    c.variant = r.spec.variant;
    c.cadence = r.spec.cadence;
    c.trials.push_back(&r);
  }
  std::vector<GridCell> out;
  for (auto& kv : cells) {
    kv.second.s = summarize(kv.second.trials.front()->spec.rule, kv.second.trials);
    out.push_back(kv.second);
  }
  return out;
}

struct CadenceRow {
  double cadence;
  RuleSummary s;
};
std::vector<CadenceRow> grid_by_cadence(const std::vector<TrialRecord>& records) {
  std::vector<CadenceRow> rows;
  for (double c : phasesync::paper::kEvaluationCadences) {
    auto trials = select(records, [c](const TrialRecord& r) { return r.spec.cadence == c; });
    if (!trials.empty()) rows.push_back({c, summarize(trials.front()->spec.rule, trials)});
  }
  return rows;
}

void write_fig6(const std::string& path, const std::vector<GridCell>& cells) {
  const int nv = phasesync::paper::kNumAmplitudeVariants, nc = 7;
  const double cw = 62, chh = 24, left = 150, top = 60;
  Document doc(left + nc * cw + 110, top + nv * chh + 70);
  double vmin = 1e9, vmax = -1e9;
  for (const GridCell& c : cells) {
    if (std::isfinite(c.s.hip_rmse_to_ref_deg)) {
      vmin = std::min(vmin, c.s.hip_rmse_to_ref_deg);
      vmax = std::max(vmax, c.s.hip_rmse_to_ref_deg);
    }
  }
  if (!(vmax > vmin)) {
    vmin = std::isfinite(vmin) && vmin < 1e8 ? vmin - 0.5 : 0.0;
    vmax = vmin + 1.0;
  }
  doc.text(doc.width() / 2, 22, "Fig. 6  Amplitude-frequency grid: bilateral hip RMSE (deg)", 13,
           "middle", 0, true);
  doc.text(doc.width() / 2, 38, "mean over completed starts; grey: no completed start", 10,
           "middle");
  for (int k = 0; k < nc; ++k) {
    const double c = phasesync::paper::kEvaluationCadences[k];
    doc.text(left + (k + 0.5) * cw, top - 6, svg::tick_label(c, 0.01) + "x", 10, "middle");
  }
  doc.text(left + nc * cw / 2, top + nv * chh + 36, "cadence scale", 11, "middle");
  doc.text(14, top + nv * chh / 2, "variant: hip/knee/ankle scales", 11, "middle", -90);
  for (int v = 0; v < nv; ++v) {
    doc.text(left - 6, top + (v + 0.5) * chh + 4, scales_label(v), 10, "end");
  }
  for (const GridCell& c : cells) {
    int k = 0;
    while (k < nc && phasesync::paper::kEvaluationCadences[k] != c.cadence) ++k;
    if (k == nc || c.variant < 0 || c.variant >= nv) continue;
    const double val = c.s.hip_rmse_to_ref_deg;
    const double t = (val - vmin) / (vmax - vmin);
    const svg::Color fill = std::isfinite(val) ? svg::viridis(t) : svg::kLightGrey;
    const svg::Color edge = svg::kWhite;
    doc.rect(left + k * cw, top + c.variant * chh, cw, chh, fill, 1.0, &edge, 1.0);
    const bool dark = std::isfinite(t) && t < 0.6;
    std::string label = fixed(val, 2);
    if (c.s.completed < c.s.trials)
      label += " (" + std::to_string(c.s.completed) + "/" + std::to_string(c.s.trials) + ")";
    doc.text(left + (k + 0.5) * cw, top + (c.variant + 0.5) * chh + 4, label, 9, "middle", 0, false,
             dark ? svg::kWhite : svg::kBlack);
  }
  svg::colorbar(doc, left + nc * cw + 18, top, 16, nv * chh, vmin, vmax, "hip RMSE (deg)");
  doc.save(path);
}

struct PaperGridRow {
  const char* done;
  double hip, knee, ankle;
};
constexpr PaperGridRow kPaperTable3[7] = {{"51/51", 3.25, 6.10, 6.14}, {"51/51", 3.15, 5.97, 6.11},
                                          {"51/51", 3.12, 6.06, 6.02}, {"51/51", 3.36, 6.38, 5.99},
                                          {"51/51", 3.75, 6.55, 5.87}, {"51/51", 4.29, 6.61, 5.72},
                                          {"50/51", 4.73, 6.68, 5.67}};

std::string grid_table(const RunInfo& info, const std::vector<TrialRecord>& records) {
  std::ostringstream md;
  md << "# Table III. Tracking across the commanded frequency grid\n\n" << harness_note(info);
  md << "\nRule " << config_value(info, "rules") << ", b = " << config_value(info, "bound")
     << "; RMSE and correlation: robot vs delivered reference, both sides, completed trials, "
        "statistics from t = 1 s.\n\n";
  md << "| Scale | Cycle Hz | Done | Hip RMSE ° | Knee RMSE ° | Ankle RMSE ° | Hip corr. | Hip "
        "amp. ratio | Paper (done, hip/knee/ankle) |\n";
  md << "|---|---|---|---|---|---|---|---|---|\n";
  const std::vector<CadenceRow> rows = grid_by_cadence(records);
  for (const CadenceRow& r : rows) {
    int k = 0;
    while (k < 7 && phasesync::paper::kEvaluationCadences[k] != r.cadence) ++k;
    const PaperGridRow& p = kPaperTable3[k < 7 ? k : 0];
    md << "| " << fixed(r.cadence, 2) << " | " << fixed(cycle_hz(r.cadence), 3) << " | "
       << r.s.completed << "/" << r.s.trials << " | " << fixed(r.s.hip_rmse_to_ref_deg, 2) << " | "
       << fixed(r.s.knee_rmse_to_ref_deg, 2) << " | " << fixed(r.s.ankle_rmse_to_ref_deg, 2)
       << " | " << fixed(r.s.hip_correlation, 3) << " | " << fixed(r.s.hip_amplitude_ratio, 2)
       << " | " << p.done << ", " << fixed(p.hip, 2) << "/" << fixed(p.knee, 2) << "/"
       << fixed(p.ankle, 2) << " |\n";
  }
  std::vector<const TrialRecord*> all;
  for (const TrialRecord& r : records) all.push_back(&r);
  const RuleSummary tot = summarize("all", all);
  md << "| All | — | " << tot.completed << "/" << tot.trials << " | "
     << fixed(tot.hip_rmse_to_ref_deg, 2) << " | " << fixed(tot.knee_rmse_to_ref_deg, 2) << " | "
     << fixed(tot.ankle_rmse_to_ref_deg, 2) << " | " << fixed(tot.hip_correlation, 3) << " | "
     << fixed(tot.hip_amplitude_ratio, 2) << " | 356/357, 3.66/6.33/5.93 |\n";
  const std::vector<GridCell> cells = grid_cells(records);
  double lo = kNaN, hi = kNaN, clo = kNaN, chi = kNaN;
  for (const GridCell& c : cells) {
    if (!std::isfinite(c.s.hip_rmse_to_ref_deg)) continue;
    lo = std::isfinite(lo) ? std::min(lo, c.s.hip_rmse_to_ref_deg) : c.s.hip_rmse_to_ref_deg;
    hi = std::isfinite(hi) ? std::max(hi, c.s.hip_rmse_to_ref_deg) : c.s.hip_rmse_to_ref_deg;
    clo = std::isfinite(clo) ? std::min(clo, c.s.hip_correlation) : c.s.hip_correlation;
    chi = std::isfinite(chi) ? std::max(chi, c.s.hip_correlation) : c.s.hip_correlation;
  }
  md << "\nHip correlation " << fixed(tot.hip_correlation, 3) << " (paper 0.953), knee "
     << fixed(tot.knee_correlation, 3) << " (paper 0.272), ankle "
     << fixed(tot.ankle_correlation, 3) << ". Condition-wise hip RMSE spans " << fixed(lo, 2) << "–"
     << fixed(hi, 2) << "° (paper 2.59–5.68°), hip correlation " << fixed(clo, 3) << "–"
     << fixed(chi, 3) << " (paper 0.917–0.973).\n";
  md << "\nVariant 0 by cadence (hip RMSE °, amplitude ratio): ";
  for (const GridCell& c : cells) {
    if (c.variant != 0) continue;
    md << fixed(c.cadence, 2) << "x " << fixed(c.s.hip_rmse_to_ref_deg, 2) << "/"
       << fixed(c.s.hip_amplitude_ratio, 2) << "; ";
  }
  md << "(paper 0.50x 3.23/0.84, 1.00x 3.34, 1.60x 4.63/0.71).\n";
  md << "\nACC-held-out IDs 13–16: ";
  auto held = select(records, [](const TrialRecord& r) { return r.spec.variant >= 13; });
  const RuleSummary h = summarize("held", held);
  md << h.completed << "/" << h.trials << " completed (paper 84/84).\n";
  md << "\nTerminations:";
  bool any = false;
  for (const TrialRecord& r : records) {
    if (r.metrics.completed) continue;
    any = true;
    md << "\n- variant " << r.spec.variant << " (" << scales_label(r.spec.variant) << "), "
       << fixed(r.spec.cadence, 2) << "x, start frame " << r.spec.start_frame << ": "
       << r.metrics.fall_reason << " at " << fixed(r.metrics.fall_time_s, 2) << " s";
  }
  md << (any ? "\n" : " none.\n");
  md << "\nPer-condition results (variant × cadence, mean over completed starts) are in "
        "summary.json (`grid.conditions`); the heatmap is fig6_grid_heatmap.svg.\n";
  return md.str();
}

// The trial of a figure setting (start frame 0 of that variant and cadence), or nullptr.
const TrialRecord* figure_trial(const std::vector<TrialRecord>& records, int variant,
                                double cadence) {
  for (const TrialRecord& r : records) {
    if (r.spec.figure && r.spec.variant == variant && r.spec.cadence == cadence) return &r;
  }
  return nullptr;
}

class GridStudy final : public TrialStudy {
 public:
  GridStudy() : TrialStudy("grid") {}
  std::string default_rules() const override { return "RRC"; }

  void make_trials(TrialList& trials) const override {
    const RuleSpec& rule = trials.single_rule(name());
    const EvaluationOptions& o = trials.options();
    const int n_frames = phasesync::paper::kFramesPerCycle;
    long condition = 0;
    for (int v = 0; v < phasesync::paper::kNumAmplitudeVariants; ++v) {
      for (double cadence : phasesync::paper::kEvaluationCadences) {
        for (int frame : phasesync::paper::kGridStartFrames) {
          TrialSpec t = trials.start(rule);
          t.condition = condition;
          t.variant = v;
          t.cadence = t.cadence_after = cadence;
          t.start_frame = frame;
          t.start_phase = double(frame) / n_frames;
          t.name = "grid_v" + std::string(v < 10 ? "0" : "") + std::to_string(v) + "_c" +
                   fixed(cadence, 2) + "_f" + std::to_string(frame);
          t.figure = frame == 0 && ((v == 1 && cadence == 0.50) || (v == 0 && cadence == 1.00) ||
                                    (v == 8 && cadence == 1.60));
          t.config.warmup_s = 0.0;
          t.config.observe_robot_phase = false;  // the grid reports tracking, not timing
          t.config.duration_s = o.duration_s.value_or(10.0);
          t.config.stats_skip_s = std::min(1.0, 0.5 * t.config.duration_s);
          t.config.steady_window_s = t.config.duration_s;
          t.config.acquisition_window_s = 0.0;
          t.config.cadence = {cadence, cadence, 0.0};
          trials.add(t);
        }
        ++condition;
      }
    }
  }

  void add_summary(Json& summary, const RunInfo&,
                   const std::vector<TrialRecord>& records) const override {
    Json& grid = summary["grid"] = Json::object();
    Json& conditions = grid["conditions"] = Json::array();
    for (const GridCell& c : grid_cells(records)) {
      const auto& d = phasesync::kPaperVariantDesign[c.variant];
      Json j = {{"variant", c.variant},
                {"hip_scale", json_number(d.hip_scale)},
                {"knee_scale", json_number(d.knee_scale)},
                {"ankle_scale", json_number(d.ankle_scale)},
                {"acc_training", d.acc_training},
                {"cadence", json_number(c.cadence)},
                {"cycle_hz", json_number(cycle_hz(c.cadence))}};
      add_tracking_json(j, c.s);
      conditions.push_back(std::move(j));
    }
    Json& by_cadence = grid["by_cadence"] = Json::array();
    for (const CadenceRow& r : grid_by_cadence(records)) {
      Json j = {{"cadence", json_number(r.cadence)},
                {"cycle_hz", json_number(cycle_hz(r.cadence))}};
      add_tracking_json(j, r.s);
      by_cadence.push_back(std::move(j));
    }
    const RuleSummary t = summarize("totals", all_of(records));
    Json& totals = grid["totals"] = Json::object();
    add_tracking_json(totals, t);
    totals["falls"] = t.falls;
    totals["completion_rate"] =
        json_number(t.trials ? double(t.completed) / double(t.trials) : kNaN);
    Json& terminations = grid["terminations"] = Json::array();
    for (const TrialRecord& r : records) {
      if (r.metrics.completed) continue;
      terminations.push_back({{"variant", r.spec.variant},
                              {"cadence", json_number(r.spec.cadence)},
                              {"start_frame", r.spec.start_frame},
                              {"time_s", json_number(r.metrics.fall_time_s)},
                              {"reason", r.metrics.fall_reason}});
    }
  }

  std::string table(const RunInfo& info, const std::vector<TrialRecord>& records) const override {
    return grid_table(info, records);
  }

  void write_figures(const FigureInput& in, std::vector<std::string>& notes) const override {
    write_fig6(in.out_dir + "/fig6_grid_heatmap.svg", grid_cells(in.records));
    const struct {
      int variant;
      double cadence;
      const char* label;
    } settings[3] = {{1, 0.50, "low: variant 1, 0.50x"},
                     {0, 1.00, "nominal: variant 0, 1.00x"},
                     {8, 1.60, "high: variant 8, 1.60x"}};
    std::vector<std::pair<std::string, Series>> rows;
    for (const auto& s : settings) {
      const TrialRecord* r = figure_trial(in.records, s.variant, s.cadence);
      Series series;
      if (r && find_series(in.series_dirs, r->spec.name, series)) {
        rows.emplace_back(s.label, std::move(series));
      } else {
        notes.push_back(std::string("Fig. 7: no time series for ") + s.label);
      }
    }
    if (!rows.empty()) {
      const double t1 = std::min(5.0, rows.front().second.t.back());
      write_traces(in.out_dir + "/fig7_joint_traces.svg",
                   "Fig. 7  Robot vs delivered reference at low, nominal and high "
                   "amplitude-cadence settings (start frame 0)",
                   rows, std::min(1.0, 0.5 * t1), t1, false);
    }
    const TrialRecord* nominal = figure_trial(in.records, 0, 1.00);
    Series series;
    if (nominal && find_series(in.series_dirs, nominal->spec.name, series)) {
      const double period = 1.0 / in.bank.nominal_cycle_frequency_hz();
      write_fig8(in.out_dir + "/fig8_filmstrip.svg", series, nominal->spec, in.bank,
                 std::max(0.0, std::min(5.0, series.t.back() - period)));
    } else {
      notes.push_back("Fig. 8: no time series for the nominal trial");
    }
  }
};

}  // namespace

std::unique_ptr<Study> make_grid_study() {
  return std::make_unique<GridStudy>();
}

}  // namespace phasesync_sim
