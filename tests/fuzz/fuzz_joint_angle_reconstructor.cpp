// libFuzzer harness: JointAngleReconstructor<float>::load on arbitrary bytes taken as a
// safetensors file (docs/fuzzing.md), for the default architecture (seeds: the shipped models)
// and the small FuzzReconstructorDims (seeds: write_seeds). A rejection needs a located one-line
// message and leaves the reconstructor unloaded (documented, also when it held a model before);
// an accepted model must run one step without NaN/Inf in an Ok output.
#include <cstdint>
#include <string>

#include "fuzz_dims.hpp"
#include "fuzz_support.hpp"
#include "phasesync/io/joint_angle_reconstructor.hpp"

namespace {

template <typename Dims>
void load_and_step(const phasesync::SafetensorsFile& f, const std::string& label) {
  static phasesync::JointAngleReconstructor<float, Dims> r;  // keeps the last accepted model
  std::string error;
  const bool ok = r.load(f, &error);
  phasesync_fuzz::check_message(ok, error, label);
  phasesync::ReconstructorInput<float, Dims> in;
  phasesync::ReconstructorOutput<float, Dims> out;
  const phasesync::Result step = r.step(in, out);
  if (!ok) {
    if (r.is_loaded() || step != phasesync::Result::ErrorNotInitialized) {
      phasesync_fuzz::fail("a rejected model left the reconstructor loaded");
    }
    return;
  }
  if (step == phasesync::Result::Ok && !out.angles_rad.allFinite()) {
    phasesync_fuzz::fail("Ok with NaN/Inf");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string label = "input.safetensors";
  phasesync::SafetensorsFile f;
  if (!phasesync_fuzz::parse_safetensors(data, size, label, f)) return 0;
  load_and_step<phasesync::ReconstructorDims>(f, label);
  load_and_step<FuzzReconstructorDims>(f, label);
  return 0;
}
