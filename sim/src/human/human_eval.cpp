#include "phasesync_sim/human/human_eval.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "phasesync/circular_phase.hpp"
#include "phasesync/exoskeleton_model.hpp"
#include "phasesync/human_phase_estimator.hpp"
#include "phasesync/joint_angle_reconstructor.hpp"
#include "phasesync_sim/common/sample_stats.hpp"
#include "phasesync_sim/human/time_based_phase.hpp"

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
    m_.rmse_pct = 100.0 * rmse_cycles(all_);
    m_.steady_rmse_pct = 100.0 * rmse_cycles(steady_);
    m_.valid_pct = share_of(100.0 * double(valid_), double(walking_));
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

}  // namespace

HumanEvalProfile make_human_eval_profile(const HumanEvalOptions& o) {
  if (o.cadences.empty() || !(o.segment_s > 0) || !(o.standstill_s >= 0) || !(o.go_s > 0) ||
      !(o.cadence_ramp_s > 0) || !(o.standstill_ramp_s > 0)) {
    throw std::invalid_argument("human eval: empty profile or non-positive durations");
  }
  if (!o.variants.empty() && o.variants.size() != o.cadences.size()) {
    throw std::invalid_argument("human eval: give one variant per cadence segment");
  }
  const auto variant_of = [&o](std::size_t i) {
    return o.variants.empty() ? o.variant : o.variants[i];
  };
  HumanEvalProfile p;
  p.script.ramp_s = o.cadence_ramp_s;
  p.script.standstill_ramp_s = o.standstill_ramp_s;
  for (std::size_t i = 0; i < o.cadences.size(); ++i) {
    const double at = double(i) * o.segment_s;
    p.script.segments.push_back(GaitSegment{at, o.cadences[i], variant_of(i)});
    std::string name = i == 0 ? "start" : event_name(o.cadences[i - 1], o.cadences[i]);
    if (i > 0 && name.empty() && variant_of(i) != variant_of(i - 1)) {
      name = "to variant " + std::to_string(variant_of(i));
    }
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

namespace {

// The scripted walk of `o`, checked against the human's bank and with the IMU options.
HumanEvalProfile checked_profile(const HumanEvalOptions& o, const KinematicHuman& human) {
  HumanEvalProfile profile = make_human_eval_profile(o);
  if (const phasesync::Validation v = profile.script.validate(human.num_variants()); !v) {
    throw std::invalid_argument(std::string("human eval: ") + v.message);
  }
  if (const phasesync::Validation v = o.imu.validate(); !v) {
    throw std::invalid_argument(std::string("human eval: ") + v.message);
  }
  return profile;
}

// Per reconstructed joint, the RMSE and MAE in degrees from the sums of squared and absolute
// errors over recon_n valid samples (NaN without any).
std::vector<JointErrorMetrics> reconstruction_errors(
    const std::array<double, phasesync::kReconstructedJoints>& sq,
    const std::array<double, phasesync::kReconstructedJoints>& ab, long recon_n) {
  std::vector<JointErrorMetrics> out;
  for (int j = 0; j < phasesync::kReconstructedJoints; ++j) {
    JointErrorMetrics m;
    m.joint = kJointNames[j];
    m.rmse_deg =
        recon_n ? phasesync::rad_to_deg(std::sqrt(sq[std::size_t(j)] / double(recon_n))) : kNaN;
    m.mae_deg = recon_n ? phasesync::rad_to_deg(ab[std::size_t(j)] / double(recon_n)) : kNaN;
    out.push_back(m);
  }
  return out;
}

}  // namespace

std::uint64_t human_eval_repeat_seed(std::uint64_t seed, int repeat) {
  return seed * 0x9E3779B97F4A7C15ull + std::uint64_t(repeat) * 0xD1B54A32D192ED03ull + 7;
}

HumanEvalRepeat run_human_eval_repeat(const HumanEvalOptions& o, const HumanSensingModels& models,
                                      const phasesync::MotionBankView<double>& bank, int repeat) {
  if (!models.human || !models.reconstructor) {
    throw std::invalid_argument("human eval: models not loaded");
  }
  const KinematicHuman& human = *models.human;
  const HumanEvalProfile profile = checked_profile(o, human);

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
    ser.estimator_mode.push_back(est_valid ? (unsigned char)eout.diagnostics.mode : 0);
    ser.estimator_frequency_hz.push_back(eout.frequency_hz);
    ser.true_frequency_hz.push_back(profile.script.at(t).cadence_scale *
                                    bank.nominal_cycle_frequency_hz());
  }
  rep.estimator = est_score.finish();
  rep.time_based = tb_score.finish();
  rep.reconstruction = reconstruction_errors(sq, ab, recon_n);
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

}  // namespace phasesync_sim
