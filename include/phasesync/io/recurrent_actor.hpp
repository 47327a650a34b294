// The deployable recurrent actor (Section VI-E): observation normalizer -> single-layer GRU ->
// MLP with an activation (ELU, tanh or ReLU) between its Linear layers -> mean action, clipped to
// [-bound, bound] (or not clipped).
//
// Training uses a Gaussian head; at deployment the actor outputs the Gaussian's mean (rsl_rl's
// act_inference), and the clip to the bound the policy was trained with precedes the action
// mapping of Eq. 7 (q_des = clip(q0 + 0.5 a, q_min, q_max)). The file's metadata records both:
//   "action_clip": a number in [0.01, 100] (paper_defaults.hpp, kActionClip), or "none" for a
//                  policy trained without a clip (rsl_rl's and Isaac Lab's default); absent:
//                  kLegacyActionClip = 1, except in a file marked "format": "rsl_rl actor" (the
//                  converter before it recorded the bound), which is refused;
//   "activation":  "elu" (the default when absent: the paper's and phasesync-train's), "tanh" or
//                  "relu" (a state dict does not record it, so the converter asks for it).
// The paper's network is a 256-unit GRU on the 70-D observation and ELU layers 512-256-128 before
// the six actions; all sizes are read from the file, so a small test policy works the same way
// (docs/policy-format.md).
//
// Weights come from a safetensors file holding an rsl_rl ActorCriticRecurrent state dict
// (tools/convert_rsl_rl_checkpoint.py writes one from a .pt checkpoint):
//   memory_a.rnn.weight_ih_l0 [3H, obs]   memory_a.rnn.weight_hh_l0 [3H, H]
//   memory_a.rnn.bias_ih_l0   [3H]        memory_a.rnn.bias_hh_l0   [3H]
//   actor.0.weight [d0, H], actor.0.bias [d0], actor.2.*, actor.4.*, ... (Linear layers at even
//   indices of the nn.Sequential, the activation at the odd ones; discovered until the next one
//   is missing)
//   optional actor_obs_normalizer._mean, actor_obs_normalizer._std, [obs] or [1, obs]
//
// GRU, PyTorch gate order r, z, n (rows [0, H), [H, 2H), [2H, 3H) of the stacked matrices), with
// b_hn inside the reset product:
//   r  = sigma(W_ir x + b_ir + W_hr h + b_hr)
//   z  = sigma(W_iz x + b_iz + W_hz h + b_hz)
//   n  = tanh(W_in x + b_in + r * (W_hn h + b_hn))
//   h' = (1 - z) * n + z * h
// Normalizer: rsl_rl's EmpiricalNormalization.forward (rsl_rl/networks/normalization.py in
// leggedrobotics/rsl_rl) is `(x - self._mean) / (self._std + self.eps)` with eps = 1e-2 by
// default, i.e. the epsilon is added to the standard deviation, outside any square root.
//
// Real-time rules: load() allocates every buffer once; act() and reset() are noexcept and
// allocation-free (matrix-vector products go with .noalias() into preallocated vectors; the test
// runs act() under EIGEN_RUNTIME_NO_MALLOC and a counting operator new). Pass act() contiguous
// vectors: an Eigen::Ref to a strided expression would make the caller build a temporary.
#pragma once

#include <Eigen/Core>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "phasesync/io/safetensors.hpp"
#include "phasesync/paper_defaults.hpp"
#include "phasesync/recurrent_actor_view.hpp"
#include "phasesync/result.hpp"

namespace phasesync {

template <typename S>
using VectorX = Eigen::Matrix<S, Eigen::Dynamic, 1>;
template <typename S>
using MatrixX = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;

// rsl_rl EmpiricalNormalization's default eps, added to the std (see the header comment).
inline constexpr double kObservationNormalizerEpsilon = 1e-2;

// Parses the metadata text ("elu", "tanh", "relu"; exact, lower case). Not real-time.
inline bool parse_activation(const std::string& text, Activation& out) noexcept {
  for (Activation a : {Activation::Elu, Activation::Tanh, Activation::Relu}) {
    if (text == activation_name(a)) {
      out = a;
      return true;
    }
  }
  return false;
}

// The bound of a policy trained without an action clip (metadata "action_clip": "none").
inline constexpr double kNoActionClip = std::numeric_limits<double>::infinity();

// The weights in memory, for building an actor without a file (tests) or after reading one.
template <typename S>
struct RecurrentActorWeights {
  MatrixX<S> weight_ih;                   // [3H, obs]
  MatrixX<S> weight_hh;                   // [3H, H]
  VectorX<S> bias_ih;                     // [3H]
  VectorX<S> bias_hh;                     // [3H]
  std::vector<MatrixX<S>> layer_weights;  // Linear layers in order: [d0, H], [d1, d0], ...
  std::vector<VectorX<S>> layer_biases;
  VectorX<S> normalizer_mean;  // empty for no normalizer
  VectorX<S> normalizer_std;
  // Bound of the output (metadata "action_clip"; paper_defaults.hpp, kActionClip); kNoActionClip
  // (+inf) for none.
  double action_clip = paper::kLegacyActionClip;
  Activation activation = Activation::Elu;  // metadata "activation"
};

struct RecurrentActorLoadOptions {
  int expected_observation_size = -1;             // -1: any
  int expected_action_size = paper::kNumActions;  // -1: any
  double normalizer_epsilon = kObservationNormalizerEpsilon;
};

namespace detail {

inline bool actor_fail(std::string* error, std::string message) {
  if (error != nullptr) *error = one_line(std::move(message));
  return false;
}

inline std::string shape_text(long rows, long cols) {
  return "[" + std::to_string(rows) + ", " + std::to_string(cols) + "]";
}

}  // namespace detail

template <typename S>
class RecurrentActor {
 public:
  RecurrentActor() = default;

  // Reads a safetensors file (see the header comment) and checks every shape.
  bool load(const std::string& path, std::string* error,
            const RecurrentActorLoadOptions& options = {}) {
    SafetensorsFile file;
    if (!file.load(path, error)) {
      loaded_ = false;
      return false;
    }
    return load(file, error, options);
  }

  bool load(const SafetensorsFile& file, std::string* error,
            const RecurrentActorLoadOptions& options = {}) {
    loaded_ = false;
    RecurrentActorWeights<S> w;
    if (!weights_from_file(file, w, error)) return false;
    return load_weights(std::move(w), error, options, file.path());
  }

  // Takes weights built in memory; `label` prefixes error messages.
  bool load_weights(RecurrentActorWeights<S> w, std::string* error,
                    const RecurrentActorLoadOptions& options = {},
                    const std::string& label = "in-memory weights") {
    loaded_ = false;
    if (!check(w, error, options, label)) return false;
    w_ = std::move(w);
    hidden_ = int(w_.weight_hh.cols());
    obs_ = int(w_.weight_ih.cols());
    actions_ = int(w_.layer_weights.back().rows());
    normalize_ = w_.normalizer_mean.size() > 0;
    action_clip_ = static_cast<S>(w_.action_clip);
    if (normalize_) {
      denominator_ = w_.normalizer_std.array() + static_cast<S>(options.normalizer_epsilon);
    } else {
      denominator_.resize(0);
    }
    x_.resize(obs_);
    gi_.resize(3 * hidden_);
    gh_.resize(3 * hidden_);
    h_.setZero(hidden_);
    h_next_.resize(hidden_);
    layer_out_.clear();
    for (const MatrixX<S>& m : w_.layer_weights) layer_out_.emplace_back(m.rows());
    loaded_ = true;
    return true;
  }

  bool is_loaded() const noexcept { return loaded_; }
  int observation_size() const noexcept { return loaded_ ? obs_ : 0; }
  int action_size() const noexcept { return loaded_ ? actions_ : 0; }
  int hidden_size() const noexcept { return loaded_ ? hidden_ : 0; }
  bool has_normalizer() const noexcept { return loaded_ && normalize_; }
  // The bound act() clips the action to (the policy's training bound); +inf when the file says
  // "none".
  S action_clip() const noexcept { return action_clip_; }
  Activation activation() const noexcept { return w_.activation; }
  // Output sizes of the Linear layers (the last one is the action size).
  std::vector<int> layer_sizes() const {
    std::vector<int> sizes;
    for (const MatrixX<S>& m : w_.layer_weights) sizes.push_back(int(m.rows()));
    return sizes;
  }
  const RecurrentActorWeights<S>& weights() const noexcept { return w_; }

  // Zeroes the GRU state (start of an episode).
  void reset() noexcept {
    if (loaded_) h_.setZero();
  }

  const VectorX<S>& hidden_state() const noexcept { return h_; }

  Result set_hidden_state(const Eigen::Ref<const VectorX<S>>& h) noexcept {
    if (!loaded_) return Result::ErrorNotInitialized;
    if (h.size() != hidden_) return Result::ErrorIndexOutOfRange;
    if (!h.allFinite()) return Result::ErrorNonFinite;
    h_ = h;
    return Result::Ok;
  }

  // One policy step: normalizer, GRU update, MLP, clip to [-action_clip(), action_clip()]. On error
  // (not loaded, wrong size, NaN/Inf in obs or a non-finite result) the hidden state and `action`
  // stay untouched.
  Result act(const Eigen::Ref<const VectorX<S>>& obs, Eigen::Ref<VectorX<S>> action) noexcept {
    if (!loaded_) return Result::ErrorNotInitialized;
    if (obs.size() != obs_ || action.size() != actions_) return Result::ErrorIndexOutOfRange;
    if (!obs.allFinite()) return Result::ErrorNonFinite;
    RecurrentActorScratch<S> scratch;
    scratch.x = x_.data();
    scratch.gi = gi_.data();
    scratch.gh = gh_.data();
    scratch.h_next = h_next_.data();
    for (std::size_t l = 0; l < layer_out_.size(); ++l) scratch.layer_out[l] = layer_out_[l].data();
    // Ref<VectorX> has unit inner stride, so data() is the contiguous vector the kernel reads.
    return recurrent_actor_forward(view(), scratch, obs.data(), h_.data(), action.data());
  }

  // The weights as the view the forward pass reads (recurrent_actor_view.hpp): pointers into this
  // object, valid until it is loaded again or destroyed. phasesync-flash-header writes these
  // arrays.
  RecurrentActorView<S> view() const noexcept {
    RecurrentActorView<S> v;
    if (!loaded_) return v;
    v.observation_size = obs_;
    v.hidden_size = hidden_;
    v.num_layers = int(w_.layer_weights.size());
    v.weight_ih = w_.weight_ih.data();
    v.weight_hh = w_.weight_hh.data();
    v.bias_ih = w_.bias_ih.data();
    v.bias_hh = w_.bias_hh.data();
    for (std::size_t l = 0; l < w_.layer_weights.size(); ++l) {
      v.layer_weight[l] = w_.layer_weights[l].data();
      v.layer_bias[l] = w_.layer_biases[l].data();
      v.layer_rows[l] = int(w_.layer_weights[l].rows());
    }
    if (normalize_) {
      v.normalizer_mean = w_.normalizer_mean.data();
      v.normalizer_denominator = denominator_.data();
    }
    v.action_clip = action_clip_;
    v.activation = w_.activation;
    return v;
  }

  // The unclipped mean of the last act() that reached the MLP (for logging and tests); empty
  // before loading.
  const VectorX<S>& last_mean_action() const noexcept {
    static const VectorX<S> empty;
    return layer_out_.empty() ? empty : layer_out_.back();
  }

 private:
  static S sigmoid(S v) noexcept { return S(1) / (S(1) + std::exp(-v)); }

  // Every extent of an actor tensor must be in [1, kMaxExtent] before anything is allocated or
  // looped over: an empty dimension beside a huge one ([0, 2^63-1]) once kept Eigen iterating over
  // 2^63 empty columns, and extents that fit an int keep 3 * H and the sizes below exact.
  static constexpr std::int64_t kMaxExtent = std::int64_t(1) << 24;
  static bool check_extents(const SafetensorsFile& f, const TensorInfo& t, std::string* error) {
    for (std::size_t i = 0; i < t.shape.size(); ++i) {
      if (t.shape[i] < 1 || t.shape[i] > kMaxExtent) {
        return detail::actor_fail(error, f.path() + ": tensor '" + t.name + "': shape " +
                                             shape_to_string(t.shape) + ": extent " +
                                             std::to_string(i) + " must be in [1, " +
                                             std::to_string(kMaxExtent) + "]");
      }
    }
    return true;
  }

  // Metadata "action_clip" and "activation" (see the header comment). Not real-time: strtod,
  // then the whole text must have been a number in range.
  static bool read_metadata(const SafetensorsFile& f, RecurrentActorWeights<S>& w,
                            std::string* error) {
    bool has_clip = false;
    bool old_converter = false;
    for (const auto& [key, value] : f.metadata()) {
      if (key == "format" && value == "rsl_rl actor") old_converter = true;
      if (key == "activation" && !parse_activation(value, w.activation)) {
        return detail::actor_fail(error, f.path() + ": field '__metadata__.activation': '" + value +
                                             "' is not one of elu, tanh, relu");
      }
      if (key != "action_clip") continue;
      has_clip = true;
      if (value == "none") {
        w.action_clip = kNoActionClip;
        continue;
      }
      char* end = nullptr;
      const double v = std::strtod(value.c_str(), &end);
      if (value.empty() || value.find_first_of(" \t\n\r\f\v") != std::string::npos ||
          end != value.c_str() + value.size() || !std::isfinite(v) || v < paper::kMinActionClip ||
          v > paper::kMaxActionClip) {
        return detail::actor_fail(error, f.path() + ": field '__metadata__.action_clip': '" +
                                             value + "' is not a number in [0.01, 100] or 'none'");
      }
      w.action_clip = v;
    }
    if (old_converter && !has_clip) {
      return detail::actor_fail(
          error, f.path() +
                     ": field '__metadata__.action_clip': missing; the file was written by a "
                     "converter that did not record the action bound (rsl_rl does not clip by "
                     "default): convert the checkpoint again with "
                     "tools/convert_rsl_rl_checkpoint.py --action-clip B|none");
    }
    return true;
  }

  // Converted straight into the matrix (no whole-tensor temporary: a large F16 file would
  // otherwise cost the file, a converted copy and the matrix).
  template <typename M>
  static bool read_matrix(const SafetensorsFile& f, const std::string& name, M& out,
                          std::string* error) {
    const TensorInfo* t = f.find(name);
    if (t == nullptr)
      return detail::actor_fail(error, f.path() + ": tensor '" + name + "': missing");
    if (t->shape.size() != 2) {
      return detail::actor_fail(error, f.path() + ": tensor '" + name + "': shape " +
                                           shape_to_string(t->shape) + ", expected 2 dimensions");
    }
    if (!check_extents(f, *t, error)) return false;
    const Eigen::Index rows = Eigen::Index(t->shape[0]), cols = Eigen::Index(t->shape[1]);
    out.resize(rows, cols);
    for (Eigen::Index r = 0; r < rows; ++r) {
      for (Eigen::Index c = 0; c < cols; ++c) {
        out(r, c) = f.element<S>(*t, std::uint64_t(r) * std::uint64_t(cols) + std::uint64_t(c));
      }
    }
    return true;
  }

  // A vector [n]; with allow_row, also [1, n] (rsl_rl keeps the normalizer as [1, obs]).
  static bool read_vector(const SafetensorsFile& f, const std::string& name, VectorX<S>& out,
                          std::string* error, bool allow_row = false) {
    const TensorInfo* t = f.find(name);
    if (t == nullptr)
      return detail::actor_fail(error, f.path() + ": tensor '" + name + "': missing");
    const bool ok = t->shape.size() == 1 || (allow_row && t->shape.size() == 2 && t->shape[0] == 1);
    if (!ok) {
      return detail::actor_fail(
          error, f.path() + ": tensor '" + name + "': shape " + shape_to_string(t->shape) +
                     (allow_row ? ", expected [n] or [1, n]" : ", expected [n]"));
    }
    if (!check_extents(f, *t, error)) return false;
    out.resize(Eigen::Index(t->numel));
    for (Eigen::Index i = 0; i < out.size(); ++i) out[i] = f.element<S>(*t, std::uint64_t(i));
    return true;
  }

  static bool weights_from_file(const SafetensorsFile& f, RecurrentActorWeights<S>& w,
                                std::string* error) {
    if (!read_metadata(f, w, error)) return false;
    const std::string rnn = "memory_a.rnn.";
    if (f.find(rnn + "weight_ih_l1") != nullptr) {
      return detail::actor_fail(error, f.path() +
                                           ": tensor 'memory_a.rnn.weight_ih_l1': a "
                                           "multi-layer RNN is not supported (one GRU "
                                           "layer only)");
    }
    if (!read_matrix(f, rnn + "weight_ih_l0", w.weight_ih, error) ||
        !read_matrix(f, rnn + "weight_hh_l0", w.weight_hh, error) ||
        !read_vector(f, rnn + "bias_ih_l0", w.bias_ih, error) ||
        !read_vector(f, rnn + "bias_hh_l0", w.bias_hh, error)) {
      return false;
    }
    int index = 0;
    for (;; index += 2) {
      const std::string prefix = "actor." + std::to_string(index) + ".";
      if (f.find(prefix + "weight") == nullptr) break;
      MatrixX<S> m;
      VectorX<S> b;
      if (!read_matrix(f, prefix + "weight", m, error) ||
          !read_vector(f, prefix + "bias", b, error)) {
        return false;
      }
      w.layer_weights.push_back(std::move(m));
      w.layer_biases.push_back(std::move(b));
    }
    if (w.layer_weights.empty()) {
      return detail::actor_fail(error, f.path() +
                                           ": tensor 'actor.0.weight': missing (the actor "
                                           "MLP needs at least one Linear layer)");
    }
    // A Linear layer after the first missing index would be silently ignored: refuse it.
    for (const TensorInfo& t : f.tensors()) {
      if (t.name.rfind("actor.", 0) != 0) continue;
      const std::string rest = t.name.substr(6);
      const std::size_t dot = rest.find('.');
      const std::string num = rest.substr(0, dot);
      if (num.empty() || num.find_first_not_of("0123456789") != std::string::npos) continue;
      long k = 0;
      const char* end = num.data() + num.size();
      if (std::from_chars(num.data(), end, k).ec != std::errc()) k = -1;  // absurdly long
      if (k < 0 || k >= index || k % 2 != 0) {
        return detail::actor_fail(error, f.path() + ": tensor '" + t.name +
                                             "': unexpected; the actor's Linear layers "
                                             "are actor.0, actor.2, ... and end at actor." +
                                             std::to_string(index - 2));
      }
    }
    const std::string norm = "actor_obs_normalizer.";
    const bool has_mean = f.find(norm + "_mean") != nullptr;
    const bool has_std = f.find(norm + "_std") != nullptr;
    if (has_mean != has_std) {
      return detail::actor_fail(error, f.path() + ": tensor 'actor_obs_normalizer." +
                                           (has_mean ? "_std" : "_mean") +
                                           "': missing (the normalizer needs both _mean and _std)");
    }
    if (has_mean) {
      if (!read_vector(f, norm + "_mean", w.normalizer_mean, error, true) ||
          !read_vector(f, norm + "_std", w.normalizer_std, error, true)) {
        return false;
      }
    }
    return true;
  }

  // Column-major storage; matrices report [row, col] as in the file, vectors the index.
  static bool check_finite(const std::string& label, const std::string& name, const S* data,
                           Eigen::Index rows, Eigen::Index cols, bool matrix, std::string* error) {
    for (Eigen::Index i = 0; i < rows * cols; ++i) {
      if (std::isfinite(data[i])) continue;
      const std::string where =
          matrix ? "[" + std::to_string(i % rows) + ", " + std::to_string(i / rows) + "]"
                 : std::to_string(i);
      return detail::actor_fail(error, label + ": tensor '" + name + "': element " + where +
                                           " is NaN or Inf (or out of range for the scalar "
                                           "type)");
    }
    return true;
  }

  static bool check(const RecurrentActorWeights<S>& w, std::string* error,
                    const RecurrentActorLoadOptions& o, const std::string& label) {
    auto fail = [&](const std::string& name, const std::string& reason) {
      return detail::actor_fail(error, label + ": tensor '" + name + "': " + reason);
    };
    const std::string rnn = "memory_a.rnn.";
    const long g = long(w.weight_hh.rows());
    const long h = long(w.weight_hh.cols());
    // g / 3 != h, not g != 3 * h: in-memory weights have no extent cap, and 3 * h can overflow.
    if (h <= 0 || g % 3 != 0 || g / 3 != h) {
      return fail(rnn + "weight_hh_l0", "shape " + detail::shape_text(g, h) +
                                            ", a GRU needs [3H, H] with H > 0 (an LSTM has 4H "
                                            "rows and is not supported)");
    }
    if (h > kMaxExtent) {
      return fail(rnn + "weight_hh_l0",
                  "hidden size " + std::to_string(h) + " exceeds " + std::to_string(kMaxExtent));
    }
    if (w.weight_ih.rows() != g || w.weight_ih.cols() <= 0 || w.weight_ih.cols() > kMaxExtent) {
      return fail(rnn + "weight_ih_l0",
                  "shape " +
                      detail::shape_text(long(w.weight_ih.rows()), long(w.weight_ih.cols())) +
                      ", expected [" + std::to_string(g) + ", obs] to match weight_hh_l0");
    }
    const long obs = long(w.weight_ih.cols());
    if (o.expected_observation_size >= 0 && obs != o.expected_observation_size) {
      return fail(rnn + "weight_ih_l0", "observation size " + std::to_string(obs) + ", expected " +
                                            std::to_string(o.expected_observation_size));
    }
    if (w.bias_ih.size() != g) {
      return fail(rnn + "bias_ih_l0", "length " + std::to_string(w.bias_ih.size()) +
                                          ", expected 3H = " + std::to_string(g));
    }
    if (w.bias_hh.size() != g) {
      return fail(rnn + "bias_hh_l0", "length " + std::to_string(w.bias_hh.size()) +
                                          ", expected 3H = " + std::to_string(g));
    }
    if (w.layer_weights.empty() || w.layer_weights.size() != w.layer_biases.size()) {
      return fail("actor.0.weight",
                  "the MLP needs one bias per Linear layer and at least one layer");
    }
    if (w.layer_weights.size() > std::size_t(kMaxActorLayers)) {
      return fail(
          "actor." + std::to_string(2 * kMaxActorLayers) + ".weight",
          "more than kMaxActorLayers = " + std::to_string(kMaxActorLayers) + " Linear layers");
    }
    long in = h;
    for (std::size_t l = 0; l < w.layer_weights.size(); ++l) {
      const std::string name = "actor." + std::to_string(2 * l);
      const MatrixX<S>& m = w.layer_weights[l];
      if (m.cols() != in || m.rows() <= 0 || m.rows() > kMaxExtent) {
        return fail(name + ".weight",
                    "shape " + detail::shape_text(long(m.rows()), long(m.cols())) +
                        ", expected [out, " + std::to_string(in) + "] (input = " +
                        (l == 0 ? "GRU hidden size" : "previous layer's output") + ")");
      }
      if (w.layer_biases[l].size() != m.rows()) {
        return fail(name + ".bias", "length " + std::to_string(w.layer_biases[l].size()) +
                                        ", expected " + std::to_string(m.rows()));
      }
      in = long(m.rows());
    }
    if (o.expected_action_size >= 0 && in != o.expected_action_size) {
      // Twice the action size is what rsl_rl's state_dependent_std head gives (mean and std).
      const bool doubled = in == 2L * o.expected_action_size;
      return fail("actor." + std::to_string(2 * (w.layer_weights.size() - 1)) + ".weight",
                  "the last layer gives " + std::to_string(in) + " actions, expected " +
                      std::to_string(o.expected_action_size) +
                      (doubled ? " (twice that: an rsl_rl state_dependent_std head, mean and std "
                                 "together, is not supported; docs/policy-format.md)"
                               : ""));
    }
    const bool has_mean = w.normalizer_mean.size() > 0, has_std = w.normalizer_std.size() > 0;
    if (has_mean != has_std) {
      return fail(has_mean ? "actor_obs_normalizer._std" : "actor_obs_normalizer._mean",
                  "missing (the normalizer needs both _mean and _std)");
    }
    if (has_mean) {
      if (w.normalizer_mean.size() != obs) {
        return fail("actor_obs_normalizer._mean",
                    "length " + std::to_string(w.normalizer_mean.size()) +
                        ", expected the observation size " + std::to_string(obs));
      }
      if (w.normalizer_std.size() != obs) {
        return fail("actor_obs_normalizer._std",
                    "length " + std::to_string(w.normalizer_std.size()) +
                        ", expected the observation size " + std::to_string(obs));
      }
    }
    if (!(w.action_clip >= paper::kMinActionClip && w.action_clip <= paper::kMaxActionClip) &&
        w.action_clip != kNoActionClip) {
      return detail::actor_fail(error, label + ": action_clip must be in [0.01, 100] or none");
    }
    if (w.activation != Activation::Elu && w.activation != Activation::Tanh &&
        w.activation != Activation::Relu) {
      return detail::actor_fail(error, label + ": activation must be elu, tanh or relu");
    }
    if (!(o.normalizer_epsilon >= 0.0) || !std::isfinite(o.normalizer_epsilon)) {
      return detail::actor_fail(error, label + ": normalizer epsilon must be finite and >= 0");
    }
    auto finite_matrix = [&](const std::string& name, const MatrixX<S>& m) {
      return check_finite(label, name, m.data(), m.rows(), m.cols(), true, error);
    };
    auto finite_vector = [&](const std::string& name, const VectorX<S>& v) {
      return check_finite(label, name, v.data(), v.size(), 1, false, error);
    };
    if (!finite_matrix(rnn + "weight_ih_l0", w.weight_ih) ||
        !finite_matrix(rnn + "weight_hh_l0", w.weight_hh) ||
        !finite_vector(rnn + "bias_ih_l0", w.bias_ih) ||
        !finite_vector(rnn + "bias_hh_l0", w.bias_hh) ||
        !finite_vector("actor_obs_normalizer._mean", w.normalizer_mean) ||
        !finite_vector("actor_obs_normalizer._std", w.normalizer_std)) {
      return false;
    }
    for (std::size_t l = 0; l < w.layer_weights.size(); ++l) {
      const std::string name = "actor." + std::to_string(2 * l);
      if (!finite_matrix(name + ".weight", w.layer_weights[l]) ||
          !finite_vector(name + ".bias", w.layer_biases[l])) {
        return false;
      }
    }
    for (Eigen::Index i = 0; i < w.normalizer_std.size(); ++i) {
      if (!(double(w.normalizer_std[i]) + o.normalizer_epsilon > 0.0)) {
        return fail("actor_obs_normalizer._std",
                    "element " + std::to_string(i) + " gives std + eps <= 0");
      }
    }
    return true;
  }

  RecurrentActorWeights<S> w_{};
  S action_clip_ = static_cast<S>(paper::kLegacyActionClip);
  bool loaded_ = false;
  bool normalize_ = false;
  int obs_ = 0;
  int hidden_ = 0;
  int actions_ = 0;
  VectorX<S> denominator_;
  VectorX<S> x_, gi_, gh_, h_, h_next_;
  std::vector<VectorX<S>> layer_out_;
};

}  // namespace phasesync
