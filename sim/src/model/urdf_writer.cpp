// export_urdf: ExoskeletonModel as URDF (robot_files.hpp; docs/robot-files.md).
//
// URDF's planar joint is read by MuJoCo as slides along x and -z and a hinge (root_TX, root_TY,
// root_RZ), not RootState's (x, z, pitch), so the root is a chain, as in Bullet (exo_sim.hpp): the
// fixed link "base" (the world) -> prismatic root_x -> virtual link -> prismatic root_z -> virtual
// link -> continuous root_pitch -> torso. The virtual links carry Bullet's 1e-4 kg: MuJoCo refuses
// a massless moving body. URDF has no place for PD
// gains, the torque-speed curve or contact friction: <limit effort velocity> holds the stall
// torque and the no-load speed, and comments hold the rest.
#include <sstream>

#include "phasesync_sim/model/robot_files.hpp"
#include "xml_text.hpp"

namespace phasesync_sim {

using robot_xml::number;
using robot_xml::vec3;

namespace {

// The prismatic root joints need a <limit> in URDF; the walk never reaches +-1000 m.
constexpr double kRootTravelLimitM = 1000.0;

std::string origin(const Eigen::Vector3d& xyz) {
  return "<origin xyz=\"" + vec3(xyz) + "\" rpy=\"0 0 0\"/>";
}

void write_link(std::ostringstream& out, const Model& m, int body) {
  const auto& seg = m.segments[static_cast<std::size_t>(body)];
  const Eigen::Vector3d& i = seg.principal_inertia_kgm2;
  out << "  <link name=\"" << phasesync::body_name(body) << "\">\n";
  out << "    <inertial>\n      " << origin(seg.com_m) << "\n      <mass value=\""
      << number(seg.mass_kg) << "\"/>\n      <inertia ixx=\"" << number(i.x())
      << "\" ixy=\"0\" ixz=\"0\" iyy=\"" << number(i.y()) << "\" iyz=\"0\" izz=\"" << number(i.z())
      << "\"/>\n    </inertial>\n";
  const bool foot = body == phasesync::index(phasesync::Body::LeftFoot) ||
                    body == phasesync::index(phasesync::Body::RightFoot);
  if (foot) {
    for (int p = 0; p < phasesync::kPadsPerFoot; ++p)
      out << "    <collision name=\"" << robot_pad_geom_name(body, p) << "\">\n      "
          << origin(m.pad_center_in_foot(p)) << "\n      <geometry><sphere radius=\""
          << number(m.pad_radius_m) << "\"/></geometry>\n    </collision>\n";
  } else {
    out << "    <collision name=\"" << robot_box_geom_name(body) << "\">\n      "
        << origin(seg.com_m) << "\n      <geometry><box size=\"" << vec3(seg.box_size_m)
        << "\"/></geometry>\n    </collision>\n";
  }
  out << "  </link>\n";
}

void write_virtual_link(std::ostringstream& out, const char* name) {
  const std::string inertia = number(kVirtualRootLinkInertiaKgm2);
  out << "  <link name=\"" << name << "\">\n    <inertial>\n      "
      << origin(Eigen::Vector3d::Zero()) << "\n      <mass value=\""
      << number(kVirtualRootLinkMassKg) << "\"/>\n      <inertia ixx=\"" << inertia
      << "\" ixy=\"0\" ixz=\"0\" iyy=\"" << inertia << "\" iyz=\"0\" izz=\"" << inertia
      << "\"/>\n    </inertial>\n  </link>\n";
}

void write_root_joint(std::ostringstream& out, const char* name, const char* type,
                      const char* parent, const char* child, const char* axis) {
  out << "  <joint name=\"" << name << "\" type=\"" << type << "\">\n    <parent link=\"" << parent
      << "\"/>\n    <child link=\"" << child << "\"/>\n    " << origin(Eigen::Vector3d::Zero())
      << "\n    <axis xyz=\"" << axis << "\"/>\n";
  if (std::string(type) == "prismatic")
    out << "    <limit lower=\"" << number(-kRootTravelLimitM) << "\" upper=\""
        << number(kRootTravelLimitM) << "\" effort=\"0\" velocity=\"0\"/>\n";
  out << "    <dynamics damping=\"0\" friction=\"0\"/>\n  </joint>\n";
}

}  // namespace

std::string export_urdf(const Model& m, const RobotFileOptions& o) {
  std::ostringstream out;
  out << robot_xml::preamble();
  out << "<robot name=\"" << kRobotFileModelName << "\">\n";
  out << "  <!-- Sagittal model: the root is planar, (root_x, root_z, root_pitch) = RootState's\n"
         "       (x, z, pitch) of the torso frame at the hip midpoint. Every link frame is at its\n"
         "       proximal joint, parallel to the world at q = 0 (all rpy are 0). Joints and\n"
         "       transmissions are in phasesync joint order. Not expressible in URDF: the joint\n"
         "       PD and the torque-speed envelope (comments at each joint; the simulator computes\n"
         "       them, physics/actuator.hpp), the physics step of "
      << number(o.timestep_s) << " s, gravity " << number(kGravityMps2)
      << " m/s2\n       along -z, the ground plane z = 0 and its Coulomb friction "
      << number(o.ground.friction) << " (restitution " << number(o.ground.restitution)
      << "); the MJCF has them. -->\n";
  out << "  <link name=\"" << kRobotUrdfBaseLinkName << "\"/>\n";
  write_virtual_link(out, kRobotUrdfVirtualLinkNames[0]);
  write_virtual_link(out, kRobotUrdfVirtualLinkNames[1]);
  for (int b = 0; b < phasesync::kNumBodies; ++b) write_link(out, m, b);
  write_root_joint(out, kRobotRootJointNames[0], "prismatic", kRobotUrdfBaseLinkName,
                   kRobotUrdfVirtualLinkNames[0], "1 0 0");
  write_root_joint(out, kRobotRootJointNames[1], "prismatic", kRobotUrdfVirtualLinkNames[0],
                   kRobotUrdfVirtualLinkNames[1], "0 0 1");
  write_root_joint(out, kRobotRootJointNames[2], "continuous", kRobotUrdfVirtualLinkNames[1],
                   phasesync::body_name(0), "0 1 0");
  for (int j = 0; j < phasesync::kNumJoints; ++j) {
    const int child = phasesync::joint_child_body(j);
    const auto& act = m.actuators[static_cast<std::size_t>(phasesync::joint_group(j))];
    out << "  <joint name=\"" << phasesync::joint_name(j) << "\" type=\"revolute\">\n";
    out << "    <!-- actuator " << j << ": PD kp " << number(o.gains.kp(j)) << " N m/rad, kd "
        << number(o.gains.kd(j)) << " N m s/rad about q0 " << number(m.neutral_pose_rad[j])
        << " rad; rated " << number(act.rated_torque_Nm) << " N m at "
        << number(rpm_to_radps(act.rated_speed_rpm)) << " rad/s, stall "
        << number(act.stall_torque_Nm) << " N m, no-load "
        << number(rpm_to_radps(act.no_load_speed_rpm)) << " rad/s -->\n";
    out << "    <parent link=\"" << phasesync::body_name(phasesync::body_parent(child))
        << "\"/>\n    <child link=\"" << phasesync::body_name(child) << "\"/>\n    "
        << origin(m.joint_origin_in_parent(j)) << "\n    <axis xyz=\"0 "
        << phasesync::joint_axis_sign(j) << " 0\"/>\n";
    out << "    <limit lower=\"" << number(m.joint_lower_rad[j]) << "\" upper=\""
        << number(m.joint_upper_rad[j]) << "\" effort=\"" << number(act.stall_torque_Nm)
        << "\" velocity=\"" << number(rpm_to_radps(act.no_load_speed_rpm)) << "\"/>\n";
    out << "    <dynamics damping=\"0\" friction=\"0\"/>\n  </joint>\n";
  }
  for (int j = 0; j < phasesync::kNumJoints; ++j) {
    const std::string name = phasesync::joint_name(j);
    out << "  <transmission name=\"" << name << "_transmission\">\n"
        << "    <type>transmission_interface/SimpleTransmission</type>\n"
        << "    <joint name=\"" << name
        << "\"><hardwareInterface>hardware_interface/"
           "EffortJointInterface</hardwareInterface></joint>\n"
        << "    <actuator name=\"" << name
        << "\"><mechanicalReduction>1</mechanicalReduction>"
           "</actuator>\n  </transmission>\n";
  }
  out << "</robot>\n";
  return out.str();
}

}  // namespace phasesync_sim
