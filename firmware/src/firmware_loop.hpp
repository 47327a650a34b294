// The firmware loop of example 02 as a bare-metal program runs it: the whole control step from
// data in flash (phasesync-flash-header output), on a fixed synthetic input sequence, so the same
// source built for the host (x86, float) and for a Cortex-M7 (QEMU) must give the same joint
// targets. Three configurations, for the size, stack and instruction-count figures of
// bench/README.md:
//   1  the synchronizer alone                 (PhaseSynchronizer<float>, bank in flash)
//   2  the synchronizer with the actor        (GaitController + FixedRecurrentActor, Eq. 7)
//   3  the whole chain                        (2 + JointAngleReconstructorView on synthetic IMU
//                                              samples + HumanPhaseEstimator feeding phi_h)
// The inputs are built from + and * only (no libm), so both builds see bit-identical inputs; the
// robot reaches each command one step later (as in example 02), which closes the loop through the
// encoders. One NaN encoder sample at step 300 must be refused (and change nothing). Configurations
// 2 and 3 run GaitController::step_or_hold (docs/decisions.md, "Hold and watchdog"): the refused
// step holds the last targets and the next one reports ResumedAfterHold; a burst of NaN samples
// (steps 360-367) outlasts the watchdog (6 steps), which trips, and the loop (the caller) clears it
// at the first input the controller accepts again.
//
// Output, one line per step: "s <step> <result> <q0> ... <q5>" with q the joint targets (config 1:
// the reference joint positions; 0 on an error) as the hex bits of the float, then "n <step>
// <ticks>" when the platform counts, and "end <steps> <ok> <degraded> <errors> <fault_refused>
// <trips>".
#pragma once

#ifndef PHASESYNC_FIRMWARE_CONFIG
#define PHASESYNC_FIRMWARE_CONFIG 2
#endif

#include <cstdint>
#include <cstring>

// Everything outside phasesync/io/ (the realtime_umbrella_headers test checks that the Cortex-M7
// build reads no io/ header): the reconstructor is the view over flash weights.
#include "phasesync/realtime.hpp"

#include "firmware_data.hpp"

namespace firmware {

using S = float;
inline constexpr int kSteps = 600;       // 10 s at 60 Hz, through the human-phase loss window
inline constexpr int kFaultStep = 300;   // NaN encoder sample
inline constexpr int kBurstBegin = 360;  // NaN encoder samples, longer than the watchdog
inline constexpr int kBurstEnd = 368;
inline constexpr int kLossBegin = 420;  // human phase flagged invalid for 1 s
inline constexpr int kLossEnd = 480;
inline constexpr int kImuEvery = 3;  // one IMU sample per 3 control steps (20 Hz)

// What the program needs from its platform.
struct Platform {
  void (*write)(const char* text);  // one line of output
  std::uint32_t (*ticks)();         // a down-counting timer, or null
};

namespace detail {

inline char* put_hex(char* p, std::uint32_t v) {
  for (int i = 7; i >= 0; --i) {
    const unsigned d = (v >> (4 * i)) & 0xFu;
    *p++ = static_cast<char>(d < 10 ? '0' + d : 'a' + d - 10);
  }
  return p;
}
inline char* put_int(char* p, long v) {
  char tmp[24];
  int n = 0;
  const bool neg = v < 0;
  unsigned long u = neg ? static_cast<unsigned long>(-v) : static_cast<unsigned long>(v);
  do {
    tmp[n++] = static_cast<char>('0' + u % 10);
    u /= 10;
  } while (u != 0);
  if (neg) *p++ = '-';
  while (n > 0) *p++ = tmp[--n];
  return p;
}
inline std::uint32_t bits(S v) {
  std::uint32_t u;
  std::memcpy(&u, &v, sizeof u);
  return u;
}

// Wrapped phase without libm: x - floor(x) for |x| < 2^23.
inline S wrap01(S x) {
  S r = x - static_cast<S>(static_cast<long>(x));
  if (r < S(0)) r += S(1);
  return r;
}
// Triangle wave in [-1, 1] of a phase in cycles.
inline S triangle(S phase) {
  const S p = wrap01(phase);
  const S d = p < S(0.5) ? p : S(1) - p;
  return S(4) * d - S(1);
}

}  // namespace detail

// Static storage: nothing on the heap, nothing big on the stack.
struct State {
#if PHASESYNC_FIRMWARE_CONFIG == 1
  phasesync::PhaseSynchronizer<S> sync;
  phasesync::SynchronizerOutput<S> sync_out;
#else
  phasesync::FixedRecurrentActor<S> actor;
  phasesync::GaitController<S, phasesync::FixedRecurrentActor<S>> control;
  phasesync::GaitControllerOutput<S> out;
#endif
#if PHASESYNC_FIRMWARE_CONFIG >= 3
  phasesync::JointAngleReconstructorView<S> reconstructor;
  phasesync::JointAngleReconstructorView<S>::Scratch reconstructor_scratch;
  phasesync::HumanPhaseEstimator<S> human;
  phasesync::HumanPhaseEstimatorOutput<S> human_out;
#endif
};

// One function of about 130 lines on purpose: the stack high-water mark ("stack" line) and the
// per-step counts in bench/README.md are this function's. Split into set-up, input, human side
// and output helpers, the step lines stayed identical but the stack moved (1,676 -> 1,308 B,
// 2,116 -> 2,316 B, 48,324 -> 47,700 B for configurations 1-3), so the figures would be new ones.
inline int run(State& st, const Platform& platform) {
  using namespace phasesync;
  const MotionBankView<S> bank = firmware_data::bank();
  GaitControllerConfig<S> config;  // paper defaults: HCA, k_h 6, k_r 1.5, b 0.10
  config.synchronizer.initial_cadence_scale = S(1.1);
  config.joint_targets = JointTargetMap<S>::from_model(ExoskeletonModel<S>{});
#if PHASESYNC_FIRMWARE_CONFIG == 1
  if (is_error(st.sync.init(bank, config.synchronizer))) return 10;
#else
  if (is_error(st.actor.bind(firmware_data::actor()))) return 11;
  if (is_error(st.control.init(bank, config, &st.actor))) return 12;
#endif
#if PHASESYNC_FIRMWARE_CONFIG >= 3
  if (is_error(st.reconstructor.bind(firmware_data::reconstructor_weights(),
                                     st.reconstructor_scratch))) {
    return 13;
  }
  if (is_error(st.human.configure(HumanPhaseEstimatorConfig<S>{}))) return 14;
#endif

  const S dt = S(1) / S(paper::kControlRateHz);
  const S cadence = S(1.1);
  const S phase_per_step = cadence * bank.nominal_cycle_frequency_hz() * dt;
  S human_phase = S(0.1);
  JointVector<S> q_sensed = bank.frame(0, 0).joint_position_rad;
  JointVector<S> qd_sensed = JointVector<S>::Zero();
  long ok = 0, degraded = 0, errors = 0, fault_refused = 0, trips = 0;
  char line[160];

  for (int k = 0; k < kSteps; ++k) {
    GaitControllerInput<S> in;
    in.human.phase_cycles = detail::wrap01(human_phase);
    in.human.cadence_scale = cadence;
    in.human.valid = !(k >= kLossBegin && k < kLossEnd);
    in.sensors.joint_position_rad = q_sensed;
    in.sensors.joint_velocity_radps = qd_sensed;
    // Torso: a small pitch sway, as a unit quaternion built without trigonometry.
    const S sway = S(0.02) * detail::triangle(human_phase);
    in.sensors.torso_orientation = Quat<S>(S(1), S(0), sway, S(0));
    in.sensors.torso_angular_velocity_radps = Vec3<S>(S(0), S(0.1) * sway, S(0));
    in.dt_s = dt;
    if (k == kFaultStep || (k >= kBurstBegin && k < kBurstEnd)) {
      in.sensors.joint_velocity_radps[2] = __builtin_nanf("");
    }

    const std::uint32_t t0 = platform.ticks ? platform.ticks() : 0u;
#if PHASESYNC_FIRMWARE_CONFIG >= 3
    if (k % kImuEvery == 0) {
      // Two IMUs on thigh and shank: acceleration, rate and attitude as triangle waves of the
      // wearer's phase (deterministic; the reconstructor turns them into a hip angle).
      ReconstructorInput<S> rin;
      for (int c = 0; c < 18; ++c) {
        rin.imu[c] = (S(0.5) + S(0.05) * S(c)) * detail::triangle(human_phase + S(0.05) * S(c));
      }
      ReconstructorOutput<S> rout;
      if (!is_error(st.reconstructor.step(rin, rout)) && rout.valid) {
        HumanPhaseEstimatorInput<S> hin;
        hin.hip_angle_rad = rout.hip_rad();
        hin.dt_s = dt * S(kImuEvery);
        st.human.step(hin, st.human_out);
      }
    }
    if (st.human_out.valid) {
      in.human.phase_cycles = st.human_out.phase_cycles;
      in.human.cadence_scale = st.human_out.cadence_scale;
    }
#endif
#if PHASESYNC_FIRMWARE_CONFIG == 1
    const Result r = st.sync.step(synchronizer_input(in), st.sync_out);
    const JointVector<S>& q_out = st.sync_out.current.joint_position_rad;
    const JointVector<S>& qd_out = st.sync_out.current.joint_velocity_radps;
#else
    // The caller's decision after a trip: resume once the controller accepts the input again.
    if (st.control.watchdog_tripped() && !is_error(st.control.check_input(in))) {
      st.control.clear_watchdog();
    }
    const bool was_tripped = st.control.watchdog_tripped();
    const Result r = st.control.step_or_hold(in, st.out);
    if (!was_tripped && st.control.watchdog_tripped()) ++trips;
    const JointVector<S>& q_out = st.out.joint_target_rad;
    const JointVector<S>& qd_out = st.out.reference.current.joint_velocity_radps;
#endif
    const std::uint32_t t1 = platform.ticks ? platform.ticks() : 0u;

    if (is_error(r)) {
      ++errors;
      if (k == kFaultStep && r == Result::ErrorNonFinite) ++fault_refused;
    } else {
      if (r == Result::Ok)
        ++ok;
      else
        ++degraded;
      q_sensed = q_out;  // the robot reaches this command by the next step
      qd_sensed = qd_out;
    }
    char* p = line;
    *p++ = 's';
    *p++ = ' ';
    p = detail::put_int(p, k);
    *p++ = ' ';
    p = detail::put_int(p, static_cast<long>(r));
    for (int j = 0; j < kNumJoints; ++j) {
      *p++ = ' ';
#if PHASESYNC_FIRMWARE_CONFIG == 1
      p = detail::put_hex(p, detail::bits(is_error(r) ? S(0) : q_out[j]));
#else
      p = detail::put_hex(p, detail::bits(q_out[j]));  // new, or held on an error
#endif
    }
    *p++ = '\n';
    *p = '\0';
    platform.write(line);
    if (platform.ticks) {
      p = line;
      *p++ = 'n';
      *p++ = ' ';
      p = detail::put_int(p, k);
      *p++ = ' ';
      p = detail::put_int(p, static_cast<long>(t0 - t1));
      *p++ = '\n';
      *p = '\0';
      platform.write(line);
    }
    human_phase += phase_per_step;
  }
  char* p = line;
  const char* tag = "end ";
  while (*tag) *p++ = *tag++;
  p = detail::put_int(p, kSteps);
  *p++ = ' ';
  p = detail::put_int(p, ok);
  *p++ = ' ';
  p = detail::put_int(p, degraded);
  *p++ = ' ';
  p = detail::put_int(p, errors);
  *p++ = ' ';
  p = detail::put_int(p, fault_refused);
  *p++ = ' ';
  p = detail::put_int(p, trips);
  *p++ = '\n';
  *p = '\0';
  platform.write(line);
  // The single NaN and the burst refused; with the watchdog (configurations 2, 3) the burst trips
  // it once and both the hold after step 300 and the clear after the burst are reported as
  // ResumedAfterHold (counted with the degraded steps).
  constexpr long kBurst = kBurstEnd - kBurstBegin;
#if PHASESYNC_FIRMWARE_CONFIG == 1
  const bool as_designed = errors == 1 + kBurst && trips == 0;
#else
  const bool as_designed = errors == 1 + kBurst && trips == 1;
#endif
  return (as_designed && fault_refused == 1) ? 0 : 20;
}

}  // namespace firmware
