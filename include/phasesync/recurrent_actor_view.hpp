// The recurrent actor's computation over weights it does not own (Section VI-E): the one forward
// pass that both the file-loaded RecurrentActor (io/recurrent_actor.hpp) and a firmware actor bound
// to `const` arrays in flash (FixedRecurrentActor below, data from phasesync-flash-header) run, so
// the two give bit-identical actions for identical weights.
//
// Storage convention of a RecurrentActorView: every matrix column-major (Eigen's default, the
// layout RecurrentActor holds after loading), every pointer to `size` contiguous scalars:
//   weight_ih [3H, obs], weight_hh [3H, H], bias_ih [3H], bias_hh [3H],
//   layer l: weight [rows_l, cols_l] (cols_0 = H, cols_l = rows_{l-1}), bias [rows_l],
//   normalizer: mean [obs] and denominator [obs] = std + eps (null for no normalizer).
// The GRU and the MLP are documented in io/recurrent_actor.hpp.
//
// Real-time: noexcept, no heap, no I/O; float and double. Pure compute: no <string>, no streams.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <limits>
#include <type_traits>

#include "phasesync/linear_layer.hpp"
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

  int action_size() const noexcept {
    return num_layers > 0 ? layer_rows[std::size_t(num_layers - 1)] : 0;
  }
  int layer_cols(int l) const noexcept {
    return l == 0 ? hidden_size : layer_rows[std::size_t(l - 1)];
  }
  int widest_layer() const noexcept {
    int w = 0;
    for (int l = 0; l < num_layers; ++l)
      w = layer_rows[std::size_t(l)] > w ? layer_rows[std::size_t(l)] : w;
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

// expm1 of the ELU. glibc's expm1f is its old scalar code, about twice the cost of exp in double
// (8 % of a batched rollout step, bench/README.md), and SSE2 has no rounding instruction for a
// packet exp. Where the FPU has double precision, a float takes exp(double(x)) - 1, within 2.3e-16
// of the true value, which rounds to expm1f's result (docs/decisions.md gives the exhaustive
// check), and x + x^2 / 2 where |x| < 2^-26, where that subtraction would cancel.
#if defined(__ARM_FP) && !(__ARM_FP & 8)
inline constexpr bool kDoubleFpu = false;  // a single-precision-only FPU: double is in software
#else
inline constexpr bool kDoubleFpu = true;
#endif
// Below 2^-26 in magnitude both functions take their first terms: the subtraction in double would
// cancel.
inline constexpr float kActivationTiny = 1.4901161e-8f;

template <typename S>
S actor_expm1(S x) noexcept {
  if constexpr (std::is_same_v<S, float> && kDoubleFpu) {
    if (x > -kActivationTiny && x < kActivationTiny) return x + 0.5f * x * x;
    return float(std::exp(double(x)) - 1.0);
  } else {
    return std::expm1(x);
  }
}

// tanh of the GRU's candidate state, by the same reasoning: glibc's tanhf calls its expm1f. In
// double, tanh |x| = (1 - t) / (1 + t) with t = exp(-2 |x|), and x itself where |x| < 2^-26.
template <typename S>
S actor_tanh(S x) noexcept {
  if constexpr (std::is_same_v<S, float> && kDoubleFpu) {
    if (x > -kActivationTiny && x < kActivationTiny) return x;
    const double t = std::exp(-2.0 * std::fabs(double(x)));
    const double r = (1.0 - t) / (1.0 + t);
    return float(x < 0 ? -r : r);
  } else {
    return std::tanh(x);
  }
}

// With SSE4.1 or later (a PHASESYNC_NATIVE build on x86) Eigen's packet exp, expm1 and tanh have a
// packet floor to work with and cost 0.2-1.5 ns an element against 3-5 ns for the scalar
// functions (bench/README.md); SSE2 emulates the floor and its packet expm1 is slower than scalar.
#if defined(EIGEN_VECTORIZE_SSE4_1)
inline constexpr bool kPacketMath = true;
#else
inline constexpr bool kPacketMath = false;
#endif

// f(chunk) on y[0, n) one SIMD packet at a time. The last partial packet is zero-padded, so every
// element takes the same packet code whatever its position, and a column of a batch stays
// bit-identical to the same column alone.
template <typename S, typename F>
void for_each_packet(S* y, Eigen::Index n, F f) noexcept {
  constexpr int P = kPacket<S>;
  using Chunk = Eigen::Array<S, P, 1>;
  for (Eigen::Index i = 0; i < n; i += P) {
    const int m = int(n - i < P ? n - i : P);
    Chunk v = Chunk::Zero();
    for (int k = 0; k < m; ++k) v[k] = y[i + k];
    f(v);
    for (int k = 0; k < m; ++k) y[i + k] = v[k];
  }
}

// The ELU with packet math: expm1 on the whole packet, then the select (which Eigen 3.4 would
// evaluate coefficient by coefficient, expm1 included, inside one expression).
template <typename S>
void elu_packets(S* y, Eigen::Index n) noexcept {
  for_each_packet(y, n, [](auto& v) {
    using Chunk = std::decay_t<decltype(v)>;
    const Chunk e = v.expm1();
    for (int k = 0; k < Chunk::SizeAtCompileTime; ++k) v[k] = v[k] > 0 ? v[k] : e[k];
  });
}

// torch's nn.ELU (alpha = 1), nn.Tanh and nn.ReLU, in place.
template <typename V>
void actor_activate(Activation a, V& y) noexcept {
  using S = typename V::Scalar;
  switch (a) {
    case Activation::Elu:
      if constexpr (kPacketMath) {
        elu_packets(y.data(), y.size());
      } else {
        for (Eigen::Index i = 0; i < y.size(); ++i) y[i] = y[i] > S(0) ? y[i] : actor_expm1(y[i]);
      }
      break;
    case Activation::Tanh:
      if constexpr (kPacketMath) {
        for_each_packet(y.data(), y.size(), [](auto& v) { v = v.tanh(); });
      } else {
        for (Eigen::Index i = 0; i < y.size(); ++i) y[i] = actor_tanh(y[i]);
      }
      break;
    case Activation::Relu:
      for (Eigen::Index i = 0; i < y.size(); ++i) y[i] = y[i] > S(0) ? y[i] : S(0);
      break;
  }
}

// The stages of one column of a policy step. The single and the batched forward pass both run
// exactly these on each column, so a column of a batch is bit-identical to the same step alone.

// x = (obs - mean) / (std + eps), or obs without a normalizer.
template <typename S>
void actor_normalize(const RecurrentActorView<S>& w, const S* obs, S* x) noexcept {
  using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;
  const Eigen::Index n_obs = w.observation_size;
  Eigen::Map<const Vec> o(obs, n_obs);
  Eigen::Map<Vec> xv(x, n_obs);
  if (w.normalizer_mean != nullptr) {
    xv.array() = (o.array() - Eigen::Map<const Vec>(w.normalizer_mean, n_obs).array()) /
                 Eigen::Map<const Vec>(w.normalizer_denominator, n_obs).array();
  } else {
    xv = o;
  }
}

// gru_update below with packet math, one packet of the n hidden units at a time (zero-padded).
template <typename S>
void gru_update_packets(Eigen::Index n, const S* gi, const S* gh, const S* h, S* h_next) noexcept {
  constexpr int P = kPacket<S>;
  using Chunk = Eigen::Array<S, P, 1>;
  auto load = [n](const S* p, Eigen::Index i) {
    Chunk v = Chunk::Zero();
    for (int k = 0; k < P && i + k < n; ++k) v[k] = p[i + k];
    return v;
  };
  for (Eigen::Index i = 0; i < n; i += P) {
    const Chunk r = S(1) / (S(1) + (-(load(gi, i) + load(gh, i))).exp());
    const Chunk z = S(1) / (S(1) + (-(load(gi + n, i) + load(gh + n, i))).exp());
    const Chunk c = (load(gi + 2 * n, i) + r * load(gh + 2 * n, i)).tanh();
    const Chunk out = (S(1) - z) * c + z * load(h, i);
    for (int k = 0; k < P && i + k < n; ++k) h_next[i + k] = out[k];
  }
}

// torch's GRU cell from its gate pre-activations gi = W_ih x + b_ih, gh = W_hh h + b_hh (gate
// order r, z, n): h' = (1 - z) n + z h.
template <typename S>
void gru_update(Eigen::Index n, const S* gi, const S* gh, const S* h, S* h_next) noexcept {
  if constexpr (kPacketMath) {
    gru_update_packets(n, gi, gh, h, h_next);
    return;
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    const S r = actor_sigmoid(gi[i] + gh[i]);
    const S z = actor_sigmoid(gi[n + i] + gh[n + i]);
    const S c = actor_tanh(gi[2 * n + i] + r * gh[2 * n + i]);
    h_next[i] = (S(1) - z) * c + z * h[i];
  }
}

// Commits a finite step: h = h', action = clip(mean). Nothing changes on a non-finite one.
template <typename S>
Result actor_commit(const RecurrentActorView<S>& w, const S* mean_in, const S* h_next, S* h,
                    S* action) noexcept {
  using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;
  const Eigen::Map<const Vec> mean(mean_in, w.action_size()), hn(h_next, w.hidden_size);
  if (!mean.allFinite() || !hn.allFinite()) return Result::ErrorNonFinite;
  Eigen::Map<Vec>(h, w.hidden_size) = hn;
  Eigen::Map<Vec>(action, mean.size()) = mean.cwiseMax(-w.action_clip).cwiseMin(w.action_clip);
  return Result::Ok;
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
  const Eigen::Index n_obs = w.observation_size, n = w.hidden_size;
  if (!Eigen::Map<const Vec>(obs, n_obs).allFinite()) return Result::ErrorNonFinite;
  detail::actor_normalize(w, obs, s.x);
  linear_layer(w.weight_ih, 3 * n, n_obs, s.x, w.bias_ih, s.gi);
  linear_layer(w.weight_hh, 3 * n, n, h, w.bias_hh, s.gh);
  detail::gru_update(n, s.gi, s.gh, h, s.h_next);
  const int layers = w.num_layers;
  for (int l = 0; l < layers; ++l) {
    const auto li = std::size_t(l);
    const Eigen::Index rows = w.layer_rows[li];
    linear_layer(w.layer_weight[li], rows, Eigen::Index(w.layer_cols(l)),
                 l == 0 ? s.h_next : s.layer_out[li - 1], w.layer_bias[li], s.layer_out[li]);
    Eigen::Map<Vec> y(s.layer_out[li], rows);
    if (l + 1 < layers) detail::actor_activate(w.activation, y);
  }
  return detail::actor_commit(w, s.layer_out[std::size_t(layers - 1)], s.h_next, h, action);
}

// Work buffers of a batched forward pass, owned by the caller; each holds `capacity` columns,
// column-major: x [obs x capacity], gi and gh [3H x capacity], h_next [H x capacity],
// layer_out[l] [rows_l x capacity].
template <typename S>
struct RecurrentActorBatchScratch {
  int capacity = 0;
  S* x = nullptr;
  S* gi = nullptr;
  S* gh = nullptr;
  S* h_next = nullptr;
  std::array<S*, kMaxActorLayers> layer_out{};
};

// The weights of a view re-laid out for the batch kernel (pack_linear_weights), in one caller-owned
// block of packed_actor_weights_size(view) scalars: the same sums in the same order, so a batch
// over packed weights gives the same bits as over the view's, and streams its weights through
// memory in order. Packing runs once, when the weights are loaded.
template <typename S>
struct PackedActorWeights {
  const S* weight_ih = nullptr;
  const S* weight_hh = nullptr;
  std::array<const S*, kMaxActorLayers> layer_weight{};
};

template <typename S>
Eigen::Index packed_actor_weights_size(const RecurrentActorView<S>& w) noexcept {
  const Eigen::Index n = w.hidden_size;
  Eigen::Index size = 3 * n * (w.observation_size + n);
  for (int l = 0; l < w.num_layers; ++l)
    size += Eigen::Index(w.layer_rows[std::size_t(l)]) * w.layer_cols(l);
  return size;
}

// Packs a validated view into storage [packed_actor_weights_size(w)]; the result points into it.
template <typename S>
PackedActorWeights<S> pack_actor_weights(const RecurrentActorView<S>& w, S* storage) noexcept {
  PackedActorWeights<S> p;
  const Eigen::Index n = w.hidden_size;
  auto pack = [&storage](const S* src, Eigen::Index rows, Eigen::Index cols) {
    pack_linear_weights(src, rows, cols, storage);
    const S* packed = storage;
    storage += rows * cols;
    return packed;
  };
  p.weight_ih = pack(w.weight_ih, 3 * n, w.observation_size);
  p.weight_hh = pack(w.weight_hh, 3 * n, n);
  for (int l = 0; l < w.num_layers; ++l) {
    const auto li = std::size_t(l);
    p.layer_weight[li] = pack(w.layer_weight[li], w.layer_rows[li], w.layer_cols(l));
  }
  return p;
}

// `batch` policy steps side by side, as matrix-matrix products (linear_layer_batch): every weight
// read from memory serves the whole batch instead of one step, which is what makes a batch of
// rollouts cheaper than the same rollouts one by one. Column j of obs [obs x batch],
// h [H x batch] and action [actions x batch] ends exactly as recurrent_actor_forward leaves it for
// that column alone, result[j] included: a column with a non-finite observation or result keeps
// its h and action, and the other columns are not affected. 1 <= batch <= s.capacity. `packed`,
// when given, is pack_actor_weights of the same view (same results, faster).
template <typename S>
void recurrent_actor_forward_batch(const RecurrentActorView<S>& w,
                                   const RecurrentActorBatchScratch<S>& s, int batch, const S* obs,
                                   S* h, S* action, Result* result,
                                   const PackedActorWeights<S>* packed = nullptr) noexcept {
  using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;
  const Eigen::Index n_obs = w.observation_size, n = w.hidden_size, b = batch;
  for (Eigen::Index j = 0; j < b; ++j) {
    const bool finite = Eigen::Map<const Vec>(obs + j * n_obs, n_obs).allFinite();
    result[j] = finite ? Result::Ok : Result::ErrorNonFinite;
    // A rejected column computes on zeros: its outputs are discarded, and no NaN is carried.
    if (finite) {
      detail::actor_normalize(w, obs + j * n_obs, s.x + j * n_obs);
    } else {
      Eigen::Map<Vec>(s.x + j * n_obs, n_obs).setZero();
    }
  }
  // Y = W X + bias over the view's weights, or over their packed copy.
  auto product = [&](const S* weights, const S* packed_weights, Eigen::Index rows,
                     Eigen::Index cols, const S* x, const S* bias, S* y) {
    if (packed_weights != nullptr) {
      linear_layer_batch_packed(packed_weights, rows, cols, x, cols, b, bias, y, rows);
    } else {
      linear_layer_batch(weights, rows, cols, x, cols, b, bias, y, rows);
    }
  };
  product(w.weight_ih, packed ? packed->weight_ih : nullptr, 3 * n, n_obs, s.x, w.bias_ih, s.gi);
  product(w.weight_hh, packed ? packed->weight_hh : nullptr, 3 * n, n, h, w.bias_hh, s.gh);
  for (Eigen::Index j = 0; j < b; ++j) {
    detail::gru_update(n, s.gi + j * 3 * n, s.gh + j * 3 * n, h + j * n, s.h_next + j * n);
  }
  const int layers = w.num_layers;
  for (int l = 0; l < layers; ++l) {
    const auto li = std::size_t(l);
    const Eigen::Index rows = w.layer_rows[li], cols = w.layer_cols(l);
    const S* in = l == 0 ? s.h_next : s.layer_out[li - 1];
    product(w.layer_weight[li], packed ? packed->layer_weight[li] : nullptr, rows, cols, in,
            w.layer_bias[li], s.layer_out[li]);
    for (Eigen::Index j = 0; l + 1 < layers && j < b; ++j) {
      Eigen::Map<Vec> y(s.layer_out[li] + j * rows, rows);
      detail::actor_activate(w.activation, y);
    }
  }
  const auto last = std::size_t(layers - 1);
  const Eigen::Index actions = w.action_size();
  for (Eigen::Index j = 0; j < b; ++j) {
    if (result[j] != Result::Ok) continue;
    result[j] = detail::actor_commit(w, s.layer_out[last] + j * actions, s.h_next + j * n,
                                     h + j * n, action + j * actions);
  }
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
