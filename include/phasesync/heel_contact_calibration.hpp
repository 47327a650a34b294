// Wearer calibration from heel contacts (docs/changing-gait.md, "Calibration a device can do"):
// the offset between the hip-based phase phi_h of HumanPhaseEstimator and the wearer's heel
// strike, learned during a calibration walk of N strides at the start, then applied to the hip
// alone. A heel-contact input (a foot IMU, an FSR, an insole) is needed only during that walk.
//
// At each heel contact of the calibrated leg the estimate should read contact_phase_cycles (the
// own leg's heel strike sits at 0.5 in the bank convention, where phase 0 is the contralateral
// one). The offset is the circular mean of (phi_h - contact_phase) over the first `strides`
// contacts at which the estimate is valid; corrected phi = wrap(phi_h - offset). The estimator's
// own hip-to-heel-strike offset differs between people by about 0.1 cycle (docs/real-data.md), so
// a shipped constant cannot replace this.
//
// Real time: add_contact() and corrected() are noexcept, allocation-free, fixed-size; bad input
// (NaN/Inf phase) returns an error code and leaves the state untouched.
#pragma once

#include <cmath>

#include "phasesync/circular_phase.hpp"
#include "phasesync/result.hpp"

namespace phasesync {

namespace heel_contact_defaults {
// Ten strides, about 11 s at the TUM walks' cadence: the circular mean of ten contacts has a
// standard error of SD / sqrt(10), about 0.3 % of a cycle for the steady TUM walks' stride SD of
// 9-17 ms in 1.0-1.2 s strides (docs/real-data.md), and the walk is short enough for a fitting.
inline constexpr int kCalibrationStrides = 10;
// The calibrated leg's own heel strike in the bank convention (phase 0 = contralateral strike).
inline constexpr double kContactPhaseCycles = 0.5;
}  // namespace heel_contact_defaults

template <typename S>
struct HeelContactCalibrationConfig {
  int strides = heel_contact_defaults::kCalibrationStrides;
  S contact_phase_cycles = S(heel_contact_defaults::kContactPhaseCycles);

  Validation validate() const noexcept {
    if (strides < 1 || strides > 1000) {
      return {Result::ErrorInvalidConfig, "heel contact calibration: strides must be in [1, 1000]"};
    }
    if (!is_finite(contact_phase_cycles) || !(contact_phase_cycles >= S(0)) ||
        !(contact_phase_cycles < S(1))) {
      return {Result::ErrorInvalidConfig,
              "heel contact calibration: contact_phase_cycles must be in [0, 1)"};
    }
    return {};
  }
};

template <typename S>
class HeelContactCalibration {
 public:
  using Config = HeelContactCalibrationConfig<S>;

  Result configure(const Config& config) noexcept {
    const Validation v = config.validate();
    if (!v) return v.result;
    config_ = config;
    reset();
    return Result::Ok;
  }
  const Config& config() const noexcept { return config_; }
  void reset() noexcept { state_ = State{}; }

  // One heel contact of the calibrated leg, with the estimator's phase at the contact instant and
  // its validity. Contacts while the estimate is invalid, and every contact once the calibration
  // is done, are ignored (Ok). NaN/Inf phase: ErrorNonFinite, nothing changed.
  Result add_contact(S estimated_phase_cycles, bool estimate_valid) noexcept {
    if (!is_finite(estimated_phase_cycles)) return Result::ErrorNonFinite;
    if (done() || !estimate_valid) return Result::Ok;
    const S d = S(2) * kPi<S> *
                circular_difference_cycles(estimated_phase_cycles, config_.contact_phase_cycles);
    state_.sum_cos += std::cos(d);
    state_.sum_sin += std::sin(d);
    ++state_.contacts;
    return Result::Ok;
  }

  // The calibration walk is over: `strides` valid contacts were seen.
  bool done() const noexcept { return state_.contacts >= config_.strides; }
  int contacts() const noexcept { return state_.contacts; }
  // The learned offset in cycles, [-0.5, 0.5); 0 before the first valid contact.
  S offset_cycles() const noexcept {
    if (state_.contacts == 0) return S(0);
    return wrap_signed_cycles(std::atan2(state_.sum_sin, state_.sum_cos) / (S(2) * kPi<S>));
  }
  // The estimate with the learned offset removed, [0, 1). A non-finite input is returned as 0.
  S corrected(S estimated_phase_cycles) const noexcept {
    if (!is_finite(estimated_phase_cycles)) return S(0);
    return wrap_unit_cycles(estimated_phase_cycles - offset_cycles());
  }

  bool same_state(const HeelContactCalibration& o) const noexcept {
    return state_.contacts == o.state_.contacts && state_.sum_cos == o.state_.sum_cos &&
           state_.sum_sin == o.state_.sum_sin;
  }

 private:
  struct State {
    int contacts = 0;
    S sum_cos = S(0), sum_sin = S(0);
  };
  Config config_{};
  State state_{};
};

}  // namespace phasesync
