#include "phasesync_sim/hip_phase_observer.hpp"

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

double HipPhaseObserver::reference(int side, double phase_cycles) const {
  const auto& t = table_[side];
  const int m = int(t.size());
  const double x = phasesync::wrap_unit_cycles(phase_cycles) * m;
  const int i = int(x) % m;
  const double w = x - std::floor(x);
  return (1.0 - w) * t[std::size_t(i)] + w * t[std::size_t((i + 1) % m)];
}

double HipPhaseObserver::cost(double phase_cycles, int window, double step_cycles) const {
  double c = 0.0;
  for (int k = 0; k < window; ++k) {
    const std::size_t slot = std::size_t((head_ - k + kHistory) % kHistory);
    const double phi = phase_cycles - k * step_cycles;
    for (int side = 0; side < 2; ++side) {
      const double e = history_[side][slot] - reference(side, phi);
      c += e * e;
    }
  }
  return c;
}

bool HipPhaseObserver::estimate(double cycle_frequency_hz, double dt_s, double& phase_cycles,
                                const double* hint_cycles) const {
  if (!(cycle_frequency_hz > 0.0) || !(dt_s > 0.0)) return false;
  const double step_cycles = cycle_frequency_hz * dt_s;
  const int window = int(std::ceil(1.0 / step_cycles));
  if (window > kHistory || count_ < window) return false;
  double best = std::numeric_limits<double>::infinity();
  double best_phase = 0.0;
  auto scan = [&](double first, int count, double spacing) {
    int best_i = -1;
    for (int i = 0; i < count; ++i) {
      const double phi = first + i * spacing;
      const double c = cost(phi, window, step_cycles);
      if (c < best) {
        best = c;
        best_phase = phi;
        best_i = i;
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
