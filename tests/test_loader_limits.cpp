// Regression tests for the loader cases of docs/decisions.md, "Untrusted files and command lines":
// each malformed input gives one line naming the file and the reason, promptly and with bounded
// memory (tests/fuzz/ fuzzes the same loaders; the inputs there under regressions/ are these cases
// as files). docs/fuzzing.md lists the limits.
#include <sys/stat.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "phasesync/io/imu_recording.hpp"
#include "phasesync/io/joint_angle_reconstructor.hpp"
#include "phasesync/io/motion_bank.hpp"
#include "phasesync/io/recurrent_actor.hpp"
#include "phasesync/io/safetensors.hpp"
#include "phasesync/io/source_gait.hpp"
#include "support/peak_bytes.hpp"
#include "support/test_files.hpp"

using namespace phasesync;

namespace {

std::string image(const std::string& header, const std::string& buffer = "") {
  std::string out;
  const std::uint64_t n = header.size();
  for (int b = 0; b < 8; ++b) out += char((n >> (8 * b)) & 0xff);
  return out + header + buffer;
}

bool one_line(const std::string& s) {
  return !s.empty() && s.find('\n') == std::string::npos;
}

// The actor's six tensors, each "dtype F32, shape <shape>, no bytes" (shapes with a zero extent).
std::string actor_header(const std::string& shape_2d, const std::string& shape_hh,
                         const std::string& shape_1d = "[0]") {
  auto t = [](const std::string& name, const std::string& shape) {
    return "\"" + name + "\":{\"dtype\":\"F32\",\"shape\":" + shape + ",\"data_offsets\":[0,0]}";
  };
  return "{" + t("memory_a.rnn.weight_ih_l0", shape_2d) + "," +
         t("memory_a.rnn.weight_hh_l0", shape_hh) + "," + t("memory_a.rnn.bias_ih_l0", shape_1d) +
         "," + t("memory_a.rnn.bias_hh_l0", shape_1d) + "," + t("actor.0.weight", shape_2d) + "," +
         t("actor.0.bias", shape_1d) + "}";
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

TEST_CASE("loader limits: a [0, 2^63-1] tensor is refused, not looped over", "[limits]") {
  // Found by fuzzing: 112 bytes that hung the actor loader in Eigen over 2^63 empty columns.
  const std::string header =
      R"({"memory_a.rnn.weight_ih_l0":{"dtype":"F32","shape":[0,9223372036854775807],)"
      R"("data_offsets":[0,0]}})";
  const std::string bytes = image(header);
  REQUIRE(bytes.size() <= 112);
  const std::string path = phasesync_test::write_temp_file("shape_0_x_int64max.safetensors", bytes);
  SafetensorsFile f;
  std::string error;
  CHECK_FALSE(f.load(path, &error));
  CHECK(error == path +
                     ": tensor 'memory_a.rnn.weight_ih_l0': field 'shape': element 1 is "
                     "9223372036854775807, more than the limit of 16777216 per dimension");
  // Through the actor, with every tensor present, and with the reader's caps loosened so the
  // actor's own check is reached: it answers at once.
  const std::string all = phasesync_test::write_temp_file(
      "actor_0_x_int64max.safetensors",
      image(actor_header("[0,9223372036854775807]", "[0,9223372036854775807]")));
  RecurrentActor<double> actor;
  const auto t0 = std::chrono::steady_clock::now();
  CHECK_FALSE(actor.load(all, &error));
  CHECK(one_line(error));
  CHECK(error.rfind(all + ": tensor 'memory_a.rnn.weight_ih_l0': field 'shape': element 1", 0) ==
        0);
  SafetensorsLimits loose;
  loose.max_extent = ~std::uint64_t(0);
  REQUIRE(f.load(all, &error, loose));
  CHECK_FALSE(actor.load(f, &error));
  CHECK(error == all +
                     ": tensor 'memory_a.rnn.weight_ih_l0': shape [0, 9223372036854775807]: "
                     "extent 0 must be in [1, 16777216]");
  CHECK(seconds_since(t0) < 5.0);
  CHECK_FALSE(actor.is_loaded());
}

TEST_CASE("loader limits: a GRU hidden size above INT64_MAX / 3 does not overflow", "[limits]") {
  // Found by fuzzing: g != 3 * h was signed overflow (UBSan) for h > INT64_MAX / 3. This build runs
  // under UBSan, so reaching the check without a report is the test.
  const std::string h = std::to_string(INT64_MAX / 3 + 1);
  const std::string path = phasesync_test::write_temp_file(
      "gru_overflow.safetensors", image(actor_header("[0,4]", "[0," + h + "]")));
  std::string error;
  RecurrentActor<double> actor;
  CHECK_FALSE(actor.load(path, &error));
  CHECK(error == path + ": tensor 'memory_a.rnn.weight_hh_l0': field 'shape': element 1 is " + h +
                     ", more than the limit of 16777216 per dimension");
  SafetensorsFile f;
  SafetensorsLimits loose;
  loose.max_extent = ~std::uint64_t(0);
  REQUIRE(f.load(path, &error, loose));
  CHECK_FALSE(actor.load(f, &error));
  CHECK(error == path +
                     ": tensor 'memory_a.rnn.weight_ih_l0': shape [0, 4]: extent 0 must be in "
                     "[1, 16777216]");
  // In memory: [3H + 1, H] and [3H, H] are told apart with g / 3, not 3 * h.
  RecurrentActorWeights<double> w;
  w.weight_hh.resize(7, 2);
  w.weight_hh.setZero();
  CHECK_FALSE(actor.load_weights(w, &error));
  CHECK(error ==
        "in-memory weights: tensor 'memory_a.rnn.weight_hh_l0': shape [7, 2], a GRU needs "
        "[3H, H] with H > 0 (an LSTM has 4H rows and is not supported)");
}

TEST_CASE("loader limits: the header parser's memory is a small multiple of the header",
          "[limits]") {
  // Found by fuzzing: ~100 bytes per 2 header bytes (a 20 MB header cost 1.6 GB and 13 s). Here 4
  // MB of each worst case for the old parser; the bound asserted is 8 x the header (tree, tensor
  // table and key set together), measured through operator new.
  const std::size_t target = 4u << 20;
  SECTION("a long array or object is refused at max_container_items") {
    std::string shape = "[0";
    while (shape.size() < target) shape += ",0";
    const std::string header =
        "{\"n\":{\"dtype\":\"F32\",\"shape\":" + shape + "],\"data_offsets\":[0,0]}}";
    std::string meta = "{\"__metadata__\":{\"k0\":\"\"";
    for (int i = 1; meta.size() < target; ++i) meta += ",\"k" + std::to_string(i) + "\":\"\"";
    meta += "}}";
    for (const std::string* h : std::vector<const std::string*>{&header, &meta}) {
      std::string bytes = image(*h);
      SafetensorsFile f;
      std::string error;
      phasesync_test::PeakBytesScope peak;
      CHECK_FALSE(f.parse(std::move(bytes), "big.safetensors", &error));
      CHECK(peak.peak_bytes() < long(8 * h->size()));
      CHECK(error.find("big.safetensors: header JSON: byte ") == 0);
      CHECK(error.find(": more than 4096 entries in an") != std::string::npos);
    }
  }
  SECTION("many small tensors are accepted within the bound") {
    std::string header = "{";
    for (int i = 0; header.size() < target; ++i) {
      if (i > 0) header += ",";
      header +=
          "\"t" + std::to_string(i) + "\":{\"dtype\":\"F16\",\"shape\":[0],\"data_offsets\":[0,0]}";
    }
    header += "}";
    std::string bytes = image(header);
    SafetensorsFile f;
    std::string error;
    const auto t0 = std::chrono::steady_clock::now();
    phasesync_test::PeakBytesScope peak;
    REQUIRE(f.parse(std::move(bytes), "many.safetensors", &error));
    const long used = peak.peak_bytes();
    WARN("4 MB header of " << f.tensors().size() << " tensors: peak " << used / (1 << 20)
                           << " MiB through operator new (" << double(used) / double(header.size())
                           << " x the header), " << seconds_since(t0) << " s");
    CHECK(used < long(8 * header.size()));
  }
}

TEST_CASE("loader limits: F16 weights are converted without a whole-tensor temporary", "[limits]") {
  // Found by fuzzing: a 100 MB F16 file cost 884 MB (file, a double copy, the matrix). The
  // conversion now goes straight into the matrix: besides the file image nothing of the tensor's
  // size is allocated through operator new (Eigen's matrices use malloc and are not counted here).
  const int obs = 64, hidden = 256, out = 6;
  std::vector<TensorToSave> t = {
      {"memory_a.rnn.weight_ih_l0", {3 * hidden, obs}, {}, TensorDType::F32},
      {"memory_a.rnn.weight_hh_l0", {3 * hidden, hidden}, {}, TensorDType::F32},
      {"memory_a.rnn.bias_ih_l0", {3 * hidden}, {}, TensorDType::F32},
      {"memory_a.rnn.bias_hh_l0", {3 * hidden}, {}, TensorDType::F32},
      {"actor.0.weight", {out, hidden}, {}, TensorDType::F32},
      {"actor.0.bias", {out}, {}, TensorDType::F32}};
  for (TensorToSave& x : t) {
    std::size_t n = 1;
    for (auto e : x.shape) n *= std::size_t(e);
    x.values.assign(n, 0.01);
  }
  std::string bytes, error;
  REQUIRE(safetensors_bytes(t, {}, bytes, &error));
  SafetensorsFile f;
  REQUIRE(f.parse(std::move(bytes), "actor.safetensors", &error));
  RecurrentActor<double> actor;
  phasesync_test::PeakBytesScope peak;
  REQUIRE(actor.load(f, &error));
  const long largest_tensor_as_double = long(3 * hidden * hidden * sizeof(double));
  CHECK(peak.peak_bytes() < largest_tensor_as_double / 4);
}

TEST_CASE("loader limits: a directory, a FIFO or a missing path gets its own message", "[limits]") {
  // Found by fuzzing: --policy <a directory> reported "file is 9223372036854775807 bytes".
  const std::string dir = phasesync_test::temp_dir();
  const std::string fifo = dir + "/a_fifo";
  ::unlink(fifo.c_str());
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  const std::string missing = dir + "/missing.file";
  struct Case {
    std::string path, reason;
  };
  const Case cases[] = {{dir, "is a directory, expected a file"},
                        {fifo, "is not a regular file (a FIFO, socket or device?)"},
                        {missing, "cannot open file: No such file or directory"}};
  for (const Case& c : cases) {
    INFO(c.path);
    std::string error;
    SafetensorsFile f;
    CHECK_FALSE(f.load(c.path, &error));
    CHECK(error == c.path + ": " + c.reason);
    RecurrentActor<float> actor;
    CHECK_FALSE(actor.load(c.path, &error));
    CHECK(error == c.path + ": " + c.reason);
    JointAngleReconstructor<float> r;
    CHECK_FALSE(r.load(c.path, &error));
    CHECK(error == c.path + ": " + c.reason);
    const std::string csv = c.path + ": field 'file': " + c.reason;
    ImuRecording rec;
    CHECK_FALSE(load_imu_recording(c.path, rec, &error));
    CHECK(error == csv);
    SourceGait<double> gait;
    CHECK_FALSE(load_nominal_gait_csv(c.path, gait, &error));
    CHECK(error == csv);
    auto bank = std::make_unique<MotionBank<double, 2, 4>>();
    CHECK_FALSE(load_motion_bank_csv(c.path, *bank, &error));
    CHECK(error == csv);
  }
  ::unlink(fifo.c_str());
}

TEST_CASE("loader limits: CSV files above kCsvMaxFileBytes and very wide rows", "[limits]") {
  const std::string dir = phasesync_test::temp_dir();
  std::string error;
  // A line of 10^6 commas: split_fields stops at kCsvMaxFields cells; the row is refused.
  const std::string wide = phasesync_test::write_temp_file(
      "wide.csv", "percent_cycle," + std::string(1000000, ',') + "\n");
  SourceGait<double> gait;
  {
    phasesync_test::PeakBytesScope peak;
    CHECK_FALSE(load_nominal_gait_csv(wide, gait, &error));
    CHECK(peak.peak_bytes() < 4 * 1000000);
  }
  CHECK(error == wide + ":1: field 'hip_r_mean': required column missing from the header row");
  // Too large: refused before reading (a sparse file, so nothing is written).
  const std::string big = dir + "/big.csv";
  { std::ofstream(big, std::ios::binary | std::ios::trunc) << "x"; }
  std::filesystem::resize_file(big, kCsvMaxFileBytes + 1);
  ImuRecording rec;
  CHECK_FALSE(load_imu_recording(big, rec, &error));
  CHECK(error == big + ": field 'file': file is " + std::to_string(kCsvMaxFileBytes + 1) +
                     " bytes, more than the limit of " + std::to_string(kCsvMaxFileBytes));
  std::filesystem::remove(big);
}

TEST_CASE("loader limits: a name from the file cannot split the message", "[limits]") {
  // Found by fuzz_safetensors: a tensor name with an escaped newline gave a two-line message.
  const std::string bytes =
      image(R"({"memory_a.\n.weight_ih_l0":{"dtype":"F32","shape":[0,9223372036854775807],)"
            R"("data_offsets":[0,0]}})");
  SafetensorsFile f;
  std::string error;
  CHECK_FALSE(f.parse(bytes, "x.safetensors", &error));
  CHECK(error ==
        "x.safetensors: tensor 'memory_a.\\x0a.weight_ih_l0': field 'shape': element 1 is "
        "9223372036854775807, more than the limit of 16777216 per dimension");
}
