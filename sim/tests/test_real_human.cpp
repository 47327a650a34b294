// The real human clock of the timing studies (real_human.hpp): the replay's truth is the
// recording's, its chain estimate is causal and carries the calibrated offset, and a rollout
// past the recording or a bad file is refused with the file named.
#include <catch2/catch.hpp>
#include <cmath>
#include <stdexcept>

#include "phasesync/circular_phase.hpp"
#include "phasesync_sim/common/paper_bank.hpp"
#include "phasesync_sim/human/real_eval.hpp"
#include "phasesync_sim/human/real_human.hpp"

using namespace phasesync_sim;

namespace {
std::string walk(const std::string& name) {
  return default_data_dir() + "/real/" + name + ".csv";
}
}  // namespace

TEST_CASE("real human replay: truth, estimate and offset", "[real_human]") {
  const auto replays = load_real_human_replays({walk("walk_5_left")}, {walk("walk_6_left")},
                                               real_reconstructor_path(), std::nullopt);
  REQUIRE(replays.size() == 1);
  const RealHumanReplay& p = *replays.front();
  CHECK(p.offset_calibrated);
  CHECK(p.median_stride_s == Approx(1.063).margin(0.02));
  GaitSignal s;
  std::string error;
  REQUIRE(load_gait_signal(walk("walk_5_left"), s, &error));
  // The truth at a sample time is the recording's own phase.
  for (std::size_t k : {std::size_t(300), std::size_t(700)}) {
    CHECK(phasesync::wrap_signed_cycles(p.truth_at(p.time_s[k]) - s.truth_phase_cycles[k]) ==
          Approx(0).margin(1e-12));
  }
  // After 15 s the offset-corrected estimate is within a few % of a cycle of the truth, and
  // valid; the cadence is the person's (about 0.97 of nominal on walk_5).
  RealHumanConfig c{replays.front(), 15.0};
  double worst = 0;
  for (double t = 0; t < 20; t += 0.25) {
    const HumanPhaseEstimate e = real_human_estimate(c, t);
    REQUIRE(e.valid);
    worst =
        std::max(worst, std::fabs(phasesync::wrap_signed_cycles(
                            e.phase_cycles - phasesync::wrap_unit_cycles(e.true_phase_unwrapped))));
  }
  CHECK(worst < 0.08);
  CHECK(p.mean_cadence(15, 35) == Approx(0.97).margin(0.03));
  // Given offsets are used as given; the estimate moves by exactly the difference.
  const auto shifted = load_real_human_replays({walk("walk_5_left")}, {}, real_reconstructor_path(),
                                               p.offset_cycles + 0.1);
  CHECK_FALSE(shifted.front()->offset_calibrated);
  CHECK(phasesync::wrap_signed_cycles(p.estimate_phase_cycles[500] -
                                      shifted.front()->estimate_phase_cycles[500]) ==
        Approx(0.1).margin(1e-9));
  CHECK_THROWS_AS(real_human_estimate(c, p.duration_s()), std::out_of_range);
}

TEST_CASE("real human replay: bad inputs name the file", "[real_human]") {
  try {
    load_real_human_replays({"/nonexistent/walk.csv"}, {}, real_reconstructor_path(), 0.0);
    FAIL("no throw");
  } catch (const std::runtime_error& e) {
    CHECK(std::string(e.what()).find("/nonexistent/walk.csv") != std::string::npos);
  }
  // Without another recording there is nothing to calibrate the offset on.
  CHECK_THROWS_WITH(load_real_human_replays({walk("walk_5_left")}, {walk("walk_5_left")},
                                            real_reconstructor_path(), std::nullopt),
                    Catch::Contains("no other recording"));
}
