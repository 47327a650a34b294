#include "phasesync_sim/training/critic_observation.hpp"

namespace phasesync_sim {

void build_critic_observation(const ActorObservation& clean_actor_obs, const ExoSim& sim,
                              const phasesync::SynchronizerOutput<double>& reference,
                              CriticObservation& out) {
  namespace c = critic_obs;
  out.segment<phasesync::paper::kActorObservationDim>(c::kActor) = clean_actor_obs;
  const BodyStates bodies = sim.body_states();
  const BodyState& torso = bodies[0];
  const Eigen::Matrix3d r_torso = torso.orientation.toRotationMatrix();
  out[c::kTorsoHeight] = torso.position_m.z();
  out.segment<3>(c::kTorsoLinearVelocity) = r_torso.transpose() * torso.linear_velocity_mps;
  out.segment<3>(c::kGravity) = r_torso.transpose() * Vec3(0, 0, -1);

  const BodyStates& ref = reference.current.bodies;
  for (int b = 1; b < phasesync::kNumBodies; ++b) {
    const std::size_t i = std::size_t(b);
    const Vec3 rel = bodies[i].position_m - torso.position_m;
    const Vec3 ref_rel = ref[i].position_m - ref[0].position_m;
    out.segment<3>(c::kLimbPositions + 3 * (b - 1)) = rel;
    out.segment<3>(c::kLimbVelocities + 3 * (b - 1)) =
        bodies[i].linear_velocity_mps - torso.linear_velocity_mps;
    out.segment<3>(c::kLimbPositionError + 3 * (b - 1)) = ref_rel - rel;
  }
  const auto contacts = sim.foot_contacts();
  const double weight = sim.model().total_mass_kg() * 9.81;
  for (int side = 0; side < 2; ++side) {
    out[c::kFootContact + side] = contacts[std::size_t(side)].in_contact ? 1.0 : 0.0;
    out[c::kFootForce + side] = contacts[std::size_t(side)].normal_force_N / weight;
  }
  out[c::kTorsoHeightError] = ref[0].position_m.z() - torso.position_m.z();
  out[c::kTorsoForwardVelocityError] =
      ref[0].linear_velocity_mps.x() - torso.linear_velocity_mps.x();
  out[c::kTorsoPitchError] =
      pitch_from_quaternion(ref[0].orientation) - pitch_from_quaternion(torso.orientation);
  out[c::kFriction] = sim.episode_parameters().coulomb_friction;
}

}  // namespace phasesync_sim
