// The btMultiBody and its world, built in code from ExoskeletonModel at every reset (exo_sim.hpp:
// fixed base -> prismatic x -> prismatic z -> torso pitch -> hips -> knees -> ankles), with its
// colliders and joint limits, and the setting of a state. See exo_sim_impl.hpp, docs/model.md.
#include "exo_sim_impl.hpp"

#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btCompoundShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <BulletCollision/CollisionShapes/btStaticPlaneShape.h>

#include <algorithm>

namespace phasesync_sim {

using namespace exo_detail;

void ExoSim::Impl::destroy_world() {
  if (world) {
    for (auto& c : limits) world->removeMultiBodyConstraint(c.get());
    for (auto& c : colliders) world->removeCollisionObject(c.get());
    if (ground) world->removeCollisionObject(ground.get());
    if (body) world->removeMultiBody(body.get());
  }
  limits.clear();
  colliders.clear();
  ground.reset();
  body.reset();
  world.reset();
  solver.reset();
  broadphase.reset();
  dispatcher.reset();
  shapes.clear();
}

// Collision shape of a body in its Bullet (COM-centred) link frame.
btCollisionShape* ExoSim::Impl::body_shape(int b) {
  const Model& m = cfg.model;
  const auto& seg = m.segments[static_cast<std::size_t>(b)];
  auto* compound = make_shape<btCompoundShape>();
  if (is_foot_body(b)) {
    auto* pad = make_shape<btSphereShape>(m.pad_radius_m);
    for (int p = 0; p < kPadsPerFoot; ++p) {
      btTransform t;
      t.setIdentity();
      t.setOrigin(to_bt(m.pad_center_in_foot(p) - com_m[static_cast<std::size_t>(b)]));
      compound->addChildShape(t, pad);
    }
  } else {
    // The box is centred on the nominal COM; a randomized COM leaves the box in place.
    auto* box = make_shape<btBoxShape>(to_bt(0.5 * seg.box_size_m));
    btTransform t;
    t.setIdentity();
    t.setOrigin(to_bt(seg.com_m - com_m[static_cast<std::size_t>(b)]));
    compound->addChildShape(t, box);
  }
  return compound;
}

void ExoSim::Impl::add_collider(int link, btCollisionShape* shape, int group, int mask) {
  auto col = std::make_unique<btMultiBodyLinkCollider>(body.get(), link);
  col->setCollisionShape(shape);
  // Bullet multiplies the two bodies' coefficients: the robot carries 1, the ground the value.
  col->setFriction(1.0);
  col->setRestitution(1.0);
  btTransform tr;
  tr.setIdentity();
  col->setWorldTransform(tr);
  world->addCollisionObject(col.get(), group, mask);
  body->getLink(link).m_collider = col.get();
  colliders.push_back(std::move(col));
}

void ExoSim::Impl::build_world() {
  destroy_world();
  bodies_cache.reset();
  const Model& m = cfg.model;
  dispatcher = std::make_unique<btCollisionDispatcher>(collision_config.get());
  broadphase = std::make_unique<btDbvtBroadphase>();
  solver = std::make_unique<btMultiBodyConstraintSolver>();
  world = std::make_unique<btMultiBodyDynamicsWorld>(dispatcher.get(), broadphase.get(),
                                                     solver.get(), collision_config.get());
  world->setGravity(btVector3(0, 0, -kGravity));
  world->getSolverInfo().m_numIterations = std::max(1, cfg.solver_iterations);

  // Ground: the plane z = 0.
  auto* plane = make_shape<btStaticPlaneShape>(btVector3(0, 0, 1), 0.0);
  ground = std::make_unique<btCollisionObject>();
  ground->setCollisionShape(plane);
  ground->setFriction(episode.coulomb_friction);
  ground->setRestitution(episode.restitution);
  world->addCollisionObject(ground.get(), kGroupGround, kGroupRobot);

  // Multibody: fixed base at the world origin, no base collider.
  body = std::make_unique<btMultiBody>(kNumLinks, 0.0, btVector3(0, 0, 0), true, false);
  body->setBasePos(btVector3(0, 0, 0));
  body->setWorldToBaseRot(btQuaternion(0, 0, 0, 1));
  const btQuaternion identity(0, 0, 0, 1);
  const btVector3 zero(0, 0, 0);
  const btVector3 virtual_inertia(kVirtualInertia, kVirtualInertia, kVirtualInertia);
  body->setupPrismatic(kLinkX, kVirtualMassKg, virtual_inertia, -1, identity, btVector3(1, 0, 0),
                       zero, zero, true);
  body->setupPrismatic(kLinkZ, kVirtualMassKg, virtual_inertia, kLinkX, identity,
                       btVector3(0, 0, 1), zero, zero, true);
  const auto& torso = m.segments[0];
  body->setupRevolute(kLinkTorso, torso.mass_kg, to_bt_diag(torso.principal_inertia_kgm2), kLinkZ,
                      identity, btVector3(0, 1, 0), zero, to_bt(com_m[0]), true);
  for (int j = 0; j < kNumJoints; ++j) {
    const int child = phasesync::joint_child_body(j);
    const int parent = phasesync::body_parent(child);
    const auto& seg = m.segments[static_cast<std::size_t>(child)];
    const btVector3 axis(0, phasesync::joint_axis_sign(j), 0);
    // Pivot relative to the parent COM in the parent frame; child COM relative to the pivot.
    const Vec3 parent_com_to_pivot =
        m.joint_origin_in_parent(j) - com_m[static_cast<std::size_t>(parent)];
    body->setupRevolute(link_of_joint(j), seg.mass_kg, to_bt_diag(seg.principal_inertia_kgm2),
                        link_of_body(parent), identity, axis, to_bt(parent_com_to_pivot),
                        to_bt(com_m[static_cast<std::size_t>(child)]), true);
  }
  body->finalizeMultiDof();
  // Bullet defaults that would change the model: 0.04 linear/angular damping, sleeping,
  // self-collision (the legs never touch each other in the sagittal model).
  body->setLinearDamping(0.0);
  body->setAngularDamping(0.0);
  body->setCanSleep(false);
  body->setHasSelfCollision(false);
  world->addMultiBody(body.get());

  // Colliders on every link: joint limits are ignored by Bullet on links without one.
  auto* virtual_shape = make_shape<btSphereShape>(kVirtualColliderRadius);
  add_collider(kLinkX, virtual_shape, kGroupVirtual, 0);
  add_collider(kLinkZ, virtual_shape, kGroupVirtual, 0);
  for (int b = 0; b < kNumBodies; ++b)
    add_collider(link_of_body(b), body_shape(b), kGroupRobot, kGroupGround);

  for (int j = 0; j < kNumJoints; ++j) {
    auto c = std::make_unique<btMultiBodyJointLimitConstraint>(
        body.get(), link_of_joint(j), m.joint_lower_rad[j], m.joint_upper_rad[j]);
    world->addMultiBodyConstraint(c.get());
    limits.push_back(std::move(c));
  }
}

void ExoSim::Impl::set_state(const RootState& root, const JointVector& q, const JointVector& qd) {
  body->setJointPos(kLinkX, root.x_m);
  body->setJointPos(kLinkZ, root.z_m);
  body->setJointPos(kLinkTorso, root.pitch_rad);
  body->setJointVel(kLinkX, root.x_velocity_mps);
  body->setJointVel(kLinkZ, root.z_velocity_mps);
  body->setJointVel(kLinkTorso, root.pitch_velocity_radps);
  for (int j = 0; j < kNumJoints; ++j) {
    body->setJointPos(link_of_joint(j), q[j]);
    body->setJointVel(link_of_joint(j), qd[j]);
  }
  body->forwardKinematics(scratch_q, scratch_m);
  body->updateCollisionObjectWorldTransforms(scratch_q, scratch_m);
  bodies_cache.reset();
}

}  // namespace phasesync_sim
