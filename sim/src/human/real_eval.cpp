#include "phasesync_sim/human/real_eval.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "phasesync/circular_phase.hpp"
#include "phasesync/joint_angle_reconstructor.hpp"
#include "phasesync_sim/common/paper_bank.hpp"
#include "phasesync_sim/common/sample_stats.hpp"
#include "phasesync_sim/human/time_based_phase.hpp"
#include "phasesync_sim/report/output_directory.hpp"
#include "phasesync_sim/report/svg_plot.hpp"

namespace phasesync_sim {

const char* real_estimate_name(RealEstimate e) {
  switch (e) {
    case RealEstimate::Recorded:
      return "recorded hip";
    case RealEstimate::Chain:
      return "18 ch -> reconstructor";
    case RealEstimate::TimeBased:
      return "time-based baseline";
  }
  return "invalid";
}

std::string real_estimate_label(const RealRecordingResult& rec, RealEstimate e) {
  if (e == RealEstimate::Recorded && rec.thigh_angle) return "recorded thigh";
  return real_estimate_name(e);
}

namespace {

// "on", "on for 3 of 4 recordings (...)", "not used: no thigh gyro column" or "off" for the
// table's header: the gyro is used only where a recording has one.
std::string thigh_rate_text(const RealEvalResult& r) {
  if (!r.config.use_thigh_rate) return "off";
  std::size_t with = 0;
  for (const RealRecordingResult& rec : r.recordings) with += rec.has_rate ? 1 : 0;
  if (with == r.recordings.size()) return "on";
  if (with == 0) return "not used: no thigh gyro column";
  return "on for " + std::to_string(with) + " of " + std::to_string(r.recordings.size()) +
         " recordings (the others have no thigh gyro column)";
}

const char* estimate_key(int e) {
  constexpr const char* keys[kRealEstimates] = {"recorded", "chain", "time_based"};
  return keys[e];
}

// ---------------------------------------------------------------------------------------------
// Running the estimates

double sample_dt(const GaitSignal& s, std::size_t k) {
  if (k > 0) return s.time_s[k] - s.time_s[k - 1];
  return s.size() > 1 ? s.time_s[1] - s.time_s[0] : 0.05;
}

// The estimator on one angle sequence (and the thigh rate, if used); `angle` may be the
// recorded or the reconstructed hip.
PhaseTrace run_estimator(const GaitSignal& s, const std::vector<double>& angle,
                         const RealEvalConfig& cfg) {
  phasesync::HumanPhaseEstimator<double> est;
  if (phasesync::is_error(est.configure(cfg.estimator))) {
    throw std::runtime_error(std::string("real-data evaluation: estimator: ") +
                             cfg.estimator.validate().message);
  }
  PhaseTrace tr;
  phasesync::HumanPhaseEstimatorOutput<double> out;
  for (std::size_t k = 0; k < s.size(); ++k) {
    phasesync::HumanPhaseEstimatorInput<double> in;
    in.hip_angle_rad = angle[k];
    in.has_thigh_angular_velocity = cfg.use_thigh_rate && s.has_rate;
    in.thigh_angular_velocity_radps = s.has_rate ? s.thigh_rate_radps[k] : 0.0;
    in.dt_s = sample_dt(s, k);
    const phasesync::Result r = est.step(in, out);
    tr.phase_cycles.push_back(out.phase_cycles);
    tr.valid.push_back(!phasesync::is_error(r) && out.valid ? 1 : 0);
    tr.mode.push_back(char(out.diagnostics.mode));
    tr.frequency_hz.push_back(out.frequency_hz);
  }
  return tr;
}

// Running sums of one joint's reconstruction error against its target.
struct JointSums {
  std::size_t n = 0;
  double abs = 0, sq = 0, target = 0, target_sq = 0;
  void add(double estimate, double truth) {
    const double e = (estimate - truth) * 180.0 / M_PI, t = truth * 180.0 / M_PI;
    ++n;
    abs += std::fabs(e);
    sq += e * e;
    target += t;
    target_sq += t * t;
  }
  void add(const JointSums& o) {
    n += o.n;
    abs += o.abs;
    sq += o.sq;
    target += o.target;
    target_sq += o.target_sq;
  }
  JointFit fit() const {
    JointFit f;
    f.samples = n;
    f.mae_deg = mean_over(abs, double(n));
    f.rmse_deg = rms_over(sq, double(n));
    const double ss_tot = n ? target_sq - target * target / double(n) : 0.0;
    f.r2 = ss_tot > 0 ? 1.0 - sq / ss_tot : kNoSamples;
    return f;
  }
};

std::vector<double> reconstruct_hip(const GaitSignal& s,
                                    phasesync::JointAngleReconstructor<double>& rec,
                                    std::array<JointSums, 3>& sums) {
  rec.reset();
  std::vector<double> hip;
  for (std::size_t k = 0; k < s.size(); ++k) {
    phasesync::ReconstructorInput<double> in;
    for (int c = 0; c < phasesync::kImuChannels; ++c) in.imu[c] = s.imu.imu[k][std::size_t(c)];
    phasesync::ReconstructorOutput<double> out;
    // While warming up (or on a rejected sample) the output holds the training mean: the
    // estimator sees a flat hip and stays invalid, as on a device.
    const phasesync::Result r = rec.step(in, out);
    hip.push_back(out.hip_rad());
    if (phasesync::is_error(r) || !out.valid) continue;
    for (int j = 0; j < 3; ++j)
      sums[std::size_t(j)].add(out.angles_rad[j], s.imu.angles_rad[k][std::size_t(j)]);
  }
  return hip;
}

PhaseTrace run_time_based(const GaitSignal& s, const RealEvalConfig& cfg) {
  TimeBasedPhase tb(cfg.baseline_event_phase_cycles, cfg.baseline_time_constant_s);
  PhaseTrace tr;
  for (std::size_t k = 0; k < s.size(); ++k) {
    tb.step(s.angle_rad[k], s.time_s[k], sample_dt(s, k));
    tr.phase_cycles.push_back(tb.phase_cycles());
    tr.valid.push_back(tb.valid() ? 1 : 0);
  }
  return tr;
}

// ---------------------------------------------------------------------------------------------
// Scoring

bool scored_sample(const GaitSignal& s, std::size_t k, double skip_s) {
  return s.time_s[k] - s.time_s[0] >= skip_s;
}

double circular_mean_cycles(const std::vector<double>& x) {
  std::complex<double> sum = 0;
  for (double v : x) sum += std::polar(1.0, 2.0 * M_PI * v);
  return std::arg(sum) / (2.0 * M_PI);
}

// Signed errors (cycles) of the valid scored samples for a given offset.
std::vector<double> errors(const GaitSignal& s, const PhaseTrace& tr, double offset,
                           double skip_s) {
  std::vector<double> e;
  for (std::size_t k = 0; k < s.size(); ++k) {
    if (!scored_sample(s, k, skip_s) || !tr.valid[k]) continue;
    e.push_back(
        phasesync::wrap_signed_cycles(tr.phase_cycles[k] - s.truth_phase_cycles[k] - offset));
  }
  return e;
}

void rms_and_mae_pct(const std::vector<double>& e, double& rmse, double& mae) {
  double sq = 0, ab = 0;
  for (double v : e) {
    sq += v * v;
    ab += std::fabs(v);
  }
  rmse = 100.0 * rms_over(sq, double(e.size()));
  mae = mean_over(100.0 * ab, double(e.size()));  // as 100 ab / n was: the same rounding
}

// From which time on (s since the recording's start) the estimate stays valid and within the
// tolerance; -1 if the last sample is not.
double convergence_time(const GaitSignal& s, const PhaseTrace& tr, double offset, double tol) {
  double since = -1;
  for (std::size_t k = 0; k < s.size(); ++k) {
    const bool ok =
        tr.valid[k] && std::fabs(phasesync::wrap_signed_cycles(
                           tr.phase_cycles[k] - s.truth_phase_cycles[k] - offset)) <= tol;
    if (!ok) {
      since = -1;
    } else if (since < 0) {
      since = s.time_s[k] - s.time_s[0];
    }
  }
  return since;
}

PhaseMetrics score_fitted(const GaitSignal& s, const PhaseTrace& tr, const RealEvalConfig& cfg) {
  PhaseMetrics m;
  if (tr.phase_cycles.empty()) {
    m.missing = "no such estimate for this recording";
    return m;
  }
  // The valid share needs no truth: it is what samples.csv marks valid.
  std::size_t valid = 0, valid_all = 0;
  std::vector<double> raw;
  for (std::size_t k = 0; k < s.size(); ++k) {
    valid_all += tr.valid[k] ? 1 : 0;
    if (!scored_sample(s, k, cfg.skip_s)) continue;
    ++m.considered;
    if (!tr.valid[k]) continue;
    ++valid;
    if (s.has_truth) raw.push_back(tr.phase_cycles[k] - s.truth_phase_cycles[k]);
  }
  m.valid_share = share_of(double(valid), double(m.considered));
  m.valid_share_all = share_of(double(valid_all), double(s.size()));
  if (m.considered == 0) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "the recording (%.3g s) ends before --skip-s (%g s): no sample is scored",
                  s.time_s.back() - s.time_s.front(), cfg.skip_s);
    m.missing = buf;
  } else if (!s.has_truth) {
    m.missing = "the recording has no truth phase (no phase_cycles column) to score against";
  } else if (raw.empty()) {
    m.missing = "no valid estimate from --skip-s on";
  }
  if (raw.empty()) return m;
  m.available = true;
  m.scored = raw.size();
  m.fitted_offset_cycles = circular_mean_cycles(raw);
  rms_and_mae_pct(errors(s, tr, m.fitted_offset_cycles, cfg.skip_s), m.rmse_pct, m.mae_pct);
  m.convergence_s = convergence_time(s, tr, m.fitted_offset_cycles, cfg.converged_tolerance_cycles);
  return m;
}

// Heel contacts of the recorded leg: the file's heel_contact rows (at the row's time), or, for a
// recording with a heel-strike truth and no such column, where the truth passes 0.5 (the own
// leg's foot-IMU heel strike, docs/real-data.md), at the interpolated instant.
struct Contact {
  std::size_t k;  // the first sample at or after the contact
  double t;
};
std::vector<Contact> heel_contacts(const GaitSignal& s, double contact_phase) {
  std::vector<Contact> c;
  for (std::size_t k = 0; k < s.size(); ++k) {
    if (s.has_heel_contact) {
      if (s.heel_contact[k]) c.push_back({k, s.time_s[k]});
    } else if (s.has_truth && k > 0) {
      const double a = s.truth_phase_cycles[k - 1], b = s.truth_phase_cycles[k];
      if (a < contact_phase && b >= contact_phase && b - a < 0.5) {
        const double f = (contact_phase - a) / (b - a);
        c.push_back({k, s.time_s[k - 1] + f * (s.time_s[k] - s.time_s[k - 1])});
      }
    }
  }
  return c;
}

// The calibration walk a device can do: the estimate at each of the first contacts (carried back
// from the next sample at the estimate's own rate, as a device timestamping the contact would),
// the offset from them (HeelContactCalibration), and the error only after the walk.
void heel_calibrate(const GaitSignal& s, const PhaseTrace& tr, const RealEvalConfig& cfg,
                    PhaseMetrics& m) {
  if (!s.has_truth || tr.phase_cycles.empty()) return;
  phasesync::HeelContactCalibration<double> cal;
  if (phasesync::is_error(cal.configure(cfg.calibration))) return;
  double end_s = 0;
  for (const Contact& c : heel_contacts(s, cfg.calibration.contact_phase_cycles)) {
    if (cal.done()) break;
    const std::size_t k = c.k;
    double phase = tr.phase_cycles[k];
    if (k > 0 && s.time_s[k] > c.t) {
      const double rate = phasesync::wrap_unit_cycles(tr.phase_cycles[k] - tr.phase_cycles[k - 1]) /
                          (s.time_s[k] - s.time_s[k - 1]);
      phase -= rate * (s.time_s[k] - c.t);
    }
    cal.add_contact(phase, tr.valid[k] && (k == 0 || tr.valid[k - 1]));
    end_s = s.time_s[k] - s.time_s[0];
  }
  if (!cal.done()) return;
  std::vector<double> e;
  for (std::size_t k = 0; k < s.size(); ++k) {
    const double t = s.time_s[k] - s.time_s[0];
    if (t < cfg.skip_s || t <= end_s || !tr.valid[k]) continue;
    e.push_back(phasesync::wrap_signed_cycles(tr.phase_cycles[k] - s.truth_phase_cycles[k] -
                                              cal.offset_cycles()));
  }
  if (e.empty()) return;
  m.heel_calibrated = true;
  m.heel_offset_cycles = cal.offset_cycles();
  m.heel_window_end_s = end_s;
  m.heel_scored = e.size();
  rms_and_mae_pct(e, m.heel_rmse_pct, m.heel_mae_pct);
}

// The leave-one-out offset of recording i: the circular mean of the others' fitted offsets.
void calibrate(const std::vector<GaitSignal>& signals, RealEvalResult& result, int e,
               const RealEvalConfig& cfg) {
  auto& recs = result.recordings;
  for (std::size_t i = 0; i < recs.size(); ++i) {
    PhaseMetrics& m = recs[i].metrics[std::size_t(e)];
    if (!m.available) continue;
    std::vector<double> others;
    for (std::size_t j = 0; j < recs.size(); ++j) {
      if (j != i && recs[j].metrics[std::size_t(e)].available) {
        others.push_back(recs[j].metrics[std::size_t(e)].fitted_offset_cycles);
      }
    }
    if (others.empty()) continue;
    m.calibrated = true;
    m.calibrated_offset_cycles = circular_mean_cycles(others);
    rms_and_mae_pct(
        errors(signals[i], recs[i].traces[std::size_t(e)], m.calibrated_offset_cycles, cfg.skip_s),
        m.calibrated_rmse_pct, m.calibrated_mae_pct);
  }
}

PooledMetrics pool(const std::vector<GaitSignal>& signals, const RealEvalResult& result, int e,
                   const RealEvalConfig& cfg) {
  PooledMetrics p;
  std::vector<double> fitted, calibrated, heel;
  double valid_weighted = 0, considered = 0;
  bool all_calibrated = true, all_heel = true;
  for (std::size_t i = 0; i < result.recordings.size(); ++i) {
    const PhaseMetrics& m = result.recordings[i].metrics[std::size_t(e)];
    const PhaseTrace& tr = result.recordings[i].traces[std::size_t(e)];
    if (!m.available) continue;
    std::size_t n = 0;
    for (std::size_t k = 0; k < signals[i].size(); ++k)
      n += scored_sample(signals[i], k, cfg.skip_s);
    valid_weighted += m.valid_share * double(n);
    considered += double(n);
    const auto ef = errors(signals[i], tr, m.fitted_offset_cycles, cfg.skip_s);
    fitted.insert(fitted.end(), ef.begin(), ef.end());
    if (m.calibrated) {
      const auto ec = errors(signals[i], tr, m.calibrated_offset_cycles, cfg.skip_s);
      calibrated.insert(calibrated.end(), ec.begin(), ec.end());
    } else {
      all_calibrated = false;
    }
    if (m.heel_calibrated) {
      for (std::size_t k = 0; k < signals[i].size(); ++k) {
        const double t = signals[i].time_s[k] - signals[i].time_s[0];
        if (t < cfg.skip_s || t <= m.heel_window_end_s || !tr.valid[k]) continue;
        heel.push_back(phasesync::wrap_signed_cycles(
            tr.phase_cycles[k] - signals[i].truth_phase_cycles[k] - m.heel_offset_cycles));
      }
    } else {
      all_heel = false;
    }
  }
  if (fitted.empty()) return p;
  p.available = true;
  p.scored = fitted.size();
  p.valid_share = valid_weighted / considered;
  rms_and_mae_pct(fitted, p.rmse_pct, p.mae_pct);
  p.calibrated = all_calibrated && !calibrated.empty();
  if (p.calibrated) rms_and_mae_pct(calibrated, p.calibrated_rmse_pct, p.calibrated_mae_pct);
  p.heel_calibrated = all_heel && !heel.empty();
  if (p.heel_calibrated) rms_and_mae_pct(heel, p.heel_rmse_pct, p.heel_mae_pct);
  return p;
}

std::string recording_name(const std::string& path) {
  std::string n = std::filesystem::path(path).stem().string();
  return n.empty() ? path : n;
}

}  // namespace

std::string real_reconstructor_path() {
  return default_data_dir() + "/models/joint_angle_reconstructor_real.safetensors";
}

RealEvalResult evaluate_real(const std::vector<GaitSignal>& signals, const RealEvalConfig& config) {
  RealEvalResult result;
  result.config = config;
  phasesync::JointAngleReconstructor<double> reconstructor;
  const bool chain = !config.reconstructor_path.empty();
  if (chain) {
    std::string error;
    if (!reconstructor.load(config.reconstructor_path, &error)) {
      throw std::runtime_error("real-data evaluation: " + error);
    }
  }
  std::array<JointSums, 3> pooled_sums{};
  for (const GaitSignal& s : signals) {
    RealRecordingResult r;
    r.name = recording_name(s.path);
    r.path = s.path;
    r.samples = s.size();
    r.duration_s = s.time_s.back() - s.time_s.front();
    r.has_truth = s.has_truth;
    r.thigh_angle = s.angle_name == kGaitSignalThigh;
    r.has_rate = s.has_rate;
    r.traces[0] = run_estimator(s, s.angle_rad, config);
    if (chain && s.has_imu) {
      std::array<JointSums, 3> sums{};
      r.chain_hip_rad = reconstruct_hip(s, reconstructor, sums);
      for (int j = 0; j < 3; ++j) {
        r.reconstruction[std::size_t(j)] = sums[std::size_t(j)].fit();
        pooled_sums[std::size_t(j)].add(sums[std::size_t(j)]);
      }
      r.traces[1] = run_estimator(s, r.chain_hip_rad, config);
    }
    r.traces[2] = run_time_based(s, config);
    for (int e = 0; e < kRealEstimates; ++e) {
      r.metrics[std::size_t(e)] = score_fitted(s, r.traces[std::size_t(e)], config);
      heel_calibrate(s, r.traces[std::size_t(e)], config, r.metrics[std::size_t(e)]);
    }
    result.recordings.push_back(std::move(r));
  }
  for (int j = 0; j < 3; ++j)
    result.pooled_reconstruction[std::size_t(j)] = pooled_sums[std::size_t(j)].fit();
  for (int e = 0; e < kRealEstimates; ++e) {
    calibrate(signals, result, e, config);
    result.pooled[std::size_t(e)] = pool(signals, result, e, config);
  }
  return result;
}

// ---------------------------------------------------------------------------------------------
// Outputs

namespace {

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

// A table cell: "—" where nothing was measured (NaN, sample_stats.hpp); the table's notes say why.
std::string cell(double v, int decimals) {
  return std::isfinite(v) ? fixed(v, decimals) : std::string("—");
}

// A JSON number: null where nothing was measured.
nlohmann::json num(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

std::string metric_cells(const PhaseMetrics& m) {
  const std::string heel = m.heel_calibrated ? cell(m.heel_rmse_pct, 2) : std::string("—");
  if (!m.available) return "| — | — | — | — | " + cell(100.0 * m.valid_share, 1) + " | — | — |";
  return "| " + cell(m.rmse_pct, 2) + " | " + cell(m.mae_pct, 2) + " | " +
         (m.calibrated ? cell(m.calibrated_rmse_pct, 2) : std::string("—")) + " | " +
         fixed(m.fitted_offset_cycles, 3) + " | " + cell(100.0 * m.valid_share, 1) + " | " +
         (m.convergence_s >= 0 ? fixed(m.convergence_s, 1) : std::string("never")) + " | " + heel +
         " |";
}

nlohmann::json metrics_json(const PhaseMetrics& m) {
  nlohmann::json j;
  j["available"] = m.available;
  j["valid_share"] = num(m.valid_share);
  j["valid_share_all_samples"] = num(m.valid_share_all);
  j["scored_samples"] = m.scored;
  if (!m.available) {
    // Every figure of an available estimate, null, and why (sample_stats.hpp).
    for (const char* key :
         {"fitted_offset_cycles", "phase_rmse_pct", "phase_mae_pct", "convergence_s"}) {
      j[key] = nullptr;
    }
    j["missing"] = m.missing;
    return j;
  }
  j["fitted_offset_cycles"] = m.fitted_offset_cycles;
  j["phase_rmse_pct"] = num(m.rmse_pct);
  j["phase_mae_pct"] = num(m.mae_pct);
  j["convergence_s"] = m.convergence_s >= 0 ? nlohmann::json(m.convergence_s) : nlohmann::json();
  if (m.calibrated) {
    j["calibrated_offset_cycles"] = m.calibrated_offset_cycles;
    j["calibrated_phase_rmse_pct"] = num(m.calibrated_rmse_pct);
    j["calibrated_phase_mae_pct"] = num(m.calibrated_mae_pct);
  }
  if (m.heel_calibrated) {
    j["heel_calibration"] = {{"offset_cycles", m.heel_offset_cycles},
                             {"window_end_s", m.heel_window_end_s},
                             {"scored_samples", m.heel_scored},
                             {"phase_rmse_pct", num(m.heel_rmse_pct)},
                             {"phase_mae_pct", num(m.heel_mae_pct)}};
  }
  return j;
}

constexpr const char* kJointNames[3] = {"hip", "knee", "ankle"};

// Per joint, and "overall" pooling the three joints' errors (R² pooled about each joint's mean,
// as Table I's overall is read; docs/results.md).
nlohmann::json reconstruction_json(const std::array<JointFit, 3>& fits) {
  nlohmann::json j;
  double n = 0, abs = 0, sq = 0, ss_tot = 0;
  for (int k = 0; k < 3; ++k) {
    const JointFit& f = fits[std::size_t(k)];
    j[kJointNames[k]] = {{"samples", f.samples},
                         {"mae_deg", num(f.mae_deg)},
                         {"rmse_deg", num(f.rmse_deg)},
                         {"r2", num(f.r2)}};
    if (f.samples == 0) continue;
    n += double(f.samples);
    abs += f.mae_deg * double(f.samples);
    sq += f.rmse_deg * f.rmse_deg * double(f.samples);
    if (std::isfinite(f.r2) && f.r2 < 1.0)
      ss_tot += f.rmse_deg * f.rmse_deg * double(f.samples) / (1.0 - f.r2);
  }
  if (n > 0) {
    j["overall"] = {{"mae_deg", abs / n},
                    {"rmse_deg", std::sqrt(sq / n)},
                    {"r2_pooled", ss_tot > 0 ? num(1.0 - sq / ss_tot) : nlohmann::json()}};
  }
  return j;
}

nlohmann::json summary_json(const RealEvalResult& r) {
  nlohmann::json j;
  j["evaluation"] = "real-data human phase (issue 13, docs/real-data.md)";
  j["skip_s"] = r.config.skip_s;
  j["use_thigh_rate"] = r.config.use_thigh_rate;
  j["converged_tolerance_cycles"] = r.config.converged_tolerance_cycles;
  j["reconstructor"] = r.config.reconstructor_path;
  j["offsets"] =
      "fitted: circular mean of estimate - truth on the recording itself; calibrated: "
      "leave-one-out circular mean of the other recordings' fitted offsets";
  for (const RealRecordingResult& rec : r.recordings) {
    nlohmann::json jr;
    jr["path"] = rec.path;
    jr["samples"] = rec.samples;
    jr["duration_s"] = rec.duration_s;
    jr["has_truth"] = rec.has_truth;
    for (int e = 0; e < kRealEstimates; ++e) {
      if (!rec.traces[std::size_t(e)].phase_cycles.empty()) {
        jr[estimate_key(e)] = metrics_json(rec.metrics[std::size_t(e)]);
      }
    }
    if (!rec.chain_hip_rad.empty()) jr["reconstruction"] = reconstruction_json(rec.reconstruction);
    j["recordings"][rec.name] = jr;
  }
  for (int e = 0; e < kRealEstimates; ++e) {
    const PooledMetrics& p = r.pooled[std::size_t(e)];
    if (!p.available) continue;
    nlohmann::json jp;
    jp["scored_samples"] = p.scored;
    jp["valid_share"] = num(p.valid_share);
    jp["phase_rmse_pct"] = num(p.rmse_pct);
    jp["phase_mae_pct"] = num(p.mae_pct);
    if (p.calibrated) {
      jp["calibrated_phase_rmse_pct"] = num(p.calibrated_rmse_pct);
      jp["calibrated_phase_mae_pct"] = num(p.calibrated_mae_pct);
    }
    if (p.heel_calibrated) {
      jp["heel_calibrated_phase_rmse_pct"] = num(p.heel_rmse_pct);
      jp["heel_calibrated_phase_mae_pct"] = num(p.heel_mae_pct);
    }
    j["pooled"][estimate_key(e)] = jp;
  }
  if (r.pooled_reconstruction[0].samples > 0) {
    j["pooled"]["reconstruction"] = reconstruction_json(r.pooled_reconstruction);
  }
  return j;
}

void write_samples_csv(const RealEvalResult& r, const std::vector<GaitSignal>& signals,
                       const std::string& path) {
  std::ofstream f(path);
  f << "recording,time_s,truth_phase_cycles,recorded_phase_cycles,recorded_valid,"
       "chain_phase_cycles,chain_valid,time_based_phase_cycles,time_based_valid,hip_rad,"
       "chain_hip_rad,recorded_mode,recorded_frequency_hz\n";
  for (std::size_t i = 0; i < r.recordings.size(); ++i) {
    const RealRecordingResult& rec = r.recordings[i];
    const GaitSignal& s = signals[i];
    const bool chain = !rec.traces[1].phase_cycles.empty();
    for (std::size_t k = 0; k < s.size(); ++k) {
      f << rec.name << ',' << fixed(s.time_s[k], 4) << ','
        << (s.has_truth ? fixed(s.truth_phase_cycles[k], 5) : std::string()) << ','
        << fixed(rec.traces[0].phase_cycles[k], 5) << ',' << int(rec.traces[0].valid[k]) << ','
        << (chain ? fixed(rec.traces[1].phase_cycles[k], 5) : std::string()) << ','
        << (chain ? std::to_string(int(rec.traces[1].valid[k])) : std::string()) << ','
        << fixed(rec.traces[2].phase_cycles[k], 5) << ',' << int(rec.traces[2].valid[k]) << ','
        << fixed(s.angle_rad[k], 5) << ','
        << (chain ? fixed(rec.chain_hip_rad[k], 5) : std::string()) << ','
        << int(rec.traces[0].mode[k]) << ',' << fixed(rec.traces[0].frequency_hz[k], 4) << '\n';
    }
  }
  if (!f) throw std::runtime_error(path + ": write failed");
}

// Top: 10 s of true and estimated phase (estimates shifted by their fitted offset); bottom: the
// error over the whole recording, the unscored first skip_s shaded.
void write_svg(const RealRecordingResult& rec, const GaitSignal& s, const RealEvalConfig& cfg,
               const std::string& path) {
  // The legend sits below the bottom axes' "time (s)" label (at its top + height + 34).
  svg::Document doc(900, 650);
  const double t0 = s.time_s.front(), t1 = s.time_s.back();
  const double w0 = std::min(t0 + 30.0, std::max(t0, t1 - 10.0)), w1 = std::min(t1, w0 + 10.0);
  svg::Axes top{70, 40, 790, 230, w0 - t0, w1 - t0, 0.0, 1.0};
  top.draw(doc, "time (s)", "phase (cycles)", rec.name + ": true and estimated phase");
  svg::Axes bottom{70, 350, 790, 220, 0.0, t1 - t0, -15.0, 15.0};
  doc.rect(bottom.px(0.0), bottom.top, bottom.px(cfg.skip_s) - bottom.px(0.0), bottom.height,
           svg::kLightGrey, 0.6);
  bottom.draw(doc, "time (s)", "error (% of a cycle)",
              "estimate - truth - fitted offset (first " + fixed(cfg.skip_s, 0) + " s not scored)");
  const auto nan = std::nan("");
  auto series = [&](const std::vector<double>& phase, const std::vector<char>& valid, double offset,
                    bool window, bool error) {
    std::vector<double> xs, ys;
    double prev = nan;
    for (std::size_t k = 0; k < s.size(); ++k) {
      const double t = s.time_s[k] - t0;
      if (window && (s.time_s[k] < w0 || s.time_s[k] > w1)) continue;
      double y = nan;
      if (error && s.has_truth && valid[k]) {
        y = 100.0 * phasesync::wrap_signed_cycles(phase[k] - s.truth_phase_cycles[k] - offset);
      } else if (!error && (valid.empty() || valid[k])) {
        y = phasesync::wrap_unit_cycles(phase[k] - offset);
      }
      // Break the sawtooth at its wrap so the line does not cross the plot.
      if (!error && std::isfinite(prev) && std::isfinite(y) && std::fabs(y - prev) > 0.5) {
        xs.push_back(t);
        ys.push_back(nan);
      }
      xs.push_back(t);
      ys.push_back(y);
      prev = y;
    }
    return std::make_pair(xs, ys);
  };
  if (s.has_truth) {
    auto [x, y] = series(s.truth_phase_cycles, {}, 0.0, true, false);
    top.line(doc, x, y, svg::kBlack, 2.0);
  }
  for (int e = 0; e < kRealEstimates; ++e) {
    const PhaseTrace& tr = rec.traces[std::size_t(e)];
    if (tr.phase_cycles.empty()) continue;
    const double off = rec.metrics[std::size_t(e)].fitted_offset_cycles;
    auto [x, y] = series(tr.phase_cycles, tr.valid, off, true, false);
    top.line(doc, x, y, svg::palette(e), 1.5, e == 2 ? "4,3" : "");
    if (!s.has_truth) continue;
    auto [xe, ye] = series(tr.phase_cycles, tr.valid, off, false, true);
    bottom.line(doc, xe, ye, svg::palette(e), 1.0, e == 2 ? "4,3" : "");
  }
  double ly = 632;
  doc.text(70, ly, "truth (heel strikes, foot IMU)", 12, "start", 0, false, svg::kBlack);
  for (int e = 0; e < kRealEstimates; ++e) {
    if (rec.traces[std::size_t(e)].phase_cycles.empty()) continue;
    doc.text(300 + 200 * e, ly, real_estimate_label(rec, RealEstimate(e)), 12, "start", 0, false,
             svg::palette(e));
  }
  doc.save(path);
}

}  // namespace

std::string real_eval_table(const RealEvalResult& r) {
  std::ostringstream t;
  t << "## Human phase on real recordings (" << r.recordings.size() << " recording"
    << (r.recordings.size() == 1 ? "" : "s") << "; after the first " << fixed(r.config.skip_s, 0)
    << " s; thigh rate " << thigh_rate_text(r) << ")\n\n"
    << "RMSE and MAE in % of a cycle against the heel-strike truth with the offset fitted per "
       "recording; calibrated = leave-one-out offset from the other recordings; convergence in s "
       "(valid and within "
    << fixed(100.0 * r.config.converged_tolerance_cycles, 0) << " % from then on)"
    << "; heel-calibrated = offset from the heel contacts of the first "
    << r.config.calibration.strides
    << " valid strides (the calibration walk), scored after them.\n\n"
    << "| recording | estimate | RMSE % | MAE % | calibrated RMSE % | offset cycles | valid % | "
       "convergence s | heel-calibrated RMSE % |\n|---|---|---|---|---|---|---|---|---|\n";
  std::vector<std::string> notes;
  for (const RealRecordingResult& rec : r.recordings) {
    for (int e = 0; e < kRealEstimates; ++e) {
      if (rec.traces[std::size_t(e)].phase_cycles.empty()) continue;
      const PhaseMetrics& m = rec.metrics[std::size_t(e)];
      t << "| " << rec.name << " | " << real_estimate_label(rec, RealEstimate(e)) << " "
        << metric_cells(m) << "\n";
      if (!m.available) {
        notes.push_back(rec.name + ", " + real_estimate_label(rec, RealEstimate(e)) + ": " +
                        m.missing + " (valid in " + cell(100.0 * m.valid_share_all, 1) +
                        " % of all its samples)");
      }
    }
  }
  if (!notes.empty()) {
    t << "\n— where nothing was measured:\n";
    for (const std::string& n : notes) t << "- " << n << "\n";
  }
  for (int e = 0; e < kRealEstimates; ++e) {
    const PooledMetrics& p = r.pooled[std::size_t(e)];
    if (!p.available) continue;
    t << "| **pooled** | " << real_estimate_name(RealEstimate(e)) << " | **" << cell(p.rmse_pct, 2)
      << "** | " << cell(p.mae_pct, 2) << " | "
      << (p.calibrated ? cell(p.calibrated_rmse_pct, 2) : std::string("—")) << " | | "
      << cell(100.0 * p.valid_share, 1) << " | | "
      << (p.heel_calibrated ? cell(p.heel_rmse_pct, 2) : std::string("—")) << " |\n";
  }
  const auto& rec = r.pooled_reconstruction;
  if (rec[0].samples > 0) {
    t << "\nReconstruction of the chain against the recordings' angle targets (IMU-derived on "
         "the TUM walks), all chain recordings pooled, "
      << rec[0].samples << " samples:\n\n| joint | MAE ° | RMSE ° | R² |\n|---|---|---|---|\n";
    for (int k = 0; k < 3; ++k) {
      t << "| " << kJointNames[k] << " | " << cell(rec[std::size_t(k)].mae_deg, 2) << " | "
        << cell(rec[std::size_t(k)].rmse_deg, 2) << " | " << cell(rec[std::size_t(k)].r2, 3)
        << " |\n";
    }
  }
  return t.str();
}

void write_real_eval(const RealEvalResult& result, const std::vector<GaitSignal>& signals,
                     const std::string& out_dir, bool overwrite) {
  namespace fs = std::filesystem;
  StagedOutput staged(out_dir, overwrite);
  const fs::path tmp = staged.path();
  {
    std::ofstream f(tmp / "summary.json");
    f << summary_json(result).dump(2) << "\n";
    if (!f) throw std::runtime_error((tmp / "summary.json").string() + ": write failed");
  }
  {
    std::ofstream f(tmp / "table.md");
    f << real_eval_table(result);
    if (!f) throw std::runtime_error((tmp / "table.md").string() + ": write failed");
  }
  write_samples_csv(result, signals, (tmp / "samples.csv").string());
  for (std::size_t i = 0; i < result.recordings.size(); ++i) {
    write_svg(result.recordings[i], signals[i], result.config,
              (tmp / (result.recordings[i].name + ".svg")).string());
  }
  staged.commit("phasesync-real-eval");
}

}  // namespace phasesync_sim
