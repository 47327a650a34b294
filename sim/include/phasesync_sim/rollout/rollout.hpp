// One closed-loop rollout: human clock -> PhaseSynchronizer (the library) -> actor observation ->
// policy -> Eq. 7 -> PD under the torque-speed envelope in Bullet, at 60 Hz control / 240 Hz
// physics. Every evaluation (docs/protocols.md) is a set of rollouts with different configs.
//
// Timeline:
//   t in [0, warmup): FC continuation at the human cadence with human and delivered clocks
//                     aligned, so every rule starts from the same walking state ("2 s common
//                     warmup", Section VIII-C);
//   t = warmup (onset): the rule under test takes over. A common shift moves the human clock and
//                     the delivered cursor together (consistency test); a human offset moves the
//                     human clock only (reacquisition test: "the ongoing reference instead starts
//                     +-0.15 or +-0.25 cycle away from an independent human source");
//   t in [warmup, warmup + duration): evaluation. Statistics use this window only, less
//                     `stats_skip_s` at its start (the grid's "exclude the first second").
// A fall ends the rollout; it is then not completed.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "phasesync/motion_bank.hpp"
#include "phasesync/phase_synchronizer.hpp"
#include "phasesync_sim/control/policy.hpp"
#include "phasesync_sim/faults/fault.hpp"
#include "phasesync_sim/human/human_sensing.hpp"
#include "phasesync_sim/human/real_human.hpp"
#include "phasesync_sim/physics/exo_sim.hpp"

namespace phasesync_sim {

// Human cadence s_omega(t): `initial` until `step_time_s` (from t = 0), then `after`.
struct CadenceProfile {
  double initial = 1.0;
  double after = 1.0;
  double step_time_s = 0.0;
  double at(double t_s) const { return t_s < step_time_s ? initial : after; }
};

// Torque capability of every joint drops to `scale` during [start_s, end_s) (from t = 0).
struct DeratingProfile {
  bool enabled = false;
  double start_s = 0.0;
  double end_s = 0.0;
  JointVector scale = JointVector::Constant(1.0);
};

struct RolloutConfig {
  int variant = 0;
  double start_phase_cycles = 0.0;  // delivered, human and robot phase at t = 0
  double warmup_s = 2.0;
  double duration_s = 20.0;
  double stats_skip_s = 0.0;
  double steady_window_s = 10.0;      // steady MAE: the last part of the evaluation window
  double acquisition_window_s = 2.0;  // "0-2 s hip RMSE to ref": the first part after onset
  phasesync::SynchronizerConfig<double> synchronizer{};  // the rule under test
  double onset_common_shift_cycles = 0.0;
  double onset_human_offset_cycles = 0.0;
  CadenceProfile cadence{};
  DeratingProfile derating{};
  // Faults while walking (faults/fault.hpp, docs/faults/): applied where each enters the loop. A
  // rejected step takes GaitController's hold path; a tripped watchdog is cleared at the first
  // input the controller accepts again (docs/decisions.md, "Hold and watchdog").
  FaultSchedule faults{};
  SimConfig sim{};     // harness, gains, randomization (off), seed
  bool record = true;  // keep the per-step time series
  // Run the independent hip phase observer (the timing studies' phase metrics need it; the
  // grid's tracking metrics do not).
  bool observe_robot_phase = true;
  // End to end (human_sensing.hpp): from the onset on, the rule under test gets the phi_h, cadence
  // and validity estimated by IMU -> reconstruction -> human-phase estimator from a kinematic human
  // (human_sensing.hpp) instead of the true clock. The metrics still use the true human phase.
  HumanSensingConfig human_sensing{};
  // A real human clock (real_human.hpp): when set, the human clock is the recording's
  // heel-strike truth phase from t = 0 on (less the onset's shift and offset before the onset, so
  // that they displace the robot and the delivered cursor from the person, who never jumps), and
  // from the onset on the rule gets the chain's estimate from the recording's IMUs.
  RealHumanConfig real_human{};
};

// One control step of the time series (angles in rad, phases in cycles).
struct RolloutSample {
  double time_s = 0;
  double human_phase = 0;            // the true human phase
  double estimated_human_phase = 0;  // what the rule got (= human_phase unless human sensing)
  bool human_phase_valid = true;
  double delivered_phase = 0;
  double robot_phase_observer = 0;  // NaN until the observer has one cycle of history
  double robot_phase_adapter = 0;   // the synchronizer's own phi_r hat
  double delta = 0;
  double human_error = 0;  // e_h of the synchronizer (after onset)
  double filtered_robot_error = 0;
  double lag_cycles = 0;  // unwrapped human - unwrapped delivered
  bool jumped = false;
  bool evaluating = false;  // inside the statistics window
  // What the step's caller saw (phasesync::Result as int): the controller's code, a rejected
  // input's error or ErrorWatchdogTripped when held; `held`: the targets were the held ones
  // (rejected or missed step).
  int result = 0;
  bool held = false;
  double torque_capability = 1;
  JointVector q_robot = JointVector::Zero();
  JointVector q_ref = JointVector::Zero();
  JointVector q_human = JointVector::Zero();  // the bank at the human phase
  JointVector action = JointVector::Zero();
  double torso_x_m = 0, torso_z_m = 0, torso_pitch_rad = 0;
};

struct RolloutMetrics {
  bool completed = false;
  bool fell = false;
  double fall_time_s = 0;
  std::string fall_reason = "none";
  long steps = 0;
  long evaluated_steps = 0;
  long policy_failures = 0;
  double phase_mae_deg = 0;         // |wrap(observer - human)|, evaluation window
  double steady_phase_mae_deg = 0;  // same, last steady_window_s
  double hip_rmse_to_human_deg = 0;
  double hip_rmse_to_ref_deg = 0;
  double ref0to2s_hip_rmse_deg = 0;
  double knee_rmse_to_ref_deg = 0;
  double ankle_rmse_to_ref_deg = 0;
  double hip_correlation = 0;  // Pearson, robot vs delivered reference, both sides averaged
  double knee_correlation = 0;
  double ankle_correlation = 0;
  double hip_amplitude_ratio = 0;  // realized / reference peak-to-peak, both sides averaged
  double final_lag_cycles = 0;
  long onset_jumps = 0;
  long backward_jumps = 0;
  double max_abs_delta = 0;
  // Human sensing only (NaN otherwise): |wrap(estimate - true)| over the evaluation window, the
  // share of its steps with a valid estimate, and the reconstructed hip angle's RMSE.
  double human_estimate_mae_deg = std::numeric_limits<double>::quiet_NaN();
  double human_estimate_valid_fraction = std::numeric_limits<double>::quiet_NaN();
  double reconstructed_hip_rmse_deg = std::numeric_limits<double>::quiet_NaN();
};

struct RolloutResult {
  RolloutConfig config;
  RolloutMetrics metrics;
  std::vector<RolloutSample> samples;  // empty unless config.record
};

// One rollout as a stepper, so that a caller can run the actor of many rollouts together
// (batched_rollouts.hpp). A control step is two stages around the actor:
//   begin_step():  the onset (if it is this step), the human input, the synchronizer and the 70-D
//                  observation, staged in the controller (GaitController::prepare). True when the
//                  actor is to act on observation(); false when a stage failed (the step then takes
//                  the fallback below without an action).
//   finish_step(a): commits the step with the actor's action a (clipped, Eq. 7), or takes the
//                  fallback when a is null or not finite: the synchronizer steps alone, the step
//                  counts as a policy failure and the rollout holds the neutral pose (a = 0); then
//                  the sample, the metrics and one control step of physics; a fall finishes it.
// The actor's state belongs to the caller (reset it when the rollout starts). Steps until
// finished(), then take_result() once. The bank view must outlive the stepper. The constructor
// throws std::invalid_argument for a bad configuration (with the synchronizer's validation
// message); a synchronizer error during a step throws std::runtime_error.
class Rollout {
 public:
  Rollout(const phasesync::MotionBankView<double>& bank, const RolloutConfig& config,
          double action_clip);
  ~Rollout();
  Rollout(Rollout&&) noexcept;
  Rollout& operator=(Rollout&&) noexcept;

  bool finished() const noexcept;
  bool begin_step();
  // The observation of the step begun (valid after begin_step() returned true).
  const ActorObservation& observation() const noexcept;
  void finish_step(const JointVector* action);
  RolloutResult take_result();

 private:
  void record_step(bool held);

  struct State;
  std::unique_ptr<State> s_;
};

// Runs one rollout: the stepper above with `policy` acting on each observation (reset first).
RolloutResult run_rollout(const phasesync::MotionBankView<double>& bank, Policy& policy,
                          const RolloutConfig& config);

// Metrics over the samples with time in [t0, t1) (for derating windows); phase MAE uses only
// samples where the observer has an estimate.
struct WindowMetrics {
  long samples = 0;
  double phase_mae_deg = 0;
  double hip_rmse_to_ref_deg = 0;
  double hip_rmse_to_human_deg = 0;
};
WindowMetrics window_metrics(const std::vector<RolloutSample>& samples, double t0_s, double t1_s);

// Writes the time series as CSV (one row per control step, degrees for angles).
void write_rollout_csv(const std::string& path, const RolloutResult& result);

}  // namespace phasesync_sim
