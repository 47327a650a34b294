#include "phasesync_sim/human/human_sensing.hpp"

#include <cmath>
#include <stdexcept>

#include "phasesync/circular_phase.hpp"
#include "phasesync/exoskeleton_model.hpp"
#include "phasesync_sim/common/paper_bank.hpp"
#include "phasesync_sim/faults/fault_injector.hpp"

namespace phasesync_sim {

namespace {
// Column of the thigh IMU's sagittal (y, left-pointing) gyro axis in the recording layout.
constexpr int kThighGyroY = 4;
}  // namespace

std::string default_reconstructor_path() {
  return default_data_dir() + "/models/joint_angle_reconstructor.safetensors";
}

HumanSensingModels load_human_sensing_models(const phasesync::MotionBankView<double>& bank,
                                             const std::string& reconstructor_path) {
  HumanSensingModels m;
  auto rec = std::make_shared<phasesync::JointAngleReconstructor<double>>();
  std::string error;
  if (!rec->load(reconstructor_path, &error)) {
    throw std::runtime_error("human sensing: " + error);
  }
  m.reconstructor = std::move(rec);
  m.human = std::make_shared<KinematicHuman>(bank);
  m.reconstructor_path = reconstructor_path;
  return m;
}

SensedHuman::SensedHuman(const HumanSensingConfig& config, int variant, double phase_at_zero_cycles,
                         double cadence_before, double cadence_after, double step_time_s,
                         double duration_s, std::uint64_t seed)
    : config_(config) {
  if (!config_.models.human || !config_.models.reconstructor) {
    throw std::invalid_argument("human sensing: models not loaded");
  }
  if (!(config_.preroll_s >= 0) || !(duration_s > 0) || !(cadence_before > 0) ||
      !(cadence_after > 0)) {
    throw std::invalid_argument("human sensing: bad preroll, duration or cadence");
  }
  const KinematicHuman& human = *config_.models.human;
  nominal_frequency_hz_ = human.nominal_frequency_hz();
  const double walk_duration_s = config_.preroll_s + duration_s;

  GaitScript script = GaitScript::constant(walk_duration_s, cadence_before, variant);
  script.ramp_s = config_.cadence_ramp_s;
  const double step_walk_s = config_.preroll_s + step_time_s;
  if (cadence_after != cadence_before && step_walk_s < walk_duration_s) {
    script.segments.push_back(GaitSegment{step_walk_s, cadence_after, variant});
  }
  if (const phasesync::Validation v = script.validate(human.num_variants()); !v) {
    throw std::invalid_argument(std::string("human sensing: ") + v.message);
  }
  // Phase at walk time 0 such that the phase at walk time preroll (rollout t = 0) is
  // phase_at_zero_cycles: the preroll is walked at cadence_before.
  const double phase0 =
      phase_at_zero_cycles - config_.preroll_s * cadence_before * nominal_frequency_hz_;
  walk_ = std::make_unique<HumanWalk>(human, script, phase0, config_.imu.kinematic_step_s);
  // HumanWalk starts its integration a margin before walk time 0; the phase is linear in the
  // initial value, so one correction puts rollout t = 0 exactly at phase_at_zero_cycles.
  const double miss = walk_->phase_cycles(config_.preroll_s) - phase_at_zero_cycles;
  if (std::fabs(miss) > 1e-12) {
    walk_ = std::make_unique<HumanWalk>(human, script, phase0 - miss, config_.imu.kinematic_step_s);
  }

  Rng rng(seed);
  const ImuRealization realization = draw_imu_realization(config_.imu, human.model(), rng);
  Rng noise_rng(seed ^ 0x9e3779b97f4a7c15ULL);
  recording_ = simulate_imu_recording(*walk_, walk_duration_s, config_.imu, realization, noise_rng);

  reconstructor_ = *config_.models.reconstructor;
  reconstructor_.reset();
  if (phasesync::is_error(estimator_.configure(config_.estimator))) {
    throw std::invalid_argument(std::string("human sensing: ") +
                                config_.estimator.validate().message);
  }
  // Thigh pitch = torso pitch + sign * hip angle (exoskeleton_model.hpp), so d(hip)/dt is
  // sign * (thigh pitch rate) for sign = +-1.
  gyro_sign_ = double(phasesync::joint_axis_sign(phasesync::index(phasesync::Joint::LeftHip)));
}

HumanPhaseEstimate SensedHuman::update(double t_s) {
  const double walk_t = t_s + config_.preroll_s;
  while (next_ < recording_.size() && recording_.time_s[next_] <= walk_t) {
    const std::size_t k = next_++;
    std::array<double, phasesync::kImuChannels> sample = recording_.imu[k];
    if (faults_ && !faults_->imu_sample(recording_.time_s[k] - config_.preroll_s, sample)) continue;
    phasesync::ReconstructorInput<double> rin;
    for (int c = 0; c < phasesync::kImuChannels; ++c) rin.imu[c] = sample[std::size_t(c)];
    phasesync::ReconstructorOutput<double> rout;
    if (phasesync::is_error(reconstructor_.step(rin, rout)) || !rout.valid) continue;
    phasesync::HumanPhaseEstimatorInput<double> ein;
    ein.hip_angle_rad = rout.hip_rad();
    ein.has_thigh_angular_velocity = config_.use_thigh_gyro;
    ein.thigh_angular_velocity_radps = gyro_sign_ * sample[kThighGyroY];
    ein.dt_s =
        fed_any_ ? recording_.time_s[k] - last_sample_time_s_ : 1.0 / config_.imu.sample_rate_hz;
    if (!(ein.dt_s > 0)) continue;
    phasesync::HumanPhaseEstimatorOutput<double> eout;
    if (phasesync::is_error(estimator_.step(ein, eout))) continue;
    last_ = eout;
    last_sample_time_s_ = recording_.time_s[k];
    fed_any_ = true;
    last_hip_rad_ = rout.hip_rad();
    last_true_hip_rad_ = recording_.angles_rad[k][0];
  }
  HumanPhaseEstimate e;
  e.valid = fed_any_ && last_.valid;
  e.cadence_scale = last_.cadence_scale;
  // The estimate refers to the last sample's time; carry it to the control instant at the
  // estimated cadence (at most one IMU period, about 51 ms, plus jitter).
  const double ahead_s = fed_any_ ? std::max(0.0, walk_t - last_sample_time_s_) : 0.0;
  e.phase_cycles = phasesync::wrap_unit_cycles(
      last_.phase_cycles + last_.cadence_scale * nominal_frequency_hz_ * ahead_s);
  e.true_phase_unwrapped = walk_->phase_cycles(walk_t);
  e.reconstructed_hip_rad = last_hip_rad_;
  e.true_hip_rad = last_true_hip_rad_;
  return e;
}

}  // namespace phasesync_sim
