#include "phasesync_sim/human_eval.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>

#include "phasesync/circular_phase.hpp"
#include "phasesync/exoskeleton_model.hpp"
#include "phasesync/human_phase_estimator.hpp"
#include "phasesync/joint_angle_reconstructor.hpp"
#include "phasesync_sim/svg_plot.hpp"
#include "phasesync_sim/time_based_phase.hpp"

namespace phasesync_sim {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Column of the thigh IMU's sagittal (y, left-pointing) gyro axis: "thigh_gyro_y" in
// phasesync::imu_channel_name() order.
constexpr int kThighGyroY = 4;
const char* const kJointNames[phasesync::kReconstructedJoints] = {"hip", "knee", "ankle"};

std::string event_name(double from, double to) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "to %.1fx", to);
  return from == to ? "" : buf;
}

// Accumulates one estimate's figures over the samples of a repeat.
class EstimateScorer {
 public:
  EstimateScorer(std::string name, const HumanEvalProfile& profile, double band_cycles,
                 double settle_s)
      : profile_(profile), band_(band_cycles), settle_s_(settle_s) {
    m_.name = std::move(name);
    events_.resize(profile.events.size());
  }

  // A walking sample owned by event `e`.
  void walking(std::size_t e, double t_s, bool valid, double estimate, double truth) {
    ++walking_;
    const double err = phasesync::circular_difference_cycles(estimate, truth);
    if (valid) {
      ++valid_;
      all_.add_error(err);
      if (t_s - profile_.events[e].at_s >= settle_s_) steady_.add_error(err);
      m_.max_abs_error_pct = std::max(m_.max_abs_error_pct, 100.0 * std::fabs(err));
    }
    EventTrack& ev = events_[e];
    ev.last_sample_s = t_s;
    if (!valid || std::fabs(err) > band_) ev.last_bad_s = t_s;
  }
  void standing(bool valid) {
    ++standing_;
    if (!valid) ++standing_invalid_;
  }

  PhaseEstimateMetrics finish() {
    m_.rmse_pct = 100.0 * all_.rmse_cycles();
    m_.steady_rmse_pct = 100.0 * steady_.rmse_cycles();
    m_.valid_pct = walking_ ? 100.0 * double(valid_) / double(walking_) : 0.0;
    m_.standstill_invalid_pct =
        standing_ ? 100.0 * double(standing_invalid_) / double(standing_) : kNaN;
    m_.convergence_s.clear();
    for (std::size_t e = 0; e < events_.size(); ++e) {
      const EventTrack& ev = events_[e];
      double c = 0.0;
      if (ev.last_sample_s < 0.0 || ev.last_bad_s >= ev.last_sample_s) {
        c = kNaN;  // no sample, or still bad at the last one: never converged
      } else if (ev.last_bad_s >= 0.0) {
        c = ev.last_bad_s - profile_.events[e].at_s;
      }
      m_.convergence_s.push_back(c);
    }
    return m_;
  }

 private:
  struct EventTrack {
    double last_bad_s = -1.0, last_sample_s = -1.0;
  };
  const HumanEvalProfile& profile_;
  double band_, settle_s_;
  PhaseEstimateMetrics m_;
  std::vector<EventTrack> events_;
  phasesync::CircularErrorStats<double> all_, steady_;
  long walking_ = 0, valid_ = 0, standing_ = 0, standing_invalid_ = 0;
};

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

// ---------------------------------------------------------------------------------------------
// Text output helpers.

std::string number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}
std::string fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "never";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}
std::string quoted(const std::string& s) {
  return "\"" + s + "\"";
}  // names: no escapes needed

std::string spread_json(const Spread& s) {
  return "{\"mean\": " + number(s.mean) + ", \"min\": " + number(s.min) +
         ", \"max\": " + number(s.max) + ", \"repeats_without_value\": " + std::to_string(s.never) +
         "}";
}

// Events appear in the order of HumanEvalProfile::events ("to 1.0x" occurs three times).
std::string event_json(const HumanEvalEvent& e, const std::string& convergence) {
  return "{\"event\": " + quoted(e.name) + ", \"at_s\": " + number(e.at_s) +
         ", \"convergence_s\": " + convergence + "}";
}

std::string metrics_json(const PhaseEstimateMetrics& m, const HumanEvalProfile& p,
                         const std::string& indent) {
  std::string s = "{\"name\": " + quoted(m.name) + ", \"phase_rmse_pct\": " + number(m.rmse_pct) +
                  ", \"steady_phase_rmse_pct\": " + number(m.steady_rmse_pct) +
                  ", \"valid_pct\": " + number(m.valid_pct) +
                  ", \"max_abs_error_pct\": " + number(m.max_abs_error_pct) +
                  ", \"standstill_invalid_pct\": " + number(m.standstill_invalid_pct) + ",\n" +
                  indent + " \"convergence\": [";
  for (std::size_t e = 0; e < m.convergence_s.size(); ++e) {
    s += (e ? ", " : "") + event_json(p.events[e], number(m.convergence_s[e]));
  }
  return s + "]}";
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
      "true_hip_deg,reconstructed_hip_deg\n";
  char line[256];
  for (std::size_t i = 0; i < s.t_s.size(); ++i) {
    std::snprintf(line, sizeof line, "%.4f,%.6f,%.6f,%d,%.6f,%d,%.4f,%.4f\n", s.t_s[i],
                  s.true_phase[i], s.estimator_phase[i], int(s.estimator_valid[i]),
                  s.time_based_phase[i], int(s.time_based_valid[i]), s.true_hip_deg[i],
                  s.reconstructed_hip_deg[i]);
    out += line;
  }
  return out;
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  if (!f) throw std::runtime_error("cannot write " + path);
}

}  // namespace

HumanEvalProfile make_human_eval_profile(const HumanEvalOptions& o) {
  if (o.cadences.empty() || !(o.segment_s > 0) || !(o.standstill_s >= 0) || !(o.go_s > 0) ||
      !(o.cadence_ramp_s > 0) || !(o.standstill_ramp_s > 0)) {
    throw std::invalid_argument("human eval: empty profile or non-positive durations");
  }
  HumanEvalProfile p;
  p.script.ramp_s = o.cadence_ramp_s;
  p.script.standstill_ramp_s = o.standstill_ramp_s;
  for (std::size_t i = 0; i < o.cadences.size(); ++i) {
    const double at = double(i) * o.segment_s;
    p.script.segments.push_back(GaitSegment{at, o.cadences[i], o.variant});
    const std::string name = i == 0 ? "start" : event_name(o.cadences[i - 1], o.cadences[i]);
    if (!name.empty()) p.events.push_back({name, at, 0.0});
  }
  p.stop_start_s = double(o.cadences.size()) * o.segment_s;
  p.hold_start_s = p.stop_start_s + o.standstill_ramp_s;
  p.go_s = p.hold_start_s + o.standstill_s;
  p.script.standstills.push_back(Standstill{p.stop_start_s, o.standstill_s});
  p.script.duration_s = p.go_s + o.go_s;
  p.events.push_back({"go", p.go_s, 0.0});
  // Each event owns the samples until the next one; the last before the stop ends at the stop.
  for (std::size_t e = 0; e < p.events.size(); ++e) {
    const double next = e + 1 < p.events.size() ? p.events[e + 1].at_s : p.script.duration_s;
    p.events[e].end_s = p.events[e].at_s < p.stop_start_s ? std::min(next, p.stop_start_s) : next;
  }
  return p;
}

std::uint64_t human_eval_repeat_seed(std::uint64_t seed, int repeat) {
  return seed * 0x9E3779B97F4A7C15ull + std::uint64_t(repeat) * 0xD1B54A32D192ED03ull + 7;
}

HumanEvalRepeat run_human_eval_repeat(const HumanEvalOptions& o, const HumanSensingModels& models,
                                      const phasesync::MotionBankView<double>& bank, int repeat) {
  if (!models.human || !models.reconstructor) {
    throw std::invalid_argument("human eval: models not loaded");
  }
  const KinematicHuman& human = *models.human;
  const HumanEvalProfile profile = make_human_eval_profile(o);
  if (const phasesync::Validation v = profile.script.validate(human.num_variants()); !v) {
    throw std::invalid_argument(std::string("human eval: ") + v.message);
  }
  if (const phasesync::Validation v = o.imu.validate(); !v) {
    throw std::invalid_argument(std::string("human eval: ") + v.message);
  }

  HumanEvalRepeat rep;
  rep.imu_seed = human_eval_repeat_seed(o.seed, repeat);
  const HumanWalk walk(human, profile.script, o.initial_phase_cycles, o.imu.kinematic_step_s);
  Rng rng(rep.imu_seed);
  const ImuRealization realization = draw_imu_realization(o.imu, human.model(), rng);
  Rng noise_rng(rep.imu_seed ^ 0x9e3779b97f4a7c15ULL);
  const phasesync::ImuRecording rec =
      simulate_imu_recording(walk, profile.script.duration_s, o.imu, realization, noise_rng);
  rep.samples = rec.size();

  phasesync::JointAngleReconstructor<double> reconstructor = *models.reconstructor;
  reconstructor.reset();
  phasesync::HumanPhaseEstimatorConfig<double> ecfg = o.estimator;
  ecfg.nominal_frequency_hz = bank.nominal_cycle_frequency_hz();
  ecfg.reference_fundamental_phase_cycles =
      phasesync::reference_fundamental_phase_cycles(bank, o.variant);
  phasesync::HumanPhaseEstimator<double> estimator;
  if (phasesync::is_error(estimator.configure(ecfg))) {
    throw std::invalid_argument(std::string("human eval: ") + ecfg.validate().message);
  }
  const int hip = phasesync::index(phasesync::Joint::LeftHip);
  TimeBasedPhase time_based(upward_mean_crossing_phase_cycles(bank, o.variant, hip),
                            ecfg.normalizer_time_constant_s);
  // Thigh pitch = torso pitch + sign * hip angle (exoskeleton_model.hpp): d(hip)/dt = sign * gyro.
  const double gyro_sign = double(phasesync::joint_axis_sign(hip));

  EstimateScorer est_score("estimator", profile, o.band_pct / 100.0, o.settle_window_s);
  EstimateScorer tb_score("time-based", profile, o.band_pct / 100.0, o.settle_window_s);
  std::array<double, phasesync::kReconstructedJoints> sq{}, ab{};
  long recon_n = 0;
  phasesync::HumanPhaseEstimatorOutput<double> eout{};
  bool fed_any = false;
  double last_t = 0.0;
  HumanEvalSeries& ser = rep.series;
  std::size_t e = 0;
  for (std::size_t k = 0; k < rec.size(); ++k) {
    const double t = rec.time_s[k];
    phasesync::ReconstructorInput<double> rin;
    for (int c = 0; c < phasesync::kImuChannels; ++c) rin.imu[c] = rec.imu[k][std::size_t(c)];
    phasesync::ReconstructorOutput<double> rout;
    const bool recon_ok = !phasesync::is_error(reconstructor.step(rin, rout)) && rout.valid;
    if (recon_ok) {
      for (int j = 0; j < phasesync::kReconstructedJoints; ++j) {
        const double d = rout.angles_rad[j] - rec.angles_rad[k][std::size_t(j)];
        sq[std::size_t(j)] += d * d;
        ab[std::size_t(j)] += std::fabs(d);
      }
      ++recon_n;
      phasesync::HumanPhaseEstimatorInput<double> ein;
      ein.hip_angle_rad = rout.hip_rad();
      ein.has_thigh_angular_velocity = o.use_thigh_gyro;
      ein.thigh_angular_velocity_radps = gyro_sign * rec.imu[k][kThighGyroY];
      ein.dt_s = fed_any ? t - last_t : 1.0 / o.imu.sample_rate_hz;
      if (ein.dt_s > 0) {
        phasesync::HumanPhaseEstimatorOutput<double> out;
        if (phasesync::is_error(estimator.step(ein, out))) {
          ++rep.estimator_errors;
        } else {
          eout = out;
        }
        time_based.step(ein.hip_angle_rad, t, ein.dt_s);
        fed_any = true;
        last_t = t;
      }
    }
    const bool est_valid = fed_any && eout.valid;
    const bool tb_valid = fed_any && time_based.valid();
    const double truth = phasesync::wrap_unit_cycles(walk.phase_cycles(t));

    while (e + 1 < profile.events.size() && t >= profile.events[e + 1].at_s) ++e;
    if (t < profile.stop_start_s || t >= profile.go_s) {
      est_score.walking(e, t, est_valid, eout.phase_cycles, truth);
      tb_score.walking(e, t, tb_valid, time_based.phase_cycles(), truth);
    } else if (t >= profile.hold_start_s) {
      est_score.standing(est_valid);
      tb_score.standing(tb_valid);
    }

    ser.t_s.push_back(t);
    ser.true_phase.push_back(truth);
    ser.estimator_phase.push_back(eout.phase_cycles);
    ser.time_based_phase.push_back(time_based.phase_cycles());
    ser.estimator_valid.push_back(est_valid ? 1 : 0);
    ser.time_based_valid.push_back(tb_valid ? 1 : 0);
    ser.true_hip_deg.push_back(phasesync::rad_to_deg(rec.angles_rad[k][0]));
    ser.reconstructed_hip_deg.push_back(recon_ok ? phasesync::rad_to_deg(rout.hip_rad()) : kNaN);
  }
  rep.estimator = est_score.finish();
  rep.time_based = tb_score.finish();
  for (int j = 0; j < phasesync::kReconstructedJoints; ++j) {
    JointErrorMetrics m;
    m.joint = kJointNames[j];
    m.rmse_deg =
        recon_n ? phasesync::rad_to_deg(std::sqrt(sq[std::size_t(j)] / double(recon_n))) : kNaN;
    m.mae_deg = recon_n ? phasesync::rad_to_deg(ab[std::size_t(j)] / double(recon_n)) : kNaN;
    rep.reconstruction.push_back(m);
  }
  return rep;
}

HumanEvalResult run_human_eval(const HumanEvalOptions& o,
                               const phasesync::MotionBankView<double>& bank) {
  if (o.repeats < 1) throw std::invalid_argument("human eval: --repeats must be >= 1");
  const auto t0 = std::chrono::steady_clock::now();
  HumanEvalResult r;
  r.reconstructor_path =
      o.reconstructor_path.empty() ? default_reconstructor_path() : o.reconstructor_path;
  const HumanSensingModels models = load_human_sensing_models(bank, r.reconstructor_path);
  r.profile = make_human_eval_profile(o);
  for (int i = 0; i < o.repeats; ++i) {
    r.repeats.push_back(run_human_eval_repeat(o, models, bank, i));
    if (i > 0) r.repeats.back().series = {};  // only repeat 0 is plotted
  }
  r.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

std::string human_eval_summary_json(const HumanEvalOptions& o, const HumanEvalResult& r) {
  const HumanEvalProfile& p = r.profile;
  std::string s = "{\n  \"config\": {";
  s += "\"reconstructor\": " + quoted(r.reconstructor_path) +
       ", \"variant\": " + std::to_string(o.variant) + ", \"seed\": " + std::to_string(o.seed) +
       ", \"repeats\": " + std::to_string(o.repeats) +
       ", \"thigh_gyro\": " + (o.use_thigh_gyro ? "true" : "false") +
       ", \"segment_s\": " + number(o.segment_s) + ", \"cadences\": [";
  for (std::size_t i = 0; i < o.cadences.size(); ++i) {
    s += (i ? ", " : "") + number(o.cadences[i]);
  }
  s += "], \"cadence_ramp_s\": " + number(o.cadence_ramp_s) +
       ", \"standstill_s\": " + number(o.standstill_s) +
       ", \"standstill_ramp_s\": " + number(o.standstill_ramp_s) + ", \"go_s\": " + number(o.go_s) +
       ", \"duration_s\": " + number(p.script.duration_s) +
       ", \"imu_sample_rate_hz\": " + number(o.imu.sample_rate_hz) +
       ", \"band_pct\": " + number(o.band_pct) +
       ", \"settle_window_s\": " + number(o.settle_window_s) + "},\n  \"events\": [";
  for (std::size_t e = 0; e < p.events.size(); ++e) {
    s += std::string(e ? ", " : "") + "{\"name\": " + quoted(p.events[e].name) +
         ", \"at_s\": " + number(p.events[e].at_s) + ", \"end_s\": " + number(p.events[e].end_s) +
         "}";
  }
  s += "],\n  \"standstill\": {\"stop_s\": " + number(p.stop_start_s) +
       ", \"hold_start_s\": " + number(p.hold_start_s) + ", \"go_s\": " + number(p.go_s) +
       "},\n  \"repeats\": [\n";
  for (std::size_t i = 0; i < r.repeats.size(); ++i) {
    const HumanEvalRepeat& rep = r.repeats[i];
    s += "    {\"repeat\": " + std::to_string(i) +
         ", \"imu_seed\": " + std::to_string(rep.imu_seed) +
         ", \"samples\": " + std::to_string(rep.samples) +
         ", \"estimator_errors\": " + std::to_string(rep.estimator_errors) +
         ",\n     \"estimates\": [" + metrics_json(rep.estimator, p, "      ") + ",\n      " +
         metrics_json(rep.time_based, p, "      ") + "],\n     \"reconstruction\": {";
    for (std::size_t j = 0; j < rep.reconstruction.size(); ++j) {
      const JointErrorMetrics& m = rep.reconstruction[j];
      s += (j ? ", " : "") + quoted(m.joint) + ": {\"rmse_deg\": " + number(m.rmse_deg) +
           ", \"mae_deg\": " + number(m.mae_deg) + "}";
    }
    s += "}}" + std::string(i + 1 < r.repeats.size() ? "," : "") + "\n";
  }
  s += "  ],\n  \"over_repeats\": {\n    \"estimates\": [\n";
  for (int w = 0; w < 2; ++w) {
    auto field = [&](const char* key, double PhaseEstimateMetrics::*member) {
      return std::string(", \"") + key +
             "\": " + spread_json(spread(r.repeats, [&](const HumanEvalRepeat& x) {
               return lane(x, w).*member;
             }));
    };
    s += "      {\"name\": " + quoted(lane(r.repeats.front(), w).name) +
         field("phase_rmse_pct", &PhaseEstimateMetrics::rmse_pct) +
         field("steady_phase_rmse_pct", &PhaseEstimateMetrics::steady_rmse_pct) +
         field("valid_pct", &PhaseEstimateMetrics::valid_pct) +
         field("max_abs_error_pct", &PhaseEstimateMetrics::max_abs_error_pct) +
         field("standstill_invalid_pct", &PhaseEstimateMetrics::standstill_invalid_pct) +
         ",\n       \"convergence\": [";
    for (std::size_t e = 0; e < p.events.size(); ++e) {
      s += (e ? ", " : "") +
           event_json(p.events[e], spread_json(spread(r.repeats, [&](const HumanEvalRepeat& x) {
                        return lane(x, w).convergence_s[e];
                      })));
    }
    s += "]}" + std::string(w == 0 ? "," : "") + "\n";
  }
  s += "    ],\n    \"reconstruction\": {";
  for (int j = 0; j < phasesync::kReconstructedJoints; ++j) {
    const auto rmse = spread(r.repeats, [&](const HumanEvalRepeat& x) {
      return x.reconstruction[std::size_t(j)].rmse_deg;
    });
    const auto mae = spread(r.repeats, [&](const HumanEvalRepeat& x) {
      return x.reconstruction[std::size_t(j)].mae_deg;
    });
    s += (j ? ", " : "") + quoted(kJointNames[j]) + ": {\"rmse_deg\": " + spread_json(rmse) +
         ", \"mae_deg\": " + spread_json(mae) + "}";
  }
  s += "}\n  },\n  \"wall_time_s\": " + number(r.wall_time_s) + "\n}\n";
  return s;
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
      s += " " + fixed(c.mean, 2) + (c.never ? " (" + std::to_string(c.never) + "× never)" : "") +
           " |";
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

}  // namespace phasesync_sim
