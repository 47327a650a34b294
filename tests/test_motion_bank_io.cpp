// Motion bank CSV save/load (motion_bank_io.hpp, docs/motion-format.md): exact round trip, one
// case per documented error with file, line, field and reason checked, and a fixed-seed fuzz of
// truncations and byte corruptions that must never crash.
#include <catch2/catch.hpp>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "phasesync/io/motion_bank.hpp"
#include "phasesync/io/motion_family.hpp"
#include "phasesync/io/source_gait.hpp"
#include "phasesync/motion_family.hpp"
#include "support/test_files.hpp"

using namespace phasesync;

namespace {

const std::string kGaitPath = std::string(PHASESYNC_DATA_DIR) + "/nominal_gait_fukuchi2018.csv";

// A real bank from the motion family: the first `variants` design entries at `frames` frames.
template <typename S, int V>
std::unique_ptr<MotionBank<S, V>> make_bank(int variants, int frames) {
  NominalGaitConfig cfg;
  cfg.frames_per_cycle = frames;
  SourceGait<S> source;
  std::string error;
  REQUIRE(load_nominal_gait_csv(kGaitPath, source, &error, cfg));
  auto bank = std::make_unique<MotionBank<S, V>>();
  REQUIRE(build_motion_bank(ExoskeletonModel<S>(), source, kPaperVariantDesign, variants, *bank));
  return bank;
}

// Bitwise-equal (== on every stored number, including the variant table and frame rate).
template <typename S, int V>
bool banks_equal(const MotionBank<S, V>& a, const MotionBank<S, V>& b) {
  if (a.num_variants() != b.num_variants() || a.frames_per_cycle() != b.frames_per_cycle() ||
      a.frame_rate_hz() != b.frame_rate_hz()) {
    return false;
  }
  bool equal = true;
  for (int v = 0; v < a.num_variants(); ++v) {
    const MotionVariantInfo<S>&ia = a.variant(v), &ib = b.variant(v);
    equal = equal && ia.id == ib.id && ia.scales.hip == ib.scales.hip &&
            ia.scales.knee == ib.scales.knee && ia.scales.ankle == ib.scales.ankle &&
            ia.stride_length_m == ib.stride_length_m;
    for (int i = 0; i < a.frames_per_cycle(); ++i) {
      std::vector<S> va, vb;
      detail::visit_frame_fields(a.frame(v, i), [&](auto, auto, const S& x) { va.push_back(x); });
      detail::visit_frame_fields(b.frame(v, i), [&](auto, auto, const S& x) { vb.push_back(x); });
      equal = equal && va == vb;
    }
  }
  return equal;
}

// Saves a fresh bank (see make_bank) to <temp>/<name> and returns the bank; the path goes to
// `path`.
template <typename S, int V>
std::unique_ptr<MotionBank<S, V>> saved_bank(int variants, int frames, const std::string& name,
                                             std::string& path) {
  auto bank = make_bank<S, V>(variants, frames);
  path = phasesync_test::temp_dir() + "/" + name;
  std::string error;
  INFO(error);
  REQUIRE(save_motion_bank_csv(path, bank->view(), &error));
  return bank;
}

}  // namespace

TEMPLATE_TEST_CASE("motion bank io: save then load is bit-exact", "[motion_bank_io]", float,
                   double) {
  using S = TestType;
  const auto bank = make_bank<S, 17>(17, 62);
  const std::string path = phasesync_test::temp_dir() + "/bank_roundtrip_" +
                           (sizeof(S) == 4 ? "float" : "double") + ".csv";
  std::string error;
  REQUIRE(save_motion_bank_csv(path, bank->view(), &error));
  auto loaded = std::make_unique<MotionBank<S, 17>>();
  REQUIRE(load_motion_bank_csv(path, *loaded, &error));
  CHECK(banks_equal(*bank, *loaded));
  // The check can fail: one changed number is seen.
  loaded->mutable_frame(16, 61).bodies[6].angular_velocity_radps.y() += S(1e-3);
  CHECK_FALSE(banks_equal(*bank, *loaded));

  SECTION("the file has the documented shape") {
    const std::vector<std::string> lines = phasesync_test::read_lines(path);
    CHECK(lines[0] == "# phasesync motion bank v1");
    CHECK(phasesync_test::first_line_starting_with(lines, "frames_per_cycle=62") > 0);
    CHECK(phasesync_test::first_line_starting_with(lines, "frame_rate_hz=60") > 0);
    CHECK(phasesync_test::first_line_starting_with(lines, "num_variants=17") > 0);
    const int frames = phasesync_test::first_line_starting_with(lines, "[frames]");
    REQUIRE(frames > 0);
    const std::vector<std::string> header =
        phasesync_test::split(lines[std::size_t(frames + 1)], ',');
    CHECK(header.size() == 2 + 12 + 4 + 7 * 13);
    CHECK(header[2] == "q_left_hip");
    CHECK(header[14] == "torso_orientation_qw");
    CHECK(header[18] == "torso_px");
    CHECK(header.back() == "right_foot_wz");
    CHECK(lines.size() == std::size_t(frames + 2 + 17 * 62));
  }
  SECTION("a smaller capacity refuses the bank") {
    auto small = std::make_unique<MotionBank<S, 3>>();
    CHECK_FALSE(load_motion_bank_csv(path, *small, &error));
    CHECK(error.find("'num_variants'") != std::string::npos);
    CHECK(error.find("capacity exceeded") != std::string::npos);
  }
}

TEST_CASE("motion bank io: malformed files name file, line, field and reason", "[motion_bank_io]") {
  using S = double;
  std::string good_path, error;
  const auto good = saved_bank<S, 3>(3, 62, "bank_good.csv", good_path);
  const std::vector<std::string> lines = phasesync_test::read_lines(good_path);
  const int meta_fpc = phasesync_test::first_line_starting_with(lines, "frames_per_cycle=");
  const int meta_rate = phasesync_test::first_line_starting_with(lines, "frame_rate_hz=");
  const int meta_nv = phasesync_test::first_line_starting_with(lines, "num_variants=");
  const int variants = phasesync_test::first_line_starting_with(lines, "[variants]");
  const int frames = phasesync_test::first_line_starting_with(lines, "[frames]");
  REQUIRE((meta_fpc > 0 && meta_rate > 0 && meta_nv > 0 && variants > 0 && frames > 0));
  const std::vector<std::string> fcols = detail::motion_frame_columns();
  const auto column = [&](const std::string& name) {
    for (std::size_t c = 0; c < fcols.size(); ++c) {
      if (fcols[c] == name) return c;
    }
    FAIL("no column " << name);
    return std::size_t(0);
  };
  const int row_v1_f5 = frames + 2 + 62 + 5;  // 0-based line index of (variant 1, frame 5)

  struct Case {
    std::string name;
    std::vector<std::string> content;
    int line;  // 1-based
    std::string field;
    std::string reason;
  };
  std::vector<Case> cases;
  const auto with_line = [&](int index, const std::string& text) {
    std::vector<std::string> c = lines;
    c[std::size_t(index)] = text;
    return c;
  };
  const auto with_cell = [&](int index, std::size_t col, const std::string& text) {
    return phasesync_test::with_cell(lines, index, col, text);
  };
  const auto without_line = [&](int index) {
    std::vector<std::string> c = lines;
    c.erase(c.begin() + index);
    return c;
  };
  cases.push_back({"magic", with_line(0, "# some other file"), 1, "magic", "first line"});
  cases.push_back(
      {"missing_metadata", without_line(meta_rate), variants, "frame_rate_hz", "missing metadata"});
  cases.push_back({"frames_capacity", with_line(meta_fpc, "frames_per_cycle=63"), meta_fpc + 1,
                   "frames_per_cycle", "capacity exceeded"});
  cases.push_back({"variants_capacity", with_line(meta_nv, "num_variants=4"), meta_nv + 1,
                   "num_variants", "capacity exceeded"});
  cases.push_back({"unknown_key", with_line(meta_rate, "frame_rate=60"), meta_rate + 1,
                   "frame_rate", "unknown metadata key"});
  cases.push_back({"bad_rate", with_line(meta_rate, "frame_rate_hz=sixty"), meta_rate + 1,
                   "frame_rate_hz", "not a number"});
  cases.push_back(
      {"nan_scale", with_cell(variants + 3, 3, "nan"), variants + 4, "scale_knee", "NaN"});
  cases.push_back(
      {"variant_order", with_cell(variants + 3, 0, "2"), variants + 4, "index", "out of order"});
  cases.push_back({"variant_header", with_cell(variants + 1, 4, "scale_foot"), variants + 2,
                   "scale_ankle", "header column 5"});
  cases.push_back({"bad_number", with_cell(row_v1_f5, column("left_shank_vz"), "1.2.3"),
                   row_v1_f5 + 1, "left_shank_vz", "not a number"});
  cases.push_back({"inf", with_cell(row_v1_f5, column("qd_right_knee"), "inf"), row_v1_f5 + 1,
                   "qd_right_knee", "NaN, Inf"});
  cases.push_back({"non_unit_quaternion", with_cell(row_v1_f5, column("right_foot_qw"), "0.5"),
                   row_v1_f5 + 1, "right_foot_qw", "non-unit quaternion"});
  cases.push_back({"torso_quaternion", with_cell(row_v1_f5, column("torso_orientation_qy"), "0.3"),
                   row_v1_f5 + 1, "torso_orientation_qw", "non-unit quaternion"});
  {
    std::vector<std::string> cells = phasesync_test::split(lines[std::size_t(row_v1_f5)], ',');
    cells.pop_back();
    cases.push_back({"column_count", with_line(row_v1_f5, phasesync_test::join(cells, ',')),
                     row_v1_f5 + 1, "frame", "wrong column count"});
  }
  {
    std::vector<std::string> c = lines;
    std::swap(c[std::size_t(row_v1_f5)], c[std::size_t(row_v1_f5 + 1)]);
    cases.push_back({"frame_order", c, row_v1_f5 + 1, "frame", "out of order"});
  }
  cases.push_back(
      {"variant_of_frame", with_cell(row_v1_f5, 0, "0"), row_v1_f5 + 1, "variant", "out of order"});
  cases.push_back({"frame_header", with_cell(frames + 1, column("torso_qx"), "torso_qX"),
                   frames + 2, "torso_qx", "header column"});
  {
    std::vector<std::string> c = lines;
    c.pop_back();
    cases.push_back({"truncated", c, int(c.size()), "variant", "file ends early"});
  }
  {
    std::vector<std::string> c = lines;
    c.push_back(c.back());
    cases.push_back({"extra_row", c, int(c.size()), "frame", "unexpected row"});
  }
  cases.push_back({"missing_frames_section", with_line(frames, "[frame]"), frames + 1, "[frames]",
                   "expected the [frames] section"});

  for (const Case& tc : cases) {
    INFO("case " << tc.name);
    const std::string path = phasesync_test::write_temp_file(
        "bank_" + tc.name + ".csv", phasesync_test::join(tc.content, '\n') + "\n");
    auto bank = make_bank<S, 3>(1, 8);  // sentinel content: must survive a failed load
    std::string message;
    CHECK_FALSE(load_motion_bank_csv(path, *bank, &message));
    INFO("message: " << message);
    CHECK(message.find(path + ":" + std::to_string(tc.line) + ":") != std::string::npos);
    CHECK(message.find("field '" + tc.field + "'") != std::string::npos);
    CHECK(message.find(tc.reason) != std::string::npos);
    CHECK(bank->num_variants() == 1);
    CHECK(bank->frames_per_cycle() == 8);
  }
  SECTION("missing file") {
    auto bank = std::make_unique<MotionBank<S, 3>>();
    CHECK_FALSE(load_motion_bank_csv("/nonexistent/bank.csv", *bank, &error));
    CHECK(error.find("/nonexistent/bank.csv") != std::string::npos);
    CHECK(error.find("cannot open") != std::string::npos);
  }
  SECTION("comments and blank lines are allowed") {
    std::vector<std::string> c = lines;
    c.insert(c.begin() + frames + 2, "# a comment inside the frame table");
    c.insert(c.begin() + variants, "");
    const std::string path =
        phasesync_test::write_temp_file("bank_comments.csv", phasesync_test::join(c, '\n'));
    auto bank = std::make_unique<MotionBank<S, 3>>();
    REQUIRE(load_motion_bank_csv(path, *bank, &error));
    CHECK(banks_equal(*bank, *good));
  }
}

TEST_CASE("motion bank io: fuzzed files never crash and always explain", "[motion_bank_io]") {
  using S = float;
  std::string good_path;
  const auto good = saved_bank<S, 2>(2, 8, "bank_fuzz_good.csv", good_path);
  const std::string text = phasesync_test::read_text(good_path);
  std::mt19937_64 rng(20240607);
  const std::string alphabet = "0123456789.,-+eE\n\r #=[]nanif";
  int rejected = 0;
  for (int trial = 0; trial < 600; ++trial) {
    std::string fuzzed = text;
    if (trial % 2 == 0) {
      fuzzed.resize(std::uniform_int_distribution<std::size_t>(0, text.size() - 1)(rng));
    } else {
      const int edits = std::uniform_int_distribution<int>(1, 4)(rng);
      for (int e = 0; e < edits; ++e) {
        const std::size_t at = std::uniform_int_distribution<std::size_t>(0, text.size() - 1)(rng);
        const bool any_byte = std::uniform_int_distribution<int>(0, 3)(rng) == 0;
        fuzzed[at] =
            any_byte
                ? char(std::uniform_int_distribution<int>(0, 255)(rng))
                : alphabet[std::uniform_int_distribution<std::size_t>(0, alphabet.size() - 1)(rng)];
      }
    }
    const std::string path = phasesync_test::write_temp_file("bank_fuzz.csv", fuzzed);
    auto bank = std::make_unique<MotionBank<S, 2>>();
    std::string message;
    if (load_motion_bank_csv(path, *bank, &message)) {
      CHECK(bank->view().validate());  // accepted files are complete, valid banks
      CHECK(bank->num_variants() >= 1);
    } else {
      ++rejected;
      CHECK(message.find(path) != std::string::npos);
      CHECK(message.find("field '") != std::string::npos);
    }
  }
  CHECK(rejected > 400);  // almost every mutation must be caught
}
