// The sensed human of the end-to-end run (docs/human-phase.md): instead of handing the
// synchronizer the true human clock, the rollout walks a kinematic human, straps the two IMUs of
// Section IV to its left thigh and shank (imu_model.hpp), reconstructs the hip, knee and ankle
// angles from their 18 channels with the causal CNN-Transformer (joint_angle_reconstructor.hpp),
// and estimates phi_h, the cadence and a validity flag from the reconstructed hip angle and the
// thigh gyro (human_phase_estimator.hpp). That estimate is what HCA anchors to:
//
//   kinematic human -> IMU model (19.75 Hz, noise, bias, drift, jitter) -> reconstruction
//   -> human-phase estimator -> phi_h extrapolated to the 60 Hz control instant -> HCA.
//
// Timeline. The human walks continuously from `preroll_s` before the rollout's t = 0 (the wearer
// was already walking when the exoskeleton started, so the estimator has converged by the
// onset). Its phase is chosen so that from the onset on it equals the rollout's own human clock:
// the consistency test's common shift and the reacquisition test's human offset are then
// displacements of the delivered cursor and the robot relative to a human who never jumps, which
// is what they model. Before the onset the rule under test is not running (FC warm-up), so the
// estimate is not used there. docs/human-phase.md ("End to end") has the numbers.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "phasesync/human_phase_estimator.hpp"
#include "phasesync/imu_recording.hpp"
#include "phasesync/joint_angle_reconstructor.hpp"
#include "phasesync_sim/human/imu_model.hpp"

namespace phasesync_sim {

class FaultInjector;

// Shared, read-only parts of the chain: built once per evaluation, used by every rollout.
struct HumanSensingModels {
  std::shared_ptr<const KinematicHuman> human;
  std::shared_ptr<const phasesync::JointAngleReconstructor<double>> reconstructor;
  std::string reconstructor_path;
};

// Loads the reconstructor weights (throws std::runtime_error with the loader's message) and
// builds the kinematic human of `bank`.
HumanSensingModels load_human_sensing_models(const phasesync::MotionBankView<double>& bank,
                                             const std::string& reconstructor_path);

// The shipped reconstructor: models/joint_angle_reconstructor.safetensors under
// default_data_dir() (data/ of the source tree, or PHASESYNC_DATA_DIR).
std::string default_reconstructor_path();

struct HumanSensingConfig {
  bool enabled = false;
  HumanSensingModels models;
  ImuModelConfig imu{};
  phasesync::HumanPhaseEstimatorConfig<double> estimator{};
  // Walking before t = 0: 12 s is about 12 nominal cycles, enough for the estimator's 3-cycle
  // convergence and its 10 s portrait calibration (human_phase_estimator.hpp).
  double preroll_s = 12.0;
  // Feed the thigh gyro's sagittal channel to the estimator's phase portrait.
  bool use_thigh_gyro = true;
  // Ramp of the kinematic human's cadence changes (GaitScript::ramp_s). The rollout's clock
  // steps instantly; a person needs about a stride (docs/human-phase.md).
  double cadence_ramp_s = 1.0;
};

// What the chain gives at one control instant.
struct HumanPhaseEstimate {
  double phase_cycles = 0;  // phi_h estimate extrapolated to the instant, [0, 1)
  double cadence_scale = 1;
  bool valid = false;
  double true_phase_unwrapped = 0;  // the kinematic human's own phase (the truth)
  double reconstructed_hip_rad = 0;
  double true_hip_rad = 0;
};

class SensedHuman {
 public:
  // A walk at `variant` whose cadence is cadence_before until step_time_s (rollout time) and
  // cadence_after from then on, with phase `phase_at_zero_cycles` at rollout time 0 (unwrapped).
  // `duration_s` is the rollout's length; `seed` draws the IMU placement and noise.
  SensedHuman(const HumanSensingConfig& config, int variant, double phase_at_zero_cycles,
              double cadence_before, double cadence_after, double step_time_s, double duration_s,
              std::uint64_t seed);

  // Feeds every IMU sample up to rollout time t_s (non-decreasing) through the reconstruction and
  // the estimator, and returns the estimate at t_s.
  HumanPhaseEstimate update(double t_s);

  // The whole IMU recording of this rollout (walk time = rollout time + preroll_s).
  const phasesync::ImuRecording& recording() const { return recording_; }
  double preroll_s() const { return config_.preroll_s; }
  // The kinematic human's unwrapped phase at walk time (rollout time + preroll_s): the truth.
  double walk_phase_cycles(double walk_t_s) const { return walk_->phase_cycles(walk_t_s); }
  // Sign that turns thigh_gyro_y into d(hip angle)/dt for the estimator (from the model).
  double thigh_gyro_sign() const { return gyro_sign_; }
  // IMU faults (fault_injector.hpp) applied to each sample before the reconstruction; null: none.
  // The injector must outlive the updates.
  void set_faults(FaultInjector* faults) { faults_ = faults; }

 private:
  HumanSensingConfig config_;
  std::unique_ptr<HumanWalk> walk_;
  phasesync::ImuRecording recording_;
  phasesync::JointAngleReconstructor<double> reconstructor_;
  phasesync::HumanPhaseEstimator<double> estimator_;
  phasesync::HumanPhaseEstimatorOutput<double> last_{};
  double last_sample_time_s_ = 0;  // walk time of the last sample fed to the estimator
  bool fed_any_ = false;
  std::size_t next_ = 0;
  double gyro_sign_ = 1;
  double last_hip_rad_ = 0;
  double last_true_hip_rad_ = 0;
  double nominal_frequency_hz_ = 1;
  FaultInjector* faults_ = nullptr;
};

}  // namespace phasesync_sim
