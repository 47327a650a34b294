// The real-data evaluation (real_eval.hpp, gait_signal.hpp; docs/real-data.md): the gait-signal
// loader accepts both formats and names file, line and field on bad input; the scoring recovers a
// known offset and error; the leave-one-out calibration uses only the other recordings; the
// output folder is complete; and the committed TUM walks load with truth.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "phasesync/circular_phase.hpp"
#include "phasesync_sim/common/paper_bank.hpp"
#include "phasesync_sim/human/real_eval.hpp"
#include "phasesync_sim/report/output_directory.hpp"

using namespace phasesync_sim;

namespace {

std::string write_file(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("phasesync_test_real_eval_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / name).string();
  std::ofstream(path) << text;
  return path;
}

std::string load_error(const std::string& name, const std::string& text) {
  GaitSignal s;
  s.path = "untouched";
  std::string error;
  CHECK_FALSE(load_gait_signal(write_file(name, text), s, &error));
  CHECK(s.path == "untouched");
  return error;
}

// A hip that swings at f Hz with a harmonic, its true phase shifted by `offset` from the hip's
// own, sampled at 19.76 Hz for `duration_s`, with angle noise.
GaitSignal synthetic_walk(double f, double offset, double duration_s, unsigned seed) {
  GaitSignal s;
  s.path = "synthetic_" + std::to_string(seed) + ".csv";
  s.angle_name = kGaitSignalHip;
  s.has_truth = s.has_rate = true;
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.005);
  for (double t = 0; t < duration_s; t += 1.0 / 19.76) {
    const double p = 2 * M_PI * f * t;
    s.time_s.push_back(t);
    s.angle_rad.push_back(0.35 * std::cos(p) + 0.05 * std::cos(2 * p + 0.4) + noise(rng));
    s.thigh_rate_radps.push_back(-0.35 * 2 * M_PI * f * std::sin(p));
    s.truth_phase_cycles.push_back(phasesync::wrap_unit_cycles(f * t + offset));
  }
  return s;
}

}  // namespace

TEST_CASE("gait-signal CSV: minimal format with every optional column", "[real_eval]") {
  GaitSignal s;
  std::string error;
  const std::string path =
      write_file("ok.csv",
                 "# comment\ntime_s,phase_cycles,thigh_rad,thigh_gyro_radps\n0,0.5,0.1,1\n"
                 "0.05,0.55,0.12,0.9\n");
  REQUIRE(load_gait_signal(path, s, &error));
  CHECK(s.size() == 2);
  CHECK(s.angle_name == "thigh_rad");
  CHECK(s.has_rate);
  CHECK(s.has_truth);
  CHECK_FALSE(s.has_imu);
  CHECK(s.angle_rad[1] == 0.12);
  CHECK(s.thigh_rate_radps[0] == 1.0);
  CHECK(s.truth_phase_cycles[1] == 0.55);

  GaitSignal bare;
  REQUIRE(
      load_gait_signal(write_file("bare.csv", "time_s,hip_rad\n0,0.1\n0.05,0.2\n"), bare, &error));
  CHECK_FALSE(bare.has_rate);
  CHECK_FALSE(bare.has_truth);
}

TEST_CASE("gait-signal CSV: bad input names file, line and field", "[real_eval]") {
  CHECK_THAT(load_error("missing.csv", "time_s,thigh_gyro_radps\n0,1\n"),
             Catch::Contains("missing.csv:1: field 'hip_rad': missing header column"));
  CHECK_THAT(load_error("text.csv", "time_s,hip_rad\n0,0.1\n0.05,0.1x\n"),
             Catch::Contains("text.csv:3: field 'hip_rad': not a number: '0.1x'"));
  CHECK_THAT(
      load_error("back.csv", "time_s,hip_rad\n0,0.1\n0.05,0.1\n0.04,0.1\n"),
      Catch::Contains("back.csv:4: field 'time_s': not strictly increasing (0.04 after 0.05)"));
  CHECK_THAT(load_error("empty.csv", ""),
             Catch::Contains("empty.csv:1: field 'time_s': empty file"));
  CHECK_THAT(load_error("header_only.csv", "time_s,hip_rad\n"),
             Catch::Contains("field 'time_s': no data rows"));
  CHECK_THAT(load_error("unknown.csv", "time_s,hip_rad,knee\n0,1,2\n"),
             Catch::Contains("field 'knee': unknown column"));
  CHECK_THAT(load_error("two_angles.csv", "time_s,hip_rad,thigh_rad\n0,1,2\n"),
             Catch::Contains("field 'thigh_rad': give one angle column"));
  CHECK_THAT(load_error("cells.csv", "time_s,hip_rad\n0\n"),
             Catch::Contains("cells.csv:2: field 'hip_rad': too few cells"));
  CHECK_THAT(load_error("nan.csv", "time_s,hip_rad\n0,nan\n"),
             Catch::Contains("nan.csv:2: field 'hip_rad': value is NaN"));
  CHECK_THAT(load_error("phase.csv", "time_s,hip_rad,phase_cycles\n0,0.1,1.0\n"),
             Catch::Contains("phase.csv:2: field 'phase_cycles': out of range [0, 1)"));
  GaitSignal s;
  std::string error;
  CHECK_FALSE(load_gait_signal("/nonexistent/walk.csv", s, &error));
  CHECK_THAT(error, Catch::Contains("/nonexistent/walk.csv: field 'file': cannot open file"));
}

TEST_CASE("real-data scoring recovers the offset, and calibrates on the other recordings",
          "[real_eval]") {
  const std::vector<GaitSignal> signals = {synthetic_walk(0.9, 0.20, 60, 1),
                                           synthetic_walk(1.0, 0.22, 60, 2),
                                           synthetic_walk(0.95, 0.30, 60, 3)};
  RealEvalConfig cfg;
  const RealEvalResult r = evaluate_real(signals, cfg);
  REQUIRE(r.recordings.size() == 3);
  double fitted[3];
  for (int i = 0; i < 3; ++i) {
    const PhaseMetrics& m = r.recordings[std::size_t(i)].metrics[0];
    REQUIRE(m.available);
    CHECK(m.valid_share == 1.0);
    CHECK(m.rmse_pct < 1.0);
    CHECK(m.mae_pct <= m.rmse_pct);
    CHECK(m.convergence_s >= 0.0);
    CHECK(m.convergence_s < 15.0);
    REQUIRE(m.calibrated);
    fitted[i] = m.fitted_offset_cycles;
    // The chain needs a reconstructor and IMU channels: absent here.
    CHECK_FALSE(r.recordings[std::size_t(i)].metrics[1].available);
    CHECK(r.recordings[std::size_t(i)].metrics[2].available);
  }
  // The truth is shifted by 0.20, 0.22 and 0.30 against the same hip: the fitted offsets differ
  // by the same amounts.
  CHECK(phasesync::wrap_signed_cycles(fitted[1] - fitted[0]) == Approx(-0.02).margin(0.005));
  CHECK(phasesync::wrap_signed_cycles(fitted[2] - fitted[0]) == Approx(-0.10).margin(0.005));
  // Leave-one-out: recording 2's offset comes from recordings 0 and 1 only, so it misses by
  // about 0.09 cycle, and its calibrated error shows it.
  const PhaseMetrics& m2 = r.recordings[2].metrics[0];
  CHECK(phasesync::wrap_signed_cycles(m2.calibrated_offset_cycles - (fitted[0] + fitted[1]) / 2) ==
        Approx(0.0).margin(1e-3));
  CHECK(m2.calibrated_rmse_pct > 8.0);
  CHECK(r.pooled[0].available);
  CHECK(r.pooled[0].rmse_pct < 1.0);
  CHECK(r.pooled[0].calibrated_rmse_pct > r.pooled[0].rmse_pct);
}

TEST_CASE("heel-contact calibration walk: the offset from the first strides only", "[real_eval]") {
  // Recording 2 of the test above, whose leave-one-out offset misses by 0.09 cycle: the heel
  // contacts of its own first strides give its offset, as a device's calibration walk would.
  GaitSignal s = synthetic_walk(0.95, 0.30, 60, 3);
  RealEvalConfig cfg;
  const RealEvalResult truth_contacts = evaluate_real({s}, cfg);
  const PhaseMetrics& m = truth_contacts.recordings[0].metrics[0];
  REQUIRE(m.heel_calibrated);
  CHECK(phasesync::wrap_signed_cycles(m.heel_offset_cycles - m.fitted_offset_cycles) ==
        Approx(0.0).margin(0.01));
  CHECK(m.heel_rmse_pct < 1.0);
  CHECK(m.heel_window_end_s > 0.0);
  CHECK(m.heel_scored < m.scored + 1);
  REQUIRE(truth_contacts.pooled[0].heel_calibrated);

  // A heel_contact column instead: contacts shifted by 0.1 cycle against the truth's 0.5 move the
  // learned offset by the same 0.1, and contacts after the walk are never used.
  s.has_heel_contact = true;
  s.heel_contact.assign(s.size(), 0);
  std::size_t marked = 0;
  for (std::size_t k = 1; k < s.size(); ++k) {
    const double a = phasesync::wrap_unit_cycles(s.truth_phase_cycles[k - 1] - 0.1);
    const double b = phasesync::wrap_unit_cycles(s.truth_phase_cycles[k] - 0.1);
    if (a < 0.5 && b >= 0.5) {
      s.heel_contact[k] = 1;
      ++marked;
    }
  }
  REQUIRE(marked > 20);
  const RealEvalResult shifted = evaluate_real({s}, cfg);
  const PhaseMetrics& ms = shifted.recordings[0].metrics[0];
  REQUIRE(ms.heel_calibrated);
  CHECK(phasesync::wrap_signed_cycles(ms.heel_offset_cycles - m.heel_offset_cycles) ==
        Approx(0.1).margin(0.03));
  // Contacts after the calibration walk change nothing.
  for (std::size_t k = s.size() / 2; k < s.size(); ++k) s.heel_contact[k] = 0;
  const RealEvalResult later_cut = evaluate_real({s}, cfg);
  const PhaseMetrics& mh = later_cut.recordings[0].metrics[0];
  CHECK(mh.heel_offset_cycles == ms.heel_offset_cycles);
  CHECK_THAT(real_eval_table(shifted), Catch::Contains("heel-calibrated"));
}

TEST_CASE("real-data evaluation without truth reports no error figures", "[real_eval]") {
  GaitSignal s = synthetic_walk(1.0, 0.0, 30, 4);
  s.has_truth = false;
  s.truth_phase_cycles.clear();
  const RealEvalResult r = evaluate_real({s}, RealEvalConfig{});
  CHECK_FALSE(r.recordings[0].metrics[0].available);
  CHECK_FALSE(r.pooled[0].available);
  CHECK_THAT(real_eval_table(r), Catch::Contains("| — |"));
}

TEST_CASE("real-data outputs are complete", "[real_eval]") {
  const std::vector<GaitSignal> signals = {synthetic_walk(0.9, 0.2, 30, 5)};
  const RealEvalResult r = evaluate_real(signals, RealEvalConfig{});
  const auto dir = std::filesystem::temp_directory_path() /
                   ("phasesync_test_real_eval_out_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  write_real_eval(r, signals, dir.string(), false);
  for (const char* f : {"summary.json", "table.md", "samples.csv", "synthetic_5.svg"}) {
    CHECK(std::filesystem::file_size(dir / f) > 100);
  }
  CHECK_NOTHROW(require_complete_output(dir.string()));
  CHECK_FALSE(std::filesystem::exists(dir.string() + ".incomplete"));
  // An earlier run is replaced only when asked.
  CHECK_THROWS_WITH(write_real_eval(r, signals, dir.string(), false),
                    Catch::Contains("--overwrite"));
  CHECK_NOTHROW(write_real_eval(r, signals, dir.string(), true));
  CHECK_NOTHROW(require_complete_output(dir.string()));
  std::filesystem::remove_all(dir);
}

TEST_CASE("the committed TUM walks load as recordings with truth", "[real_eval]") {
  for (const char* name : {"walk_4_left", "walk_5_right", "walk_mix_left"}) {
    GaitSignal s;
    std::string error;
    REQUIRE(load_gait_signal(default_data_dir() + "/real/" + name + ".csv", s, &error));
    CHECK(s.has_imu);
    CHECK(s.has_truth);
    CHECK(s.has_rate);
    CHECK(s.size() > 1000);
    // 19.76 Hz: every fifth sample of the 98.8 Hz source.
    CHECK((s.time_s.back() - s.time_s.front()) / double(s.size() - 1) ==
          Approx(1 / 19.76).epsilon(0.02));
  }
}
