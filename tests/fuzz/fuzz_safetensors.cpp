// libFuzzer harness: SafetensorsFile::parse on arbitrary bytes (docs/fuzzing.md). A rejection needs
// a located one-line message and leaves the file object empty; an accepted file must convert every
// tensor (ASan checks the reads stay inside the buffer).
#include <cstdint>
#include <string>
#include <vector>

#include "fuzz_support.hpp"
#include "phasesync/io/safetensors.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string label = "input.safetensors";
  phasesync::SafetensorsFile f;
  std::string error;
  const bool ok = f.parse(std::string(reinterpret_cast<const char*>(data), size), label, &error);
  phasesync_fuzz::check_message(ok, error, label);
  if (!ok) {
    if (!f.tensors().empty() || !f.metadata().empty() || !f.path().empty()) {
      phasesync_fuzz::fail("a rejected file left tensors, metadata or a path behind");
    }
    return 0;
  }
  std::vector<float> values;
  for (const phasesync::TensorInfo& t : f.tensors()) {
    if (!f.read_tensor(t.name, values, &error)) phasesync_fuzz::fail("listed tensor not readable");
    if (values.size() != t.numel) phasesync_fuzz::fail("element count differs from the shape");
  }
  return 0;
}
