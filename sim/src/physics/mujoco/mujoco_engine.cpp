// The MuJoCo engine: load the exported MJCF from memory, map names to MuJoCo's ids, re-apply the
// episode's randomization to the model fields, step, and read the state back. See
// mujoco_engine.hpp and docs/engines.md.
#include "mujoco_engine.hpp"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>

#include "phasesync_sim/model/robot_files.hpp"

namespace phasesync_sim {
namespace exo_detail {

std::unique_ptr<PhysicsEngine> make_mujoco_engine(const SimConfig& config) {
  return std::make_unique<MujocoEngine>(config);
}

namespace {

constexpr const char* kMjcfFileName = "phasesync_exo.xml";
constexpr int kMaxDofs = 32;  // 3 root + 6 joints; the scratch of effective_joint_inertia()

int id_of(const mjModel* m, mjtObj type, const std::string& name) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) throw std::runtime_error("MuJoCo model: no element named " + name);
  return id;
}

// MuJoCo 2.2.2 parses XML only from a file name; its virtual file system lets that file be the
// exported text in memory.
mjModel* load_mjcf_from_memory(const std::string& xml) {
  auto vfs = std::make_unique<mjVFS>();  // about 2 MB of file-name slots: on the heap
  mj_defaultVFS(vfs.get());
  if (mj_makeEmptyFileVFS(vfs.get(), kMjcfFileName, static_cast<int>(xml.size())) != 0)
    throw std::runtime_error("MuJoCo: cannot make the in-memory MJCF file");
  const int index = mj_findFileVFS(vfs.get(), kMjcfFileName);
  std::memcpy(vfs->filedata[index], xml.data(), xml.size());
  std::array<char, 1000> error{};
  mjModel* m = mj_loadXML(kMjcfFileName, vfs.get(), error.data(), static_cast<int>(error.size()));
  mj_deleteVFS(vfs.get());
  if (!m)
    throw std::runtime_error(std::string("MuJoCo cannot load the exported MJCF: ") + error.data());
  return m;
}

}  // namespace

MujocoEngine::MujocoEngine(const SimConfig& config) {
  RobotFileOptions options;
  options.gains = config.gains;
  options.ground = config.ground;
  model_ = load_mjcf_from_memory(export_mjcf(config.model, options));
  data_ = mj_makeData(model_);
  if (!data_) {
    mj_deleteModel(model_);
    throw std::runtime_error("MuJoCo: mj_makeData failed");
  }
  try {
    if (model_->ngeom > static_cast<int>(geom_body_.size()) || model_->nv > kMaxDofs)
      throw std::runtime_error("MuJoCo model: more geoms or dofs than the engine maps");
    for (int i = 0; i < 3; ++i) {
      const int jnt = id_of(model_, mjOBJ_JOINT, kRobotRootJointNames[static_cast<std::size_t>(i)]);
      root_qpos_[static_cast<std::size_t>(i)] = model_->jnt_qposadr[jnt];
      root_dof_[static_cast<std::size_t>(i)] = model_->jnt_dofadr[jnt];
    }
    for (int j = 0; j < kNumJoints; ++j) {
      const auto js = static_cast<std::size_t>(j);
      const int jnt = id_of(model_, mjOBJ_JOINT, phasesync::joint_name(j));
      joint_qpos_[js] = model_->jnt_qposadr[jnt];
      joint_dof_[js] = model_->jnt_dofadr[jnt];
      actuator_[js] = id_of(model_, mjOBJ_ACTUATOR, phasesync::joint_name(j));
    }
    geom_body_.fill(-1);
    geom_is_pad_.fill(false);
    for (int b = 0; b < kNumBodies; ++b) {
      const int id = id_of(model_, mjOBJ_BODY, phasesync::body_name(b));
      body_id_[static_cast<std::size_t>(b)] = id;
      for (int g = 0; g < model_->ngeom; ++g)
        if (model_->geom_bodyid[g] == id) geom_body_[static_cast<std::size_t>(g)] = b;
      if (is_foot_body(b))
        for (int p = 0; p < kPadsPerFoot; ++p)
          geom_is_pad_[static_cast<std::size_t>(
              id_of(model_, mjOBJ_GEOM, robot_pad_geom_name(b, p)))] = true;
    }
    ground_geom_ = id_of(model_, mjOBJ_GEOM, kRobotGroundGeomName);
    apply_contact(config.mujoco_contact);
    const int torso = body_id_[0];
    torso_nominal_ipos_ = Vec3(model_->body_ipos[3 * torso], model_->body_ipos[3 * torso + 1],
                               model_->body_ipos[3 * torso + 2]);
  } catch (...) {
    mj_deleteData(data_);
    mj_deleteModel(model_);
    throw;
  }
}

// Every geom the same solref and solimp: MuJoCo mixes a pair's by their solmix weights, so equal
// values make each robot-ground contact exactly these. solimp's last two entries (the transition's
// midpoint and power) keep the exported defaults.
void MujocoEngine::apply_contact(const MujocoContact& c) {
  for (int g = 0; g < model_->ngeom; ++g) {
    model_->geom_solref[mjNREF * g] = c.solref_timeconst_s;
    model_->geom_solref[mjNREF * g + 1] = c.solref_dampratio;
    model_->geom_solimp[mjNIMP * g] = c.solimp_d0;
    model_->geom_solimp[mjNIMP * g + 1] = c.solimp_dmax;
    model_->geom_solimp[mjNIMP * g + 2] = c.solimp_width_m;
  }
}

MujocoEngine::~MujocoEngine() {
  mj_deleteData(data_);
  mj_deleteModel(model_);
}

void MujocoEngine::build(const SimConfig& config, const EpisodeParameters& episode,
                         const std::array<Vec3, kNumBodies>& com_m) {
  (void)config;
  // Friction: MuJoCo takes the larger coefficient of a pair, so every geom carries the episode's
  // (Bullet's product with the robot's 1.0 gives the same). MuJoCo has no restitution coefficient:
  // its contacts are spring-dampers (solref) and the exported ones are critically damped, so the
  // episode's restitution is sampled (same random stream) but does not act (docs/engines.md).
  for (int g = 0; g < model_->ngeom; ++g) model_->geom_friction[3 * g] = episode.coulomb_friction;
  // The torso COM offset moves the inertial frame; the other bodies keep the exported COM.
  const int torso = body_id_[0];
  const Vec3 offset = com_m[0] - config.model.segments[0].com_m;
  for (int a = 0; a < 3; ++a) model_->body_ipos[3 * torso + a] = torso_nominal_ipos_[a] + offset[a];
  mj_resetData(model_, data_);  // no warm start or contact survives from the last episode
}

void MujocoEngine::set_state(const RootState& root, const JointVector& q, const JointVector& qd) {
  const double root_q[3] = {root.x_m, root.z_m, root.pitch_rad};
  const double root_v[3] = {root.x_velocity_mps, root.z_velocity_mps, root.pitch_velocity_radps};
  for (std::size_t i = 0; i < 3; ++i) {
    data_->qpos[root_qpos_[i]] = root_q[i];
    data_->qvel[root_dof_[i]] = root_v[i];
  }
  for (int j = 0; j < kNumJoints; ++j) {
    data_->qpos[joint_qpos_[static_cast<std::size_t>(j)]] = q[j];
    data_->qvel[joint_dof_[static_cast<std::size_t>(j)]] = qd[j];
  }
  mju_zero(data_->ctrl, model_->nu);
  mju_zero(data_->qfrc_applied, model_->nv);
  mju_zero(data_->xfrc_applied, 6 * model_->nbody);
  mj_forward(model_, data_);
}

void MujocoEngine::step(const JointVector& joint_torque_Nm, const RootForce& root_force,
                        const Vec3& torso_com_force_N) {
  for (int j = 0; j < kNumJoints; ++j)
    data_->ctrl[actuator_[static_cast<std::size_t>(j)]] = joint_torque_Nm[j];
  // The harness as generalized forces on the root joints, exactly what Bullet's virtual joints
  // receive: a world force on the torso frame origin and a pitch torque.
  data_->qfrc_applied[root_dof_[0]] = root_force.active ? root_force.x_N : 0.0;
  data_->qfrc_applied[root_dof_[1]] = root_force.active ? root_force.z_N : 0.0;
  data_->qfrc_applied[root_dof_[2]] = root_force.active ? root_force.pitch_Nm : 0.0;
  // xfrc_applied acts at the body's COM, like Bullet's addLinkForce.
  mjtNum* push = data_->xfrc_applied + 6 * body_id_[0];
  for (int a = 0; a < 3; ++a) push[a] = torso_com_force_N[a];
  mj_step(model_, data_);
  refresh_kinematics();
}

void MujocoEngine::refresh_kinematics() {
  mj_kinematics(model_, data_);
  mj_comPos(model_, data_);
  mj_comVel(model_, data_);
}

JointVector MujocoEngine::q() const {
  JointVector v;
  for (int j = 0; j < kNumJoints; ++j) v[j] = data_->qpos[joint_qpos_[static_cast<std::size_t>(j)]];
  return v;
}

JointVector MujocoEngine::qd() const {
  JointVector v;
  for (int j = 0; j < kNumJoints; ++j) v[j] = data_->qvel[joint_dof_[static_cast<std::size_t>(j)]];
  return v;
}

RootState MujocoEngine::root() const {
  RootState r;
  r.x_m = data_->qpos[root_qpos_[0]];
  r.z_m = data_->qpos[root_qpos_[1]];
  r.pitch_rad = data_->qpos[root_qpos_[2]];
  r.x_velocity_mps = data_->qvel[root_dof_[0]];
  r.z_velocity_mps = data_->qvel[root_dof_[1]];
  r.pitch_velocity_radps = data_->qvel[root_dof_[2]];
  return r;
}

BodyStates MujocoEngine::bodies() const {
  BodyStates out;
  for (int b = 0; b < kNumBodies; ++b) {
    const int id = body_id_[static_cast<std::size_t>(b)];
    BodyState& s = out[static_cast<std::size_t>(b)];
    s.position_m = Vec3(data_->xpos[3 * id], data_->xpos[3 * id + 1], data_->xpos[3 * id + 2]);
    s.orientation = quat_from_mujoco_wxyz(data_->xquat + 4 * id).normalized();
    // The body frame's velocity (mjOBJ_XBODY: at xpos; mjOBJ_BODY would be the COM frame), in
    // world axes: [angular; linear].
    mjtNum v[6];
    mj_objectVelocity(model_, data_, mjOBJ_XBODY, id, v, 0);
    s.angular_velocity_radps = Vec3(v[0], v[1], v[2]);
    s.linear_velocity_mps = Vec3(v[3], v[4], v[5]);
  }
  return out;
}

GroundContacts MujocoEngine::contacts() const {
  GroundContacts out;
  for (int i = 0; i < data_->ncon; ++i) {
    const mjContact& c = data_->contact[i];
    if (c.geom1 != ground_geom_ && c.geom2 != ground_geom_) continue;
    const int g = c.geom1 == ground_geom_ ? c.geom2 : c.geom1;
    const int b = geom_body_[static_cast<std::size_t>(g)];
    if (b < 0) continue;
    if (geom_is_pad_[static_cast<std::size_t>(g)]) {
      mjtNum f[6];
      mj_contactForce(model_, data_, i, f);  // contact frame: f[0] is the normal force
      FootContact& foot = out.feet[static_cast<std::size_t>(foot_side(b))];
      foot.normal_force_N += f[0];
      if (f[0] > 0.0) {
        foot.in_contact = true;
        ++foot.pads_in_contact;
      }
    } else if (out.non_foot_body < 0) {
      out.non_foot_body = b;
    }
  }
  return out;
}

std::array<double, kNumBodies> MujocoEngine::body_masses() const {
  std::array<double, kNumBodies> m{};
  for (int b = 0; b < kNumBodies; ++b)
    m[static_cast<std::size_t>(b)] = model_->body_mass[body_id_[static_cast<std::size_t>(b)]];
  return m;
}

JointVector MujocoEngine::effective_joint_inertia() const {
  // (M^-1)_jj by one solve with the unit vector of each joint's dof, on the factorization of the
  // last mj_step (or of set_state's mj_forward).
  std::array<mjtNum, kMaxDofs> e{};
  std::array<mjtNum, kMaxDofs> x{};
  JointVector inertia;
  for (int j = 0; j < kNumJoints; ++j) {
    const int dof = joint_dof_[static_cast<std::size_t>(j)];
    e.fill(0.0);
    e[static_cast<std::size_t>(dof)] = 1.0;
    mj_solveM(model_, data_, x.data(), e.data(), 1);
    inertia[j] = 1.0 / x[static_cast<std::size_t>(dof)];
  }
  return inertia;
}

}  // namespace exo_detail
}  // namespace phasesync_sim
