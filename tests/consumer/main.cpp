// A downstream program that uses phasesync the way a firmware project would: one include, a few
// calls, and exit code 0 only when every result is right. The CTest jobs in tests/consumer.cmake
// build it against an installed package, through add_subdirectory, with -fno-exceptions -fno-rtti,
// and with the flags from pkg-config, so each integration promise of the package is exercised.
#include <cmath>
#include <cstdio>
#include <phasesync/phasesync.hpp>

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

}  // namespace

int main() {
  check_phase_math<float>();
  check_phase_math<double>();
  check_forward_kinematics<float>();
  check_forward_kinematics<double>();
  check(phasesync::is_error(phasesync::Result::ErrorNonFinite), "negative codes are errors");
  check(!phasesync::is_error(phasesync::Result::HumanPhaseUnavailable),
        "positive codes are not errors");
  if (g_failures != 0) return 1;
  std::printf("phasesync consumer: all checks passed\n");
  return 0;
}
