// The whole human-side chain measured against the true clock, without an exoskeleton (
// `phasesync-sim human`, docs/human-phase.md "In the simulator: the whole chain"):
//
//   kinematic human walking a scripted profile (HumanWalk) -> two-IMU model (noise, bias, drift,
//   jitter; simulate_imu_recording) -> JointAngleReconstructor -> HumanPhaseEstimator (hip =
//   reconstructed hip, thigh gyro optional), and beside it TimeBasedPhase fed the same hip.
//
// The truth is the walk's own unwrapped phase at each IMU sample time (HumanWalk integrates from
// a margin before t = 0, so its phase at 0 is not the initial value passed in). Every figure is
// taken at the IMU sample instants (about 19.75 Hz), where each estimate refers to.
//
// Profile (the default, as example 03 so the figures compare): 20 s segments at cadence 1.0 ->
// 0.9 -> 1.0 -> 1.1 -> 1.0 -> 1.3 -> 1.0, each change a smoothstep of cadence_ramp_s, then a
// GaitScript standstill (legs to the neutral pose over standstill_ramp_s, held standstill_s, back
// over standstill_ramp_s), then walking at 1.0 for go_s. Events: "start" at 0, one per cadence
// step at its segment start, "go" when the legs start moving again (end of the hold). Samples
// from the stop's start to "go" are not walking samples; the hold's samples are the standstill
// samples of the invalid-at-standstill check.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "phasesync/motion_bank.hpp"
#include "phasesync_sim/human/human_sensing.hpp"
#include "phasesync_sim/human/imu_model.hpp"

namespace phasesync_sim {

struct HumanEvalOptions {
  std::string reconstructor_path;  // empty: default_reconstructor_path()
  int variant = 0;
  std::uint64_t seed = 1;
  int repeats = 5;  // IMU seeds derived from (seed, repeat)
  bool use_thigh_gyro = true;
  double segment_s = 20.0;
  std::vector<double> cadences{1.0, 0.9, 1.0, 1.1, 1.0, 1.3, 1.0};
  // Amplitude variant of each segment (same length as cadences); empty: `variant` throughout.
  // An amplitude change at constant cadence is an event "to variant V".
  std::vector<int> variants;
  double cadence_ramp_s = 0.5;     // GaitScript::ramp_s: a cadence step within about half a stride
  double standstill_s = 5.0;       // Standstill::hold_s
  double standstill_ramp_s = 0.8;  // GaitScript::standstill_ramp_s (its default)
  double go_s = 20.0;
  double initial_phase_cycles = 0.0;
  double band_pct = 5.0;         // convergence band, % of the cycle
  double settle_window_s = 8.0;  // left out of the steady RMSE after every event
  ImuModelConfig imu{};
  phasesync::HumanPhaseEstimatorConfig<double> estimator{};  // reference phase set per variant
  std::string out_dir = "out/human";
  bool write_svg = true;
  bool quiet = false;
};

// One event of the profile and the span of samples it owns (until the next event).
struct HumanEvalEvent {
  std::string name;
  double at_s = 0.0;
  double end_s = 0.0;
};

// The script of the options' profile and its events (walking events only; the stop is not one).
struct HumanEvalProfile {
  GaitScript script;
  std::vector<HumanEvalEvent> events;
  double stop_start_s = 0.0, hold_start_s = 0.0, go_s = 0.0;
};
HumanEvalProfile make_human_eval_profile(const HumanEvalOptions& options);

// Figures of one phase estimate in one repeat. Convergence: seconds after the event from which the
// estimate stays valid and within band_pct of the truth until the next event; NaN if it never did.
struct PhaseEstimateMetrics {
  std::string name;
  double rmse_pct = 0.0;                // over valid walking samples
  double steady_rmse_pct = 0.0;         // the same, leaving out settle_window_s after every event
  double valid_pct = 0.0;               // of walking samples
  double max_abs_error_pct = 0.0;       // largest error of a valid walking sample
  std::vector<double> convergence_s;    // per HumanEvalProfile::events
  double standstill_invalid_pct = 0.0;  // of the hold's samples
};

struct JointErrorMetrics {
  std::string joint;
  double rmse_deg = 0.0, mae_deg = 0.0;
};

// Time series of one repeat (for the figure), one entry per IMU sample.
struct HumanEvalSeries {
  std::vector<double> t_s, true_phase, estimator_phase, time_based_phase;  // phases wrapped
  std::vector<double> true_hip_deg, reconstructed_hip_deg;                 // NaN during warm-up
  std::vector<unsigned char> estimator_valid, time_based_valid;
  // The estimator's mode (HumanPhaseMode) and frequency, and the walk's commanded cadence as a
  // frequency, for the error breakdown of tools/phase_error_breakdown.py.
  std::vector<unsigned char> estimator_mode;
  std::vector<double> estimator_frequency_hz, true_frequency_hz;
};

struct HumanEvalRepeat {
  std::uint64_t imu_seed = 0;
  std::size_t samples = 0;
  PhaseEstimateMetrics estimator, time_based;
  std::vector<JointErrorMetrics> reconstruction;  // hip, knee, ankle over the valid samples
  long estimator_errors = 0;                      // step() returned an error (bad input)
  HumanEvalSeries series;
};

struct HumanEvalResult {
  HumanEvalProfile profile;
  std::string reconstructor_path;
  std::vector<HumanEvalRepeat> repeats;
  double wall_time_s = 0.0;
};

// The IMU seed of repeat r (deterministic, well spread).
std::uint64_t human_eval_repeat_seed(std::uint64_t seed, int repeat);

// One repeat on already loaded models (the kinematic human and the reconstructor).
HumanEvalRepeat run_human_eval_repeat(const HumanEvalOptions& options,
                                      const HumanSensingModels& models,
                                      const phasesync::MotionBankView<double>& bank, int repeat);

// Loads the models and runs every repeat; throws std::runtime_error / std::invalid_argument on
// bad options or weights.
HumanEvalResult run_human_eval(const HumanEvalOptions& options,
                               const phasesync::MotionBankView<double>& bank);

// summary.json and table.md texts (exposed for tests), and everything written into out_dir
// (summary.json, table.md, human_phase.svg of repeat 0).
std::string human_eval_summary_json(const HumanEvalOptions& options, const HumanEvalResult& r);
std::string human_eval_table_md(const HumanEvalOptions& options, const HumanEvalResult& r);
void write_human_eval_outputs(const HumanEvalOptions& options, const HumanEvalResult& r);

}  // namespace phasesync_sim
