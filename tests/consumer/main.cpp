// A downstream program that uses phasesync the way a firmware project would: one include, then
// the phase math, forward kinematics and the per-step object (so that -fno-exceptions -fno-rtti
// instantiates the real-time path). It exits with 0 only when every result is right. The CTest
// jobs in tests/consumer.cmake build it against an installed package, through add_subdirectory,
// with -fno-exceptions -fno-rtti, and with the flags from pkg-config.
#include <cmath>
#include <cstdio>
#include <phasesync/phasesync.hpp>
// The loaders by their io/ paths and by the old paths, which forward there for one release
// (docs/architecture.md, "Moved headers"): both must keep building in a consumer.
#include <phasesync/imu_recording.hpp>
#include <phasesync/io/joint_angle_reconstructor.hpp>
#include <phasesync/io/source_gait.hpp>
#include <phasesync/joint_angle_reconstructor.hpp>
#include <phasesync/motion_bank_io.hpp>
#include <phasesync/motion_family_io.hpp>
#include <phasesync/nominal_gait.hpp>
#include <phasesync/realtime.hpp>
#include <phasesync/recurrent_actor.hpp>
#include <phasesync/safetensors.hpp>
#include <string>

namespace {

int g_failures = 0;

void check(bool ok, const char* what) {
  if (!ok) {
    std::printf("FAIL: %s\n", what);
    ++g_failures;
  }
}

bool near(double a, double b, double tol = 1e-12) {
  return std::fabs(a - b) <= tol;
}

template <typename S>
void check_phase_math() {
  using phasesync::circular_difference_cycles;
  using phasesync::wrap_signed_cycles;
  using phasesync::wrap_unit_cycles;
  check(wrap_signed_cycles(S(0.5)) == S(-0.5), "wrap_signed_cycles(0.5) == -0.5");
  check(wrap_unit_cycles(S(-0.25)) == S(0.75), "wrap_unit_cycles(-0.25) == 0.75");
  // The shortest way from 0.95 to 0.05 is +0.1 cycle forward across the boundary.
  check(near(double(circular_difference_cycles(S(0.05), S(0.95))), 0.1, 1e-6),
        "circular difference across the cycle boundary");

  phasesync::PhaseUnwrapper<S> unwrapper;
  S unwrapped = S(0);
  for (int i = 0; i <= 30; ++i) unwrapped = unwrapper.update(wrap_unit_cycles(S(0.1) * S(i)));
  check(near(double(unwrapped), 3.0, 1e-5), "unwrapper follows three whole cycles");

  phasesync::CircularErrorStats<S> stats;
  stats.add(S(0.02), S(0.98));  // +0.04 cycle
  stats.add(S(0.96), S(0.0));   // -0.04 cycle
  check(near(double(stats.mae_deg()), 14.4, 1e-4), "circular MAE in degrees");
}

template <typename S>
void check_forward_kinematics() {
  const phasesync::ExoskeletonModel<S> model;
  phasesync::RootState<S> root;
  root.z_m = S(1);
  const phasesync::JointVector<S> q = model.neutral_pose_rad;
  const phasesync::JointVector<S> qd = phasesync::JointVector<S>::Zero();
  phasesync::BodyStates<S> bodies;
  phasesync::forward_kinematics(model, root, q, qd, bodies);
  // Upright neutral pose: each ankle frame sits one thigh plus one shank below the torso frame.
  const auto& foot = bodies[static_cast<std::size_t>(phasesync::index(phasesync::Body::LeftFoot))];
  const double expected_z = 1.0 - double(model.thigh_length_m + model.shank_length_m);
  check(near(double(foot.position_m.z()), expected_z, 1e-6), "neutral-pose ankle height");
  check(near(double(foot.orientation.norm()), 1.0, 1e-6), "unit body quaternion");
}

// A one-variant bank with a sinusoidal joint pattern, built in static storage as firmware
// would; the synchronizer runs on it with a steady human clock and a robot that reaches each
// reference frame one control step late.
template <typename S>
void check_synchronizer_step() {
  constexpr int kFrames = phasesync::paper::kFramesPerCycle;
  static phasesync::MotionBank<S, 1, kFrames> bank;
  static phasesync::MotionFrame<S> frames[kFrames];
  const S two_pi = S(2) * phasesync::kPi<S>;
  const S rate = two_pi * S(phasesync::paper::kFrameRateHz) / S(kFrames);  // d(angle)/dt scale
  for (int i = 0; i < kFrames; ++i) {
    const S a = two_pi * S(i) / S(kFrames);
    for (int j = 0; j < phasesync::kNumJoints; ++j) {
      const S amplitude = S(0.3) + S(0.1) * S(j / 2);
      const S shift = (j % 2 == 0) ? S(0) : phasesync::kPi<S>;
      frames[i].joint_position_rad[j] = amplitude * std::sin(a + shift);
      frames[i].joint_velocity_radps[j] = amplitude * rate * std::cos(a + shift);
    }
  }
  check(bank.reset(kFrames) == phasesync::Result::Ok, "bank reset");
  check(bank.add_variant(phasesync::MotionVariantInfo<S>{}, frames) == phasesync::Result::Ok,
        "bank add_variant");

  phasesync::PhaseSynchronizer<S> sync;
  const phasesync::SynchronizerConfig<S> config{};
  check(sync.init(bank.view(), config) == phasesync::Result::Ok, "synchronizer init");

  phasesync::SynchronizerInput<S> in;
  phasesync::SynchronizerOutput<S> out;
  const int steps = 3 * kFrames;  // three cycles at cadence 1 (one frame per 60 Hz step)
  for (int t = 0; t < steps; ++t) {
    in.human_phase_cycles = S(t) / S(kFrames);
    const phasesync::Result r = sync.step(in, out);
    if (r != phasesync::Result::Ok) {
      std::printf("step %d returned %s\n", t, phasesync::to_string(r));
      check(false, "synchronizer step returns Ok");
      return;
    }
    in.joint_position_rad = out.current.joint_position_rad;  // reached at the next step
    in.joint_velocity_radps = out.current.joint_velocity_radps;
  }
  // The robot lags the reference by one control step, so e_r bar settles near -1 frame, and HCA
  // (Eq. 5) balances it with a human error of e_h = -k_r e_r bar / k_h, well inside the bound.
  const double e_r = double(out.filtered_robot_error_cycles);
  const double e_h = double(out.human_error_cycles);
  check(std::fabs(e_r + 1.0 / kFrames) < 0.25 / kFrames, "robot lag of one frame is estimated");
  check(std::fabs(e_h + double(config.rate.robot_gain / config.rate.human_gain) * e_r) < 1e-4,
        "HCA settles at e_h = -k_r e_r / k_h");
  check(std::fabs(double(out.delta)) <= double(config.rate.bound), "delta within its bound");

  in.dt_s = S(0);
  check(sync.step(in, out) == phasesync::Result::ErrorNonPositiveTimeStep, "dt <= 0 rejected");
}

// A loader through each path instantiates under the consumer's flags and refuses a missing file
// with a message naming it.
void check_loaders() {
  const std::string missing = "/nonexistent/phasesync-consumer-check";
  std::string error;
  phasesync::SourceGait<double> gait;
  check(!phasesync::load_nominal_gait_csv(missing + ".csv", gait, &error) &&
            error.find(missing) != std::string::npos,
        "load_nominal_gait_csv refuses a missing file");
  phasesync::JointAngleReconstructor<float> reconstructor;
  error.clear();
  check(!reconstructor.load(missing + ".safetensors", &error) && !reconstructor.is_loaded() &&
            error.find(missing) != std::string::npos,
        "JointAngleReconstructor::load refuses a missing file");
  phasesync::RecurrentActor<float> actor;
  error.clear();
  check(!actor.load(missing + ".safetensors", &error) && error.find(missing) != std::string::npos,
        "RecurrentActor::load refuses a missing file");
}

}  // namespace

int main() {
  check_phase_math<float>();
  check_phase_math<double>();
  check_forward_kinematics<float>();
  check_forward_kinematics<double>();
  check_synchronizer_step<float>();
  check_synchronizer_step<double>();
  check_loaders();
  check(phasesync::is_error(phasesync::Result::ErrorNonFinite), "negative codes are errors");
  check(!phasesync::is_error(phasesync::Result::HumanPhaseUnavailable),
        "positive codes are not errors");
  if (g_failures != 0) return 1;
  std::printf("phasesync consumer: all checks passed\n");
  return 0;
}
