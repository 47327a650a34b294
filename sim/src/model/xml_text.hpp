// Private to sim/src/model/: the number and vector spelling the two robot-file writers share.
#pragma once

#include <Eigen/Core>
#include <string>

namespace phasesync_sim {
namespace robot_xml {

// The shortest decimal that reads back as the same double (std::to_chars), so a file parsed with
// strtod reproduces the model exactly (the 1e-9 parity of docs/robot-files.md is then rounding of
// the engine's own arithmetic, never of the text) and the text is the same on every platform.
std::string number(double v);
// "x y z" with number() for each.
std::string vec3(const Eigen::Vector3d& v);
// The XML declaration and the generator comment (kRobotFileMark first) both files start with. XML
// comments cannot hold "--", so no option is spelled out in them.
std::string preamble();

}  // namespace robot_xml
}  // namespace phasesync_sim
