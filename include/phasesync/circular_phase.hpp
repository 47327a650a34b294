// Circular phase arithmetic in cycles (Section VI-A: "We express phase in cycles").
//
// Phase is a circular progress variable: 0 and 1 are the same instant of the gait cycle. All
// functions here are noexcept, allocation-free and templated on the scalar type.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

namespace phasesync {

template <typename S>
inline constexpr S kPi = S(3.141592653589793238462643383279502884L);

// Wrap to [-0.5, 0.5) cycle, the range Eq. 3 and 4 use. The second correction catches the one
// rounding case where x - floor(x + 0.5) lands exactly on +0.5 (x just below -0.5).
template <typename S>
constexpr S wrap_signed_cycles(S x) noexcept {
  S r = x - std::floor(x + S(0.5));
  if (r >= S(0.5)) r -= S(1);
  if (r < S(-0.5)) r += S(1);
  return r;
}

// Wrap to [0, 1) cycle. x - floor(x) rounds to exactly 1 for tiny negative x; map that to 0.
template <typename S>
constexpr S wrap_unit_cycles(S x) noexcept {
  S r = x - std::floor(x);
  if (r >= S(1)) r -= S(1);
  if (r < S(0)) r += S(1);
  return r;
}

// Circular difference a - b in [-0.5, 0.5) cycle: the signed shortest way from b to a.
template <typename S>
constexpr S circular_difference_cycles(S a, S b) noexcept {
  return wrap_signed_cycles(a - b);
}

template <typename S>
constexpr S cycles_to_rad(S c) noexcept {
  return c * S(2) * kPi<S>;
}
template <typename S>
constexpr S rad_to_cycles(S r) noexcept {
  return r / (S(2) * kPi<S>);
}
template <typename S>
constexpr S cycles_to_deg(S c) noexcept {
  return c * S(360);
}
template <typename S>
constexpr S deg_to_cycles(S d) noexcept {
  return d / S(360);
}
template <typename S>
constexpr S deg_to_rad(S d) noexcept {
  return d * kPi<S> / S(180);
}
template <typename S>
constexpr S rad_to_deg(S r) noexcept {
  return r * S(180) / kPi<S>;
}

// Turns a wrapped phase stream into a continuous one by assuming that consecutive samples differ
// by less than half a cycle. The whole-cycle count is an integer, so a float unwrapper keeps full
// resolution of the fractional part however long it runs.
template <typename S>
class PhaseUnwrapper {
 public:
  // Returns the unwrapped phase in cycles. The first sample defines the starting turn (0).
  S update(S wrapped_cycles) noexcept {
    const S w = wrap_unit_cycles(wrapped_cycles);
    if (!initialized_) {
      initialized_ = true;
      fraction_ = w;
      return unwrapped_cycles();
    }
    const S step = wrap_signed_cycles(w - fraction_);
    const S next = fraction_ + step;  // in [-0.5, 1.5)
    if (next >= S(1)) {
      ++turns_;
    } else if (next < S(0)) {
      --turns_;
    }
    fraction_ = w;
    return unwrapped_cycles();
  }
  void reset() noexcept { *this = PhaseUnwrapper{}; }
  bool initialized() const noexcept { return initialized_; }
  std::int64_t turns() const noexcept { return turns_; }
  S fraction_cycles() const noexcept { return fraction_; }
  S unwrapped_cycles() const noexcept { return static_cast<S>(turns_) + fraction_; }

 private:
  std::int64_t turns_ = 0;
  S fraction_ = S(0);
  bool initialized_ = false;
};

// Mean absolute and root-mean-square wrapped error, the statistics the evaluations report.
// Sums are kept in double even for float samples so long evaluations do not lose precision.
template <typename S>
class CircularErrorStats {
 public:
  // Adds the wrapped error between an estimate and a reference phase (both in cycles).
  void add(S estimate_cycles, S reference_cycles) noexcept {
    add_error(circular_difference_cycles(estimate_cycles, reference_cycles));
  }
  // Adds an error that is already a phase difference; it is wrapped first.
  void add_error(S error_cycles) noexcept {
    const double e = static_cast<double>(wrap_signed_cycles(error_cycles));
    ++count_;
    sum_abs_ += std::fabs(e);
    sum_sq_ += e * e;
    sum_ += e;
  }
  void reset() noexcept { *this = CircularErrorStats{}; }
  std::int64_t count() const noexcept { return count_; }
  S mae_cycles() const noexcept { return count_ ? S(sum_abs_ / double(count_)) : S(0); }
  S rmse_cycles() const noexcept { return count_ ? S(std::sqrt(sum_sq_ / double(count_))) : S(0); }
  S mean_cycles() const noexcept { return count_ ? S(sum_ / double(count_)) : S(0); }
  S mae_deg() const noexcept { return cycles_to_deg(mae_cycles()); }
  S rmse_deg() const noexcept { return cycles_to_deg(rmse_cycles()); }

 private:
  std::int64_t count_ = 0;
  double sum_abs_ = 0.0;
  double sum_sq_ = 0.0;
  double sum_ = 0.0;
};

template <typename S>
constexpr bool is_finite(S x) noexcept {
  return std::isfinite(x);
}

}  // namespace phasesync
