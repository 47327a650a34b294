// ExoSim model tests: masses, Bullet FK against the library FK, torque limits in every substep,
// harness standing, landing on the pads, stability of the PD gains, randomization and determinism.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "phasesync_sim/physics/exo_sim.hpp"

using namespace phasesync_sim;
using phasesync::Body;
using phasesync::index;
using phasesync::kNumBodies;
using phasesync::kNumJoints;

namespace {

const Model kModel;

// A gait-like joint oscillation at 1 Hz about the neutral pose.
JointVector gait_targets(const Model& m, int step) {
  const double ph = 2.0 * kPi * step * kControlDt;
  JointVector q = m.neutral_pose_rad;
  for (int s = 0; s < 2; ++s) {
    const double p = ph + s * kPi;
    q[0 + s] += 0.3 * std::sin(p);
    q[2 + s] += 0.3 * (1.0 - std::cos(p));
    q[4 + s] += 0.15 * std::sin(p);
  }
  return q;
}

// Independent statement of the documented envelope (not via actuator.hpp): table points per group.
double envelope_limit(int joint, double tau, double w) {
  const bool ankle = joint >= 4;
  const double stall = ankle ? 12.0 : 36.0, rated = ankle ? 3.5 : 10.0;
  const double w_rated = (ankle ? 250.0 : 50.0) * kPi / 30.0;
  const double w_free = (ankle ? 270.0 : 60.0) * kPi / 30.0;
  if (tau * w <= 0.0) return stall;
  const double a = std::abs(w);
  if (a >= w_free) return 0.0;
  if (a <= w_rated) return stall - (stall - rated) * a / w_rated;
  return rated * (w_free - a) / (w_free - w_rated);
}

SimConfig lifted_harness() {
  SimConfig cfg;
  cfg.harness.enabled = true;
  cfg.harness.weight_support_fraction = 1.0;
  cfg.harness.height_m = 1.2;  // feet 0.28 m above the ground
  return cfg;
}

bool same_bits(const JointVector& a, const JointVector& b) {
  return std::memcmp(a.data(), b.data(), sizeof(double) * kNumJoints) == 0;
}

}  // namespace

TEST_CASE("Bullet link masses add up to the model's", "[exo_sim]") {
  ExoSim sim;
  const auto masses = sim.bullet_body_masses();
  double sum = 0.0;
  for (int b = 0; b < kNumBodies; ++b) {
    CHECK(masses[static_cast<std::size_t>(b)] ==
          kModel.segments[static_cast<std::size_t>(b)].mass_kg);
    sum += masses[static_cast<std::size_t>(b)];
  }
  CHECK(sum == Approx(kModel.total_mass_kg()).epsilon(1e-14));
  CHECK(sum == Approx(19.8));
  // The two virtual root links are excluded above; they weigh 2e-4 kg together (1e-5 relative).
  CHECK(sim.bullet_virtual_mass_kg() <= 2e-4 + 1e-15);
}

TEST_CASE("Bullet FK agrees with phasesync::forward_kinematics at random states", "[exo_sim]") {
  for (const bool com_offset : {false, true}) {
    SimConfig cfg;
    cfg.randomization.torso_com_offset = com_offset;  // body frames must not move with the COM
    ExoSim sim(cfg);
    Rng rng(42);
    for (int trial = 0; trial < 50; ++trial) {
      RootState root;
      root.x_m = rng.uniform(-2.0, 2.0);
      root.z_m = rng.uniform(0.5, 1.5);
      root.pitch_rad = rng.uniform(-1.0, 1.0);
      root.x_velocity_mps = rng.uniform(-2.0, 2.0);
      root.z_velocity_mps = rng.uniform(-1.0, 1.0);
      root.pitch_velocity_radps = rng.uniform(-3.0, 3.0);
      JointVector q, qd;
      for (int j = 0; j < kNumJoints; ++j) {
        q[j] = rng.uniform(kModel.joint_lower_rad[j], kModel.joint_upper_rad[j]);
        qd[j] = rng.uniform(-6.0, 6.0);
      }
      sim.reset(root, q, qd);
      if (com_offset) CHECK(sim.episode_parameters().torso_com_offset_m.norm() > 0.0);
      BodyStates expected;
      phasesync::forward_kinematics(kModel, root, q, qd, expected);
      const BodyStates got = sim.body_states();
      for (int b = 0; b < kNumBodies; ++b) {
        const auto& e = expected[static_cast<std::size_t>(b)];
        const auto& g = got[static_cast<std::size_t>(b)];
        INFO("body " << phasesync::body_name(b) << " trial " << trial);
        CHECK((g.position_m - e.position_m).norm() < 1e-9);
        CHECK((g.orientation.toRotationMatrix() - e.orientation.toRotationMatrix()).norm() < 1e-9);
        CHECK((g.linear_velocity_mps - e.linear_velocity_mps).norm() < 1e-9);
        CHECK((g.angular_velocity_radps - e.angular_velocity_radps).norm() < 1e-9);
      }
      CHECK((sim.joint_positions() - q).norm() < 1e-12);
      CHECK((sim.joint_velocities() - qd).norm() < 1e-12);
      const RootState r = sim.root_state();
      CHECK(r.x_m == root.x_m);
      CHECK(r.pitch_velocity_radps == root.pitch_velocity_radps);
      const RootState r2 = root_state_from_torso(got[0]);
      CHECK(r2.pitch_rad == Approx(root.pitch_rad).margin(1e-12));
      CHECK(r2.z_velocity_mps == Approx(root.z_velocity_mps).margin(1e-12));
      // IMU: orientation world <- torso, rate in the torso frame (planar: +y).
      CHECK(sim.imu_angular_velocity().y() == Approx(root.pitch_velocity_radps).margin(1e-12));
      CHECK(pitch_from_quaternion(sim.imu_orientation()) == Approx(root.pitch_rad).margin(1e-12));
    }
  }
}

// body_states() is computed once per state and cached (exo_sim_impl.hpp): every read after a
// step or a reset must describe the state the simulator is in then, not an earlier one.
TEST_CASE("body states follow the state through steps and resets", "[exo_sim]") {
  SimConfig cfg;
  cfg.randomization.torso_com_offset = true;
  ExoSim sim(cfg);
  auto check_against_fk = [&](const std::string& when) {
    BodyStates expected;
    phasesync::forward_kinematics(kModel, sim.root_state(), sim.joint_positions(),
                                  sim.joint_velocities(), expected);
    const BodyStates got = sim.body_states();
    for (int b = 0; b < kNumBodies; ++b) {
      INFO(when << ", body " << phasesync::body_name(b));
      const auto i = static_cast<std::size_t>(b);
      CHECK((got[i].position_m - expected[i].position_m).norm() < 1e-9);
      CHECK((got[i].linear_velocity_mps - expected[i].linear_velocity_mps).norm() < 1e-9);
    }
    CHECK(sim.imu_angular_velocity().y() ==
          Approx(sim.root_state().pitch_velocity_radps).margin(1e-12));
  };
  for (int episode = 0; episode < 3; ++episode) {
    RootState root;
    root.x_m = 0.5 * episode;
    root.z_m = standing_height_m(kModel) + 0.01;
    root.x_velocity_mps = 0.3 * episode;
    sim.reset(root, kModel.neutral_pose_rad, JointVector::Zero());
    check_against_fk("after reset " + std::to_string(episode));
    const BodyStates first = sim.body_states();
    for (int i = 0; i < 40; ++i) {
      sim.step(gait_targets(kModel, i));
      check_against_fk("after step " + std::to_string(i));
    }
    CHECK(sim.body_states()[0].position_m != first[0].position_m);
  }
}

TEST_CASE("torque-speed limit holds in every substep of an aggressive rollout", "[exo_sim]") {
  for (const bool harness : {true, false}) {
    SimConfig cfg;
    cfg.harness.enabled = harness;
    ExoSim sim(cfg);
    int clipped = 0, motoring_fast = 0, braking_beyond_motoring = 0;
    double overshoot = 0.0;
    JointVector previous_velocity = sim.joint_velocities();
    for (int i = 0; i < 600; ++i) {
      // Bang-bang targets between the joint limits, switching every 10 steps, legs in antiphase.
      const bool up = (i / 10) % 2 == 0;
      JointVector q_des;
      for (int j = 0; j < kNumJoints; ++j) {
        const bool u = (j % 2 == 0) ? up : !up;
        q_des[j] = u ? kModel.joint_upper_rad[j] : kModel.joint_lower_rad[j];
      }
      sim.step(q_des);
      const StepRecord& rec = sim.last_step();
      // The PD of the first substep used the state the previous step ended in.
      CHECK(same_bits(rec.velocity_radps[0], previous_velocity));
      previous_velocity = sim.joint_velocities();
      for (int k = 0; k < kSubsteps; ++k) {
        const auto ks = static_cast<std::size_t>(k);
        for (int j = 0; j < kNumJoints; ++j) {
          const double tau = rec.torque_Nm[ks][j], w = rec.velocity_radps[ks][j];
          const double limit = envelope_limit(j, rec.commanded_torque_Nm[ks][j], w);
          REQUIRE(std::abs(tau) <= limit + 1e-12);
          if (std::abs(rec.commanded_torque_Nm[ks][j]) > limit) ++clipped;
          if (tau * w > 0.0 && std::abs(w) > (j >= 4 ? 250.0 : 50.0) * kPi / 30.0) ++motoring_fast;
          // Braking torque beyond what the module could give motoring at that speed.
          if (tau * w < 0.0 && std::abs(tau) > envelope_limit(j, -tau, w))
            ++braking_beyond_motoring;
          // (after a fall, ground impacts on the limbs may press joints past their stops)
          if (!sim.fallen())
            overshoot = std::max({overshoot, kModel.joint_lower_rad[j] - rec.position_rad[ks][j],
                                  rec.position_rad[ks][j] - kModel.joint_upper_rad[j]});
        }
      }
    }
    INFO("harness " << harness);
    CHECK(clipped > 100);      // the envelope really binds
    CHECK(motoring_fast > 0);  // including the velocity-dependent part of the curve
    CHECK(braking_beyond_motoring > 0);
    // ExoSim makes Bullet's limit rows speculative (exo_physics_step.cpp, update_joint_stops);
    // without that a joint hitting its stop at speed w would overshoot by up to w h (0.07-0.10 rad
    // measured).
    CHECK(overshoot < 0.02);
    WARN("largest joint-limit overshoot " << overshoot << " rad");
  }
}

TEST_CASE("harness mode: standing with q_des = neutral holds for 5 s", "[exo_sim]") {
  SimConfig cfg;
  cfg.harness.enabled = true;
  cfg.harness.weight_support_fraction = 0.5;
  ExoSim sim(cfg);
  for (int i = 0; i < 300; ++i) {
    sim.step(kModel.neutral_pose_rad);
    REQUIRE_FALSE(sim.fallen());
  }
  const RootState r = sim.root_state();
  CHECK(r.z_m == Approx(standing_height_m(kModel)).margin(0.02));
  CHECK(std::abs(r.pitch_rad) < 0.05);
  CHECK((sim.joint_positions() - kModel.neutral_pose_rad).cwiseAbs().maxCoeff() < 0.05);
  const auto feet = sim.foot_contacts();
  CHECK(feet[0].in_contact);
  CHECK(feet[1].in_contact);
  // Ground carries the weight the harness does not (half, here).
  const double weight = kModel.total_mass_kg() * 9.81;
  CHECK(feet[0].normal_force_N + feet[1].normal_force_N == Approx(0.5 * weight).epsilon(0.1));
}

TEST_CASE("free mode: dropped from 0.1 m the robot lands on its pads", "[exo_sim]") {
  ExoSim sim;
  const RootState root = place_on_ground(kModel, RootState{}, kModel.neutral_pose_rad, 0.10);
  sim.reset(root, kModel.neutral_pose_rad, JointVector::Zero());
  bool touched = false;
  for (int i = 0; i < 30; ++i) {  // 0.5 s: fall (0.14 s), impact, settle
    sim.step(kModel.neutral_pose_rad);
    REQUIRE(sim.fall_status().reason != FallReason::NonFootContact);
    touched = touched || sim.foot_contacts()[0].in_contact;
  }
  CHECK(touched);
  CHECK_FALSE(sim.fallen());
  const auto feet = sim.foot_contacts();
  CHECK(feet[0].in_contact);
  CHECK(feet[1].in_contact);
  CHECK(feet[0].normal_force_N + feet[1].normal_force_N ==
        Approx(kModel.total_mass_kg() * 9.81).epsilon(0.1));
  const BodyStates b = sim.body_states();
  for (const Body foot : {Body::LeftFoot, Body::RightFoot})
    CHECK(std::abs(phasesync::foot_sole_height_m(
              kModel, b[static_cast<std::size_t>(index(foot))])) < 0.005);
}

TEST_CASE("falls: torso contact, height and pitch limits", "[exo_sim]") {
  // Lying flat on the back, with the height and pitch limits switched off: only contact counts.
  SimConfig contact_only;
  contact_only.falls.min_torso_height_m = -1.0;
  contact_only.falls.max_abs_pitch_rad = 10.0;
  ExoSim sim(contact_only);
  RootState root;
  root.z_m = 0.08;  // torso box (0.18 m thick) lies on the ground
  root.pitch_rad = -1.5;
  sim.reset(root, kModel.neutral_pose_rad, JointVector::Zero());
  CHECK_FALSE(sim.fallen());
  sim.step(kModel.neutral_pose_rad);
  CHECK(sim.fall_status().reason == FallReason::NonFootContact);
  CHECK(sim.fall_status().body == index(Body::Torso));
  // Height and pitch limits are checked at reset too: a reset into a fallen state reports it.
  SimConfig cfg;
  cfg.falls.non_foot_contact = false;
  ExoSim low(cfg);
  root = RootState{};
  root.z_m = 0.45;
  low.reset(root, kModel.neutral_pose_rad, JointVector::Zero());
  CHECK(low.fall_status().reason == FallReason::TorsoTooLow);
  low.reset_standing();
  CHECK_FALSE(low.fallen());  // reset clears the status
  root.z_m = 1.5;
  root.pitch_rad = -0.9;
  low.reset(root, kModel.neutral_pose_rad, JointVector::Zero());
  CHECK(low.fall_status().reason == FallReason::PitchLimit);
  // Sticky: stepping on does not clear it.
  low.step(kModel.neutral_pose_rad);
  CHECK(low.fallen());
  CHECK(std::string(fall_reason_name(FallReason::PitchLimit)) == "pitch_limit");
}

TEST_CASE("PD gains satisfy the explicit-integration bound on the effective inertia", "[exo_sim]") {
  // docs/actuation.md: a = kd h / I <= 0.5 and b = kp h^2 / I <= 0.3 with I = 1 / (M^-1)_jj, the
  // smallest (swing leg, free root) effective inertia of each joint.
  ExoSim sim(lifted_harness());
  Rng rng(7);
  const PdGains g;
  const double h = kPhysicsDt;
  for (int trial = 0; trial < 20; ++trial) {
    JointVector q;
    for (int j = 0; j < kNumJoints; ++j)
      q[j] = rng.uniform(kModel.joint_lower_rad[j], kModel.joint_upper_rad[j]);
    RootState root;
    root.z_m = 1.2;
    sim.reset(root, q, JointVector::Zero());
    sim.step(q);
    const JointVector inertia = sim.effective_joint_inertia();
    for (int j = 0; j < kNumJoints; ++j) {
      INFO("joint " << phasesync::joint_name(j) << " I_eff " << inertia[j]);
      CHECK(g.kd(j) * h / inertia[j] <= 0.5);
      CHECK(g.kp(j) * h * h / inertia[j] <= 0.3);
    }
  }
}

TEST_CASE("swing-leg step response settles without substep chatter", "[exo_sim]") {
  ExoSim sim(lifted_harness());
  RootState root;
  root.z_m = 1.2;
  sim.reset(root, kModel.neutral_pose_rad, JointVector::Zero());
  JointVector target = kModel.neutral_pose_rad;
  target[index(phasesync::Joint::LeftAnkle)] = 0.2;
  target[index(phasesync::Joint::LeftKnee)] = 0.4;
  int sign_flips = 0;
  double last = 0.0;
  for (int i = 0; i < 60; ++i) {
    sim.step(target);
    for (int k = 0; k < kSubsteps; ++k) {
      const double w = sim.last_step().velocity_radps[static_cast<std::size_t>(k)][4];
      if (std::abs(w) > 0.05 && w * last < 0.0) ++sign_flips;
      if (std::abs(w) > 0.05) last = w;
    }
  }
  CHECK(sign_flips <= 4);  // a few overshoot reversals, no Nyquist-rate alternation
  CHECK(sim.joint_positions()[4] == Approx(0.2).margin(0.02));
  CHECK(sim.joint_positions()[2] == Approx(0.4).margin(0.03));
}

TEST_CASE("push impulse changes the linear momentum by exactly the impulse", "[exo_sim]") {
  ExoSim sim(lifted_harness());  // feet in the air; the harness acts only vertically and in pitch
  RootState root;
  root.z_m = 1.2;
  sim.reset(root, kModel.neutral_pose_rad, JointVector::Zero());
  auto momentum_x = [&]() {
    const BodyStates b = sim.body_states();
    double p = 0.0;
    for (int i = 0; i < kNumBodies; ++i) {
      const auto& s = b[static_cast<std::size_t>(i)];
      const Vec3 r = s.orientation * kModel.segments[static_cast<std::size_t>(i)].com_m;
      p += kModel.segments[static_cast<std::size_t>(i)].mass_kg *
           (s.linear_velocity_mps + s.angular_velocity_radps.cross(r)).x();
    }
    return p;
  };
  sim.step(kModel.neutral_pose_rad);
  const double before = momentum_x();
  sim.apply_push(Vec3(10.0, 0.0, 0.0));
  sim.step(kModel.neutral_pose_rad);
  CHECK(momentum_x() - before == Approx(10.0).margin(2e-3));
}

TEST_CASE("randomization is off by default and sensors then equal the true state", "[exo_sim]") {
  const SimConfig cfg;
  const DomainRandomization& dr = cfg.randomization;
  CHECK_FALSE((dr.friction || dr.restitution || dr.torso_com_offset || dr.motor_zero_offset ||
               dr.pushes || dr.imu_bias || dr.imu_noise || dr.encoder_bias || dr.encoder_noise ||
               dr.sensing_delay));
  CHECK_FALSE(cfg.harness.enabled);
  ExoSim sim(cfg);
  const EpisodeParameters& e = sim.episode_parameters();
  CHECK(e.coulomb_friction == cfg.ground.friction);
  CHECK(e.restitution == 0.0);
  CHECK(e.torso_com_offset_m.isZero());
  CHECK(e.motor_zero_offset_rad.isZero());
  CHECK(e.sensing_delay_steps == 0);
  for (int i = 0; i < 10; ++i) {
    sim.step(gait_targets(kModel, i));
    CHECK(same_bits(sim.sensors().joint_position_rad, sim.joint_positions()));
    CHECK(same_bits(sim.sensors().joint_velocity_radps, sim.joint_velocities()));
    CHECK(sim.sensors().imu_orientation.coeffs() == sim.imu_orientation().coeffs());
    CHECK(sim.sensors().imu_angular_velocity_radps == sim.imu_angular_velocity());
  }
}

TEST_CASE("randomization ranges and sensing delay", "[exo_sim]") {
  SimConfig cfg;
  cfg.randomization.enable_all();
  ExoSim sim(cfg);
  bool seen_delay[3] = {false, false, false};
  for (int episode = 0; episode < 40; ++episode) {
    sim.reset_standing();
    const EpisodeParameters& e = sim.episode_parameters();
    CHECK(e.static_friction >= 0.60);
    CHECK(e.static_friction <= 1.40);
    CHECK(e.dynamic_friction >= 0.50);
    CHECK(e.dynamic_friction <= 1.20);
    CHECK(e.coulomb_friction == std::min(e.static_friction, e.dynamic_friction));
    CHECK(e.restitution >= 0.0);
    CHECK(e.restitution <= 0.10);
    CHECK(e.sensing_delay_steps >= 0);
    CHECK(e.sensing_delay_steps <= 2);
    seen_delay[e.sensing_delay_steps] = true;
  }
  CHECK((seen_delay[0] && seen_delay[1] && seen_delay[2]));

  // Delay alone: the reading is the true encoder state of `delay` steps ago.
  SimConfig only_delay;
  only_delay.randomization.sensing_delay = true;
  ExoSim d(only_delay);
  while (d.episode_parameters().sensing_delay_steps != 2) d.reset_standing();
  std::vector<JointVector> history{d.joint_positions()};
  for (int i = 0; i < 8; ++i) {
    d.step(gait_targets(kModel, i));
    history.push_back(d.joint_positions());
    const std::size_t lag = history.size() >= 3 ? history.size() - 3 : 0;
    CHECK(same_bits(d.sensors().joint_position_rad, history[lag]));
  }
}

TEST_CASE("determinism: the same seed gives bit-identical rollouts, also after reset",
          "[exo_sim]") {
  SimConfig cfg;
  cfg.randomization.enable_all();
  cfg.randomization.push_interval_min_s = 0.3;  // several pushes within the rollout
  cfg.randomization.push_interval_max_s = 0.6;
  cfg.harness.enabled = true;
  cfg.seed = 1234;
  auto rollout = [&](ExoSim& sim, std::vector<double>& trace) {
    for (int i = 0; i < 180; ++i) {
      sim.step(gait_targets(kModel, i));
      const JointVector q = sim.joint_positions(), qd = sim.joint_velocities();
      const RootState r = sim.root_state();
      trace.insert(trace.end(), q.data(), q.data() + kNumJoints);
      trace.insert(trace.end(), qd.data(), qd.data() + kNumJoints);
      trace.insert(trace.end(), {r.x_m, r.z_m, r.pitch_rad, r.x_velocity_mps});
      const SensorReading& s = sim.sensors();
      trace.insert(trace.end(), s.joint_position_rad.data(), s.joint_position_rad.data() + 6);
      trace.push_back(s.imu_angular_velocity_radps.y());
      const StepRecord& rec = sim.last_step();
      for (const auto& t : rec.torque_Nm) trace.insert(trace.end(), t.data(), t.data() + 6);
    }
  };
  std::vector<double> a, b, c, d;
  ExoSim s1(cfg), s2(cfg);
  rollout(s1, a);
  rollout(s2, b);
  REQUIRE(a.size() == b.size());
  CHECK(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
  // Reseed + reset after an episode reproduces a fresh simulator exactly.
  s1.seed(cfg.seed);
  s1.reset_standing();
  rollout(s1, c);
  CHECK(std::memcmp(a.data(), c.data(), a.size() * sizeof(double)) == 0);
  // Another seed gives another episode.
  SimConfig other = cfg;
  other.seed = 99;
  ExoSim s3(other);
  rollout(s3, d);
  CHECK(std::memcmp(a.data(), d.data(), a.size() * sizeof(double)) != 0);
}

TEST_CASE("initial state from a reference frame", "[exo_sim]") {
  phasesync::ReferenceFrame<double> frame;
  RootState root;
  root.x_m = 0.3;
  root.z_m = 1.0;
  root.pitch_rad = 0.1;
  root.x_velocity_mps = 1.1;
  frame.joint_position_rad << 0.4, -0.1, 0.3, 0.1, 0.05, -0.1;
  frame.joint_velocity_radps << 1.0, -1.0, 2.0, 0.5, 0.0, 0.3;
  phasesync::forward_kinematics(kModel, root, frame.joint_position_rad, frame.joint_velocity_radps,
                                frame.bodies);
  const InitialState s = initial_state_from_reference(kModel, frame);
  CHECK(s.root.x_m == Approx(0.3));
  CHECK(s.root.pitch_rad == Approx(0.1));
  CHECK(s.root.x_velocity_mps == Approx(1.1));
  CHECK(s.q == frame.joint_position_rad);
  ExoSim sim;
  sim.reset(s);
  const BodyStates b = sim.body_states();
  const double sole = std::min(
      phasesync::foot_sole_height_m(kModel, b[static_cast<std::size_t>(index(Body::LeftFoot))]),
      phasesync::foot_sole_height_m(kModel, b[static_cast<std::size_t>(index(Body::RightFoot))]));
  CHECK(sole == Approx(0.0).margin(1e-12));
}

TEST_CASE("instances on separate threads reproduce sequential runs", "[exo_sim]") {
  auto rollout = [](std::uint64_t seed) {
    SimConfig cfg;
    cfg.seed = seed;
    cfg.randomization.enable_all();
    cfg.harness.enabled = true;
    ExoSim sim(cfg);
    std::vector<double> trace;
    for (int i = 0; i < 240; ++i) {
      sim.step(gait_targets(kModel, i));
      const JointVector q = sim.joint_positions();
      trace.insert(trace.end(), q.data(), q.data() + kNumJoints);
    }
    return trace;
  };
  const std::vector<double> a = rollout(1), b = rollout(2);
  std::vector<double> ta, tb;
  std::thread t1([&] { ta = rollout(1); });
  std::thread t2([&] { tb = rollout(2); });
  t1.join();
  t2.join();
  CHECK(std::memcmp(a.data(), ta.data(), a.size() * sizeof(double)) == 0);
  CHECK(std::memcmp(b.data(), tb.data(), b.size() * sizeof(double)) == 0);
}
