// Exoskeleton kinematic and inertial model (Section III, Fig. 1) and its exact forward kinematics.
//
// One struct, ExoskeletonModel, is the single source of truth for geometry, mass, joint limits and
// actuator figures: the motion family (Section V) retargets onto it, and the Bullet simulator in
// sim/ builds its multibody from it.
//
// Frames: world x forward, y left, z up; the model moves in the sagittal (x-z) plane. Every body
// orientation is a rotation by an angle psi about +y (positive psi pitches +x towards -z, i.e. the
// torso leans forward). Joint angles follow the clinical convention of the source data: positive
// hip = flexion, positive knee = flexion, positive ankle = dorsiflexion. A joint's axis is
// therefore sign * y with sign = -1 (hip), +1 (knee), -1 (ankle): psi_child = psi_parent + sign *
// q. Each body frame sits at its proximal joint (torso: midpoint between the hip joints); the
// centre of mass is an offset in that frame.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>

#include "phasesync/circular_phase.hpp"
#include "phasesync/paper_defaults.hpp"

namespace phasesync {

template <typename S>
using Vec3 = Eigen::Matrix<S, 3, 1>;
template <typename S>
using Quat = Eigen::Quaternion<S>;
template <typename S>
using JointVector = Eigen::Matrix<S, 6, 1>;

inline constexpr int kNumJoints = 6;
inline constexpr int kNumBodies = 7;
inline constexpr int kPadsPerFoot = 6;

// The paper's joint order (Section III).
enum class Joint : int { LeftHip = 0, RightHip, LeftKnee, RightKnee, LeftAnkle, RightAnkle };
// The seven tracked bodies.
enum class Body : int {
  Torso = 0,
  LeftThigh,
  RightThigh,
  LeftShank,
  RightShank,
  LeftFoot,
  RightFoot
};
enum class Side : int { Left = 0, Right = 1 };
enum class JointGroup : int { Hip = 0, Knee = 1, Ankle = 2 };

constexpr int index(Joint j) noexcept {
  return static_cast<int>(j);
}
constexpr int index(Body b) noexcept {
  return static_cast<int>(b);
}
constexpr JointGroup joint_group(int joint) noexcept {
  return static_cast<JointGroup>(joint / 2);
}
constexpr Side joint_side(int joint) noexcept {
  return static_cast<Side>(joint % 2);
}
constexpr int joint_index(JointGroup g, Side s) noexcept {
  return 2 * static_cast<int>(g) + static_cast<int>(s);
}
// Joint axis = sign * (+y); see the header comment.
constexpr int joint_axis_sign(int joint) noexcept {
  return joint_group(joint) == JointGroup::Knee ? 1 : -1;
}
// Body driven by a joint, and its parent (the torso is the root).
constexpr int joint_child_body(int joint) noexcept {
  return joint + 1;
}
constexpr int body_parent(int body) noexcept {
  return body <= 2 ? 0 : body - 2;
}
constexpr const char* joint_name(int joint) noexcept {
  constexpr const char* names[kNumJoints] = {"left_hip",   "right_hip",  "left_knee",
                                             "right_knee", "left_ankle", "right_ankle"};
  return (joint >= 0 && joint < kNumJoints) ? names[joint] : "invalid";
}
constexpr const char* body_name(int body) noexcept {
  constexpr const char* names[kNumBodies] = {
      "torso", "left_thigh", "right_thigh", "left_shank", "right_shank", "left_foot", "right_foot"};
  return (body >= 0 && body < kNumBodies) ? names[body] : "invalid";
}

// Inertial and collision description of one rigid segment (body frame at the proximal joint).
template <typename S>
struct SegmentParameters {
  S mass_kg = S(1);
  Vec3<S> com_m = Vec3<S>::Zero();                   // centre of mass in the body frame
  Vec3<S> principal_inertia_kgm2 = Vec3<S>::Ones();  // about the COM, body axes
  Vec3<S> box_size_m = Vec3<S>::Constant(S(0.1));    // collision/visual box, centred on the COM
};

// Torque-speed figures of one actuator module (Section VI-F).
template <typename S>
struct ActuatorParameters {
  S rated_torque_Nm;
  S stall_torque_Nm;
  S rated_speed_rpm;
  S no_load_speed_rpm;
};

template <typename S>
struct ExoskeletonModel {
  // Geometry. Figures are those of an adult lower-limb exoskeleton sized for a 1.75 m wearer
  // (thigh/shank ~0.245 H each); see docs/model.md for sources.
  S hip_half_width_m = S(0.10);  // lateral offset of each hip joint from the torso frame
  S thigh_length_m = S(0.42);    // hip to knee
  S shank_length_m = S(0.42);    // knee to ankle
  S ankle_height_m = S(0.08);    // ankle joint to sole (pad bottom)
  S heel_length_m = S(0.06);     // ankle to heel, along the foot
  S toe_length_m = S(0.18);      // ankle to toe, along the foot
  S foot_width_m = S(0.10);
  S pad_radius_m = S(0.012);  // sphere contact pads (Section VII-B: six per foot)

  // Segments in Body order. Masses of the device alone (no wearer): the paper's human is kinematic.
  std::array<SegmentParameters<S>, kNumBodies> segments{};

  // Upright neutral pose q0 about which amplitudes are scaled (Section V) and actions are mapped
  // (Eq. 7). Joint limits are the mechanical stops.
  JointVector<S> neutral_pose_rad = JointVector<S>::Zero();
  JointVector<S> joint_lower_rad;
  JointVector<S> joint_upper_rad;

  // Actuators by joint group (hip, knee, ankle).
  std::array<ActuatorParameters<S>, 3> actuators{};

  ExoskeletonModel() noexcept {
    const S d2r = kPi<S> / S(180);
    // hip: -30 deg extension .. 110 deg flexion; knee: -5 .. 115 deg; ankle: -30 .. 25 deg.
    for (int side = 0; side < 2; ++side) {
      joint_lower_rad[joint_index(JointGroup::Hip, Side(side))] = S(-30) * d2r;
      joint_upper_rad[joint_index(JointGroup::Hip, Side(side))] = S(110) * d2r;
      joint_lower_rad[joint_index(JointGroup::Knee, Side(side))] = S(-5) * d2r;
      joint_upper_rad[joint_index(JointGroup::Knee, Side(side))] = S(115) * d2r;
      joint_lower_rad[joint_index(JointGroup::Ankle, Side(side))] = S(-30) * d2r;
      joint_upper_rad[joint_index(JointGroup::Ankle, Side(side))] = S(25) * d2r;
    }
    set_segment(Body::Torso, S(9.0), Vec3<S>(S(-0.03), S(0), S(0.20)),
                Vec3<S>(S(0.18), S(0.34), S(0.40)));
    for (int side = 0; side < 2; ++side) {
      const int o = side;  // left bodies are 1, 3, 5; right bodies 2, 4, 6
      set_segment(static_cast<Body>(1 + o), S(2.6), Vec3<S>(S(0), S(0), -thigh_length_m * S(0.45)),
                  Vec3<S>(S(0.09), S(0.09), thigh_length_m));
      set_segment(static_cast<Body>(3 + o), S(1.9), Vec3<S>(S(0), S(0), -shank_length_m * S(0.42)),
                  Vec3<S>(S(0.08), S(0.08), shank_length_m));
      set_segment(static_cast<Body>(5 + o), S(0.9),
                  Vec3<S>(S(0.5) * (toe_length_m - heel_length_m), S(0), S(-0.5) * ankle_height_m),
                  Vec3<S>(toe_length_m + heel_length_m, foot_width_m, S(0.05)));
    }
    actuators[0] = {S(paper::kHipKneeRatedTorqueNm), S(paper::kHipKneeStallTorqueNm),
                    S(paper::kHipKneeRatedSpeedRpm), S(paper::kHipKneeNoLoadSpeedRpm)};
    actuators[1] = actuators[0];
    actuators[2] = {S(paper::kAnkleRatedTorqueNm), S(paper::kAnkleStallTorqueNm),
                    S(paper::kAnkleRatedSpeedRpm), S(paper::kAnkleNoLoadSpeedRpm)};
  }

  // Sets mass, COM and a solid-box inertia (I = m/12 (b^2 + c^2), ...) for one segment.
  void set_segment(Body b, S mass_kg, const Vec3<S>& com_m, const Vec3<S>& box_m) noexcept {
    SegmentParameters<S>& s = segments[static_cast<std::size_t>(index(b))];
    s.mass_kg = mass_kg;
    s.com_m = com_m;
    s.box_size_m = box_m;
    const S k = mass_kg / S(12);
    s.principal_inertia_kgm2 = Vec3<S>(k * (box_m.y() * box_m.y() + box_m.z() * box_m.z()),
                                       k * (box_m.x() * box_m.x() + box_m.z() * box_m.z()),
                                       k * (box_m.x() * box_m.x() + box_m.y() * box_m.y()));
  }

  S total_mass_kg() const noexcept {
    S m = S(0);
    for (const auto& s : segments) m += s.mass_kg;
    return m;
  }

  // Centre of a contact pad sphere in the foot frame: three rows (heel, mid, toe) by two columns.
  Vec3<S> pad_center_in_foot(int pad) const noexcept {
    const int row = pad / 2;
    const int col = pad % 2;
    const S x = row == 0 ? -heel_length_m + pad_radius_m
                         : (row == 1 ? S(0.5) * (toe_length_m - heel_length_m)
                                     : toe_length_m - pad_radius_m);
    const S y = (col == 0 ? S(1) : S(-1)) * (S(0.5) * foot_width_m - pad_radius_m);
    return Vec3<S>(x, y, -ankle_height_m + pad_radius_m);
  }

  // Mechanical joint origin of a child body in its parent's frame.
  Vec3<S> joint_origin_in_parent(int joint) const noexcept {
    switch (joint_group(joint)) {
      case JointGroup::Hip:
        return Vec3<S>(S(0), joint_side(joint) == Side::Left ? hip_half_width_m : -hip_half_width_m,
                       S(0));
      case JointGroup::Knee:
        return Vec3<S>(S(0), S(0), -thigh_length_m);
      case JointGroup::Ankle:
      default:
        return Vec3<S>(S(0), S(0), -shank_length_m);
    }
  }
};

// Planar root (torso) state: forward position x, height z, pitch psi about +y, and their rates.
template <typename S>
struct RootState {
  S x_m = S(0);
  S z_m = S(0);
  S pitch_rad = S(0);
  S x_velocity_mps = S(0);
  S z_velocity_mps = S(0);
  S pitch_velocity_radps = S(0);
};

// Maximal-coordinate state of one body frame.
template <typename S>
struct BodyState {
  Vec3<S> position_m = Vec3<S>::Zero();
  Quat<S> orientation = Quat<S>::Identity();
  Vec3<S> linear_velocity_mps = Vec3<S>::Zero();
  Vec3<S> angular_velocity_radps = Vec3<S>::Zero();
};

template <typename S>
using BodyStates = std::array<BodyState<S>, kNumBodies>;

// Rotation by psi about +y as a unit quaternion.
template <typename S>
Quat<S> pitch_quaternion(S psi_rad) noexcept {
  return Quat<S>(std::cos(S(0.5) * psi_rad), S(0), std::sin(S(0.5) * psi_rad), S(0));
}

// Absolute sagittal angle psi of every body for a root pitch and joint angles.
template <typename S>
std::array<S, kNumBodies> body_pitch_angles(S root_pitch_rad, const JointVector<S>& q) noexcept {
  std::array<S, kNumBodies> psi{};
  psi[0] = root_pitch_rad;
  for (int j = 0; j < kNumJoints; ++j) {
    const int child = joint_child_body(j);
    psi[static_cast<std::size_t>(child)] =
        psi[static_cast<std::size_t>(body_parent(child))] + S(joint_axis_sign(j)) * q[j];
  }
  return psi;
}

// Exact forward kinematics: poses and velocities of the seven body frames. Bodies are processed
// parent-first (torso, thighs, shanks, feet), so each child uses its parent's finished state.
template <typename S>
void forward_kinematics(const ExoskeletonModel<S>& model, const RootState<S>& root,
                        const JointVector<S>& q, const JointVector<S>& qd,
                        BodyStates<S>& out) noexcept {
  out[0].position_m = Vec3<S>(root.x_m, S(0), root.z_m);
  out[0].orientation = pitch_quaternion(root.pitch_rad);
  out[0].linear_velocity_mps = Vec3<S>(root.x_velocity_mps, S(0), root.z_velocity_mps);
  out[0].angular_velocity_radps = Vec3<S>(S(0), root.pitch_velocity_radps, S(0));
  for (int j = 0; j < kNumJoints; ++j) {
    const int child = joint_child_body(j);
    const BodyState<S>& parent = out[static_cast<std::size_t>(body_parent(child))];
    BodyState<S>& c = out[static_cast<std::size_t>(child)];
    const Vec3<S> r = parent.orientation * model.joint_origin_in_parent(j);
    const S sign = S(joint_axis_sign(j));
    c.position_m = parent.position_m + r;
    c.orientation = (parent.orientation * pitch_quaternion(sign * q[j])).normalized();
    c.linear_velocity_mps = parent.linear_velocity_mps + parent.angular_velocity_radps.cross(r);
    c.angular_velocity_radps = parent.angular_velocity_radps + Vec3<S>(S(0), sign * qd[j], S(0));
  }
}

// World position of a contact-pad centre given the foot's body state.
template <typename S>
Vec3<S> pad_center_world(const ExoskeletonModel<S>& model, const BodyState<S>& foot,
                         int pad) noexcept {
  return foot.position_m + foot.orientation * model.pad_center_in_foot(pad);
}

// Height of the lowest point of a foot (bottom of its lowest pad) above z = 0.
template <typename S>
S foot_sole_height_m(const ExoskeletonModel<S>& model, const BodyState<S>& foot) noexcept {
  S lowest = pad_center_world(model, foot, 0).z();
  for (int p = 1; p < kPadsPerFoot; ++p) {
    const S z = pad_center_world(model, foot, p).z();
    lowest = z < lowest ? z : lowest;
  }
  return lowest - model.pad_radius_m;
}

}  // namespace phasesync
