// Applies a rollout's FaultSchedule (fault.hpp) where each fault enters the loop
// (docs/faults/): the human-phase sample the synchronizer gets (after the IMU chain, or the true
// clock), the IMU samples into the reconstruction chain, the encoders and the control-step timing
// of GaitController's input, and the actuators of the physics step. Deterministic: the only
// random draws (dt jitter) come from the schedule's seed, one per control step in order.
#pragma once

#include <array>
#include <vector>

#include "phasesync/gait_controller.hpp"
#include "phasesync/io/imu_recording.hpp"
#include "phasesync_sim/common/random.hpp"
#include "phasesync_sim/faults/fault.hpp"
#include "phasesync_sim/physics/actuator.hpp"

namespace phasesync_sim {

class FaultInjector {
 public:
  explicit FaultInjector(const FaultSchedule& schedule);

  bool empty() const { return schedule_.empty(); }
  bool any_active(double t_s) const;

  // The human-phase sample of the control step at t (lost, jump, frozen, stale, cadence spike).
  void human(double t_s, phasesync::HumanPhaseSample<double>& human);

  // The IMU sample at rollout time t into the chain (dropped, saturated or stuck channel, bias
  // step); false when the sample is lost (rate halving drops every other one).
  bool imu_sample(double t_s, std::array<double, phasesync::kImuChannels>& imu);

  // This step's sensors (encoders stale, NaN, stuck, a one-step spike; a sensing-delay spike
  // delivers the reading of `magnitude` steps ago with its age). Call once per control step.
  void sensors(double t_s, phasesync::ControlSensors<double>& sensors);

  // True when the control step at t is missed: the controller does not run, the targets hold.
  bool missed_step(double t_s) const;
  // The dt the controller measures at t: jittered, or the time since the last step it ran.
  double control_dt(double t_s, double nominal_s);

  // The actuators at t: torque capability (multiplied into `capability`) and the joint targets.
  void actuators(double t_s, const phasesync::ExoskeletonModel<double>& model,
                 JointVector& capability, JointVector& q_des) const;

 private:
  FaultSchedule schedule_;
  Rng rng_;
  // Values held by frozen / stuck faults, captured at their first active step (per fault).
  std::vector<bool> captured_;
  std::vector<double> held_value_;
  std::vector<double> held_value2_;
  std::vector<phasesync::ControlSensors<double>> history_;  // the last readings, newest last
  bool imu_odd_ = false;  // rate halving: the next sample is the dropped one
  int missed_in_a_row_ = 0;
};

}  // namespace phasesync_sim
