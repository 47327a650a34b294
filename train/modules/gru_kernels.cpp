// The GRU step kernels (gru_kernels.hpp). The float entry points are compiled three times
// (target_clones: AVX-512, AVX2, the baseline) and the loader picks one for the CPU, so the
// portable binary runs 16-wide here. sigmoid and tanh are written out because a call to libm
// would keep the loops scalar. They are branch-free (both sides of every select are computed),
// and the loops vectorize only because this file is compiled with -fno-trapping-math
// (train/CMakeLists.txt): otherwise GCC will not turn the clamps and selects into vector blends
// on SSE and AVX2.
#include "gru_kernels.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace phasesync_train {
namespace {

#define PHASESYNC_INLINE inline __attribute__((always_inline))

// exp(x) for x in [-87, 87] (clamped outside): x = k ln 2 + r with |r| <= ln 2 / 2, ln 2 split in
// two parts so that k ln 2 is exact, and e^r by a degree-7 polynomial (Cephes' expf
// coefficients). Measured against double exp over [-87, 87] in steps of 1e-5:
// 8.3e-8 relative, 1.4 ulp.
PHASESYNC_INLINE float exp_clamped(float x) {
  x = x < -87.0f ? -87.0f : (x > 87.0f ? 87.0f : x);
  const float k = (x * 1.44269504088896341f + 12582912.0f) - 12582912.0f;  // round(x / ln 2)
  float r = x - k * 0.693359375f;
  r = r - k * -2.12194440e-4f;
  float p = 1.9875691500e-4f;
  p = p * r + 1.3981999507e-3f;
  p = p * r + 8.3334519073e-3f;
  p = p * r + 4.1665795894e-2f;
  p = p * r + 1.6666665459e-1f;
  p = p * r + 5.0000001201e-1f;
  p = p * r * r + r + 1.0f;
  const std::int32_t bits = (static_cast<std::int32_t>(k) + 127) << 23;  // 2^k, k in [-126, 126]
  float scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return p * scale;
}

// 1 / (1 + e^-x): 1.5e-7 relative wherever the result is above 1e-30 (below, it is within 2e-38).
PHASESYNC_INLINE float sigmoid(float x) {
  return 1.0f / (1.0f + exp_clamped(-x));
}

// Below |x| = 0.625 an odd polynomial (Cephes' tanhf), where 1 - 2 / (e^2|x| + 1) would cancel;
// above it that form. 1.3e-7 relative, 7.5e-8 absolute over [-90, 90].
PHASESYNC_INLINE float tanh(float x) {
  const float ax = x < 0.0f ? -x : x;
  const float x2 = x * x;
  float p = -5.70498872745e-3f;
  p = p * x2 + 2.06390887954e-2f;
  p = p * x2 - 5.37397155531e-2f;
  p = p * x2 + 1.33314422036e-1f;
  p = p * x2 - 3.33332819422e-1f;
  const float small = p * x2 * x + x;
  const float large = 1.0f - 2.0f / (exp_clamped(2.0f * ax) + 1.0f);
  return ax < 0.625f ? small : (x < 0.0f ? -large : large);
}

PHASESYNC_INLINE double sigmoid(double x) {
  return 1.0 / (1.0 + std::exp(-x));
}
PHASESYNC_INLINE double tanh(double x) {
  return std::tanh(x);
}

// One row of the forward, in torch's order of operations (add, sigmoid, addcmul, tanh, sub,
// addcmul), so that only sigmoid, tanh and where the biases are added round differently from
// the torch version. Every array is its own restrict parameter: GCC vectorizes the loop only when
// it needs no alias checks, and it does not take restrict from pointers declared inside a loop.
template <class S>
PHASESYNC_INLINE void forward_row(std::int64_t H, const S* __restrict gi_r,
                                  const S* __restrict gi_z, const S* __restrict gi_n,
                                  const S* __restrict bi_r, const S* __restrict bi_z,
                                  const S* __restrict bi_n, const S* __restrict gh_r,
                                  const S* __restrict gh_z, S* __restrict gh_n,
                                  const S* __restrict bh_r, const S* __restrict bh_z,
                                  const S* __restrict bh_n, const S* __restrict h,
                                  S* __restrict r_out, S* __restrict z_out, S* __restrict n_out,
                                  S* __restrict y) {
  for (std::int64_t j = 0; j < H; ++j) {
    const S ghn = gh_n[j] + bh_n[j];
    gh_n[j] = ghn;
    const S r = sigmoid((gi_r[j] + bi_r[j]) + (gh_r[j] + bh_r[j]));
    const S z = sigmoid((gi_z[j] + bi_z[j]) + (gh_z[j] + bh_z[j]));
    const S n = tanh((gi_n[j] + bi_n[j]) + r * ghn);
    r_out[j] = r;
    z_out[j] = z;
    n_out[j] = n;
    y[j] = n + z * (h[j] - n);
  }
}

template <class S>
PHASESYNC_INLINE void scale_row(std::int64_t H, const S* __restrict x, S m, S* __restrict out) {
  for (std::int64_t j = 0; j < H; ++j) out[j] = x[j] * m;
}

template <class S>
PHASESYNC_INLINE void forward_rows(const GruForwardStep<S>& s, std::int64_t b0, std::int64_t b1) {
  const std::int64_t H = s.hidden;
  const S *bi = s.b_ih, *bh = s.b_hh;
  for (std::int64_t b = b0; b < b1; ++b) {
    const S* gi = s.gi + b * 3 * H;
    S* gh = s.gh + b * 3 * H;
    S* rz = s.rz + b * 2 * H;
    S* y = s.y + b * H;
    forward_row(H, gi, gi + H, gi + 2 * H, bi, bi + H, bi + 2 * H, gh, gh + H, gh + 2 * H, bh,
                bh + H, bh + 2 * H, s.hin + b * H, rz, rz + H, s.n + b * H, y);
    if (s.next_mask != nullptr) {
      scale_row(H, static_cast<const S*>(y), s.next_mask[b], s.next_hin + b * H);
    }
  }
}

// One row of the backward. With g the whole gradient of y (dy plus the masked gradient of step
// t + 1's input):
//   d pre_n = g (1 - z)(1 - n^2), d pre_z = g (h - n) z (1 - z), d pre_r = d pre_n gh_n r (1 - r),
//   d gh_n = d pre_n r, d h = g z (+ d gh W_hh, by the caller).
// The factors are grouped as the torch version grouped them; h - n is the forward's own
// difference, recomputed. dh is read (the carry) and written.
template <class S, bool kCarry>
PHASESYNC_INLINE void backward_row(std::int64_t H, const S* __restrict dy, S* __restrict dh, S m,
                                   const S* __restrict h, const S* __restrict r_in,
                                   const S* __restrict z_in, const S* __restrict n_in,
                                   const S* __restrict gh_n, S* __restrict dgh_r,
                                   S* __restrict dgh_z, S* __restrict dgh_n, S* __restrict dgi_r,
                                   S* __restrict dgi_z, S* __restrict dgi_n) {
  for (std::int64_t j = 0; j < H; ++j) {
    const S g = kCarry ? dy[j] + dh[j] * m : dy[j];
    const S r = r_in[j], z = z_in[j], n = n_in[j];
    const S dpn = g * ((S(1) - z) * (S(1) - n * n));
    const S dr = dpn * (gh_n[j] * r * (S(1) - r));
    const S dz = g * ((h[j] - n) * z * (S(1) - z));
    dgh_r[j] = dr;
    dgh_z[j] = dz;
    dgh_n[j] = dpn * r;
    dgi_r[j] = dr;
    dgi_z[j] = dz;
    dgi_n[j] = dpn;
    dh[j] = g * z;
  }
}

template <class S>
PHASESYNC_INLINE void backward_rows(const GruBackwardStep<S>& s, std::int64_t b0, std::int64_t b1) {
  const std::int64_t H = s.hidden;
  // The carry is a template parameter so that the last step's loop reads no dh.
  const auto rows = [&](auto carry) {
    for (std::int64_t b = b0; b < b1; ++b) {
      const S* rz = s.rz + b * 2 * H;
      S* dgh = s.dgh + b * 3 * H;
      S* dgi = s.dgi + b * 3 * H;
      backward_row<S, decltype(carry)::value>(H, s.dy + b * H, s.dh + b * H,
                                              carry ? s.next_mask[b] : S(0), s.hin + b * H, rz,
                                              rz + H, s.n + b * H, s.gh + b * 3 * H + 2 * H, dgh,
                                              dgh + H, dgh + 2 * H, dgi, dgi + H, dgi + 2 * H);
    }
  };
  if (s.next_mask != nullptr) {
    rows(std::true_type{});
  } else {
    rows(std::false_type{});
  }
}

#undef PHASESYNC_INLINE

}  // namespace

__attribute__((target_clones("avx512f", "avx2", "default"))) void gru_forward_rows(
    const GruForwardStep<float>& s, std::int64_t b0, std::int64_t b1) {
  forward_rows(s, b0, b1);
}

void gru_forward_rows(const GruForwardStep<double>& s, std::int64_t b0, std::int64_t b1) {
  forward_rows(s, b0, b1);
}

__attribute__((target_clones("avx512f", "avx2", "default"))) void gru_backward_rows(
    const GruBackwardStep<float>& s, std::int64_t b0, std::int64_t b1) {
  backward_rows(s, b0, b1);
}

void gru_backward_rows(const GruBackwardStep<double>& s, std::int64_t b0, std::int64_t b1) {
  backward_rows(s, b0, b1);
}

float sigmoid_approx(float x) {
  return sigmoid(x);
}
float tanh_approx(float x) {
  return tanh(x);
}

}  // namespace phasesync_train
