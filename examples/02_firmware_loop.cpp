// 02_firmware_loop: the smallest firmware-style use of phasesync.
//
// What a controller does with the library, in the order it does it:
//   set-up (once, may allocate): load the source gait, build a fixed-size bank in static storage,
//                                validate and init a PhaseSynchronizer<float>;
//   loop (60 Hz, must not allocate): fill a SynchronizerInput from the sensors, call step(), act
//                                on the Result, send out.current (and the previews) to the
//                                joint controller.
// The sensors are synthetic here: a human phase estimate at cadence 1.1 that starts 0.1 cycle
// ahead and is flagged invalid for 1.5 s (the fallback), a robot that tracks the previous command,
// and one corrupted encoder sample (an error the loop must survive).
//
// A replaced global operator new counts every heap allocation; the program prints how many
// happened inside the loop and exits non-zero if there were any, if step() reported an error
// other than the injected encoder fault, or if that fault went unreported.
#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <new>
#include <string>

#include "phasesync/io/source_gait.hpp"
#include "phasesync/motion_family.hpp"
#include "phasesync/phasesync.hpp"

#ifndef PHASESYNC_DATA_DIR
#define PHASESYNC_DATA_DIR "data"
#endif

// --- Allocation counter: every global operator new goes through here -----------------------------
namespace {
std::atomic<long> g_allocations{0};
void* counted_malloc(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* counted_aligned_malloc(std::size_t n, std::align_val_t a) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  const auto align = static_cast<std::size_t>(a);
  if (void* p = std::aligned_alloc(align, ((n == 0 ? 1 : n) + align - 1) / align * align)) return p;
  throw std::bad_alloc();
}
}  // namespace
void* operator new(std::size_t n) {
  return counted_malloc(n);
}
void* operator new[](std::size_t n) {
  return counted_malloc(n);
}
void* operator new(std::size_t n, std::align_val_t a) {
  return counted_aligned_malloc(n, a);
}
void* operator new[](std::size_t n, std::align_val_t a) {
  return counted_aligned_malloc(n, a);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}

namespace {

using namespace phasesync;
using S = float;  // a microcontroller's FPU is single precision

// Static storage, as on a microcontroller: no heap, sizes fixed at compile time. One variant
// (nominal, ID 0) of 62 frames is ~25 kB of float; the paper's 17-variant bank would be ~17x that.
MotionBank<S, 1, paper::kFramesPerCycle> g_bank;
PhaseSynchronizer<S> g_sync;
SynchronizerInput<S> g_in;
SynchronizerOutput<S> g_out;

}  // namespace

int main(int argc, char** argv) {
  std::string gait_csv = std::string(PHASESYNC_DATA_DIR) + "/nominal_gait_fukuchi2018.csv";
  double duration_s = 20.0;
  CLI::App app{"Minimal firmware-style loop around PhaseSynchronizer<float>::step()"};
  app.add_option("--gait-csv", gait_csv, "Source gait CSV")
      ->type_name("FILE")
      ->capture_default_str();
  app.add_option("--duration", duration_s, "Loop time, s")
      ->capture_default_str()
      ->type_name("SECONDS")
      ->check(CLI::Range(12.0, 3600.0));  // every scripted event happens before t = 12 s
  CLI11_PARSE(app, argc, argv);

  // ---- Set-up: runs once at boot; allowed to allocate and to fail loudly ------------------------
  SourceGait<S> source;
  std::string error;
  if (!load_nominal_gait_csv(gait_csv, source, &error)) {
    std::fprintf(stderr, "set-up: %s\n", error.c_str());
    return 1;
  }
  // Build only the first design entry (variant 0, nominal) into the one-variant bank.
  if (const Validation v =
          build_motion_bank(ExoskeletonModel<S>{}, source, kPaperVariantDesign, 1, g_bank);
      !v) {
    std::fprintf(stderr, "set-up: motion bank: %s\n", v.message);
    return 1;
  }

  SynchronizerConfig<S> config;  // paper defaults: HCA, k_h = 6, k_r = 1.5, b = 0.10
  config.human_phase_loss = HumanPhaseLossPolicy::ContinueRobotRelative;  // fallback: RRC
  config.hold_cadence_on_loss = true;  // keep the last good cadence while the phase is lost
  config.max_human_phase_age_s = S(0.1);
  // validate() explains a rejected configuration with a static string (it never allocates).
  if (const Validation v = PhaseSynchronizer<S>::validate(g_bank.view(), config); !v) {
    std::fprintf(stderr, "set-up: synchronizer config rejected: %s\n", v.message);
    return 1;
  }
  g_sync.init(g_bank.view(), config);
  std::printf("set-up: bank %d variant x %d frames (%zu bytes static), synchronizer %zu bytes\n",
              g_bank.num_variants(), g_bank.frames_per_cycle(), sizeof g_bank, sizeof g_sync);

  // ---- The control loop: nothing below this line may allocate -----------------------------------
  const S dt = S(1) / S(paper::kControlRateHz);
  const long steps = std::lround(duration_s * paper::kControlRateHz);
  const double f_nom = g_bank.view().nominal_cycle_frequency_hz();
  const double human_cadence = 1.1;
  double human_phase = 0.1;                   // synthetic wearable phase estimate, unwrapped cycles
  ReferenceFrame<S> command = g_out.current;  // what the joint controller is tracking
  bool have_command = false;
  long ok = 0, degraded = 0, faults = 0, unexpected = 0, injected_rejected = 0;
  bool lost = false;
  double worst_step_us = 0.0;
  const long allocations_before = g_allocations.load();

  for (long k = 0; k < steps; ++k) {
    const double t = double(k) * double(dt);

    // 1. Sensors -> input. The human phase is flagged invalid for 8.0 s <= t < 9.5 s.
    g_in.human_phase_cycles = S(wrap_unit_cycles(human_phase));
    g_in.human_phase_valid = !(t >= 8.0 && t < 9.5);
    g_in.human_phase_age_s = S(0);
    g_in.cadence_scale = S(human_cadence);
    g_in.dt_s = dt;
    if (have_command) {  // the robot reached last step's command
      g_in.joint_position_rad = command.joint_position_rad;
      g_in.joint_velocity_radps = command.joint_velocity_radps;
    }
    // The fault comes at t = 11 s: after the phase-loss window, and inside the shortest --duration
    // (12 s) so that every allowed run checks it.
    const bool inject_fault = k == long(11.0 * paper::kControlRateHz);
    if (inject_fault) g_in.joint_velocity_radps[2] = std::numeric_limits<S>::quiet_NaN();

    // 2. One synchronizer step.
    const auto t0 = std::chrono::steady_clock::now();
    const Result r = g_sync.step(g_in, g_out);
    const auto t1 = std::chrono::steady_clock::now();
    const double us = std::chrono::duration<double, std::micro>(t1 - t0).count();
    if (us > worst_step_us) worst_step_us = us;

    // 3. Act on the result. Errors leave the synchronizer exactly as it was, so the safe reaction
    //    to a transient sensor fault is to hold the previous command and try again next step.
    switch (r) {
      case Result::Ok:
        ++ok;
        if (lost) {
          std::printf("t = %5.2f s  human phase back: e_h = %+.3f cycle, HCA resumes smoothly\n", t,
                      double(g_out.human_error_cycles));
          lost = false;
        }
        command = g_out.current;
        have_command = true;
        break;
      case Result::HumanPhaseUnavailable:  // degraded but working: documented fallback
        ++degraded;
        if (!lost) {
          std::printf("t = %5.2f s  human phase unavailable: robot-relative on held cadence %.2f\n",
                      t, double(g_out.descriptor.cadence_scale));
          lost = true;
        }
        command = g_out.current;
        have_command = true;
        break;
      case Result::ErrorNonFinite:    // corrupted sample (NaN/Inf)
      case Result::ErrorStaleSensor:  // encoder older than max_encoder_age_s
        ++faults;
        if (inject_fault && r == Result::ErrorNonFinite) ++injected_rejected;
        std::printf("t = %5.2f s  %s: holding the previous command\n", t, to_string(r));
        break;  // a real controller would also stop safely after N consecutive faults
      case Result::ErrorNonPositiveTimeStep:
      case Result::ErrorNonPositiveCadence:
      case Result::ErrorIndexOutOfRange:
      case Result::ErrorInvalidConfig:
      case Result::ErrorNotInitialized:
      case Result::ErrorMagnitudeOutOfRange:
      case Result::ResumedAfterHold:      // GaitController::step_or_hold only, never
      case Result::ErrorWatchdogTripped:  // returned by PhaseSynchronizer::step
        ++faults;  // programming or configuration errors: a real controller stops here
        std::printf("t = %5.2f s  %s: stop\n", t, to_string(r));
        break;
    }
    if (is_error(r) && !inject_fault) ++unexpected;

    // 4. (Send `command` and g_out.previews to the joint controller here.)
    human_phase += human_cadence * f_nom * double(dt);
  }
  const long loop_allocations = g_allocations.load() - allocations_before;

  // ---- Report
  // -------------------------------------------------------------------------------------
  const SynchronizerDiagnostics<S>& d = g_sync.diagnostics();
  std::printf(
      "steps %ld: Ok %ld, HumanPhaseUnavailable %ld, errors %ld (injected fault rejected: "
      "%s)\n",
      steps, ok, degraded, faults, injected_rejected == 1 ? "yes" : "NO");
  std::printf("final e_h %+.4f cycle, e_r bar %+.4f cycle, jumps %lld, saturated steps %lld\n",
              double(g_out.human_error_cycles), double(g_out.filtered_robot_error_cycles),
              static_cast<long long>(d.jumps), static_cast<long long>(d.saturated_steps));
  std::printf("worst step() time %.2f us; heap allocations in the loop: %ld\n", worst_step_us,
              loop_allocations);
  if (loop_allocations > 0 || unexpected > 0 || injected_rejected != 1) {
    std::fprintf(stderr, "FAILED: allocations %ld, unexpected errors %ld, injected fault %s\n",
                 loop_allocations, unexpected, injected_rejected == 1 ? "rejected" : "missed");
    return 2;
  }
  return 0;
}
