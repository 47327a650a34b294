#include "phasesync_sim/human/real_human.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <filesystem>
#include <stdexcept>

#include "phasesync/circular_phase.hpp"
#include "phasesync_sim/human/real_eval.hpp"

namespace phasesync_sim {

namespace {

GaitSignal load_recording(const std::string& path) {
  GaitSignal s;
  std::string error;
  if (!load_gait_signal(path, s, &error)) throw std::runtime_error("--real-human: " + error);
  if (!s.has_imu || !s.has_truth) {
    throw std::runtime_error("--real-human: " + path +
                             ": not a recording CSV with IMU channels and phase_cycles truth "
                             "(docs/imu-corpus.md)");
  }
  return s;
}

double circular_mean_cycles(const std::vector<double>& x) {
  std::complex<double> sum = 0;
  for (double v : x) sum += std::polar(1.0, 2.0 * M_PI * v);
  return std::arg(sum) / (2.0 * M_PI);
}

double median(std::vector<double> v) {
  if (v.empty()) return 1.0;
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// The replay of signal i from the evaluation's chain trace, with the offset removed.
RealHumanReplay make_replay(const GaitSignal& s, const RealRecordingResult& r, double offset,
                            bool calibrated, double nominal_hz) {
  RealHumanReplay p;
  p.path = s.path;
  p.name = r.name;
  p.offset_cycles = offset;
  p.offset_calibrated = calibrated;
  p.nominal_frequency_hz = nominal_hz;
  const PhaseTrace& tr = r.traces[std::size_t(RealEstimate::Chain)];
  phasesync::PhaseUnwrapper<double> unwrap;
  std::vector<double> strides;
  double last_turn_s = -1;
  for (std::size_t k = 0; k < s.size(); ++k) {
    p.time_s.push_back(s.time_s[k] - s.time_s[0]);
    const double u = unwrap.update(s.truth_phase_cycles[k]);
    if (k > 0 && std::floor(u) != std::floor(p.truth_unwrapped_cycles.back())) {
      if (last_turn_s >= 0) strides.push_back(p.time_s.back() - last_turn_s);
      last_turn_s = p.time_s.back();
    }
    p.truth_unwrapped_cycles.push_back(u);
    p.estimate_phase_cycles.push_back(phasesync::wrap_unit_cycles(tr.phase_cycles[k] - offset));
    p.estimate_valid.push_back(tr.valid[k]);
    p.estimate_frequency_hz.push_back(tr.frequency_hz[k]);
    p.reconstructed_hip_rad.push_back(r.chain_hip_rad[k]);
    p.recorded_hip_rad.push_back(s.angle_rad[k]);
  }
  p.median_stride_s = median(strides);
  return p;
}

// Index of the last sample at or before tau (tau inside the recording).
std::size_t sample_at_or_before(const RealHumanReplay& p, double tau_s) {
  const auto it = std::upper_bound(p.time_s.begin(), p.time_s.end(), tau_s);
  return it == p.time_s.begin() ? 0 : std::size_t(it - p.time_s.begin()) - 1;
}

}  // namespace

double RealHumanReplay::truth_at(double tau_s) const {
  const std::size_t k = sample_at_or_before(*this, tau_s);
  if (k + 1 >= time_s.size()) return truth_unwrapped_cycles.back();
  const double a = (tau_s - time_s[k]) / (time_s[k + 1] - time_s[k]);
  return truth_unwrapped_cycles[k] +
         a * (truth_unwrapped_cycles[k + 1] - truth_unwrapped_cycles[k]);
}

double RealHumanReplay::mean_cadence(double t0_s, double t1_s) const {
  return (truth_at(t1_s) - truth_at(t0_s)) / ((t1_s - t0_s) * nominal_frequency_hz);
}

std::vector<std::string> sibling_recordings(const std::string& path) {
  std::vector<std::string> out;
  std::filesystem::path dir = std::filesystem::path(path).parent_path();
  if (dir.empty()) dir = ".";
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    if (e.is_regular_file() && e.path().extension() == ".csv") out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::shared_ptr<const RealHumanReplay>> load_real_human_replays(
    const std::vector<std::string>& paths, const std::vector<std::string>& calibration,
    const std::string& reconstructor_path, std::optional<double> offset_cycles) {
  std::vector<GaitSignal> signals;
  for (const std::string& p : paths) signals.push_back(load_recording(p));
  const auto same_file = [](const std::string& a, const std::string& b) {
    std::error_code ec;
    return std::filesystem::equivalent(a, b, ec);
  };
  if (!offset_cycles) {
    for (const std::string& c : calibration) {
      const bool replayed = std::any_of(paths.begin(), paths.end(),
                                        [&](const std::string& p) { return same_file(p, c); });
      if (!replayed) signals.push_back(load_recording(c));
    }
  }
  RealEvalConfig cfg;
  cfg.reconstructor_path = reconstructor_path;
  const RealEvalResult eval = evaluate_real(signals, cfg);
  std::vector<std::shared_ptr<const RealHumanReplay>> out;
  for (std::size_t i = 0; i < paths.size(); ++i) {
    double offset = offset_cycles.value_or(0.0);
    if (!offset_cycles) {
      std::vector<double> others;
      for (std::size_t j = 0; j < signals.size(); ++j) {
        const PhaseMetrics& m = eval.recordings[j].metrics[std::size_t(RealEstimate::Chain)];
        if (j != i && m.available) others.push_back(m.fitted_offset_cycles);
      }
      if (others.empty()) {
        throw std::runtime_error("--real-human: " + paths[i] +
                                 ": no other recording to calibrate the phase offset on (give "
                                 "--real-human-offset)");
      }
      offset = circular_mean_cycles(others);
    }
    out.push_back(std::make_shared<const RealHumanReplay>(
        make_replay(signals[i], eval.recordings[i], offset, !offset_cycles,
                    cfg.estimator.nominal_frequency_hz)));
  }
  return out;
}

HumanPhaseEstimate real_human_estimate(const RealHumanConfig& c, double t_s) {
  const RealHumanReplay& p = *c.replay;
  const double tau = c.start_s + t_s;
  if (!(tau >= 0) || tau > p.duration_s()) {
    throw std::out_of_range("--real-human: " + p.path + ": the rollout runs past the recording (" +
                            std::to_string(tau) + " s of " + std::to_string(p.duration_s()) +
                            " s)");
  }
  const std::size_t k = sample_at_or_before(p, tau);
  HumanPhaseEstimate e;
  e.valid = p.estimate_valid[k] != 0;
  const double f = p.estimate_frequency_hz[k];
  e.cadence_scale = f / p.nominal_frequency_hz;
  // Carried from the last IMU sample to the control instant at the estimated cadence (at most one
  // IMU period), as the sensed human does.
  e.phase_cycles =
      phasesync::wrap_unit_cycles(p.estimate_phase_cycles[k] + f * (tau - p.time_s[k]));
  e.true_phase_unwrapped = p.truth_at(tau);
  e.reconstructed_hip_rad = p.reconstructed_hip_rad[k];
  e.true_hip_rad = p.recorded_hip_rad[k];
  return e;
}

}  // namespace phasesync_sim
