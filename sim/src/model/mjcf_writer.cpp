// export_mjcf: ExoskeletonModel as MuJoCo's MJCF (robot_files.hpp; docs/robot-files.md).
//
// The tree is the library's: the torso body carries the planar root (slide x, slide z, hinge y)
// and each child body sits at its joint origin, so MuJoCo's body frames (xpos, xmat) are the
// library's FK frames. Actuators are torque motors with gear 1: the PD law and the torque-speed
// envelope stay in C++ (physics/actuator.hpp), shared with Bullet, and the MJCF records the gains
// and the envelope's figures in <custom> so the file still says what drives it.
#include <sstream>
#include <vector>

#include "phasesync_sim/model/robot_files.hpp"
#include "xml_text.hpp"

namespace phasesync_sim {

using robot_xml::number;
using robot_xml::vec3;

namespace {

bool is_foot(int body) {
  return body == phasesync::index(phasesync::Body::LeftFoot) ||
         body == phasesync::index(phasesync::Body::RightFoot);
}

// Robot geoms touch only the ground: contype 1 / conaffinity 0 here, contype 0 / conaffinity 1 on
// the ground, so (contype_a & conaffinity_b) is non-zero for robot-ground pairs alone. MuJoCo takes
// the larger friction of a pair, so robot and ground carry the same coefficient.
std::string contact_attributes(const RobotFileOptions& o, bool robot) {
  return std::string(robot ? " contype=\"1\" conaffinity=\"0\""
                           : " contype=\"0\" conaffinity=\"1\"") +
         " condim=\"3\" friction=\"" + number(o.ground.friction) + " 0.005 0.0001\"";
}

// Writes a body's inertial, geoms and children; appends each joint written to `tree_order`, the
// order of MuJoCo's qpos.
void write_body(std::ostringstream& out, const Model& m, const RobotFileOptions& o, int body,
                const std::string& indent, std::vector<int>& tree_order) {
  const auto& seg = m.segments[static_cast<std::size_t>(body)];
  const std::string in = indent + "  ";
  out << in << "<inertial pos=\"" << vec3(seg.com_m) << "\" mass=\"" << number(seg.mass_kg)
      << "\" fullinertia=\"" << vec3(seg.principal_inertia_kgm2) << " 0 0 0\"/>\n";
  if (is_foot(body)) {
    for (int p = 0; p < phasesync::kPadsPerFoot; ++p)
      out << in << "<geom name=\"" << robot_pad_geom_name(body, p) << "\" type=\"sphere\" size=\""
          << number(m.pad_radius_m) << "\" pos=\"" << vec3(m.pad_center_in_foot(p)) << "\""
          << contact_attributes(o, true) << "/>\n";
  } else {
    out << in << "<geom name=\"" << robot_box_geom_name(body) << "\" type=\"box\" size=\""
        << vec3(0.5 * seg.box_size_m) << "\" pos=\"" << vec3(seg.com_m) << "\""
        << contact_attributes(o, true) << "/>\n";
  }
  // Children in joint order: a body's child is driven by the joint whose parent body it is.
  for (int j = 0; j < phasesync::kNumJoints; ++j) {
    const int child = phasesync::joint_child_body(j);
    if (phasesync::body_parent(child) != body) continue;
    tree_order.push_back(j);
    out << in << "<body name=\"" << phasesync::body_name(child) << "\" pos=\""
        << vec3(m.joint_origin_in_parent(j)) << "\">\n";
    out << in << "  <joint name=\"" << phasesync::joint_name(j) << "\" type=\"hinge\" axis=\"0 "
        << phasesync::joint_axis_sign(j) << " 0\" limited=\"true\" range=\""
        << number(m.joint_lower_rad[j]) << " " << number(m.joint_upper_rad[j])
        << "\" damping=\"0\" armature=\"0\"/>\n";
    write_body(out, m, o, child, in, tree_order);
    out << in << "</body>\n";
  }
}

// One value per joint, in phasesync joint order.
template <typename F>
std::string per_joint(F value) {
  std::string s;
  for (int j = 0; j < phasesync::kNumJoints; ++j) s += (j ? " " : "") + number(value(j));
  return s;
}

const ActuatorParameters& actuator_of(const Model& m, int joint) {
  return m.actuators[static_cast<std::size_t>(phasesync::joint_group(joint))];
}

void write_custom(std::ostringstream& out, const Model& m, const RobotFileOptions& o) {
  const auto numeric = [&out](const char* name, const std::string& data) {
    out << "    <numeric name=\"" << name << "\" data=\"" << data << "\"/>\n";
  };
  out << "  <!-- What MJCF has no element for, in phasesync joint order (actuator i = joint i): "
         "the\n"
         "       joint PD tau = kp (q_des - q) - kd qd and the torque-speed envelope (motoring "
         "limit\n"
         "       through (0, stall), (rated speed, rated torque), (no-load speed, 0); braking "
         "limit\n"
         "       stall) that the simulator computes before writing ctrl (physics/actuator.hpp). "
         "-->\n";
  out << "  <custom>\n";
  numeric("phasesync_kp_Nm_per_rad", per_joint([&](int j) { return o.gains.kp(j); }));
  numeric("phasesync_kd_Nms_per_rad", per_joint([&](int j) { return o.gains.kd(j); }));
  numeric("phasesync_rated_torque_Nm",
          per_joint([&](int j) { return actuator_of(m, j).rated_torque_Nm; }));
  numeric("phasesync_stall_torque_Nm",
          per_joint([&](int j) { return actuator_of(m, j).stall_torque_Nm; }));
  numeric("phasesync_rated_speed_radps",
          per_joint([&](int j) { return rpm_to_radps(actuator_of(m, j).rated_speed_rpm); }));
  numeric("phasesync_no_load_speed_radps",
          per_joint([&](int j) { return rpm_to_radps(actuator_of(m, j).no_load_speed_rpm); }));
  numeric("phasesync_neutral_pose_rad", per_joint([&](int j) { return m.neutral_pose_rad[j]; }));
  numeric("phasesync_ground_restitution", number(o.ground.restitution));
  numeric("phasesync_substeps_per_control_step", number(kSubsteps));
  out << "  </custom>\n";
}

}  // namespace

std::string export_mjcf(const Model& m, const RobotFileOptions& o) {
  std::ostringstream out;
  out << robot_xml::preamble();
  out << "<mujoco model=\"" << kRobotFileModelName << "\">\n";
  // Radians, and inertias from <inertial> alone (the boxes and pads carry no mass).
  out << "  <compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n";
  out << "  <option timestep=\"" << number(o.timestep_s) << "\" gravity=\"0 0 "
      << number(-kGravityMps2) << "\"/>\n";
  write_custom(out, m, o);
  out << "  <worldbody>\n";
  out << "    <geom name=\"" << kRobotGroundGeomName << "\" type=\"plane\" size=\"0 0 1\""
      << contact_attributes(o, false) << "/>\n";
  // No pos, quat or euler on any body: every frame is parallel to the world at q = 0.
  out << "    <body name=\"" << phasesync::body_name(0) << "\">\n";
  out << "      <joint name=\"" << kRobotRootJointNames[0]
      << "\" type=\"slide\" axis=\"1 0 0\" limited=\"false\" damping=\"0\" armature=\"0\"/>\n";
  out << "      <joint name=\"" << kRobotRootJointNames[1]
      << "\" type=\"slide\" axis=\"0 0 1\" limited=\"false\" damping=\"0\" armature=\"0\"/>\n";
  out << "      <joint name=\"" << kRobotRootJointNames[2]
      << "\" type=\"hinge\" axis=\"0 1 0\" limited=\"false\" damping=\"0\" armature=\"0\"/>\n";
  std::vector<int> tree_order;
  write_body(out, m, o, 0, "    ", tree_order);
  out << "    </body>\n";
  out << "  </worldbody>\n";
  out << "  <actuator>\n";
  for (int j = 0; j < phasesync::kNumJoints; ++j) {
    const double peak = actuator_of(m, j).stall_torque_Nm;
    out << "    <motor name=\"" << phasesync::joint_name(j) << "\" joint=\""
        << phasesync::joint_name(j) << "\" gear=\"1\" ctrllimited=\"true\" ctrlrange=\""
        << number(-peak) << " " << number(peak) << "\"/>\n";
  }
  out << "  </actuator>\n";
  // qpos is in MuJoCo's tree order (root_x, root_z, root_pitch, then depth first: left hip, knee,
  // ankle, right hip, knee, ankle), not phasesync joint order; code addresses it by joint name.
  const RootState root = robot_neutral_root(m);
  out << "  <keyframe>\n    <key name=\"" << kRobotNeutralKeyName << "\" qpos=\""
      << number(root.x_m) << " " << number(root.z_m) << " " << number(root.pitch_rad);
  for (const int j : tree_order) out << " " << number(m.neutral_pose_rad[j]);
  out << "\"/>\n  </keyframe>\n";
  out << "</mujoco>\n";
  return out.str();
}

}  // namespace phasesync_sim
