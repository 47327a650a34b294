// ExoSim: the simulator's interface (episodes, control, state, sensors, introspection) on top of
// ExoSim::Impl, whose concerns live in exo_multibody, exo_randomization, exo_physics_step and
// exo_state. See exo_sim.hpp and docs/model.md.
#include "phasesync_sim/physics/exo_sim.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "exo_sim_impl.hpp"

namespace phasesync_sim {

using namespace exo_detail;

const char* fall_reason_name(FallReason reason) noexcept {
  switch (reason) {
    case FallReason::None:
      return "none";
    case FallReason::TorsoTooLow:
      return "torso_too_low";
    case FallReason::PitchLimit:
      return "pitch_limit";
    case FallReason::NonFootContact:
      return "non_foot_contact";
  }
  return "invalid";
}

double pitch_from_quaternion(const Quat& q) noexcept {
  const Eigen::Matrix3d r = q.normalized().toRotationMatrix();
  return std::atan2(r(0, 2), r(0, 0));
}

RootState root_state_from_torso(const BodyState& torso) noexcept {
  RootState root;
  root.x_m = torso.position_m.x();
  root.z_m = torso.position_m.z();
  root.pitch_rad = pitch_from_quaternion(torso.orientation);
  root.x_velocity_mps = torso.linear_velocity_mps.x();
  root.z_velocity_mps = torso.linear_velocity_mps.z();
  root.pitch_velocity_radps = torso.angular_velocity_radps.y();
  return root;
}

double standing_height_m(const Model& model) noexcept {
  return model.thigh_length_m + model.shank_length_m + model.ankle_height_m;
}

RootState place_on_ground(const Model& model, RootState root, const JointVector& q,
                          double clearance_m) noexcept {
  BodyStates bodies;
  phasesync::forward_kinematics(model, root, q, JointVector::Zero().eval(), bodies);
  const double sole = std::min(
      phasesync::foot_sole_height_m(model, bodies[phasesync::index(phasesync::Body::LeftFoot)]),
      phasesync::foot_sole_height_m(model, bodies[phasesync::index(phasesync::Body::RightFoot)]));
  root.z_m += clearance_m - sole;
  return root;
}

InitialState initial_state_from_reference(const Model& model,
                                          const phasesync::ReferenceFrame<double>& frame,
                                          bool put_on_ground, double clearance_m) {
  InitialState s;
  s.root = root_state_from_torso(frame.bodies[0]);
  s.q = frame.joint_position_rad;
  s.qd = frame.joint_velocity_radps;
  if (put_on_ground) s.root = place_on_ground(model, s.root, s.q, clearance_m);
  return s;
}

ExoSim::ExoSim(const SimConfig& config) : impl_(std::make_unique<Impl>(config)) {
  reset_standing();
}
ExoSim::~ExoSim() = default;
ExoSim::ExoSim(ExoSim&&) noexcept = default;
ExoSim& ExoSim::operator=(ExoSim&&) noexcept = default;

const SimConfig& ExoSim::config() const noexcept {
  return impl_->cfg;
}
const Model& ExoSim::model() const noexcept {
  return impl_->cfg.model;
}

void ExoSim::seed(std::uint64_t seed) noexcept {
  impl_->rng.reseed(seed);
}

void ExoSim::reset(const RootState& root, const JointVector& q, const JointVector& qd) {
  Impl& s = *impl_;
  s.sample_episode();
  s.build_world();
  s.set_state(root, q, qd);
  s.time_s = 0.0;
  s.steps = 0;
  s.capability = JointVector::Ones();
  s.pending_push_Ns.setZero();
  s.harness_x_anchor_m = root.x_m;
  s.fall = FallStatus{};
  s.feet = {};
  s.record.q_des = q;
  s.scan_contacts();
  s.check_falls();
  // The ring starts full of the initial reading, so a delayed sensor is defined from step 0.
  const SensorReading first = s.make_reading();
  s.sensor_ring.fill(first);
  s.sensor_head = 0;
}

void ExoSim::reset_standing() {
  const Model& m = impl_->cfg.model;
  RootState root;
  root = place_on_ground(m, root, m.neutral_pose_rad);
  reset(root, m.neutral_pose_rad, JointVector::Zero());
}

void ExoSim::step(const JointVector& q_des) {
  Impl& s = *impl_;
  const DomainRandomization& dr = s.cfg.randomization;
  if (dr.pushes && s.time_s >= s.next_random_push_s) {
    s.pending_push_Ns +=
        Vec3(s.rng.uniform(-dr.push_impulse_max_x_Ns, dr.push_impulse_max_x_Ns), 0.0,
             s.rng.uniform(-dr.push_impulse_max_z_Ns, dr.push_impulse_max_z_Ns));
    s.next_random_push_s += s.rng.uniform(dr.push_interval_min_s, dr.push_interval_max_s);
  }
  const Vec3 push_force = s.pending_push_Ns / kControlDt;
  s.pending_push_Ns.setZero();
  s.record.q_des = q_des;
  for (int k = 0; k < kSubsteps; ++k) s.substep(k, q_des, push_force);
  ++s.steps;
  s.push_reading();
}

void ExoSim::set_torque_capability(const JointVector& scale) noexcept {
  impl_->capability = scale.cwiseMax(0.0).cwiseMin(1.0);
}
const JointVector& ExoSim::torque_capability() const noexcept {
  return impl_->capability;
}
void ExoSim::apply_push(const Vec3& impulse_Ns) noexcept {
  impl_->pending_push_Ns += impulse_Ns;
}
void ExoSim::set_harness(const HarnessConfig& harness) noexcept {
  impl_->cfg.harness = harness;
}

double ExoSim::time_s() const noexcept {
  return impl_->time_s;
}
long ExoSim::step_count() const noexcept {
  return impl_->steps;
}
JointVector ExoSim::joint_positions() const {
  return impl_->q();
}
JointVector ExoSim::joint_velocities() const {
  return impl_->qd();
}
RootState ExoSim::root_state() const {
  return impl_->root();
}
BodyStates ExoSim::body_states() const {
  return impl_->bodies();
}
BodyState ExoSim::torso_state() const {
  return impl_->bodies()[0];
}
Quat ExoSim::imu_orientation() const {
  return torso_state().orientation;
}
Vec3 ExoSim::imu_angular_velocity() const {
  const BodyState t = torso_state();
  return t.orientation.conjugate() * t.angular_velocity_radps;
}
std::array<FootContact, 2> ExoSim::foot_contacts() const noexcept {
  return impl_->feet;
}
const FallStatus& ExoSim::fall_status() const noexcept {
  return impl_->fall;
}
const StepRecord& ExoSim::last_step() const noexcept {
  return impl_->record;
}
const EpisodeParameters& ExoSim::episode_parameters() const noexcept {
  return impl_->episode;
}
const SensorReading& ExoSim::sensors() const noexcept {
  return impl_->delayed_reading();
}

std::array<double, kNumBodies> ExoSim::bullet_body_masses() const {
  return impl_->engine->body_masses();
}
double ExoSim::bullet_virtual_mass_kg() const {
  return impl_->engine->virtual_mass_kg();
}

JointVector ExoSim::effective_joint_inertia() const {
  return impl_->engine->effective_joint_inertia();
}

}  // namespace phasesync_sim
