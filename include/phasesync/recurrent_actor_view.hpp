// The recurrent actor's computation over weights it does not own (Section VI-E): the one forward
// pass that both the file-loaded RecurrentActor (recurrent_actor.hpp) and a firmware actor bound
// to `const` arrays in flash (FixedRecurrentActor below, data from phasesync-flash-header) run, so
// the two give bit-identical actions for identical weights.
//
// Storage convention of a RecurrentActorView: every matrix column-major (Eigen's default, the
// layout RecurrentActor holds after loading), every pointer to `size` contiguous scalars:
//   weight_ih [3H, obs], weight_hh [3H, H], bias_ih [3H], bias_hh [3H],
//   layer l: weight [rows_l, cols_l] (cols_0 = H, cols_l = rows_{l-1}), bias [rows_l],
//   normalizer: mean [obs] and denominator [obs] = std + eps (null for no normalizer).
// The GRU and the MLP are documented in recurrent_actor.hpp.
//
// Real-time: noexcept, no heap, no I/O; float and double. Pure compute: no <string>, no streams.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <limits>

#include "phasesync/paper_defaults.hpp"
#include "phasesync/result.hpp"

namespace phasesync {

// The activation between the MLP's Linear layers (metadata "activation"): torch's nn.ELU
// (alpha = 1), nn.Tanh and nn.ReLU.
enum class Activation : int { Elu = 0, Tanh = 1, Relu = 2 };

constexpr const char* activation_name(Activation a) noexcept {
  switch (a) {
    case Activation::Elu:
      return "elu";
    case Activation::Tanh:
      return "tanh";
    case Activation::Relu:
      return "relu";
  }
  return "?";
}

// Most Linear layers an actor MLP may have (the paper's has four: 512, 256, 128, 6).
inline constexpr int kMaxActorLayers = 8;

template <typename S>
struct RecurrentActorView {
  int observation_size = 0;
  int hidden_size = 0;  // H
  int num_layers = 0;
  const S* weight_ih = nullptr;
  const S* weight_hh = nullptr;
  const S* bias_ih = nullptr;
  const S* bias_hh = nullptr;
  std::array<const S*, kMaxActorLayers> layer_weight{};
  std::array<const S*, kMaxActorLayers> layer_bias{};
  std::array<int, kMaxActorLayers> layer_rows{};
  const S* normalizer_mean = nullptr;  // both null: no normalizer
  const S* normalizer_denominator = nullptr;
  S action_clip = S(paper::kLegacyActionClip);
  Activation activation = Activation::Elu;

  int action_size() const noexcept { return num_layers > 0 ? layer_rows[std::size_t(num_layers - 1)] : 0; }
  int layer_cols(int l) const noexcept {
    return l == 0 ? hidden_size : layer_rows[std::size_t(l - 1)];
  }
  int widest_layer() const noexcept {
    int w = 0;
    for (int l = 0; l < num_layers; ++l) w = layer_rows[std::size_t(l)] > w ? layer_rows[std::size_t(l)] : w;
    return w;
  }

  // Set-up check of the sizes and pointers (the weights' values were checked by whoever wrote them:
  // RecurrentActor's loader, or phasesync-flash-header, which loads through it).
  Validation validate() const noexcept {
    if (observation_size <= 0 || hidden_size <= 0) {
      return {Result::ErrorInvalidConfig, "actor view: sizes must be positive"};
    }
    if (num_layers < 1 || num_layers > kMaxActorLayers) {
      return {Result::ErrorInvalidConfig, "actor view: 1 to kMaxActorLayers Linear layers"};
    }
    if (weight_ih == nullptr || weight_hh == nullptr || bias_ih == nullptr || bias_hh == nullptr) {
      return {Result::ErrorInvalidConfig, "actor view: GRU weights missing"};
    }
    for (int l = 0; l < num_layers; ++l) {
      const auto i = std::size_t(l);
      if (layer_weight[i] == nullptr || layer_bias[i] == nullptr || layer_rows[i] <= 0) {
        return {Result::ErrorInvalidConfig, "actor view: a Linear layer is missing or empty"};
      }
    }
    if ((normalizer_mean == nullptr) != (normalizer_denominator == nullptr)) {
      return {Result::ErrorInvalidConfig, "actor view: normalizer needs mean and denominator"};
    }
    if (!(action_clip >= S(paper::kMinActionClip)) || !(action_clip <= S(paper::kMaxActionClip))) {
      return {Result::ErrorInvalidConfig, "actor view: action_clip must be in [0.01, 100]"};
    }
    return {};
  }
};

// Work buffers of one forward pass, owned by the caller: x [obs], gi and gh [3H], h_next [H],
// layer_out[l] [rows_l].
template <typename S>
struct RecurrentActorScratch {
  S* x = nullptr;
  S* gi = nullptr;
  S* gh = nullptr;
  S* h_next = nullptr;
  std::array<S*, kMaxActorLayers> layer_out{};
};

namespace detail {

template <typename S>
S actor_sigmoid(S v) noexcept {
  return S(1) / (S(1) + std::exp(-v));
}

// torch's nn.ELU (alpha = 1: x > 0 ? x : expm1(x)), nn.Tanh and nn.ReLU, in place.
template <typename V>
void actor_activate(Activation a, V& y) noexcept {
  using S = typename V::Scalar;
  switch (a) {
    case Activation::Elu:
      for (Eigen::Index i = 0; i < y.size(); ++i) y[i] = y[i] > S(0) ? y[i] : std::expm1(y[i]);
      break;
    case Activation::Tanh:
      for (Eigen::Index i = 0; i < y.size(); ++i) y[i] = std::tanh(y[i]);
      break;
    case Activation::Relu:
      for (Eigen::Index i = 0; i < y.size(); ++i) y[i] = y[i] > S(0) ? y[i] : S(0);
      break;
  }
}

}  // namespace detail

// One policy step: normalizer, GRU update, MLP with the view's activation between the layers, clip
// to the bound.
// obs [obs], h [H] (in: h_{t-1}; out: h_t), action [actions]. The caller has validated the view
// and the sizes. On a non-finite result (ErrorNonFinite) h and action are untouched; only the
// scratch has changed.
template <typename S>
Result recurrent_actor_forward(const RecurrentActorView<S>& w, const RecurrentActorScratch<S>& s,
                               const S* obs, S* h, S* action) noexcept {
  using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;
  using Mat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
  const Eigen::Index n_obs = w.observation_size, n = w.hidden_size;
  Eigen::Map<const Vec> o(obs, n_obs);
  Eigen::Map<Vec> x(s.x, n_obs), gi(s.gi, 3 * n), gh(s.gh, 3 * n), h_next(s.h_next, n);
  Eigen::Map<Vec> hv(h, n);
  if (!o.allFinite()) return Result::ErrorNonFinite;
  if (w.normalizer_mean != nullptr) {
    x.array() = (o.array() - Eigen::Map<const Vec>(w.normalizer_mean, n_obs).array()) /
                Eigen::Map<const Vec>(w.normalizer_denominator, n_obs).array();
  } else {
    x = o;
  }
  gi.noalias() = Eigen::Map<const Mat>(w.weight_ih, 3 * n, n_obs) * x;
  gi += Eigen::Map<const Vec>(w.bias_ih, 3 * n);
  gh.noalias() = Eigen::Map<const Mat>(w.weight_hh, 3 * n, n) * hv;
  gh += Eigen::Map<const Vec>(w.bias_hh, 3 * n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const S r = detail::actor_sigmoid(gi[i] + gh[i]);
    const S z = detail::actor_sigmoid(gi[n + i] + gh[n + i]);
    const S c = std::tanh(gi[2 * n + i] + r * gh[2 * n + i]);
    h_next[i] = (S(1) - z) * c + z * hv[i];
  }
  const int layers = w.num_layers;
  for (int l = 0; l < layers; ++l) {
    const auto li = std::size_t(l);
    const Eigen::Index rows = w.layer_rows[li], cols = w.layer_cols(l);
    Eigen::Map<Vec> y(s.layer_out[li], rows);
    const Eigen::Map<const Mat> m(w.layer_weight[li], rows, cols);
    if (l == 0) {
      y.noalias() = m * h_next;
    } else {
      y.noalias() = m * Eigen::Map<const Vec>(s.layer_out[li - 1], cols);
    }
    y += Eigen::Map<const Vec>(w.layer_bias[li], rows);
    if (l + 1 < layers) detail::actor_activate(w.activation, y);
  }
  const auto last = std::size_t(layers - 1);
  const Eigen::Map<const Vec> mean(s.layer_out[last], w.layer_rows[last]);
  if (!mean.allFinite() || !h_next.allFinite()) return Result::ErrorNonFinite;
  hv = h_next;
  Eigen::Map<Vec>(action, mean.size()) = mean.cwiseMax(-w.action_clip).cwiseMin(w.action_clip);
  return Result::Ok;
}

// A recurrent actor bound to weights it does not own (flash), with its GRU state and scratch in
// fixed-capacity arrays: no heap at any time. Capacities are compile-time; bind() checks the view
// against them. The paper's actor fits the defaults (70 inputs, H = 256, widest layer 512).
template <typename S, int MaxObservation = paper::kActorObservationDim, int MaxHidden = 256,
          int MaxLayerWidth = 512>
class FixedRecurrentActor {
 public:
  Result bind(const RecurrentActorView<S>& view) noexcept {
    if (const Validation v = view.validate(); !v) return v.result;
    if (view.observation_size > MaxObservation || view.hidden_size > MaxHidden ||
        view.widest_layer() > MaxLayerWidth) {
      return Result::ErrorIndexOutOfRange;
    }
    w_ = view;
    bound_ = true;
    reset();
    return Result::Ok;
  }

  bool is_loaded() const noexcept { return bound_; }
  int observation_size() const noexcept { return bound_ ? w_.observation_size : 0; }
  int action_size() const noexcept { return bound_ ? w_.action_size() : 0; }
  int hidden_size() const noexcept { return bound_ ? w_.hidden_size : 0; }
  S action_clip() const noexcept { return w_.action_clip; }
  const RecurrentActorView<S>& view() const noexcept { return w_; }

  void reset() noexcept { h_.fill(S(0)); }

  // Same contract as RecurrentActor::act.
  Result act(const Eigen::Ref<const Eigen::Matrix<S, Eigen::Dynamic, 1>>& obs,
             Eigen::Ref<Eigen::Matrix<S, Eigen::Dynamic, 1>> action) noexcept {
    if (!bound_) return Result::ErrorNotInitialized;
    if (obs.size() != w_.observation_size || action.size() != w_.action_size()) {
      return Result::ErrorIndexOutOfRange;
    }
    RecurrentActorScratch<S> scratch;  // pointers into this object (so a copy stays correct)
    scratch.x = x_.data();
    scratch.gi = gi_.data();
    scratch.gh = gh_.data();
    scratch.h_next = h_next_.data();
    for (int l = 0; l < kMaxActorLayers; ++l) {
      scratch.layer_out[std::size_t(l)] = layer_out_[std::size_t(l)].data();
    }
    return recurrent_actor_forward(w_, scratch, obs.data(), h_.data(), action.data());
  }

 private:
  RecurrentActorView<S> w_{};
  bool bound_ = false;
  alignas(16) std::array<S, MaxObservation> x_{};
  alignas(16) std::array<S, 3 * MaxHidden> gi_{};
  alignas(16) std::array<S, 3 * MaxHidden> gh_{};
  alignas(16) std::array<S, MaxHidden> h_{};
  alignas(16) std::array<S, MaxHidden> h_next_{};
  std::array<std::array<S, MaxLayerWidth>, kMaxActorLayers> layer_out_{};
};

}  // namespace phasesync
