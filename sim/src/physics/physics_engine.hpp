// The internal interface between ExoSim's engine-neutral logic (exo_sim_impl.hpp: randomization,
// PD and torque-speed envelope, harness force law, sensors, falls, step records, pushes) and one
// physics engine (bullet/, mujoco/). An engine owns its world and knows nothing of policies,
// sensors or fall rules; it builds the model, takes a state and forces, steps 1/240 s and reports
// the true state and the ground contacts. Private: included by sim/src/physics/ alone.
#pragma once

#include <array>
#include <memory>

#include "phasesync_sim/physics/engine.hpp"
#include "phasesync_sim/physics/exo_sim.hpp"

namespace phasesync_sim {
namespace exo_detail {

using phasesync::kNumBodies;
using phasesync::kNumJoints;
using phasesync::kPadsPerFoot;

inline constexpr double kGravity = kGravityMps2;

constexpr bool is_foot_body(int body) noexcept {
  return body == phasesync::index(phasesync::Body::LeftFoot) ||
         body == phasesync::index(phasesync::Body::RightFoot);
}
constexpr int foot_side(int body) noexcept {
  return body == phasesync::index(phasesync::Body::LeftFoot) ? 0 : 1;
}

// Generalized forces on the three root coordinates: a world force (x, z) on the torso frame
// origin and a pitch torque on the torso. Applied for one substep.
struct RootForce {
  bool active = false;
  double x_N = 0.0;
  double z_N = 0.0;
  double pitch_Nm = 0.0;
};

// What the robot's colliders touch, from the last substep (or the state just set).
struct GroundContacts {
  std::array<FootContact, 2> feet{};  // [Left, Right]: pad normal forces
  int non_foot_body = -1;             // the first non-pad body touching the ground, or -1
};

class PhysicsEngine {
 public:
  virtual ~PhysicsEngine() = default;

  // (Re)builds the world for the model and the episode (ground friction and restitution, the
  // body COMs in the body frames), dropping every contact cache and warm start.
  virtual void build(const SimConfig& config, const EpisodeParameters& episode,
                     const std::array<Vec3, phasesync::kNumBodies>& com_m) = 0;
  virtual void set_state(const RootState& root, const JointVector& q, const JointVector& qd) = 0;
  // One physics step of kPhysicsDt with these joint torques, root forces and a world force on the
  // torso COM, then the contacts of that step are read.
  virtual void step(const JointVector& joint_torque_Nm, const RootForce& root_force,
                    const Vec3& torso_com_force_N) = 0;

  virtual JointVector q() const = 0;
  virtual JointVector qd() const = 0;
  virtual RootState root() const = 0;
  // Seven body frames at their proximal joints (library conventions, quaternions w-x-y-z in
  // Eigen's sense, world <- body).
  virtual BodyStates bodies() const = 0;
  virtual GroundContacts contacts() const = 0;

  virtual std::array<double, phasesync::kNumBodies> body_masses() const = 0;
  virtual double virtual_mass_kg() const = 0;
  // 1 / (M^-1)_jj of each actuated joint from the engine's mass matrix of the last step.
  virtual JointVector effective_joint_inertia() const = 0;
};

std::unique_ptr<PhysicsEngine> make_bullet_engine(const SimConfig& config);
#ifdef PHASESYNC_WITH_MUJOCO
std::unique_ptr<PhysicsEngine> make_mujoco_engine(const SimConfig& config);
#endif
// The engine SimConfig::engine names; throws std::invalid_argument for one this build lacks.
std::unique_ptr<PhysicsEngine> make_physics_engine(const SimConfig& config);

}  // namespace exo_detail
}  // namespace phasesync_sim
