#include "recording_windows.hpp"

#include <algorithm>
#include <filesystem>

namespace phasesync_train::recon {

namespace fs = std::filesystem;

namespace {

std::vector<std::string> recording_files(const std::vector<std::string>& data) {
  std::vector<std::string> files;
  for (const std::string& d : data) {
    if (fs::is_directory(d)) {
      std::vector<std::string> in_dir;
      for (const auto& e : fs::directory_iterator(d)) {
        const std::string name = e.path().filename().string();
        if (e.is_regular_file() && name.rfind("recording_", 0) == 0 &&
            e.path().extension() == ".csv") {
          in_dir.push_back(e.path().string());
        }
      }
      std::sort(in_dir.begin(), in_dir.end());
      files.insert(files.end(), in_dir.begin(), in_dir.end());
    } else {
      files.push_back(d);
    }
  }
  return files;
}

// [N, C] inputs and [N, J] targets of a recording (float64).
torch::Tensor imu_tensor(const phasesync::ImuRecording& r) {
  torch::Tensor t = torch::empty({std::int64_t(r.size()), kC}, torch::kFloat64);
  auto a = t.accessor<double, 2>();
  for (std::size_t k = 0; k < r.size(); ++k) {
    for (int c = 0; c < kC; ++c) a[std::int64_t(k)][c] = r.imu[k][std::size_t(c)];
  }
  return t;
}
torch::Tensor angle_tensor(const phasesync::ImuRecording& r) {
  torch::Tensor t = torch::empty({std::int64_t(r.size()), kJ}, torch::kFloat64);
  auto a = t.accessor<double, 2>();
  for (std::size_t k = 0; k < r.size(); ++k) {
    for (int j = 0; j < kJ; ++j) a[std::int64_t(k)][j] = r.angles_rad[k][std::size_t(j)];
  }
  return t;
}

}  // namespace

bool load_split(const std::vector<std::string>& data, int test, int val, Split& split,
                std::string& error) {
  const std::vector<std::string> files = recording_files(data);
  if (int(files.size()) < test + val + 1) {
    error = "need at least " + std::to_string(test + val + 1) + " recordings (" +
            std::to_string(test) + " test, " + std::to_string(val) +
            " validation, 1 training), found " + std::to_string(files.size());
    return false;
  }
  const int n = int(files.size());
  for (int i = 0; i < n; ++i) {
    phasesync::ImuRecording rec;
    if (!phasesync::load_imu_recording(files[std::size_t(i)], rec, &error)) return false;
    if (int(rec.size()) < kW) {
      error = files[std::size_t(i)] + ": " + std::to_string(rec.size()) +
              " samples, fewer than one window of " + std::to_string(kW);
      return false;
    }
    auto& dest = i >= n - test ? split.test : (i >= n - test - val ? split.val : split.train);
    dest.push_back(std::move(rec));
  }
  return true;
}

torch::Tensor recording_spread(const std::vector<phasesync::ImuRecording>& train,
                               const Scaling& s) {
  std::vector<torch::Tensor> means;
  for (const auto& r : train) means.push_back(((imu_tensor(r) - s.in_mean) / s.in_std).mean(0));
  const torch::Tensor m = torch::stack(means);
  const torch::Tensor spread =
      m.size(0) > 1 ? m.std(0, /*unbiased=*/true) : torch::zeros({kC}, torch::kFloat64);
  return torch::clamp_min(spread, kMinSpread).to(torch::kFloat32);
}

Scaling training_scaling(const std::vector<phasesync::ImuRecording>& train) {
  std::vector<torch::Tensor> xs, ys;
  for (const auto& r : train) {
    xs.push_back(imu_tensor(r));
    ys.push_back(angle_tensor(r).slice(0, kW - 1));
  }
  const torch::Tensor x = torch::cat(xs), y = torch::cat(ys);
  Scaling s{x.mean(0), x.std(0, /*unbiased=*/false), y.mean(0), y.std(0, /*unbiased=*/false)};
  s.in_std = torch::clamp_min(s.in_std, 1e-6);  // a constant channel contributes nothing
  s.out_std = torch::clamp_min(s.out_std, 1e-6);
  return s;
}

Windows make_windows(const std::vector<phasesync::ImuRecording>& recs, const Scaling& s) {
  std::vector<torch::Tensor> xs, ys;
  for (const auto& r : recs) {
    const torch::Tensor x = (imu_tensor(r) - s.in_mean) / s.in_std;           // [N, C]
    xs.push_back(x.unfold(0, kW, 1).permute({0, 2, 1}).to(torch::kFloat32));  // [N-W+1, W, C]
    ys.push_back(((angle_tensor(r) - s.out_mean) / s.out_std).slice(0, kW - 1).to(torch::kFloat32));
  }
  return {torch::cat(xs).contiguous(), torch::cat(ys).contiguous()};
}

}  // namespace phasesync_train::recon
