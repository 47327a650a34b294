// Reference-rate rules and the common cursor update (Section VI-C, Eqs. 1-5).
//
//   FC continuation   delta = 0
//   FC reset          the cursor is assigned to the human phase (a jump), then delta = 0
//   RRC   (Eq. 1)     delta = clip(k_rrc * e_r_bar, -b, b)
//   HCA   (Eq. 5)     delta = clip(k_h * e_h + k_r * e_r_bar, -b, b)
//   all   (Eq. 2)     u_{t+1} = u_t + f_s * dt * s_omega * (1 + delta)
//
// with e_h = wrap(phi_h - phi_d) (Eq. 3) and e_r = wrap(phi_r_hat - phi_d) (Eq. 4), both in
// cycles in [-0.5, 0.5). A positive cadence s_omega and a bound b < 1 make 1 + delta >= 1 - b > 0,
// so every rule but FC reset moves the cursor strictly forward, by f_s dt s_omega (1 +- b) at most.
#pragma once

#include <cmath>

#include "phasesync/circular_phase.hpp"
#include "phasesync/paper_defaults.hpp"
#include "phasesync/result.hpp"

namespace phasesync {

enum class RateRule : int {
  FixedClock = 0,          // FC continuation
  FixedClockReset = 1,     // FC reset
  RobotRelative = 2,       // RRC, Eq. 1
  HumanClockAnchored = 3,  // HCA, Eq. 5
};

constexpr const char* to_string(RateRule r) noexcept {
  switch (r) {
    case RateRule::FixedClock:
      return "FC";
    case RateRule::FixedClockReset:
      return "FC-reset";
    case RateRule::RobotRelative:
      return "RRC";
    case RateRule::HumanClockAnchored:
      return "HCA";
  }
  return "unknown";
}

template <typename S>
struct RateRuleConfig {
  RateRule rule = RateRule::HumanClockAnchored;
  S human_gain = S(paper::kHcaHumanGain);  // k_h, Eq. 5
  S robot_gain = S(paper::kHcaRobotGain);  // k_r, Eq. 5
  S rrc_gain = S(paper::kRrcGain);         // Eq. 1
  S bound = S(paper::kBoundWfcDynamics);   // b, both Eq. 1 and Eq. 5
  // FC reset assigns the cursor whenever |e_h| exceeds this (not a paper figure: one frame of the
  // 62-frame bank, so steady clock-following never re-jumps; docs/decisions.md).
  S reset_threshold_cycles = S(1) / S(paper::kFramesPerCycle);

  Validation validate() const noexcept {
    if (!(bound >= S(0)) || !(bound < S(1))) {
      return {Result::ErrorInvalidConfig,
              "rate rule: bound b must be in [0, 1) so that the cursor always moves forward"};
    }
    if (!is_finite(human_gain) || !is_finite(robot_gain) || !is_finite(rrc_gain)) {
      return {Result::ErrorInvalidConfig, "rate rule: gains must be finite"};
    }
    if (!(reset_threshold_cycles >= S(0)) || !(reset_threshold_cycles < S(0.5))) {
      return {Result::ErrorInvalidConfig,
              "rate rule: reset_threshold_cycles must be in [0, 0.5) cycle"};
    }
    return {};
  }
};

template <typename S>
constexpr S clip(S x, S lo, S hi) noexcept {
  return x < lo ? lo : (x > hi ? hi : x);
}

// Rate correction delta for one step. e_h is used by HCA only, e_r_bar by RRC and HCA. FC reset
// returns 0 here: its jump is a cursor assignment, see reset_jump_cycles().
template <typename S>
S rate_correction(const RateRuleConfig<S>& c, RateRule rule, S human_error_cycles,
                  S filtered_robot_error_cycles) noexcept {
  switch (rule) {
    case RateRule::RobotRelative:
      return clip(c.rrc_gain * filtered_robot_error_cycles, -c.bound, c.bound);
    case RateRule::HumanClockAnchored:
      return clip(c.human_gain * human_error_cycles + c.robot_gain * filtered_robot_error_cycles,
                  -c.bound, c.bound);
    case RateRule::FixedClock:
    case RateRule::FixedClockReset:
    default:
      return S(0);
  }
}

// FC reset: the signed cursor jump (cycles) that assigns the human phase, or 0 when the human
// error is within the threshold. Negative means a backward assignment.
template <typename S>
S reset_jump_cycles(const RateRuleConfig<S>& c, S human_error_cycles) noexcept {
  return std::fabs(human_error_cycles) > c.reset_threshold_cycles ? human_error_cycles : S(0);
}

// Eq. 2: cursor advance in frames for one step.
template <typename S>
constexpr S cursor_advance_frames(S frame_rate_hz, S dt_s, S cadence_scale, S delta) noexcept {
  return frame_rate_hz * dt_s * cadence_scale * (S(1) + delta);
}

}  // namespace phasesync
