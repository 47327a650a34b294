// The reconstructor's data: the IMU recordings split by whole recordings into training,
// validation and test (load_split), the training set's scaling, and the standardized windows of 32
// samples (stride 1) inside one recording, never across two.
#pragma once

#include <torch/torch.h>

#include <string>
#include <vector>

#include "phasesync/imu_recording.hpp"
#include "recon_net.hpp"

namespace phasesync_train::recon {

struct Split {
  std::vector<phasesync::ImuRecording> train, val, test;
};

// The recording files of `data` (files, or directories whose recording_*.csv are taken in name
// order); the last `test` are the test recordings, the `val` before them the validation ones.
bool load_split(const std::vector<std::string>& data, int test, int val, Split& split,
                std::string& error);

struct Scaling {
  torch::Tensor in_mean, in_std, out_mean, out_std;  // float64
};

constexpr double kMinSpread = 0.02;

// Per-channel standard deviation across the training recordings of their mean standardized input.
torch::Tensor recording_spread(const std::vector<phasesync::ImuRecording>& train, const Scaling& s);

struct Windows {
  torch::Tensor x;  // [n, W, C] standardized, float32
  torch::Tensor y;  // [n, J] standardized, float32
};

// Statistics over the samples that training windows use as input (all samples) and as targets
// (samples W-1 onwards) of the training recordings.
Scaling training_scaling(const std::vector<phasesync::ImuRecording>& train);
// Every window of the recordings, standardized with s.
Windows make_windows(const std::vector<phasesync::ImuRecording>& recs, const Scaling& s);

}  // namespace phasesync_train::recon
