// The bank and the input ring shared by bench_step (Google Benchmark) and bench_step_instructions
// (the callgrind driver): the paper's 17-variant bank built from data/nominal_gait_fukuchi2018.csv
// and 1024 precomputed synchronizer inputs along a walk at cadence 1.1.
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "phasesync/io/source_gait.hpp"
#include "phasesync/motion_family.hpp"
#include "phasesync/phasesync.hpp"

#ifndef PHASESYNC_DATA_DIR
#define PHASESYNC_DATA_DIR "data"
#endif

namespace phasesync_bench {

using namespace phasesync;

constexpr int kRingSize = 1024;  // distinct inputs, cycled through
constexpr double kCadence = 1.1;
constexpr int kVariant = 9;  // the paper's reported triple; any variant costs the same

inline std::string g_gait_csv = std::string(PHASESYNC_DATA_DIR) + "/nominal_gait_fukuchi2018.csv";

template <typename S>
const PaperMotionBank<S>& paper_bank() {
  static const std::unique_ptr<PaperMotionBank<S>> bank = [] {
    auto b = std::make_unique<PaperMotionBank<S>>();
    SourceGait<S> source;
    std::string error;
    if (!load_nominal_gait_csv(g_gait_csv, source, &error)) {
      std::fprintf(stderr, "bench: %s\n", error.c_str());
      std::exit(1);
    }
    if (const Validation v = build_paper_motion_bank(ExoskeletonModel<S>{}, source, *b); !v) {
      std::fprintf(stderr, "bench: motion bank: %s\n", v.message);
      std::exit(1);
    }
    return b;
  }();
  return *bank;
}

// A ring of synchronizer inputs along a walk at kCadence: human phase slightly ahead of the
// cursor, encoders from the reference a small (+-0.03 cycle) varying offset behind.
template <typename S>
struct InputRing {
  std::vector<SynchronizerInput<S>> inputs;
  std::vector<PhaseCursor<S>> cursors;  // the cursor the encoders were generated around

  InputRing() {
    const MotionBankView<S> view = paper_bank<S>().view();
    const int n = view.frames_per_cycle();
    const S dt = S(1) / S(paper::kControlRateHz);
    const S advance = cursor_advance_frames(view.frame_rate_hz(), dt, S(kCadence), S(0));
    PhaseCursor<S> cursor;
    for (int k = 0; k < kRingSize; ++k) {
      SynchronizerInput<S> in;
      const S offset = S(-0.02) + S(0.03) * S(std::sin(0.05 * k));
      in.variant = kVariant;
      in.cadence_scale = S(kCadence);
      in.dt_s = dt;
      in.human_phase_cycles = cursor.phase_cycles(n) + S(0.01);
      interpolate_joints(view, kVariant, cursor.frame + offset * S(n), S(kCadence),
                         in.joint_position_rad, in.joint_velocity_radps);
      inputs.push_back(in);
      cursors.push_back(cursor);
      cursor.advance(advance, n);
    }
  }
};

template <typename S>
const InputRing<S>& ring() {
  static const InputRing<S> r;
  return r;
}

}  // namespace phasesync_bench
