// The MuJoCo engine behind ExoSim (docs/engines.md): the MJCF exported from the same
// ExoskeletonModel (export_mjcf, robot_files.hpp) loaded once from memory through MuJoCo's virtual
// file system, its randomized fields re-applied and its data reset at every episode. Internal: the
// only header that includes MuJoCo, so only sim/src/physics/mujoco/ sees it.
#pragma once

#include <mujoco/mujoco.h>

#include <array>
#include <memory>

#include "../physics_engine.hpp"

namespace phasesync_sim {
namespace exo_detail {

// MuJoCo's xquat is (w, x, y, z); Eigen's Quaterniond stores (x, y, z, w) but its four-scalar
// constructor takes (w, x, y, z). Named so that the order is stated once.
inline Quat quat_from_mujoco_wxyz(const mjtNum* wxyz) noexcept {
  return Quat(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
}

class MujocoEngine final : public PhysicsEngine {
 public:
  explicit MujocoEngine(const SimConfig& config);
  ~MujocoEngine() override;
  MujocoEngine(const MujocoEngine&) = delete;
  MujocoEngine& operator=(const MujocoEngine&) = delete;

  void build(const SimConfig& config, const EpisodeParameters& episode,
             const std::array<Vec3, kNumBodies>& com_m) override;
  void set_state(const RootState& root, const JointVector& q, const JointVector& qd) override;
  void step(const JointVector& joint_torque_Nm, const RootForce& root_force,
            const Vec3& torso_com_force_N) override;
  JointVector q() const override;
  JointVector qd() const override;
  RootState root() const override;
  BodyStates bodies() const override;
  GroundContacts contacts() const override;
  std::array<double, kNumBodies> body_masses() const override;
  double virtual_mass_kg() const override { return 0.0; }  // the root joints sit on the torso
  JointVector effective_joint_inertia() const override;

 private:
  // The position kinematics and velocities (xpos, xquat, cvel) of the current qpos, qvel: mj_step
  // leaves them at the state before its integration.
  void refresh_kinematics();
  void apply_contact(const MujocoContact& contact);

  mjModel* model_ = nullptr;
  mjData* data_ = nullptr;
  int ground_geom_ = -1;
  std::array<int, 3> root_qpos_{};  // root_x, root_z, root_pitch
  std::array<int, 3> root_dof_{};
  std::array<int, kNumJoints> joint_qpos_{};  // phasesync joint order
  std::array<int, kNumJoints> joint_dof_{};
  std::array<int, kNumJoints> actuator_{};
  std::array<int, kNumBodies> body_id_{};
  // Per geom: the phasesync body it belongs to, and whether it is a foot pad.
  std::array<int, 64> geom_body_{};
  std::array<bool, 64> geom_is_pad_{};
  Vec3 torso_nominal_ipos_ = Vec3::Zero();
};

}  // namespace exo_detail
}  // namespace phasesync_sim
