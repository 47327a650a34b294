// libFuzzer harness: load_motion_bank_csv on arbitrary text (docs/fuzzing.md), into a small bank
// (2 variants x 4 frames) so the capacity checks are reachable. A rejection needs a located
// one-line message and must leave the bank exactly as it was (it holds a known bank before every
// input).
#include <cstdint>
#include <memory>
#include <string>

#include "fuzz_support.hpp"
#include "phasesync/io/motion_bank.hpp"

namespace {

using Bank = phasesync::MotionBank<double, 2, 4>;

// Every number of a bank, in file order (bit patterns compared, so -0.0 != 0.0 and NaN == NaN).
std::string fingerprint(const Bank& bank) {
  std::string s =
      std::to_string(bank.num_variants()) + "/" + std::to_string(bank.frames_per_cycle()) + "/";
  auto put = [&](double x) { s.append(reinterpret_cast<const char*>(&x), sizeof x); };
  put(bank.frame_rate_hz());
  for (int v = 0; v < bank.num_variants(); ++v) {
    const auto& info = bank.variant(v);
    s += std::to_string(info.id);
    for (double x : {info.scales.hip, info.scales.knee, info.scales.ankle, info.stride_length_m}) {
      put(x);
    }
    for (int i = 0; i < bank.frames_per_cycle(); ++i) {
      phasesync::MotionFrame<double> f = bank.frame(v, i);
      phasesync::detail::visit_frame_fields(
          f, [&](std::string_view, std::string_view, double& x) { put(x); });
    }
  }
  return s;
}

// The bank every input starts from: one variant of three identity frames.
const Bank& known_bank() {
  static const std::unique_ptr<Bank> bank = [] {
    auto b = std::make_unique<Bank>();
    b->reset(3, 60.0);
    phasesync::MotionFrame<double> frames[3]{};
    phasesync::MotionVariantInfo<double> info;
    info.id = 7;
    info.scales = {1.0, 1.0, 1.0};
    info.stride_length_m = 1.0;
    b->add_variant(info, frames);
    return b;
  }();
  return *bank;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = phasesync_fuzz::write_scratch(data, size, ".bank.csv");
  static auto bank = std::make_unique<Bank>();
  static const std::string before = fingerprint(known_bank());
  *bank = known_bank();
  std::string error;
  const bool ok = phasesync::load_motion_bank_csv(path, *bank, &error);
  phasesync_fuzz::check_message(ok, error, path);
  if (!ok && fingerprint(*bank) != before) phasesync_fuzz::fail("a rejected file changed the bank");
  if (ok && !bank->view().validate()) phasesync_fuzz::fail("an accepted file gave an invalid bank");
  return 0;
}
