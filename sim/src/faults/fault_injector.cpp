#include "phasesync_sim/faults/fault_injector.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "phasesync_sim/physics/exo_sim.hpp"

namespace phasesync_sim {

namespace {

// Readings kept for the sensing-delay spike (1 s at 60 Hz).
constexpr std::size_t kHistory = 60;

int clamp_target(int target, int size) {
  return std::clamp(target, 0, size - 1);
}

}  // namespace

FaultInjector::FaultInjector(const FaultSchedule& schedule)
    : schedule_(schedule),
      rng_(schedule.seed ^ 0xfa017ULL),
      captured_(schedule.faults.size(), false),
      held_value_(schedule.faults.size(), 0.0),
      held_value2_(schedule.faults.size(), 0.0) {}

bool FaultInjector::any_active(double t_s) const {
  for (const Fault& f : schedule_.faults) {
    if (f.active(t_s)) return true;
  }
  return false;
}

void FaultInjector::human(double t_s, phasesync::HumanPhaseSample<double>& h) {
  for (std::size_t i = 0; i < schedule_.faults.size(); ++i) {
    const Fault& f = schedule_.faults[i];
    if (!f.active(t_s)) continue;
    switch (f.kind) {
      case FaultKind::HumanPhaseLost:
        h.valid = false;
        break;
      case FaultKind::HumanPhaseJump:
        h.phase_cycles = phasesync::wrap_unit_cycles(h.phase_cycles + f.magnitude);
        break;
      case FaultKind::HumanPhaseFrozen:
        if (!captured_[i]) {
          captured_[i] = true;
          held_value_[i] = h.phase_cycles;
          held_value2_[i] = h.cadence_scale;
        }
        h.phase_cycles = held_value_[i];
        h.cadence_scale = held_value2_[i];
        break;
      case FaultKind::HumanPhaseStale:
        h.age_s = f.magnitude;
        break;
      case FaultKind::CadenceSpike:
        h.cadence_scale *= f.magnitude;
        break;
      default:
        break;
    }
  }
}

bool FaultInjector::imu_sample(double t_s, std::array<double, phasesync::kImuChannels>& imu) {
  bool keep = true;
  for (std::size_t i = 0; i < schedule_.faults.size(); ++i) {
    const Fault& f = schedule_.faults[i];
    if (!f.active(t_s)) continue;
    const auto c = std::size_t(clamp_target(f.target, phasesync::kImuChannels));
    switch (f.kind) {
      case FaultKind::ImuChannelDropped:
        imu[c] = 0.0;
        break;
      case FaultKind::ImuChannelSaturated:
        imu[c] = std::clamp(imu[c], -std::fabs(f.magnitude), std::fabs(f.magnitude));
        break;
      case FaultKind::ImuChannelStuck:
        if (!captured_[i]) {
          captured_[i] = true;
          held_value_[i] = imu[c];
        }
        imu[c] = held_value_[i];
        break;
      case FaultKind::ImuBiasStep:
        imu[c] += f.magnitude;
        break;
      case FaultKind::ImuRateHalved:
        keep = keep && !imu_odd_;
        imu_odd_ = !imu_odd_;
        break;
      default:
        break;
    }
  }
  return keep;
}

void FaultInjector::sensors(double t_s, phasesync::ControlSensors<double>& s) {
  history_.push_back(s);
  if (history_.size() > kHistory) history_.erase(history_.begin());
  for (std::size_t i = 0; i < schedule_.faults.size(); ++i) {
    const Fault& f = schedule_.faults[i];
    if (f.kind != FaultKind::SensingDelaySpike || !f.active(t_s)) continue;
    const auto lag = std::size_t(std::clamp(std::lround(f.magnitude), 0L, long(kHistory) - 1));
    const std::size_t back = std::min(lag, history_.size() - 1);
    const double age = s.encoder_age_s;
    s = history_[history_.size() - 1 - back];
    s.encoder_age_s = age + double(back) * kControlDt;
  }
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0; i < schedule_.faults.size(); ++i) {
    const Fault& f = schedule_.faults[i];
    if (!f.active(t_s)) continue;
    const int j = clamp_target(f.target, phasesync::kNumJoints);
    switch (f.kind) {
      case FaultKind::EncoderStale:
        s.encoder_age_s = std::max(s.encoder_age_s, f.magnitude);
        break;
      case FaultKind::EncoderNaN:
        s.joint_position_rad[j] = kNaN;
        s.joint_velocity_radps[j] = kNaN;
        break;
      case FaultKind::EncoderStuck:
        if (!captured_[i]) {
          captured_[i] = true;
          held_value_[i] = s.joint_position_rad[j];
        }
        s.joint_position_rad[j] = held_value_[i];
        s.joint_velocity_radps[j] = 0.0;
        break;
      case FaultKind::EncoderSpike:
        // One control step only, whatever the duration: the first active step.
        if (!captured_[i]) {
          captured_[i] = true;
          s.joint_position_rad[j] += f.magnitude;
        }
        break;
      default:
        break;
    }
  }
}

bool FaultInjector::missed_step(double t_s) const {
  for (const Fault& f : schedule_.faults) {
    if (f.kind == FaultKind::MissedStep && f.active(t_s)) return true;
  }
  return false;
}

double FaultInjector::control_dt(double t_s, double nominal_s) {
  if (missed_step(t_s)) {
    ++missed_in_a_row_;
    return nominal_s;
  }
  // The first step after missed ones measures the whole time since the last step that ran.
  double dt = nominal_s * double(1 + missed_in_a_row_);
  missed_in_a_row_ = 0;
  for (const Fault& f : schedule_.faults) {
    if (f.kind != FaultKind::DtJitter || !f.active(t_s)) continue;
    const double m = std::max(1.0, f.magnitude);
    dt *= std::exp(rng_.uniform(-std::log(m), std::log(m)));
  }
  return dt;
}

void FaultInjector::actuators(double t_s, const phasesync::ExoskeletonModel<double>& model,
                              JointVector& capability, JointVector& q_des) const {
  for (const Fault& f : schedule_.faults) {
    if (!f.active(t_s)) continue;
    const int j = clamp_target(f.target, phasesync::kNumJoints);
    if (f.kind == FaultKind::TorqueLost) capability[j] = 0.0;
    // A runaway: the joint is commanded to its stop, so the drive runs at the speed its
    // torque-speed envelope allows until the stop holds it.
    if (f.kind == FaultKind::VelocityRunaway) {
      q_des[j] = f.magnitude < 0 ? model.joint_lower_rad[j] : model.joint_upper_rad[j];
    }
  }
}

}  // namespace phasesync_sim
