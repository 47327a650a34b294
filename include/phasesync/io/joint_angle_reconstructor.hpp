// Loading and saving the joint-angle reconstructor (Section IV): JointAngleReconstructor, the
// computation of joint_angle_reconstructor_view.hpp with its own heap storage and load() from a
// safetensors file in the layout that header documents, and the exporters' helpers. NOT
// real-time: load() allocates everything once (the weights and the scratch live in two heap
// blocks, so the object itself is small and can sit on a stack); step() and reconstruct_window()
// are the view's, noexcept and allocation-free. Builds with -fno-exceptions -fno-rtti.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "phasesync/io/safetensors.hpp"
#include "phasesync/joint_angle_reconstructor_view.hpp"
#include "phasesync/result.hpp"

namespace phasesync {

// The value of the optional "format" metadata entry of a reconstructor file.
inline constexpr const char* kReconstructorFormat = "phasesync.joint_angle_reconstructor.v1";

// The tensors and metadata of `w` in the file layout above, for save_safetensors() (the trainer and
// the tests write files with it).
template <typename S, typename Dims>
std::vector<TensorToSave> reconstructor_tensors(const ReconstructorWeights<S, Dims>& w,
                                                TensorDType dtype = TensorDType::F32) {
  std::vector<TensorToSave> out;
  w.for_each_tensor([&](const std::string& name, const std::vector<std::int64_t>& shape,
                        const S* data, std::size_t n) {
    out.push_back({name, shape, std::vector<double>(data, data + n), dtype});
  });
  return out;
}

template <typename Dims = ReconstructorDims>
std::vector<std::pair<std::string, std::string>> reconstructor_metadata(double layer_norm_eps) {
  char eps[32];
  const auto r = std::to_chars(eps, eps + sizeof eps, layer_norm_eps);
  return {{"format", kReconstructorFormat},
          {"layer_norm_eps", std::string(eps, r.ptr)},
          {"window", std::to_string(Dims::window)},
          {"inputs",
           "thigh_acc_xyz[m/s^2],thigh_gyro_xyz[rad/s],thigh_rpy[rad],shank_acc_xyz,"
           "shank_gyro_xyz,shank_rpy"},
          {"outputs", "hip_rad,knee_rad,ankle_rad"}};
}

template <typename S, typename Dims = ReconstructorDims>
class JointAngleReconstructor : public JointAngleReconstructorView<S, Dims> {
  using View = JointAngleReconstructorView<S, Dims>;

 public:
  using typename View::Scratch;
  using typename View::Weights;
  static constexpr int C = View::C, J = View::J, L = View::L;

  JointAngleReconstructor() = default;
  JointAngleReconstructor(const JointAngleReconstructor& o) : View() { *this = o; }
  JointAngleReconstructor& operator=(const JointAngleReconstructor& o) {
    if (this == &o) return *this;
    w_ = o.w_ ? std::make_unique<Weights>(*o.w_) : nullptr;
    s_ = o.s_ ? std::make_unique<Scratch>(*o.s_) : nullptr;
    // A bound copy (bind()) shares the caller's weights and scratch, as the original does.
    this->wp_ = o.w_ ? w_.get() : o.wp_;
    this->sp_ = o.s_ ? s_.get() : o.sp_;
    return *this;
  }
  JointAngleReconstructor(JointAngleReconstructor&&) noexcept = default;
  JointAngleReconstructor& operator=(JointAngleReconstructor&&) noexcept = default;

  // Reads a safetensors file and checks every tensor (name, dtype, shape, finite values, positive
  // standard deviations) and the metadata against Dims. Not real-time. On failure the object is
  // left unloaded and `error` says "<file>: <where>: <reason>".
  bool load(const std::string& path, std::string* error) {
    SafetensorsFile file;
    if (!file.load(path, error)) {
      unload();
      return false;
    }
    return load(file, error);
  }

  bool load(const SafetensorsFile& f, std::string* error) {
    unload();
    auto fail = [&](const std::string& where, const std::string& reason) {
      if (error != nullptr) *error = detail::one_line(f.path() + ": " + where + ": " + reason);
      return false;
    };
    auto w = std::make_unique<Weights>();
    for (const auto& [key, value] : f.metadata()) {
      if (key == "format" && value != kReconstructorFormat) {
        return fail("metadata 'format'",
                    "'" + value.substr(0, 64) + "', expected '" + kReconstructorFormat + "'");
      }
      if (key == "layer_norm_eps") {
        double eps = 0;
        const char* end = value.data() + value.size();
        const auto r = std::from_chars(value.data(), end, eps);
        if (r.ec != std::errc() || r.ptr != end || !(eps > 0) || !std::isfinite(eps)) {
          return fail("metadata 'layer_norm_eps'",
                      "'" + value.substr(0, 32) + "' is not a positive number");
        }
        w->layer_norm_eps = S(eps);
      }
    }
    // Every tensor of the architecture, with its exact shape and a floating dtype.
    std::vector<std::string> known;
    bool ok = true;
    std::vector<S> values;
    w->for_each_tensor([&](const std::string& name, const std::vector<std::int64_t>& shape, S* data,
                           std::size_t n) {
      if (!ok) return;
      known.push_back(name);
      const TensorInfo* t = f.find(name);
      if (t == nullptr) {
        ok = fail("tensor '" + name + "'", "missing (expected shape " + shape_to_string(shape) +
                                               "; docs/reconstruction.md lists the layout)");
        return;
      }
      if (t->dtype != TensorDType::F32 && t->dtype != TensorDType::F64) {
        ok = fail("tensor '" + name + "'",
                  std::string("dtype ") + to_string(t->dtype) + ", expected F32 or F64");
        return;
      }
      if (t->shape != shape) {
        ok = fail("tensor '" + name + "'", "shape " + shape_to_string(t->shape) + ", expected " +
                                               shape_to_string(shape) +
                                               " for this architecture (ReconstructorDims)");
        return;
      }
      std::string why;
      if (!f.read_tensor(name, shape, values, &why)) {
        ok = fail("tensor '" + name + "'", why);
        return;
      }
      for (std::size_t i = 0; i < n; ++i) data[i] = values[i];
    });
    if (!ok) return false;
    for (const TensorInfo& t : f.tensors()) {
      bool found = false;
      for (const std::string& k : known) found = found || k == t.name;
      if (!found) {
        return fail("tensor '" + t.name + "'",
                    "unexpected for this architecture (ReconstructorDims with " +
                        std::to_string(L) + " layers; docs/reconstruction.md lists the layout)");
      }
    }
    return install(std::move(w), error, f.path());
  }

  // Takes weights built in memory (tests, the trainer's self-check); `label` prefixes errors.
  bool load_weights(const Weights& w, std::string* error,
                    const std::string& label = "in-memory weights") {
    unload();
    return install(std::make_unique<Weights>(w), error, label);
  }

  // The view's bind(), dropping what load() owned first.
  Result bind(const Weights& weights, Scratch& scratch) noexcept {
    unload();
    return View::bind(weights, scratch);
  }

 private:
  void unload() noexcept {
    w_.reset();
    s_.reset();
    this->unbind();
  }

  bool install(std::unique_ptr<Weights> w, std::string* error, const std::string& label) {
    auto fail = [&](const std::string& where, const std::string& reason) {
      if (error != nullptr) *error = detail::one_line(label + ": " + where + ": " + reason);
      return false;
    };
    std::string bad;
    w->for_each_tensor(
        [&](const std::string& name, const std::vector<std::int64_t>&, S* data, std::size_t n) {
          for (std::size_t i = 0; bad.empty() && i < n; ++i) {
            if (!std::isfinite(data[i])) {
              bad = "tensor '" + name + "': element " + std::to_string(i) +
                    " (row-major) is NaN or Inf (or out of range for the scalar type)";
            }
          }
        });
    if (!bad.empty()) {
      if (error != nullptr) *error = detail::one_line(label + ": " + bad);
      return false;
    }
    for (int c = 0; c < C; ++c) {
      if (!(w->input_std[c] > S(0))) {
        return fail("tensor 'input_std'",
                    "element " + std::to_string(c) + " is not positive (a constant channel?)");
      }
    }
    for (int j = 0; j < J; ++j) {
      if (!(w->target_std[j] > S(0))) {
        return fail("tensor 'target_std'", "element " + std::to_string(j) + " is not positive");
      }
    }
    if (!(w->layer_norm_eps > S(0))) return fail("layer_norm_eps", "must be positive");
    w_ = std::move(w);
    s_ = std::make_unique<Scratch>();
    this->attach(w_.get(), s_.get());
    return true;
  }

  std::unique_ptr<Weights> w_;  // owned by load()/load_weights(), or null after bind()
  std::unique_ptr<Scratch> s_;
};

}  // namespace phasesync
