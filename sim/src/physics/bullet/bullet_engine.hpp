// The Bullet engine (btMultiBody, double precision) behind ExoSim: the world built in code from
// ExoskeletonModel (exo_sim.hpp: fixed base -> prismatic x -> prismatic z -> torso pitch -> hips ->
// knees -> ankles), its colliders and joint limits (bullet_world.cpp), one substep and the state
// read back from Bullet's link COM frames (bullet_engine.cpp). Internal: the only header that
// includes Bullet, a private dependency of phasesync_sim, so only sim/src/physics/bullet/ sees it.
#pragma once

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <btBulletCollisionCommon.h>

#include <array>
#include <memory>
#include <utility>
#include <vector>

#include "../physics_engine.hpp"

namespace phasesync_sim {
namespace exo_detail {

// Virtual root links (prismatic x, prismatic z): tiny but non-zero mass keeps Bullet's
// articulated-body factorization regular; 2e-4 kg against 19.8 kg of device (1e-5 relative).
inline constexpr double kVirtualMassKg = 1e-4;
inline constexpr double kVirtualInertia = 1e-8;
inline constexpr double kVirtualColliderRadius = 0.01;
// Bullet link indices: 0 = prismatic x, 1 = prismatic z, 2 = torso (pitch), 3 + j = child of joint
// j.
inline constexpr int kLinkX = 0;
inline constexpr int kLinkZ = 1;
inline constexpr int kLinkTorso = 2;
inline constexpr int kNumLinks = 3 + kNumJoints;
constexpr int link_of_body(int body) noexcept {
  return body == 0 ? kLinkTorso : 2 + body;
}
constexpr int body_of_link(int link) noexcept {
  return link == kLinkTorso ? 0 : (link > kLinkTorso ? link - 2 : -1);
}
constexpr int link_of_joint(int joint) noexcept {
  return 3 + joint;
}
// Collision filter groups: robot colliders touch only the ground; virtual colliders touch nothing.
inline constexpr int kGroupGround = 1 << 6;
inline constexpr int kGroupRobot = 1 << 7;
inline constexpr int kGroupVirtual = 1 << 8;
// Contact manifolds and collision algorithms pooled per world: the robot's colliders against the
// ground need at most about twenty (BulletEngine's constructor says why not Bullet's 4,096).
inline constexpr int kCollisionPoolSize = 64;

inline btVector3 to_bt(const Vec3& v) {
  return btVector3(v.x(), v.y(), v.z());
}
inline Vec3 to_eigen(const btVector3& v) {
  return Vec3(v.x(), v.y(), v.z());
}
inline btVector3 to_bt_diag(const Vec3& v) {
  return btVector3(v.x(), v.y(), v.z());
}

class BulletEngine final : public PhysicsEngine {
 public:
  explicit BulletEngine(const SimConfig& config);
  ~BulletEngine() override { destroy_world(); }
  BulletEngine(const BulletEngine&) = delete;
  BulletEngine& operator=(const BulletEngine&) = delete;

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
  double virtual_mass_kg() const override;
  JointVector effective_joint_inertia() const override;

 private:
  void destroy_world();
  template <typename Shape, typename... Args>
  Shape* make_shape(Args&&... args) {
    auto s = std::make_unique<Shape>(std::forward<Args>(args)...);
    Shape* raw = s.get();
    shapes_.push_back(std::move(s));
    return raw;
  }
  // Collision shape of a body in its Bullet (COM-centred) link frame.
  btCollisionShape* body_shape(int b);
  void add_collider(int link, btCollisionShape* shape, int group, int mask);
  void update_joint_stops(const JointVector& qdj);

  Model model_;
  std::array<Vec3, kNumBodies> com_m_{};  // realized COM offsets in the body frames
  // The collision configuration (memory pools) lives as long as the engine; everything else is
  // rebuilt by build() so that no cache survives from one episode to the next.
  std::unique_ptr<btDefaultCollisionConfiguration> collision_config_;
  std::unique_ptr<btCollisionDispatcher> dispatcher_;
  std::unique_ptr<btDbvtBroadphase> broadphase_;
  std::unique_ptr<btMultiBodyConstraintSolver> solver_;
  std::unique_ptr<btMultiBodyDynamicsWorld> world_;
  std::unique_ptr<btMultiBody> body_;
  std::vector<std::unique_ptr<btCollisionShape>> shapes_;
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders_;
  std::vector<std::unique_ptr<btMultiBodyJointLimitConstraint>> limits_;
  std::unique_ptr<btCollisionObject> ground_;
  btAlignedObjectArray<btQuaternion> scratch_q_;
  btAlignedObjectArray<btVector3> scratch_m_;
};

}  // namespace exo_detail
}  // namespace phasesync_sim
