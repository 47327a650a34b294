// Writes the seed inputs that have no shipped file (a motion bank CSV and IMU recordings) with the
// library's own writers, so the seeds follow the format as it is: write_seeds <dir>. The other
// harnesses start from the shipped files (tests/fuzz/CMakeLists.txt).
#include <cstdio>
#include <filesystem>
#include <string>

#include "fuzz_dims.hpp"
#include "phasesync/io/imu_recording.hpp"
#include "phasesync/io/joint_angle_reconstructor.hpp"
#include "phasesync/io/motion_bank.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: write_seeds <dir>\n");
    return 2;
  }
  const std::string dir = argv[1];
  std::filesystem::create_directories(dir + "/motion_bank_csv");
  std::filesystem::create_directories(dir + "/imu_csv");
  std::filesystem::create_directories(dir + "/joint_angle_reconstructor");
  std::string error;

  // A complete reconstructor of the small fuzz architecture: small weights, unit deviations.
  phasesync::ReconstructorWeights<double, FuzzReconstructorDims> w;
  int k = 0;
  w.for_each_tensor(
      [&](const std::string& name, const std::vector<std::int64_t>&, double* data, std::size_t n) {
        const bool unit =
            name.find("_std") != std::string::npos || name.find("norm") != std::string::npos;
        for (std::size_t i = 0; i < n; ++i) data[i] = unit ? 1.0 : 0.01 * double(k++ % 17 - 8);
      });
  if (!phasesync::save_safetensors(
          dir + "/joint_angle_reconstructor/small.safetensors", phasesync::reconstructor_tensors(w),
          &error, phasesync::reconstructor_metadata<FuzzReconstructorDims>(1e-5))) {
    std::fprintf(stderr, "%s\n", error.c_str());
    return 1;
  }

  // A one-variant bank of three frames: identity orientations, a simple joint pattern.
  phasesync::MotionBank<double, 2, 4> bank;
  bank.reset(3, 60.0);
  phasesync::MotionFrame<double> frames[3]{};
  for (int i = 0; i < 3; ++i) {
    frames[i].joint_position_rad.setConstant(0.1 * i);
    frames[i].joint_velocity_radps.setConstant(-0.25 * i);
    for (auto& b : frames[i].bodies) b.position_m << 0.1 * i, 0.0, 0.9;
  }
  phasesync::MotionVariantInfo<double> info;
  info.id = 3;
  info.scales = {1.0, 1.1, 0.9};
  info.stride_length_m = 1.2;
  bank.add_variant(info, frames);
  if (!phasesync::save_motion_bank_csv(dir + "/motion_bank_csv/bank.csv", bank.view(), &error)) {
    std::fprintf(stderr, "%s\n", error.c_str());
    return 1;
  }

  // Two recordings of four samples, without and with the simulated truth columns.
  for (const bool truth : {false, true}) {
    phasesync::ImuRecording rec;
    for (int k = 0; k < 4; ++k) {
      rec.time_s.push_back(0.05 * k);
      std::array<double, phasesync::kImuChannels> imu{};
      for (int c = 0; c < phasesync::kImuChannels; ++c) imu[std::size_t(c)] = 0.5 * c - k;
      rec.imu.push_back(imu);
      rec.angles_rad.push_back({0.1 * k, 0.2, -0.1});
      rec.phase_cycles.push_back(0.05 * k);
      rec.cadence_scale.push_back(1.0);
    }
    rec.has_truth = truth;
    const std::string path = dir + "/imu_csv/" + (truth ? "sim" : "real") + ".csv";
    if (!phasesync::save_imu_recording(path, rec, "fuzz seed", &error)) {
      std::fprintf(stderr, "%s\n", error.c_str());
      return 1;
    }
  }
  return 0;
}
