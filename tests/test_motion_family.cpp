// Exact-FK motion family and the paper's 17-variant bank (motion_family.hpp; Section V, Table II).
// Tolerances below are the measured worst cases rounded up; docs/motion-family.md lists the
// measured values.
#include "support/allocation_guard.hpp"  // first: defines EIGEN_RUNTIME_NO_MALLOC before Eigen

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <type_traits>

#include "phasesync/io/motion_family.hpp"
#include "phasesync/io/source_gait.hpp"
#include "phasesync/motion_family.hpp"

using namespace phasesync;

namespace {

const std::string kGaitPath = std::string(PHASESYNC_DATA_DIR) + "/nominal_gait_fukuchi2018.csv";

template <typename S>
struct Family {
  ExoskeletonModel<S> model;
  SourceGait<S> source;
  SourceRoot<S> root;
  std::unique_ptr<PaperMotionBank<S>> bank = std::make_unique<PaperMotionBank<S>>();
};

// Built once per scalar type: the bank is ~1 MB (double), so it lives on the heap.
template <typename S>
const Family<S>& family() {
  static const Family<S>* f = [] {
    auto* fam = new Family<S>();
    std::string error;
    if (!load_nominal_gait_csv(kGaitPath, fam->source, &error)) FAIL(error);
    REQUIRE(derive_source_root(fam->model, fam->source, fam->root));
    const Validation v = build_paper_motion_bank(fam->model, fam->source, *fam->bank);
    INFO(v.message);
    REQUIRE(v);
    return fam;
  }();
  return *f;
}

template <typename S>
double tol(double double_tol, double float_tol) {
  return std::is_same<S, float>::value ? float_tol : double_tol;
}

template <typename S>
double pitch_of(const Quat<S>& q) {
  return 2.0 * std::atan2(double(q.y()), double(q.w()));
}

// Position of body b at frame i, with frames outside [0, N) taken from the neighbouring cycle.
template <typename S>
Vec3<double> unwrapped_position(const PaperMotionBank<S>& bank, int v, int b, int i) {
  const int n = bank.frames_per_cycle();
  const int cycles = i < 0 ? -1 : (i >= n ? 1 : 0);
  Vec3<double> p =
      bank.frame(v, i - cycles * n).bodies[std::size_t(b)].position_m.template cast<double>();
  p.x() += cycles * double(bank.variant(v).stride_length_m);
  return p;
}

}  // namespace

TEST_CASE("motion family: the 17-variant design", "[motion_family]") {
  const double h_lo = paper::kHipScaleMin, h_hi = paper::kHipScaleMax;
  const double k_lo = paper::kKneeScaleMin, k_hi = paper::kKneeScaleMax;
  const double a_lo = paper::kAnkleScaleMin, a_hi = paper::kAnkleScaleMax;
  int corners = 0;
  for (int id = 0; id < paper::kNumAmplitudeVariants; ++id) {
    const VariantDesignEntry& e = kPaperVariantDesign[id];
    INFO("id " << id);
    CHECK(e.id == id);
    CHECK((e.acc_training == (id <= 12)));
    CHECK((is_acc_training_variant(id) == (id <= 12)));
    CHECK((e.hip_scale >= h_lo && e.hip_scale <= h_hi));
    CHECK((e.knee_scale >= k_lo && e.knee_scale <= k_hi));
    CHECK((e.ankle_scale >= a_lo && e.ankle_scale <= a_hi));
    const bool corner = (e.hip_scale == h_lo || e.hip_scale == h_hi) &&
                        (e.knee_scale == k_lo || e.knee_scale == k_hi) &&
                        (e.ankle_scale == a_lo || e.ankle_scale == a_hi);
    if (corner) ++corners;
    CHECK(corner == (id >= 1 && id <= 8));
    for (int other = 0; other < id; ++other) {  // all 17 triples distinct
      const VariantDesignEntry& o = kPaperVariantDesign[other];
      CHECK_FALSE((o.hip_scale == e.hip_scale && o.knee_scale == e.knee_scale &&
                   o.ankle_scale == e.ankle_scale));
    }
  }
  CHECK(corners == 8);
  CHECK(paper::kNumAccTrainingVariants == 13);
  const VariantDesignEntry& nominal = kPaperVariantDesign[0];
  CHECK((nominal.hip_scale == 1.0 && nominal.knee_scale == 1.0 && nominal.ankle_scale == 1.0));
  // ID 9: the triple of Section VIII-B.
  CHECK(kPaperVariantDesign[9].hip_scale == 1.121);
  CHECK(kPaperVariantDesign[9].knee_scale == 1.166);
  CHECK(kPaperVariantDesign[9].ankle_scale == 0.917);

  // IDs 10-16 follow the documented Halton recipe (bases 2, 3, 5), rounded to 3 decimals.
  const auto radical_inverse = [](int k, int base) {
    double f = 1.0, r = 0.0;
    while (k > 0) {
      f /= base;
      r += f * (k % base);
      k /= base;
    }
    return r;
  };
  for (int id = 10; id <= 16; ++id) {
    const int k = id - 9;  // Halton points 1..7
    const bool held_out = id >= 13;
    const auto map = [&](double u, double lo, double hi) {
      const double w = held_out ? 0.1 + 0.8 * u : u;
      return lo + w * (hi - lo);
    };
    const VariantDesignEntry& e = kPaperVariantDesign[id];
    INFO("id " << id);
    CHECK(e.hip_scale == Approx(map(radical_inverse(k, 2), h_lo, h_hi)).margin(5e-4 + 1e-12));
    CHECK(e.knee_scale == Approx(map(radical_inverse(k, 3), k_lo, k_hi)).margin(5e-4 + 1e-12));
    CHECK(e.ankle_scale == Approx(map(radical_inverse(k, 5), a_lo, a_hi)).margin(5e-4 + 1e-12));
    if (held_out) {  // strictly inside the central 80 % of every range
      CHECK(
          (e.hip_scale >= h_lo + 0.1 * (h_hi - h_lo) && e.hip_scale <= h_hi - 0.1 * (h_hi - h_lo)));
      CHECK((e.knee_scale >= k_lo + 0.1 * (k_hi - k_lo) &&
             e.knee_scale <= k_hi - 0.1 * (k_hi - k_lo)));
      CHECK((e.ankle_scale >= a_lo + 0.1 * (a_hi - a_lo) &&
             e.ankle_scale <= a_hi - 0.1 * (a_hi - a_lo)));
    }
  }
}

TEMPLATE_TEST_CASE("motion family: bank layout and variant info", "[motion_family]", float,
                   double) {
  using S = TestType;
  const Family<S>& f = family<S>();
  const PaperMotionBank<S>& bank = *f.bank;
  REQUIRE(bank.num_variants() == 17);
  REQUIRE(bank.frames_per_cycle() == 62);
  CHECK(double(bank.frame_rate_hz()) == 60.0);
  CHECK(double(bank.view().nominal_cycle_frequency_hz()) == Approx(60.0 / 62.0));
  for (int v = 0; v < 17; ++v) {
    const MotionVariantInfo<S>& info = bank.variant(v);
    CHECK(info.id == v);
    CHECK(double(info.scales.hip) == Approx(kPaperVariantDesign[v].hip_scale).margin(1e-6));
    CHECK(double(info.scales.knee) == Approx(kPaperVariantDesign[v].knee_scale).margin(1e-6));
    CHECK(double(info.scales.ankle) == Approx(kPaperVariantDesign[v].ankle_scale).margin(1e-6));
  }
}

TEMPLATE_TEST_CASE("motion family: source root keeps the stance foot on the ground",
                   "[motion_family]", float, double) {
  using S = TestType;
  const Family<S>& f = family<S>();
  const SourceRoot<S>& r = f.root;
  const int n = r.frames_per_cycle;
  REQUIRE(n == 62);
  CHECK(double(r.x_m[0]) == 0.0);
  // A 1.75 m adult's comfortable stride is 1.2-1.5 m; the model gives 1.343 m.
  CHECK(double(r.stride_length_m) > 1.2);
  CHECK(double(r.stride_length_m) < 1.5);
  for (int i = 0; i < n; ++i) {
    const BodyStates<S> bodies =
        detail::fk_pose(f.model, r.x_m[std::size_t(i)], r.z_m[std::size_t(i)], f.source.frame(i));
    const std::array<S, 2> h = foot_sole_heights_m(f.model, bodies);
    CHECK(double(std::min(h[0], h[1])) == Approx(0.0).margin(tol<S>(1e-12, 1e-6)));
    CHECK(double(std::max(h[0], h[1])) > -1e-6);
    // Pinned pad: over the step i -> i+1 the pad lowest on both frames does not move forward in
    // the world (the wrap step adds the stride).
    const int j = (i + 1) % n;
    const S x_next = j == 0 ? r.x_m[0] + r.stride_length_m : r.x_m[std::size_t(j)];
    const auto a = detail::pad_centers(f.model, bodies);
    const auto b = detail::pad_centers(
        f.model, detail::fk_pose(f.model, x_next, r.z_m[std::size_t(j)], f.source.frame(j)));
    std::size_t pinned = 0;
    for (std::size_t p = 1; p < a.size(); ++p) {
      if (a[p].z() + b[p].z() < a[pinned].z() + b[pinned].z()) pinned = p;
    }
    CHECK(double(b[pinned].x() - a[pinned].x()) == Approx(0.0).margin(tol<S>(1e-12, 2e-6)));
    CHECK(double(x_next) > double(r.x_m[std::size_t(i)]));  // the root always moves forward
  }
}

TEMPLATE_TEST_CASE("motion family: variant 0 reproduces the source", "[motion_family]", float,
                   double) {
  using S = TestType;
  const Family<S>& f = family<S>();
  const PaperMotionBank<S>& bank = *f.bank;
  CHECK(double(bank.variant(0).stride_length_m) ==
        Approx(double(f.root.stride_length_m)).margin(1e-12));
  for (int i = 0; i < 62; ++i) {
    const MotionFrame<S>& fr = bank.frame(0, i);
    for (int j = 0; j < 6; ++j) {
      CHECK(double(fr.joint_position_rad[j]) ==
            Approx(double(f.source.frame(i)[j])).margin(tol<S>(1e-12, 1e-7)));
    }
    CHECK(double(fr.bodies[0].position_m.x()) ==
          Approx(double(f.root.x_m[std::size_t(i)])).margin(tol<S>(1e-12, 1e-6)));
    CHECK(double(fr.bodies[0].position_m.z()) ==
          Approx(double(f.root.z_m[std::size_t(i)])).margin(tol<S>(1e-12, 1e-6)));
  }
}

TEMPLATE_TEST_CASE("motion family: body states are exact FK of the stored joints",
                   "[motion_family]", float, double) {
  using S = TestType;
  const Family<S>& f = family<S>();
  const PaperMotionBank<S>& bank = *f.bank;
  const double t = tol<S>(1e-9, 2e-5);
  for (int v = 0; v < 17; ++v) {
    for (int i = 0; i < 62; ++i) {
      const MotionFrame<S>& fr = bank.frame(v, i);
      RootState<S> root;
      root.x_m = fr.bodies[0].position_m.x();
      root.z_m = fr.bodies[0].position_m.z();
      root.x_velocity_mps = fr.bodies[0].linear_velocity_mps.x();
      root.z_velocity_mps = fr.bodies[0].linear_velocity_mps.z();
      BodyStates<S> fk;
      forward_kinematics(f.model, root, fr.joint_position_rad, fr.joint_velocity_radps, fk);
      CHECK(double(fr.torso_orientation.angularDistance(Quat<S>::Identity())) < t);
      CHECK(fr.torso_orientation.coeffs() == fr.bodies[0].orientation.coeffs());
      for (int b = 0; b < 7; ++b) {
        const BodyState<S>& s = fr.bodies[std::size_t(b)];
        const BodyState<S>& e = fk[std::size_t(b)];
        CHECK(double((s.position_m - e.position_m).norm()) < t);
        CHECK(double(std::fabs(s.orientation.dot(e.orientation))) > 1.0 - t);
        CHECK(double(std::fabs(s.orientation.norm() - S(1))) < t);
        CHECK(double((s.linear_velocity_mps - e.linear_velocity_mps).norm()) < t);
        CHECK(double((s.angular_velocity_radps - e.angular_velocity_radps).norm()) < t);
      }
    }
  }
}

TEMPLATE_TEST_CASE("motion family: joint and root scaling as specified", "[motion_family]", float,
                   double) {
  using S = TestType;
  Family<S> f;  // own model: a non-zero neutral pose makes "scaling about q0" observable
  std::string error;
  REQUIRE(load_nominal_gait_csv(kGaitPath, f.source, &error));
  f.model.neutral_pose_rad << S(0.05), S(-0.03), S(0.10), S(0.20), S(-0.04), S(0.02);
  REQUIRE(derive_source_root(f.model, f.source, f.root));
  const JointVector<S> q0 = f.model.neutral_pose_rad;
  MotionFamilyConfig<S> config;
  std::array<MotionFrame<S>, 62> frames;
  for (const AmplitudeScales<S> s :
       {AmplitudeScales<S>{S(0.85), S(1.2), S(0.9)}, AmplitudeScales<S>{S(1.15), S(0.8), S(1.1)}}) {
    MotionVariantInfo<S> info;
    REQUIRE(build_motion_variant(f.model, f.source, f.root, s, 42, config, frames.data(), info));
    const double forward = 0.6 * double(s.hip) + 0.4 * double(s.knee);
    CHECK(info.id == 42);
    CHECK(double(info.stride_length_m) ==
          Approx(forward * double(f.root.stride_length_m)).epsilon(tol<S>(1e-12, 1e-6)));
    const S group[3] = {s.hip, s.knee, s.ankle};
    for (int i = 0; i < 62; ++i) {
      for (int j = 0; j < 6; ++j) {
        const double expected =
            double(group[int(joint_group(j))]) * double(f.source.frame(i)[j] - q0[j]);
        CHECK(double(frames[std::size_t(i)].joint_position_rad[j] - q0[j]) ==
              Approx(expected).margin(tol<S>(1e-12, 1e-6)));
      }
      CHECK(double(frames[std::size_t(i)].bodies[0].position_m.x()) ==
            Approx(forward * double(f.root.x_m[std::size_t(i)])).margin(tol<S>(1e-12, 1e-6)));
    }
  }
  SECTION("the 0.6/0.4 shares are configurable") {
    config.root_forward_hip_share = S(1);
    config.root_forward_knee_share = S(0);
    MotionVariantInfo<S> info;
    const AmplitudeScales<S> s{S(0.9), S(1.2), S(1)};
    REQUIRE(build_motion_variant(f.model, f.source, f.root, s, 1, config, frames.data(), info));
    CHECK(double(info.stride_length_m) ==
          Approx(0.9 * double(f.root.stride_length_m)).epsilon(tol<S>(1e-12, 1e-6)));
  }
}

// Measured worst cases over the 17 variants (double): weighted foot-height error 2.2 mm, stance
// foot in single support 2.8 mm, |dz| 18.5 mm. See docs/motion-family.md.
TEMPLATE_TEST_CASE("motion family: the source foot-height profile is kept", "[motion_family]",
                   float, double) {
  using S = TestType;
  const Family<S>& f = family<S>();
  const MotionFamilyConfig<S> config;
  constexpr double kProfileTolM = 0.003;    // softmin-weighted foot height vs source
  constexpr double kStanceTolM = 0.004;     // stance foot (weight >= 0.95) vs source
  constexpr double kCorrectionMaxM = 0.02;  // |dz| with the paper's scale ranges
  const auto measure = [&](const MotionFamilyConfig<S>& cfg, double& profile, double& stance,
                           double& correction, bool& bound) {
    profile = stance = correction = 0.0;
    bound = false;
    std::array<MotionFrame<S>, 62> frames;
    for (int v = 0; v < 17; ++v) {
      const VariantDesignEntry& e = kPaperVariantDesign[v];
      const AmplitudeScales<S> s{S(e.hip_scale), S(e.knee_scale), S(e.ankle_scale)};
      MotionVariantInfo<S> info;
      MotionVariantDiagnostics<S> diag;
      REQUIRE(build_motion_variant(f.model, f.source, f.root, s, e.id, cfg, frames.data(), info,
                                   &diag));
      bound = bound || diag.bound_active;
      for (int i = 0; i < 62; ++i) {
        const std::array<S, 2> hs = foot_sole_heights_m(
            f.model, detail::fk_pose(f.model, S(0), f.root.z_m[std::size_t(i)], f.source.frame(i)));
        const std::array<S, 2> hv = foot_sole_heights_m(f.model, frames[std::size_t(i)].bodies);
        const std::array<S, 2> w = stance_weights(hs, config.foot_softmin_temperature_m);
        profile =
            std::max(profile, std::fabs(double(w[0] * (hv[0] - hs[0]) + w[1] * (hv[1] - hs[1]))));
        for (int foot = 0; foot < 2; ++foot) {
          if (w[std::size_t(foot)] >= S(0.95)) {
            stance =
                std::max(stance, std::fabs(double(hv[std::size_t(foot)] - hs[std::size_t(foot)])));
          }
        }
        correction =
            std::max(correction, std::fabs(double(diag.height_correction_m[std::size_t(i)])));
      }
    }
  };
  double profile, stance, correction;
  bool bound;
  measure(config, profile, stance, correction, bound);
  INFO("profile " << profile << " stance " << stance << " correction " << correction);
  CHECK(profile < kProfileTolM);
  CHECK(stance < kStanceTolM);
  CHECK(correction < kCorrectionMaxM);
  CHECK(correction > 0.005);  // the correction does real work for the non-nominal variants
  CHECK_FALSE(bound);

  SECTION("without the correction the profile is not kept (the check can fail)") {
    MotionFamilyConfig<S> off = config;
    off.height_correction_bound_m = S(0);
    double p2, s2, c2;
    bool b2;
    measure(off, p2, s2, c2, b2);
    CHECK(c2 == 0.0);
    CHECK(p2 > 2 * kProfileTolM);
    CHECK(s2 > 2 * kStanceTolM);
  }
  SECTION("the bound clips far outside the paper's ranges") {
    MotionFamilyConfig<S> tight = config;
    tight.height_correction_bound_m = S(0.005);
    std::array<MotionFrame<S>, 62> frames;
    MotionVariantInfo<S> info;
    MotionVariantDiagnostics<S> diag;
    REQUIRE(build_motion_variant(f.model, f.source, f.root, {S(1.15), S(1.2), S(1.1)}, 8, tight,
                                 frames.data(), info, &diag));
    CHECK(diag.bound_active);
    for (int i = 0; i < 62; ++i) {
      CHECK(std::fabs(double(diag.height_correction_m[std::size_t(i)])) <= 0.005 + 1e-9);
    }
  }
  SECTION("the correction is smoothed: no larger frame-to-frame step than the raw one") {
    std::array<MotionFrame<S>, 62> frames;
    MotionVariantInfo<S> info;
    MotionVariantDiagnostics<S> diag;
    REQUIRE(build_motion_variant(f.model, f.source, f.root, {S(0.85), S(0.8), S(1.1)}, 2, config,
                                 frames.data(), info, &diag));
    double raw_step = 0, smooth_step = 0;
    for (int i = 0; i < 62; ++i) {
      const std::size_t k = std::size_t(i), kn = std::size_t((i + 1) % 62);
      raw_step = std::max(raw_step, std::fabs(double(diag.raw_height_correction_m[kn] -
                                                     diag.raw_height_correction_m[k])));
      smooth_step =
          std::max(smooth_step,
                   std::fabs(double(diag.height_correction_m[kn] - diag.height_correction_m[k])));
    }
    CHECK(smooth_step < raw_step);
  }
}

// Measured worst case of body linear velocity vs central differences of FK positions: 0.032 m/s
// (double; O(h^2) mismatch between differentiating q and differentiating positions).
TEMPLATE_TEST_CASE("motion family: velocities are periodic central differences", "[motion_family]",
                   float, double) {
  using S = TestType;
  const Family<S>& f = family<S>();
  const PaperMotionBank<S>& bank = *f.bank;
  const double fs = 60.0;
  const double exact = tol<S>(1e-9, 2e-4);
  double worst_linear = 0.0;
  for (int v = 0; v < 17; ++v) {
    for (int i = 0; i < 62; ++i) {
      const MotionFrame<S>& fr = bank.frame(v, i);
      const MotionFrame<S>& next = bank.frame(v, (i + 1) % 62);
      const MotionFrame<S>& prev = bank.frame(v, (i + 61) % 62);
      for (int j = 0; j < 6; ++j) {
        const double cd =
            (double(next.joint_position_rad[j]) - double(prev.joint_position_rad[j])) * fs / 2;
        CHECK(double(fr.joint_velocity_radps[j]) == Approx(cd).margin(exact));
      }
      for (int b = 0; b < 7; ++b) {
        const Vec3<double> cd =
            (unwrapped_position(bank, v, b, i + 1) - unwrapped_position(bank, v, b, i - 1)) *
            (fs / 2);
        const Vec3<double> vel =
            fr.bodies[std::size_t(b)].linear_velocity_mps.template cast<double>();
        if (b == 0) CHECK((vel - cd).norm() < tol<S>(1e-9, 1e-4));  // the root itself: exact
        worst_linear = std::max(worst_linear, (vel - cd).norm());
        // Planar pitch is linear in q, so angular velocity equals the pitch central difference.
        double dpsi = pitch_of(next.bodies[std::size_t(b)].orientation) -
                      pitch_of(prev.bodies[std::size_t(b)].orientation);
        dpsi = std::remainder(dpsi, 2.0 * 3.14159265358979323846);
        CHECK(double(fr.bodies[std::size_t(b)].angular_velocity_radps.y()) ==
              Approx(dpsi * fs / 2).margin(exact));
        CHECK(double(fr.bodies[std::size_t(b)].angular_velocity_radps.x()) == 0.0);
      }
    }
  }
  INFO("worst body linear velocity mismatch " << worst_linear << " m/s");
  CHECK(worst_linear < 0.04);
  CHECK(worst_linear > 1e-4);  // FK velocities are differential, not copied differences
}

TEMPLATE_TEST_CASE("motion family: building a variant does not allocate", "[motion_family]", float,
                   double) {
  using S = TestType;
  const Family<S>& f = family<S>();
  const MotionFamilyConfig<S> config;
  std::array<MotionFrame<S>, 62> frames;
  MotionVariantInfo<S> info;
  SourceRoot<S> root;
  Validation v1, v2;
  long allocations = 0;
  {
    phasesync_test::NoAllocationScope guard;
    v1 = derive_source_root(f.model, f.source, root);
    v2 = build_motion_variant(f.model, f.source, root, {S(1.1), S(0.9), S(1.05)}, 3, config,
                              frames.data(), info);
    allocations = guard.allocations();
  }
  CHECK(v1);
  CHECK(v2);
  CHECK(allocations == 0);
}

TEMPLATE_TEST_CASE("motion family: bad input is rejected", "[motion_family]", float, double) {
  using S = TestType;
  const Family<S>& f = family<S>();
  std::array<MotionFrame<S>, 62> frames;
  MotionVariantInfo<S> info;
  info.id = -5;
  const MotionFamilyConfig<S> config;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  CHECK(build_motion_variant(f.model, f.source, f.root, {nan, S(1), S(1)}, 1, config, frames.data(),
                             info)
            .result == Result::ErrorNonFinite);
  CHECK(build_motion_variant(f.model, f.source, f.root, {S(1), S(0), S(1)}, 1, config,
                             frames.data(), info)
            .result == Result::ErrorInvalidConfig);
  MotionFamilyConfig<S> bad = config;
  bad.foot_softmin_temperature_m = S(0);
  CHECK(build_motion_variant(f.model, f.source, f.root, {S(1), S(1), S(1)}, 1, bad, frames.data(),
                             info)
            .result == Result::ErrorInvalidConfig);
  bad = config;
  bad.frame_rate_hz = std::numeric_limits<S>::infinity();
  CHECK(bad.validate().result == Result::ErrorNonFinite);
  CHECK(info.id == -5);  // untouched on error
  SourceGait<S> broken = f.source;
  broken.joint_position_rad[3][2] = nan;
  SourceRoot<S> root;
  CHECK(derive_source_root(f.model, broken, root).result == Result::ErrorNonFinite);
}
