// The whole deployable 60 Hz control step (Sections VI-A to VI-F), as one object a firmware loop
// holds:
//
//   human phase (given, or from HumanPhaseEstimator)  ->  PhaseSynchronizer::step (Eqs. 1-6)
//     -> build_actor_observation (the 70-D observation, Section VI-E)
//     -> actor.act (the recurrent actor: loaded RecurrentActor or flash FixedRecurrentActor)
//     -> action_to_joint_targets (Eq. 7 with the action bound)  ->  joint position targets
//
// GaitController<S, Actor> owns the synchronizer and the previous action a_{t-1}; it holds a
// pointer to the actor (which owns the GRU state). Actor is any type with
//   Result act(const Eigen::Ref<const VectorX<S>>& obs, Eigen::Ref<VectorX<S>> action) noexcept;
//   S action_clip() const;  void reset();
// (RecurrentActor, FixedRecurrentActor; the simulator adapts its Policy interface).
//
// Error rule (result.hpp): a negative Result from any stage leaves every part and `out` as they
// were: the synchronizer is stepped on a staged copy that is committed only when the observation
// and the actor succeed, the actor leaves its hidden state untouched on error, and the previous
// action is kept.
// HumanPhaseUnavailable is not an error: the step runs with the synchronizer's fallback and
// returns it. Real-time: noexcept, no heap, no I/O; float and double.
//
// Hold and watchdog (docs/decisions.md, "Hold and watchdog"): step_or_hold() is the loop's path
// for rejected inputs. A rejected step holds the last committed joint targets (before any step,
// the neutral pose q0) in `out.joint_target_rad` and returns the error; the first good step after
// a hold returns ResumedAfterHold, so no recovery (from a NaN, a stale sensor) is silent. After
// `max_consecutive_errors` rejected steps in a row the watchdog trips: every call returns
// ErrorWatchdogTripped and holds, running nothing, until the caller decides (clear_watchdog(),
// reset(), or its own stop). A split caller (prepare/commit) takes the same path with hold() after
// a rejection and resumed() after a commit.
//
// The stages are public too (observe(), joint_targets()), for a training environment that takes
// its action from outside the step (sim/src/training/walk_env.cpp), and the step itself splits into
// prepare() (synchronizer + observation, staged) and commit() (Eq. 7, state), for a caller that
// steps many controllers' actors together (sim/src/rollout/batched_rollouts.cpp).
#pragma once

#include <Eigen/Core>

#include "phasesync/actor_observation.hpp"
#include "phasesync/exoskeleton_model.hpp"
#include "phasesync/joint_targets.hpp"
#include "phasesync/motion_bank.hpp"
#include "phasesync/phase_synchronizer.hpp"
#include "phasesync/result.hpp"

namespace phasesync {

// Torso IMU and encoder readings of one step (the encoders also feed the synchronizer).
template <typename S>
struct ControlSensors {
  Quat<S> torso_orientation = Quat<S>::Identity();         // IMU, world <- torso
  Vec3<S> torso_angular_velocity_radps = Vec3<S>::Zero();  // in the torso frame
  JointVector<S> joint_position_rad = JointVector<S>::Zero();
  JointVector<S> joint_velocity_radps = JointVector<S>::Zero();
  S encoder_age_s = S(0);
};

// The human side of one step: phi_h and s_omega with their validity (SynchronizerInput's fields).
template <typename S>
struct HumanPhaseSample {
  S phase_cycles = S(0);  // any real; wrapped inside
  S cadence_scale = S(1);
  bool valid = true;
  S age_s = S(0);
};

template <typename S>
struct GaitControllerInput {
  HumanPhaseSample<S> human{};
  ControlSensors<S> sensors{};
  int variant = 0;
  S dt_s = S(1) / S(paper::kControlRateHz);
};

template <typename S>
struct GaitControllerOutput {
  SynchronizerOutput<S> reference{};  // frames, previews, delta, phases, diagnostics
  ActorObservation<S> observation = ActorObservation<S>::Zero();
  JointVector<S> action = JointVector<S>::Zero();            // a_t, clipped to the actor's bound
  JointVector<S> joint_target_rad = JointVector<S>::Zero();  // q_des of Eq. 7
};

template <typename S>
struct GaitControllerConfig {
  SynchronizerConfig<S> synchronizer{};
  // q0 and limits (from the model), action scale; action_clip is replaced by the actor's bound.
  JointTargetMap<S> joint_targets{};
  // Rejected steps in a row that step_or_hold() holds through before its watchdog trips: 6 steps
  // = 0.1 s at 60 Hz, the synchronizer's own human-phase age limit (docs/decisions.md).
  int max_consecutive_errors = 6;
};

// Fills the synchronizer's input from a controller input.
template <typename S>
SynchronizerInput<S> synchronizer_input(const GaitControllerInput<S>& in) noexcept {
  SynchronizerInput<S> s;
  s.human_phase_cycles = in.human.phase_cycles;
  s.human_phase_valid = in.human.valid;
  s.human_phase_age_s = in.human.age_s;
  s.cadence_scale = in.human.cadence_scale;
  s.variant = in.variant;
  s.joint_position_rad = in.sensors.joint_position_rad;
  s.joint_velocity_radps = in.sensors.joint_velocity_radps;
  s.encoder_age_s = in.sensors.encoder_age_s;
  s.dt_s = in.dt_s;
  return s;
}

// The 70-D observation of one step from the synchronizer's output and the sensors (the fill that
// training, evaluation and firmware share).
template <typename S>
Result observe(const MotionBankView<S>& bank, int variant, const SynchronizerOutput<S>& reference,
               const ControlSensors<S>& sensors, const JointVector<S>& previous_action,
               const JointVector<S>& neutral_pose_rad, ActorObservation<S>& out) noexcept {
  if (!bank.has_variant(variant)) return Result::ErrorIndexOutOfRange;
  ActorObservationInput<S> oi;
  oi.reference = &reference;
  oi.torso_orientation = sensors.torso_orientation;
  oi.torso_angular_velocity_radps = sensors.torso_angular_velocity_radps;
  oi.joint_position_rad = sensors.joint_position_rad;
  oi.joint_velocity_radps = sensors.joint_velocity_radps;
  oi.previous_action = previous_action;
  oi.neutral_pose_rad = neutral_pose_rad;
  oi.stride_length_m = bank.variant(variant).stride_length_m;
  oi.nominal_cycle_frequency_hz = bank.nominal_cycle_frequency_hz();
  return build_actor_observation(oi, out);
}

template <typename S, typename Actor>
class GaitController {
 public:
  using Synchronizer = PhaseSynchronizer<S>;

  // Binds the bank (a view: its storage must outlive the controller) and the actor (not owned).
  // The actor must be loaded and take the 70-D observation and give six actions.
  Result init(const MotionBankView<S>& bank, const GaitControllerConfig<S>& config,
              Actor* actor) noexcept {
    if (actor == nullptr) return Result::ErrorNotInitialized;
    if (actor->observation_size() != actor_obs::kSize || actor->action_size() != kNumJoints) {
      return Result::ErrorInvalidConfig;
    }
    JointTargetMap<S> map = config.joint_targets;
    map.action_clip = static_cast<S>(actor->action_clip());
    if (const Validation v = map.validate(); !v) return v.result;
    if (config.max_consecutive_errors < 1) return Result::ErrorInvalidConfig;
    Synchronizer sync;
    if (const Result r = sync.init(bank, config.synchronizer); is_error(r)) return r;
    sync_ = sync;
    map_ = map;
    actor_ = actor;
    previous_action_.setZero();
    prepared_ = false;
    max_consecutive_errors_ = config.max_consecutive_errors;
    clear_watchdog();
    holding_ = false;
    last_error_ = Result::Ok;
    held_target_ = action_to_joint_targets(map_, previous_action_);
    actor_->reset();
    return Result::Ok;
  }

  // A new episode at a delivered phase: synchronizer, actor state and previous action.
  void reset(S phase_cycles) noexcept {
    sync_.reset(phase_cycles);
    previous_action_.setZero();
    prepared_ = false;
    clear_watchdog();
    holding_ = false;
    held_target_ = action_to_joint_targets(map_, previous_action_);
    if (actor_ != nullptr) actor_->reset();
  }

  // Checks an input without running a step.
  Result check_input(const GaitControllerInput<S>& in) const noexcept {
    if (actor_ == nullptr) return Result::ErrorNotInitialized;
    if (const Result r = sync_.check_input(synchronizer_input(in)); is_error(r)) return r;
    if (!in.sensors.torso_angular_velocity_radps.allFinite() ||
        !detail::quaternion_usable(in.sensors.torso_orientation)) {
      return Result::ErrorNonFinite;
    }
    return Result::Ok;
  }

  // step() = prepare() + actor->act(staged_observation()) + commit(). A caller that runs the actor
  // itself (the simulator's lockstep batches of rollouts) calls the two halves around
  // its own actor step; the error rule holds across the split: prepare() changes nothing but the
  // staging, and only commit() changes the controller and `out`.
  Result step(const GaitControllerInput<S>& in, GaitControllerOutput<S>& out) noexcept {
    const Result prepared = prepare(in);
    if (is_error(prepared)) return prepared;
    JointVector<S> action;
    if (const Result r = actor_->act(staged_observation_, action); is_error(r)) return r;
    commit(action, out);
    return prepared;
  }

  // step() with the hold and the watchdog (see the header comment): the loop's path. Returns
  // step()'s result, ResumedAfterHold for the first good step after a hold, a rejected step's
  // error (the joint targets held), or ErrorWatchdogTripped (held, nothing run).
  Result step_or_hold(const GaitControllerInput<S>& in, GaitControllerOutput<S>& out) noexcept {
    if (watchdog_tripped_) return hold(Result::ErrorWatchdogTripped, out);
    const Result r = step(in, out);
    if (is_error(r)) return hold(r, out);
    return resumed(r);
  }

  // The hold path after a rejected step (or prepare()): `out.joint_target_rad` gets the last
  // committed targets, nothing else changes but the watchdog's count. Returns `rejected`, or
  // ErrorWatchdogTripped once the count reaches the limit (and from then on).
  Result hold(Result rejected, GaitControllerOutput<S>& out) noexcept {
    out.joint_target_rad = held_target_;
    if (watchdog_tripped_) return Result::ErrorWatchdogTripped;
    last_error_ = rejected;
    holding_ = true;
    if (++consecutive_errors_ >= max_consecutive_errors_) {
      watchdog_tripped_ = true;
      return Result::ErrorWatchdogTripped;
    }
    return rejected;
  }

  // After a successful step (or commit()) with result r: ResumedAfterHold if it ends a hold, r
  // otherwise.
  Result resumed(Result r) noexcept {
    if (!holding_) return r;
    holding_ = false;
    consecutive_errors_ = 0;
    return Result::ResumedAfterHold;
  }

  // The caller's decision after a trip: steps run again, with a fresh count (the next good one
  // returns ResumedAfterHold). last_error() keeps the rejection that tripped it.
  void clear_watchdog() noexcept {
    watchdog_tripped_ = false;
    consecutive_errors_ = 0;
  }
  bool holding() const noexcept { return holding_; }
  bool watchdog_tripped() const noexcept { return watchdog_tripped_; }
  int consecutive_errors() const noexcept { return consecutive_errors_; }
  Result last_error() const noexcept { return last_error_; }
  // The joint targets a hold sends: the last committed ones (q0 before the first step).
  const JointVector<S>& held_joint_target() const noexcept { return held_target_; }

  // The half before the actor: the synchronizer on a staged copy and the observation, both kept in
  // staging. Returns the synchronizer's result (Ok or HumanPhaseUnavailable) or the first error;
  // the controller's state is unchanged either way.
  Result prepare(const GaitControllerInput<S>& in) noexcept {
    prepared_ = false;
    if (const Result r = check_input(in); is_error(r)) return r;
    staged_sync_ = sync_;
    const Result sync_result = staged_sync_.step(synchronizer_input(in), staged_reference_);
    if (is_error(sync_result)) return sync_result;
    if (const Result r = observe(staged_sync_.bank(), in.variant, staged_reference_, in.sensors,
                                 previous_action_, map_.neutral_pose_rad, staged_observation_);
        is_error(r)) {
      return r;
    }
    prepared_ = true;
    return sync_result;
  }

  // The observation of the last successful prepare(): what the actor is to act on.
  const ActorObservation<S>& staged_observation() const noexcept { return staged_observation_; }

  // The half after the actor: clips its action, applies Eq. 7 and commits the staged synchronizer
  // and a_t. ErrorNotInitialized, changing nothing, unless prepare() succeeded since the last
  // commit (so a stale staging is never committed).
  Result commit(const JointVector<S>& actor_action, GaitControllerOutput<S>& out) noexcept {
    if (!prepared_) return Result::ErrorNotInitialized;
    const JointVector<S> action = clip_action(actor_action, map_.action_clip);
    out.reference = staged_reference_;
    out.observation = staged_observation_;
    out.action = action;
    out.joint_target_rad = action_to_joint_targets(map_, action);
    sync_ = staged_sync_;
    previous_action_ = action;
    held_target_ = out.joint_target_rad;
    prepared_ = false;
    return Result::Ok;
  }

  // Eq. 7 with this controller's map (the actor's bound).
  JointVector<S> joint_targets(const JointVector<S>& action) const noexcept {
    return action_to_joint_targets(map_, action);
  }

  const Synchronizer& synchronizer() const noexcept { return sync_; }
  // Mutable access for set-up and perturbations between steps (e.g. reset to a phase).
  Synchronizer& synchronizer() noexcept { return sync_; }
  const JointTargetMap<S>& joint_target_map() const noexcept { return map_; }
  const JointVector<S>& previous_action() const noexcept { return previous_action_; }
  // For a caller's own fallback after an error (e.g. it sent the neutral pose, a = 0): the action
  // the next observation reports as a_{t-1}. Clipped to the bound; non-finite entries become 0.
  void set_previous_action(const JointVector<S>& action) noexcept {
    previous_action_ = clip_action(action, map_.action_clip);
  }
  bool initialized() const noexcept { return actor_ != nullptr; }

 private:
  Synchronizer sync_{};
  Synchronizer staged_sync_{};  // the step runs here; committed to sync_ on success
  SynchronizerOutput<S> staged_reference_{};
  ActorObservation<S> staged_observation_ = ActorObservation<S>::Zero();
  bool prepared_ = false;  // the staging holds a step that commit() may apply
  JointTargetMap<S> map_{};
  JointVector<S> previous_action_ = JointVector<S>::Zero();
  JointVector<S> held_target_ = JointVector<S>::Zero();  // last committed q_des (the hold)
  int max_consecutive_errors_ = 6;
  int consecutive_errors_ = 0;  // rejected steps since the last good one
  bool watchdog_tripped_ = false;
  bool holding_ = false;            // a step was rejected since the last good one
  Result last_error_ = Result::Ok;  // the latest rejection
  Actor* actor_ = nullptr;
};

}  // namespace phasesync
