// A fault while walking (docs/faults/): what goes wrong, when, for how long and how badly. Every
// fault has an onset (rollout time, s), a duration (s) and a magnitude whose unit depends on the
// kind (the table below; docs/faults/<family>.md explains each model). A rollout's faults are a
// FaultSchedule: any number of them, overlapping or not, applied together by a FaultInjector
// (fault_injector.hpp) with random draws from the schedule's seed only.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace phasesync_sim {

// The families of docs/faults/ (one page each).
enum class FaultFamily : int { HumanPhase = 0, Imu, Encoder, Timing, Actuator };
inline constexpr int kFaultFamilies = 5;

//  kind                 magnitude                          target
enum class FaultKind : int {
  HumanPhaseLost = 0,   // - (valid = false)                  -
  HumanPhaseJump,       // cycles added to phi_h (signed)     -
  HumanPhaseFrozen,     // - (phi_h held at its onset value)  -
  HumanPhaseStale,      // age in s (stale above the limit)  -
  CadenceSpike,         // factor on s_omega                  -
  ImuChannelDropped,    // - (reads 0)                        channel 0-17
  ImuChannelSaturated,  // |value| clipped to this            channel
  ImuChannelStuck,      // - (held at its onset value)        channel
  ImuBiasStep,          // added to the channel               channel
  ImuRateHalved,        // - (every other sample lost)        -
  EncoderStale,         // age in s (stale above the limit)  -
  EncoderNaN,           // - (position and velocity NaN)      joint 0-5
  EncoderStuck,         // - (held at onset, velocity 0)      joint
  EncoderSpike,         // rad added for one control step     joint
  DtJitter,             // m >= 1: dt x [1/m, m], log-uniform -
  MissedStep,           // - (no control step; targets held)  -
  SensingDelaySpike,    // control steps of extra delay       -
  TorqueLost,           // - (torque capability 0)            joint
  VelocityRunaway,      // sign: drive to the upper/lower stop joint
};
inline constexpr int kFaultKinds = 19;

struct Fault {
  FaultKind kind = FaultKind::HumanPhaseLost;
  double onset_s = 0.0;     // rollout time (t = 0 at the start of the warm-up)
  double duration_s = 0.0;  // active in [onset, onset + duration)
  double magnitude = 0.0;
  int target = 0;  // joint or IMU channel, where the kind has one
  double end_s() const { return onset_s + duration_s; }
  bool active(double t_s) const { return t_s >= onset_s && t_s < end_s(); }
};

struct FaultSchedule {
  std::vector<Fault> faults;
  std::uint64_t seed = 0;  // the random draws of the injector (dt jitter)
  bool empty() const { return faults.empty(); }
};

FaultFamily family_of(FaultKind kind) noexcept;
const char* fault_kind_name(FaultKind kind) noexcept;        // e.g. "human_phase_lost"
const char* fault_family_name(FaultFamily family) noexcept;  // e.g. "human_phase"
// The kind named `name` (as fault_kind_name); throws std::invalid_argument naming the choices.
FaultKind parse_fault_kind(const std::string& name);
// The magnitude's unit, for tables ("cycle", "s", "x", "rad", ...; "" when it has none).
const char* fault_magnitude_unit(FaultKind kind) noexcept;

}  // namespace phasesync_sim
