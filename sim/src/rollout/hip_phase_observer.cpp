#include "phasesync_sim/rollout/hip_phase_observer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "phasesync/circular_phase.hpp"
#include "phasesync/frame_query.hpp"

namespace phasesync_sim {

namespace {
constexpr int kHistory = 1024;  // > one cycle at the slowest evaluated cadence (124 steps at 0.5)
constexpr int kCoarse = 124;    // coarse grid: 2 per frame of the 62-frame bank
constexpr int kFine = 16;       // fine grid: 16 points between the coarse neighbours
}  // namespace

HipPhaseObserver::HipPhaseObserver(const phasesync::MotionBankView<double>& bank, int variant,
                                   int table_size) {
  const int n = bank.frames_per_cycle();
  for (int side = 0; side < 2; ++side) {
    table_[side].resize(std::size_t(table_size));
    history_[side].assign(kHistory, 0.0);
  }
  phasesync::JointVector<double> q, qd;
  for (int i = 0; i < table_size; ++i) {
    phasesync::interpolate_joints(bank, variant, double(i) * n / table_size, 1.0, q, qd);
    table_[0][std::size_t(i)] = q[phasesync::index(phasesync::Joint::LeftHip)];
    table_[1][std::size_t(i)] = q[phasesync::index(phasesync::Joint::RightHip)];
  }
}

void HipPhaseObserver::push(double left_hip_rad, double right_hip_rad) {
  head_ = (head_ + 1) % kHistory;
  history_[0][std::size_t(head_)] = left_hip_rad;
  history_[1][std::size_t(head_)] = right_hip_rad;
  if (count_ < kHistory) ++count_;
}

void HipPhaseObserver::cost(const double* phase_cycles, int count, int window, double step_cycles,
                            double* costs) const {
  // Walk back through the history and the table together: the table position falls by one step
  // per sample and wraps at the cycle start, so no floor or modulo runs per sample. Up to
  // kLanes phases share the walk: each has its own sum, taken in the same order as alone, and
  // the independent sums keep the core busy where one sum waits on its previous addition.
  const std::vector<double>& t0 = table_[0];
  const std::vector<double>& t1 = table_[1];
  const int m = int(t0.size());
  const double dx = step_cycles * m;
  double x[kLanes], c[kLanes];
  for (int p = 0; p < count; ++p) {
    x[p] = phasesync::wrap_unit_cycles(phase_cycles[p]) * m;
    c[p] = 0.0;
  }
  int slot = head_;
  for (int k = 0; k < window; ++k) {
    const double h0 = history_[0][std::size_t(slot)], h1 = history_[1][std::size_t(slot)];
    for (int p = 0; p < count; ++p) {
      int i = int(x[p]);
      if (i >= m) i = m - 1;  // x rounds up to m only for a phase a hair below 1
      const double w = x[p] - i;
      const int j = i + 1 == m ? 0 : i + 1;
      const std::size_t si = std::size_t(i), sj = std::size_t(j);
      const double e0 = h0 - ((1.0 - w) * t0[si] + w * t0[sj]);
      const double e1 = h1 - ((1.0 - w) * t1[si] + w * t1[sj]);
      c[p] += e0 * e0 + e1 * e1;
      x[p] -= dx;
      if (x[p] < 0.0) x[p] += m;
    }
    slot = slot == 0 ? kHistory - 1 : slot - 1;
  }
  for (int p = 0; p < count; ++p) costs[p] = c[p];
}

bool HipPhaseObserver::estimate(double cycle_frequency_hz, double dt_s, double& phase_cycles,
                                const double* hint_cycles) const {
  if (!(cycle_frequency_hz > 0.0) || !(dt_s > 0.0)) return false;
  const double step_cycles = cycle_frequency_hz * dt_s;
  const int window = int(std::ceil(1.0 / step_cycles));
  if (window > kHistory || count_ < window) return false;
  double best = std::numeric_limits<double>::infinity();
  double best_phase = 0.0;
  // The grid's points in order, kLanes at a time; the first strictly lowest cost wins.
  auto scan = [&](double first, int count, double spacing) {
    int best_i = -1;
    for (int i0 = 0; i0 < count; i0 += kLanes) {
      const int lanes = std::min(kLanes, count - i0);
      double phi[kLanes], c[kLanes];
      for (int p = 0; p < lanes; ++p) phi[p] = first + (i0 + p) * spacing;
      cost(phi, lanes, window, step_cycles, c);
      for (int p = 0; p < lanes; ++p) {
        if (c[p] < best) {
          best = c[p];
          best_phase = phi[p];
          best_i = i0 + p;
        }
      }
    }
    return best_i;
  };
  const double coarse = 1.0 / kCoarse;
  bool local = hint_cycles != nullptr && std::isfinite(*hint_cycles);
  if (local) {
    // +-0.1 cycle around the hint on the coarse grid; an edge winner means the minimum may lie
    // outside, so search the whole cycle after all.
    const int half = int(std::ceil(0.1 / coarse));
    const int i = scan(*hint_cycles - half * coarse, 2 * half + 1, coarse);
    if (i <= 0 || i >= 2 * half) {
      local = false;
      best = std::numeric_limits<double>::infinity();
    }
  }
  if (!local) scan(0.0, kCoarse, coarse);
  scan(best_phase - coarse, 2 * kFine + 1, coarse / kFine);
  phase_cycles = phasesync::wrap_unit_cycles(best_phase);
  return true;
}

}  // namespace phasesync_sim
