// The independent robot-phase observer of the timing evaluations (Section VIII-C: "Robot phase is
// estimated by an independent whole-cycle bilateral-hip observer ... the adapter's own cursor is
// not used as the robot-phase measurement").
//
// It keeps the robot's left and right hip angles of the last control steps and, at each query,
// finds the phase phi whose reference hip trajectory, played backwards over one whole cycle at the
// human cycle frequency, best matches that history in least squares:
//   phi* = argmin_phi sum_{k=0}^{W-1} sum_{side} (q_side(t - k dt) - q*_side(phi - k dt f))^2,
// W = one cycle of samples. Unlike the adapter's estimator (VI-B) it uses only the hips, a whole
// cycle instead of one pose, no search window around the cursor and no filter, so it cannot
// inherit the adapter's errors. A coarse grid over the whole cycle is refined by a fine grid
// around the coarse winner.
#pragma once

#include <vector>

#include "phasesync/motion_bank.hpp"

namespace phasesync_sim {

class HipPhaseObserver {
 public:
  // Tabulates the variant's bilateral hip reference at `table_size` phases per cycle.
  HipPhaseObserver(const phasesync::MotionBankView<double>& bank, int variant,
                   int table_size = 620);

  void reset() { count_ = 0; }
  void push(double left_hip_rad, double right_hip_rad);
  // Robot phase in [0, 1) at the newest sample; false until one whole cycle of history exists.
  // The search covers the whole cycle. With a hint (the previous estimate), it covers +-0.1 cycle
  // around the hint instead, and falls back to the whole cycle when the best point lies on the
  // edge of that window; the result is the same whenever the true minimum is inside the window,
  // at a fraction of the cost (the observer runs every control step).
  bool estimate(double cycle_frequency_hz, double dt_s, double& phase_cycles,
                const double* hint_cycles = nullptr) const;

 private:
  static constexpr int kLanes = 4;  // phases whose costs one walk through the history takes
  // The least-squares cost of each of `count` <= kLanes phases into costs[0, count).
  void cost(const double* phase_cycles, int count, int window, double step_cycles,
            double* costs) const;

  std::vector<double> table_[2];
  std::vector<double> history_[2];  // ring buffer, newest at head_
  int head_ = -1;
  int count_ = 0;
};

}  // namespace phasesync_sim
