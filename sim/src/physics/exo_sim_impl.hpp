// ExoSim's private state (ExoSim::Impl), shared by the files that implement it, one concern each:
//   exo_multibody.cpp      the btMultiBody and world built from ExoskeletonModel (docs/model.md)
//   exo_randomization.cpp  the episode's domain randomization (Section VII-B)
//   exo_physics_step.cpp   one substep: PD torque, envelope, joint stops, harness, contacts, falls
//   exo_state.cpp          the true state read back from Bullet; the sensors (bias, noise, delay)
//   exo_sim.cpp            the ExoSim interface on top of these
// Internal: this header includes Bullet, which is a private dependency of phasesync_sim, so only
// sim/src/exo_*.cpp include it; everything else uses exo_sim.hpp.
#pragma once

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <btBulletCollisionCommon.h>

#include <array>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "phasesync_sim/physics/exo_sim.hpp"

namespace phasesync_sim {
namespace exo_detail {

using phasesync::kNumBodies;
using phasesync::kNumJoints;
using phasesync::kPadsPerFoot;

inline constexpr double kGravity = kGravityMps2;
// Virtual root links (prismatic x, prismatic z), as in exo_sim.hpp.
inline constexpr double kVirtualMassKg = kVirtualRootLinkMassKg;
inline constexpr double kVirtualInertia = kVirtualRootLinkInertiaKgm2;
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
constexpr bool is_foot_body(int body) noexcept {
  return body == phasesync::index(phasesync::Body::LeftFoot) ||
         body == phasesync::index(phasesync::Body::RightFoot);
}
// Collision filter groups: robot colliders touch only the ground; virtual colliders touch nothing.
inline constexpr int kGroupGround = 1 << 6;
inline constexpr int kGroupRobot = 1 << 7;
inline constexpr int kGroupVirtual = 1 << 8;
// Contact manifolds and collision algorithms pooled per world: the robot's colliders against the
// ground need at most about twenty (Impl's constructor says why not Bullet's 4,096).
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

}  // namespace exo_detail

struct ExoSim::Impl {
  SimConfig cfg;
  Rng rng;

  // Bullet objects. The collision configuration (memory pools) lives as long as the simulator;
  // everything else is rebuilt at every reset so that no cache survives from one episode to the
  // next.
  std::unique_ptr<btDefaultCollisionConfiguration> collision_config;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btDbvtBroadphase> broadphase;
  std::unique_ptr<btMultiBodyConstraintSolver> solver;
  std::unique_ptr<btMultiBodyDynamicsWorld> world;
  std::unique_ptr<btMultiBody> body;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;
  std::vector<std::unique_ptr<btMultiBodyJointLimitConstraint>> limits;
  std::unique_ptr<btCollisionObject> ground;
  btAlignedObjectArray<btQuaternion> scratch_q;
  btAlignedObjectArray<btVector3> scratch_m;

  // Episode.
  EpisodeParameters episode;
  std::array<Vec3, phasesync::kNumBodies> com_m{};  // realized COM offsets in the body frames
  double time_s = 0.0;
  long steps = 0;
  JointVector capability = JointVector::Ones();
  Vec3 pending_push_Ns = Vec3::Zero();
  double next_random_push_s = 0.0;
  double harness_x_anchor_m = 0.0;
  FallStatus fall;
  StepRecord record;
  std::array<FootContact, 2> feet{};
  std::array<SensorReading, kMaxSensingDelaySteps + 1> sensor_ring{};
  int sensor_head = 0;
  // bodies() of the current state, computed once: a control step reads it about six times
  // (sensors, IMU truth, observations, rewards), and each call walks every link's chain to the
  // base three times. Cleared wherever the state or the COM offsets change: set_state(),
  // substep(), build_world() and sample_episode().
  mutable std::optional<BodyStates> bodies_cache;

  explicit Impl(const SimConfig& c) : cfg(c), rng(c.seed) {
    // Bullet's default pools hold 4,096 contact manifolds and 4,096 collision algorithms (about
    // 4.5 MB, zeroed at construction); the robot against the ground needs a handful. At 1,024
    // training environments the defaults cost 7.8 GB and about 40 s of page faults at start-up.
    // A full pool falls back to the heap, so the size changes no result.
    btDefaultCollisionConstructionInfo pools;
    pools.m_defaultMaxPersistentManifoldPoolSize = exo_detail::kCollisionPoolSize;
    pools.m_defaultMaxCollisionAlgorithmPoolSize = exo_detail::kCollisionPoolSize;
    collision_config = std::make_unique<btDefaultCollisionConfiguration>(pools);
    record.commanded_torque_Nm.fill(JointVector::Zero());
    record.torque_Nm.fill(JointVector::Zero());
    record.position_rad.fill(JointVector::Zero());
    record.velocity_radps.fill(JointVector::Zero());
  }
  ~Impl() { destroy_world(); }

  // ---- the multibody and its world (exo_multibody.cpp)
  void destroy_world();
  template <typename Shape, typename... Args>
  Shape* make_shape(Args&&... args) {
    auto s = std::make_unique<Shape>(std::forward<Args>(args)...);
    Shape* raw = s.get();
    shapes.push_back(std::move(s));
    return raw;
  }
  // Collision shape of a body in its Bullet (COM-centred) link frame.
  btCollisionShape* body_shape(int b);
  void add_collider(int link, btCollisionShape* shape, int group, int mask);
  void build_world();
  void set_state(const RootState& root, const JointVector& q, const JointVector& qd);

  // ---- the episode's randomization (exo_randomization.cpp)
  void sample_episode();

  // ---- true state and sensors (exo_state.cpp)
  JointVector q() const;
  JointVector qd() const;
  RootState root() const;
  const BodyStates& bodies() const;  // cached in bodies_cache
  BodyStates compute_bodies() const;
  SensorReading make_reading();
  void push_reading();
  const SensorReading& delayed_reading() const;

  // ---- one physics substep (exo_physics_step.cpp)
  void update_joint_stops(const JointVector& qdj);
  void apply_harness();
  void substep(int k, const JointVector& q_des, const Vec3& push_force_N);
  void scan_contacts();
  void check_falls();
};

}  // namespace phasesync_sim
