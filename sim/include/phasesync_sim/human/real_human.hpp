// The human of a timing study taken from a real recording (docs/real-data.md,
// "The timing study on a real human clock"): instead of the rollout's own clock, the human clock is
// a person's, the recording's heel-strike truth phase (its cadence follows the person), and the
// rule under test gets what the chain estimates from that person's IMU stream:
//
//   recording's 18 IMU channels (19.76 Hz) -> joint-angle reconstructor (default: the real-data
//   model) -> hip -> human-phase estimator -> minus the calibrated offset -> phi_h at the 60 Hz
//   control instant -> the rule.
//
// The person does not react to the robot, so the chain's causal output at every IMU sample is the
// same whether it runs inside the rollout or before it; it is run once per recording at load time
// (by evaluate_real, so the replay's chain is exactly the real-data evaluation's) and each rollout
// reads it sample by sample, never ahead of the control instant.
//
// Offset. A hip-based phase and a heel-strike phase differ by a person-dependent constant; the
// replay subtracts the offset a device would ship: the circular mean of the chain's fitted offsets
// on the OTHER recordings of the calibration set (real_eval.hpp's "calibrated", leave-one-out), or
// a given one.
//
// Time line. Rollout time t corresponds to recording time start_s + t: the chain has then run on
// the recording from its first sample, so with start_s >= 15 s the estimator has converged (the
// real-data evaluation's scoring start). A rollout that would run past the recording's end is
// refused (no looping: a loop would splice two strides together and break the truth).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "phasesync/human_phase_estimator.hpp"
#include "phasesync_sim/human/gait_signal.hpp"
#include "phasesync_sim/human/human_sensing.hpp"

namespace phasesync_sim {

// One recording with its chain replay, shared read-only by every rollout that plays it.
struct RealHumanReplay {
  std::string path;
  std::string name;                            // file name without folder and ".csv"
  std::vector<double> time_s;                  // from 0
  std::vector<double> truth_unwrapped_cycles;  // the heel-strike truth, unwrapped
  std::vector<double> estimate_phase_cycles;   // chain estimate, offset removed, [0, 1)
  std::vector<char> estimate_valid;
  std::vector<double> estimate_frequency_hz;
  std::vector<double> reconstructed_hip_rad, recorded_hip_rad;
  double offset_cycles = 0;        // subtracted from the chain's phase
  bool offset_calibrated = false;  // from other recordings (false: given)
  double median_stride_s = 1;
  double nominal_frequency_hz = 1;  // the estimator's (cadence = frequency / nominal)
  double duration_s() const { return time_s.empty() ? 0.0 : time_s.back(); }
  // The truth's unwrapped phase at recording time tau (linear between samples).
  double truth_at(double tau_s) const;
  // Mean cadence scale of the truth over [t0, t1] (recording time).
  double mean_cadence(double t0_s, double t1_s) const;
};

// Loads `paths` (recording CSVs with IMU channels and truth) and runs the chain on them and on
// `calibration` (the other recordings; may include the replayed ones, which are then left out of
// their own offset). Without `offset_cycles` every replay needs at least one other recording with
// a chain estimate. Throws std::runtime_error naming the file (load, missing truth or IMU
// channels, reconstructor).
std::vector<std::shared_ptr<const RealHumanReplay>> load_real_human_replays(
    const std::vector<std::string>& paths, const std::vector<std::string>& calibration,
    const std::string& reconstructor_path, std::optional<double> offset_cycles);

// The default calibration set: every *.csv next to the first replayed file.
std::vector<std::string> sibling_recordings(const std::string& path);

// A rollout's real human: a replay and where the rollout starts in it.
struct RealHumanConfig {
  std::shared_ptr<const RealHumanReplay> replay;  // null: no real human
  double start_s = 15.0;                          // recording time at rollout t = 0
};

// The chain's estimate and the truth at rollout time t (HumanPhaseEstimate as the sensed human's;
// true_phase_unwrapped is the recording's truth). Throws std::out_of_range past the recording.
HumanPhaseEstimate real_human_estimate(const RealHumanConfig& config, double t_s);

}  // namespace phasesync_sim
