#include "phasesync_sim/faults/fault.hpp"

#include <stdexcept>

namespace phasesync_sim {

namespace {

struct KindInfo {
  const char* name;
  FaultFamily family;
  const char* unit;
};

// In FaultKind order.
constexpr KindInfo kKinds[kFaultKinds] = {
    {"human_phase_lost", FaultFamily::HumanPhase, ""},
    {"human_phase_jump", FaultFamily::HumanPhase, "cycle"},
    {"human_phase_frozen", FaultFamily::HumanPhase, ""},
    {"human_phase_stale", FaultFamily::HumanPhase, "s"},
    {"cadence_spike", FaultFamily::HumanPhase, "x"},
    {"imu_channel_dropped", FaultFamily::Imu, ""},
    {"imu_channel_saturated", FaultFamily::Imu, "unit of the channel"},
    {"imu_channel_stuck", FaultFamily::Imu, ""},
    {"imu_bias_step", FaultFamily::Imu, "unit of the channel"},
    {"imu_rate_halved", FaultFamily::Imu, ""},
    {"encoder_stale", FaultFamily::Encoder, "s"},
    {"encoder_nan", FaultFamily::Encoder, ""},
    {"encoder_stuck", FaultFamily::Encoder, ""},
    {"encoder_spike", FaultFamily::Encoder, "rad"},
    {"dt_jitter", FaultFamily::Timing, "x"},
    {"missed_step", FaultFamily::Timing, ""},
    {"sensing_delay_spike", FaultFamily::Timing, "steps"},
    {"torque_lost", FaultFamily::Actuator, ""},
    {"velocity_runaway", FaultFamily::Actuator, ""},
};

const KindInfo& info(FaultKind kind) {
  return kKinds[static_cast<int>(kind)];
}

}  // namespace

FaultFamily family_of(FaultKind kind) noexcept {
  return info(kind).family;
}

const char* fault_kind_name(FaultKind kind) noexcept {
  return info(kind).name;
}

const char* fault_magnitude_unit(FaultKind kind) noexcept {
  return info(kind).unit;
}

const char* fault_family_name(FaultFamily family) noexcept {
  switch (family) {
    case FaultFamily::HumanPhase:
      return "human_phase";
    case FaultFamily::Imu:
      return "imu";
    case FaultFamily::Encoder:
      return "encoder";
    case FaultFamily::Timing:
      return "timing";
    case FaultFamily::Actuator:
      return "actuator";
  }
  return "unknown";
}

FaultKind parse_fault_kind(const std::string& name) {
  std::string choices;
  for (int k = 0; k < kFaultKinds; ++k) {
    if (name == kKinds[k].name) return FaultKind(k);
    choices += (k ? ", " : "") + std::string(kKinds[k].name);
  }
  throw std::invalid_argument("unknown fault '" + name + "' (one of " + choices + ")");
}

}  // namespace phasesync_sim
