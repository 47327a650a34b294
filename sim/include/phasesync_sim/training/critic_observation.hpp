// The 139-D privileged critic observation (Section VI-E: "The 139-D privileged critic additionally
// uses clean simulator state and is not deployed"). One function builds it, so training and
// evaluation cannot disagree; the layout is in docs/observations.md.
//
//   [0, 70)    the actor observation built from clean (noise-free, undelayed) sensors
//   [70]       torso height z (m)
//   [71, 74)   torso linear velocity in the torso frame (m/s)
//   [74, 77)   gravity direction in the torso frame (unit vector)
//   [77, 95)   positions of the six limb bodies relative to the torso, world axes (m)
//   [95, 113)  linear velocities of the six limb bodies relative to the torso's, world axes (m/s)
//   [113, 115) foot contact flags, left, right
//   [115, 117) foot normal forces / (total mass * g), left, right
//   [117, 135) reference-minus-actual limb body positions relative to their torsos (m)
//   [135]      reference-minus-actual torso height (m)
//   [136]      reference-minus-actual torso forward velocity (m/s)
//   [137]      reference-minus-actual torso pitch (rad)
//   [138]      effective ground friction coefficient of the episode
// The limb bodies are, in Body order, left/right thigh, shank and foot.
#pragma once

#include <Eigen/Core>

#include "phasesync/paper_defaults.hpp"
#include "phasesync/phase_synchronizer.hpp"
#include "phasesync_sim/control/policy.hpp"
#include "phasesync_sim/physics/exo_sim.hpp"

namespace phasesync_sim {

namespace critic_obs {
inline constexpr int kActor = 0;
inline constexpr int kTorsoHeight = 70;
inline constexpr int kTorsoLinearVelocity = 71;
inline constexpr int kGravity = 74;
inline constexpr int kLimbPositions = 77;
inline constexpr int kLimbVelocities = 95;
inline constexpr int kFootContact = 113;
inline constexpr int kFootForce = 115;
inline constexpr int kLimbPositionError = 117;
inline constexpr int kTorsoHeightError = 135;
inline constexpr int kTorsoForwardVelocityError = 136;
inline constexpr int kTorsoPitchError = 137;
inline constexpr int kFriction = 138;
inline constexpr int kSize = 139;
static_assert(kSize == phasesync::paper::kCriticObservationDim, "139-D critic (Section VI-E)");
}  // namespace critic_obs

using CriticObservation = Eigen::Matrix<double, critic_obs::kSize, 1>;

// `clean_actor_obs` must come from phasesync::build_actor_observation with the true joint state
// and IMU (ExoSim's true-state accessors), not the randomized sensor reading.
void build_critic_observation(const ActorObservation& clean_actor_obs, const ExoSim& sim,
                              const phasesync::SynchronizerOutput<double>& reference,
                              CriticObservation& out);

}  // namespace phasesync_sim
