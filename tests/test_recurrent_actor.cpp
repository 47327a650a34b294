// Recurrent actor: outputs on the shipped test policy match the independent pure-Python
// computation (tools/make_test_policy.py) in float and double; act() is allocation-free, also at
// the paper's network size; bad input leaves the hidden state untouched; reset zeroes it; loading
// checks every shape. A hidden case ([torch_check]) compares with torch's own GRU when
// tools/convert_rsl_rl_checkpoint.py --selftest has been run (docs/policy-format.md).
#include "support/allocation_guard.hpp"  // first: defines EIGEN_RUNTIME_NO_MALLOC before Eigen

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "phasesync/recurrent_actor.hpp"
#include "phasesync/safetensors.hpp"
#include "support/random_actor_weights.hpp"
#include "support/safetensors_files.hpp"
#include "support/test_files.hpp"

using namespace phasesync;
using phasesync_test::NoAllocationScope;
using phasesync_test::random_weights;

namespace {

const std::string kPolicy =
    std::string(PHASESYNC_TEST_DATA_DIR) + "/../../sim/policies/test_policy.safetensors";
const std::string kExpected = std::string(PHASESYNC_TEST_DATA_DIR) + "/test_policy_expected.json";

struct ExpectedStep {
  std::vector<double> observation, hidden, mean_action, action;
};

std::vector<ExpectedStep> read_expected(const std::string& path) {
  const std::string text = phasesync_test::read_text(path);
  REQUIRE_FALSE(text.empty());
  detail::JsonValue root;
  std::string error;
  INFO(path << ": " << error);
  REQUIRE(detail::parse_json(text, root, error));
  const detail::JsonValue* steps = root.get("steps");
  REQUIRE(steps != nullptr);
  std::vector<ExpectedStep> out;
  for (const detail::JsonValue& s : steps->items) {
    out.push_back({phasesync_test::json_numbers(s.get("observation")),
                   phasesync_test::json_numbers(s.get("hidden")),
                   phasesync_test::json_numbers(s.get("mean_action")),
                   phasesync_test::json_numbers(s.get("action"))});
  }
  return out;
}

template <typename S>
void check_against(RecurrentActor<S>& actor, const std::vector<ExpectedStep>& steps, double tol) {
  actor.reset();
  VectorX<S> obs(actor.observation_size());
  VectorX<S> action(actor.action_size());
  for (std::size_t t = 0; t < steps.size(); ++t) {
    INFO("step " << t);
    const ExpectedStep& e = steps[t];
    REQUIRE(e.observation.size() == std::size_t(actor.observation_size()));
    for (int i = 0; i < obs.size(); ++i) obs[i] = S(e.observation[std::size_t(i)]);
    REQUIRE(actor.act(obs, action) == Result::Ok);
    for (int i = 0; i < action.size(); ++i) {
      CHECK(std::abs(double(action[i]) - e.action[std::size_t(i)]) <= tol);
      CHECK(std::abs(double(actor.last_mean_action()[i]) - e.mean_action[std::size_t(i)]) <= tol);
    }
    for (int i = 0; i < actor.hidden_size(); ++i) {
      CHECK(std::abs(double(actor.hidden_state()[i]) - e.hidden[std::size_t(i)]) <= tol);
    }
  }
}

// The test policy's tensors, for building broken variants of it.
std::vector<TensorToSave> policy_tensors() {
  return phasesync_test::read_all_tensors(kPolicy);
}

std::string load_error(const std::vector<TensorToSave>& tensors,
                       const RecurrentActorLoadOptions& options = {}) {
  const std::string path = phasesync_test::temp_dir() + "/broken_policy.safetensors";
  std::string error;
  REQUIRE(save_safetensors(path, tensors, &error));
  RecurrentActor<double> actor;
  if (actor.load(path, &error, options)) return "";
  CHECK_FALSE(actor.is_loaded());
  CHECK(error.rfind(path + ": ", 0) == 0);
  return error.substr(path.size() + 2);
}

TensorToSave* find(std::vector<TensorToSave>& t, const std::string& name) {
  return phasesync_test::find_tensor(t, name);
}

void erase(std::vector<TensorToSave>& t, const std::string& name) {
  for (auto it = t.begin(); it != t.end(); ++it) {
    if (it->name == name) {
      t.erase(it);
      return;
    }
  }
}

}  // namespace

TEMPLATE_TEST_CASE("recurrent actor: test policy matches the independent computation",
                   "[recurrent_actor]", float, double) {
  RecurrentActor<TestType> actor;
  std::string error;
  INFO(error);
  REQUIRE(actor.load(kPolicy, &error));
  CHECK(actor.observation_size() == 70);
  CHECK(actor.hidden_size() == 8);
  CHECK(actor.action_size() == 6);
  CHECK(actor.layer_sizes() == std::vector<int>{16, 8, 6});
  CHECK(actor.has_normalizer());
  const std::vector<ExpectedStep> steps = read_expected(kExpected);
  REQUIRE(steps.size() == 5);
  check_against(actor, steps, 1e-5);

  // The sequence is reproducible after reset(), and some means were clipped.
  check_against(actor, steps, 1e-5);
  int clipped = 0;
  for (const ExpectedStep& s : steps) {
    for (double m : s.mean_action) clipped += std::abs(m) > 1.0;
  }
  CHECK(clipped > 0);
}

TEMPLATE_TEST_CASE("recurrent actor: act() does not allocate, also at the paper's size",
                   "[recurrent_actor]", float, double) {
  using S = TestType;
  RecurrentActor<S> actor;
  std::string error;
  SECTION("test policy") {
    REQUIRE(actor.load(kPolicy, &error));
  }
  SECTION("paper network: GRU 256 on 70-D, 512-256-128, 6") {
    REQUIRE(actor.load_weights(random_weights<S>(70, 256, {512, 256, 128, 6}, 3), &error));
    CHECK(actor.hidden_size() == 256);
  }
  VectorX<S> obs = VectorX<S>::Constant(actor.observation_size(), S(0.3));
  VectorX<S> action(actor.action_size());
  Eigen::Matrix<S, 6, 1> fixed_action;
  Result r1, r2, r3;
  long count;
  {
    NoAllocationScope guard;
    r1 = actor.act(obs, action);
    r2 = actor.act(obs, fixed_action);
    actor.reset();
    r3 = actor.act(obs, action);
    count = guard.allocations();
  }
  CHECK(r1 == Result::Ok);
  CHECK(r2 == Result::Ok);
  CHECK(r3 == Result::Ok);
  CHECK(count == 0);
  CHECK(action.cwiseAbs().maxCoeff() <= S(1));
}

TEMPLATE_TEST_CASE("recurrent actor: bad input leaves the state untouched, and reset zeroes it",
                   "[recurrent_actor]", float, double) {
  using S = TestType;
  RecurrentActor<S> actor;
  VectorX<S> obs = VectorX<S>::Constant(70, S(0.5));
  VectorX<S> action = VectorX<S>::Constant(6, S(7));
  CHECK(actor.act(obs, action) == Result::ErrorNotInitialized);
  CHECK(actor.observation_size() == 0);

  std::string error;
  REQUIRE(actor.load(kPolicy, &error));
  CHECK(actor.hidden_state().isZero());
  REQUIRE(actor.act(obs, action) == Result::Ok);
  REQUIRE(actor.act(obs, action) == Result::Ok);
  const VectorX<S> h = actor.hidden_state();
  const VectorX<S> a = action;
  CHECK_FALSE(h.isZero());

  VectorX<S> bad = obs;
  bad[17] = std::numeric_limits<S>::quiet_NaN();
  CHECK(actor.act(bad, action) == Result::ErrorNonFinite);
  bad[17] = std::numeric_limits<S>::infinity();
  CHECK(actor.act(bad, action) == Result::ErrorNonFinite);
  // Finite but so large that the GRU input overflows: caught on the result.
  bad = VectorX<S>::Constant(70, std::numeric_limits<S>::max());
  CHECK(actor.act(bad, action) == Result::ErrorNonFinite);
  VectorX<S> short_obs = VectorX<S>::Zero(69);
  CHECK(actor.act(short_obs, action) == Result::ErrorIndexOutOfRange);
  VectorX<S> long_action(7);
  CHECK(actor.act(obs, long_action) == Result::ErrorIndexOutOfRange);
  CHECK(actor.hidden_state() == h);
  CHECK(action == a);

  CHECK(actor.set_hidden_state(VectorX<S>::Zero(3)) == Result::ErrorIndexOutOfRange);
  CHECK(actor.hidden_state() == h);
  actor.reset();
  CHECK(actor.hidden_state().isZero());
  CHECK(actor.hidden_state().size() == 8);
  REQUIRE(actor.set_hidden_state(h) == Result::Ok);
  CHECK(actor.hidden_state() == h);
}

TEST_CASE("recurrent actor: without a normalizer the observation goes straight in",
          "[recurrent_actor]") {
  std::vector<TensorToSave> t = policy_tensors();
  const std::vector<double> mean = find(t, "actor_obs_normalizer._mean")->values;
  const std::vector<double> std_ = find(t, "actor_obs_normalizer._std")->values;
  erase(t, "actor_obs_normalizer._mean");
  erase(t, "actor_obs_normalizer._std");
  const std::string path = phasesync_test::temp_dir() + "/no_normalizer.safetensors";
  std::string error;
  REQUIRE(save_safetensors(path, t, &error));
  RecurrentActor<double> plain, normalized;
  REQUIRE(plain.load(path, &error));
  REQUIRE(normalized.load(kPolicy, &error));
  CHECK_FALSE(plain.has_normalizer());
  // Feeding the normalized observation to the plain actor gives the same action.
  VectorX<double> obs(70), pre(70), a1(6), a2(6);
  for (int i = 0; i < 70; ++i) {
    obs[i] = 0.1 * i - 3.0;
    pre[i] = (obs[i] - mean[std::size_t(i)]) / (std_[std::size_t(i)] + 1e-2);
  }
  REQUIRE(normalized.act(obs, a1) == Result::Ok);
  REQUIRE(plain.act(pre, a2) == Result::Ok);
  CHECK((a1 - a2).cwiseAbs().maxCoeff() < 1e-12);
}

TEST_CASE("recurrent actor: loading checks every shape and names the tensor", "[recurrent_actor]") {
  CHECK(load_error(policy_tensors()).empty());
  SECTION("missing tensors") {
    std::vector<TensorToSave> t = policy_tensors();
    erase(t, "actor.2.bias");
    CHECK(load_error(t) == "tensor 'actor.2.bias': missing");
    t = policy_tensors();
    erase(t, "memory_a.rnn.weight_hh_l0");
    CHECK(load_error(t) == "tensor 'memory_a.rnn.weight_hh_l0': missing");
    t = policy_tensors();
    erase(t, "actor_obs_normalizer._std");
    CHECK(load_error(t) ==
          "tensor 'actor_obs_normalizer._std': missing (the normalizer needs both _mean and _std)");
    t = policy_tensors();
    erase(t, "actor.0.weight");
    erase(t, "actor.0.bias");
    CHECK(load_error(t).rfind("tensor 'actor.0.weight': missing", 0) == 0);
  }
  SECTION("a layer after a gap is refused, not ignored") {
    std::vector<TensorToSave> t = policy_tensors();
    t.push_back({"actor.8.weight", {6, 6}, std::vector<double>(36, 0.0)});
    CHECK(load_error(t) ==
          "tensor 'actor.8.weight': unexpected; the actor's Linear layers are actor.0, actor.2, "
          "... and end at actor.4");
  }
  SECTION("shape chaining") {
    std::vector<TensorToSave> t = policy_tensors();
    TensorToSave* w = find(t, "actor.2.weight");
    w->shape = {8, 8};
    w->values.resize(64);
    CHECK(load_error(t) ==
          "tensor 'actor.2.weight': shape [8, 8], expected [out, 16] (input = previous layer's "
          "output)");
    t = policy_tensors();
    find(t, "memory_a.rnn.bias_ih_l0")->shape = {4, 6};
    CHECK(load_error(t) == "tensor 'memory_a.rnn.bias_ih_l0': shape [4, 6], expected [n]");
    t = policy_tensors();
    TensorToSave* b = find(t, "memory_a.rnn.bias_hh_l0");
    b->shape = {23};
    b->values.resize(23);
    CHECK(load_error(t) == "tensor 'memory_a.rnn.bias_hh_l0': length 23, expected 3H = 24");
    t = policy_tensors();
    TensorToSave* m = find(t, "actor_obs_normalizer._mean");
    m->shape = {1, 69};
    m->values.resize(69);
    CHECK(load_error(t) ==
          "tensor 'actor_obs_normalizer._mean': length 69, expected the observation size 70");
  }
  SECTION("not a GRU") {
    std::vector<TensorToSave> t = policy_tensors();
    TensorToSave* hh = find(t, "memory_a.rnn.weight_hh_l0");
    hh->shape = {32, 8};  // an LSTM's 4H rows
    hh->values.resize(256);
    CHECK(load_error(t).rfind("tensor 'memory_a.rnn.weight_hh_l0': shape [32, 8], a GRU needs "
                              "[3H, H]",
                              0) == 0);
    t = policy_tensors();
    t.push_back({"memory_a.rnn.weight_ih_l1", {24, 8}, std::vector<double>(192, 0.0)});
    CHECK(load_error(t).rfind("tensor 'memory_a.rnn.weight_ih_l1': a multi-layer RNN", 0) == 0);
  }
  SECTION("sizes against the options") {
    RecurrentActorLoadOptions o;
    o.expected_action_size = 12;
    CHECK(load_error(policy_tensors(), o) ==
          "tensor 'actor.4.weight': the last layer gives 6 actions, expected 12");
    o.expected_action_size = -1;
    o.expected_observation_size = 139;
    CHECK(load_error(policy_tensors(), o) ==
          "tensor 'memory_a.rnn.weight_ih_l0': observation size 70, expected 139");
    o.expected_observation_size = 70;
    CHECK(load_error(policy_tensors(), o).empty());
  }
  SECTION("non-finite weights and a non-positive std") {
    std::vector<TensorToSave> t = policy_tensors();
    find(t, "actor.0.weight")->values[5] = std::numeric_limits<double>::quiet_NaN();
    CHECK(load_error(t).rfind("tensor 'actor.0.weight': element [0, 5] is NaN or Inf", 0) == 0);
    t = policy_tensors();
    find(t, "actor.0.bias")->values[2] = std::numeric_limits<double>::infinity();
    CHECK(load_error(t).rfind("tensor 'actor.0.bias': element 2 is NaN or Inf", 0) == 0);
    t = policy_tensors();
    find(t, "actor_obs_normalizer._std")->values[3] = -0.5;
    CHECK(load_error(t) == "tensor 'actor_obs_normalizer._std': element 3 gives std + eps <= 0");
  }
  SECTION("a malformed file is reported by the reader") {
    const std::string path = phasesync_test::write_temp_file("garbage.safetensors", "xyz");
    RecurrentActor<float> actor;
    std::string error;
    CHECK_FALSE(actor.load(path, &error));
    CHECK(error == path + ": file is 3 bytes, too short for the 8-byte header length");
  }
}

TEST_CASE("recurrent actor: any action size is accepted when asked", "[recurrent_actor]") {
  RecurrentActor<double> actor;
  std::string error;
  RecurrentActorLoadOptions o;
  o.expected_action_size = -1;
  REQUIRE(actor.load_weights(random_weights<double>(5, 3, {4, 2}, 9), &error, o));
  CHECK(actor.observation_size() == 5);
  CHECK(actor.action_size() == 2);
  CHECK_FALSE(actor.load_weights(random_weights<double>(5, 3, {4, 2}, 9), &error));
  CHECK(error ==
        "in-memory weights: tensor 'actor.2.weight': the last layer gives 2 actions, "
        "expected 6");
  CHECK_FALSE(actor.is_loaded());
}

// Run by hand after `python3 tools/convert_rsl_rl_checkpoint.py --selftest DIR` (needs torch):
//   PHASESYNC_POLICY=DIR/selftest.safetensors PHASESYNC_POLICY_EXPECTED=DIR/selftest_expected.json
//   ./build/tests/phasesync_tests "[torch_check]"
TEMPLATE_TEST_CASE("recurrent actor: converted torch policy matches torch", "[.][torch_check]",
                   float, double) {
  const char* policy = std::getenv("PHASESYNC_POLICY");
  const char* expected = std::getenv("PHASESYNC_POLICY_EXPECTED");
  if (policy == nullptr || expected == nullptr) {
    WARN("set PHASESYNC_POLICY and PHASESYNC_POLICY_EXPECTED");
    return;
  }
  RecurrentActor<TestType> actor;
  std::string error;
  INFO(error);
  REQUIRE(actor.load(policy, &error));
  check_against(actor, read_expected(expected), 1e-5);
}

TEMPLATE_TEST_CASE("recurrent actor: the action bound comes from the file's metadata",
                   "[recurrent_actor]", float, double) {
  using S = TestType;
  // Scale the output layer so that the mean action leaves [-1, 1] by far.
  std::vector<TensorToSave> t = policy_tensors();
  TensorToSave* last = nullptr;
  for (int k = 0; find(t, "actor." + std::to_string(k) + ".weight") != nullptr; k += 2) {
    last = find(t, "actor." + std::to_string(k) + ".weight");
  }
  REQUIRE(last != nullptr);
  for (double& v : last->values) v *= 300.0;
  const std::string dir = phasesync_test::temp_dir();
  std::string error;
  auto save = [&](const std::string& name,
                  const std::vector<std::pair<std::string, std::string>>& meta) {
    return phasesync_test::save_tensors_with_metadata(dir, name, t, meta);
  };
  auto peak = [](RecurrentActor<S>& actor) {
    VectorX<S> obs(actor.observation_size()), a(actor.action_size());
    double m = 0, mean_m = 0;
    for (int k = 0; k < 20; ++k) {
      for (int i = 0; i < obs.size(); ++i) obs[i] = S(std::sin(0.37 * (i + 1) * (k + 1)) * 2.0);
      REQUIRE(actor.act(obs, a) == Result::Ok);
      // The output is the mean clipped to the bound, component by component.
      for (int i = 0; i < a.size(); ++i) {
        const double mean = double(actor.last_mean_action()[i]);
        const double bound = double(actor.action_clip());
        CHECK(double(a[i]) == Approx(std::clamp(mean, -bound, bound)));
        mean_m = std::max(mean_m, std::abs(mean));
      }
      m = std::max(m, double(a.cwiseAbs().maxCoeff()));
    }
    CHECK(mean_m > 4.0);  // the test really reaches past every bound below
    return m;
  };
  RecurrentActor<S> legacy, four, half;
  REQUIRE(legacy.load(save("clip_none.safetensors", {{"generator", "test"}}), &error));
  REQUIRE(four.load(save("clip_4.safetensors", {{"action_clip", "4"}}), &error));
  REQUIRE(half.load(save("clip_half.safetensors", {{"action_clip", "0.5"}}), &error));
  CHECK(legacy.action_clip() == S(paper::kLegacyActionClip));
  CHECK(four.action_clip() == S(4));
  CHECK(half.action_clip() == S(0.5));
  CHECK(peak(legacy) == Approx(1.0));
  CHECK(peak(four) == Approx(4.0));
  CHECK(peak(half) == Approx(0.5));
  for (const char* bad : {"four", "4x", "", "0", "1e9", "nan", " 4"}) {
    INFO("'" << bad << "'");
    const std::string path = save("clip_bad.safetensors", {{"action_clip", bad}});
    RecurrentActor<S> actor;
    CHECK_FALSE(actor.load(path, &error));
    CHECK_FALSE(actor.is_loaded());
    CHECK(error == path + ": field '__metadata__.action_clip': '" + bad +
                       "' is not a number in [0.01, 100] or 'none'");
  }
  // In-memory weights carry the bound too, and it is checked.
  RecurrentActorWeights<S> w = legacy.weights();
  w.action_clip = 200.0;
  RecurrentActor<S> in_memory;
  CHECK_FALSE(in_memory.load_weights(w, &error));
  CHECK(error.find("action_clip") != std::string::npos);
}
