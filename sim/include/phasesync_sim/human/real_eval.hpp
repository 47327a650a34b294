// The human side on recordings from people (docs/real-data.md): the human-phase
// estimator run on a recording, scored against a truth phase the estimator never sees.
//
// Per recording, three estimates of the phase:
//   Recorded  the estimator on the recorded hip angle (and the thigh gyro, if configured);
//   Chain     the whole chain: 18 IMU channels -> joint-angle reconstructor -> hip -> estimator
//             (only for full recordings and with a reconstructor);
//   TimeBased the time-based baseline (time_based_phase.hpp) on the recorded hip angle.
// Metrics, over the samples from skip_s on: phase RMSE and MAE (% of a cycle) over the valid
// samples, the share of valid samples, and the convergence time (from which on the estimate stays
// valid and within converged_tolerance_cycles of the truth). A hip-based phase and a heel-strike
// phase differ by a constant that depends on the person, so every figure comes twice: with the
// offset fitted on the recording itself (circular mean of estimate - truth, an upper bound of
// what a device achieves) and with the offset calibrated on the OTHER recordings
// (leave-one-out: the circular mean of their fitted offsets, what a device would ship).
#pragma once

#include <array>
#include <limits>
#include <string>
#include <vector>

#include "phasesync/heel_contact_calibration.hpp"
#include "phasesync/human_phase_estimator.hpp"
#include "phasesync_sim/human/gait_signal.hpp"

namespace phasesync_sim {

enum class RealEstimate : int { Recorded = 0, Chain = 1, TimeBased = 2 };
inline constexpr int kRealEstimates = 3;
const char* real_estimate_name(RealEstimate e);
struct RealRecordingResult;
// The estimate's name on one recording: "recorded thigh" for a recording of thigh_rad.
std::string real_estimate_label(const RealRecordingResult& rec, RealEstimate e);

struct RealEvalConfig {
  phasesync::HumanPhaseEstimatorConfig<double> estimator{};
  // Feed the thigh's sagittal rate to the estimator's phase portrait when the file has one (as
  // the sensed chain does, HumanSensingConfig::use_thigh_gyro).
  bool use_thigh_rate = true;
  double skip_s = 15.0;                      // scoring starts 15 s in (docs/real-data.md)
  double converged_tolerance_cycles = 0.05;  // docs/human-phase.md's convergence criterion
  std::string reconstructor_path;            // empty: no chain
  // The baseline's event phase and running-mean time constant (time_based_phase.hpp).
  double baseline_event_phase_cycles = 0.0;
  double baseline_time_constant_s = 2.0;
  // The calibration walk (docs/changing-gait.md): the offset learned from the heel contacts of
  // the first calibration.strides strides at which the estimate is valid; scored only after them.
  phasesync::HeelContactCalibrationConfig<double> calibration{};
};

struct PhaseTrace {
  std::vector<double> phase_cycles;  // [0, 1); the held value while invalid
  std::vector<char> valid;
  std::vector<char> mode;            // HumanPhaseMode (estimator runs only)
  std::vector<double> frequency_hz;  // the estimator's cadence estimate (estimator runs only)
};

// Every share, RMSE and MAE is NaN over no sample (sample_stats.hpp): the table prints "—" and a
// note with `missing`, summary.json null.
struct PhaseMetrics {
  bool available = false;      // the estimate exists, the recording has truth and a valid sample
  std::string missing;         // why not available ("" when it is)
  std::size_t considered = 0;  // samples from skip_s on
  std::size_t scored = 0;      // valid samples from skip_s on (with truth)
  double valid_share = std::numeric_limits<double>::quiet_NaN();      // of the considered ones
  double valid_share_all = std::numeric_limits<double>::quiet_NaN();  // of every sample
  double fitted_offset_cycles = 0;
  double rmse_pct = 0, mae_pct = 0;  // fitted offset
  bool calibrated = false;           // another recording to calibrate on
  double calibrated_offset_cycles = 0;
  double calibrated_rmse_pct = 0, calibrated_mae_pct = 0;  // leave-one-out offset
  double convergence_s = -1;                               // -1: never converged
  // Heel-contact calibration walk: the offset from the first strides' contacts, scored over the
  // valid samples after both skip_s and the walk's last contact (none: no contacts to use).
  bool heel_calibrated = false;
  double heel_offset_cycles = 0;
  double heel_window_end_s = 0;  // time of the last calibration contact, s from the start
  std::size_t heel_scored = 0;
  double heel_rmse_pct = 0, heel_mae_pct = 0;
};

// Table I's figures for one joint of the chain's reconstruction against the recording's angle
// targets (IMU-derived on the TUM walks), over the samples with a valid reconstruction.
struct JointFit {
  std::size_t samples = 0;
  double mae_deg = 0, rmse_deg = 0, r2 = 0;
};

struct RealRecordingResult {
  std::string name;  // file name without the folder and ".csv"
  std::string path;
  std::size_t samples = 0;
  double duration_s = 0;
  bool has_truth = false;
  bool thigh_angle = false;  // the recorded angle is thigh_rad, not hip_rad (labels only)
  bool has_rate = false;     // a thigh gyro column the estimator can use
  std::array<PhaseTrace, kRealEstimates> traces;
  std::array<PhaseMetrics, kRealEstimates> metrics;
  std::vector<double> chain_hip_rad;         // the reconstructed hip (Chain), empty without it
  std::array<JointFit, 3> reconstruction{};  // hip, knee, ankle (Chain only)
};

// Pooled over every scored sample of every recording.
struct PooledMetrics {
  bool available = false;
  std::size_t scored = 0;
  double rmse_pct = 0, mae_pct = 0;
  bool calibrated = false;
  double calibrated_rmse_pct = 0, calibrated_mae_pct = 0;
  double valid_share = 0;
  bool heel_calibrated = false;  // every available recording had a calibration walk
  double heel_rmse_pct = 0, heel_mae_pct = 0;
};

struct RealEvalResult {
  RealEvalConfig config;
  std::vector<RealRecordingResult> recordings;
  std::array<PooledMetrics, kRealEstimates> pooled;
  std::array<JointFit, 3> pooled_reconstruction{};  // every chain recording's valid samples
};

// The reconstructor trained on the real TUM walks (data/models/README.md), the default of the
// real-data evaluation: on a real wearer it beats the synthetic-trained one (docs/real-data.md).
std::string real_reconstructor_path();

// Runs the three estimates on every signal and scores them. Throws std::runtime_error if the
// reconstructor cannot be loaded or the estimator configuration is invalid.
RealEvalResult evaluate_real(const std::vector<GaitSignal>& signals, const RealEvalConfig& config);

// table.md's text: one row per recording and estimate, then the pooled rows.
std::string real_eval_table(const RealEvalResult& result);

// summary.json, table.md, samples.csv (one row per sample and recording) and
// <recording>.svg in out_dir, staged and committed with output_directory.hpp's rule: out_dir is
// complete (with its COMPLETE mark) or absent, and an earlier run there is replaced only with
// `overwrite`. Throws std::runtime_error on I/O failure or a refused out_dir.
void write_real_eval(const RealEvalResult& result, const std::vector<GaitSignal>& signals,
                     const std::string& out_dir, bool overwrite);

}  // namespace phasesync_sim
