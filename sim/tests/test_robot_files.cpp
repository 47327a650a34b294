// The exported robot files (docs/robot-files.md): names, determinism and the exporter's file
// protection without an engine; with MuJoCo (PHASESYNC_WITH_MUJOCO), the round trip of both files
// through mj_loadXML: masses, inertias and the FK of random poses equal the library's to 1e-9, the
// actuator order and axes, the pads, the neutral keyframe standing on the ground.
#include <unistd.h>

#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "phasesync_sim/common/random.hpp"
#include "phasesync_sim/model/robot_file_output.hpp"
#include "phasesync_sim/model/robot_files.hpp"

#if PHASESYNC_WITH_MUJOCO
#include <mujoco/mujoco.h>

#include <memory>
#include <vector>
#endif

using namespace phasesync_sim;

namespace {

const Model kModel;
constexpr double kTol = 1e-9;

std::string read_text(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::filesystem::path fresh_dir(const std::string& name) {
  const auto p = std::filesystem::temp_directory_path() /
                 ("phasesync_robot_files_" + std::to_string(getpid()) + "_" + name);
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

}  // namespace

TEST_CASE("robot files: the export is deterministic and follows the options", "[robot_files]") {
  CHECK(export_mjcf(kModel) == export_mjcf(kModel));
  CHECK(export_urdf(kModel) == export_urdf(kModel));
  RobotFileOptions o;
  o.ground.friction = 0.7;
  o.gains.kp_Nm_per_rad = {123.0, 45.0, 6.5};
  const std::string mjcf = export_mjcf(kModel, o);
  CHECK(mjcf.find("friction=\"0.7 0.005 0.0001\"") != std::string::npos);
  CHECK(mjcf.find("data=\"123 123 45 45 6.5 6.5\"") != std::string::npos);
  CHECK(export_urdf(kModel, o).find("PD kp 45 N m/rad") != std::string::npos);
  // The generator mark is the second line of both files: how the exporter knows its own files.
  for (const std::string& text : {export_mjcf(kModel), export_urdf(kModel)}) {
    const std::size_t second = text.find('\n') + 1;
    CHECK(text.compare(second, std::strlen(kRobotFileMark), kRobotFileMark) == 0);
  }
}

TEST_CASE("robot files: geom names, and bad bodies and pads refused", "[robot_files]") {
  CHECK(robot_pad_geom_name(phasesync::index(phasesync::Body::LeftFoot), 0) == "left_foot_pad0");
  CHECK(robot_pad_geom_name(phasesync::index(phasesync::Body::RightFoot), 5) == "right_foot_pad5");
  CHECK(robot_box_geom_name(0) == "torso_box");
  CHECK_THROWS_AS(robot_pad_geom_name(phasesync::index(phasesync::Body::LeftShank), 0),
                  std::invalid_argument);
  CHECK_THROWS_AS(robot_pad_geom_name(phasesync::index(phasesync::Body::LeftFoot), 6),
                  std::invalid_argument);
  CHECK_THROWS_AS(robot_box_geom_name(7), std::invalid_argument);
}

TEST_CASE("robot files: an earlier export is replaced only with overwrite, others never",
          "[robot_files]") {
  const auto dir = fresh_dir("output");
  const std::string path = (dir / "sub" / "exo.xml").string();
  const std::string text = export_mjcf(kModel);
  write_robot_file(path, text, false);  // creates the missing folder
  CHECK(read_text(path) == text);
  CHECK(is_exported_robot_file(path));
  CHECK_THROWS_WITH(write_robot_file(path, text, false),
                    Catch::Contains("holds an earlier export; pass --overwrite"));
  const std::string other = export_mjcf(kModel, RobotFileOptions{PdGains{}, GroundConfig{0.5}});
  write_robot_file(path, other, true);
  CHECK(read_text(path) == other);

  const std::string foreign = (dir / "mine.xml").string();
  std::ofstream(foreign) << "<mujoco model=\"a user's own\"/>\n";
  CHECK_FALSE(is_exported_robot_file(foreign));
  CHECK_THROWS_WITH(write_robot_file(foreign, text, true),
                    Catch::Contains("never replaced, even with --overwrite"));
  CHECK(read_text(foreign) == "<mujoco model=\"a user's own\"/>\n");
  // Nothing but the files themselves: no temporary left behind.
  std::size_t entries = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::recursive_directory_iterator(dir))
    ++entries;
  CHECK(entries == 3);  // sub/, sub/exo.xml, mine.xml
  std::filesystem::remove_all(dir);
}

#if PHASESYNC_WITH_MUJOCO

namespace {

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using MjModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using MjDataPtr = std::unique_ptr<mjData, DataDeleter>;

// mj_loadXML from memory (a virtual file system holding one file); `file` ends in .xml or .urdf,
// and MuJoCo picks the parser from the root element.
MjModelPtr load(const std::string& text, const char* file) {
  auto vfs = std::make_unique<mjVFS>();  // about 2 MB: not on the stack
  mj_defaultVFS(vfs.get());
  REQUIRE(mj_makeEmptyFileVFS(vfs.get(), file, static_cast<int>(text.size())) == 0);
  const int i = mj_findFileVFS(vfs.get(), file);
  REQUIRE(i >= 0);
  std::memcpy(vfs->filedata[i], text.data(), text.size());
  char error[1000] = "";
  MjModelPtr m(mj_loadXML(file, vfs.get(), error, sizeof(error)));
  mj_deleteVFS(vfs.get());
  INFO(file << ": " << error);
  REQUIRE(m != nullptr);
  CHECK(std::string(error).empty());
  return m;
}

MjModelPtr load_mjcf() {
  return load(export_mjcf(kModel), "phasesync_exo.xml");
}
MjModelPtr load_urdf() {
  return load(export_urdf(kModel), "phasesync_exo.urdf");
}

int id_of(const mjModel* m, mjtObj type, const std::string& name) {
  const int id = mj_name2id(m, type, name.c_str());
  INFO(name);
  REQUIRE(id >= 0);
  return id;
}

Eigen::Vector3d vec(const mjtNum* p) {
  return Eigen::Vector3d(p[0], p[1], p[2]);
}
// MuJoCo stores quaternions w, x, y, z.
Eigen::Matrix3d rotation_wxyz(const mjtNum* q) {
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
}
Eigen::Matrix3d rotation_rowmajor(const mjtNum* r) {
  Eigen::Matrix3d out;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) out(i, k) = r[3 * i + k];
  return out;
}

void set_joint(const mjModel* m, mjData* d, const std::string& joint, double value) {
  d->qpos[m->jnt_qposadr[id_of(m, mjOBJ_JOINT, joint)]] = value;
}

// Both files, each tagged for the test's messages.
struct LoadedFile {
  const char* format;
  MjModelPtr model;
};
std::array<LoadedFile, 2> both_files() {
  return {LoadedFile{"MJCF", load_mjcf()}, LoadedFile{"URDF", load_urdf()}};
}

}  // namespace

TEST_CASE("robot files: MuJoCo loads the MJCF with the simulator's step, gravity and tree",
          "[robot_files][mujoco]") {
  const MjModelPtr m = load_mjcf();
  CHECK(m->opt.timestep == kPhysicsDt);
  CHECK(vec(m->opt.gravity) == Eigen::Vector3d(0, 0, -kGravityMps2));
  CHECK(m->nbody == 1 + phasesync::kNumBodies);
  CHECK(m->njnt == 3 + phasesync::kNumJoints);
  CHECK(m->nq == 3 + phasesync::kNumJoints);
  CHECK(m->nu == phasesync::kNumJoints);
  for (int b = 0; b < phasesync::kNumBodies; ++b) {
    const int id = id_of(m.get(), mjOBJ_BODY, phasesync::body_name(b));
    const int parent =
        b == 0 ? 0 : id_of(m.get(), mjOBJ_BODY, phasesync::body_name(phasesync::body_parent(b)));
    CHECK(m->body_parentid[id] == parent);
  }
  // The root: slides along +x and +z, hinge about +y, on the torso, unlimited.
  const std::array<int, 3> types{mjJNT_SLIDE, mjJNT_SLIDE, mjJNT_HINGE};
  const std::array<Eigen::Vector3d, 3> axes{Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ(),
                                            Eigen::Vector3d::UnitY()};
  for (int k = 0; k < 3; ++k) {
    const int j = id_of(m.get(), mjOBJ_JOINT, kRobotRootJointNames[static_cast<std::size_t>(k)]);
    CHECK(m->jnt_type[j] == types[static_cast<std::size_t>(k)]);
    CHECK(vec(m->jnt_axis + 3 * j) == axes[static_cast<std::size_t>(k)]);
    CHECK(m->jnt_bodyid[j] == id_of(m.get(), mjOBJ_BODY, phasesync::body_name(0)));
    CHECK(m->jnt_limited[j] == 0);
  }
}

TEST_CASE("robot files: masses, COMs and inertias equal the model's in both files",
          "[robot_files][mujoco]") {
  for (const auto& f : both_files()) {
    INFO(f.format);
    const mjModel* m = f.model.get();
    double device_mass = 0.0;
    for (int b = 0; b < phasesync::kNumBodies; ++b) {
      INFO(phasesync::body_name(b));
      const auto& seg = kModel.segments[static_cast<std::size_t>(b)];
      const int id = id_of(m, mjOBJ_BODY, phasesync::body_name(b));
      CHECK(std::abs(m->body_mass[id] - seg.mass_kg) <= kTol);
      CHECK((vec(m->body_ipos + 3 * id) - seg.com_m).norm() <= kTol);
      // MuJoCo keeps principal moments and their frame (it may reorder the axes): compare the
      // tensors in the body frame.
      const Eigen::Matrix3d r = rotation_wxyz(m->body_iquat + 4 * id);
      const Eigen::Matrix3d inertia =
          r * vec(m->body_inertia + 3 * id).asDiagonal() * r.transpose();
      const Eigen::Matrix3d expected = seg.principal_inertia_kgm2.asDiagonal();
      CHECK((inertia - expected).cwiseAbs().maxCoeff() <= kTol);
      device_mass += m->body_mass[id];
    }
    CHECK(std::abs(device_mass - kModel.total_mass_kg()) <= kTol);
    // Everything else is the URDF's two virtual root links (the MJCF has none).
    double other = 0.0;
    for (int id = 0; id < m->nbody; ++id) other += m->body_mass[id];
    other -= device_mass;
    const double virtual_mass = std::string(f.format) == "URDF" ? 2 * kVirtualRootLinkMassKg : 0.0;
    CHECK(std::abs(other - virtual_mass) <= kTol);
  }
}

TEST_CASE("robot files: MuJoCo's FK of random poses equals the library's exact FK",
          "[robot_files][mujoco]") {
  for (const auto& f : both_files()) {
    INFO(f.format);
    const mjModel* m = f.model.get();
    const MjDataPtr d(mj_makeData(m));
    Rng rng(28);
    double worst_position = 0.0, worst_rotation = 0.0;
    for (int trial = 0; trial < 200; ++trial) {
      RootState root;
      root.x_m = rng.uniform(-3.0, 3.0);
      root.z_m = rng.uniform(0.3, 1.3);
      root.pitch_rad = rng.uniform(-1.5, 1.5);
      JointVector q;
      for (int j = 0; j < phasesync::kNumJoints; ++j)
        q[j] = rng.uniform(kModel.joint_lower_rad[j], kModel.joint_upper_rad[j]);
      BodyStates bodies;
      phasesync::forward_kinematics(kModel, root, q, JointVector::Zero().eval(), bodies);

      mju_zero(d->qpos, m->nq);
      set_joint(m, d.get(), kRobotRootJointNames[0], root.x_m);
      set_joint(m, d.get(), kRobotRootJointNames[1], root.z_m);
      set_joint(m, d.get(), kRobotRootJointNames[2], root.pitch_rad);
      for (int j = 0; j < phasesync::kNumJoints; ++j)
        set_joint(m, d.get(), phasesync::joint_name(j), q[j]);
      mj_kinematics(m, d.get());
      for (int b = 0; b < phasesync::kNumBodies; ++b) {
        const int id = id_of(m, mjOBJ_BODY, phasesync::body_name(b));
        const auto& expected = bodies[static_cast<std::size_t>(b)];
        worst_position = std::max(
            worst_position, (vec(d->xpos + 3 * id) - expected.position_m).cwiseAbs().maxCoeff());
        worst_rotation = std::max(worst_rotation, (rotation_rowmajor(d->xmat + 9 * id) -
                                                   expected.orientation.toRotationMatrix())
                                                      .cwiseAbs()
                                                      .maxCoeff());
      }
    }
    CHECK(worst_position <= kTol);
    CHECK(worst_rotation <= kTol);
  }
}

TEST_CASE("robot files: actuator i drives phasesync joint i about joint_axis_sign * y",
          "[robot_files][mujoco]") {
  for (const auto& f : both_files()) {
    INFO(f.format);
    const mjModel* m = f.model.get();
    for (int j = 0; j < phasesync::kNumJoints; ++j) {
      INFO(phasesync::joint_name(j));
      const int id = id_of(m, mjOBJ_JOINT, phasesync::joint_name(j));
      CHECK(m->jnt_type[id] == mjJNT_HINGE);
      CHECK(vec(m->jnt_axis + 3 * id) == Eigen::Vector3d(0, phasesync::joint_axis_sign(j), 0));
      CHECK(m->jnt_bodyid[id] ==
            id_of(m, mjOBJ_BODY, phasesync::body_name(phasesync::joint_child_body(j))));
      CHECK(m->jnt_limited[id] == 1);
      CHECK(std::abs(m->jnt_range[2 * id] - kModel.joint_lower_rad[j]) <= kTol);
      CHECK(std::abs(m->jnt_range[2 * id + 1] - kModel.joint_upper_rad[j]) <= kTol);
    }
  }
  const MjModelPtr m = load_mjcf();
  const MjDataPtr d(mj_makeData(m.get()));
  for (int i = 0; i < phasesync::kNumJoints; ++i) {
    INFO("actuator " << i);
    const double peak =
        kModel.actuators[static_cast<std::size_t>(phasesync::joint_group(i))].stall_torque_Nm;
    CHECK(std::string(mj_id2name(m.get(), mjOBJ_ACTUATOR, i)) == phasesync::joint_name(i));
    CHECK(m->actuator_trntype[i] == mjTRN_JOINT);
    CHECK(m->actuator_gaintype[i] == mjGAIN_FIXED);
    CHECK(m->actuator_biastype[i] == mjBIAS_NONE);
    CHECK(m->actuator_gear[6 * i] == 1.0);
    CHECK(m->actuator_ctrllimited[i] == 1);
    CHECK(m->actuator_ctrlrange[2 * i] == -peak);
    CHECK(m->actuator_ctrlrange[2 * i + 1] == peak);
    // A unit control on actuator i is a unit generalized force on joint i's dof and on no other.
    mj_resetData(m.get(), d.get());
    d->ctrl[i] = 1.0;
    mj_forward(m.get(), d.get());
    const int dof = m->jnt_dofadr[id_of(m.get(), mjOBJ_JOINT, phasesync::joint_name(i))];
    for (int k = 0; k < m->nv; ++k) CHECK(d->qfrc_actuator[k] == (k == dof ? 1.0 : 0.0));
  }
}

TEST_CASE("robot files: six sphere pads per foot at pad_center_in_foot", "[robot_files][mujoco]") {
  for (const auto& f : both_files()) {
    INFO(f.format);
    const mjModel* m = f.model.get();
    const bool named = std::string(f.format) == "MJCF";  // MuJoCo drops URDF collision names
    for (const auto foot : {phasesync::Body::LeftFoot, phasesync::Body::RightFoot}) {
      const int body = id_of(m, mjOBJ_BODY, phasesync::body_name(phasesync::index(foot)));
      std::vector<int> pads;
      for (int g = 0; g < m->ngeom; ++g)
        if (m->geom_bodyid[g] == body) pads.push_back(g);
      REQUIRE(pads.size() == std::size_t(phasesync::kPadsPerFoot));
      for (int p = 0; p < phasesync::kPadsPerFoot; ++p) {
        INFO("pad " << p);
        const int g = named ? id_of(m, mjOBJ_GEOM, robot_pad_geom_name(phasesync::index(foot), p))
                            : pads[static_cast<std::size_t>(p)];
        CHECK(m->geom_bodyid[g] == body);
        CHECK(m->geom_type[g] == mjGEOM_SPHERE);
        CHECK(std::abs(m->geom_size[3 * g] - kModel.pad_radius_m) <= kTol);
        CHECK((vec(m->geom_pos + 3 * g) - kModel.pad_center_in_foot(p)).norm() <= kTol);
      }
    }
  }
}

TEST_CASE("robot files: the robot collides with the ground only, at the ground's friction",
          "[robot_files][mujoco]") {
  const MjModelPtr m = load_mjcf();
  const int ground = id_of(m.get(), mjOBJ_GEOM, kRobotGroundGeomName);
  CHECK(m->geom_type[ground] == mjGEOM_PLANE);
  CHECK(m->geom_bodyid[ground] == 0);
  const auto collide = [&](int a, int b) {
    return (m->geom_contype[a] & m->geom_conaffinity[b]) != 0 ||
           (m->geom_contype[b] & m->geom_conaffinity[a]) != 0;
  };
  int robot_geoms = 0;
  for (int a = 0; a < m->ngeom; ++a) {
    if (a == ground) continue;
    ++robot_geoms;
    CHECK(collide(a, ground));
    CHECK(m->geom_friction[3 * a] == GroundConfig{}.friction);
    for (int b = 0; b < m->ngeom; ++b)
      if (b != ground) CHECK_FALSE(collide(a, b));
  }
  // Torso, two thighs and two shanks carry a box, the feet their pads.
  CHECK(robot_geoms == 5 + 2 * phasesync::kPadsPerFoot);
  CHECK(m->geom_friction[3 * ground] == GroundConfig{}.friction);
}

TEST_CASE("robot files: the neutral keyframe stands on the pads, none inside the ground",
          "[robot_files][mujoco]") {
  // The default neutral pose is all zeros; a pose with six different angles also shows that the
  // keyframe's qpos (MuJoCo's tree order) holds each joint's own angle.
  Model bent;
  bent.neutral_pose_rad << 0.10, 0.20, 0.30, 0.40, -0.05, -0.15;
  for (const Model& model : {kModel, bent}) {
    const MjModelPtr m = load(export_mjcf(model), "phasesync_exo.xml");
    const MjDataPtr d(mj_makeData(m.get()));
    mj_resetDataKeyframe(m.get(), d.get(), id_of(m.get(), mjOBJ_KEY, kRobotNeutralKeyName));
    const RootState root = robot_neutral_root(model);
    const auto qpos = [&](const std::string& joint) {
      return d->qpos[m->jnt_qposadr[id_of(m.get(), mjOBJ_JOINT, joint)]];
    };
    CHECK(qpos(kRobotRootJointNames[0]) == root.x_m);
    CHECK(qpos(kRobotRootJointNames[1]) == root.z_m);
    CHECK(qpos(kRobotRootJointNames[2]) == root.pitch_rad);
    for (int j = 0; j < phasesync::kNumJoints; ++j)
      CHECK(qpos(phasesync::joint_name(j)) == model.neutral_pose_rad[j]);
    mj_forward(m.get(), d.get());
    double lowest = 1e9;
    for (const auto foot : {phasesync::Body::LeftFoot, phasesync::Body::RightFoot})
      for (int p = 0; p < phasesync::kPadsPerFoot; ++p) {
        const int g = id_of(m.get(), mjOBJ_GEOM, robot_pad_geom_name(phasesync::index(foot), p));
        const double bottom = d->geom_xpos[3 * g + 2] - m->geom_size[3 * g];
        CHECK(bottom >= -kTol);  // nothing starts inside the ground
        lowest = std::min(lowest, bottom);
      }
    CHECK(std::abs(lowest) <= kTol);  // and the lowest pads touch it: standing, not dropped
    for (int c = 0; c < d->ncon; ++c) CHECK(d->contact[c].dist >= -kTol);
  }
}

#endif  // PHASESYNC_WITH_MUJOCO
