// The README's three quick-start snippets, verbatim in spirit, so the documented API compiles
// and works (float, static bank, HCA defaults).
#include <catch2/catch.hpp>
#include <string>

#include "phasesync/phasesync.hpp"

namespace {

bool report(const std::string& message) {
  FAIL(message);
  return false;
}

phasesync::PaperMotionBank<float> bank;  // static storage, as in the README
phasesync::PhaseSynchronizer<float> sync;

bool setup(const std::string& gait_csv) {
  phasesync::SourceGait<float> source;
  std::string error;
  if (!phasesync::load_nominal_gait_csv(gait_csv, source, &error)) return report(error);
  if (auto v =
          phasesync::build_paper_motion_bank(phasesync::ExoskeletonModel<float>{}, source, bank);
      !v)
    return report(v.message);
  phasesync::SynchronizerConfig<float> config;
  if (auto v = decltype(sync)::validate(bank.view(), config); !v) return report(v.message);
  return sync.init(bank.view(), config) == phasesync::Result::Ok;
}

}  // namespace

TEST_CASE("README quick start", "[quickstart]") {
  REQUIRE(setup(std::string(PHASESYNC_DATA_DIR) + "/nominal_gait_fukuchi2018.csv"));
  phasesync::SynchronizerInput<float> in;
  phasesync::SynchronizerOutput<float> out;
  float human = 0.1f;  // the wearer is 0.1 cycle ahead
  int sent = 0;
  for (int k = 0; k < 600; ++k) {
    in.human_phase_cycles = human;
    in.human_phase_valid = true;
    in.cadence_scale = 1.0f;
    in.variant = 0;
    in.dt_s = 1.0f / 60.0f;
    switch (const phasesync::Result r = sync.step(in, out)) {
      case phasesync::Result::Ok:
      case phasesync::Result::HumanPhaseUnavailable:
        ++sent;
        break;
      default:
        FAIL(phasesync::to_string(r));
    }
    human += 1.0f / 62.0f;
  }
  CHECK(sent == 600);
  // HCA has pulled the reference onto the human clock (encoders at zero act as a constant robot
  // error, so a finite offset k_r e_r / k_h remains).
  CHECK(std::abs(out.human_error_cycles) < 0.06f);
}
