// The unwrapped reference cursor u of Eq. 2, in frames of the motion bank.
//
// u grows without bound while the gait goes on. Storing it as one scalar would cost a float cursor
// its resolution within hours (at 2^24 frames a float cannot represent a fraction of a frame), so
// the cursor is kept as an integer cycle count plus a position inside the cycle, in [0, N) frames.
// The unwrapped value u = cycle * N + frame is available in double for logging.
#pragma once

#include <cmath>
#include <cstdint>

#include "phasesync/circular_phase.hpp"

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

  // u += delta_frames (any sign, any size); keeps frame in [0, N).
  void advance(S delta_frames, int frames_per_cycle) noexcept {
    const S n = static_cast<S>(frames_per_cycle);
    S f = frame + delta_frames;
    const S turns = std::floor(f / n);
    f -= turns * n;
    std::int64_t c = cycle + static_cast<std::int64_t>(turns);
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
  }

  PhaseCursor advanced(S delta_frames, int frames_per_cycle) const noexcept {
    PhaseCursor c = *this;
    c.advance(delta_frames, frames_per_cycle);
    return c;
  }

  bool is_finite() const noexcept { return std::isfinite(frame); }
};

}  // namespace phasesync
