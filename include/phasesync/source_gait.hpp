// The loaded source gait cycle of the motion family (Section V), apart from its CSV loader
// (io/source_gait.hpp), so that building a bank from it (motion_family.hpp) needs no file I/O: the
// six exoskeleton joint angles at the bank's frame count, phase 0 = right heel strike.
#pragma once

#include <array>
#include <cstddef>

#include "phasesync/exoskeleton_model.hpp"
#include "phasesync/paper_defaults.hpp"

namespace phasesync {

// Typical anterior pelvic tilt of healthy adults in walking, about 10 deg (sagittal pelvis angle
// against the horizontal-vertical lab frame); see docs/motion-family.md "Pelvic tilt".
inline constexpr double kDefaultSourcePelvicTiltDeg = 10.0;

struct NominalGaitConfig {
  int frames_per_cycle = paper::kFramesPerCycle;  // N, 62 in the paper (Section VI-A)
  double source_pelvic_tilt_deg = kDefaultSourcePelvicTiltDeg;
  int source_rows = 101;  // the file's 0..100 % grid in 1 % steps
};

// One source cycle of exoskeleton joint angles (paper joint order, radians), frames i = 0..N-1 at
// phase i / N; phase 0 = right heel strike.
template <typename S, int MaxFrames = paper::kFramesPerCycle>
struct SourceGait {
  static constexpr int kMaxFrames = MaxFrames;
  int frames_per_cycle = 0;
  double source_pelvic_tilt_deg = kDefaultSourcePelvicTiltDeg;
  std::array<JointVector<S>, MaxFrames> joint_position_rad{};

  const JointVector<S>& frame(int i) const noexcept {
    return joint_position_rad[static_cast<std::size_t>(i)];
  }
};

}  // namespace phasesync
