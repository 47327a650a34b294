// Joint-angle reconstructor (Section IV): outputs on the shipped test model match the independent
// torch computation of tools/make_test_reconstructor.py in float and double; step() and
// reconstruct_window() are allocation-free; the output at a sample depends on that sample and the
// 31 before it and on nothing else (no look-ahead, a 32-sample trailing window); bad input leaves
// the state untouched; malformed files fail with messages naming the file, the tensor and why.
#include "support/allocation_guard.hpp"  // first: defines EIGEN_RUNTIME_NO_MALLOC before Eigen

#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "phasesync/io/joint_angle_reconstructor.hpp"
#include "phasesync/io/safetensors.hpp"
#include "support/safetensors_files.hpp"
#include "support/test_files.hpp"

using namespace phasesync;
using phasesync_test::NoAllocationScope;

namespace {

const std::string kModel = std::string(PHASESYNC_TEST_DATA_DIR) + "/test_reconstructor.safetensors";
const std::string kExpected =
    std::string(PHASESYNC_TEST_DATA_DIR) + "/test_reconstructor_expected.json";
constexpr int kC = ReconstructorDims::channels;
constexpr int kW = ReconstructorDims::window;
constexpr int kJ = ReconstructorDims::joints;

struct ExpectedSample {
  std::vector<double> imu, angles;
  bool valid = false;
};

std::vector<ExpectedSample> read_expected() {
  const std::string text = phasesync_test::read_text(kExpected);
  REQUIRE_FALSE(text.empty());
  detail::JsonValue root;
  std::string error;
  INFO(kExpected << ": " << error);
  REQUIRE(detail::parse_json(text, root, error));
  const detail::JsonValue* samples = root.get("samples");
  REQUIRE(samples != nullptr);
  std::vector<ExpectedSample> out;
  for (const detail::JsonValue& s : samples->items) {
    const detail::JsonValue* valid = s.get("valid");  // 1 or 0 (the reader has no true/false)
    REQUIRE(valid != nullptr);
    std::uint64_t flag = 2;
    REQUIRE(valid->as_uint64(flag));
    REQUIRE(flag <= 1);
    ExpectedSample e{phasesync_test::json_numbers(s.get("imu")),
                     phasesync_test::json_numbers(s.get("angles_rad")), flag == 1};
    out.push_back(std::move(e));
  }
  return out;
}

template <typename S>
JointAngleReconstructor<S> load_test_model() {
  JointAngleReconstructor<S> r;
  std::string error;
  INFO(error);
  REQUIRE(r.load(kModel, &error));
  return r;
}

template <typename S>
ReconstructorInput<S> input_of(const std::vector<double>& imu) {
  REQUIRE(imu.size() == std::size_t(kC));
  ReconstructorInput<S> in;
  for (int c = 0; c < kC; ++c) in.imu[c] = S(imu[std::size_t(c)]);
  return in;
}

// A gait-like random IMU stream (values of the corpus' order of magnitude).
std::vector<std::vector<double>> random_stream(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<std::vector<double>> out(std::size_t(n), std::vector<double>(std::size_t(kC), 0.0));
  for (auto& s : out) {
    for (int c = 0; c < kC; ++c) s[std::size_t(c)] = (c % 9 < 3 ? 3.0 : 1.0) * g(rng);
  }
  return out;
}

template <typename S>
std::vector<ReconstructorOutput<S>> run(JointAngleReconstructor<S>& r,
                                        const std::vector<std::vector<double>>& stream) {
  r.reset();
  std::vector<ReconstructorOutput<S>> out(stream.size());
  for (std::size_t t = 0; t < stream.size(); ++t) {
    REQUIRE(r.step(input_of<S>(stream[t]), out[t]) == Result::Ok);
  }
  return out;
}

template <typename S>
void check_against_expected(double tol) {
  JointAngleReconstructor<S> r = load_test_model<S>();
  const std::vector<ExpectedSample> expected = read_expected();
  REQUIRE(expected.size() > std::size_t(kW));
  int valid = 0;
  double worst = 0;
  ReconstructorOutput<S> out;
  for (std::size_t t = 0; t < expected.size(); ++t) {
    INFO("sample " << t);
    REQUIRE(r.step(input_of<S>(expected[t].imu), out) == Result::Ok);
    CHECK(out.valid == expected[t].valid);
    CHECK(out.valid == (t + 1 >= std::size_t(kW)));
    REQUIRE(expected[t].angles.size() == std::size_t(kJ));
    for (int j = 0; j < kJ; ++j) {
      const double d = std::abs(double(out.angles_rad[j]) - expected[t].angles[std::size_t(j)]);
      worst = std::max(worst, d);
      CHECK(d <= tol);
    }
    valid += out.valid ? 1 : 0;
  }
  CHECK(valid == int(expected.size()) - kW + 1);
  INFO("largest deviation " << worst << " rad");
  CHECK(worst <= tol);
}

std::vector<TensorToSave> model_tensors() {
  return phasesync_test::read_all_tensors(kModel);
}

TensorToSave* find(std::vector<TensorToSave>& t, const std::string& name) {
  return phasesync_test::find_tensor(t, name);
}

// Saves `tensors` (with `metadata`), loads them and returns the error after "<path>: ", or "" if
// the load succeeded.
std::string load_error(const std::vector<TensorToSave>& tensors,
                       const std::vector<std::pair<std::string, std::string>>& metadata = {}) {
  const std::string path = phasesync_test::temp_dir() + "/broken_reconstructor.safetensors";
  std::string error;
  REQUIRE(save_safetensors(path, tensors, &error, metadata));
  JointAngleReconstructor<double> r;
  if (r.load(path, &error)) return "";
  CHECK_FALSE(r.is_loaded());
  CHECK(error.rfind(path + ": ", 0) == 0);
  return error.substr(path.size() + 2);
}

}  // namespace

TEST_CASE("reconstructor: matches the independent torch computation (double)", "[reconstructor]") {
  check_against_expected<double>(1e-9);
}

TEST_CASE("reconstructor: matches the independent torch computation (float)", "[reconstructor]") {
  check_against_expected<float>(2e-5);
}

TEST_CASE("reconstructor: warm-up outputs invalid training-mean angles, reset restarts it",
          "[reconstructor]") {
  JointAngleReconstructor<double> r = load_test_model<double>();
  const auto stream = random_stream(kW + 5, 1);
  ReconstructorOutput<double> out;
  for (int round = 0; round < 2; ++round) {
    r.reset();
    CHECK(r.samples_seen() == 0);
    for (int t = 0; t < kW + 5; ++t) {
      REQUIRE(r.step(input_of<double>(stream[std::size_t(t)]), out) == Result::Ok);
      CHECK(r.samples_seen() == std::min(t + 1, kW));
      CHECK(out.valid == (t >= kW - 1));
      if (!out.valid) {
        CHECK(out.angles_rad == r.weights().target_mean.transpose());
      } else {
        CHECK(out.angles_rad != r.weights().target_mean.transpose());
      }
    }
  }
}

TEMPLATE_TEST_CASE("reconstructor: step, reset and reconstruct_window do not allocate",
                   "[reconstructor][allocation]", float, double) {
  JointAngleReconstructor<TestType> r = load_test_model<TestType>();
  const auto stream = random_stream(3 * kW, 2);
  std::vector<ReconstructorInput<TestType>> inputs;
  for (const auto& s : stream) inputs.push_back(input_of<TestType>(s));
  typename JointAngleReconstructor<TestType>::Window window;
  for (int t = 0; t < kW; ++t) {
    for (int c = 0; c < kC; ++c) window(t, c) = TestType(stream[std::size_t(t)][std::size_t(c)]);
  }
  ReconstructorOutput<TestType> out;
  ReconstructorInput<TestType> bad = inputs[0];
  bad.imu[3] = std::numeric_limits<TestType>::quiet_NaN();
  int valid = 0;
  long allocations = -1;
  {
    NoAllocationScope guard;
    for (const auto& in : inputs) {
      if (r.step(in, out) != Result::Ok) break;
      valid += out.valid ? 1 : 0;
    }
    (void)r.step(bad, out);
    r.reset();
    (void)r.step(inputs[0], out);
    (void)r.reconstruct_window(window, out);
    allocations = guard.allocations();
  }
  CHECK(allocations == 0);
  CHECK(valid == 3 * kW - kW + 1);
}

TEMPLATE_TEST_CASE(
    "reconstructor: no look-ahead, and the output depends on the last 32 samples only",
    "[reconstructor][causality]", float, double) {
  JointAngleReconstructor<TestType> r = load_test_model<TestType>();
  const int n = 3 * kW;
  const auto base = random_stream(n, 3);
  const auto reference = run(r, base);

  SECTION("changing samples from t0 on never changes an output before t0") {
    for (const int t0 : {kW - 1, kW, kW + 7, n - 1}) {
      auto changed = base;
      const auto noise = random_stream(n, 100 + unsigned(t0));
      for (int t = t0; t < n; ++t) changed[std::size_t(t)] = noise[std::size_t(t)];
      const auto out = run(r, changed);
      for (int t = 0; t < t0; ++t) {
        INFO("t0 " << t0 << ", t " << t);
        CHECK(out[std::size_t(t)].angles_rad == reference[std::size_t(t)].angles_rad);
      }
      // The changed sample itself does change the output at t0 (the test can fail).
      CHECK(out[std::size_t(t0)].angles_rad != reference[std::size_t(t0)].angles_rad);
    }
  }

  SECTION("the output at t equals reconstruct_window of samples t-31..t, whatever came before") {
    const int t = n - 1;
    auto changed = base;
    const auto noise = random_stream(n, 7);
    // Everything older than the window differs; the window itself is the same.
    for (int k = 0; k <= t - kW; ++k) changed[std::size_t(k)] = noise[std::size_t(k)];
    const auto out = run(r, changed);
    CHECK(out[std::size_t(t)].angles_rad == reference[std::size_t(t)].angles_rad);

    typename JointAngleReconstructor<TestType>::Window window;
    for (int k = 0; k < kW; ++k) {
      for (int c = 0; c < kC; ++c) {
        window(k, c) = TestType(base[std::size_t(t - kW + 1 + k)][std::size_t(c)]);
      }
    }
    ReconstructorOutput<TestType> w_out;
    REQUIRE(r.reconstruct_window(window, w_out) == Result::Ok);
    CHECK(w_out.valid);
    CHECK(w_out.angles_rad == reference[std::size_t(t)].angles_rad);

    // The oldest sample of the window does matter: the window is 32 samples, not fewer.
    auto oldest = base;
    oldest[std::size_t(t - kW + 1)] = noise[std::size_t(t - kW + 1)];
    const auto out2 = run(r, oldest);
    CHECK(out2[std::size_t(t)].angles_rad != reference[std::size_t(t)].angles_rad);
  }
}

TEST_CASE("reconstructor: NaN or Inf input returns ErrorNonFinite and changes nothing",
          "[reconstructor]") {
  JointAngleReconstructor<double> r = load_test_model<double>();
  const auto stream = random_stream(kW + 10, 4);
  const auto reference = run(r, stream);
  r.reset();
  ReconstructorOutput<double> out;
  for (std::size_t t = 0; t < stream.size(); ++t) {
    if (t == 5 || t == kW + 2) {
      for (const double v :
           {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
        ReconstructorInput<double> bad = input_of<double>(stream[t]);
        bad.imu[int(t) % kC] = v;
        const ReconstructorOutput<double> before = out;
        const int seen = r.samples_seen();
        CHECK(r.step(bad, out) == Result::ErrorNonFinite);
        CHECK(r.samples_seen() == seen);
        CHECK(out.angles_rad == before.angles_rad);
        CHECK(out.valid == before.valid);
      }
    }
    REQUIRE(r.step(input_of<double>(stream[t]), out) == Result::Ok);
    CHECK(out.angles_rad == reference[t].angles_rad);
  }
  typename JointAngleReconstructor<double>::Window window =
      JointAngleReconstructor<double>::Window::Zero();
  window(3, 4) = std::numeric_limits<double>::infinity();
  CHECK(r.reconstruct_window(window, out) == Result::ErrorNonFinite);
}

TEST_CASE("reconstructor: an unloaded object refuses to run", "[reconstructor]") {
  JointAngleReconstructor<float> r;
  ReconstructorInput<float> in;
  ReconstructorOutput<float> out;
  CHECK_FALSE(r.is_loaded());
  CHECK(r.step(in, out) == Result::ErrorNotInitialized);
  CHECK(r.reconstruct_window(JointAngleReconstructor<float>::Window::Zero(), out) ==
        Result::ErrorNotInitialized);
  r.reset();  // harmless
  CHECK(r.samples_seen() == 0);
}

TEST_CASE("reconstructor: weights round-trip through reconstructor_tensors and copies agree",
          "[reconstructor]") {
  JointAngleReconstructor<double> r = load_test_model<double>();
  const std::string path = phasesync_test::temp_dir() + "/roundtrip_reconstructor.safetensors";
  std::string error;
  REQUIRE(save_safetensors(path, reconstructor_tensors(r.weights(), TensorDType::F64), &error,
                           reconstructor_metadata(double(r.weights().layer_norm_eps))));
  JointAngleReconstructor<double> again;
  INFO(error);
  REQUIRE(again.load(path, &error));
  JointAngleReconstructor<double> copy = r;
  const auto stream = random_stream(kW + 4, 5);
  const auto a = run(r, stream), b = run(again, stream), c = run(copy, stream);
  for (std::size_t t = 0; t < stream.size(); ++t) {
    CHECK(a[t].angles_rad == b[t].angles_rad);
    CHECK(a[t].angles_rad == c[t].angles_rad);
  }
  JointAngleReconstructor<double> from_memory;
  REQUIRE(from_memory.load_weights(r.weights(), &error));
  CHECK(run(from_memory, stream).back().angles_rad == a.back().angles_rad);
}

TEST_CASE("reconstructor: malformed weight files fail with clear messages", "[reconstructor]") {
  SECTION("the shipped file loads") {
    CHECK(load_error(model_tensors()).empty());
  }
  SECTION("wrong shape or rank") {
    struct Case {
      const char* name;
      std::vector<std::int64_t> shape;
      const char* expected;
    };
    for (const Case& c : {Case{"layers.1.linear1.weight", {32, 64}, "[64, 32]"},
                          Case{"conv1.weight", {32, 90}, "[32, 18, 5]"}}) {
      auto t = model_tensors();
      TensorToSave* s = find(t, c.name);
      REQUIRE(s != nullptr);
      s->shape = c.shape;
      CHECK(load_error(t) == std::string("tensor '") + c.name + "': shape " +
                                 shape_to_string(c.shape) + ", expected " + c.expected +
                                 " for this architecture (ReconstructorDims)");
    }
  }
  SECTION("missing tensor") {
    auto t = model_tensors();
    t.erase(t.begin() + 5);
    const std::string name = model_tensors()[5].name;
    const std::string e = load_error(t);
    CHECK(e.rfind("tensor '" + name + "': missing (expected shape ", 0) == 0);
  }
  SECTION("unexpected tensor (a third layer)") {
    auto t = model_tensors();
    t.push_back({"layers.2.norm1.weight", {32}, std::vector<double>(32, 1.0), TensorDType::F32});
    CHECK(load_error(t).rfind("tensor 'layers.2.norm1.weight': unexpected for this architecture",
                              0) == 0);
  }
  SECTION("NaN weight") {
    auto t = model_tensors();
    find(t, "head.weight")->values[7] = std::numeric_limits<double>::quiet_NaN();
    CHECK(load_error(t) ==
          "tensor 'head.weight': element 7 (row-major) is NaN or Inf (or out of range for the "
          "scalar type)");
  }
  SECTION("non-positive standard deviation") {
    auto t = model_tensors();
    find(t, "input_std")->values[4] = 0.0;
    CHECK(load_error(t) == "tensor 'input_std': element 4 is not positive (a constant channel?)");
  }
  SECTION("foreign format and bad eps metadata") {
    CHECK(load_error(model_tensors(), {{"format", "something.else"}}) ==
          std::string("metadata 'format': 'something.else', expected '") + kReconstructorFormat +
              "'");
    CHECK(load_error(model_tensors(), {{"layer_norm_eps", "-1"}}) ==
          "metadata 'layer_norm_eps': '-1' is not a positive number");
  }
  SECTION("truncated and missing files") {
    const std::string bytes = phasesync_test::read_text(kModel);
    REQUIRE(bytes.size() > 1000);
    std::string path;
    for (const std::size_t keep :
         {std::size_t(0), std::size_t(5), std::size_t(100), bytes.size() / 2, bytes.size() - 1}) {
      path = phasesync_test::write_temp_file("truncated_reconstructor.safetensors",
                                             bytes.substr(0, keep));
      JointAngleReconstructor<float> r;
      std::string error;
      INFO("keep " << keep);
      CHECK_FALSE(r.load(path, &error));
      CHECK_FALSE(r.is_loaded());
      CHECK(error.rfind(path + ": ", 0) == 0);
      CHECK(error.size() > path.size() + 10);
    }
    JointAngleReconstructor<float> r;
    std::string error;
    CHECK_FALSE(r.load(path + ".does-not-exist", &error));
    CHECK(error == path + ".does-not-exist: cannot open file: No such file or directory");
  }
  SECTION("a failed load unloads a loaded object") {
    JointAngleReconstructor<double> r = load_test_model<double>();
    auto t = model_tensors();
    find(t, "head.bias")->shape = {1, 3};
    const std::string path = phasesync_test::temp_dir() + "/bad_head_reconstructor.safetensors";
    std::string error;
    REQUIRE(save_safetensors(path, t, &error));
    CHECK_FALSE(r.load(path, &error));
    CHECK_FALSE(r.is_loaded());
    ReconstructorOutput<double> out;
    CHECK(r.step(ReconstructorInput<double>{}, out) == Result::ErrorNotInitialized);
  }
}

TEST_CASE("reconstructor: the shipped trained model loads and gives finite, plausible angles",
          "[reconstructor]") {
  const std::string path =
      std::string(PHASESYNC_DATA_DIR) + "/models/joint_angle_reconstructor.safetensors";
  JointAngleReconstructor<float> r;
  std::string error;
  INFO(error);
  REQUIRE(r.load(path, &error));
  // A still, upright wearer: gravity along each sensor's z axis, no rotation.
  ReconstructorInput<float> in;
  in.imu.setZero();
  in.imu[2] = 9.81f;
  in.imu[11] = 9.81f;
  ReconstructorOutput<float> out;
  for (int t = 0; t < kW; ++t) REQUIRE(r.step(in, out) == Result::Ok);
  REQUIRE(out.valid);
  for (int j = 0; j < kJ; ++j) {
    CHECK(std::isfinite(out.angles_rad[j]));
    CHECK(std::abs(out.angles_rad[j]) < 1.5f);  // within +-86 deg: a leg, not a wild guess
  }
}
