// One Bullet substep (joint torques, speculative joint stops, root forces, the push) and the state
// read back from Bullet: its link COM frames converted to the library's body frames at the proximal
// joints, the pad normal forces from the contact manifolds, the mass matrix. See bullet_engine.hpp.
#include "bullet_engine.hpp"

#include <algorithm>
#include <cstddef>

namespace phasesync_sim {
namespace exo_detail {

std::unique_ptr<PhysicsEngine> make_bullet_engine(const SimConfig& config) {
  return std::make_unique<BulletEngine>(config);
}

// Speculative joint stops. Bullet's limit constraint creates its row only once a stop has been
// passed, so a joint arriving at speed w overshoots by up to w h (0.1 rad for an ankle at no-load
// speed) before the limit acts. Moving the bound the constraint sees towards the joint by this
// substep's travel w h makes the row act in the step that would cross the stop; at rest the bound
// is the true stop.
void BulletEngine::update_joint_stops(const JointVector& qdj) {
  const Model& m = model_;
  for (int j = 0; j < kNumJoints; ++j) {
    auto& c = *limits_[static_cast<std::size_t>(j)];
    c.setLowerBound(m.joint_lower_rad[j] + std::max(0.0, -qdj[j]) * kPhysicsDt);
    c.setUpperBound(m.joint_upper_rad[j] - std::max(0.0, qdj[j]) * kPhysicsDt);
  }
}

void BulletEngine::step(const JointVector& joint_torque_Nm, const RootForce& root_force,
                        const Vec3& torso_com_force_N) {
  for (int j = 0; j < kNumJoints; ++j) body_->addJointTorque(link_of_joint(j), joint_torque_Nm[j]);
  update_joint_stops(qd());
  if (root_force.active) {
    // The virtual joints are world-aligned at the torso frame origin, so their generalized forces
    // are exactly a world force on that point and a pitch torque on the torso.
    body_->addJointTorque(kLinkX, root_force.x_N);
    body_->addJointTorque(kLinkZ, root_force.z_N);
    body_->addJointTorque(kLinkTorso, root_force.pitch_Nm);
  }
  if (!torso_com_force_N.isZero()) body_->addLinkForce(kLinkTorso, to_bt(torso_com_force_N));
  world_->stepSimulation(kPhysicsDt, 0, kPhysicsDt);
}

JointVector BulletEngine::q() const {
  JointVector v;
  for (int j = 0; j < kNumJoints; ++j) v[j] = body_->getJointPos(link_of_joint(j));
  return v;
}

JointVector BulletEngine::qd() const {
  JointVector v;
  for (int j = 0; j < kNumJoints; ++j) v[j] = body_->getJointVel(link_of_joint(j));
  return v;
}

RootState BulletEngine::root() const {
  RootState r;
  r.x_m = body_->getJointPos(kLinkX);
  r.z_m = body_->getJointPos(kLinkZ);
  r.pitch_rad = body_->getJointPos(kLinkTorso);
  r.x_velocity_mps = body_->getJointVel(kLinkX);
  r.z_velocity_mps = body_->getJointVel(kLinkZ);
  r.pitch_velocity_radps = body_->getJointVel(kLinkTorso);
  return r;
}

BodyStates BulletEngine::bodies() const {
  std::array<btVector3, kNumLinks + 1> omega;
  std::array<btVector3, kNumLinks + 1> vel;
  body_->compTreeLinkVelocities(omega.data(), vel.data());  // link (COM) frames
  BodyStates out;
  for (int b = 0; b < kNumBodies; ++b) {
    const int link = link_of_body(b);
    const Vec3& com = com_m_[static_cast<std::size_t>(b)];
    const btMatrix3x3 basis = body_->localFrameToWorld(link, btMatrix3x3::getIdentity());
    Eigen::Matrix3d r;
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) r(i, k) = basis[i][k];
    const Vec3 com_world = to_eigen(body_->localPosToWorld(link, btVector3(0, 0, 0)));
    const Vec3 w = r * to_eigen(omega[static_cast<std::size_t>(link + 1)]);
    const Vec3 v_com = r * to_eigen(vel[static_cast<std::size_t>(link + 1)]);
    BodyState& s = out[static_cast<std::size_t>(b)];
    const Vec3 com_to_origin = -(r * com);
    s.position_m = com_world + com_to_origin;
    s.orientation = Quat(r).normalized();
    s.linear_velocity_mps = v_com + w.cross(com_to_origin);
    s.angular_velocity_radps = w;
  }
  return out;
}

GroundContacts BulletEngine::contacts() const {
  GroundContacts out;
  const int n = dispatcher_->getNumManifolds();
  for (int i = 0; i < n; ++i) {
    const btPersistentManifold* man = dispatcher_->getManifoldByIndexInternal(i);
    const auto* a = btMultiBodyLinkCollider::upcast(man->getBody0());
    const auto* b = btMultiBodyLinkCollider::upcast(man->getBody1());
    const btMultiBodyLinkCollider* link = a ? a : b;
    if (!link || (a && b)) continue;  // robot-ground pairs only
    const int bi = body_of_link(link->m_link);
    if (bi < 0) continue;
    for (int p = 0; p < man->getNumContacts(); ++p) {
      const btManifoldPoint& pt = man->getContactPoint(p);
      const double impulse = pt.getAppliedImpulse();
      const bool touching = pt.getDistance() <= 0.0 || impulse > 0.0;
      if (!touching) continue;
      if (is_foot_body(bi)) {
        FootContact& f = out.feet[static_cast<std::size_t>(foot_side(bi))];
        f.normal_force_N += impulse / kPhysicsDt;
        if (impulse > 0.0) {
          f.in_contact = true;
          ++f.pads_in_contact;
        }
      } else if (out.non_foot_body < 0) {
        out.non_foot_body = bi;
      }
    }
  }
  return out;
}

std::array<double, kNumBodies> BulletEngine::body_masses() const {
  std::array<double, kNumBodies> m{};
  for (int b = 0; b < kNumBodies; ++b)
    m[static_cast<std::size_t>(b)] = body_->getLinkMass(link_of_body(b));
  return m;
}

double BulletEngine::virtual_mass_kg() const {
  return body_->getLinkMass(kLinkX) + body_->getLinkMass(kLinkZ);
}

JointVector BulletEngine::effective_joint_inertia() const {
  const btMultiBody& mb = *body_;
  const int n = 6 + mb.getNumDofs();
  std::vector<btScalar> force(static_cast<std::size_t>(n), 0.0);
  std::vector<btScalar> accel(static_cast<std::size_t>(n), 0.0);
  btAlignedObjectArray<btScalar> scratch_r;
  btAlignedObjectArray<btVector3> scratch_v;
  JointVector inertia;
  for (int j = 0; j < kNumJoints; ++j) {
    const int dof = 6 + mb.getLink(link_of_joint(j)).m_dofOffset;
    std::fill(force.begin(), force.end(), 0.0);
    force[static_cast<std::size_t>(dof)] = 1.0;
    mb.calcAccelerationDeltasMultiDof(force.data(), accel.data(), scratch_r, scratch_v);
    inertia[j] = 1.0 / accel[static_cast<std::size_t>(dof)];
  }
  return inertia;
}

}  // namespace exo_detail
}  // namespace phasesync_sim
