// The reconstructor's export (torch state -> ReconstructorWeights -> safetensors), Table I's
// metrics, and the evaluation of the exported file WITH THE HEADER on the test recordings, with
// its outputs (predictions.csv, predictions.svg, metrics.md).
#pragma once

#include <torch/torch.h>

#include <array>
#include <cstddef>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "phasesync/imu_recording.hpp"
#include "phasesync_sim/report/json_output.hpp"
#include "recon_net.hpp"
#include "recording_windows.hpp"

namespace phasesync_train::recon {

// Writes the network to path (through path.tmp and a rename), `provenance` in its metadata.
bool export_model(ReconNet& net, const std::filesystem::path& path, const std::string& provenance,
                  std::string& error);

struct JointMetrics {
  double mae = 0, rmse = 0, r2 = 0, r = 0;
  double ss_res = 0, ss_tot = 0;
};

struct Metrics {
  std::size_t windows = 0;
  JointMetrics joint[kJ];
  double mae = 0, rmse = 0, r2 = 0, r2_mean = 0;
};

// truth/pred: [n][J] in degrees.
Metrics metrics_of(const std::vector<std::array<double, kJ>>& truth,
                   const std::vector<std::array<double, kJ>>& pred);
// v with `digits` fixed decimals.
std::string fixed(double v, int digits);
// A figure with `digits` decimals, as metrics.json has always carried it.
phasesync_sim::Json rounded(double v, int digits);
phasesync_sim::Json metrics_json(const Metrics& m);
std::string metrics_markdown(const Metrics& m, const Metrics& b, const std::string& test_file);

// The exported file run by the header over one recording (appended to out).
struct HeaderEval {
  std::vector<double> time_s;
  std::vector<std::array<double, kJ>> truth_deg, pred_deg, baseline_deg;
  std::vector<std::array<double, kW * kC>> windows;  // raw, for the torch cross-check
  double max_abs_vs_torch_rad = std::numeric_limits<double>::quiet_NaN();
};

bool header_eval(const std::filesystem::path& model_path, const phasesync::ImuRecording& rec,
                 HeaderEval& out, std::string& error);
// Largest |torch - header| over the test windows, in radians.
double torch_vs_header(ReconNet& net, const Windows& w, const Scaling& s, const HeaderEval& h);
// RMSE in degrees of the torch model on windows (validation).
double torch_rmse_deg(ReconNet& net, const Windows& w, const Scaling& s);
void write_predictions(const std::filesystem::path& path, const HeaderEval& h);
void write_plot(const std::filesystem::path& path, const HeaderEval& h, const Metrics& m,
                double seconds);

}  // namespace phasesync_train::recon
