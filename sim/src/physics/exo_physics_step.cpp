// One 240 Hz physics substep, the same for every engine: PD torque on the motor-side angle and the
// torque-speed envelope (actuator.hpp), the harness force law, the push, then contacts and falls
// after the engine's step.
#include "exo_sim_impl.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace phasesync_sim {

using namespace exo_detail;

RootForce ExoSim::Impl::harness_force() const {
  const HarnessConfig& h = cfg.harness;
  if (!h.enabled) return {};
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
  return {true, fx, fz, tp};
}

void ExoSim::Impl::substep(int k, const JointVector& q_des, const Vec3& push_force_N) {
  const JointVector qj = q();
  const JointVector qdj = qd();
  const JointVector q_motor = qj + episode.motor_zero_offset_rad;
  const JointVector tau_cmd = pd_torques(cfg.gains, q_des, q_motor, qdj);
  const JointVector tau = clip_joint_torques(cfg.model, tau_cmd, qdj, capability);
  engine->step(tau, harness_force(), push_force_N);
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
  const GroundContacts c = engine->contacts();
  feet = c.feet;
  if (c.non_foot_body >= 0 && cfg.falls.non_foot_contact && !fall.fallen)
    fall = {true, FallReason::NonFootContact, time_s, c.non_foot_body};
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
