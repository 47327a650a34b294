#include <catch2/catch.hpp>
#include <cmath>

#include "phasesync/exoskeleton_model.hpp"
#include "support/property.hpp"

using namespace phasesync;
using phasesync_test::property_cases;
using phasesync_test::seeded_rng;
using phasesync_test::uniform;

TEMPLATE_TEST_CASE("model parameters are consistent", "[exoskeleton_model]", float, double) {
  using S = TestType;
  ExoskeletonModel<S> m;
  S sum = 0;
  for (const auto& s : m.segments) {
    REQUIRE(s.mass_kg > S(0));
    REQUIRE((s.principal_inertia_kgm2.array() > S(0)).all());
    // Triangle inequality of principal moments: a physical rigid body.
    const auto& I = s.principal_inertia_kgm2;
    REQUIRE(I.x() + I.y() >= I.z());
    REQUIRE(I.y() + I.z() >= I.x());
    REQUIRE(I.x() + I.z() >= I.y());
    sum += s.mass_kg;
  }
  CHECK(m.total_mass_kg() == Approx(sum));
  CHECK(m.total_mass_kg() == Approx(9.0 + 2 * (2.6 + 1.9 + 0.9)));
  CHECK((m.joint_lower_rad.array() < m.neutral_pose_rad.array()).all());
  CHECK((m.joint_upper_rad.array() > m.neutral_pose_rad.array()).all());
  CHECK(m.actuators[0].stall_torque_Nm == S(36));
  CHECK(m.actuators[2].no_load_speed_rpm == S(270));
  CHECK(joint_index(JointGroup::Knee, Side::Right) == index(Joint::RightKnee));
  CHECK(joint_child_body(index(Joint::LeftAnkle)) == index(Body::LeftFoot));
  CHECK(body_parent(index(Body::RightFoot)) == index(Body::RightShank));
  CHECK(body_parent(index(Body::LeftThigh)) == index(Body::Torso));
}

TEST_CASE("upright neutral pose: legs straight down, feet flat at the sole height",
          "[exoskeleton_model]") {
  ExoskeletonModel<double> m;
  RootState<double> root;
  root.z_m = m.thigh_length_m + m.shank_length_m + m.ankle_height_m;
  BodyStates<double> b;
  const JointVector<double> zero = JointVector<double>::Zero();
  forward_kinematics(m, root, m.neutral_pose_rad, zero, b);
  CHECK(b[index(Body::LeftFoot)].position_m.z() == Approx(m.ankle_height_m));
  CHECK(b[index(Body::LeftFoot)].position_m.y() == Approx(m.hip_half_width_m));
  CHECK(b[index(Body::RightShank)].position_m.y() == Approx(-m.hip_half_width_m));
  CHECK(foot_sole_height_m(m, b[index(Body::RightFoot)]) == Approx(0.0).margin(1e-12));
}

TEST_CASE("joint signs follow the clinical convention", "[exoskeleton_model]") {
  ExoskeletonModel<double> m;
  RootState<double> root;
  BodyStates<double> b;
  JointVector<double> q = JointVector<double>::Zero();
  q[index(Joint::LeftHip)] = 0.3;     // flexion: knee moves forward
  q[index(Joint::RightKnee)] = 0.5;   // flexion: ankle moves backward of the knee
  q[index(Joint::RightAnkle)] = 0.2;  // dorsiflexion: toes up
  const JointVector<double> zero = JointVector<double>::Zero();
  forward_kinematics(m, root, q, zero, b);
  CHECK(b[index(Body::LeftShank)].position_m.x() > 0.1);
  CHECK(b[index(Body::RightFoot)].position_m.x() < b[index(Body::RightShank)].position_m.x());
  const Vec3<double> toe =
      b[index(Body::RightFoot)].orientation * Vec3<double>(1, 0, 0);  // foot forward axis
  const Vec3<double> shank_down = b[index(Body::RightShank)].orientation * Vec3<double>(0, 0, -1);
  // Dorsiflexion closes the angle between the shank (pointing up) and the foot's forward axis.
  CHECK(std::acos(toe.dot(-shank_down)) == Approx(M_PI / 2 - 0.2).margin(1e-9));
}

TEMPLATE_TEST_CASE("FK velocities equal the time derivative of FK poses", "[exoskeleton_model]",
                   float, double) {
  using S = TestType;
  ExoskeletonModel<double> m;
  auto rng = seeded_rng(61);
  const long n = property_cases() / 100;
  for (long k = 0; k < n; ++k) {
    RootState<double> r;
    r.x_m = uniform<double>(rng, -2, 2);
    r.z_m = uniform<double>(rng, 0.5, 1.0);
    r.pitch_rad = uniform<double>(rng, -0.5, 0.5);
    r.x_velocity_mps = uniform<double>(rng, -2, 2);
    r.z_velocity_mps = uniform<double>(rng, -1, 1);
    r.pitch_velocity_radps = uniform<double>(rng, -2, 2);
    JointVector<double> q, qd;
    for (int j = 0; j < 6; ++j) {
      q[j] = uniform<double>(rng, m.joint_lower_rad[j], m.joint_upper_rad[j]);
      qd[j] = uniform<double>(rng, -5, 5);
    }
    CAPTURE(k, r.x_m, r.z_m, r.pitch_rad, r.x_velocity_mps, r.z_velocity_mps,
            r.pitch_velocity_radps, q.transpose(), qd.transpose());
    const double h = 1e-6;
    RootState<double> rp = r, rm = r;
    rp.x_m += h * r.x_velocity_mps;
    rp.z_m += h * r.z_velocity_mps;
    rp.pitch_rad += h * r.pitch_velocity_radps;
    rm.x_m -= h * r.x_velocity_mps;
    rm.z_m -= h * r.z_velocity_mps;
    rm.pitch_rad -= h * r.pitch_velocity_radps;
    BodyStates<double> b, bp, bm;
    forward_kinematics(m, r, q, qd, b);
    forward_kinematics(m, rp, JointVector<double>(q + h * qd), qd, bp);
    forward_kinematics(m, rm, JointVector<double>(q - h * qd), qd, bm);
    for (int i = 0; i < kNumBodies; ++i) {
      const auto& s = b[std::size_t(i)];
      REQUIRE(std::fabs(s.orientation.norm() - 1.0) < 1e-12);
      const Vec3<double> v_fd =
          (bp[std::size_t(i)].position_m - bm[std::size_t(i)].position_m) / (2 * h);
      REQUIRE((v_fd - s.linear_velocity_mps).norm() < 1e-6);
      // Angular velocity from the quaternion derivative: w = 2 dq/dt q^-1 (vector part).
      Quat<double> dq;
      dq.coeffs() =
          (bp[std::size_t(i)].orientation.coeffs() - bm[std::size_t(i)].orientation.coeffs()) /
          (2 * h);
      const Quat<double> w = dq * s.orientation.conjugate();
      REQUIRE((2.0 * w.vec() - s.angular_velocity_radps).norm() < 1e-6);
    }
    // The float instantiation agrees with double.
    ExoskeletonModel<S> mf;
    RootState<S> rf;
    rf.x_m = S(r.x_m);
    rf.z_m = S(r.z_m);
    rf.pitch_rad = S(r.pitch_rad);
    BodyStates<S> bf;
    forward_kinematics(mf, rf, q.cast<S>().eval(), qd.cast<S>().eval(), bf);
    for (int i = 0; i < kNumBodies; ++i) {
      REQUIRE((bf[std::size_t(i)].position_m.template cast<double>() - b[std::size_t(i)].position_m)
                  .norm() < 1e-5);
    }
  }
}
