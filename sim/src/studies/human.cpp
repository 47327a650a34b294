// The human-side chain alone (`phasesync-sim human`, docs/human-phase.md): a kinematic human ->
// two IMUs -> reconstruction -> phase estimator (and a time-based baseline) against the true
// clock; summary.json, table.md, the repeat-0 series and its figure. The measurement itself is
// human_eval.cpp.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>

#include "phasesync/circular_phase.hpp"
#include "phasesync/joint_angle_reconstructor.hpp"
#include "phasesync_sim/common/strict_number.hpp"
#include "phasesync_sim/human/estimator_settings.hpp"
#include "phasesync_sim/human/human_eval.hpp"
#include "phasesync_sim/report/json_output.hpp"
#include "phasesync_sim/report/output_directory.hpp"
#include "phasesync_sim/report/report_vocabulary.hpp"
#include "phasesync_sim/report/svg_plot.hpp"
#include "phasesync_sim/studies/study.hpp"

namespace phasesync_sim {

namespace {

const char* const kJointNames[phasesync::kReconstructedJoints] = {"hip", "knee", "ankle"};

// ---------------------------------------------------------------------------------------------
// Statistics over repeats.

struct Spread {
  double mean = kNaN, min = kNaN, max = kNaN;
  int never = 0;  // NaN entries (never converged), left out of mean/min/max
};

template <typename F>
Spread spread(const std::vector<HumanEvalRepeat>& reps, F value) {
  Spread s;
  double sum = 0.0;
  int n = 0;
  for (const HumanEvalRepeat& r : reps) {
    const double v = value(r);
    if (!std::isfinite(v)) {
      ++s.never;
      continue;
    }
    sum += v;
    s.min = n ? std::min(s.min, v) : v;
    s.max = n ? std::max(s.max, v) : v;
    ++n;
  }
  if (n) s.mean = sum / n;
  return s;
}

const PhaseEstimateMetrics& lane(const HumanEvalRepeat& r, int which) {
  return which == 0 ? r.estimator : r.time_based;
}

// Wrapped phase as a plot line: NaN where invalid and at every wrap, so no vertical strokes.
std::vector<double> phase_line(const std::vector<double>& phase,
                               const std::vector<unsigned char>* valid) {
  std::vector<double> y(phase.size(), kNaN);
  for (std::size_t i = 0; i < phase.size(); ++i) {
    if (valid && !(*valid)[i]) continue;
    if (i > 0 && std::isfinite(y[i - 1]) && std::fabs(phase[i] - phase[i - 1]) > 0.5) continue;
    y[i] = phase[i];
  }
  return y;
}

std::vector<double> error_pct_line(const HumanEvalSeries& s, const std::vector<double>& est,
                                   const std::vector<unsigned char>& valid) {
  std::vector<double> y(est.size(), kNaN);
  for (std::size_t i = 0; i < est.size(); ++i) {
    if (valid[i]) y[i] = 100.0 * phasesync::circular_difference_cycles(est[i], s.true_phase[i]);
  }
  return y;
}

// Samples of [t0, t1] of one series.
struct Window {
  std::vector<double> t;
  std::vector<std::vector<double>> ys;
};
Window window(const std::vector<double>& t, const std::vector<std::vector<double>>& ys, double t0,
              double t1) {
  Window w;
  w.ys.resize(ys.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] < t0 || t[i] > t1) continue;
    w.t.push_back(t[i]);
    for (std::size_t k = 0; k < ys.size(); ++k) w.ys[k].push_back(ys[k][i]);
  }
  return w;
}

void write_svg(const std::string& path, const HumanEvalOptions& o, const HumanEvalResult& r) {
  const HumanEvalRepeat& rep = r.repeats.front();
  const HumanEvalSeries& s = rep.series;
  if (s.t_s.size() < 2) return;
  const double pw = 520, ph = 190, left = 70, top = 40, gapx = 70, gapy = 70;
  svg::Document doc(left + 2 * pw + gapx + 30, top + 3 * (ph + gapy) + 10);
  const svg::Color c_true = svg::palette(2), c_est = svg::palette(0), c_tb = svg::palette(1);

  // Row 1: the phase error of both estimates over the whole run, event times marked.
  svg::Axes ax;
  ax.left = left;
  ax.top = top;
  ax.width = 2 * pw + gapx;
  ax.height = ph;
  ax.x0 = s.t_s.front();
  ax.x1 = s.t_s.back();
  ax.y0 = -15;
  ax.y1 = 15;
  char title[200];
  std::snprintf(title, sizeof title,
                "Phase error vs the kinematic human's clock (repeat 0, IMU seed %llu, variant %d, "
                "gyro %s)",
                static_cast<unsigned long long>(rep.imu_seed), o.variant,
                o.use_thigh_gyro ? "on" : "off");
  ax.draw(doc, "time (s)", "estimate - true (% cycle)", title, 10, 6);
  for (const HumanEvalEvent& e : r.profile.events) {
    doc.line(ax.px(e.at_s), ax.top, ax.px(e.at_s), ax.top + ax.height, svg::kGrey, 1.0, "3,3");
    doc.text(ax.px(e.at_s) + 3, ax.top + 12, e.name, 10);
  }
  doc.rect(ax.px(r.profile.stop_start_s), ax.top,
           ax.px(r.profile.go_s) - ax.px(r.profile.stop_start_s), ax.height, svg::kLightGrey, 0.6);
  ax.line(doc, s.t_s, error_pct_line(s, s.time_based_phase, s.time_based_valid), c_tb, 1.0);
  ax.line(doc, s.t_s, error_pct_line(s, s.estimator_phase, s.estimator_valid), c_est, 1.2);
  ax.legend(doc, {{"estimator", c_est}, {"time-based", c_tb}});

  // Rows 2-3: true vs estimated phase and true vs reconstructed hip around the 1.3x step and go.
  const double step13 = r.profile.events.size() > 5 ? r.profile.events[5].at_s : ax.x0;
  const std::pair<double, double> spans[2] = {{step13 - 2.0, step13 + 6.0},
                                              {r.profile.go_s - 3.0, r.profile.go_s + 7.0}};
  const std::vector<double> est = phase_line(s.estimator_phase, &s.estimator_valid);
  const std::vector<double> tb = phase_line(s.time_based_phase, &s.time_based_valid);
  const std::vector<double> tru = phase_line(s.true_phase, nullptr);
  for (int c = 0; c < 2; ++c) {
    const auto [t0, t1] = spans[c];
    const Window wp = window(s.t_s, {tru, tb, est}, t0, t1);
    const Window wh = window(s.t_s, {s.true_hip_deg, s.reconstructed_hip_deg}, t0, t1);
    if (wp.t.size() < 2) continue;
    svg::Axes a;
    a.left = left + c * (pw + gapx);
    a.top = top + ph + gapy;
    a.width = pw;
    a.height = ph;
    a.x0 = t0;
    a.x1 = t1;
    a.y0 = 0;
    a.y1 = 1;
    a.draw(doc, "time (s)", "phase (cycles)",
           c == 0 ? "Phase around the step to 1.3x" : "Phase around go (after the standstill)");
    a.line(doc, wp.t, wp.ys[0], c_true, 2.4);
    a.line(doc, wp.t, wp.ys[1], c_tb, 1.2, "4,2");
    a.line(doc, wp.t, wp.ys[2], c_est, 1.4);
    a.legend(doc, {{"true", c_true}, {"time-based", c_tb}, {"estimator", c_est}});

    double lo = 1e9, hi = -1e9;
    for (const auto& y : wh.ys) {
      for (double v : y) {
        if (std::isfinite(v)) {
          lo = std::min(lo, v);
          hi = std::max(hi, v);
        }
      }
    }
    if (!(hi > lo)) continue;
    svg::Axes b = a;
    b.top = top + 2 * (ph + gapy);
    b.y0 = lo - 0.08 * (hi - lo) - 1.0;
    b.y1 = hi + 0.08 * (hi - lo) + 1.0;
    b.draw(doc, "time (s)", "left hip (deg)", "True vs reconstructed hip");
    b.line(doc, wh.t, wh.ys[0], c_true, 2.4);
    b.line(doc, wh.t, wh.ys[1], c_est, 1.4);
    b.legend(doc, {{"true", c_true}, {"reconstructed", c_est}});
  }
  doc.save(path);
}

std::string series_csv(const HumanEvalSeries& s) {
  std::string out =
      "t_s,true_phase,estimator_phase,estimator_valid,time_based_phase,time_based_valid,"
      "true_hip_deg,reconstructed_hip_deg,estimator_mode,estimator_frequency_hz,"
      "true_frequency_hz\n";
  char line[320];
  for (std::size_t i = 0; i < s.t_s.size(); ++i) {
    std::snprintf(line, sizeof line, "%.4f,%.6f,%.6f,%d,%.6f,%d,%.4f,%.4f,%d,%.5f,%.5f\n", s.t_s[i],
                  s.true_phase[i], s.estimator_phase[i], int(s.estimator_valid[i]),
                  s.time_based_phase[i], int(s.time_based_valid[i]), s.true_hip_deg[i],
                  s.reconstructed_hip_deg[i], int(s.estimator_mode[i]), s.estimator_frequency_hz[i],
                  s.true_frequency_hz[i]);
    out += line;
  }
  return out;
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  if (!f) throw std::runtime_error("cannot write " + path);
}

Json spread_json(const Spread& s) {
  return {{"mean", json_number(s.mean)},
          {"min", json_number(s.min)},
          {"max", json_number(s.max)},
          {"repeats_without_value", s.never}};
}

// Events appear in the order of HumanEvalProfile::events ("to 1.0x" occurs three times).
Json event_json(const HumanEvalEvent& e, Json convergence) {
  return {{"event", e.name}, {"at_s", json_number(e.at_s)}, {"convergence_s", convergence}};
}

Json metrics_json(const PhaseEstimateMetrics& m, const HumanEvalProfile& p) {
  Json convergence = Json::array();
  for (std::size_t e = 0; e < m.convergence_s.size(); ++e) {
    convergence.push_back(event_json(p.events[e], json_number(m.convergence_s[e])));
  }
  return {{"name", m.name},
          {"phase_rmse_pct", json_number(m.rmse_pct)},
          {"steady_phase_rmse_pct", json_number(m.steady_rmse_pct)},
          {"valid_pct", json_number(m.valid_pct)},
          {"max_abs_error_pct", json_number(m.max_abs_error_pct)},
          {"standstill_invalid_pct", json_number(m.standstill_invalid_pct)},
          {"convergence", convergence}};
}

Json config_json(const HumanEvalOptions& o, const HumanEvalResult& r) {
  Json cadences = Json::array();
  for (double c : o.cadences) cadences.push_back(json_number(c));
  return {{"reconstructor", r.reconstructor_path},
          {"variant", o.variant},
          {"seed", o.seed},
          {"repeats", o.repeats},
          {"thigh_gyro", o.use_thigh_gyro},
          {"segment_s", json_number(o.segment_s)},
          {"cadences", cadences},
          {"variants", o.variants},
          {"cadence_ramp_s", json_number(o.cadence_ramp_s)},
          {"standstill_s", json_number(o.standstill_s)},
          {"standstill_ramp_s", json_number(o.standstill_ramp_s)},
          {"go_s", json_number(o.go_s)},
          {"duration_s", json_number(r.profile.script.duration_s)},
          {"imu_sample_rate_hz", json_number(o.imu.sample_rate_hz)},
          {"band_pct", json_number(o.band_pct)},
          {"settle_window_s", json_number(o.settle_window_s)}};
}

Json repeat_json(const HumanEvalRepeat& rep, std::size_t index, const HumanEvalProfile& p) {
  Json reconstruction = Json::object();
  for (const JointErrorMetrics& m : rep.reconstruction) {
    reconstruction[m.joint] = {{"rmse_deg", json_number(m.rmse_deg)},
                               {"mae_deg", json_number(m.mae_deg)}};
  }
  return {{"repeat", index},
          {"imu_seed", rep.imu_seed},
          {"samples", rep.samples},
          {"estimator_errors", rep.estimator_errors},
          {"estimates", {metrics_json(rep.estimator, p), metrics_json(rep.time_based, p)}},
          {"reconstruction", reconstruction}};
}

// Every figure's spread over the repeats.
Json over_repeats_json(const HumanEvalResult& r) {
  const HumanEvalProfile& p = r.profile;
  Json estimates = Json::array();
  for (int w = 0; w < 2; ++w) {
    auto field = [&](double PhaseEstimateMetrics::*member) {
      return spread_json(
          spread(r.repeats, [&](const HumanEvalRepeat& x) { return lane(x, w).*member; }));
    };
    Json convergence = Json::array();
    for (std::size_t e = 0; e < p.events.size(); ++e) {
      convergence.push_back(
          event_json(p.events[e], spread_json(spread(r.repeats, [&](const HumanEvalRepeat& x) {
                       return lane(x, w).convergence_s[e];
                     }))));
    }
    estimates.push_back(
        {{"name", lane(r.repeats.front(), w).name},
         {"phase_rmse_pct", field(&PhaseEstimateMetrics::rmse_pct)},
         {"steady_phase_rmse_pct", field(&PhaseEstimateMetrics::steady_rmse_pct)},
         {"valid_pct", field(&PhaseEstimateMetrics::valid_pct)},
         {"max_abs_error_pct", field(&PhaseEstimateMetrics::max_abs_error_pct)},
         {"standstill_invalid_pct", field(&PhaseEstimateMetrics::standstill_invalid_pct)},
         {"convergence", convergence}});
  }
  Json reconstruction = Json::object();
  for (int j = 0; j < phasesync::kReconstructedJoints; ++j) {
    auto joint = [&](double JointErrorMetrics::*member) {
      return spread_json(spread(r.repeats, [&](const HumanEvalRepeat& x) {
        return x.reconstruction[std::size_t(j)].*member;
      }));
    };
    reconstruction[kJointNames[j]] = {{"rmse_deg", joint(&JointErrorMetrics::rmse_deg)},
                                      {"mae_deg", joint(&JointErrorMetrics::mae_deg)}};
  }
  return {{"estimates", estimates}, {"reconstruction", reconstruction}};
}

}  // namespace

std::string human_eval_summary_json(const HumanEvalOptions& o, const HumanEvalResult& r) {
  const HumanEvalProfile& p = r.profile;
  Json events = Json::array();
  for (const HumanEvalEvent& e : p.events) {
    events.push_back(
        {{"name", e.name}, {"at_s", json_number(e.at_s)}, {"end_s", json_number(e.end_s)}});
  }
  Json repeats = Json::array();
  for (std::size_t i = 0; i < r.repeats.size(); ++i) {
    repeats.push_back(repeat_json(r.repeats[i], i, p));
  }
  Json j = {{"config", config_json(o, r)},
            {"events", events},
            {"standstill",
             {{"stop_s", json_number(p.stop_start_s)},
              {"hold_start_s", json_number(p.hold_start_s)},
              {"go_s", json_number(p.go_s)}}},
            {"repeats", repeats}};
  if (!r.repeats.empty()) j["over_repeats"] = over_repeats_json(r);
  j["wall_time_s"] = json_number(r.wall_time_s);
  return json_text(j);
}

std::string human_eval_table_md(const HumanEvalOptions& o, const HumanEvalResult& r) {
  const HumanEvalProfile& p = r.profile;
  char head[512];
  std::snprintf(head, sizeof head,
                "# Human-side chain vs the true clock (phasesync-sim human)\n\n"
                "Kinematic human, variant %d, %.0f s; two-IMU model at %.2f Hz (default noise, "
                "bias, drift, jitter); reconstructor `%s`; thigh gyro %s. Mean over %d repeat(s) "
                "(IMU seeds from seed %llu). Convergence times in s.\n\n",
                o.variant, p.script.duration_s, o.imu.sample_rate_hz, r.reconstructor_path.c_str(),
                o.use_thigh_gyro ? "on" : "off", o.repeats,
                static_cast<unsigned long long>(o.seed));
  std::string s = head;
  s += "| estimate | RMSE % cycle | steady RMSE % | valid % of walking |";
  std::string rule = "|---|---|---|---|";
  for (const HumanEvalEvent& e : p.events) {
    s += " " + e.name + " |";
    rule += "---|";
  }
  s += " invalid % at standstill |\n" + rule + "---|\n";
  for (int w = 0; w < 2; ++w) {
    auto mean = [&](double PhaseEstimateMetrics::*member) {
      return spread(r.repeats, [&](const HumanEvalRepeat& x) { return lane(x, w).*member; }).mean;
    };
    s += "| " + lane(r.repeats.front(), w).name + " | " +
         fixed(mean(&PhaseEstimateMetrics::rmse_pct), 2) + " | " +
         fixed(mean(&PhaseEstimateMetrics::steady_rmse_pct), 2) + " | " +
         fixed(mean(&PhaseEstimateMetrics::valid_pct), 1) + " |";
    for (std::size_t e = 0; e < p.events.size(); ++e) {
      const Spread c =
          spread(r.repeats, [&](const HumanEvalRepeat& x) { return lane(x, w).convergence_s[e]; });
      s += " " + fixed(c.mean, 2, "never") +
           (c.never ? " (" + std::to_string(c.never) + "× never)" : "") + " |";
    }
    s += " " + fixed(mean(&PhaseEstimateMetrics::standstill_invalid_pct), 1) + " |\n";
  }
  s += "\nSpread over repeats (min–max):\n\n| estimate | RMSE % | steady RMSE % | largest valid "
       "error % | slowest convergence s |\n|---|---|---|---|---|\n";
  for (int w = 0; w < 2; ++w) {
    auto range = [&](double PhaseEstimateMetrics::*member) {
      const Spread x =
          spread(r.repeats, [&](const HumanEvalRepeat& y) { return lane(y, w).*member; });
      return fixed(x.min, 2) + "–" + fixed(x.max, 2);
    };
    double slowest = 0.0;
    int never = 0;
    for (const HumanEvalRepeat& x : r.repeats) {
      for (double c : lane(x, w).convergence_s) {
        if (std::isfinite(c)) {
          slowest = std::max(slowest, c);
        } else {
          ++never;
        }
      }
    }
    s += "| " + lane(r.repeats.front(), w).name + " | " + range(&PhaseEstimateMetrics::rmse_pct) +
         " | " + range(&PhaseEstimateMetrics::steady_rmse_pct) + " | " +
         range(&PhaseEstimateMetrics::max_abs_error_pct) + " | " + fixed(slowest, 2) +
         (never ? " (" + std::to_string(never) + " event(s) never)" : "") + " |\n";
  }
  s += "\nReconstruction on this run (valid samples, mean over repeats, min–max):\n\n"
       "| joint | RMSE deg | MAE deg |\n|---|---|---|\n";
  for (int j = 0; j < phasesync::kReconstructedJoints; ++j) {
    const Spread rm = spread(r.repeats, [&](const HumanEvalRepeat& x) {
      return x.reconstruction[std::size_t(j)].rmse_deg;
    });
    const Spread ma = spread(r.repeats, [&](const HumanEvalRepeat& x) {
      return x.reconstruction[std::size_t(j)].mae_deg;
    });
    s += std::string("| ") + kJointNames[j] + " | " + fixed(rm.mean, 2) + " (" + fixed(rm.min, 2) +
         "–" + fixed(rm.max, 2) + ") | " + fixed(ma.mean, 2) + " (" + fixed(ma.min, 2) + "–" +
         fixed(ma.max, 2) + ") |\n";
  }
  char tail[512];
  std::snprintf(tail, sizeof tail,
                "\nRMSE over valid walking samples; steady leaves out the first %.0f s after every "
                "event; conv.: time after the event from which the estimate stays valid and within "
                "%.1f %% of the true phase until the next event. Walking samples exclude the stop "
                "(%.1f s to go at %.1f s); standstill samples are the hold (%.1f–%.1f s).\n",
                o.settle_window_s, o.band_pct, p.stop_start_s, p.go_s, p.hold_start_s, p.go_s);
  return s + tail;
}

void write_human_eval_outputs(const HumanEvalOptions& o, const HumanEvalResult& r) {
  std::filesystem::create_directories(o.out_dir);
  write_text(o.out_dir + "/summary.json", human_eval_summary_json(o, r));
  write_text(o.out_dir + "/table.md", human_eval_table_md(o, r));
  if (r.repeats.empty()) return;
  write_text(o.out_dir + "/series_repeat0.csv", series_csv(r.repeats.front().series));
  if (o.write_svg) write_svg(o.out_dir + "/human_phase.svg", o, r);
}

namespace {

class HumanStudy final : public Study {
 public:
  void add_options(CLI::App& cmd) override {
    HumanEvalOptions& o = o_;
    cmd.add_option("--reconstructor", o.reconstructor_path,
                   "reconstructor weights (default: the shipped "
                   "data/models/joint_angle_reconstructor.safetensors)")
        ->type_name("FILE")
        ->check(CLI::ExistingFile);
    add_number_option(cmd, "--variant", o.variant, 0, 16, "amplitude variant")
        ->type_name("VARIANT");
    add_number_option(cmd, "--seed", o.seed, std::uint64_t(0),
                      std::numeric_limits<std::uint64_t>::max(),
                      "run seed; IMU seeds derive from (seed, repeat)")
        ->type_name("SEED");
    add_number_option(cmd, "--repeats", o.repeats, 1, 1000, "repeats with different IMU seeds")
        ->type_name("COUNT");
    // The walk's profile (human_eval.hpp), e.g. a cadence ramp 0.6 -> 1.4 over 10 s:
    // --cadences 0.6,1.4 --segment-s 30 --cadence-ramp-s 10 (docs/changing-gait.md).
    cmd.add_option("--cadences", o.cadences, "cadence of each segment, comma-separated")
        ->type_name("LIST")
        ->delimiter(',')
        ->check(CLI::Range(0.3, 2.5));
    cmd.add_option("--variants", o.variants,
                   "amplitude variant of each segment, comma-separated (default: --variant)")
        ->type_name("LIST")
        ->delimiter(',')
        ->check(CLI::Range(0, 16));
    add_number_option(cmd, "--segment-s", o.segment_s, 1.0, 600.0, "duration of each segment")
        ->type_name("S");
    add_number_option(cmd, "--cadence-ramp-s", o.cadence_ramp_s, 0.05, 60.0,
                      "duration of each cadence change (smoothstep)")
        ->type_name("S");
    add_number_option(cmd, "--standstill-s", o.standstill_s, 0.0, 600.0,
                      "hold of the standstill after the segments")
        ->type_name("S");
    cmd.add_option("--set", sets_, "override an estimator field, name=value (repeatable)")
        ->type_name("NAME=VALUE")
        ->allow_extra_args(false)
        ->take_all();
    cmd.add_flag(
        "--no-gyro", [&o](std::int64_t) { o.use_thigh_gyro = false; },
        "do not give the thigh gyro to the estimator");
    cmd.add_option("--out", o.out_dir, "output directory")->type_name("DIR")->capture_default_str();
    cmd.add_flag("--quiet", o.quiet, "print nothing");
    cmd.add_flag("--overwrite", overwrite_, "replace the earlier run in --out");
  }

  void run(const StudyContext& context) override {
    for (const std::string& kv : sets_) {
      std::string error;
      if (!set_estimator_field(o_.estimator, kv, error)) throw std::invalid_argument(error);
    }
    StagedOutput stage(o_.out_dir, overwrite_);  // output_directory.hpp: complete or absent
    const HumanEvalResult r = run_human_eval(o_, context.bank);
    HumanEvalOptions staged = o_;
    staged.out_dir = stage.path();
    write_human_eval_outputs(staged, r);
    stage.commit(context.version + ": human");
    if (o_.quiet) return;
    std::printf("%s", human_eval_table_md(o_, r).c_str());
    std::fprintf(stderr, "human: %d repeat(s) in %.1f s -> %s/summary.json, table.md\n", o_.repeats,
                 r.wall_time_s, o_.out_dir.c_str());
  }

 private:
  HumanEvalOptions o_;
  std::vector<std::string> sets_;
  bool overwrite_ = false;
};

}  // namespace

std::unique_ptr<Study> make_human_study() {
  return std::make_unique<HumanStudy>();
}

}  // namespace phasesync_sim
