// A plain time-based phase estimate, the baseline the human-phase estimator is measured against
// (docs/human-phase.md, "Baseline"): the phase of the last upward crossing of the hip
// angle through its running mean, plus the time since that crossing over the last cycle duration,
//
//   phi(t) = phi_event + min((t - t_event) / T_last, 0.999),
//
// saturating at the end of a cycle when the next crossing is late. It is what a heel-strike or
// hip-crossing timer does without any model of the gait; examples/03_human_phase_estimator.cpp
// uses the same definition (the numbers of the two stay comparable).
//
// Crossing detector: x = theta - EMA(theta) with the estimator's normalizer time constant; an
// upward zero crossing of x counts once x has been below -0.3 sqrt(2 var) since the last one
// (hysteresis against noise double-counting), and its time is interpolated linearly between the
// two samples. Valid from the second crossing on while the last crossing is less than two cycle
// durations old (a stop makes it invalid). No allocation; not real-time critical (the sim's).
#pragma once

#include <algorithm>
#include <cmath>

#include "phasesync/circular_phase.hpp"
#include "phasesync/motion_bank.hpp"

namespace phasesync_sim {

class TimeBasedPhase {
 public:
  // event_phase_cycles: the reference curve's phase at its upward mean crossing
  // (upward_mean_crossing_phase_cycles()); time_constant_s: the running mean's EMA.
  TimeBasedPhase(double event_phase_cycles, double time_constant_s)
      : event_phase_(event_phase_cycles), tau_(time_constant_s) {}

  // One hip sample theta_rad at time t_s, dt_s after the previous one (dt_s > 0).
  void step(double theta_rad, double t_s, double dt_s) {
    if (!started_) {
      started_ = true;
      mean_ = theta_rad;
    }
    const double alpha = 1.0 - std::exp(-dt_s / tau_);
    mean_ += alpha * (theta_rad - mean_);
    const double x = theta_rad - mean_;
    var_ += alpha * (x * x - var_);
    const double hysteresis = 0.3 * std::sqrt(2.0 * var_);
    if (x < -hysteresis) armed_ = true;
    if (armed_ && last_x_ < 0.0 && x >= 0.0) {
      const double crossing_s = t_s - dt_s + dt_s * (-last_x_ / (x - last_x_));
      if (crossings_ > 0) period_s_ = crossing_s - last_crossing_s_;
      last_crossing_s_ = crossing_s;
      ++crossings_;
      armed_ = false;
    }
    last_x_ = x;
    valid_ = crossings_ >= 2 && period_s_ > 0.0 && (t_s - last_crossing_s_) < 2.0 * period_s_;
    if (valid_) {
      phase_ = phasesync::wrap_unit_cycles(event_phase_ +
                                           std::min((t_s - last_crossing_s_) / period_s_, 0.999));
    }
  }

  bool valid() const { return valid_; }
  // [0, 1); held at the last valid value while invalid.
  double phase_cycles() const { return phase_; }
  int crossings() const { return crossings_; }
  double period_s() const { return period_s_; }

 private:
  double event_phase_, tau_;
  bool started_ = false, armed_ = false, valid_ = false;
  double mean_ = 0.0, var_ = 0.0, last_x_ = 0.0, last_crossing_s_ = 0.0, period_s_ = 0.0;
  double phase_ = 0.0;
  int crossings_ = 0;
};

// Phase (cycles, [0, 1)) of the last upward crossing of one joint's reference curve through its
// cycle mean, interpolated between frames: the event phase of TimeBasedPhase for that bank.
inline double upward_mean_crossing_phase_cycles(const phasesync::MotionBankView<double>& bank,
                                                int variant, int joint) {
  const int n = bank.frames_per_cycle();
  double mean = 0.0;
  for (int i = 0; i < n; ++i) mean += bank.frame(variant, i).joint_position_rad[joint];
  mean /= n;
  double event = 0.0;
  for (int i = 0; i < n; ++i) {
    const double a = bank.frame(variant, i).joint_position_rad[joint] - mean;
    const double b = bank.frame(variant, (i + 1) % n).joint_position_rad[joint] - mean;
    if (a < 0.0 && b >= 0.0) event = (i + (-a / (b - a))) / n;
  }
  return event;
}

}  // namespace phasesync_sim
