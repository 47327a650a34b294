// An analytic motion bank for unit tests that must not depend on the motion family: two
// harmonics per joint, root moving forward at constant speed, bodies from exact FK. Values and
// velocities are known in closed form, so tests can check the frame query and the estimator
// against the truth rather than against another part of the library.
#pragma once

#include <cmath>
#include <memory>

#include "phasesync/exoskeleton_model.hpp"
#include "phasesync/motion_bank.hpp"

namespace phasesync_test {

template <typename S>
struct SyntheticGait {
  static constexpr int kFrames = 62;
  double stride_m = 1.1;
  double amplitude_scale = 1.0;

  // Joint angle and its phase derivative (rad per cycle) at a phase (cycles) for joint j.
  void joint(int j, double phase, double& q, double& dq_dphase) const {
    const double two_pi = 2.0 * 3.14159265358979323846;
    const double a1[6] = {0.35, 0.35, 0.45, 0.45, 0.15, 0.15};
    const double a2[6] = {0.05, 0.05, 0.25, 0.25, 0.08, 0.08};
    const double c[6] = {0.10, 0.10, 0.45, 0.45, 0.0, 0.0};
    const double side_shift = (j % 2 == 0) ? 0.5 : 0.0;  // left half a cycle behind
    const double th = two_pi * (phase + side_shift);
    q = amplitude_scale * (a1[j] * std::sin(th) + a2[j] * std::sin(2.0 * th + 0.7)) + c[j];
    dq_dphase =
        amplitude_scale * two_pi * (a1[j] * std::cos(th) + 2.0 * a2[j] * std::cos(2.0 * th + 0.7));
  }

  // Exact reference state at a phase for cadence scale 1 (velocities per second).
  void state(double phase, double frame_rate_hz, phasesync::MotionFrame<S>& f) const {
    const double cycle_hz = frame_rate_hz / kFrames;
    phasesync::JointVector<S> q, qd;
    for (int j = 0; j < 6; ++j) {
      double v, d;
      joint(j, phase, v, d);
      q[j] = S(v);
      qd[j] = S(d * cycle_hz);
    }
    phasesync::RootState<S> root;
    root.x_m = S(stride_m * phase);
    root.z_m = S(0.9);
    root.x_velocity_mps = S(stride_m * cycle_hz);
    phasesync::ExoskeletonModel<S> model;
    f.joint_position_rad = q;
    f.joint_velocity_radps = qd;
    phasesync::forward_kinematics(model, root, q, qd, f.bodies);
    f.torso_orientation = f.bodies[0].orientation;
  }
};

template <typename S>
using TestBank = phasesync::MotionBank<S, 3, 62>;

// Variant 0: nominal, variant 1: amplitudes x1.2, variant 2: x0.8.
template <typename S>
std::unique_ptr<TestBank<S>> make_synthetic_bank(double frame_rate_hz = 60.0) {
  auto bank = std::make_unique<TestBank<S>>();
  bank->reset(62, S(frame_rate_hz));
  const double scales[3] = {1.0, 1.2, 0.8};
  for (int v = 0; v < 3; ++v) {
    SyntheticGait<S> g;
    g.amplitude_scale = scales[v];
    std::array<phasesync::MotionFrame<S>, 62> frames{};
    for (int i = 0; i < 62; ++i) g.state(i / 62.0, frame_rate_hz, frames[std::size_t(i)]);
    phasesync::MotionVariantInfo<S> info;
    info.id = v;
    info.scales = {S(scales[v]), S(scales[v]), S(scales[v])};
    info.stride_length_m = S(g.stride_m);
    bank->add_variant(info, frames.data());
  }
  return bank;
}

}  // namespace phasesync_test
