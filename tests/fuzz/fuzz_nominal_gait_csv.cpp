// libFuzzer harness: load_nominal_gait_csv on arbitrary text (docs/fuzzing.md). A rejection needs
// a located one-line message and must leave the output gait as it was; an accepted file gives
// finite joint angles.
#include <cstdint>
#include <cstring>
#include <string>

#include "fuzz_support.hpp"
#include "phasesync/io/source_gait.hpp"

namespace {
using Gait = phasesync::SourceGait<double, phasesync::paper::kFramesPerCycle>;

bool same(const Gait& a, const Gait& b) {
  if (a.frames_per_cycle != b.frames_per_cycle) return false;
  if (std::memcmp(&a.source_pelvic_tilt_deg, &b.source_pelvic_tilt_deg, sizeof(double)) != 0) {
    return false;
  }
  for (std::size_t i = 0; i < a.joint_position_rad.size(); ++i) {
    for (int j = 0; j < a.joint_position_rad[i].size(); ++j) {
      const double x = a.joint_position_rad[i][j], y = b.joint_position_rad[i][j];
      if (std::memcmp(&x, &y, sizeof x) != 0) return false;
    }
  }
  return true;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = phasesync_fuzz::write_scratch(data, size, ".gait.csv");
  Gait known;
  known.frames_per_cycle = 5;
  known.source_pelvic_tilt_deg = -3.25;
  for (std::size_t i = 0; i < known.joint_position_rad.size(); ++i) {
    known.joint_position_rad[i].setConstant(double(i) * 0.01);
  }
  Gait gait = known;
  std::string error;
  const bool ok = phasesync::load_nominal_gait_csv(path, gait, &error);
  phasesync_fuzz::check_message(ok, error, path);
  if (!ok && !same(gait, known)) phasesync_fuzz::fail("a rejected file changed the gait");
  if (ok) {
    for (int i = 0; i < gait.frames_per_cycle; ++i) {
      if (!gait.frame(i).allFinite()) phasesync_fuzz::fail("an accepted file gave NaN/Inf");
    }
  }
  return 0;
}
