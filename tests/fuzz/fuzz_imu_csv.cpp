// libFuzzer harness: load_imu_recording on arbitrary text (docs/fuzzing.md). A rejection needs a
// located one-line message and must leave the output recording as it was; an accepted file gives
// columns of equal length, finite values and strictly increasing time.
#include <cmath>
#include <cstdint>
#include <string>

#include "fuzz_support.hpp"
#include "phasesync/io/imu_recording.hpp"

namespace {
bool same(const phasesync::ImuRecording& a, const phasesync::ImuRecording& b) {
  return a.path == b.path && a.time_s == b.time_s && a.imu == b.imu &&
         a.angles_rad == b.angles_rad && a.has_truth == b.has_truth &&
         a.phase_cycles == b.phase_cycles && a.cadence_scale == b.cadence_scale;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = phasesync_fuzz::write_scratch(data, size, ".imu.csv");
  phasesync::ImuRecording known;
  known.path = "known";
  known.time_s = {0.0, 0.05};
  known.imu.resize(2);
  known.imu[1][3] = 1.5;
  known.angles_rad.resize(2);
  known.has_truth = true;
  known.phase_cycles = {0.0, 0.1};
  known.cadence_scale = {1.0, 1.0};
  phasesync::ImuRecording rec = known;
  std::string error;
  const bool ok = phasesync::load_imu_recording(path, rec, &error);
  phasesync_fuzz::check_message(ok, error, path);
  if (!ok) {
    if (!same(rec, known)) phasesync_fuzz::fail("a rejected file changed the recording");
    return 0;
  }
  const std::size_t n = rec.size();
  if (n == 0 || rec.imu.size() != n || rec.angles_rad.size() != n ||
      (rec.has_truth && (rec.phase_cycles.size() != n || rec.cadence_scale.size() != n))) {
    phasesync_fuzz::fail("an accepted file gave columns of different lengths");
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (!std::isfinite(rec.time_s[k]) || (k > 0 && !(rec.time_s[k] > rec.time_s[k - 1]))) {
      phasesync_fuzz::fail("an accepted file gave non-finite or non-increasing time");
    }
  }
  return 0;
}
