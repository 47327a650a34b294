// Human gait kinematics reconstruction (Section IV, contribution 1): a causal
// CNN-Transformer that maps a trailing window of two-IMU samples (thigh and shank; 3-axis
// acceleration, angular velocity and orientation each: 18 channels) to the sagittal hip, knee and
// ankle angles at the window's last sample. The paper fixes only "CNN-Transformer, causal, trailing
// 32-sample window (~1.62 s at ~19.75 Hz)"; the rest is this project's choice, explained in
// docs/reconstruction.md. With the default ReconstructorDims:
//
//   x [32 x 18] raw window, oldest sample first
//   -> (x - input_mean) / input_std                      per channel, training-set statistics
//   -> Conv1d 18->32, kernel 5, left zero padding 4, ReLU (causal: output t sees inputs t-4..t)
//   -> Conv1d 32->32, kernel 5, left zero padding 4, ReLU
//   -> + pos_embedding [32 x 32]                          learned, absolute within the window
//   -> 2 x pre-norm Transformer encoder layer (d_model 32, 4 heads, feed-forward 64, ReLU) with a
//      causal attention mask (token i attends to tokens j <= i):
//        z += out_proj(attention(norm1(z)));  z += linear2(relu(linear1(norm2(z))))
//   -> final_norm -> head Linear 32->3 on the LAST token -> * target_std + target_mean
//   -> hip, knee, ankle [rad]
//
// The padding is zeros (for conv1 in standardized units, i.e. the training-mean sample) at the
// start of every window, as torch's Conv1d after F.pad(x, (K-1, 0)): the model is a pure function
// of the 32 samples it is given, so the streamed step() and the per-window training forward pass
// are the same computation. Nothing after the window's last sample is used (no look-ahead); the
// causal mask additionally makes every token's features a function of the samples at or before it.
//
// This header is the computation, JointAngleReconstructorView over weights and a scratch block the
// caller owns (bind(); a firmware binds flash weights). The owning JointAngleReconstructor that
// reads the weights file (load()) and the exporters are in io/joint_angle_reconstructor.hpp.
//
// Weights: a safetensors file (io/safetensors.hpp) with exactly these tensors (F32 or F64; PyTorch
// names, so a torch nn.TransformerEncoderLayer(norm_first=True, batch_first=True) state dict maps
// onto layers.<l>.*):
//   input_mean [C], input_std [C], target_mean [J], target_std [J]
//   conv1.weight [C1, C, K], conv1.bias [C1], conv2.weight [D, C1, K], conv2.bias [D]
//   pos_embedding [W, D]
//   layers.<l>.norm1.weight [D], .norm1.bias [D], .norm2.weight [D], .norm2.bias [D]
//   layers.<l>.self_attn.in_proj_weight [3D, D] (rows q, k, v), .self_attn.in_proj_bias [3D]
//   layers.<l>.self_attn.out_proj.weight [D, D], .self_attn.out_proj.bias [D]
//   layers.<l>.linear1.weight [F, D], .linear1.bias [F], .linear2.weight [D, F], .linear2.bias [D]
//   final_norm.weight [D], final_norm.bias [D], head.weight [J, D], head.bias [J]
// plus optional string metadata: "format" (must be kReconstructorFormat when present) and
// "layer_norm_eps" (default ReconstructorDims::layer_norm_eps). docs/reconstruction.md lists it.
//
// Real-time rules: bind() copies nothing and allocates nothing; step(), reconstruct_window()
// and reset() are noexcept, allocation-free (fixed-size Eigen types, products with .noalias()) and
// do a fixed amount of work per call (no data-dependent loop). Builds with -fno-exceptions
// -fno-rtti.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "phasesync/result.hpp"

namespace phasesync {

// Compile-time architecture. Every figure is a default: define another struct with the same members
// to build a different size (the trainer takes the same figures on its command line).
struct ReconstructorDims {
  static constexpr int channels = 18;       // IMU channels per sample (Section IV)
  static constexpr int window = 32;         // trailing samples, ~1.62 s at 19.75 Hz (Section IV)
  static constexpr int kernel = 5;          // causal conv kernel, ~0.25 s of context per layer
  static constexpr int conv_channels = 32;  // conv1 output channels
  static constexpr int model = 32;          // conv2 output channels = Transformer d_model
  static constexpr int heads = 4;           // attention heads (head size model / heads = 8)
  static constexpr int feedforward = 64;    // Transformer feed-forward width
  static constexpr int layers = 2;          // Transformer encoder layers
  static constexpr int joints = 3;          // hip, knee, ankle (sagittal)
  static constexpr double layer_norm_eps = 1e-5;  // torch.nn.LayerNorm's default
};

// Joint order of the output and of the target tensors.
enum class ReconstructedJoint : int { Hip = 0, Knee = 1, Ankle = 2 };

template <typename S, typename Dims = ReconstructorDims>
struct ReconstructorInput {
  // One IMU sample in the recording CSV's column order: thigh acc x,y,z [m/s^2], gyro x,y,z
  // [rad/s], roll, pitch, yaw [rad], then the same nine for the shank (docs/reconstruction.md).
  Eigen::Matrix<S, Dims::channels, 1> imu = Eigen::Matrix<S, Dims::channels, 1>::Zero();
};

template <typename S, typename Dims = ReconstructorDims>
struct ReconstructorOutput {
  // Sagittal hip, knee, ankle [rad] (ReconstructedJoint order). While !valid (warm-up) this holds
  // the training-mean angles (target_mean), the best constant guess.
  Eigen::Matrix<S, Dims::joints, 1> angles_rad = Eigen::Matrix<S, Dims::joints, 1>::Zero();
  bool valid = false;  // true once a full window of samples has been seen since reset()
  S hip_rad() const noexcept { return angles_rad[0]; }
  S knee_rad() const noexcept { return angles_rad[1]; }
  S ankle_rad() const noexcept { return angles_rad[2]; }
};

namespace detail {

// "layers.<l>.<suffix>" in a fixed buffer (this header uses no std::string): the tensor names of
// encoder layer l, PyTorch's state-dict naming.
class LayerTensorName {
 public:
  explicit LayerTensorName(int layer) noexcept {
    const char* prefix = "layers.";
    while (*prefix != '\0') buf_[n_++] = *prefix++;
    char digits[12];
    int d = 0;
    unsigned v = layer < 0 ? 0u : static_cast<unsigned>(layer);
    do {
      digits[d++] = static_cast<char>('0' + v % 10);
      v /= 10;
    } while (v != 0);
    while (d > 0) buf_[n_++] = digits[--d];
    buf_[n_++] = '.';
  }
  // The full name with `suffix` (cut to fit the buffer; every suffix above is far shorter).
  const char* operator()(const char* suffix) noexcept {
    std::size_t i = n_;
    while (*suffix != '\0' && i + 1 < sizeof buf_) buf_[i++] = *suffix++;
    buf_[i] = '\0';
    return buf_;
  }

 private:
  char buf_[80] = {};
  std::size_t n_ = 0;
};

}  // namespace detail

// The weights in memory, row-major in the file's (PyTorch's) layout. Large: allocate on the heap.
template <typename S, typename Dims = ReconstructorDims>
struct ReconstructorWeights {
  static constexpr int C = Dims::channels, W = Dims::window, K = Dims::kernel,
                       C1 = Dims::conv_channels, D = Dims::model, F = Dims::feedforward,
                       J = Dims::joints;
  template <int R, int Cc>
  using Mat = Eigen::Matrix<S, R, Cc, Eigen::RowMajor>;
  template <int N>
  using Row = Eigen::Matrix<S, 1, N>;

  struct Layer {
    Row<D> norm1_weight, norm1_bias;
    Mat<3 * D, D> in_proj_weight;
    Row<3 * D> in_proj_bias;
    Mat<D, D> out_proj_weight;
    Row<D> out_proj_bias;
    Row<D> norm2_weight, norm2_bias;
    Mat<F, D> linear1_weight;
    Row<F> linear1_bias;
    Mat<D, F> linear2_weight;
    Row<D> linear2_bias;
  };

  Row<C> input_mean, input_std;
  Mat<C1, C * K> conv1_weight;  // [out][in][k] flattened, as torch's [out, in, k]
  Row<C1> conv1_bias;
  Mat<D, C1 * K> conv2_weight;
  Row<D> conv2_bias;
  Mat<W, D> pos_embedding;
  std::array<Layer, Dims::layers> layers;
  Row<D> final_norm_weight, final_norm_bias;
  Mat<J, D> head_weight;
  Row<J> head_bias;
  Row<J> target_mean, target_std;
  S layer_norm_eps = S(Dims::layer_norm_eps);

  // Calls f(name, shape, data, count) for every tensor in file order; data is row-major and name
  // a NUL-terminated string valid during the call. Set-up, not real-time (each shape is a small
  // vector): the loader, the exporters and the flash generator walk the layout with it.
  template <typename Fn>
  void for_each_tensor(Fn&& f) {
    using Shape = std::vector<std::int64_t>;
    auto v = [&](const char* name, auto& m, Shape shape) {
      f(name, shape, m.data(), std::size_t(m.size()));
    };
    v("input_mean", input_mean, {C});
    v("input_std", input_std, {C});
    v("conv1.weight", conv1_weight, {C1, C, K});
    v("conv1.bias", conv1_bias, {C1});
    v("conv2.weight", conv2_weight, {D, C1, K});
    v("conv2.bias", conv2_bias, {D});
    v("pos_embedding", pos_embedding, {W, D});
    for (int l = 0; l < Dims::layers; ++l) {
      Layer& L = layers[std::size_t(l)];
      detail::LayerTensorName p(l);
      v(p("norm1.weight"), L.norm1_weight, {D});
      v(p("norm1.bias"), L.norm1_bias, {D});
      v(p("self_attn.in_proj_weight"), L.in_proj_weight, {3 * D, D});
      v(p("self_attn.in_proj_bias"), L.in_proj_bias, {3 * D});
      v(p("self_attn.out_proj.weight"), L.out_proj_weight, {D, D});
      v(p("self_attn.out_proj.bias"), L.out_proj_bias, {D});
      v(p("norm2.weight"), L.norm2_weight, {D});
      v(p("norm2.bias"), L.norm2_bias, {D});
      v(p("linear1.weight"), L.linear1_weight, {F, D});
      v(p("linear1.bias"), L.linear1_bias, {F});
      v(p("linear2.weight"), L.linear2_weight, {D, F});
      v(p("linear2.bias"), L.linear2_bias, {D});
    }
    v("final_norm.weight", final_norm_weight, {D});
    v("final_norm.bias", final_norm_bias, {D});
    v("head.weight", head_weight, {J, D});
    v("head.bias", head_bias, {J});
    v("target_mean", target_mean, {J});
    v("target_std", target_std, {J});
  }
  template <typename Fn>
  void for_each_tensor(Fn&& f) const {
    const_cast<ReconstructorWeights*>(this)->for_each_tensor(
        [&](const char* name, const std::vector<std::int64_t>& shape, S* data, std::size_t n) {
          f(name, shape, static_cast<const S*>(data), n);
        });
  }
};

template <typename S, typename Dims = ReconstructorDims>
class JointAngleReconstructorView {
 public:
  using Weights = ReconstructorWeights<S, Dims>;
  using Input = ReconstructorInput<S, Dims>;
  using Output = ReconstructorOutput<S, Dims>;
  static constexpr int C = Dims::channels, W = Dims::window, K = Dims::kernel,
                       C1 = Dims::conv_channels, D = Dims::model, H = Dims::heads,
                       F = Dims::feedforward, J = Dims::joints, L = Dims::layers;
  static constexpr int kHeadSize = D / H;
  static_assert(D % H == 0, "ReconstructorDims: model must be a multiple of heads");
  static_assert(C > 0 && W > 0 && K > 0 && C1 > 0 && F > 0 && J > 0 && L > 0,
                "ReconstructorDims: every size must be positive");
  template <int R, int Cc>
  using Mat = Eigen::Matrix<S, R, Cc, Eigen::RowMajor>;
  template <int N>
  using Row = Eigen::Matrix<S, 1, N>;
  // A raw window, one sample per row, oldest first.
  using Window = Mat<W, C>;

  // The scratch and streaming state of one reconstructor (about 80 kB in float): put it in static
  // storage for bind().
  struct Scratch;

  // Binds weights the caller owns (in flash: flash_weights() over a phasesync-flash-header image)
  // and a scratch block it owns: no heap, no file, nothing copied. Checks the standard deviations
  // and epsilon (every value was checked for NaN/Inf when the generator loaded the file). Both must
  // outlive the reconstructor. ErrorInvalidConfig leaves it unloaded.
  Result bind(const Weights& weights, Scratch& scratch) noexcept {
    unbind();
    for (int c = 0; c < C; ++c) {
      if (!(weights.input_std[c] > S(0))) return Result::ErrorInvalidConfig;
    }
    for (int j = 0; j < J; ++j) {
      if (!(weights.target_std[j] > S(0))) return Result::ErrorInvalidConfig;
    }
    if (!(weights.layer_norm_eps > S(0))) return Result::ErrorInvalidConfig;
    attach(&weights, &scratch);
    return Result::Ok;
  }

  bool is_loaded() const noexcept { return wp_ != nullptr; }
  const Weights& weights() const noexcept { return *wp_; }

  // Forgets every sample: the next step() starts a new warm-up.
  void reset() noexcept {
    if (sp_ == nullptr) return;
    sp_->window.setZero();
    sp_->seen = 0;
  }

  // Samples pushed since reset(), saturating at the window length.
  int samples_seen() const noexcept { return sp_ != nullptr ? sp_->seen : 0; }

  // One IMU sample: appends it to the trailing window and, once W samples have been seen, outputs
  // the angles at this sample (valid = true). During warm-up it outputs valid = false with the
  // training-mean angles. NaN or Inf in the input returns ErrorNonFinite and changes nothing (the
  // window, the count and `out` stay as they were); so does a non-finite network result.
  Result step(const Input& in, Output& out) noexcept {
    if (wp_ == nullptr) return Result::ErrorNotInitialized;
    if (!in.imu.allFinite()) return Result::ErrorNonFinite;
    Scratch& s = *sp_;
    // Build the shifted window in x0 first, so an error below leaves s.window untouched.
    s.x0.template topRows<W - 1>() = s.window.template bottomRows<W - 1>();
    s.x0.row(W - 1) = (in.imu.transpose() - wp_->input_mean).cwiseQuotient(wp_->input_std);
    const int seen = s.seen < W ? s.seen + 1 : W;
    if (seen < W) {
      s.window = s.x0;
      s.seen = seen;
      out.angles_rad = wp_->target_mean.transpose();
      out.valid = false;
      return Result::Ok;
    }
    if (!forward(s)) return Result::ErrorNonFinite;
    s.window = s.x0;
    s.seen = seen;
    out.angles_rad = s.angles;
    out.valid = true;
    return Result::Ok;
  }

  // The angles at the last sample of a given raw window (oldest sample first), independent of the
  // streaming state (it uses the scratch but leaves the window and the count alone). For
  // evaluation and tests; same cost as step().
  Result reconstruct_window(const Window& raw, Output& out) noexcept {
    if (wp_ == nullptr) return Result::ErrorNotInitialized;
    if (!raw.allFinite()) return Result::ErrorNonFinite;
    Scratch& s = *sp_;
    for (int t = 0; t < W; ++t) {
      s.x0.row(t) = (raw.row(t) - wp_->input_mean).cwiseQuotient(wp_->input_std);
    }
    if (!forward(s)) return Result::ErrorNonFinite;
    out.angles_rad = s.angles;
    out.valid = true;
    return Result::Ok;
  }

 public:
  struct Scratch {
    Mat<W, C> window;  // standardized samples, oldest first (the streaming state)
    int seen = 0;
    Mat<W, C> x0;  // the window being evaluated
    Mat<W, C * K> p1;
    Mat<W, C1> h1;
    Mat<W, C1 * K> p2;
    Mat<W, D> z, y;
    Mat<W, 3 * D> qkv;
    Mat<W, W> scores;
    Mat<W, D> attn;
    Mat<W, F> ff;
    Row<D> z_last, y_last, attn_last;
    Row<W> scores_last;
    Row<F> ff_last;
    Row<J> y_out;
    Eigen::Matrix<S, J, 1> angles;
  };

 protected:
  void unbind() noexcept {
    wp_ = nullptr;
    sp_ = nullptr;
  }

  // Points the computation at checked weights and a scratch block and starts a new warm-up.
  void attach(const Weights* weights, Scratch* scratch) noexcept {
    wp_ = weights;
    sp_ = scratch;
    sp_->x0.setZero();
    reset();
  }

  // What the computation reads: the caller's (bind()) or an owning loader's storage
  // (io/joint_angle_reconstructor.hpp), which sets them through attach().
  const Weights* wp_ = nullptr;
  Scratch* sp_ = nullptr;

 private:
  template <typename Rows>
  static void layer_norm(const Rows& in, Rows& out, const Row<D>& g, const Row<D>& b,
                         S eps) noexcept {
    for (Eigen::Index r = 0; r < in.rows(); ++r) {
      const S mean = in.row(r).mean();
      const S var = (in.row(r).array() - mean).square().mean();
      const S inv = S(1) / std::sqrt(var + eps);
      out.row(r) = ((in.row(r).array() - mean) * inv * g.array() + b.array()).matrix();
    }
  }

  // Causal im2col for a kernel-K conv with K-1 zeros of left padding: p(t, c*K + k) =
  // x(t - (K-1) + k, c), matching torch's [out, in, k] weight flattened row-major.
  template <int Cin>
  static void im2col(const Mat<W, Cin>& x, Mat<W, Cin * K>& p) noexcept {
    for (int t = 0; t < W; ++t) {
      for (int c = 0; c < Cin; ++c) {
        for (int k = 0; k < K; ++k) {
          const int src = t - (K - 1) + k;
          p(t, c * K + k) = src >= 0 ? x(src, c) : S(0);
        }
      }
    }
  }

  // The network on s.x0 (standardized window); writes s.y. False on a non-finite result.
  bool forward(Scratch& s) noexcept {
    const Weights& w = *wp_;
    im2col<C>(s.x0, s.p1);
    s.h1.noalias() = s.p1 * w.conv1_weight.transpose();
    s.h1.rowwise() += w.conv1_bias;
    s.h1 = s.h1.cwiseMax(S(0));
    im2col<C1>(s.h1, s.p2);
    s.z.noalias() = s.p2 * w.conv2_weight.transpose();
    s.z.rowwise() += w.conv2_bias;
    s.z = s.z.cwiseMax(S(0));
    s.z += w.pos_embedding;
    const S scale = S(1) / std::sqrt(S(kHeadSize));
    const S eps = w.layer_norm_eps;
    for (int l = 0; l < L; ++l) {
      const typename Weights::Layer& lw = w.layers[std::size_t(l)];
      const bool last = l == L - 1;
      layer_norm(s.z, s.y, lw.norm1_weight, lw.norm1_bias, eps);
      s.qkv.noalias() = s.y * lw.in_proj_weight.transpose();
      s.qkv.rowwise() += lw.in_proj_bias;
      if (!last) {
        for (int h = 0; h < H; ++h) {
          const int q0 = h * kHeadSize, k0 = D + h * kHeadSize, v0 = 2 * D + h * kHeadSize;
          s.scores.noalias() = s.qkv.template middleCols<kHeadSize>(q0) *
                               s.qkv.template middleCols<kHeadSize>(k0).transpose();
          for (int i = 0; i < W; ++i) {
            // Causal mask: token i sees tokens 0..i only.
            S m = s.scores(i, 0);
            for (int j = 1; j <= i; ++j) m = std::max(m, s.scores(i, j));
            S sum = S(0);
            for (int j = 0; j <= i; ++j) {
              const S e = std::exp((s.scores(i, j) - m) * scale);
              s.scores(i, j) = e;
              sum += e;
            }
            for (int j = 0; j <= i; ++j) s.scores(i, j) /= sum;
            for (int j = i + 1; j < W; ++j) s.scores(i, j) = S(0);
          }
          s.attn.template middleCols<kHeadSize>(q0).noalias() =
              s.scores * s.qkv.template middleCols<kHeadSize>(v0);
        }
        s.z.noalias() += s.attn * lw.out_proj_weight.transpose();
        s.z.rowwise() += lw.out_proj_bias;
        layer_norm(s.z, s.y, lw.norm2_weight, lw.norm2_bias, eps);
        s.ff.noalias() = s.y * lw.linear1_weight.transpose();
        s.ff.rowwise() += lw.linear1_bias;
        s.ff = s.ff.cwiseMax(S(0));
        s.z.noalias() += s.ff * lw.linear2_weight.transpose();
        s.z.rowwise() += lw.linear2_bias;
      } else {
        // Only the last token reaches the head: its query over every key (all are in its past),
        // then its feed-forward. Same result as the full layer's last row.
        for (int h = 0; h < H; ++h) {
          const int q0 = h * kHeadSize, k0 = D + h * kHeadSize, v0 = 2 * D + h * kHeadSize;
          s.scores_last.noalias() = s.qkv.row(W - 1).template segment<kHeadSize>(q0) *
                                    s.qkv.template middleCols<kHeadSize>(k0).transpose();
          const S m = s.scores_last.maxCoeff();
          s.scores_last = ((s.scores_last.array() - m) * scale).exp().matrix();
          s.scores_last /= s.scores_last.sum();
          s.attn_last.template segment<kHeadSize>(q0).noalias() =
              s.scores_last * s.qkv.template middleCols<kHeadSize>(v0);
        }
        s.z_last = s.z.row(W - 1);
        s.z_last.noalias() += s.attn_last * lw.out_proj_weight.transpose();
        s.z_last += lw.out_proj_bias;
        layer_norm(s.z_last, s.y_last, lw.norm2_weight, lw.norm2_bias, eps);
        s.ff_last.noalias() = s.y_last * lw.linear1_weight.transpose();
        s.ff_last += lw.linear1_bias;
        s.ff_last = s.ff_last.cwiseMax(S(0));
        s.z_last.noalias() += s.ff_last * lw.linear2_weight.transpose();
        s.z_last += lw.linear2_bias;
      }
    }
    layer_norm(s.z_last, s.y_last, w.final_norm_weight, w.final_norm_bias, eps);
    s.y_out.noalias() = s.y_last * w.head_weight.transpose();
    s.y_out += w.head_bias;
    s.angles = (s.y_out.cwiseProduct(w.target_std) + w.target_mean).transpose();
    return s.angles.allFinite();
  }
};

}  // namespace phasesync
