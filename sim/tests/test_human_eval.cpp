// The human-side evaluation (human_eval.hpp, `phasesync-sim human`): the time-based baseline locks
// on a clean hip curve and stops at a standstill, the profile has the events of example 03, and
// the whole chain on the shipped reconstructor meets the bounds measured in docs/human-phase.md,
// flags the standstill and is deterministic per seed.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "phasesync/circular_phase.hpp"
#include "phasesync/frame_query.hpp"
#include "phasesync_sim/human_eval.hpp"
#include "phasesync_sim/paper_bank.hpp"
#include "phasesync_sim/time_based_phase.hpp"

using namespace phasesync_sim;

namespace {
const phasesync::PaperMotionBank<double>& bank() {
  static const auto b = build_paper_bank();
  return *b;
}

const HumanSensingModels& shipped_models() {
  static const HumanSensingModels m =
      load_human_sensing_models(bank().view(), default_reconstructor_path());
  return m;
}

// The bank's left hip played at cadence `scale` for `duration_s` at 60 Hz (no noise), then held
// at its last angle for `hold_s`; returns the steady RMSE (after 8 s) in % of the cycle and the
// time-based estimate's validity at the end.
struct CleanRun {
  double steady_rmse_pct = 0.0;
  bool valid_at_end_of_walk = false, valid_at_end = true;
};
CleanRun run_clean(double scale, double duration_s, double hold_s) {
  const phasesync::MotionBankView<double> view = bank().view();
  const int hip = phasesync::index(phasesync::Joint::LeftHip);
  const int n = view.frames_per_cycle();
  const double f = view.nominal_cycle_frequency_hz(), dt = 1.0 / 60.0;
  TimeBasedPhase tb(upward_mean_crossing_phase_cycles(view, 0, hip), 2.0);
  phasesync::CircularErrorStats<double> steady;
  CleanRun r;
  double phase = 0.3, held = 0.0;
  const long steps = std::lround((duration_s + hold_s) / dt);
  for (long k = 0; k < steps; ++k) {
    const double t = double(k) * dt;
    const bool walking = t < duration_s;
    phasesync::JointVector<double> q, qd;
    phasesync::interpolate_joints(view, 0, phasesync::wrap_unit_cycles(phase) * n, scale, q, qd);
    if (walking) held = q[hip];
    tb.step(held, t, dt);
    if (walking && t > 8.0 && tb.valid()) {
      steady.add(tb.phase_cycles(), phasesync::wrap_unit_cycles(phase));
    }
    if (walking) r.valid_at_end_of_walk = tb.valid();
    r.valid_at_end = tb.valid();
    if (walking) phase += scale * f * dt;
  }
  r.steady_rmse_pct = 100.0 * steady.rmse_cycles();
  return r;
}
}  // namespace

TEST_CASE("Time-based phase: locks on a clean hip curve and stops at a standstill",
          "[human_eval]") {
  for (double scale : {0.9, 1.0, 1.3}) {
    const CleanRun r = run_clean(scale, 30.0, 5.0);
    INFO("cadence " << scale << ": steady RMSE " << r.steady_rmse_pct << " %");
    // Measured 0.68 % (1.3x), 0.90 % (1.0x), 1.00 % (0.9x); example 03 reports 0.89 % at 1.0x
    // without noise. What remains on a clean curve is the saturation at the end of a cycle and
    // the running mean's ripple moving the crossing (a 2 s EMA over a 1 s cycle).
    CHECK(r.steady_rmse_pct < 1.5);
    CHECK(r.steady_rmse_pct > 0.0);
    CHECK(r.valid_at_end_of_walk);
    CHECK_FALSE(r.valid_at_end);  // a held hip has no crossing for more than two cycles
  }
  // Too short for two crossings: never valid.
  TimeBasedPhase tb(0.5, 2.0);
  for (int k = 0; k < 30; ++k) tb.step(0.3 * std::sin(6.0 * k / 60.0), k / 60.0, 1.0 / 60.0);
  CHECK_FALSE(tb.valid());
  CHECK(tb.crossings() < 2);
}

TEST_CASE("Human eval: the default profile is example 03's", "[human_eval]") {
  const HumanEvalOptions o;
  const HumanEvalProfile p = make_human_eval_profile(o);
  REQUIRE(p.events.size() == 8);
  CHECK(p.events.front().name == "start");
  CHECK(p.events[5].name == "to 1.3x");
  CHECK(p.events[5].at_s == Approx(100.0));
  CHECK(p.events[6].end_s == Approx(140.0));  // the last segment before the stop ends at it
  CHECK(p.stop_start_s == Approx(140.0));
  CHECK(p.go_s == Approx(140.0 + 0.8 + 5.0));
  CHECK(p.events.back().name == "go");
  CHECK(p.events.back().at_s == Approx(p.go_s));
  CHECK(p.script.duration_s == Approx(p.go_s + 20.0));
  CHECK(p.script.ramp_s == Approx(0.5));
  CHECK(p.script.validate(bank().view().num_variants()));
  // The script really stands still in the hold and walks at 1.3x after the step's ramp.
  CHECK(p.script.at(p.hold_start_s + 1.0).cadence_scale == Approx(0.0).margin(1e-12));
  CHECK(p.script.at(101.0).cadence_scale == Approx(1.3));
}

TEST_CASE("Human eval: the whole chain on the shipped reconstructor", "[human_eval]") {
  HumanEvalOptions o;
  o.write_svg = false;
  const HumanEvalRepeat r = run_human_eval_repeat(o, shipped_models(), bank().view(), 0);
  const PhaseEstimateMetrics& e = r.estimator;
  INFO("estimator RMSE " << e.rmse_pct << " %, steady " << e.steady_rmse_pct << " %, valid "
                         << e.valid_pct << " %, standstill invalid " << e.standstill_invalid_pct
                         << " %; time-based steady " << r.time_based.steady_rmse_pct << " %");
  CHECK(r.estimator_errors == 0);
  CHECK(r.samples > 3000);  // 165.8 s at 19.75 Hz
  // Measured over 5 repeats (seed 1): steady 0.51-1.19 %, overall 2.08-2.38 %, valid 94.7 %.
  CHECK(e.steady_rmse_pct < 2.0);
  CHECK(e.rmse_pct < 3.5);
  CHECK(e.valid_pct > 90.0);
  CHECK(r.time_based.steady_rmse_pct < 2.0);
  // Measured 77.6-78.6 %: the estimator needs about a second of the hold to see the standstill.
  CHECK(e.standstill_invalid_pct > 60.0);
  REQUIRE(e.convergence_s.size() == 8);
  for (double c : e.convergence_s) {
    CHECK(std::isfinite(c));
    CHECK(c < 8.0);  // measured at most 4.9 s (the start)
  }
  // Reconstruction on this run: measured hip RMSE 0.74-3.10 deg over 5 repeats.
  REQUIRE(r.reconstruction.size() == 3);
  CHECK(r.reconstruction[0].joint == "hip");
  CHECK(r.reconstruction[0].rmse_deg < 4.5);
  CHECK(r.reconstruction[0].mae_deg <= r.reconstruction[0].rmse_deg);
  for (const JointErrorMetrics& j : r.reconstruction) CHECK(j.rmse_deg > 0.0);
}

TEST_CASE("Human eval: deterministic per seed, different per repeat", "[human_eval]") {
  HumanEvalOptions o;
  o.segment_s = 12.0;  // a shorter profile keeps the test quick
  o.go_s = 12.0;
  const HumanEvalRepeat a = run_human_eval_repeat(o, shipped_models(), bank().view(), 1);
  const HumanEvalRepeat b = run_human_eval_repeat(o, shipped_models(), bank().view(), 1);
  const HumanEvalRepeat c = run_human_eval_repeat(o, shipped_models(), bank().view(), 2);
  CHECK(a.imu_seed == b.imu_seed);
  CHECK(a.estimator.rmse_pct == b.estimator.rmse_pct);
  CHECK(a.time_based.rmse_pct == b.time_based.rmse_pct);
  CHECK(a.reconstruction[0].rmse_deg == b.reconstruction[0].rmse_deg);
  CHECK(a.series.estimator_phase == b.series.estimator_phase);
  CHECK(a.imu_seed != c.imu_seed);
  CHECK(a.reconstruction[0].rmse_deg != c.reconstruction[0].rmse_deg);
  // The truth is the walk's own phase: it advances by the integrated cadence.
  REQUIRE(a.series.t_s.size() > 100);
  CHECK(a.series.true_phase.front() >= 0.0);
  CHECK(a.series.true_phase.front() < 1.0);
}

TEST_CASE("Human eval: outputs written for the plumbing model", "[human_eval]") {
  const std::string here = __FILE__;  // <root>/sim/tests/test_human_eval.cpp
  HumanEvalOptions o;
  o.reconstructor_path =
      here.substr(0, here.rfind("/sim/tests/")) + "/tests/data/test_reconstructor.safetensors";
  o.repeats = 2;
  o.segment_s = 5.0;
  o.go_s = 5.0;
  o.out_dir = (std::filesystem::temp_directory_path() /
               ("phasesync_human_eval_test_" + std::to_string(::getpid())))
                  .string();
  std::filesystem::remove_all(o.out_dir);
  const HumanEvalResult r = run_human_eval(o, bank().view());
  REQUIRE(r.repeats.size() == 2);
  CHECK(r.repeats[1].series.t_s.empty());  // only repeat 0 keeps its series
  write_human_eval_outputs(o, r);
  for (const char* f : {"summary.json", "table.md", "human_phase.svg", "series_repeat0.csv"}) {
    INFO(f);
    CHECK(std::filesystem::file_size(o.out_dir + "/" + f) > 100);
  }
  std::ifstream in(o.out_dir + "/summary.json");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string json = ss.str();
  CHECK(json.find("\"over_repeats\"") != std::string::npos);
  CHECK(json.find("\"standstill_invalid_pct\"") != std::string::npos);
  CHECK(json.find("\"event\": \"go\"") != std::string::npos);
  CHECK(json.find("nan") == std::string::npos);  // non-finite values are written as null
  const std::string table = human_eval_table_md(o, r);
  CHECK(table.find("| estimator |") != std::string::npos);
  CHECK(table.find("| time-based |") != std::string::npos);
  CHECK(table.find("| hip |") != std::string::npos);
  HumanEvalOptions bad = o;
  bad.repeats = 0;
  CHECK_THROWS_AS(run_human_eval(bad, bank().view()), std::invalid_argument);
}
