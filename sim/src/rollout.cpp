#include "phasesync_sim/rollout.hpp"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <memory>
#include <stdexcept>

#include "phasesync/actor_observation.hpp"
#include "phasesync/circular_phase.hpp"
#include "phasesync/frame_query.hpp"
#include "phasesync/gait_controller.hpp"
#include "phasesync_sim/hip_phase_observer.hpp"

namespace phasesync_sim {

namespace {

using phasesync::index;
using phasesync::Joint;
constexpr double kRadToDeg = 180.0 / kPi;

// Running sums for RMSE and Pearson correlation of one signal pair.
struct PairStats {
  long n = 0;
  double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0, see = 0;
  void add(double x, double y) {
    ++n;
    sx += x;
    sy += y;
    sxx += x * x;
    syy += y * y;
    sxy += x * y;
    see += (x - y) * (x - y);
  }
  double rmse() const { return n ? std::sqrt(see / double(n)) : 0.0; }
  double correlation() const {
    if (n < 2) return 0.0;
    const double cov = sxy - sx * sy / double(n);
    const double vx = sxx - sx * sx / double(n);
    const double vy = syy - sy * sy / double(n);
    return (vx > 0 && vy > 0) ? cov / std::sqrt(vx * vy) : 0.0;
  }
};

// RMSE over both sides of a joint group, in degrees.
struct GroupStats {
  PairStats side[2];
  void add(const JointVector& robot, const JointVector& ref, phasesync::JointGroup g) {
    for (int s = 0; s < 2; ++s) {
      const int j = phasesync::joint_index(g, phasesync::Side(s));
      side[s].add(robot[j], ref[j]);
    }
  }
  double rmse_deg() const {
    const long n = side[0].n + side[1].n;
    return n ? std::sqrt((side[0].see + side[1].see) / double(n)) * kRadToDeg : 0.0;
  }
  double correlation() const { return 0.5 * (side[0].correlation() + side[1].correlation()); }
};

}  // namespace

RolloutResult run_rollout(const phasesync::MotionBankView<double>& bank, Policy& policy,
                          const RolloutConfig& cfg) {
  using Sync = phasesync::PhaseSynchronizer<double>;
  if (const phasesync::Validation v = Sync::validate(bank, cfg.synchronizer); !v) {
    throw std::invalid_argument(std::string("rollout: ") + v.message);
  }
  if (!bank.has_variant(cfg.variant)) throw std::invalid_argument("rollout: variant out of range");
  if (!(cfg.duration_s > 0) || !(cfg.warmup_s >= 0) || !(cfg.cadence.initial > 0) ||
      !(cfg.cadence.after > 0)) {
    throw std::invalid_argument("rollout: durations and cadences must be positive");
  }

  RolloutResult result;
  result.config = cfg;
  RolloutMetrics& m = result.metrics;
  std::vector<RolloutSample>& samples = result.samples;

  const int n = bank.frames_per_cycle();
  const double f_nominal = bank.nominal_cycle_frequency_hz();
  const double dt = kControlDt;
  const long onset_step = std::lround(cfg.warmup_s / dt);
  const long total_steps = onset_step + std::lround(cfg.duration_s / dt);
  const double eval_start_s = cfg.warmup_s + cfg.stats_skip_s;
  const double eval_end_s = cfg.warmup_s + cfg.duration_s;

  ExoSim sim(cfg.sim);
  const Model& model = sim.model();
  {
    phasesync::ReferenceFrame<double> f0;
    phasesync::query_frame(bank, cfg.variant,
                           phasesync::PhaseCursor<double>::from_phase(cfg.start_phase_cycles, n),
                           cfg.cadence.at(0.0), f0);
    sim.reset(initial_state_from_reference(model, f0, true));
  }
  // The library's whole control step (gait_controller.hpp) drives the policy: synchronizer,
  // observation, actor, Eq. 7. init() also resets the policy's recurrent state.
  PolicyActor actor(policy);
  phasesync::GaitController<double, PolicyActor> control;
  const Sync& sync = control.synchronizer();

  // Warm-up: FC continuation with aligned clocks; the rule under test from the onset on.
  auto start_rule = [&](double delivered_phase, double cadence) {
    phasesync::SynchronizerConfig<double> c = cfg.synchronizer;
    c.initial_phase_cycles = delivered_phase;
    c.initial_cadence_scale = cadence;
    control.synchronizer().init(bank, c);  // the policy and a_{t-1} carry on
  };
  double human_unwrapped = cfg.start_phase_cycles;
  {
    phasesync::GaitControllerConfig<double> warm;
    warm.synchronizer = cfg.synchronizer;
    warm.synchronizer.rate.rule = phasesync::RateRule::FixedClock;
    warm.synchronizer.initial_phase_cycles = cfg.start_phase_cycles;
    warm.synchronizer.initial_cadence_scale = cfg.cadence.at(0.0);
    warm.joint_targets = phasesync::JointTargetMap<double>::from_model(model);
    if (const phasesync::Result r = control.init(bank, warm, &actor); phasesync::is_error(r)) {
      throw std::invalid_argument(std::string("rollout: control step init failed: ") +
                                  phasesync::to_string(r));
    }
  }
  phasesync::PhaseUnwrapper<double> delivered_unwrap;
  delivered_unwrap.update(cfg.start_phase_cycles);
  HipPhaseObserver observer(bank, cfg.variant);

  phasesync::GaitControllerInput<double> in;
  phasesync::GaitControllerOutput<double> step_out;
  const phasesync::SynchronizerOutput<double>& out = step_out.reference;
  phasesync::CircularErrorStats<double> phase_all, phase_steady, estimate_error;
  long estimate_valid_steps = 0;
  PairStats reconstructed_hip;
  std::unique_ptr<SensedHuman> sensed;
  double sensed_cadence = cfg.cadence.after;
  if (cfg.human_sensing.enabled) {
    // The kinematic human's phase equals the rollout's human clock from the onset on (shift and
    // offset included), so it never jumps (human_sensing.hpp).
    sensed = std::make_unique<SensedHuman>(
        cfg.human_sensing, cfg.variant,
        cfg.start_phase_cycles + cfg.onset_common_shift_cycles + cfg.onset_human_offset_cycles,
        cfg.cadence.initial, cfg.cadence.after, cfg.cadence.step_time_s,
        double(total_steps) * dt + 1.0, cfg.sim.seed ^ 0x5eed5e45ULL);
  }
  GroupStats to_ref[3], to_human_hip, acq_hip;
  double hip_min[2][2] = {{1e9, 1e9}, {1e9, 1e9}}, hip_max[2][2] = {{-1e9, -1e9}, {-1e9, -1e9}};
  long jumps_at_onset = 0, backward_at_onset = 0;
  double last_phi_r = std::numeric_limits<double>::quiet_NaN();

  for (long k = 0; k < total_steps; ++k) {
    const double t = double(k) * dt;
    const double cadence = cfg.cadence.at(t);
    if (k == onset_step) {
      const double phi_d = onset_step > 0 ? sync.cursor().phase_cycles(n) : cfg.start_phase_cycles;
      start_rule(phasesync::wrap_unit_cycles(phi_d + cfg.onset_common_shift_cycles), cadence);
      human_unwrapped += cfg.onset_common_shift_cycles + cfg.onset_human_offset_cycles;
      jumps_at_onset = 0;
      backward_at_onset = 0;
    }
    const bool after_onset = k >= onset_step;

    const SensorReading& sensors = sim.sensors();
    phasesync::HumanPhaseSample<double>& human = in.human;
    human.phase_cycles = phasesync::wrap_unit_cycles(human_unwrapped);
    human.valid = true;
    human.cadence_scale = cadence;
    HumanPhaseEstimate estimate;
    if (sensed) {
      estimate = sensed->update(t);
      if (after_onset) {
        human_unwrapped = estimate.true_phase_unwrapped;  // the truth, for the metrics
        human.phase_cycles = estimate.phase_cycles;
        human.valid = estimate.valid;
        // While invalid the synchronizer holds its last cadence anyway; keep the input legal.
        if (estimate.valid && estimate.cadence_scale > 0) sensed_cadence = estimate.cadence_scale;
        human.cadence_scale = sensed_cadence;
      }
    }
    in.variant = cfg.variant;
    in.sensors.torso_orientation = sensors.imu_orientation;
    in.sensors.torso_angular_velocity_radps = sensors.imu_angular_velocity_radps;
    in.sensors.joint_position_rad = sensors.joint_position_rad;
    in.sensors.joint_velocity_radps = sensors.joint_velocity_radps;
    in.dt_s = dt;
    JointVector action = JointVector::Zero();
    JointVector joint_target_rad;
    if (!phasesync::is_error(control.step(in, step_out))) {
      action = step_out.action;
      joint_target_rad = step_out.joint_target_rad;
    } else {
      // A synchronizer error ends the rollout. An observation or policy failure changed nothing
      // in the controller: the rollout's fallback is the neutral pose (a = 0) with the reference
      // clock running on.
      const phasesync::Result r =
          control.synchronizer().step(phasesync::synchronizer_input(in), step_out.reference);
      if (phasesync::is_error(r)) {
        throw std::runtime_error(std::string("rollout: synchronizer step failed: ") +
                                 phasesync::to_string(r));
      }
      ++m.policy_failures;
      control.set_previous_action(action);
      joint_target_rad = control.joint_targets(action);
    }
    const double delivered_unwrapped = delivered_unwrap.update(out.delivered_phase_cycles);

    // Sample the true state at time t, the instant the reference frame refers to.
    RolloutSample s;
    s.time_s = t;
    s.human_phase = phasesync::wrap_unit_cycles(human_unwrapped);
    s.estimated_human_phase = human.phase_cycles;
    s.human_phase_valid = human.valid;
    s.delivered_phase = out.delivered_phase_cycles;
    s.robot_phase_adapter = out.robot_phase_cycles;
    s.delta = out.delta;
    s.human_error = out.human_error_cycles;
    s.filtered_robot_error = out.filtered_robot_error_cycles;
    s.lag_cycles = human_unwrapped - delivered_unwrapped;
    s.jumped = out.jumped;
    s.q_robot = sim.joint_positions();
    s.q_ref = out.current.joint_position_rad;
    JointVector qd_unused;
    phasesync::interpolate_joints(bank, cfg.variant, s.human_phase * n, cadence, s.q_human,
                                  qd_unused);
    s.action = action;
    const RootState root = sim.root_state();
    s.torso_x_m = root.x_m;
    s.torso_z_m = root.z_m;
    s.torso_pitch_rad = root.pitch_rad;
    observer.push(s.q_robot[index(Joint::LeftHip)], s.q_robot[index(Joint::RightHip)]);
    // The observer only feeds the statistics; a whole-cycle search once a second keeps the
    // tracking search (around the previous estimate) honest.
    double phi_r = std::numeric_limits<double>::quiet_NaN();
    bool have_phase = false;
    if (cfg.observe_robot_phase) {
      const bool full = !std::isfinite(last_phi_r) || k % 60 == 0;
      have_phase = observer.estimate(cadence * f_nominal, dt, phi_r, full ? nullptr : &last_phi_r);
      last_phi_r = have_phase ? phi_r : std::numeric_limits<double>::quiet_NaN();
    }
    s.robot_phase_observer = phi_r;

    if (after_onset && out.jumped) {
      ++jumps_at_onset;
      if (out.jump_cycles < 0) ++backward_at_onset;
    }
    s.evaluating = t >= eval_start_s && t < eval_end_s;
    if (s.evaluating) {
      ++m.evaluated_steps;
      if (have_phase) {
        phase_all.add(phi_r, s.human_phase);
        if (t >= eval_end_s - cfg.steady_window_s) phase_steady.add(phi_r, s.human_phase);
      }
      for (int g = 0; g < 3; ++g) to_ref[g].add(s.q_robot, s.q_ref, phasesync::JointGroup(g));
      to_human_hip.add(s.q_robot, s.q_human, phasesync::JointGroup::Hip);
      if (t < cfg.warmup_s + cfg.acquisition_window_s) {
        acq_hip.add(s.q_robot, s.q_ref, phasesync::JointGroup::Hip);
      }
      for (int side = 0; side < 2; ++side) {
        const int j = phasesync::joint_index(phasesync::JointGroup::Hip, phasesync::Side(side));
        hip_min[0][side] = std::min(hip_min[0][side], s.q_robot[j]);
        hip_max[0][side] = std::max(hip_max[0][side], s.q_robot[j]);
        hip_min[1][side] = std::min(hip_min[1][side], s.q_ref[j]);
        hip_max[1][side] = std::max(hip_max[1][side], s.q_ref[j]);
      }
      m.max_abs_delta = std::max(m.max_abs_delta, std::fabs(out.delta));
      if (sensed) {
        estimate_error.add(s.estimated_human_phase, s.human_phase);
        estimate_valid_steps += s.human_phase_valid ? 1 : 0;
        reconstructed_hip.add(estimate.reconstructed_hip_rad, estimate.true_hip_rad);
      }
    }

    // Actuator derating, then one control step of physics.
    if (cfg.derating.enabled) {
      const bool derated = t >= cfg.derating.start_s && t < cfg.derating.end_s;
      sim.set_torque_capability(derated ? cfg.derating.scale : JointVector::Constant(1.0));
      s.torque_capability = derated ? cfg.derating.scale.minCoeff() : 1.0;
    }
    sim.step(joint_target_rad);
    human_unwrapped += cadence * f_nominal * dt;
    samples.push_back(s);
    ++m.steps;
    m.final_lag_cycles = s.lag_cycles;
    if (sim.fallen()) {
      m.fell = true;
      m.fall_time_s = sim.fall_status().time_s;
      m.fall_reason = fall_reason_name(sim.fall_status().reason);
      break;
    }
  }

  m.completed = !m.fell && m.steps == total_steps;
  if (sensed && m.evaluated_steps > 0) {
    m.human_estimate_mae_deg = estimate_error.mae_deg();
    m.human_estimate_valid_fraction = double(estimate_valid_steps) / double(m.evaluated_steps);
    m.reconstructed_hip_rmse_deg = reconstructed_hip.rmse() * kRadToDeg;
  }
  m.phase_mae_deg = phase_all.mae_deg();
  m.steady_phase_mae_deg = phase_steady.mae_deg();
  m.hip_rmse_to_ref_deg = to_ref[0].rmse_deg();
  m.knee_rmse_to_ref_deg = to_ref[1].rmse_deg();
  m.ankle_rmse_to_ref_deg = to_ref[2].rmse_deg();
  m.hip_correlation = to_ref[0].correlation();
  m.knee_correlation = to_ref[1].correlation();
  m.ankle_correlation = to_ref[2].correlation();
  m.hip_rmse_to_human_deg = to_human_hip.rmse_deg();
  m.ref0to2s_hip_rmse_deg = acq_hip.rmse_deg();
  double ratio = 0;
  for (int side = 0; side < 2; ++side) {
    const double ref_pp = hip_max[1][side] - hip_min[1][side];
    ratio += ref_pp > 0 ? (hip_max[0][side] - hip_min[0][side]) / ref_pp : 0.0;
  }
  m.hip_amplitude_ratio = m.evaluated_steps > 0 ? 0.5 * ratio : 0.0;
  m.onset_jumps = jumps_at_onset;
  m.backward_jumps = backward_at_onset;
  if (!cfg.record) samples.clear();
  return result;
}

WindowMetrics window_metrics(const std::vector<RolloutSample>& samples, double t0_s, double t1_s) {
  WindowMetrics w;
  phasesync::CircularErrorStats<double> phase;
  GroupStats ref, human;
  for (const RolloutSample& s : samples) {
    if (s.time_s < t0_s || s.time_s >= t1_s) continue;
    ++w.samples;
    if (std::isfinite(s.robot_phase_observer)) phase.add(s.robot_phase_observer, s.human_phase);
    ref.add(s.q_robot, s.q_ref, phasesync::JointGroup::Hip);
    human.add(s.q_robot, s.q_human, phasesync::JointGroup::Hip);
  }
  w.phase_mae_deg = phase.mae_deg();
  w.hip_rmse_to_ref_deg = ref.rmse_deg();
  w.hip_rmse_to_human_deg = human.rmse_deg();
  return w;
}

void write_rollout_csv(const std::string& path, const RolloutResult& result) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot write " + path);
  f << std::setprecision(9);
  f << "time_s,human_phase,delivered_phase,robot_phase_observer,robot_phase_adapter,delta,"
       "human_error,filtered_robot_error,lag_cycles,jumped,evaluating,torque_capability,"
       "torso_x_m,torso_z_m,torso_pitch_deg";
  const char* kinds[4] = {"robot", "ref", "human", "action"};
  for (const char* kind : kinds) {
    for (int j = 0; j < phasesync::kNumJoints; ++j) {
      f << ',' << kind << '_' << phasesync::joint_name(j) << (kind[0] == 'a' ? "" : "_deg");
    }
  }
  f << ",estimated_human_phase,human_phase_valid\n";
  for (const RolloutSample& s : result.samples) {
    f << s.time_s << ',' << s.human_phase << ',' << s.delivered_phase << ','
      << s.robot_phase_observer << ',' << s.robot_phase_adapter << ',' << s.delta << ','
      << s.human_error << ',' << s.filtered_robot_error << ',' << s.lag_cycles << ','
      << int(s.jumped) << ',' << int(s.evaluating) << ',' << s.torque_capability << ','
      << s.torso_x_m << ',' << s.torso_z_m << ',' << s.torso_pitch_rad * kRadToDeg;
    const JointVector* vecs[4] = {&s.q_robot, &s.q_ref, &s.q_human, &s.action};
    for (int v = 0; v < 4; ++v) {
      for (int j = 0; j < phasesync::kNumJoints; ++j) {
        f << ',' << (*vecs[v])[j] * (v < 3 ? kRadToDeg : 1.0);
      }
    }
    f << ',' << s.estimated_human_phase << ',' << int(s.human_phase_valid) << '\n';
  }
}

}  // namespace phasesync_sim
