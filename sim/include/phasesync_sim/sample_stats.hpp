// Figures that know how many samples they are computed over: every mean, RMSE, MAE, share and
// correlation of the simulator's outputs goes through these, and over no sample (n below the
// minimum) each is NaN, never 0. NaN is what the outputs print as "—" in tables (fixed()) and
// null in JSON (json_number()), with a note that says why (docs/decisions.md, "Figures over zero
// samples"). So a rollout that falls before its evaluation window, or a recording without truth,
// can never look perfect.
#pragma once

#include <cmath>
#include <limits>

#include "phasesync/circular_phase.hpp"

namespace phasesync_sim {

inline constexpr double kNoSamples = std::numeric_limits<double>::quiet_NaN();

// sum / n; NaN for n == 0.
inline double mean_over(double sum, double n) {
  return n > 0 ? sum / n : kNoSamples;
}
// sqrt(sum_sq / n); NaN for n == 0.
inline double rms_over(double sum_sq, double n) {
  return n > 0 ? std::sqrt(sum_sq / n) : kNoSamples;
}
// part / whole as a share; NaN for whole == 0.
inline double share_of(double part, double whole) {
  return whole > 0 ? part / whole : kNoSamples;
}

// The circular statistics of the library (include/phasesync/circular_phase.hpp) return 0 over no
// sample, which suits a real-time counter; for a report these return NaN instead.
inline double mae_deg(const phasesync::CircularErrorStats<double>& s) {
  return s.count() > 0 ? s.mae_deg() : kNoSamples;
}
inline double rmse_cycles(const phasesync::CircularErrorStats<double>& s) {
  return s.count() > 0 ? s.rmse_cycles() : kNoSamples;
}

}  // namespace phasesync_sim
