// Engine parity (docs/engines.md): the conventions a second physics engine gets wrong (joint and
// actuator order, axis signs and quaternion order, the PD and its torque-speed clip, initial
// penetration, dt and gravity, the harness rig), checked in every engine this build has. Each
// test compares an engine with the library or with physics, not with the other engine, so a wrong
// convention in either fails it.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "phasesync_sim/common/paper_bank.hpp"
#include "phasesync_sim/common/random.hpp"
#include "phasesync_sim/control/policy.hpp"
#include "phasesync_sim/physics/exo_sim.hpp"
#include "phasesync_sim/rollout/rollout.hpp"

using namespace phasesync_sim;
using phasesync::kNumBodies;
using phasesync::kNumJoints;

namespace {

const Model kModel;
constexpr double kG = 9.81;

std::vector<Engine> engines() {
  std::vector<Engine> out;
  for (Engine e : kEngines)
    if (engine_available(e)) out.push_back(e);
  return out;
}

SimConfig config_for(Engine engine) {
  SimConfig cfg;
  cfg.engine = engine;
  return cfg;
}

// Feet 0.28 m above the ground, the body carried by the rig: the joints move free of contact.
SimConfig lifted(Engine engine) {
  SimConfig cfg = config_for(engine);
  cfg.harness.enabled = true;
  cfg.harness.height_m = 1.2;
  cfg.harness.fore_aft_stiffness_N_per_m = 3000.0;
  cfg.harness.fore_aft_damping_Ns_per_m = 300.0;
  return cfg;
}

}  // namespace

TEST_CASE("engine names parse back and a wrong name is refused", "[engine_parity]") {
  for (Engine e : kEngines) CHECK(parse_engine(engine_name(e)) == e);
  CHECK_FALSE(parse_engine("Bullet").has_value());
  CHECK_FALSE(parse_engine("mujoco2").has_value());
  CHECK_FALSE(parse_engine("").has_value());
  CHECK(engine_available(Engine::Bullet));
  CHECK(SimConfig{}.engine == Engine::Bullet);
}

TEST_CASE("every engine's body frames are the library's FK (axes, order, quaternions)",
          "[engine_parity]") {
  for (Engine engine : engines()) {
    ExoSim sim(config_for(engine));
    Rng rng(7);
    for (int trial = 0; trial < 20; ++trial) {
      RootState root;
      root.x_m = rng.uniform(-1.0, 1.0);
      root.z_m = rng.uniform(1.0, 1.5);  // clear of the ground
      root.pitch_rad = rng.uniform(-0.7, 0.7);
      root.x_velocity_mps = rng.uniform(-1.0, 1.0);
      root.z_velocity_mps = rng.uniform(-1.0, 1.0);
      root.pitch_velocity_radps = rng.uniform(-2.0, 2.0);
      JointVector q, qd;
      for (int j = 0; j < kNumJoints; ++j) {
        q[j] = rng.uniform(kModel.joint_lower_rad[j], kModel.joint_upper_rad[j]);
        qd[j] = rng.uniform(-4.0, 4.0);
      }
      sim.reset(root, q, qd);
      BodyStates expected;
      phasesync::forward_kinematics(kModel, root, q, qd, expected);
      const BodyStates got = sim.body_states();
      for (int b = 0; b < kNumBodies; ++b) {
        const auto& e = expected[static_cast<std::size_t>(b)];
        const auto& g = got[static_cast<std::size_t>(b)];
        INFO(engine_name(engine) << " body " << phasesync::body_name(b) << " trial " << trial);
        CHECK((g.position_m - e.position_m).norm() < 1e-9);
        // Quaternions compared as rotations and as coefficients (sign-fixed): a w-x-y-z read
        // as x-y-z-w is a different rotation.
        CHECK((g.orientation.toRotationMatrix() - e.orientation.toRotationMatrix()).norm() < 1e-9);
        CHECK(std::abs(std::abs(g.orientation.dot(e.orientation)) - 1.0) < 1e-9);
        CHECK((g.linear_velocity_mps - e.linear_velocity_mps).norm() < 1e-9);
        CHECK((g.angular_velocity_radps - e.angular_velocity_radps).norm() < 1e-9);
      }
      CHECK(pitch_from_quaternion(sim.imu_orientation()) == Approx(root.pitch_rad).margin(1e-9));
      CHECK(sim.imu_angular_velocity().y() == Approx(root.pitch_velocity_radps).margin(1e-9));
    }
    const auto masses = sim.bullet_body_masses();
    for (int b = 0; b < kNumBodies; ++b)
      CHECK(masses[static_cast<std::size_t>(b)] ==
            Approx(kModel.segments[static_cast<std::size_t>(b)].mass_kg).epsilon(1e-12));
  }
}

TEST_CASE("commanding one joint moves that joint alone, the same way in every engine",
          "[engine_parity]") {
  for (Engine engine : engines()) {
    for (int j = 0; j < kNumJoints; ++j) {
      ExoSim sim(lifted(engine));
      RootState root;
      root.z_m = 1.2;
      sim.reset(root, kModel.neutral_pose_rad, JointVector::Zero());
      JointVector target = kModel.neutral_pose_rad;
      // Towards the middle of the joint's range, so the step stays inside the limits.
      const double mid = 0.5 * (kModel.joint_lower_rad[j] + kModel.joint_upper_rad[j]);
      const double delta = mid > target[j] ? 0.2 : -0.2;
      target[j] += delta;
      for (int s = 0; s < 30; ++s) sim.step(target);
      const JointVector moved = sim.joint_positions() - kModel.neutral_pose_rad;
      INFO(engine_name(engine) << " joint " << phasesync::joint_name(j) << " moved "
                               << moved.transpose());
      // The PD holds the others against the swing's reaction (a few hundredths of a radian); a
      // permuted actuator or a flipped axis moves another joint most, or this one backwards.
      CHECK(moved[j] * delta > 0.0);
      CHECK(std::abs(moved[j]) > 0.6 * std::abs(delta));
      for (int k = 0; k < kNumJoints; ++k)
        if (k != j) CHECK(std::abs(moved[k]) < 0.25 * std::abs(moved[j]));
    }
  }
}

TEST_CASE("the applied torques are the one shared PD and torque-speed clip of the state",
          "[engine_parity]") {
  for (Engine engine : engines()) {
    SimConfig cfg = lifted(engine);
    cfg.randomization.motor_zero_offset = true;  // the PD sees q + offset in every engine
    ExoSim sim(cfg);
    RootState root;
    root.z_m = 1.2;
    sim.reset(root, kModel.neutral_pose_rad, JointVector::Zero());
    JointVector capability = JointVector::Ones();
    capability[1] = 0.5;
    sim.set_torque_capability(capability);
    const JointVector offset = sim.episode_parameters().motor_zero_offset_rad;
    REQUIRE(offset.norm() > 0.0);
    long clipped = 0;
    for (int s = 0; s < 60; ++s) {
      // Large alternating targets drive the joints fast, into the envelope's motoring limit.
      JointVector target = kModel.neutral_pose_rad;
      for (int j = 0; j < kNumJoints; ++j) target[j] += (s / 10 % 2 ? 0.6 : -0.6);
      target = target.cwiseMax(kModel.joint_lower_rad).cwiseMin(kModel.joint_upper_rad);
      sim.step(target);
      const StepRecord& r = sim.last_step();
      for (int k = 0; k < kSubsteps; ++k) {
        const auto ks = static_cast<std::size_t>(k);
        const JointVector cmd =
            pd_torques(cfg.gains, target, r.position_rad[ks] + offset, r.velocity_radps[ks]);
        const JointVector tau = clip_joint_torques(kModel, cmd, r.velocity_radps[ks], capability);
        INFO(engine_name(engine) << " step " << s << " substep " << k);
        CHECK(r.commanded_torque_Nm[ks] == cmd);
        CHECK(r.torque_Nm[ks] == tau);
        clipped += (cmd - tau).cwiseAbs().maxCoeff() > 1e-9;
      }
    }
    INFO(engine_name(engine));
    CHECK(clipped > 10);  // the clip acted, so the check above covers it
  }
}

TEST_CASE("standing still on the pads: nothing starts in the ground, the pads carry the weight",
          "[engine_parity]") {
  for (Engine engine : engines()) {
    // The rig holds pitch and fore-aft only (no balance of its own with fixed targets), so all
    // the weight goes through the pads.
    SimConfig cfg = config_for(engine);
    cfg.harness.enabled = true;
    cfg.harness.weight_support_fraction = 0.0;
    cfg.harness.vertical_stiffness_N_per_m = 0.0;
    cfg.harness.vertical_damping_Ns_per_m = 0.0;
    cfg.harness.fore_aft_stiffness_N_per_m = 3000.0;
    cfg.harness.fore_aft_damping_Ns_per_m = 300.0;
    ExoSim sim(cfg);  // the constructor starts standing (reset_standing)
    const BodyStates start = sim.body_states();
    for (int b : {phasesync::index(phasesync::Body::LeftFoot),
                  phasesync::index(phasesync::Body::RightFoot)}) {
      INFO(engine_name(engine) << " foot " << b);
      CHECK(phasesync::foot_sole_height_m(kModel, start[static_cast<std::size_t>(b)]) >= -1e-12);
    }
    CHECK_FALSE(sim.fallen());
    const double weight = kModel.total_mass_kg() * kG;
    double force_sum = 0.0;
    int samples = 0;
    for (int s = 0; s < 120; ++s) {  // 2 s: settle for 1.5 s, then average the last 0.5 s
      sim.step(kModel.neutral_pose_rad);
      if (s < 90) continue;
      for (const auto& f : sim.last_step().foot_normal_force_N) {
        force_sum += f[0] + f[1];
        ++samples;
      }
    }
    const double mean = force_sum / samples;
    INFO(engine_name(engine) << " mean pad normal force " << mean << " N, weight " << weight);
    CHECK_FALSE(sim.fallen());
    CHECK(std::abs(mean - weight) < 0.01 * weight);
    CHECK(sim.root_state().z_m == Approx(standing_height_m(kModel)).margin(0.01));
    const auto feet = sim.foot_contacts();
    CHECK((feet[0].in_contact && feet[1].in_contact));
  }
}

// The contact a sweep varies reaches MuJoCo: standing on the pads, a softer solref (a longer time
// constant) lets them sink deeper, by about the ratio of the squared time constants (a spring of
// stiffness ~ 1 / timeconst^2 under the same weight), and a wider solimp transition deeper still.
TEST_CASE("MuJoCo's solref and solimp set the pads' contact", "[engine_parity]") {
  if (!engine_available(Engine::Mujoco)) return;
  const auto sink_m = [](const MujocoContact& contact) {
    SimConfig cfg = config_for(Engine::Mujoco);
    cfg.mujoco_contact = contact;
    cfg.harness.enabled = true;
    cfg.harness.weight_support_fraction = 0.0;
    cfg.harness.vertical_stiffness_N_per_m = 0.0;
    cfg.harness.vertical_damping_Ns_per_m = 0.0;
    ExoSim sim(cfg);
    for (int s = 0; s < 90; ++s) sim.step(kModel.neutral_pose_rad);
    const BodyStates bodies = sim.body_states();
    return -std::min(
        phasesync::foot_sole_height_m(kModel, bodies[phasesync::index(phasesync::Body::LeftFoot)]),
        phasesync::foot_sole_height_m(kModel,
                                      bodies[phasesync::index(phasesync::Body::RightFoot)]));
  };
  MujocoContact stiff, soft, wide;
  stiff.solref_timeconst_s = 0.01;
  soft.solref_timeconst_s = 0.04;
  wide.solimp_width_m = 0.01;
  const double d_stiff = sink_m(stiff), d_nominal = sink_m(MujocoContact{}), d_soft = sink_m(soft);
  INFO("sink stiff " << d_stiff << " m, nominal " << d_nominal << " m, soft " << d_soft << " m");
  CHECK(d_stiff > 0.0);
  CHECK(d_stiff < d_nominal);
  CHECK(d_nominal < d_soft);
  CHECK(d_soft / d_stiff > 4.0);  // (0.04 / 0.01)^2 = 16 for a pure spring; impedance blurs it
  CHECK(sink_m(wide) > d_nominal);
}

TEST_CASE("a body dropped from a height falls at g until it touches", "[engine_parity]") {
  for (Engine engine : engines()) {
    ExoSim sim(config_for(engine));
    const double clearance = 0.30;
    const RootState root = place_on_ground(kModel, RootState{}, kModel.neutral_pose_rad, clearance);
    sim.reset(root, kModel.neutral_pose_rad, JointVector::Zero());
    // 12 control steps = 48 substeps (0.2 s, 0.196 m) before the pads reach the ground at 0.247 s.
    const int steps = 12;
    for (int s = 0; s < steps; ++s) sim.step(kModel.neutral_pose_rad);
    const int n = steps * kSubsteps;
    const double t = n * kPhysicsDt;
    // Both engines integrate semi-implicitly (v then x), so after n substeps of h the drop is
    // g h^2 n (n + 1) / 2: g t^2 / 2 plus g h t / 2 (4 mm here).
    const double drop_discrete = kG * kPhysicsDt * kPhysicsDt * n * (n + 1) / 2.0;
    const RootState r = sim.root_state();
    INFO(engine_name(engine) << " drop " << root.z_m - r.z_m << " m, g t^2/2 " << 0.5 * kG * t * t);
    CHECK(root.z_m - r.z_m == Approx(drop_discrete).margin(1e-6));
    CHECK(std::abs((root.z_m - r.z_m) - 0.5 * kG * t * t) <= 0.5 * kG * kPhysicsDt * t + 1e-6);
    CHECK(r.z_velocity_mps == Approx(-kG * t).margin(1e-6));
    CHECK(std::abs(r.x_m) < 1e-9);
    CHECK(std::abs(r.pitch_rad) < 1e-9);
    const auto feet = sim.foot_contacts();
    CHECK_FALSE((feet[0].in_contact || feet[1].in_contact));
  }
}

TEST_CASE("the harness rig with the feed-through policy tracks the reference in every engine",
          "[engine_parity]") {
  static const auto bank = build_paper_bank();
  for (Engine engine : engines()) {
    RolloutConfig c;
    c.warmup_s = 1.0;
    c.duration_s = 3.0;
    c.steady_window_s = 2.0;
    c.synchronizer.rate.rule = phasesync::RateRule::HumanClockAnchored;
    c.sim.harness.enabled = true;
    c.sim.engine = engine;
    FeedThroughPolicy policy;
    const RolloutResult r = run_rollout(bank->view(), policy, c);
    INFO(engine_name(engine) << " hip " << r.metrics.hip_rmse_to_ref_deg << " knee "
                             << r.metrics.knee_rmse_to_ref_deg << " ankle "
                             << r.metrics.ankle_rmse_to_ref_deg << " deg");
    CHECK(r.metrics.completed);
    // The bound of docs/engines.md ("Parity rules"): a PD without feed-forward lags the
    // reference by about (kd qd + I qdd) / kp, 5-6 deg RMS at the hip and knee here; a wrong
    // convention (order, sign, dt, PD target) costs tens of degrees.
    CHECK(r.metrics.hip_rmse_to_ref_deg < 8.0);
    CHECK(r.metrics.knee_rmse_to_ref_deg < 8.0);
    CHECK(r.metrics.ankle_rmse_to_ref_deg < 8.0);
    CHECK(r.metrics.hip_correlation > 0.9);
  }
}
