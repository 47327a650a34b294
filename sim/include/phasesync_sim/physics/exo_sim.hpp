// ExoSim: the Bullet (btMultiBody, double precision) reference simulator of the six-joint
// sagittal exoskeleton (docs/model.md and docs/actuation.md).
//
// The multibody is built in code from phasesync::ExoskeletonModel<double>, the library's single
// source of geometry and mass:
//   fixed base -> prismatic x -> prismatic z -> revolute pitch about +y (the torso link) ->
//   left/right hip -> knee -> ankle (revolute about joint_axis_sign(j) * y, with joint limits).
// The two prismatic links are virtual (1e-4 kg each, colliders that collide with nothing); the
// root coordinates x, z, pitch are those of the torso body frame (the midpoint between the hips),
// so RootState maps one to one onto the three virtual joints. Each foot carries six sphere pads at
// ExoskeletonModel::pad_center_in_foot; torso, thighs and shanks carry their boxes, used only to
// detect falls (any contact with the ground except by a pad is a fall).
//
// Timing: step(q_des) is one 60 Hz control step = kSubsteps (4) physics steps of 1/240 s. In each
// substep the joint PD torque tau = kp (q_des - q_motor) - kd qd is computed on the current state,
// clipped by the torque-speed envelope (actuator.hpp) scaled by the torque capability, applied with
// addJointTorque (Bullet clears it after every internal step) and the world is stepped once.
//
// State access follows the library's conventions (exoskeleton_model.hpp): body frames at the
// proximal joint, world x forward, z up, pitch about +y. Bullet's link frames sit at the centres of
// mass; ExoSim converts.
//
// Thread safety: one ExoSim per thread; separate instances share nothing.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <memory>
#include <optional>

#include "phasesync/exoskeleton_model.hpp"
#include "phasesync/frame_query.hpp"
#include "phasesync/paper_defaults.hpp"
#include "phasesync_sim/common/random.hpp"
#include "phasesync_sim/physics/actuator.hpp"
#include "phasesync_sim/physics/engine.hpp"

namespace phasesync_sim {

using Model = phasesync::ExoskeletonModel<double>;
using RootState = phasesync::RootState<double>;
using BodyState = phasesync::BodyState<double>;
using BodyStates = phasesync::BodyStates<double>;
using Vec3 = Eigen::Vector3d;
using Quat = Eigen::Quaterniond;

inline constexpr double kPhysicsDt = 1.0 / phasesync::paper::kPhysicsRateHz;
inline constexpr double kControlDt = 1.0 / phasesync::paper::kControlRateHz;
inline constexpr int kSubsteps = 4;
static_assert(phasesync::paper::kPhysicsRateHz == kSubsteps * phasesync::paper::kControlRateHz,
              "240 Hz physics / 60 Hz control");
inline constexpr int kMaxSensingDelaySteps = 2;
// Gravity along -z, the same in every engine and in the exported robot files.
inline constexpr double kGravityMps2 = 9.81;
// The planar root's two virtual links (prismatic x, then z, under the torso's pitch joint): tiny
// but non-zero mass keeps an articulated-body factorization regular (Bullet's, and MuJoCo's check
// of moving bodies in the exported URDF); 2e-4 kg against 19.8 kg of device (1e-5 relative).
inline constexpr double kVirtualRootLinkMassKg = 1e-4;
inline constexpr double kVirtualRootLinkInertiaKgm2 = 1e-8;

// Nominal ground contact. Bullet combines the two bodies' coefficients by product; the robot's
// colliders carry 1.0, so these are the effective coefficients.
struct GroundConfig {
  double friction = 1.0;     // Coulomb coefficient (Isaac Lab's default ground material)
  double restitution = 0.0;  // plastic contact
};

// Test rig, not walking: a treadmill-style harness acting on the root (torso frame origin).
// Vertical: constant body-weight support + spring-damper to a set height. Pitch: spring-damper to a
// target pitch. Fore-aft: optional spring-damper to the x at reset (0 = free, walks over ground).
struct HarnessConfig {
  bool enabled = false;
  // Constant upward force = fraction * m g. Full support by default: the feet still touch the
  // ground (the set height is the standing height), but the rig carries the body, so a policy
  // without balance (feed-through) shows how the joints track, not how the device falls.
  double weight_support_fraction = 1.0;
  std::optional<double> height_m;  // set height; default: straight-leg standing height
  double vertical_stiffness_N_per_m = 3000.0;
  double vertical_damping_Ns_per_m = 300.0;
  double pitch_target_rad = 0.0;
  double pitch_stiffness_Nm_per_rad = 300.0;
  double pitch_damping_Nms_per_rad = 30.0;
  double fore_aft_stiffness_N_per_m = 0.0;
  double fore_aft_damping_Ns_per_m = 0.0;
};

// Fall detection; a fall is sticky until the next reset().
struct FallConfig {
  double min_torso_height_m = 0.50;  // torso frame (hip midpoint) height; standing is 0.92 m
  double max_abs_pitch_rad = 0.80;   // ~46 deg torso lean
  bool non_foot_contact = true;      // torso, thigh or shank touching the ground
};

// Domain randomization (Section VII-B). Every option is off by default; sampled per episode at
// reset() (noise: per reading) from the simulator's seeded Rng.
struct DomainRandomization {
  bool friction = false;  // static in [0.60, 1.40], dynamic in [0.50, 1.20]; see docs/model.md
  double static_friction_min = 0.60, static_friction_max = 1.40;
  double dynamic_friction_min = 0.50, dynamic_friction_max = 1.20;
  bool restitution = false;
  double restitution_min = 0.0, restitution_max = 0.10;
  bool torso_com_offset = false;  // uniform in [-max, max] per axis (torso body frame)
  Vec3 torso_com_offset_max_m{0.03, 0.0, 0.03};
  bool motor_zero_offset = false;  // the PD sees q + offset, so the joint settles at q_des - offset
  double motor_zero_offset_max_rad = 0.02;
  bool pushes = false;  // impulses on the torso COM at random intervals, over one control step
  double push_interval_min_s = 3.0, push_interval_max_s = 6.0;
  double push_impulse_max_x_Ns = 10.0, push_impulse_max_z_Ns = 3.0;
  bool imu_bias = false;  // per episode: pitch bias of the orientation, gyro bias per axis
  double imu_pitch_bias_max_rad = 0.02, gyro_bias_max_radps = 0.02;
  bool imu_noise = false;  // per reading, Gaussian sigma
  double imu_pitch_noise_rad = 0.005, gyro_noise_radps = 0.02;
  bool encoder_bias = false;  // per episode, uniform in [-max, max]
  double encoder_bias_max_rad = 0.005;
  bool encoder_noise = false;  // per reading, Gaussian sigma
  double encoder_position_noise_rad = 0.002, encoder_velocity_noise_radps = 0.05;
  bool sensing_delay = false;  // uniform integer delay in [0, max] control steps per episode
  int sensing_delay_max_steps = kMaxSensingDelaySteps;

  // Convenience for training-style runs: switch every option on.
  void enable_all() noexcept {
    friction = restitution = torso_com_offset = motor_zero_offset = pushes = true;
    imu_bias = imu_noise = encoder_bias = encoder_noise = sensing_delay = true;
  }
};

struct SimConfig {
  Model model{};
  PdGains gains{};
  GroundConfig ground{};
  HarnessConfig harness{};  // off: free mode is the default
  FallConfig falls{};
  DomainRandomization randomization{};
  std::uint64_t seed = 0;
  Engine engine = Engine::Bullet;  // the physics behind the simulator (docs/engines.md)
  MujocoContact mujoco_contact{};  // read by the MuJoCo engine only
  int solver_iterations = 20;      // Bullet sequential-impulse iterations per physics step
};

// The parameters realized for the current episode (nominal values when randomization is off).
struct EpisodeParameters {
  double static_friction = 1.0;
  double dynamic_friction = 1.0;
  double coulomb_friction = 1.0;  // what Bullet uses: min(dynamic, static)
  double restitution = 0.0;
  Vec3 torso_com_offset_m = Vec3::Zero();
  JointVector motor_zero_offset_rad = JointVector::Zero();
  JointVector encoder_bias_rad = JointVector::Zero();
  double imu_pitch_bias_rad = 0.0;
  Vec3 gyro_bias_radps = Vec3::Zero();
  int sensing_delay_steps = 0;
};

// What a policy sees: encoders and torso IMU, with the episode's bias, noise and delay.
struct SensorReading {
  double time_s = 0.0;
  JointVector joint_position_rad = JointVector::Zero();
  JointVector joint_velocity_radps = JointVector::Zero();
  Quat imu_orientation = Quat::Identity();         // world <- torso
  Vec3 imu_angular_velocity_radps = Vec3::Zero();  // in the torso frame
};

struct FootContact {
  bool in_contact = false;      // a pad carries load in the last substep
  double normal_force_N = 0.0;  // total pad normal force of the last substep
  int pads_in_contact = 0;
};

enum class FallReason : int { None = 0, TorsoTooLow, PitchLimit, NonFootContact };
const char* fall_reason_name(FallReason reason) noexcept;

struct FallStatus {
  bool fallen = false;
  FallReason reason = FallReason::None;
  double time_s = 0.0;
  int body = -1;  // for NonFootContact: the phasesync::Body that touched the ground
};

// Everything of the last control step, per substep (for torque-limit checks, power, plots).
struct StepRecord {
  JointVector q_des = JointVector::Zero();
  std::array<JointVector, kSubsteps> commanded_torque_Nm{};  // PD output before the envelope
  std::array<JointVector, kSubsteps> torque_Nm{};            // applied (clipped) torque
  std::array<JointVector, kSubsteps> position_rad{};         // joint state the PD used
  std::array<JointVector, kSubsteps> velocity_radps{};
  std::array<std::array<double, 2>, kSubsteps> foot_normal_force_N{};  // after each substep
};

// A full initial state for reset().
struct InitialState {
  RootState root{};
  JointVector q = JointVector::Zero();
  JointVector qd = JointVector::Zero();
};

class ExoSim {
 public:
  explicit ExoSim(const SimConfig& config = SimConfig{});
  ~ExoSim();
  ExoSim(ExoSim&&) noexcept;
  ExoSim& operator=(ExoSim&&) noexcept;
  ExoSim(const ExoSim&) = delete;
  ExoSim& operator=(const ExoSim&) = delete;

  const SimConfig& config() const noexcept;
  const Model& model() const noexcept;

  // --- Episodes ---------------------------------------------------------------------------------
  // Reseeds the randomization stream (the constructor seeds with config.seed).
  void seed(std::uint64_t seed) noexcept;
  // Starts an episode in the given state: rebuilds the Bullet world (no contact caches or warm
  // starts survive), samples the episode's randomization, sets time to 0, clears the fall status
  // and resets the torque capability to 1. Joint angles are used as given (not clamped).
  void reset(const RootState& root, const JointVector& q, const JointVector& qd);
  void reset(const InitialState& state) { reset(state.root, state.q, state.qd); }
  // Standing start: neutral pose, feet flat on the ground, at rest.
  void reset_standing();

  // --- Control ----------------------------------------------------------------------------------
  // One 60 Hz control step (kSubsteps physics steps) tracking the joint targets q_des.
  void step(const JointVector& q_des);
  // Torque capability per joint (actuator derating), clamped to [0, 1]; scales the envelope.
  void set_torque_capability(const JointVector& scale) noexcept;
  const JointVector& torque_capability() const noexcept;
  // An impulse (world frame, N s) on the torso COM, spread over the next control step.
  void apply_push(const Vec3& impulse_Ns) noexcept;
  // Switches or retunes the harness at run time (takes effect at the next substep).
  void set_harness(const HarnessConfig& harness) noexcept;

  // --- True state -------------------------------------------------------------------------------
  double time_s() const noexcept;
  long step_count() const noexcept;
  JointVector joint_positions() const;
  JointVector joint_velocities() const;
  RootState root_state() const;
  BodyStates body_states() const;     // seven body frames at their proximal joints
  BodyState torso_state() const;      // body_states()[Torso]
  Quat imu_orientation() const;       // true world <- torso
  Vec3 imu_angular_velocity() const;  // true, torso frame
  std::array<FootContact, 2> foot_contacts() const noexcept;  // [Left, Right]
  const FallStatus& fall_status() const noexcept;
  bool fallen() const noexcept { return fall_status().fallen; }
  const StepRecord& last_step() const noexcept;
  const EpisodeParameters& episode_parameters() const noexcept;

  // --- Sensors (bias, noise, delay per the randomization) ----------------------------------------
  const SensorReading& sensors() const noexcept;

  // --- Introspection (tests, docs) ---------------------------------------------------------------
  std::array<double, phasesync::kNumBodies> bullet_body_masses() const;
  double bullet_virtual_mass_kg() const;
  // Effective inertia 1 / (M^-1)_jj of each actuated joint (free root, no contact), from Bullet's
  // articulated-body factorization of the last physics step; valid after one step().
  JointVector effective_joint_inertia() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Pitch psi of a rotation about +y (atan2 of the rotation matrix; exact for planar orientations).
double pitch_from_quaternion(const Quat& q) noexcept;
// The root (torso frame) state of a body state.
RootState root_state_from_torso(const BodyState& torso) noexcept;
// Straight-leg standing height of the torso frame above the soles.
double standing_height_m(const Model& model) noexcept;
// Moves the root vertically so that the lowest pad touches z = clearance_m.
RootState place_on_ground(const Model& model, RootState root, const JointVector& q,
                          double clearance_m = 0.0) noexcept;
// Initial state from a reference frame (how evaluations start a rollout): root x/z/pitch and their
// rates from the frame's torso body, q and qd from the frame; with put_on_ground the root is
// shifted vertically so the lowest pad just touches the ground.
InitialState initial_state_from_reference(const Model& model,
                                          const phasesync::ReferenceFrame<double>& frame,
                                          bool put_on_ground = true, double clearance_m = 0.0);

}  // namespace phasesync_sim
