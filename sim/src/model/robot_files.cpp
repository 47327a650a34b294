// Names, the neutral keyframe's root and the number spelling shared by the URDF and MJCF writers
// (robot_files.hpp; docs/robot-files.md).
#include "phasesync_sim/model/robot_files.hpp"

#include <charconv>
#include <stdexcept>

#include "xml_text.hpp"

namespace phasesync_sim {

std::string robot_pad_geom_name(int foot_body, int pad) {
  if (foot_body != phasesync::index(phasesync::Body::LeftFoot) &&
      foot_body != phasesync::index(phasesync::Body::RightFoot))
    throw std::invalid_argument("robot_pad_geom_name: body " + std::to_string(foot_body) +
                                " is not a foot");
  if (pad < 0 || pad >= phasesync::kPadsPerFoot)
    throw std::invalid_argument("robot_pad_geom_name: pad " + std::to_string(pad) +
                                " is outside 0.." + std::to_string(phasesync::kPadsPerFoot - 1));
  return std::string(phasesync::body_name(foot_body)) + "_pad" + std::to_string(pad);
}

std::string robot_box_geom_name(int body) {
  if (body < 0 || body >= phasesync::kNumBodies)
    throw std::invalid_argument("robot_box_geom_name: body " + std::to_string(body) +
                                " is outside 0.." + std::to_string(phasesync::kNumBodies - 1));
  return std::string(phasesync::body_name(body)) + "_box";
}

RootState robot_neutral_root(const Model& model) noexcept {
  return place_on_ground(model, RootState{}, model.neutral_pose_rad);
}

namespace robot_xml {

std::string number(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  if (r.ec != std::errc()) throw std::runtime_error("robot files: cannot format a number");
  std::string s(buf, r.ptr);
  // Negative zero reads back as zero, but "-0" in a file looks like a sign error.
  return s == "-0" ? "0" : s;
}

std::string vec3(const Eigen::Vector3d& v) {
  return number(v.x()) + " " + number(v.y()) + " " + number(v.z());
}

std::string preamble() {
  return std::string("<?xml version=\"1.0\" encoding=\"utf-8\"?>\n") + kRobotFileMark +
         " from phasesync::ExoskeletonModel. Do not edit: regenerate it with\n"
         "     phasesync-model-export (docs/robot-files.md). Units: m, kg, s, rad, N, N m. -->\n";
}

}  // namespace robot_xml
}  // namespace phasesync_sim
