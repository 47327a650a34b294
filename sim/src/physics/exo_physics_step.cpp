// One 240 Hz physics substep: PD torque on the motor-side angle, the torque-speed envelope
// (actuator.hpp), speculative joint stops, the harness, then contacts and falls after the step.
#include "exo_sim_impl.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace phasesync_sim {

using namespace exo_detail;

// Speculative joint stops. Bullet's limit constraint creates its row only once a stop has been
// passed, so a joint arriving at speed w overshoots by up to w h (0.1 rad for an ankle at no-load
// speed) before the limit acts. Moving the bound the constraint sees towards the joint by this
// substep's travel w h makes the row act in the step that would cross the stop; at rest the bound
// is the true stop.
void ExoSim::Impl::update_joint_stops(const JointVector& qdj) {
  const Model& m = cfg.model;
  for (int j = 0; j < kNumJoints; ++j) {
    auto& c = *limits[static_cast<std::size_t>(j)];
    c.setLowerBound(m.joint_lower_rad[j] + std::max(0.0, -qdj[j]) * kPhysicsDt);
    c.setUpperBound(m.joint_upper_rad[j] - std::max(0.0, qdj[j]) * kPhysicsDt);
  }
}

void ExoSim::Impl::apply_harness() {
  const HarnessConfig& h = cfg.harness;
  if (!h.enabled) return;
  const RootState r = root();
  const double weight = cfg.model.total_mass_kg() * kGravity;
  const double height = h.height_m ? *h.height_m : standing_height_m(cfg.model);
  const double fx = h.fore_aft_stiffness_N_per_m * (harness_x_anchor_m - r.x_m) -
                    h.fore_aft_damping_Ns_per_m * r.x_velocity_mps;
  const double fz = h.weight_support_fraction * weight +
                    h.vertical_stiffness_N_per_m * (height - r.z_m) -
                    h.vertical_damping_Ns_per_m * r.z_velocity_mps;
  const double tp = h.pitch_stiffness_Nm_per_rad * (h.pitch_target_rad - r.pitch_rad) -
                    h.pitch_damping_Nms_per_rad * r.pitch_velocity_radps;
  // The virtual joints are world-aligned at the torso frame origin, so their generalized forces
  // are exactly a world force on that point and a pitch torque on the torso.
  body->addJointTorque(kLinkX, fx);
  body->addJointTorque(kLinkZ, fz);
  body->addJointTorque(kLinkTorso, tp);
}

void ExoSim::Impl::substep(int k, const JointVector& q_des, const Vec3& push_force_N) {
  const JointVector qj = q();
  const JointVector qdj = qd();
  const JointVector q_motor = qj + episode.motor_zero_offset_rad;
  const JointVector tau_cmd = pd_torques(cfg.gains, q_des, q_motor, qdj);
  const JointVector tau = clip_joint_torques(cfg.model, tau_cmd, qdj, capability);
  for (int j = 0; j < kNumJoints; ++j) body->addJointTorque(link_of_joint(j), tau[j]);
  update_joint_stops(qdj);
  apply_harness();
  if (!push_force_N.isZero()) body->addLinkForce(kLinkTorso, to_bt(push_force_N));
  world->stepSimulation(kPhysicsDt, 0, kPhysicsDt);
  bodies_cache.reset();
  time_s += kPhysicsDt;

  const auto ks = static_cast<std::size_t>(k);
  record.commanded_torque_Nm[ks] = tau_cmd;
  record.torque_Nm[ks] = tau;
  record.position_rad[ks] = qj;
  record.velocity_radps[ks] = qdj;
  scan_contacts();
  record.foot_normal_force_N[ks] = {feet[0].normal_force_N, feet[1].normal_force_N};
  check_falls();
}

void ExoSim::Impl::scan_contacts() {
  feet = {};
  const int n = dispatcher->getNumManifolds();
  for (int i = 0; i < n; ++i) {
    const btPersistentManifold* man = dispatcher->getManifoldByIndexInternal(i);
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
        FootContact& f = feet[bi == phasesync::index(phasesync::Body::LeftFoot) ? 0 : 1];
        f.normal_force_N += impulse / kPhysicsDt;
        if (impulse > 0.0) {
          f.in_contact = true;
          ++f.pads_in_contact;
        }
      } else if (cfg.falls.non_foot_contact && !fall.fallen) {
        fall = {true, FallReason::NonFootContact, time_s, bi};
      }
    }
  }
}

void ExoSim::Impl::check_falls() {
  if (fall.fallen) return;
  const RootState r = root();
  if (r.z_m < cfg.falls.min_torso_height_m)
    fall = {true, FallReason::TorsoTooLow, time_s, phasesync::index(phasesync::Body::Torso)};
  else if (std::abs(r.pitch_rad) > cfg.falls.max_abs_pitch_rad)
    fall = {true, FallReason::PitchLimit, time_s, phasesync::index(phasesync::Body::Torso)};
}

}  // namespace phasesync_sim
