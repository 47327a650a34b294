// rsl_rl policies as users bring them (tests/data/rsl_rl-checkpoints/README.md): checkpoints saved
// by the real rsl_rl classes of releases 2.2.4, 3.3.0 and 5.4.2, converted by
// tools/convert_rsl_rl_checkpoint.py (tests/python/test_convert_rsl_rl_checkpoint.py checks that
// the shipped policy_f32/f64 files are exactly what the converter writes today), reproduce rsl_rl's
// own actions in float (<= 1e-5) and double (<= 1e-12). Also: the activation switch against an
// independent computation of each activation, the "none" bound, and the metadata refusals.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "phasesync/io/recurrent_actor.hpp"
#include "phasesync/io/safetensors.hpp"
#include "support/safetensors_files.hpp"
#include "support/test_files.hpp"

using namespace phasesync;

namespace {

const std::string kFixtures = std::string(PHASESYNC_TEST_DATA_DIR) + "/rsl_rl-checkpoints/";
const char* const kFolders[] = {"v2.2.4",      "v3.3.0", "v3.3.0-log_std", "v3.3.0-no-normalizer",
                                "v3.3.0-tanh", "v5.4.2"};

struct ObservationRow {
  bool reset = false;
  std::vector<double> values;
};

// obs.txt: one row per step, "R" (reset the hidden state first) or "S", then the observation.
std::vector<ObservationRow> read_observations(const std::string& path) {
  std::vector<ObservationRow> rows;
  for (const std::string& line : phasesync_test::read_lines(path)) {
    if (line.empty()) continue;
    std::istringstream in(line);
    std::string tag;
    in >> tag;
    REQUIRE((tag == "R" || tag == "S"));
    ObservationRow row;
    row.reset = tag == "R";
    double v = 0;
    while (in >> v) row.values.push_back(v);
    rows.push_back(std::move(row));
  }
  return rows;
}

std::vector<std::vector<double>> read_actions(const std::string& path, const char* precision) {
  const std::string text = phasesync_test::read_text(path);
  detail::JsonValue root;
  std::string error;
  INFO(path << ": " << error);
  REQUIRE(detail::parse_json(text, root, error));
  const detail::JsonValue* steps = root.get(precision);
  REQUIRE(steps != nullptr);
  std::vector<std::vector<double>> out;
  for (const detail::JsonValue& s : steps->items) out.push_back(phasesync_test::json_numbers(&s));
  return out;
}

// Runs the fixture's observation rows through the converted policy; returns the worst difference
// from rsl_rl's actions.
template <typename S>
double worst_difference(const std::string& folder, const char* file, const char* precision) {
  const std::string dir = kFixtures + folder + "/";
  RecurrentActor<S> actor;
  std::string error;
  INFO(error);
  REQUIRE(actor.load(dir + file, &error));
  CHECK(actor.action_clip() == std::numeric_limits<S>::infinity());  // converted with "none"
  const std::vector<ObservationRow> rows = read_observations(dir + "obs.txt");
  const std::vector<std::vector<double>> expected =
      read_actions(dir + "torch_actions.json", precision);
  REQUIRE(rows.size() == expected.size());
  REQUIRE(rows.size() == 60);
  VectorX<S> obs(actor.observation_size()), action(actor.action_size());
  double worst = 0;
  long beyond_one = 0;
  for (std::size_t t = 0; t < rows.size(); ++t) {
    if (rows[t].reset) actor.reset();
    REQUIRE(rows[t].values.size() == std::size_t(obs.size()));
    for (Eigen::Index i = 0; i < obs.size(); ++i) obs[i] = S(rows[t].values[std::size_t(i)]);
    REQUIRE(actor.act(obs, action) == Result::Ok);
    REQUIRE(expected[t].size() == std::size_t(action.size()));
    for (Eigen::Index i = 0; i < action.size(); ++i) {
      const double e = expected[t][std::size_t(i)];
      worst = std::max(worst, std::abs(double(action[i]) - e));
      beyond_one += std::abs(e) > 1.0;
    }
  }
  CHECK(beyond_one > 0);  // the fixtures' actions leave [-1, 1]: a bound of 1 would be caught
  return worst;
}

}  // namespace

TEST_CASE("rsl_rl checkpoints: converted policies reproduce rsl_rl's actions",
          "[recurrent_actor][rsl_rl]") {
  for (const char* folder : kFolders) {
    INFO(folder);
    const double f = worst_difference<float>(folder, "policy_f32.safetensors", "f32");
    const double d = worst_difference<double>(folder, "policy_f64.safetensors", "f64");
    // Reported in docs/policy-format.md ("rsl_rl checkpoints").
    WARN(folder << ": worst |C++ - rsl_rl| float " << f << ", double " << d);
    CHECK(f <= 1e-5);
    CHECK(d <= 1e-12);
  }
  RecurrentActor<double> tanh_actor;
  std::string error;
  REQUIRE(tanh_actor.load(kFixtures + "v3.3.0-tanh/policy_f64.safetensors", &error));
  CHECK(tanh_actor.activation() == Activation::Tanh);
}

TEMPLATE_TEST_CASE("recurrent actor: each activation matches its definition", "[recurrent_actor]",
                   float, double) {
  using S = TestType;
  RecurrentActor<S> base;
  std::string error;
  REQUIRE(base.load(kFixtures + "v3.3.0/policy_f64.safetensors", &error));
  for (Activation a : {Activation::Elu, Activation::Tanh, Activation::Relu}) {
    INFO(activation_name(a));
    RecurrentActorWeights<S> w = base.weights();
    w.activation = a;
    RecurrentActor<S> actor;
    REQUIRE(actor.load_weights(w, &error));
    VectorX<S> obs(actor.observation_size()), action(actor.action_size());
    for (int k = 0; k < 5; ++k) {
      for (Eigen::Index i = 0; i < obs.size(); ++i) obs[i] = S(3.0 * std::sin(0.7 * (i + 1) + k));
      REQUIRE(actor.act(obs, action) == Result::Ok);
      // The MLP by hand on the GRU state act() produced.
      VectorX<S> y = actor.hidden_state();
      for (std::size_t l = 0; l < w.layer_weights.size(); ++l) {
        y = (w.layer_weights[l] * y + w.layer_biases[l]).eval();
        if (l + 1 == w.layer_weights.size()) break;
        for (Eigen::Index i = 0; i < y.size(); ++i) {
          const S x = y[i];
          y[i] = a == Activation::Elu    ? (x > 0 ? x : std::exp(x) - S(1))
                 : a == Activation::Tanh ? std::tanh(x)
                                         : std::max(x, S(0));
        }
      }
      const double tol = std::is_same<S, float>::value ? 1e-5 : 1e-12;
      for (Eigen::Index i = 0; i < y.size(); ++i) CHECK(std::abs(double(action[i] - y[i])) <= tol);
    }
  }
}

TEST_CASE("recurrent actor: the metadata records the activation and the bound",
          "[recurrent_actor]") {
  std::vector<TensorToSave> t =
      phasesync_test::read_all_tensors(kFixtures + "v3.3.0/policy_f32.safetensors");
  const std::string dir = phasesync_test::temp_dir();
  std::string error;
  auto save = [&](const std::string& name,
                  const std::vector<std::pair<std::string, std::string>>& meta) {
    return phasesync_test::save_tensors_with_metadata(dir, name, t, meta);
  };
  RecurrentActor<double> actor;
  // No activation key: ELU (the paper's network and phasesync-train's files).
  REQUIRE(actor.load(save("elu_default.safetensors", {{"action_clip", "none"}}), &error));
  CHECK(actor.activation() == Activation::Elu);
  REQUIRE(
      actor.load(save("relu.safetensors", {{"activation", "relu"}, {"action_clip", "2"}}), &error));
  CHECK(actor.activation() == Activation::Relu);
  CHECK(actor.action_clip() == 2.0);
  for (const char* bad : {"ELU", "gelu", "", " elu"}) {
    INFO("'" << bad << "'");
    const std::string path = save("bad_activation.safetensors", {{"activation", bad}});
    CHECK_FALSE(actor.load(path, &error));
    CHECK_FALSE(actor.is_loaded());
    CHECK(error ==
          path + ": field '__metadata__.activation': '" + bad + "' is not one of elu, tanh, relu");
  }
  // A file of the converter before it recorded the bound would be clipped to 1 silently: refused.
  const std::string old = save("old_converter.safetensors", {{"format", "rsl_rl actor"}});
  CHECK_FALSE(actor.load(old, &error));
  CHECK(error.rfind(old + ": field '__metadata__.action_clip': missing; ", 0) == 0);
  CHECK(error.find("--action-clip") != std::string::npos);
  // The loader names rsl_rl's state_dependent_std head when the last layer is twice the actions.
  TensorToSave* w = phasesync_test::find_tensor(t, "actor.6.weight");
  TensorToSave* b = phasesync_test::find_tensor(t, "actor.6.bias");
  REQUIRE((w != nullptr && b != nullptr));
  w->shape[0] = 12;
  w->values.resize(12 * 8, 0.1);
  b->shape[0] = 12;
  b->values.resize(12, 0.0);
  const std::string doubled = save("state_dependent_std.safetensors", {{"action_clip", "none"}});
  CHECK_FALSE(actor.load(doubled, &error));
  CHECK(error.find("state_dependent_std") != std::string::npos);
}
