// Source gait loading and treatment (nominal_gait.hpp; Section V source cycle, Section VI-A frame
// count). Malformed files are written by the test into a temporary directory, each a one-line
// edit of the real data file, so every error path is exercised against realistic content.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "phasesync/io/source_gait.hpp"
#include "support/test_files.hpp"

using phasesync::joint_index;
using phasesync::JointGroup;
using phasesync::Side;

namespace {

const std::string kGaitPath = std::string(PHASESYNC_DATA_DIR) + "/nominal_gait_fukuchi2018.csv";

double deg2rad(double d) {
  return d * 3.14159265358979323846 / 180.0;
}

}  // namespace

TEST_CASE("nominal gait: the shipped file parses as 101 rows on the 1 % grid", "[nominal_gait]") {
  phasesync::SourceGaitTable table;
  std::string error;
  REQUIRE(phasesync::parse_source_gait_csv(kGaitPath, table, &error));
  REQUIRE(table.rows() == 101);
  CHECK(table.percent_cycle.front() == 0.0);
  CHECK(table.percent_cycle.back() == 100.0);
  // First data row of the file (hip_r_mean = 31.0684, knee_l_mean = 0.5098).
  CHECK(table.mean_deg[0][0] == Approx(31.0684).margin(1e-12));
  CHECK(table.mean_deg[4][0] == Approx(0.5098).margin(1e-12));
}

TEMPLATE_TEST_CASE("nominal gait: treatment follows the documented decisions", "[nominal_gait]",
                   float, double) {
  using S = TestType;
  const double tol = std::is_same<S, float>::value ? 2e-6 : 1e-12;
  phasesync::SourceGaitTable table;
  std::string error;
  REQUIRE(phasesync::parse_source_gait_csv(kGaitPath, table, &error));
  phasesync::SourceGait<S> gait;
  REQUIRE(phasesync::load_nominal_gait_csv(kGaitPath, gait, &error));
  REQUIRE(gait.frames_per_cycle == 62);
  const auto& m = table.mean_deg;  // hip_r, knee_r, ankle_r, hip_l, knee_l, ankle_l

  SECTION("frame 0 = average of the 0 % and 100 % rows of both sides, hip minus pelvic tilt") {
    for (int g = 0; g < 3; ++g) {
      const std::size_t r = std::size_t(g), l = std::size_t(g + 3);
      double expected = 0.25 * (m[r][0] + m[r][100] + m[l][0] + m[l][100]);
      if (g == 0) expected -= 10.0;
      CHECK(double(gait.frame(0)[joint_index(JointGroup(g), Side::Right)]) ==
            Approx(deg2rad(expected)).margin(tol));
    }
  }
  SECTION("frame 31 (phase 0.5) = 50 % sample of the L/R mean curve") {
    for (int g = 0; g < 3; ++g) {
      const std::size_t r = std::size_t(g), l = std::size_t(g + 3);
      double expected = 0.5 * (m[r][50] + m[l][50]);
      if (g == 0) expected -= 10.0;
      CHECK(double(gait.frame(31)[joint_index(JointGroup(g), Side::Right)]) ==
            Approx(deg2rad(expected)).margin(tol));
    }
  }
  SECTION("left side is the right side half a cycle (31 frames) later") {
    for (int i = 0; i < 62; ++i) {
      for (int g = 0; g < 3; ++g) {
        const double left = gait.frame(i)[joint_index(JointGroup(g), Side::Left)];
        const double right = gait.frame((i + 31) % 62)[joint_index(JointGroup(g), Side::Right)];
        CHECK(left == Approx(right).margin(tol));
      }
    }
  }
  SECTION("pelvic tilt shifts the hips only, by exactly the configured angle") {
    phasesync::NominalGaitConfig cfg;
    cfg.source_pelvic_tilt_deg = 0.0;
    phasesync::SourceGait<S> untilted;
    REQUIRE(phasesync::load_nominal_gait_csv(kGaitPath, untilted, &error, cfg));
    for (int i = 0; i < 62; ++i) {
      for (int j = 0; j < 6; ++j) {
        const double shift = phasesync::joint_group(j) == JointGroup::Hip ? deg2rad(10.0) : 0.0;
        CHECK(double(untilted.frame(i)[j] - gait.frame(i)[j]) == Approx(shift).margin(tol));
      }
    }
  }
  SECTION("the cycle is smooth across the wrap: no sharper bend there than inside") {
    // |second difference| at the two frames next to the wrap (0 and N-1) against the largest one
    // anywhere else on either side of the same group (the knee's loading-response bend just
    // after heel strike, about 2 deg per frame^2, is the sharpest in the cycle).
    const auto bend = [&](int j, int i) {
      return std::fabs(double(gait.frame((i + 1) % 62)[j]) - 2.0 * double(gait.frame(i)[j]) +
                       double(gait.frame((i + 61) % 62)[j]));
    };
    for (int g = 0; g < 3; ++g) {
      const int right = joint_index(JointGroup(g), Side::Right);
      const int left = joint_index(JointGroup(g), Side::Left);
      double interior = 0.0;
      for (int i = 1; i < 61; ++i) interior = std::max({interior, bend(right, i), bend(left, i)});
      CHECK(std::max(bend(right, 0), bend(right, 61)) <= 1.05 * interior);
      CHECK(std::max(bend(left, 0), bend(left, 61)) <= 1.05 * interior);
    }
  }
  SECTION("other frame counts resample the same curve") {
    phasesync::NominalGaitConfig cfg;
    cfg.frames_per_cycle = 31;
    phasesync::SourceGait<S> half;
    REQUIRE(phasesync::load_nominal_gait_csv(kGaitPath, half, &error, cfg));
    REQUIRE(half.frames_per_cycle == 31);
    for (int i = 0; i < 31; ++i) {
      for (int j = 0; j < 6; ++j)
        CHECK(double(half.frame(i)[j]) == Approx(double(gait.frame(2 * i)[j])).margin(tol));
    }
    cfg.frames_per_cycle = 63;  // above the compile-time capacity of 62
    std::string too_many;
    CHECK_FALSE(phasesync::load_nominal_gait_csv(kGaitPath, half, &too_many, cfg));
    CHECK(too_many.find("frames_per_cycle") != std::string::npos);
  }
}

TEST_CASE("nominal gait: periodic Catmull-Rom is C1 and interpolating", "[nominal_gait]") {
  std::vector<double> y(100);
  for (std::size_t k = 0; k < y.size(); ++k)
    y[k] = std::sin(0.3 * double(k)) + 0.01 * double(k % 7);
  for (std::size_t k = 0; k < y.size(); ++k) {
    const double phase = double(k) / 100.0;
    CHECK(phasesync::detail::periodic_catmull_rom(y, phase) == Approx(y[k]).margin(1e-12));
    // Left and right slopes at every knot (including the wrap at k = 0) agree.
    const double h = 1e-7;
    const double c = phasesync::detail::periodic_catmull_rom(y, phase);
    const double left = (c - phasesync::detail::periodic_catmull_rom(y, phase - h)) / h;
    const double right = (phasesync::detail::periodic_catmull_rom(y, phase + h) - c) / h;
    CHECK(left == Approx(right).margin(1e-3 * (1.0 + std::fabs(left))));
  }
}

TEST_CASE("nominal gait: malformed files give file, line, field and reason", "[nominal_gait]") {
  const std::vector<std::string> lines = phasesync_test::read_lines(kGaitPath);
  const int header_index = phasesync_test::first_line_starting_with(lines, "percent_cycle");
  REQUIRE(header_index > 0);
  const int row10 = header_index + 1 + 10;               // 0-based index of the 10 % row
  const std::string line10 = std::to_string(row10 + 1);  // its 1-based line number

  struct Case {
    const char* name;
    std::vector<std::string> content;
    std::string line;  // expected ":<line>:" fragment
    std::string field;
    std::string reason;
  };
  std::vector<Case> cases;
  auto edited = [&](int index, const std::string& replacement) {
    std::vector<std::string> c = lines;
    c[std::size_t(index)] = replacement;
    return c;
  };
  auto cells = [&](int index) { return phasesync_test::split(lines[std::size_t(index)], ','); };
  {
    std::vector<std::string> c = cells(row10);
    c.pop_back();
    cases.push_back({"column_count", edited(row10, phasesync_test::join(c, ',')), line10, "row",
                     "wrong column count"});
  }
  const auto with_cell = [&](int index, std::size_t col, const std::string& text) {
    return phasesync_test::with_cell(lines, index, col, text);
  };
  cases.push_back(
      {"non_numeric", with_cell(row10, 3, "abc"), line10, "knee_r_mean", "not a number"});
  cases.push_back({"nan", with_cell(row10, 7, "nan"), line10, "hip_l_mean", "NaN"});
  cases.push_back(
      {"non_monotonic", with_cell(row10, 0, "8"), line10, "percent_cycle", "non-monotonic"});
  cases.push_back({"missing_column", with_cell(header_index, 5, "ankle_right"),
                   std::to_string(header_index + 1), "ankle_r_mean", "missing"});
  {
    std::vector<std::string> c = lines;
    c.pop_back();  // drop the 100 % row
    cases.push_back({"too_few_rows", c, std::to_string(c.size()), "row", "wrong row count"});
  }
  {
    std::vector<std::string> c = lines;
    c.push_back(c.back());
    cases.push_back({"too_many_rows", c, std::to_string(c.size()), "row", "wrong row count"});
  }
  {
    std::vector<std::string> c(lines.begin(), lines.begin() + header_index);
    cases.push_back({"comments_only", c, std::to_string(c.size()), "header", "no header"});
  }

  for (const Case& tc : cases) {
    INFO("case " << tc.name);
    const std::string path = phasesync_test::write_temp_file(
        std::string("nominal_gait_") + tc.name + ".csv", phasesync_test::join(tc.content, '\n'));
    phasesync::SourceGait<double> gait;
    gait.frames_per_cycle = 7;  // sentinel: a failed load must not touch the output
    std::string error;
    CHECK_FALSE(phasesync::load_nominal_gait_csv(path, gait, &error));
    INFO("message: " << error);
    CHECK(error.find(path) != std::string::npos);
    CHECK(error.find(":" + tc.line + ":") != std::string::npos);
    CHECK(error.find("'" + tc.field + "'") != std::string::npos);
    CHECK(error.find(tc.reason) != std::string::npos);
    CHECK(gait.frames_per_cycle == 7);
  }

  SECTION("missing file") {
    phasesync::SourceGait<float> gait;
    std::string error;
    CHECK_FALSE(phasesync::load_nominal_gait_csv("/nonexistent/gait.csv", gait, &error));
    CHECK(error.find("/nonexistent/gait.csv") != std::string::npos);
    CHECK(error.find("cannot open") != std::string::npos);
  }
}
