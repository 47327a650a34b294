// The unwrapped reference cursor u of Eq. 2, in frames of the motion bank.
//
// u grows without bound while the gait goes on. Storing it as one scalar would cost a float cursor
// its resolution within hours (at 2^24 frames a float cannot represent a fraction of a frame), so
// the cursor is kept as an integer cycle count plus a position inside the cycle, in [0, N) frames.
// The unwrapped value u = cycle * N + frame is available in double for logging.
//
// advance() refuses (ErrorNonFinite, ErrorMagnitudeOutOfRange) a step that is NaN or Inf or whose
// whole-cycle count would not fit the int64 cycle counter (|frame + delta| / N >= 2^62, or the sum
// overflowing): the cast of such a value is undefined behaviour. The cursor is then untouched. In
// float, a delta beyond ~2^24 frames is accepted but keeps no sub-frame resolution; the
// synchronizer's own limits (max_dt_s, max_cadence_scale) keep its advances under 10^3 frames.
#pragma once

#include <cmath>
#include <cstdint>

#include "phasesync/circular_phase.hpp"
#include "phasesync/result.hpp"

namespace phasesync {

template <typename S>
struct PhaseCursor {
  std::int64_t cycle = 0;  // whole cycles completed
  S frame = S(0);          // position inside the cycle, frames, in [0, frames_per_cycle)

  // Cursor at a wrapped phase (cycles) in cycle 0.
  static PhaseCursor from_phase(S phase_cycles, int frames_per_cycle) noexcept {
    PhaseCursor c;
    c.advance(wrap_unit_cycles(phase_cycles) * static_cast<S>(frames_per_cycle), frames_per_cycle);
    return c;
  }

  // Delivered phase phi_d = frame / N, in [0, 1).
  S phase_cycles(int frames_per_cycle) const noexcept {
    return wrap_unit_cycles(frame / static_cast<S>(frames_per_cycle));
  }
  // u of Eq. 2 in frames (double, for logging and tests).
  double unwrapped_frames(int frames_per_cycle) const noexcept {
    return static_cast<double>(cycle) * frames_per_cycle + static_cast<double>(frame);
  }

  // Largest whole-cycle count one advance may carry (2^62): far inside int64.
  static constexpr double kMaxTurns = 4611686018427387904.0;

  // u += delta_frames (any sign); keeps frame in [0, N). On error nothing changes.
  Result advance(S delta_frames, int frames_per_cycle) noexcept {
    if (!std::isfinite(delta_frames) || !std::isfinite(frame)) return Result::ErrorNonFinite;
    if (frames_per_cycle <= 0) return Result::ErrorInvalidConfig;
    const S n = static_cast<S>(frames_per_cycle);
    S f = frame + delta_frames;
    if (!std::isfinite(f)) return Result::ErrorMagnitudeOutOfRange;
    if (f > S(0) && f < n) {
      // Still in this cycle (most steps): no division. The general path gives the same: turns is 0,
      // or 1 where f / n rounds up to 1, and then (f - n) + n is f again, exactly (Sterbenz). A
      // zero takes the general path, which makes -0 a +0.
      frame = f;
      return Result::Ok;
    }
    const S turns = std::floor(f / n);
    if (!(std::fabs(static_cast<double>(turns)) < kMaxTurns)) {
      return Result::ErrorMagnitudeOutOfRange;
    }
    const auto whole = static_cast<std::int64_t>(turns);
    if ((whole > 0 && cycle > INT64_MAX - whole - 1) ||
        (whole < 0 && cycle < INT64_MIN - whole + 1)) {
      return Result::ErrorMagnitudeOutOfRange;  // the cycle counter itself would overflow
    }
    f -= turns * n;
    std::int64_t c = cycle + whole;
    if (f >= n) {  // rounding: f was a hair below a multiple of n
      f -= n;
      ++c;
    }
    if (f < S(0)) {
      f += n;
      --c;
    }
    if (f >= n) f = S(0);  // f + n rounded up to n for a tiny negative f
    frame = f;
    cycle = c;
    return Result::Ok;
  }

  // The advanced cursor, or *this unchanged when advance() refuses (check with advance()).
  PhaseCursor advanced(S delta_frames, int frames_per_cycle) const noexcept {
    PhaseCursor c = *this;
    c.advance(delta_frames, frames_per_cycle);
    return c;
  }

  bool is_finite() const noexcept { return std::isfinite(frame); }
};

}  // namespace phasesync
