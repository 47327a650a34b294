// Actuator functions: Eq. 7 mapping, PD law and the torque-speed envelope (docs/actuation.md).
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "phasesync_sim/physics/actuator.hpp"

using namespace phasesync_sim;

namespace {
const phasesync::ExoskeletonModel<double> kModel;
const ActuatorParameters& hip() {
  return kModel.actuators[0];
}
const ActuatorParameters& ankle() {
  return kModel.actuators[2];
}
constexpr double kRpm = 2.0 * kPi / 60.0;
}  // namespace

TEST_CASE("envelope passes through the paper's figures (motoring quadrant)", "[actuator]") {
  // Hip/knee: 36 N m stall, 10 N m at 50 r/min, 0 at 60 r/min.
  CHECK(motoring_torque_limit(hip(), 0.0) == Approx(36.0));
  CHECK(motoring_torque_limit(hip(), 50.0 * kRpm) == Approx(10.0));
  CHECK(motoring_torque_limit(hip(), 60.0 * kRpm) == Approx(0.0).margin(1e-12));
  CHECK(motoring_torque_limit(hip(), 25.0 * kRpm) == Approx(23.0));  // linear stall -> rated
  CHECK(motoring_torque_limit(hip(), 55.0 * kRpm) == Approx(5.0));   // linear rated -> no-load
  CHECK(motoring_torque_limit(hip(), 80.0 * kRpm) == 0.0);           // beyond no-load
  // Ankle: 12 N m stall, 3.5 N m at 250 r/min, 0 at 270 r/min.
  CHECK(motoring_torque_limit(ankle(), 0.0) == Approx(12.0));
  CHECK(motoring_torque_limit(ankle(), 250.0 * kRpm) == Approx(3.5));
  CHECK(motoring_torque_limit(ankle(), 260.0 * kRpm) == Approx(1.75));
  CHECK(motoring_torque_limit(ankle(), 270.0 * kRpm) == Approx(0.0).margin(1e-12));
  // Symmetric in the sign of the speed and monotone non-increasing in |omega|.
  double previous = 1e9;
  for (double w = 0.0; w < 8.0; w += 0.01) {
    const double l = motoring_torque_limit(hip(), w);
    CHECK(l == motoring_torque_limit(hip(), -w));
    CHECK(l <= previous);
    previous = l;
  }
}

TEST_CASE("clip: motoring follows the curve, braking allows stall torque", "[actuator]") {
  const double w = 55.0 * kRpm;                          // between rated and no-load speed
  CHECK(clip_torque(hip(), 30.0, w) == Approx(5.0));     // motoring, positive
  CHECK(clip_torque(hip(), -30.0, -w) == Approx(-5.0));  // motoring, negative
  CHECK(clip_torque(hip(), -30.0, w) == Approx(-30.0));  // braking: below stall, unclipped
  CHECK(clip_torque(hip(), -50.0, w) == Approx(-36.0));  // braking: clipped at stall
  CHECK(clip_torque(hip(), 50.0, -w) == Approx(36.0));
  // Beyond no-load speed: no motoring torque at all, full braking torque.
  CHECK(clip_torque(hip(), 5.0, 100.0 * kRpm) == 0.0);
  CHECK(clip_torque(hip(), -40.0, 100.0 * kRpm) == Approx(-36.0));
  // At rest both signs get the stall torque; torques inside the envelope pass unchanged.
  CHECK(clip_torque(hip(), 40.0, 0.0) == Approx(36.0));
  CHECK(clip_torque(hip(), -40.0, 0.0) == Approx(-36.0));
  CHECK(clip_torque(ankle(), 2.0, 100.0 * kRpm) == 2.0);
  // Capability (derating) scales the torque axis.
  CHECK(clip_torque(hip(), 40.0, 0.0, 0.5) == Approx(18.0));
  CHECK(clip_torque(hip(), 30.0, w, 0.5) == Approx(2.5));
  CHECK(clip_torque(hip(), 30.0, w, -1.0) == 0.0);
  CHECK(torque_limit(hip(), -1.0, 1.0) == Approx(36.0));
}

TEST_CASE("joint-wise clipping uses each joint group's module", "[actuator]") {
  const JointVector cmd = JointVector::Constant(100.0);
  const JointVector tau = clip_joint_torques(kModel, cmd, JointVector::Zero(), JointVector::Ones());
  for (int j = 0; j < 4; ++j) CHECK(tau[j] == Approx(36.0));
  CHECK(tau[4] == Approx(12.0));
  CHECK(tau[5] == Approx(12.0));
  JointVector cap = JointVector::Ones();
  cap[5] = 0.25;
  CHECK(clip_joint_torques(kModel, cmd, JointVector::Zero(), cap)[5] == Approx(3.0));
}

TEST_CASE("PD law", "[actuator]") {
  PdGains g;
  JointVector q_des = JointVector::Constant(0.1), q = JointVector::Zero(),
              qd = JointVector::Constant(1.0);
  const JointVector tau = pd_torques(g, q_des, q, qd);
  for (int j = 0; j < 6; ++j) CHECK(tau[j] == Approx(g.kp(j) * 0.1 - g.kd(j) * 1.0));
  CHECK(g.kp(0) == g.kp_Nm_per_rad[0]);
  CHECK(g.kd(5) == g.kd_Nms_per_rad[2]);
}

TEST_CASE("Eq. 7: q_des = clip(q0 + 0.5 clip(a, -bound, bound), q_min, q_max)", "[actuator]") {
  JointVector a;
  a << 0.5, -0.5, 3.0, -3.0, 1.0, std::numeric_limits<double>::quiet_NaN();
  // The default bound (4) lets the knee target reach 86 deg; the joint limits bind instead.
  const JointVector q = action_to_joint_targets(kModel, a);
  CHECK(q[0] == Approx(kModel.neutral_pose_rad[0] + 0.25));
  CHECK(q[1] == Approx(kModel.neutral_pose_rad[1] - 0.25));
  CHECK(q[2] == Approx(kModel.neutral_pose_rad[2] + 1.5));
  CHECK(q[3] == Approx(kModel.joint_lower_rad[3]));  // -1.5 rad is past the -5 deg stop
  CHECK(q[4] == Approx(kModel.joint_upper_rad[4]));  // 0.5 rad is past the 25 deg stop
  CHECK(q[5] == kModel.neutral_pose_rad[5]);         // NaN action -> q0
  // q0 + 0.5 * 4 reaches every joint limit from the upright pose.
  for (int j = 0; j < 6; ++j) {
    INFO(j);
    CHECK(kModel.neutral_pose_rad[j] + 0.5 * kActionClip >= kModel.joint_upper_rad[j] - 0.01);
    CHECK(kModel.neutral_pose_rad[j] - 0.5 * kActionClip <= kModel.joint_lower_rad[j]);
  }
  // The legacy bound of 1 caps every target at q0 +- 0.5 rad.
  const JointVector q1 = action_to_joint_targets(kModel, a, 0.5, kLegacyActionClip);
  CHECK(q1[2] == Approx(kModel.neutral_pose_rad[2] + 0.5));
  CHECK(q1[3] == Approx(kModel.joint_lower_rad[3]));
  const JointVector back = joint_targets_to_action(kModel, q);
  CHECK(back[0] == Approx(0.5));
  CHECK(back[2] == Approx(3.0));
  CHECK(joint_targets_to_action(kModel, q, 0.5, kLegacyActionClip)[2] == Approx(1.0));
  const JointVector c = clip_action(a, 2.0);
  CHECK(c[2] == 2.0);
  CHECK(c[3] == -2.0);
  CHECK(c[5] == 0.0);
}
