// IMU recording CSV (imu_recording.hpp, docs/imu-corpus.md): bit-exact round trip with and
// without the truth columns, one case per error class with the exact located message, the
// output left unchanged on failure, and a fixed-seed fuzz of truncations, byte corruptions and
// line edits that must never crash and never accept an inconsistent recording.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "phasesync/io/imu_recording.hpp"
#include "support/test_files.hpp"

using namespace phasesync;
using phasesync_test::join;
using phasesync_test::read_lines;
using phasesync_test::with_cell;
using phasesync_test::write_temp_file;

namespace {

std::string temp_dir_file(const std::string& name) {
  return phasesync_test::temp_dir() + "/" + name;
}

// A recording of `n` samples with values spanning many magnitudes (so the shortest round-trip
// form is exercised), jittered increasing time.
ImuRecording make_recording(std::size_t n, bool truth, unsigned seed = 1) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  ImuRecording r;
  r.has_truth = truth;
  double t = 0.125;
  for (std::size_t k = 0; k < n; ++k) {
    r.time_s.push_back(t);
    t += 0.0506 * (1.0 + 0.05 * u(rng));
    std::array<double, kImuChannels> imu{};
    for (double& x : imu) x = u(rng) * std::pow(10.0, 3.0 * u(rng));
    r.imu.push_back(imu);
    r.angles_rad.push_back({u(rng), u(rng) + 1.0, u(rng) * 0.3});
    if (truth) {
      r.phase_cycles.push_back(0.5 * (u(rng) + 1.0));
      r.cadence_scale.push_back(1.0 + 0.5 * u(rng));
    }
  }
  return r;
}

bool same_data(const ImuRecording& a, const ImuRecording& b) {
  return a.time_s == b.time_s && a.imu == b.imu && a.angles_rad == b.angles_rad &&
         a.has_truth == b.has_truth && a.phase_cycles == b.phase_cycles &&
         a.cadence_scale == b.cadence_scale;
}

// Lines of a small valid file: line 1 a comment, line 2 the header, lines 3.. the rows.
std::vector<std::string> valid_lines(bool truth = false) {
  const std::string path = temp_dir_file("imu_valid.csv");
  std::string error;
  REQUIRE(save_imu_recording(path, make_recording(4, truth), "a comment", &error));
  return read_lines(path);
}

// Writes lines to <temp>/name and loads it, expecting failure with exactly `message`, where
// "<file>" stands for the path; checks that `out` is untouched.
void expect_error(const std::string& name, const std::vector<std::string>& lines,
                  const std::string& message) {
  const std::string path = write_temp_file(name, join(lines, '\n') + "\n");
  ImuRecording out = make_recording(3, true, 99);
  out.path = "before";
  const ImuRecording before = out;
  std::string error;
  CHECK_FALSE(load_imu_recording(path, out, &error));
  std::string expected = message;
  expected.replace(expected.find("<file>"), 6, path);
  CHECK(error == expected);
  CHECK(same_data(out, before));
  CHECK(out.path == "before");
}

}  // namespace

TEST_CASE("IMU recording: channel names are the model's input order", "[imu_recording]") {
  CHECK(std::string(imu_channel_name(0)) == "thigh_acc_x");
  CHECK(std::string(imu_channel_name(4)) == "thigh_gyro_y");
  CHECK(std::string(imu_channel_name(8)) == "thigh_yaw");
  CHECK(std::string(imu_channel_name(9)) == "shank_acc_x");
  CHECK(std::string(imu_channel_name(17)) == "shank_yaw");
  CHECK(std::string(imu_channel_name(18)) == "invalid");
  CHECK(std::string(imu_channel_name(-1)) == "invalid");
  const std::vector<std::string> lines = valid_lines(true);
  CHECK(lines[1] ==
        "time_s,thigh_acc_x,thigh_acc_y,thigh_acc_z,thigh_gyro_x,thigh_gyro_y,thigh_gyro_z,"
        "thigh_roll,thigh_pitch,thigh_yaw,shank_acc_x,shank_acc_y,shank_acc_z,shank_gyro_x,"
        "shank_gyro_y,shank_gyro_z,shank_roll,shank_pitch,shank_yaw,hip_rad,knee_rad,ankle_rad,"
        "phase_cycles,cadence_scale");
}

TEST_CASE("IMU recording: save -> load is bit-exact", "[imu_recording]") {
  for (const bool truth : {false, true}) {
    const ImuRecording r = make_recording(500, truth, truth ? 2 : 3);
    const std::string path = temp_dir_file(truth ? "rt_truth.csv" : "rt.csv");
    std::string error;
    REQUIRE(save_imu_recording(path, r, "seed=1, variant=9\nsecond line", &error));
    ImuRecording back;
    REQUIRE(load_imu_recording(path, back, &error));
    CHECK(same_data(back, r));
    CHECK(back.size() == 500);
    CHECK(back.path == path);
    const std::vector<std::string> lines = read_lines(path);
    CHECK(lines[0] == "# seed=1, variant=9");
    CHECK(lines[1] == "# second line");
  }
  // Comments and blank lines between rows, CRLF endings, spaces around cells, a leading '+'.
  std::vector<std::string> lines = valid_lines();
  lines.insert(lines.begin() + 3, "# a note in the middle");
  lines.insert(lines.begin() + 4, "");
  for (std::string& l : lines) l += "\r";
  lines[2] = with_cell({lines[2]}, 0, 1, " +0.5 ")[0];
  const std::string path = write_temp_file("imu_lenient.csv", join(lines, '\n'));
  ImuRecording back;
  std::string error;
  REQUIRE(load_imu_recording(path, back, &error));
  CHECK(back.size() == 4);
  CHECK(back.imu[0][0] == 0.5);
}

TEST_CASE("IMU recording: every error names file, line, field and reason", "[imu_recording]") {
  const std::vector<std::string> v = valid_lines();  // line 1 comment, 2 header, 3-6 rows

  SECTION("file not found") {
    ImuRecording out;
    std::string error;
    CHECK_FALSE(load_imu_recording("/nonexistent/x.csv", out, &error));
    CHECK(error == "/nonexistent/x.csv: field 'file': cannot open file: No such file or directory");
  }
  SECTION("empty file and comments only") {
    expect_error("imu_empty.csv", {}, "<file>:1: field 'time_s': empty file: no header row");
    const std::string path = write_temp_file("imu_empty0.csv", "");
    ImuRecording out;
    std::string error;
    CHECK_FALSE(load_imu_recording(path, out, &error));
    CHECK(error == path + ": field 'time_s': empty file: no header row");
    expect_error("imu_comments.csv", {"# a", "# b"},
                 "<file>:2: field 'time_s': empty file: no header row");
  }
  SECTION("header only") {
    expect_error("imu_header_only.csv", {v[0], v[1]}, "<file>:2: field 'time_s': no data rows");
  }
  SECTION("missing header column") {
    std::vector<std::string> l = v;
    l[1] = l[1].substr(0, l[1].rfind(','));  // drop ankle_rad
    expect_error("imu_missing_col.csv", l,
                 "<file>:2: field 'ankle_rad': missing header column (21 columns, expected 22)");
    std::vector<std::string> t = valid_lines(true);
    t[1] = t[1].substr(0, t[1].rfind(','));  // phase_cycles without cadence_scale
    expect_error("imu_missing_truth.csv", t,
                 "<file>:2: field 'cadence_scale': missing header column (23 columns, expected "
                 "24)");
  }
  SECTION("wrong or extra header column") {
    expect_error("imu_wrong_col.csv", with_cell(v, 1, 5, "thigh_gyro_q"),
                 "<file>:2: field 'thigh_gyro_y': header column 6 should be 'thigh_gyro_y', got "
                 "'thigh_gyro_q'");
    std::vector<std::string> l = valid_lines(true);
    l[1] += ",extra";
    expect_error("imu_extra_col.csv", l, "<file>:2: field 'extra': unexpected extra column");
  }
  SECTION("too few and too many cells") {
    std::vector<std::string> l = v;
    l[4] = l[4].substr(0, l[4].rfind(','));
    expect_error("imu_few.csv", l, "<file>:5: field 'ankle_rad': too few cells: 21, expected 22");
    l = v;
    l[3] += ",1";
    expect_error("imu_many.csv", l, "<file>:4: field 'row': too many cells: 23, expected 22");
  }
  SECTION("non-numeric, empty and non-finite cells") {
    expect_error("imu_nan_text.csv", with_cell(v, 3, 5, "abc"),
                 "<file>:4: field 'thigh_gyro_y': not a number ('abc')");
    expect_error("imu_empty_cell.csv", with_cell(v, 2, 20, ""),
                 "<file>:3: field 'knee_rad': not a number ('')");
    expect_error("imu_junk.csv", with_cell(v, 5, 0, "1.5s"),
                 "<file>:6: field 'time_s': not a number ('1.5s')");
    expect_error("imu_nan.csv", with_cell(v, 2, 19, "nan"),
                 "<file>:3: field 'hip_rad': not finite ('nan')");
    expect_error("imu_inf.csv", with_cell(v, 4, 18, "-inf"),
                 "<file>:5: field 'shank_yaw': not finite ('-inf')");
    expect_error("imu_huge.csv", with_cell(v, 4, 1, "1e999"),
                 "<file>:5: field 'thigh_acc_x': not finite ('1e999')");
  }
  SECTION("time not strictly increasing") {
    std::vector<std::string> l = with_cell(with_cell(v, 3, 0, "1.30"), 4, 0, "1.25");
    expect_error("imu_time_back.csv", with_cell(l, 2, 0, "1.0"),
                 "<file>:5: field 'time_s': not strictly increasing (1.25 after 1.30)");
    l = with_cell(with_cell(v, 2, 0, "2"), 3, 0, "2.0");
    expect_error("imu_time_equal.csv", l,
                 "<file>:4: field 'time_s': not strictly increasing (2.0 after 2)");
  }
}

TEST_CASE("IMU recording: save refuses what the loader would reject", "[imu_recording]") {
  const std::string path = temp_dir_file("imu_refused.csv");
  std::string error;
  ImuRecording r = make_recording(5, true);
  r.time_s[3] = r.time_s[2];
  CHECK_FALSE(save_imu_recording(path, r, &error));
  CHECK(error == path + ": cannot save: time_s not strictly increasing at sample 3");
  r = make_recording(5, true);
  r.imu[1][4] = std::nan("");
  CHECK_FALSE(save_imu_recording(path, r, &error));
  CHECK(error == path + ": cannot save: field 'thigh_gyro_y' of sample 1 is not finite");
  r = make_recording(5, true);
  r.cadence_scale.pop_back();
  CHECK_FALSE(save_imu_recording(path, r, &error));
  CHECK_FALSE(save_imu_recording(path, ImuRecording{}, &error));
  CHECK_FALSE(save_imu_recording("/nonexistent/dir/x.csv", make_recording(2, false), &error));
  CHECK(error == "/nonexistent/dir/x.csv: cannot open file for writing");
}

TEST_CASE("IMU recording: fuzzed files never crash or load inconsistent data", "[imu_recording]") {
  const std::string good_path = temp_dir_file("imu_fuzz_source.csv");
  std::string error;
  REQUIRE(save_imu_recording(good_path, make_recording(12, true, 7), "fuzz", &error));
  const std::string good = phasesync_test::read_text(good_path);
  std::mt19937 rng(20240611);
  const std::string garbage = ",\n#-+.e0123456789nainf \t\r\xff";
  int accepted = 0, rejected = 0;
  for (int trial = 0; trial < 1500; ++trial) {
    std::string text = good;
    switch (trial % 4) {
      case 0:  // truncation at any byte
        text.resize(std::uniform_int_distribution<std::size_t>(0, text.size())(rng));
        break;
      case 1:  // byte corruptions
        for (int k = 0; k < 1 + trial % 7; ++k) {
          const std::size_t at =
              std::uniform_int_distribution<std::size_t>(0, text.size() - 1)(rng);
          text[at] =
              garbage[std::uniform_int_distribution<std::size_t>(0, garbage.size() - 1)(rng)];
        }
        break;
      case 2: {  // delete or duplicate a line
        std::vector<std::string> lines = phasesync_test::split(text, '\n');
        const std::size_t at = std::uniform_int_distribution<std::size_t>(0, lines.size() - 1)(rng);
        if (rng() % 2) {
          lines.erase(lines.begin() + long(at));
        } else {
          lines.insert(lines.begin() + long(at), lines[at]);
        }
        text = join(lines, '\n');
        break;
      }
      default:  // insertion of random bytes
        text.insert(std::uniform_int_distribution<std::size_t>(0, text.size())(rng),
                    std::string(1 + trial % 5, garbage[std::size_t(trial) % garbage.size()]));
        break;
    }
    const std::string path = write_temp_file("imu_fuzz.csv", text);
    ImuRecording out = make_recording(2, false, 5);
    const ImuRecording before = out;
    error.clear();
    if (load_imu_recording(path, out, &error)) {
      ++accepted;
      REQUIRE(out.size() > 0);
      REQUIRE(out.imu.size() == out.size());
      REQUIRE(out.angles_rad.size() == out.size());
      REQUIRE(out.phase_cycles.size() == (out.has_truth ? out.size() : 0));
      for (std::size_t k = 0; k < out.size(); ++k) {
        REQUIRE(std::isfinite(out.time_s[k]));
        if (k > 0) REQUIRE(out.time_s[k] > out.time_s[k - 1]);
        for (const double x : out.imu[k]) REQUIRE(std::isfinite(x));
      }
    } else {
      ++rejected;
      REQUIRE(error.rfind(path, 0) == 0);  // every message starts with the file
      REQUIRE(same_data(out, before));
    }
  }
  INFO("accepted " << accepted << ", rejected " << rejected);
  CHECK(rejected > 500);
  CHECK(accepted > 50);  // e.g. truncation at a line end, a changed digit
}
