// Views over data compiled into the program as `const` arrays (flash on a microcontroller): the
// motion bank, the recurrent actor and the joint-angle reconstructor bind to them without a copy,
// a heap or a file system. phasesync-flash-header (firmware/tools/) writes such a header from the
// files the desktop loaders read, so both paths run on the same values (bit-identical; tested).
//
// Layout (docs/decisions.md, "Data in flash"): an actor is a set of plain column-major arrays
// (RecurrentActorView, recurrent_actor_view.hpp). A bank's frames and a reconstructor's weights are
// the byte image of MotionFrame<S>[] and ReconstructorWeights<S>: these types hold nothing but
// scalars of type S (Eigen fixed-size members and their alignment padding), so the image is an
// array of S, each element read through an lvalue of type S. The generated header static_asserts
// sizeof and alignof of the image type against the values at generation, so a compiler or Eigen
// configuration that lays them out differently fails the build instead of reading garbage.
#pragma once

#include <cstddef>

#include "phasesync/motion_bank.hpp"
#include "phasesync/recurrent_actor_view.hpp"

namespace phasesync {

// Scalars in one MotionFrame<S> (the image stride), padding included.
template <typename S>
inline constexpr std::size_t kMotionFrameScalars = sizeof(MotionFrame<S>) / sizeof(S);

static_assert(sizeof(MotionFrame<float>) % sizeof(float) == 0, "frame image is whole floats");
static_assert(sizeof(MotionFrame<double>) % sizeof(double) == 0, "frame image is whole doubles");

// A bank view over a frame image (variant-major, num_variants * frames_per_cycle frames) and its
// variant table. `frame_image` must be aligned to alignof(MotionFrame<S>) (the generator writes
// alignas) and hold num_variants * frames_per_cycle * kMotionFrameScalars<S> scalars.
template <typename S>
MotionBankView<S> flash_motion_bank(const S* frame_image, const MotionVariantInfo<S>* variants,
                                    int num_variants, int frames_per_cycle,
                                    S frame_rate_hz) noexcept {
  return MotionBankView<S>(reinterpret_cast<const MotionFrame<S>*>(frame_image), variants,
                           num_variants, frames_per_cycle, frame_rate_hz);
}

// A weight struct (ReconstructorWeights<S>) over its image; same conditions as above.
template <typename Weights, typename S>
const Weights& flash_weights(const S* image) noexcept {
  static_assert(sizeof(Weights) % sizeof(S) == 0, "weight image is whole scalars");
  return *reinterpret_cast<const Weights*>(image);
}

}  // namespace phasesync
