#include "phasesync_sim/rollout/rollout.hpp"

#include <algorithm>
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
#include "phasesync_sim/common/sample_stats.hpp"
#include "phasesync_sim/faults/fault_injector.hpp"
#include "phasesync_sim/rollout/hip_phase_observer.hpp"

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
  double rmse() const { return rms_over(see, double(n)); }
  double correlation() const {
    if (n < 2) return kNoSamples;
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
    return rms_over(side[0].see + side[1].see, double(n)) * kRadToDeg;
  }
  double correlation() const { return 0.5 * (side[0].correlation() + side[1].correlation()); }
};

using Sync = phasesync::PhaseSynchronizer<double>;

void validate(const phasesync::MotionBankView<double>& bank, const RolloutConfig& cfg) {
  if (const phasesync::Validation v = Sync::validate(bank, cfg.synchronizer); !v) {
    throw std::invalid_argument(std::string("rollout: ") + v.message);
  }
  if (!bank.has_variant(cfg.variant)) throw std::invalid_argument("rollout: variant out of range");
  if (!(cfg.duration_s > 0) || !(cfg.warmup_s >= 0) || !(cfg.cadence.initial > 0) ||
      !(cfg.cadence.after > 0)) {
    throw std::invalid_argument("rollout: durations and cadences must be positive");
  }
}

// (Re)starts the synchronizer at a delivered phase and cadence, with `rule` in place of the
// configured one when given (the warm-up's fixed clock).
void start_synchronizer(Sync& sync, const phasesync::MotionBankView<double>& bank,
                        const RolloutConfig& cfg, double delivered_phase, double cadence,
                        const phasesync::RateRule* rule = nullptr) {
  phasesync::SynchronizerConfig<double> c = cfg.synchronizer;
  if (rule) c.rate.rule = *rule;
  c.initial_phase_cycles = delivered_phase;
  c.initial_cadence_scale = cadence;
  sync.init(bank, c);
}

// The human phase source of a rollout: the human's true clock (what the metrics compare against)
// and what the rule under test is given of it: the true clock itself, or from the onset on the
// estimate of the IMU -> reconstruction -> estimator chain (cfg.human_sensing).
class HumanPhaseSource {
 public:
  HumanPhaseSource(const RolloutConfig& cfg, double f_nominal_hz, double length_s)
      : cfg_(cfg),
        f_nominal_hz_(f_nominal_hz),
        unwrapped_(cfg.start_phase_cycles),
        sensed_cadence_(cfg.cadence.after) {
    if (cfg.real_human.replay) {
      // Whole turns between the recording's truth and the rollout's clock, so that the human's
      // unwrapped phase at t = 0 is start_phase_cycles (real_human.hpp).
      real_turns_ = std::round(real_human_estimate(cfg.real_human, 0.0).true_phase_unwrapped -
                               onset_displacement() - cfg.start_phase_cycles);
      return;
    }
    if (!cfg.human_sensing.enabled) return;
    // The kinematic human's phase equals the rollout's human clock from the onset on (shift and
    // offset included), so it never jumps (human_sensing.hpp).
    sensed_ = std::make_unique<SensedHuman>(
        cfg.human_sensing, cfg.variant,
        cfg.start_phase_cycles + cfg.onset_common_shift_cycles + cfg.onset_human_offset_cycles,
        cfg.cadence.initial, cfg.cadence.after, cfg.cadence.step_time_s, length_s,
        cfg.sim.seed ^ 0x5eed5e45ULL);
  }

  // The onset: the protocol's common shift and human-only offset move the human's clock.
  void at_onset() { unwrapped_ += cfg_.onset_common_shift_cycles + cfg_.onset_human_offset_cycles; }

  // Fills the control step's human-side input for the step at t.
  void fill(double t, double cadence, bool after_onset, phasesync::HumanPhaseSample<double>& in) {
    if (cfg_.real_human.replay) {
      fill_real(t, cadence, after_onset, in);
      return;
    }
    in.phase_cycles = phasesync::wrap_unit_cycles(unwrapped_);
    in.valid = true;
    in.cadence_scale = cadence;
    if (!sensed_) return;
    estimate_ = sensed_->update(t);
    if (!after_onset) return;
    unwrapped_ = estimate_.true_phase_unwrapped;  // the truth, for the metrics
    in.phase_cycles = estimate_.phase_cycles;
    in.valid = estimate_.valid;
    // While invalid the synchronizer holds its last cadence anyway; keep the input legal.
    if (estimate_.valid && estimate_.cadence_scale > 0) sensed_cadence_ = estimate_.cadence_scale;
    in.cadence_scale = sensed_cadence_;
  }

  // The true clock advances one control step at the commanded cadence.
  void advance(double cadence, double dt) { unwrapped_ += cadence * f_nominal_hz_ * dt; }

  double true_unwrapped() const { return unwrapped_; }
  // IMU faults into the chain (a no-op with the true clock or a real recording).
  void set_faults(FaultInjector* faults) {
    if (sensed_) sensed_->set_faults(faults);
  }
  // The chain's estimate of this step; null with the true clock.
  const HumanPhaseEstimate* estimate() const {
    return sensed_ || cfg_.real_human.replay ? &estimate_ : nullptr;
  }

 private:
  double onset_displacement() const {
    return cfg_.onset_common_shift_cycles + cfg_.onset_human_offset_cycles;
  }

  // A real human clock: the recording's truth sets the clock at every step (the person never
  // jumps: before the onset the rollout's clock is the truth less the onset displacement, so
  // that the onset moves the delivered cursor and the robot away from the person). The warm-up's
  // FC ignores the phase it is given; from the onset on the rule gets the chain's estimate.
  void fill_real(double t, double cadence, bool after_onset,
                 phasesync::HumanPhaseSample<double>& in) {
    estimate_ = real_human_estimate(cfg_.real_human, t);
    unwrapped_ =
        estimate_.true_phase_unwrapped - real_turns_ - (after_onset ? 0.0 : onset_displacement());
    estimate_.true_phase_unwrapped = unwrapped_;
    in.phase_cycles = phasesync::wrap_unit_cycles(unwrapped_);
    in.valid = true;
    in.cadence_scale = cadence;
    if (!after_onset) return;
    in.phase_cycles = estimate_.phase_cycles;
    in.valid = estimate_.valid;
    if (estimate_.valid && estimate_.cadence_scale > 0) sensed_cadence_ = estimate_.cadence_scale;
    in.cadence_scale = sensed_cadence_;
  }

  double real_turns_ = 0;
  const RolloutConfig& cfg_;
  double f_nominal_hz_;
  double unwrapped_;
  std::unique_ptr<SensedHuman> sensed_;
  HumanPhaseEstimate estimate_;
  double sensed_cadence_;
};

// The robot's own gait phase from its hip angles (hip_phase_observer.hpp). It only feeds the
// statistics; a whole-cycle search once a second keeps the tracking search (around the previous
// estimate) honest. NaN when it has no estimate or the rollout does not observe it.
class RobotPhaseTracker {
 public:
  RobotPhaseTracker(const phasesync::MotionBankView<double>& bank, const RolloutConfig& cfg)
      : observer_(bank, cfg.variant), enabled_(cfg.observe_robot_phase) {}

  double update(long k, const JointVector& q_robot, double cycle_hz, double dt) {
    observer_.push(q_robot[index(Joint::LeftHip)], q_robot[index(Joint::RightHip)]);
    double phi_r = kNoPhase;
    if (!enabled_) return phi_r;
    const bool full = !std::isfinite(last_) || k % 60 == 0;
    const bool have = observer_.estimate(cycle_hz, dt, phi_r, full ? nullptr : &last_);
    last_ = have ? phi_r : kNoPhase;
    return have ? phi_r : kNoPhase;
  }

 private:
  static constexpr double kNoPhase = std::numeric_limits<double>::quiet_NaN();
  HipPhaseObserver observer_;
  bool enabled_;
  double last_ = kNoPhase;
};

// The metrics of a rollout (RolloutMetrics), accumulated sample by sample.
class RolloutMetricsAccumulator {
 public:
  explicit RolloutMetricsAccumulator(const RolloutConfig& cfg)
      : cfg_(cfg),
        eval_start_s_(cfg.warmup_s + cfg.stats_skip_s),
        eval_end_s_(cfg.warmup_s + cfg.duration_s) {}

  bool evaluating(double t) const { return t >= eval_start_s_ && t < eval_end_s_; }

  // One control step: its sample, the synchronizer's output and the sensed estimate (or null).
  void add(const RolloutSample& s, const phasesync::SynchronizerOutput<double>& out,
           bool after_onset, const HumanPhaseEstimate* estimate, RolloutMetrics& m) {
    if (after_onset && out.jumped) {
      ++jumps_;
      if (out.jump_cycles < 0) ++backward_jumps_;
    }
    if (!s.evaluating) return;
    const double t = s.time_s;
    ++m.evaluated_steps;
    if (std::isfinite(s.robot_phase_observer)) {
      phase_all_.add(s.robot_phase_observer, s.human_phase);
      if (t >= eval_end_s_ - cfg_.steady_window_s) {
        phase_steady_.add(s.robot_phase_observer, s.human_phase);
      }
    }
    for (int g = 0; g < 3; ++g) to_ref_[g].add(s.q_robot, s.q_ref, phasesync::JointGroup(g));
    to_human_hip_.add(s.q_robot, s.q_human, phasesync::JointGroup::Hip);
    if (t < cfg_.warmup_s + cfg_.acquisition_window_s) {
      acq_hip_.add(s.q_robot, s.q_ref, phasesync::JointGroup::Hip);
    }
    for (int side = 0; side < 2; ++side) {
      const int j = phasesync::joint_index(phasesync::JointGroup::Hip, phasesync::Side(side));
      hip_min_[0][side] = std::min(hip_min_[0][side], s.q_robot[j]);
      hip_max_[0][side] = std::max(hip_max_[0][side], s.q_robot[j]);
      hip_min_[1][side] = std::min(hip_min_[1][side], s.q_ref[j]);
      hip_max_[1][side] = std::max(hip_max_[1][side], s.q_ref[j]);
    }
    m.max_abs_delta = std::max(m.max_abs_delta, std::fabs(out.delta));
    if (estimate) {
      estimate_error_.add(s.estimated_human_phase, s.human_phase);
      estimate_valid_steps_ += s.human_phase_valid ? 1 : 0;
      reconstructed_hip_.add(estimate->reconstructed_hip_rad, estimate->true_hip_rad);
    }
  }

  // The means, RMSEs, correlations and counts into m (after the last step).
  void finish(bool sensed, RolloutMetrics& m) const {
    if (sensed && m.evaluated_steps > 0) {
      m.human_estimate_mae_deg = mae_deg(estimate_error_);
      m.human_estimate_valid_fraction =
          share_of(double(estimate_valid_steps_), double(m.evaluated_steps));
      m.reconstructed_hip_rmse_deg = reconstructed_hip_.rmse() * kRadToDeg;
    }
    m.phase_mae_deg = mae_deg(phase_all_);
    m.steady_phase_mae_deg = mae_deg(phase_steady_);
    m.hip_rmse_to_ref_deg = to_ref_[0].rmse_deg();
    m.knee_rmse_to_ref_deg = to_ref_[1].rmse_deg();
    m.ankle_rmse_to_ref_deg = to_ref_[2].rmse_deg();
    m.hip_correlation = to_ref_[0].correlation();
    m.knee_correlation = to_ref_[1].correlation();
    m.ankle_correlation = to_ref_[2].correlation();
    m.hip_rmse_to_human_deg = to_human_hip_.rmse_deg();
    m.ref0to2s_hip_rmse_deg = acq_hip_.rmse_deg();
    double ratio = 0;
    for (int side = 0; side < 2; ++side) {
      const double ref_pp = hip_max_[1][side] - hip_min_[1][side];
      ratio += ref_pp > 0 ? (hip_max_[0][side] - hip_min_[0][side]) / ref_pp : 0.0;
    }
    m.hip_amplitude_ratio = m.evaluated_steps > 0 ? 0.5 * ratio : kNoSamples;
    m.onset_jumps = jumps_;
    m.backward_jumps = backward_jumps_;
  }

 private:
  const RolloutConfig& cfg_;
  double eval_start_s_, eval_end_s_;
  phasesync::CircularErrorStats<double> phase_all_, phase_steady_, estimate_error_;
  long estimate_valid_steps_ = 0;
  PairStats reconstructed_hip_;
  GroupStats to_ref_[3], to_human_hip_, acq_hip_;
  double hip_min_[2][2] = {{1e9, 1e9}, {1e9, 1e9}}, hip_max_[2][2] = {{-1e9, -1e9}, {-1e9, -1e9}};
  long jumps_ = 0, backward_jumps_ = 0;
};

// The actor slot of a rollout's controller: the controller only prepares and commits (the
// actor runs outside, alone or in a lockstep batch), so this carries the policy's sizes and bound
// for GaitController::init and never acts.
class ExternalActor {
 public:
  explicit ExternalActor(double action_clip) noexcept : action_clip_(action_clip) {}
  int observation_size() const noexcept { return phasesync::paper::kActorObservationDim; }
  int action_size() const noexcept { return phasesync::kNumJoints; }
  double action_clip() const noexcept { return action_clip_; }
  void reset() noexcept {}
  phasesync::Result act(const Eigen::Ref<const phasesync::VectorX<double>>&,
                        Eigen::Ref<phasesync::VectorX<double>>) noexcept {
    return phasesync::Result::ErrorNotInitialized;
  }

 private:
  double action_clip_;
};

using Controller = phasesync::GaitController<double, ExternalActor>;

// The fallback of a failed control step (gait_controller.hpp): a synchronizer error ends the
// rollout; an observation or policy failure changed nothing in the controller: it counts as a
// policy failure, and the rollout holds the neutral pose (a = 0) with the reference clock running
// on.
void fallback_step(Controller& control, const phasesync::GaitControllerInput<double>& in,
                   phasesync::GaitControllerOutput<double>& out, RolloutMetrics& m) {
  const phasesync::Result r =
      control.synchronizer().step(phasesync::synchronizer_input(in), out.reference);
  if (phasesync::is_error(r)) {
    throw std::runtime_error(std::string("rollout: synchronizer step failed: ") +
                             phasesync::to_string(r));
  }
  ++m.policy_failures;
  out.action.setZero();
  control.set_previous_action(out.action);
  out.joint_target_rad = control.joint_targets(out.action);
}

// The sample of control step t: the true state at t, the instant the reference frame refers to.
RolloutSample sample_at(double t, double human_unwrapped, double delivered_unwrapped,
                        const phasesync::HumanPhaseSample<double>& human,
                        const phasesync::SynchronizerOutput<double>& out, const ExoSim& sim,
                        const phasesync::MotionBankView<double>& bank, const RolloutConfig& cfg,
                        double cadence, const JointVector& action) {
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
  phasesync::interpolate_joints(bank, cfg.variant, s.human_phase * bank.frames_per_cycle(), cadence,
                                s.q_human, qd_unused);
  s.action = action;
  const RootState root = sim.root_state();
  s.torso_x_m = root.x_m;
  s.torso_z_m = root.z_m;
  s.torso_pitch_rad = root.pitch_rad;
  return s;
}

// Actuator derating and actuator faults at t, then one control step of physics towards the
// Eq. 7 targets.
void step_physics(ExoSim& sim, const RolloutConfig& cfg, const FaultInjector& faults, double t,
                  const JointVector& joint_target_rad, RolloutSample& s) {
  JointVector q_des = joint_target_rad;
  if (cfg.derating.enabled || !faults.empty()) {
    const bool derated =
        cfg.derating.enabled && t >= cfg.derating.start_s && t < cfg.derating.end_s;
    JointVector capability = derated ? cfg.derating.scale : JointVector::Constant(1.0);
    faults.actuators(t, sim.model(), capability, q_des);
    sim.set_torque_capability(capability);
    s.torque_capability = capability.minCoeff();
  }
  sim.step(q_des);
}

}  // namespace

// The state of one rollout between control steps: what run_rollout's loop carried from one
// step to the next.
struct Rollout::State {
  State(const phasesync::MotionBankView<double>& bank_in, const RolloutConfig& cfg,
        double action_clip);

  const phasesync::MotionBankView<double>& bank;
  RolloutResult result;
  const RolloutConfig& cfg;  // result.config, which outlives the parts that read it
  int frames;
  double f_nominal;
  long onset_step, total_steps;
  long k = 0;  // the next control step
  bool finished = false;
  ExoSim sim;
  ExternalActor actor;
  Controller control;
  phasesync::PhaseUnwrapper<double> delivered_unwrap;
  HumanPhaseSource human;
  FaultInjector faults;
  RobotPhaseTracker robot_phase;
  RolloutMetricsAccumulator metrics;
  phasesync::GaitControllerInput<double> in;
  phasesync::GaitControllerOutput<double> out;
  bool prepared = false;  // this step's observation waits for the actor
  bool missed = false;    // this step's control is missed (a timing fault)
  phasesync::Result step_result = phasesync::Result::Ok;    // prepare()'s, or the rejection
  phasesync::Result caller_result = phasesync::Result::Ok;  // what the step reported
};

namespace {

// The simulator at the reference frame of the start phase.
void reset_sim(ExoSim& sim, const phasesync::MotionBankView<double>& bank,
               const RolloutConfig& cfg) {
  phasesync::ReferenceFrame<double> f0;
  phasesync::query_frame(
      bank, cfg.variant,
      phasesync::PhaseCursor<double>::from_phase(cfg.start_phase_cycles, bank.frames_per_cycle()),
      cfg.cadence.at(0.0), f0);
  sim.reset(initial_state_from_reference(sim.model(), f0, true));
}

// Warm-up: FC continuation with aligned clocks; the rule under test from the onset on. A restart
// of the synchronizer alone (the onset) carries the policy's state and a_{t-1} on.
void init_controller(Controller& control, ExternalActor& actor,
                     const phasesync::MotionBankView<double>& bank, const RolloutConfig& cfg,
                     const ExoSim& sim) {
  phasesync::GaitControllerConfig<double> warm;
  warm.synchronizer = cfg.synchronizer;
  warm.synchronizer.rate.rule = phasesync::RateRule::FixedClock;
  warm.synchronizer.initial_phase_cycles = cfg.start_phase_cycles;
  warm.synchronizer.initial_cadence_scale = cfg.cadence.at(0.0);
  warm.joint_targets = phasesync::JointTargetMap<double>::from_model(sim.model());
  if (const phasesync::Result r = control.init(bank, warm, &actor); phasesync::is_error(r)) {
    throw std::invalid_argument(std::string("rollout: control step init failed: ") +
                                phasesync::to_string(r));
  }
}

const RolloutConfig& validated(const phasesync::MotionBankView<double>& bank,
                               const RolloutConfig& cfg) {
  validate(bank, cfg);
  return cfg;
}

}  // namespace

Rollout::State::State(const phasesync::MotionBankView<double>& bank_in, const RolloutConfig& cfg_in,
                      double action_clip)
    : bank(bank_in),
      result{validated(bank_in, cfg_in), {}, {}},
      cfg(result.config),
      frames(bank.frames_per_cycle()),
      f_nominal(bank.nominal_cycle_frequency_hz()),
      onset_step(std::lround(cfg.warmup_s / kControlDt)),
      total_steps(onset_step + std::lround(cfg.duration_s / kControlDt)),
      sim(cfg.sim),
      actor(action_clip),
      human(cfg, f_nominal, double(total_steps) * kControlDt + 1.0),
      faults(cfg.faults),
      robot_phase(bank, cfg),
      metrics(cfg) {
  reset_sim(sim, bank, cfg);
  init_controller(control, actor, bank, cfg, sim);
  human.set_faults(&faults);
  delivered_unwrap.update(cfg.start_phase_cycles);
  finished = total_steps <= 0;
}

Rollout::Rollout(const phasesync::MotionBankView<double>& bank, const RolloutConfig& config,
                 double action_clip)
    : s_(std::make_unique<State>(bank, config, action_clip)) {}

Rollout::~Rollout() = default;
Rollout::Rollout(Rollout&&) noexcept = default;
Rollout& Rollout::operator=(Rollout&&) noexcept = default;

bool Rollout::finished() const noexcept {
  return s_->finished;
}

bool Rollout::begin_step() {
  State& st = *s_;
  const RolloutConfig& cfg = st.cfg;
  const double t = double(st.k) * kControlDt;
  const double cadence = cfg.cadence.at(t);
  if (st.k == st.onset_step) {
    Sync& sync = st.control.synchronizer();
    const double phi_d =
        st.onset_step > 0 ? sync.cursor().phase_cycles(st.frames) : cfg.start_phase_cycles;
    start_synchronizer(sync, st.bank, cfg,
                       phasesync::wrap_unit_cycles(phi_d + cfg.onset_common_shift_cycles), cadence);
    st.human.at_onset();
  }
  const SensorReading& sensors = st.sim.sensors();
  st.in.human.age_s = 0.0;
  st.human.fill(t, cadence, st.k >= st.onset_step, st.in.human);
  st.in.variant = cfg.variant;
  st.in.sensors.torso_orientation = sensors.imu_orientation;
  st.in.sensors.torso_angular_velocity_radps = sensors.imu_angular_velocity_radps;
  st.in.sensors.joint_position_rad = sensors.joint_position_rad;
  st.in.sensors.joint_velocity_radps = sensors.joint_velocity_radps;
  st.in.sensors.encoder_age_s = 0.0;
  st.in.dt_s = kControlDt;
  st.prepared = false;
  st.missed = false;
  if (!st.faults.empty()) {
    st.faults.human(t, st.in.human);
    st.faults.sensors(t, st.in.sensors);
    st.in.dt_s = st.faults.control_dt(t, kControlDt);
    st.missed = st.faults.missed_step(t);
    if (st.missed) return false;
  }
  // The caller's decision after a trip (docs/decisions.md, "Hold and watchdog"): resume at the
  // first input the controller accepts.
  if (st.control.watchdog_tripped()) {
    if (phasesync::is_error(st.control.check_input(st.in))) {
      st.step_result = phasesync::Result::ErrorWatchdogTripped;
      return false;
    }
    st.control.clear_watchdog();
  }
  st.step_result = st.control.prepare(st.in);
  st.prepared = !phasesync::is_error(st.step_result);
  return st.prepared;
}

const ActorObservation& Rollout::observation() const noexcept {
  return s_->control.staged_observation();
}

void Rollout::finish_step(const JointVector* action) {
  State& st = *s_;
  if (st.missed || (!st.prepared && phasesync::is_error(st.step_result))) {
    // A missed step sends nothing new; a rejected input takes the hold path. The reference held is
    // the last one: it did not jump again.
    st.caller_result = st.missed ? phasesync::Result::Ok : st.control.hold(st.step_result, st.out);
    if (st.missed) st.out.joint_target_rad = st.control.held_joint_target();
    st.out.reference.jumped = false;
    st.out.reference.jump_cycles = 0.0;
    st.prepared = false;
    record_step(true);
    return;
  }
  const bool usable = st.prepared && action != nullptr && action->allFinite();
  if (!usable || phasesync::is_error(st.control.commit(*action, st.out))) {
    fallback_step(st.control, st.in, st.out, st.result.metrics);
  }
  st.caller_result = st.control.resumed(st.step_result);
  st.prepared = false;
  record_step(false);
}

// The step's sample, metrics and physics, then the end conditions.
void Rollout::record_step(bool held) {
  State& st = *s_;
  const RolloutConfig& cfg = st.cfg;
  RolloutMetrics& m = st.result.metrics;
  const double t = double(st.k) * kControlDt;
  const double cadence = cfg.cadence.at(t);
  const phasesync::SynchronizerOutput<double>& out = st.out.reference;
  const double delivered_unwrapped = st.delivered_unwrap.update(out.delivered_phase_cycles);
  RolloutSample s = sample_at(t, st.human.true_unwrapped(), delivered_unwrapped, st.in.human, out,
                              st.sim, st.bank, cfg, cadence, st.out.action);
  s.robot_phase_observer =
      st.robot_phase.update(st.k, s.q_robot, cadence * st.f_nominal, kControlDt);
  s.evaluating = st.metrics.evaluating(t);
  s.result = static_cast<int>(st.caller_result);
  s.held = held;
  st.metrics.add(s, out, st.k >= st.onset_step, st.human.estimate(), m);
  step_physics(st.sim, cfg, st.faults, t, st.out.joint_target_rad, s);
  st.human.advance(cadence, kControlDt);
  st.result.samples.push_back(s);
  ++m.steps;
  ++st.k;
  m.final_lag_cycles = s.lag_cycles;
  if (st.sim.fallen()) {
    m.fell = true;
    m.fall_time_s = st.sim.fall_status().time_s;
    m.fall_reason = fall_reason_name(st.sim.fall_status().reason);
  }
  st.finished = m.fell || st.k >= st.total_steps;
}

RolloutResult Rollout::take_result() {
  State& st = *s_;
  RolloutMetrics& m = st.result.metrics;
  m.completed = !m.fell && m.steps == st.total_steps;
  st.metrics.finish(st.human.estimate() != nullptr, m);
  if (!st.cfg.record) st.result.samples.clear();
  RolloutResult result = std::move(st.result);
  s_.reset();
  return result;
}

RolloutResult run_rollout(const phasesync::MotionBankView<double>& bank, Policy& policy,
                          const RolloutConfig& cfg) {
  Rollout rollout(bank, cfg, policy.action_clip());
  policy.reset();
  JointVector action;
  while (!rollout.finished()) {
    const bool act = rollout.begin_step();
    action.setZero();
    const bool acted = act && policy.act(rollout.observation(), action);
    rollout.finish_step(acted ? &action : nullptr);
  }
  return rollout.take_result();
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
  w.phase_mae_deg = mae_deg(phase);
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
