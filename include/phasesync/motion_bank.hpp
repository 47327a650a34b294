// The retargeted motion library M (Section III): per-frame joint positions q*, joint velocities
// q*_dot, torso orientation R* and the maximal-coordinate states of the seven tracked bodies, at
// 60 Hz and 62 frames per cycle, for several amplitude variants.
//
// Two storage forms share one read interface (the pattern of Eigen::Map / manif's Map):
//  - MotionBank<S, MaxVariants, MaxFrames>: owning, capacity fixed at compile time, no heap; place
//    it in static storage in firmware (a 17-variant double bank is ~1 MB; float halves it);
//  - MotionBankView<S>: a non-owning view over arrays the caller owns (flash, DMA, shared memory).
// The real-time code (frame query, estimator, synchronizer) only ever reads a MotionBankView.
//
// Frame convention: one stored cycle of frames i = 0..N-1 at times i / f_s for cadence scale 1.
// Velocities are stored at cadence scale 1 and scaled at query time (Eq. 6). Body positions of the
// stored cycle start at the cycle's own origin; each further cycle adds the variant's stride
// (forward root displacement per cycle) to every x coordinate, so playback is seamless.
#pragma once

#include <array>
#include <cstddef>

#include "phasesync/exoskeleton_model.hpp"
#include "phasesync/paper_defaults.hpp"
#include "phasesync/result.hpp"

namespace phasesync {

// Hip, knee and ankle amplitude scales (s_h, s_k, s_a of theta, Section III).
template <typename S>
struct AmplitudeScales {
  S hip = S(1);
  S knee = S(1);
  S ankle = S(1);
};

// The full descriptor theta = [s_omega, s_h, s_k, s_a]: cadence comes from the caller at run time,
// amplitude from the chosen variant.
template <typename S>
struct GaitDescriptor {
  S cadence_scale = S(1);
  AmplitudeScales<S> amplitude{};
};

template <typename S>
struct MotionFrame {
  JointVector<S> joint_position_rad = JointVector<S>::Zero();
  JointVector<S> joint_velocity_radps = JointVector<S>::Zero();  // at cadence scale 1
  Quat<S> torso_orientation = Quat<S>::Identity();               // R*
  BodyStates<S> bodies{};                                        // velocities at cadence 1
};

template <typename S>
struct MotionVariantInfo {
  int id = 0;
  AmplitudeScales<S> scales{};
  S stride_length_m = S(0);  // forward root displacement over one cycle
};

template <typename S>
class MotionBankView {
 public:
  MotionBankView() noexcept = default;
  // frames: variant-major, frames[v * frames_per_cycle + i].
  MotionBankView(const MotionFrame<S>* frames, const MotionVariantInfo<S>* variants,
                 int num_variants, int frames_per_cycle,
                 S frame_rate_hz = S(paper::kFrameRateHz)) noexcept
      : frames_(frames),
        variants_(variants),
        num_variants_(num_variants),
        frames_per_cycle_(frames_per_cycle),
        frame_rate_hz_(frame_rate_hz) {}

  // Set-up check: pointers present, sizes positive, frame rate finite and positive.
  Validation validate() const noexcept {
    if (frames_ == nullptr || variants_ == nullptr) {
      return {Result::ErrorInvalidConfig, "motion bank view has no storage"};
    }
    if (num_variants_ <= 0) return {Result::ErrorInvalidConfig, "motion bank has no variants"};
    if (frames_per_cycle_ < 3) {
      return {Result::ErrorInvalidConfig, "motion bank needs at least 3 frames per cycle"};
    }
    if (!(frame_rate_hz_ > S(0)) || !is_finite(frame_rate_hz_)) {
      return {Result::ErrorInvalidConfig, "motion bank frame rate must be finite and positive"};
    }
    return {};
  }

  bool empty() const noexcept { return frames_ == nullptr || num_variants_ <= 0; }
  int num_variants() const noexcept { return num_variants_; }
  int frames_per_cycle() const noexcept { return frames_per_cycle_; }
  S frame_rate_hz() const noexcept { return frame_rate_hz_; }
  // Cycle frequency at cadence scale 1: f_s / N (60/62 = 0.968 cycles/s with the paper's figures).
  S nominal_cycle_frequency_hz() const noexcept {
    return frame_rate_hz_ / static_cast<S>(frames_per_cycle_);
  }
  bool has_variant(int v) const noexcept { return v >= 0 && v < num_variants_; }
  // Unchecked access (callers validate indices first).
  const MotionFrame<S>& frame(int variant, int i) const noexcept {
    return frames_[static_cast<std::size_t>(variant) * static_cast<std::size_t>(frames_per_cycle_) +
                   static_cast<std::size_t>(i)];
  }
  const MotionVariantInfo<S>& variant(int v) const noexcept {
    return variants_[static_cast<std::size_t>(v)];
  }

 private:
  const MotionFrame<S>* frames_ = nullptr;
  const MotionVariantInfo<S>* variants_ = nullptr;
  int num_variants_ = 0;
  int frames_per_cycle_ = 0;
  S frame_rate_hz_ = S(paper::kFrameRateHz);
};

// Owning bank with compile-time capacity. The frame count per cycle is a run-time value up to
// MaxFrames (the paper's bank uses 62).
template <typename S, int MaxVariants = paper::kNumAmplitudeVariants,
          int MaxFrames = paper::kFramesPerCycle>
class MotionBank {
  static_assert(MaxVariants > 0 && MaxFrames >= 3, "capacity must be positive");

 public:
  static constexpr int kMaxVariants = MaxVariants;
  static constexpr int kMaxFrames = MaxFrames;

  // Drops all variants and fixes the frames per cycle and frame rate of the bank.
  Result reset(int frames_per_cycle, S frame_rate_hz = S(paper::kFrameRateHz)) noexcept {
    if (frames_per_cycle < 3 || frames_per_cycle > MaxFrames) return Result::ErrorIndexOutOfRange;
    if (!(frame_rate_hz > S(0)) || !is_finite(frame_rate_hz)) return Result::ErrorInvalidConfig;
    frames_per_cycle_ = frames_per_cycle;
    frame_rate_hz_ = frame_rate_hz;
    num_variants_ = 0;
    return Result::Ok;
  }

  // Appends a variant; frames points to frames_per_cycle() frames. Returns the variant index in
  // `index_out` (may be null).
  Result add_variant(const MotionVariantInfo<S>& info, const MotionFrame<S>* frames,
                     int* index_out = nullptr) noexcept {
    if (num_variants_ >= MaxVariants || frames == nullptr) return Result::ErrorIndexOutOfRange;
    const int v = num_variants_;
    variants_[static_cast<std::size_t>(v)] = info;
    for (int i = 0; i < frames_per_cycle_; ++i) mutable_frame(v, i) = frames[i];
    ++num_variants_;
    if (index_out != nullptr) *index_out = v;
    return Result::Ok;
  }

  MotionBankView<S> view() const noexcept {
    return MotionBankView<S>(frames_.data(), variants_.data(), num_variants_, frames_per_cycle_,
                             frame_rate_hz_);
  }

  int num_variants() const noexcept { return num_variants_; }
  int frames_per_cycle() const noexcept { return frames_per_cycle_; }
  S frame_rate_hz() const noexcept { return frame_rate_hz_; }
  const MotionFrame<S>& frame(int v, int i) const noexcept { return frames_[slot(v, i)]; }
  MotionFrame<S>& mutable_frame(int v, int i) noexcept { return frames_[slot(v, i)]; }
  const MotionVariantInfo<S>& variant(int v) const noexcept {
    return variants_[static_cast<std::size_t>(v)];
  }
  MotionVariantInfo<S>& mutable_variant(int v) noexcept {
    return variants_[static_cast<std::size_t>(v)];
  }

 private:
  std::size_t slot(int v, int i) const noexcept {
    return static_cast<std::size_t>(v) * static_cast<std::size_t>(frames_per_cycle_) +
           static_cast<std::size_t>(i);
  }
  std::array<MotionFrame<S>, static_cast<std::size_t>(MaxVariants) * MaxFrames> frames_{};
  std::array<MotionVariantInfo<S>, MaxVariants> variants_{};
  int num_variants_ = 0;
  int frames_per_cycle_ = paper::kFramesPerCycle <= MaxFrames ? paper::kFramesPerCycle : MaxFrames;
  S frame_rate_hz_ = S(paper::kFrameRateHz);
};

// The paper's 17-variant bank at 62 frames per cycle.
template <typename S>
using PaperMotionBank = MotionBank<S, paper::kNumAmplitudeVariants, paper::kFramesPerCycle>;

}  // namespace phasesync
