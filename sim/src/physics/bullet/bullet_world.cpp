// The btMultiBody and its world, built in code from ExoskeletonModel at every reset (exo_sim.hpp:
// fixed base -> prismatic x -> prismatic z -> torso pitch -> hips -> knees -> ankles), with its
// colliders and joint limits, and the setting of a state. See bullet_engine.hpp, docs/model.md.
#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btCompoundShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <BulletCollision/CollisionShapes/btStaticPlaneShape.h>

#include <algorithm>

#include "bullet_engine.hpp"

namespace phasesync_sim {
namespace exo_detail {

BulletEngine::BulletEngine(const SimConfig& config) : model_(config.model) {
  // Bullet's default pools hold 4,096 contact manifolds and 4,096 collision algorithms (about
  // 4.5 MB, zeroed at construction); the robot against the ground needs a handful. At 1,024
  // training environments the defaults cost 7.8 GB and about 40 s of page faults at start-up.
  // A full pool falls back to the heap, so the size changes no result.
  btDefaultCollisionConstructionInfo pools;
  pools.m_defaultMaxPersistentManifoldPoolSize = kCollisionPoolSize;
  pools.m_defaultMaxCollisionAlgorithmPoolSize = kCollisionPoolSize;
  collision_config_ = std::make_unique<btDefaultCollisionConfiguration>(pools);
}

void BulletEngine::destroy_world() {
  if (world_) {
    for (auto& c : limits_) world_->removeMultiBodyConstraint(c.get());
    for (auto& c : colliders_) world_->removeCollisionObject(c.get());
    if (ground_) world_->removeCollisionObject(ground_.get());
    if (body_) world_->removeMultiBody(body_.get());
  }
  limits_.clear();
  colliders_.clear();
  ground_.reset();
  body_.reset();
  world_.reset();
  solver_.reset();
  broadphase_.reset();
  dispatcher_.reset();
  shapes_.clear();
}

btCollisionShape* BulletEngine::body_shape(int b) {
  const Model& m = model_;
  const auto& seg = m.segments[static_cast<std::size_t>(b)];
  auto* compound = make_shape<btCompoundShape>();
  if (is_foot_body(b)) {
    auto* pad = make_shape<btSphereShape>(m.pad_radius_m);
    for (int p = 0; p < kPadsPerFoot; ++p) {
      btTransform t;
      t.setIdentity();
      t.setOrigin(to_bt(m.pad_center_in_foot(p) - com_m_[static_cast<std::size_t>(b)]));
      compound->addChildShape(t, pad);
    }
  } else {
    // The box is centred on the nominal COM; a randomized COM leaves the box in place.
    auto* box = make_shape<btBoxShape>(to_bt(0.5 * seg.box_size_m));
    btTransform t;
    t.setIdentity();
    t.setOrigin(to_bt(seg.com_m - com_m_[static_cast<std::size_t>(b)]));
    compound->addChildShape(t, box);
  }
  return compound;
}

void BulletEngine::add_collider(int link, btCollisionShape* shape, int group, int mask) {
  auto col = std::make_unique<btMultiBodyLinkCollider>(body_.get(), link);
  col->setCollisionShape(shape);
  // Bullet multiplies the two bodies' coefficients: the robot carries 1, the ground the value.
  col->setFriction(1.0);
  col->setRestitution(1.0);
  btTransform tr;
  tr.setIdentity();
  col->setWorldTransform(tr);
  world_->addCollisionObject(col.get(), group, mask);
  body_->getLink(link).m_collider = col.get();
  colliders_.push_back(std::move(col));
}

void BulletEngine::build(const SimConfig& cfg, const EpisodeParameters& episode,
                         const std::array<Vec3, kNumBodies>& com_m) {
  destroy_world();
  model_ = cfg.model;
  com_m_ = com_m;
  const Model& m = model_;
  dispatcher_ = std::make_unique<btCollisionDispatcher>(collision_config_.get());
  broadphase_ = std::make_unique<btDbvtBroadphase>();
  solver_ = std::make_unique<btMultiBodyConstraintSolver>();
  world_ = std::make_unique<btMultiBodyDynamicsWorld>(dispatcher_.get(), broadphase_.get(),
                                                      solver_.get(), collision_config_.get());
  world_->setGravity(btVector3(0, 0, -kGravity));
  world_->getSolverInfo().m_numIterations = std::max(1, cfg.solver_iterations);

  // Ground: the plane z = 0.
  auto* plane = make_shape<btStaticPlaneShape>(btVector3(0, 0, 1), 0.0);
  ground_ = std::make_unique<btCollisionObject>();
  ground_->setCollisionShape(plane);
  ground_->setFriction(episode.coulomb_friction);
  ground_->setRestitution(episode.restitution);
  world_->addCollisionObject(ground_.get(), kGroupGround, kGroupRobot);

  // Multibody: fixed base at the world origin, no base collider.
  body_ = std::make_unique<btMultiBody>(kNumLinks, 0.0, btVector3(0, 0, 0), true, false);
  body_->setBasePos(btVector3(0, 0, 0));
  body_->setWorldToBaseRot(btQuaternion(0, 0, 0, 1));
  const btQuaternion identity(0, 0, 0, 1);
  const btVector3 zero(0, 0, 0);
  const btVector3 virtual_inertia(kVirtualInertia, kVirtualInertia, kVirtualInertia);
  body_->setupPrismatic(kLinkX, kVirtualMassKg, virtual_inertia, -1, identity, btVector3(1, 0, 0),
                        zero, zero, true);
  body_->setupPrismatic(kLinkZ, kVirtualMassKg, virtual_inertia, kLinkX, identity,
                        btVector3(0, 0, 1), zero, zero, true);
  const auto& torso = m.segments[0];
  body_->setupRevolute(kLinkTorso, torso.mass_kg, to_bt_diag(torso.principal_inertia_kgm2), kLinkZ,
                       identity, btVector3(0, 1, 0), zero, to_bt(com_m_[0]), true);
  for (int j = 0; j < kNumJoints; ++j) {
    const int child = phasesync::joint_child_body(j);
    const int parent = phasesync::body_parent(child);
    const auto& seg = m.segments[static_cast<std::size_t>(child)];
    const btVector3 axis(0, phasesync::joint_axis_sign(j), 0);
    // Pivot relative to the parent COM in the parent frame; child COM relative to the pivot.
    const Vec3 parent_com_to_pivot =
        m.joint_origin_in_parent(j) - com_m_[static_cast<std::size_t>(parent)];
    body_->setupRevolute(link_of_joint(j), seg.mass_kg, to_bt_diag(seg.principal_inertia_kgm2),
                         link_of_body(parent), identity, axis, to_bt(parent_com_to_pivot),
                         to_bt(com_m_[static_cast<std::size_t>(child)]), true);
  }
  body_->finalizeMultiDof();
  // Bullet defaults that would change the model: 0.04 linear/angular damping, sleeping,
  // self-collision (the legs never touch each other in the sagittal model).
  body_->setLinearDamping(0.0);
  body_->setAngularDamping(0.0);
  body_->setCanSleep(false);
  body_->setHasSelfCollision(false);
  world_->addMultiBody(body_.get());

  // Colliders on every link: joint limits are ignored by Bullet on links without one.
  auto* virtual_shape = make_shape<btSphereShape>(kVirtualColliderRadius);
  add_collider(kLinkX, virtual_shape, kGroupVirtual, 0);
  add_collider(kLinkZ, virtual_shape, kGroupVirtual, 0);
  for (int b = 0; b < kNumBodies; ++b)
    add_collider(link_of_body(b), body_shape(b), kGroupRobot, kGroupGround);

  for (int j = 0; j < kNumJoints; ++j) {
    auto c = std::make_unique<btMultiBodyJointLimitConstraint>(
        body_.get(), link_of_joint(j), m.joint_lower_rad[j], m.joint_upper_rad[j]);
    world_->addMultiBodyConstraint(c.get());
    limits_.push_back(std::move(c));
  }
}

void BulletEngine::set_state(const RootState& root, const JointVector& q, const JointVector& qd) {
  body_->setJointPos(kLinkX, root.x_m);
  body_->setJointPos(kLinkZ, root.z_m);
  body_->setJointPos(kLinkTorso, root.pitch_rad);
  body_->setJointVel(kLinkX, root.x_velocity_mps);
  body_->setJointVel(kLinkZ, root.z_velocity_mps);
  body_->setJointVel(kLinkTorso, root.pitch_velocity_radps);
  for (int j = 0; j < kNumJoints; ++j) {
    body_->setJointPos(link_of_joint(j), q[j]);
    body_->setJointVel(link_of_joint(j), qd[j]);
  }
  body_->forwardKinematics(scratch_q_, scratch_m_);
  body_->updateCollisionObjectWorldTransforms(scratch_q_, scratch_m_);
}

}  // namespace exo_detail
}  // namespace phasesync_sim
