// Result codes returned by every real-time call in phasesync.
//
// Convention (after ruckig): zero and positive values mean the call did its work (positive values
// are degraded-but-working states the caller may want to log); negative values are errors, and an
// error always leaves the callee's state exactly as it was before the call.
#pragma once

namespace phasesync {

enum class Result : int {
  Ok = 0,
  // The human phase was flagged invalid or is older than the configured staleness limit; the
  // synchronizer followed its documented fallback (see SynchronizerConfig::human_phase_loss).
  HumanPhaseUnavailable = 1,
  // GaitController::step_or_hold: the step ran normally after one or more rejected inputs that the
  // controller held through (docs/decisions.md, "Hold and watchdog"): reported once, so that a
  // recovery from a NaN or a stale sensor is never silent.
  ResumedAfterHold = 2,

  ErrorNonFinite = -1,            // NaN or Inf in an input field.
  ErrorNonPositiveTimeStep = -2,  // dt <= 0.
  ErrorNonPositiveCadence = -3,   // s_omega <= 0.
  ErrorIndexOutOfRange = -4,      // motion variant or frame index outside the bank.
  ErrorStaleSensor = -5,          // encoder sample older than the configured limit.
  ErrorInvalidConfig = -6,        // configuration rejected by validate(); see its message.
  ErrorNotInitialized = -7,       // object used before a successful init()/reset().
  // A finite input beyond its documented limit (a magnitude that would overflow a later step or
  // cost the cursor its meaning); the limits are the configs' max_* fields.
  ErrorMagnitudeOutOfRange = -8,
  // GaitController::step_or_hold: more consecutive rejected inputs than the configured limit. The
  // controller holds its last joint targets and runs no step until the caller decides
  // (clear_watchdog() to resume, reset() to restart, or a stop of its own).
  ErrorWatchdogTripped = -9,
};

constexpr bool is_error(Result r) noexcept {
  return static_cast<int>(r) < 0;
}

constexpr const char* to_string(Result r) noexcept {
  switch (r) {
    case Result::Ok:
      return "Ok";
    case Result::HumanPhaseUnavailable:
      return "HumanPhaseUnavailable";
    case Result::ResumedAfterHold:
      return "ResumedAfterHold";
    case Result::ErrorNonFinite:
      return "ErrorNonFinite";
    case Result::ErrorNonPositiveTimeStep:
      return "ErrorNonPositiveTimeStep";
    case Result::ErrorNonPositiveCadence:
      return "ErrorNonPositiveCadence";
    case Result::ErrorIndexOutOfRange:
      return "ErrorIndexOutOfRange";
    case Result::ErrorStaleSensor:
      return "ErrorStaleSensor";
    case Result::ErrorInvalidConfig:
      return "ErrorInvalidConfig";
    case Result::ErrorNotInitialized:
      return "ErrorNotInitialized";
    case Result::ErrorMagnitudeOutOfRange:
      return "ErrorMagnitudeOutOfRange";
    case Result::ErrorWatchdogTripped:
      return "ErrorWatchdogTripped";
  }
  return "Unknown";
}

// Outcome of a set-up validation: a code plus a static, human-readable explanation. The message
// points to a string literal, so validation itself never allocates.
struct Validation {
  Result result = Result::Ok;
  const char* message = "ok";
  constexpr explicit operator bool() const noexcept { return result == Result::Ok; }
};

}  // namespace phasesync
