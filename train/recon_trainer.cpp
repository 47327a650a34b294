// phasesync-train-recon: trains the causal CNN-Transformer joint-angle reconstructor of Section IV
// (include/phasesync/joint_angle_reconstructor.hpp; docs/reconstruction.md) with libtorch on IMU
// recording CSVs (include/phasesync/imu_recording.hpp), exports it in the header's safetensors
// layout and measures Table I's metrics on the held-out recording WITH THE HEADER, so the exported
// file is exactly what the metrics describe.
//
//   windows : every trailing window of 32 samples (stride 1) inside one recording, never across two
//   split   : whole recordings; by default the last file (in name order) is the test recording,
//             --val 1 holds out the one before it for model selection
//   scaling : per-channel input and per-joint target mean/std of the TRAINING windows only, stored
//   in
//             the file (input_mean/std, target_mean/std)
//   augment : a constant random offset per channel and window, scaled by how much the channel's
//             mean differs between training recordings (bias, misalignment, heading)
//   loss    : MSE of the standardized angles at the window's last sample
//   optim   : AdamW (Adam with decoupled weight decay), cosine learning-rate decay, grad-norm clip
#include <malloc.h>
#include <torch/torch.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "phasesync/imu_recording.hpp"
#include "phasesync/joint_angle_reconstructor.hpp"
#include "phasesync/safetensors.hpp"
#include "phasesync_sim/json_output.hpp"
#include "phasesync_sim/svg_plot.hpp"

namespace fs = std::filesystem;
using Dims = phasesync::ReconstructorDims;
using Reconstructor = phasesync::JointAngleReconstructor<double>;

static_assert(Dims::channels == phasesync::kImuChannels, "recording channels != model inputs");
static_assert(Dims::joints == phasesync::kReconstructedJoints, "recording joints != model outputs");

namespace {

constexpr int kC = Dims::channels, kW = Dims::window, kK = Dims::kernel, kD = Dims::model,
              kH = Dims::heads, kJ = Dims::joints;
const char* const kJointNames[kJ] = {"hip", "knee", "ankle"};
constexpr double kDeg = 180.0 / M_PI;

struct Options {
  std::vector<std::string> data{"runs/imu_corpus"};
  std::string out = "runs/recon";
  int test = 1;  // last files held out for the test
  int val = 0;   // files before them held out for model selection
  int epochs = 40;
  int batch = 64;
  double lr = 1e-3;
  double lr_final_fraction = 0.05;  // cosine decay to lr * this at the last epoch
  double weight_decay = 1e-4;
  double dropout = 0.1;
  double max_grad_norm = 1.0;
  // Offset augmentation: every training window gets a constant per-channel offset drawn from
  // N(0, (offset_augment * spread_c)^2), spread_c the standard deviation across the training
  // recordings of their per-channel means (standardized units, at least kMinSpread). It imitates
  // the recording-to-recording differences (sensor bias, mounting misalignment, heading) that
  // otherwise let the network tell recordings apart instead of reading the gait. 0 = off.
  double offset_augment = 1.5;
  double noise_augment = 0.0;  // white noise on every sample [standardized units]; 0 = off
  double max_minutes = 0;      // stop after the epoch that passes this wall time; 0 = no limit
  int torch_threads = 2;
  std::uint64_t seed = 1;
  int plot_seconds = 20;  // test-recording span drawn in predictions.svg
  bool smoke = false;
};

// ------------------------------------------------------------------------------------------------
// The network, with the parameter names of the header's file layout.

struct SelfAttentionImpl : torch::nn::Module {
  SelfAttentionImpl() {
    in_proj_weight = register_parameter("in_proj_weight", torch::empty({3 * kD, kD}));
    in_proj_bias = register_parameter("in_proj_bias", torch::zeros({3 * kD}));
    out_proj = register_module("out_proj", torch::nn::Linear(kD, kD));
    torch::nn::init::xavier_uniform_(in_proj_weight);  // as torch.nn.MultiheadAttention
    torch::NoGradGuard ng;
    out_proj->bias.zero_();
  }
  // y [B, W, D]; mask [W, W] true above the diagonal (future tokens).
  torch::Tensor forward(const torch::Tensor& y, const torch::Tensor& mask, double dropout) {
    const auto B = y.size(0), W = y.size(1);
    const int dh = kD / kH;
    auto qkv = torch::nn::functional::linear(y, in_proj_weight, in_proj_bias).chunk(3, -1);
    auto heads = [&](const torch::Tensor& t) { return t.reshape({B, W, kH, dh}).transpose(1, 2); };
    const torch::Tensor q = heads(qkv[0]), k = heads(qkv[1]), v = heads(qkv[2]);
    torch::Tensor scores = torch::matmul(q, k.transpose(-2, -1)) / std::sqrt(double(dh));
    scores = scores.masked_fill(mask, -std::numeric_limits<float>::infinity());
    torch::Tensor p = torch::softmax(scores, -1);
    p = torch::dropout(p, dropout, is_training());
    const torch::Tensor o = torch::matmul(p, v).transpose(1, 2).reshape({B, W, kD});
    return out_proj(o);
  }
  torch::Tensor in_proj_weight, in_proj_bias;
  torch::nn::Linear out_proj{nullptr};
};
TORCH_MODULE(SelfAttention);

// Pre-norm encoder layer: z += attn(norm1(z)); z += linear2(relu(linear1(norm2(z)))).
struct EncoderLayerImpl : torch::nn::Module {
  explicit EncoderLayerImpl(double dropout) : dropout_(dropout) {
    const auto ln = torch::nn::LayerNormOptions({kD}).eps(Dims::layer_norm_eps);
    norm1 = register_module("norm1", torch::nn::LayerNorm(ln));
    self_attn = register_module("self_attn", SelfAttention());
    norm2 = register_module("norm2", torch::nn::LayerNorm(ln));
    linear1 = register_module("linear1", torch::nn::Linear(kD, Dims::feedforward));
    linear2 = register_module("linear2", torch::nn::Linear(Dims::feedforward, kD));
  }
  torch::Tensor forward(torch::Tensor z, const torch::Tensor& mask) {
    const bool tr = is_training();
    z = z + torch::dropout(self_attn->forward(norm1(z), mask, dropout_), dropout_, tr);
    const torch::Tensor f = torch::dropout(torch::relu(linear1(norm2(z))), dropout_, tr);
    return z + torch::dropout(linear2(f), dropout_, tr);
  }
  double dropout_;
  torch::nn::LayerNorm norm1{nullptr}, norm2{nullptr};
  SelfAttention self_attn{nullptr};
  torch::nn::Linear linear1{nullptr}, linear2{nullptr};
};
TORCH_MODULE(EncoderLayer);

struct ReconNetImpl : torch::nn::Module {
  explicit ReconNetImpl(double dropout) {
    input_mean = register_buffer("input_mean", torch::zeros({kC}));
    input_std = register_buffer("input_std", torch::ones({kC}));
    target_mean = register_buffer("target_mean", torch::zeros({kJ}));
    target_std = register_buffer("target_std", torch::ones({kJ}));
    conv1 = register_module("conv1", torch::nn::Conv1d(kC, Dims::conv_channels, kK));
    conv2 = register_module("conv2", torch::nn::Conv1d(Dims::conv_channels, kD, kK));
    pos_embedding = register_parameter("pos_embedding", 0.02 * torch::randn({kW, kD}));
    layers = register_module("layers", torch::nn::ModuleList());
    for (int l = 0; l < Dims::layers; ++l) layers->push_back(EncoderLayer(dropout));
    final_norm = register_module(
        "final_norm",
        torch::nn::LayerNorm(torch::nn::LayerNormOptions({kD}).eps(Dims::layer_norm_eps)));
    head = register_module("head", torch::nn::Linear(kD, kJ));
    mask = torch::ones({kW, kW}, torch::kBool).triu(1);
  }
  // x [B, W, C] standardized -> [B, J] standardized angles at the last sample.
  torch::Tensor forward(const torch::Tensor& x) {
    namespace F = torch::nn::functional;
    torch::Tensor h = F::pad(x.transpose(1, 2), F::PadFuncOptions({kK - 1, 0}));
    h = torch::relu(conv1(h));
    h = torch::relu(conv2(F::pad(h, F::PadFuncOptions({kK - 1, 0}))));
    torch::Tensor z = h.transpose(1, 2) + pos_embedding;
    for (const auto& layer : *layers) z = layer->as<EncoderLayer>()->forward(z, mask);
    return head(final_norm(z.select(1, kW - 1)));
  }
  torch::Tensor input_mean, input_std, target_mean, target_std, pos_embedding, mask;
  torch::nn::Conv1d conv1{nullptr}, conv2{nullptr};
  torch::nn::ModuleList layers{nullptr};
  torch::nn::LayerNorm final_norm{nullptr};
  torch::nn::Linear head{nullptr};
};
TORCH_MODULE(ReconNet);

// ------------------------------------------------------------------------------------------------
// Data

struct Split {
  std::vector<phasesync::ImuRecording> train, val, test;
};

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

bool load_split(const Options& o, Split& split, std::string& error) {
  const std::vector<std::string> files = recording_files(o.data);
  if (int(files.size()) < o.test + o.val + 1) {
    error = "need at least " + std::to_string(o.test + o.val + 1) + " recordings (" +
            std::to_string(o.test) + " test, " + std::to_string(o.val) +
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
    auto& dest = i >= n - o.test ? split.test : (i >= n - o.test - o.val ? split.val : split.train);
    dest.push_back(std::move(rec));
  }
  return true;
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

struct Scaling {
  torch::Tensor in_mean, in_std, out_mean, out_std;  // float64
};

constexpr double kMinSpread = 0.02;

// Per-channel standard deviation across the training recordings of their mean standardized input.
torch::Tensor recording_spread(const std::vector<phasesync::ImuRecording>& train,
                               const Scaling& s) {
  std::vector<torch::Tensor> means;
  for (const auto& r : train) means.push_back(((imu_tensor(r) - s.in_mean) / s.in_std).mean(0));
  const torch::Tensor m = torch::stack(means);
  const torch::Tensor spread =
      m.size(0) > 1 ? m.std(0, /*unbiased=*/true) : torch::zeros({kC}, torch::kFloat64);
  return torch::clamp_min(spread, kMinSpread).to(torch::kFloat32);
}

struct Windows {
  torch::Tensor x;  // [n, W, C] standardized, float32
  torch::Tensor y;  // [n, J] standardized, float32
};

// Statistics over the samples that training windows use as input (all samples) and as targets
// (samples W-1 onwards) of the training recordings.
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

// ------------------------------------------------------------------------------------------------
// Export: torch state -> ReconstructorWeights (by the header's own tensor list) -> safetensors.

bool to_weights(ReconNet& net, phasesync::ReconstructorWeights<double>& w, std::string& error) {
  auto params = net->named_parameters();
  auto buffers = net->named_buffers();
  w.layer_norm_eps = Dims::layer_norm_eps;
  bool ok = true;
  w.for_each_tensor([&](const std::string& name, const std::vector<std::int64_t>& shape,
                        double* data, std::size_t n) {
    if (!ok) return;
    const torch::Tensor* t = params.find(name);
    if (t == nullptr) t = buffers.find(name);
    if (t == nullptr || t->sizes().vec() != shape) {
      error = "export: tensor '" + name + "' " + (t == nullptr ? "missing" : "has another shape");
      ok = false;
      return;
    }
    const torch::Tensor c = t->detach().to(torch::kFloat64).contiguous();
    std::copy(c.data_ptr<double>(), c.data_ptr<double>() + n, data);
  });
  return ok;
}

bool export_model(ReconNet& net, const fs::path& path, const std::string& provenance,
                  std::string& error) {
  auto w = std::make_unique<phasesync::ReconstructorWeights<double>>();
  if (!to_weights(net, *w, error)) return false;
  auto metadata = phasesync::reconstructor_metadata(w->layer_norm_eps);
  metadata.emplace_back("trainer", provenance);
  const std::string tmp = path.string() + ".tmp";
  if (!phasesync::save_safetensors(tmp, phasesync::reconstructor_tensors(*w), &error, metadata)) {
    return false;
  }
  fs::rename(tmp, path);
  return true;
}

// ------------------------------------------------------------------------------------------------
// Metrics (Table I), in degrees.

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
                   const std::vector<std::array<double, kJ>>& pred) {
  Metrics m;
  const std::size_t n = truth.size();
  m.windows = n;
  double abs_sum = 0, sq_sum = 0, res = 0, tot = 0;
  for (int j = 0; j < kJ; ++j) {
    double mt = 0, mp = 0;
    for (std::size_t k = 0; k < n; ++k) {
      mt += truth[k][std::size_t(j)];
      mp += pred[k][std::size_t(j)];
    }
    mt /= double(n);
    mp /= double(n);
    JointMetrics& jm = m.joint[j];
    double a = 0, sxy = 0, sxx = 0, syy = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const double t = truth[k][std::size_t(j)], p = pred[k][std::size_t(j)];
      a += std::abs(p - t);
      jm.ss_res += (p - t) * (p - t);
      jm.ss_tot += (t - mt) * (t - mt);
      sxy += (t - mt) * (p - mp);
      sxx += (t - mt) * (t - mt);
      syy += (p - mp) * (p - mp);
    }
    jm.mae = a / double(n);
    jm.rmse = std::sqrt(jm.ss_res / double(n));
    jm.r2 = 1.0 - jm.ss_res / jm.ss_tot;
    // A constant prediction (the baseline) has no correlation; report 0 rather than NaN.
    jm.r = syy > 0 && sxx > 0 ? sxy / std::sqrt(sxx * syy) : 0.0;
    abs_sum += a;
    sq_sum += jm.ss_res;
    res += jm.ss_res;
    tot += jm.ss_tot;
    m.r2_mean += jm.r2 / kJ;
  }
  m.mae = abs_sum / double(n * kJ);
  m.rmse = std::sqrt(sq_sum / double(n * kJ));
  m.r2 = 1.0 - res / tot;  // pooled over joints (variance-weighted)
  return m;
}

std::string fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

// A figure with `digits` decimals, as metrics.json has always carried it.
phasesync_sim::Json rounded(double v, int digits) {
  return std::stod(fixed(v, digits));
}

phasesync_sim::Json metrics_json(const Metrics& m) {
  phasesync_sim::Json j = {{"windows", m.windows}};
  for (int k = 0; k < kJ; ++k) {
    const JointMetrics& q = m.joint[k];
    j[kJointNames[k]] = {{"mae_deg", rounded(q.mae, 4)},
                         {"rmse_deg", rounded(q.rmse, 4)},
                         {"r2", rounded(q.r2, 4)},
                         {"pearson_r", rounded(q.r, 4)}};
  }
  j["overall"] = {{"mae_deg", rounded(m.mae, 4)},
                  {"rmse_deg", rounded(m.rmse, 4)},
                  {"r2_pooled", rounded(m.r2, 4)},
                  {"r2_mean_of_joints", rounded(m.r2_mean, 4)}};
  return j;
}

// ------------------------------------------------------------------------------------------------
// Evaluation of the exported file with the header, on one recording.

struct HeaderEval {
  std::vector<double> time_s;
  std::vector<std::array<double, kJ>> truth_deg, pred_deg, baseline_deg;
  std::vector<std::array<double, kW * kC>> windows;  // raw, for the torch cross-check
  double max_abs_vs_torch_rad = std::numeric_limits<double>::quiet_NaN();
};

bool header_eval(const fs::path& model_path, const phasesync::ImuRecording& rec, HeaderEval& out,
                 std::string& error) {
  Reconstructor r;
  if (!r.load(model_path.string(), &error)) return false;
  phasesync::ReconstructorInput<double> in;
  phasesync::ReconstructorOutput<double> y;
  const auto& mean = r.weights().target_mean;
  for (std::size_t k = 0; k < rec.size(); ++k) {
    for (int c = 0; c < kC; ++c) in.imu[c] = rec.imu[k][std::size_t(c)];
    const phasesync::Result res = r.step(in, y);
    if (res != phasesync::Result::Ok) {
      error = rec.path + ": sample " + std::to_string(k) + ": step() returned " +
              phasesync::to_string(res);
      return false;
    }
    if (!y.valid) continue;
    std::array<double, kJ> t{}, p{}, b{};
    for (int j = 0; j < kJ; ++j) {
      t[std::size_t(j)] = rec.angles_rad[k][std::size_t(j)] * kDeg;
      p[std::size_t(j)] = y.angles_rad[j] * kDeg;
      b[std::size_t(j)] = mean[j] * kDeg;
    }
    out.time_s.push_back(rec.time_s[k]);
    out.truth_deg.push_back(t);
    out.pred_deg.push_back(p);
    out.baseline_deg.push_back(b);
  }
  return true;
}

// Largest |torch - header| over the test windows, in radians.
double torch_vs_header(ReconNet& net, const Windows& w, const Scaling& s, const HeaderEval& h) {
  torch::NoGradGuard ng;
  net->eval();
  std::vector<torch::Tensor> outs;
  for (std::int64_t b = 0; b < w.x.size(0); b += 512) {
    outs.push_back(net->forward(w.x.slice(0, b, std::min(b + 512, w.x.size(0)))));
  }
  const torch::Tensor pred =
      torch::cat(outs).to(torch::kFloat64) * s.out_std + s.out_mean;  // rad, [n, J]
  double worst = 0;
  auto a = pred.accessor<double, 2>();
  for (std::size_t k = 0; k < h.pred_deg.size(); ++k) {
    for (int j = 0; j < kJ; ++j) {
      worst =
          std::max(worst, std::abs(a[std::int64_t(k)][j] - h.pred_deg[k][std::size_t(j)] / kDeg));
    }
  }
  return worst;
}

// RMSE in degrees of the torch model on windows (validation).
double torch_rmse_deg(ReconNet& net, const Windows& w, const Scaling& s) {
  torch::NoGradGuard ng;
  net->eval();
  std::vector<torch::Tensor> outs;
  for (std::int64_t b = 0; b < w.x.size(0); b += 512) {
    outs.push_back(net->forward(w.x.slice(0, b, std::min(b + 512, w.x.size(0)))));
  }
  const torch::Tensor e = (torch::cat(outs) - w.y).to(torch::kFloat64) * s.out_std;
  return std::sqrt(e.pow(2).mean().item<double>()) * kDeg;
}

void write_predictions(const fs::path& path, const HeaderEval& h) {
  std::ofstream o(path);
  o << "# test-recording predictions of the exported model (JointAngleReconstructor<double>), "
       "degrees; one row per valid window\n";
  o << "time_s,hip_true_deg,knee_true_deg,ankle_true_deg,hip_pred_deg,knee_pred_deg,"
       "ankle_pred_deg\n";
  o << std::setprecision(9);
  for (std::size_t k = 0; k < h.time_s.size(); ++k) {
    o << h.time_s[k];
    for (int j = 0; j < kJ; ++j) o << "," << h.truth_deg[k][std::size_t(j)];
    for (int j = 0; j < kJ; ++j) o << "," << h.pred_deg[k][std::size_t(j)];
    o << "\n";
  }
}

void write_plot(const fs::path& path, const HeaderEval& h, const Metrics& m, double seconds) {
  namespace svg = phasesync_sim::svg;
  if (h.time_s.empty()) return;
  const double t0 = h.time_s.front(), t1 = std::min(h.time_s.back(), t0 + seconds);
  svg::Document doc(820, 3 * 230 + 20);
  for (int j = 0; j < kJ; ++j) {
    std::vector<double> xs, truth, pred;
    double lo = 1e9, hi = -1e9;
    for (std::size_t k = 0; k < h.time_s.size() && h.time_s[k] <= t1; ++k) {
      xs.push_back(h.time_s[k]);
      truth.push_back(h.truth_deg[k][std::size_t(j)]);
      pred.push_back(h.pred_deg[k][std::size_t(j)]);
      lo = std::min({lo, truth.back(), pred.back()});
      hi = std::max({hi, truth.back(), pred.back()});
    }
    svg::Axes ax;
    ax.left = 70;
    ax.top = 30 + 230 * j;
    ax.width = 720;
    ax.height = 170;
    ax.x0 = t0;
    ax.x1 = t1;
    ax.y0 = lo - 0.05 * (hi - lo + 1e-9);
    ax.y1 = hi + 0.05 * (hi - lo + 1e-9);
    const JointMetrics& q = m.joint[j];
    ax.draw(doc, "time [s]", std::string(kJointNames[j]) + " [deg]",
            std::string(kJointNames[j]) + ": MAE " + fixed(q.mae, 2) + " deg, RMSE " +
                fixed(q.rmse, 2) + " deg, R2 " + fixed(q.r2, 3) + ", r " + fixed(q.r, 3));
    ax.line(doc, xs, truth, svg::kBlack, 1.5);
    ax.line(doc, xs, pred, svg::palette(1), 1.5);
    ax.legend(doc, {{"truth", svg::kBlack}, {"reconstruction", svg::palette(1)}});
  }
  try {
    doc.save(path.string());
  } catch (const std::exception& e) {
    std::cerr << "note: " << e.what() << "\n";
  }
}

std::string metrics_markdown(const Metrics& m, const Metrics& b, const std::string& test_file) {
  std::ostringstream o;
  o << "# Joint-angle reconstruction on the held-out recording\n\n";
  o << "Test recording `" << test_file << "`, " << m.windows
    << " windows; measured with the exported file through `JointAngleReconstructor<double>`. "
       "Baseline: the training-mean angles.\n\n";
  o << "| Joint | MAE (deg) | RMSE (deg) | R² | r | baseline MAE | baseline RMSE | baseline R² |\n";
  o << "|---|---|---|---|---|---|---|---|\n";
  for (int j = 0; j < kJ; ++j) {
    const JointMetrics &q = m.joint[j], &z = b.joint[j];
    o << "| " << kJointNames[j] << " | " << fixed(q.mae, 2) << " | " << fixed(q.rmse, 2) << " | "
      << fixed(q.r2, 3) << " | " << fixed(q.r, 3) << " | " << fixed(z.mae, 2) << " | "
      << fixed(z.rmse, 2) << " | " << fixed(z.r2, 3) << " |\n";
  }
  o << "| overall | " << fixed(m.mae, 2) << " | " << fixed(m.rmse, 2) << " | " << fixed(m.r2, 3)
    << " | | " << fixed(b.mae, 2) << " | " << fixed(b.rmse, 2) << " | " << fixed(b.r2, 3)
    << " |\n\n";
  o << "Overall R² pools the joints (1 - ΣSS_res / ΣSS_tot, each joint about its own mean); the "
       "mean of the per-joint R² is "
    << fixed(m.r2_mean, 3) << ". Reduction vs the baseline: MAE "
    << fixed(100.0 * (1.0 - m.mae / b.mae), 1) << " %, RMSE "
    << fixed(100.0 * (1.0 - m.rmse / b.rmse), 1) << " %.\n";
  return o.str();
}

// ------------------------------------------------------------------------------------------------
// Smoke data: three short recordings whose angles are smooth functions of the IMU channels.

bool write_smoke_corpus(const fs::path& dir, std::string& error) {
  fs::create_directories(dir);
  for (int r = 0; r < 3; ++r) {
    phasesync::ImuRecording rec;
    const int n = 120 + 20 * r;
    for (int k = 0; k < n; ++k) {
      const double t = k / 19.75, ph = 2 * M_PI * (0.9 + 0.05 * r) * t;
      rec.time_s.push_back(t);
      std::array<double, kC> imu{};
      for (int c = 0; c < kC; ++c) imu[std::size_t(c)] = std::sin(ph + 0.3 * c) + 0.1 * c;
      rec.imu.push_back(imu);
      rec.angles_rad.push_back(
          {0.4 * std::sin(ph), 0.6 * std::sin(ph + 1.0) + 0.5, 0.2 * std::sin(ph - 0.5)});
    }
    const fs::path p = dir / ("recording_" + std::to_string(r) + ".csv");
    if (!phasesync::save_imu_recording(p.string(), rec, "phasesync-train-recon --smoke", &error)) {
      return false;
    }
  }
  return true;
}

void add_options(CLI::App& app, Options& o) {
  app.option_defaults()->always_capture_default();
  app.add_option("--data", o.data,
                 "Recording CSVs, or directories of recording_*.csv (name order; the last files "
                 "are held out)")
      ->type_name("PATH...");
  app.add_option("--out", o.out, "Run directory (model.safetensors, metrics.*, predictions.*)")
      ->type_name("DIR");
  app.add_option("--test", o.test, "Recordings held out for the test (the last ones)")
      ->check(CLI::Range(1, 100000));
  app.add_option("--val", o.val, "Recordings before the test ones held out for model selection")
      ->check(CLI::Range(0, 100000));
  app.add_option("--epochs", o.epochs, "Training epochs")->check(CLI::Range(1, 100000));
  app.add_option("--batch", o.batch, "Windows per minibatch")->check(CLI::Range(1, 65536));
  app.add_option("--lr", o.lr, "AdamW learning rate at epoch 1 (cosine decay)")
      ->check(CLI::PositiveNumber & CLI::Range(0.0, 1.0));
  app.add_option("--lr-final-fraction", o.lr_final_fraction, "Final lr as a fraction of --lr")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--weight-decay", o.weight_decay, "AdamW decoupled weight decay")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--dropout", o.dropout, "Dropout probability in the transformer")
      ->check(CLI::Range(0.0, 0.9));
  app.add_option("--max-grad-norm", o.max_grad_norm, "Gradient-norm clip")
      ->check(CLI::PositiveNumber);
  app.add_option("--offset-augment", o.offset_augment,
                 "Per-window channel offsets, in units of the across-recording spread (0: off)")
      ->check(CLI::Range(0.0, 100.0));
  app.add_option("--noise-augment", o.noise_augment,
                 "Per-sample noise, standardized units (0: off)")
      ->check(CLI::Range(0.0, 100.0));
  app.add_option("--max-minutes", o.max_minutes, "Stop after the epoch that passes this (0: off)")
      ->check(CLI::Range(0.0, 1e7));
  app.add_option("--torch-threads", o.torch_threads, "torch::set_num_threads")
      ->check(CLI::Range(1, 256));
  app.add_option("--seed", o.seed, "Seed of the initialization, the augmentation and the batches");
  app.add_option("--plot-seconds", o.plot_seconds, "Span of the test recording in the SVG")
      ->check(CLI::Range(1, 36000));
  app.add_flag("--smoke", o.smoke,
               "CI smoke run: three tiny generated recordings, 2 epochs, export, reload, checks");
}

// The recordings (--smoke: three tiny generated ones) split into train, validation and test.
bool prepare_split(Options& o, const fs::path& out, Split& split, std::string& error) {
  if (o.smoke) {
    o.data = {(out / "smoke_data").string()};
    o.epochs = 2;
    o.batch = 32;
    o.test = 1;
    o.val = 1;
    if (!write_smoke_corpus(out / "smoke_data", error)) return false;
  }
  torch::set_num_threads(std::max(1, o.torch_threads));
  torch::manual_seed(o.seed);
  return load_split(o, split, error);
}

void print_split(const Split& split, const Windows& train, const Windows& val, const Windows& test,
                 const torch::Tensor& spread) {
  std::cout << "across-recording spread of the channel means [train std units]:";
  for (int c = 0; c < kC; ++c) std::cout << " " << fixed(spread[c].item<double>(), 3);
  std::cout << "\n";
  std::cout << "recordings: " << split.train.size() << " train (" << train.x.size(0)
            << " windows), " << split.val.size() << " validation ("
            << (split.val.empty() ? 0 : val.x.size(0)) << "), " << split.test.size() << " test ("
            << test.x.size(0) << ")\n";
  for (const auto& r : split.test) std::cout << "test: " << r.path << "\n";
  for (const auto& r : split.val) std::cout << "validation: " << r.path << "\n";
}

// The network with the training set's scaling built in.
ReconNet make_net(const Options& o, const Scaling& scaling) {
  ReconNet net(o.dropout);
  torch::NoGradGuard ng;
  net->input_mean.copy_(scaling.in_mean.to(torch::kFloat32));
  net->input_std.copy_(scaling.in_std.to(torch::kFloat32));
  net->target_mean.copy_(scaling.out_mean.to(torch::kFloat32));
  net->target_std.copy_(scaling.out_std.to(torch::kFloat32));
  return net;
}

struct TrainingResult {
  int epochs_run = 0, best_epoch = 0;
  bool finite = true;
};

// One epoch of AdamW at the cosine-decayed learning rate; returns the mean training loss.
double train_epoch(const Options& o, int epoch, ReconNet& net, torch::optim::AdamW& opt,
                   const Windows& train, const torch::Tensor& spread, double& lr) {
  const std::int64_t n = train.x.size(0);
  const double progress = o.epochs > 1 ? double(epoch - 1) / double(o.epochs - 1) : 1.0;
  lr = o.lr *
       (o.lr_final_fraction + (1 - o.lr_final_fraction) * 0.5 * (1 + std::cos(M_PI * progress)));
  for (auto& g : opt.param_groups()) static_cast<torch::optim::AdamWOptions&>(g.options()).lr(lr);
  net->train();
  const torch::Tensor perm = torch::randperm(n, torch::kLong);
  double loss_sum = 0;
  std::int64_t seen = 0;
  for (std::int64_t b = 0; b < n; b += o.batch) {
    const torch::Tensor idx = perm.slice(0, b, std::min(b + o.batch, n));
    torch::Tensor x = train.x.index_select(0, idx);
    const torch::Tensor y = train.y.index_select(0, idx);
    if (o.offset_augment > 0) {
      x = x + torch::randn({idx.size(0), 1, kC}) * (spread * float(o.offset_augment));
    }
    if (o.noise_augment > 0) x = x + float(o.noise_augment) * torch::randn_like(x);
    const torch::Tensor loss = torch::mse_loss(net->forward(x), y);
    opt.zero_grad();
    loss.backward();
    torch::nn::utils::clip_grad_norm_(net->parameters(), o.max_grad_norm);
    opt.step();
    loss_sum += loss.item<double>() * double(idx.size(0));
    seen += idx.size(0);
  }
  return loss_sum / double(seen);
}

// The epochs, logged to log.csv; the model with the best validation RMSE (or the last) is left in
// `net`.
TrainingResult train_model(const Options& o, const fs::path& out, ReconNet& net, const Split& split,
                           const Scaling& scaling, const Windows& train, const Windows& val,
                           const torch::Tensor& spread, const std::function<double()>& minutes) {
  torch::optim::AdamW opt(net->parameters(),
                          torch::optim::AdamWOptions(o.lr).weight_decay(o.weight_decay));
  std::int64_t params = 0;
  for (const auto& p : net->parameters()) params += p.numel();
  std::cout << "parameters: " << params << "\n";
  std::ofstream log(out / "log.csv");
  log << "epoch,lr,train_loss,train_rmse_deg,val_rmse_deg,minutes\n";
  double best_val = std::numeric_limits<double>::infinity();
  TrainingResult r;
  std::stringstream best_state;
  for (int epoch = 1; epoch <= o.epochs; ++epoch) {
    double lr = 0;
    const double train_loss = train_epoch(o, epoch, net, opt, train, spread, lr);
    r.finite = r.finite && std::isfinite(train_loss);
    const double train_rmse =
        std::sqrt(train_loss * (scaling.out_std.pow(2).mean().item<double>())) * kDeg;
    const double val_rmse = split.val.empty() ? std::numeric_limits<double>::quiet_NaN()
                                              : torch_rmse_deg(net, val, scaling);
    r.epochs_run = epoch;
    if (!split.val.empty() && val_rmse < best_val) {
      best_val = val_rmse;
      r.best_epoch = epoch;
      best_state.str("");
      torch::save(net, best_state);
    }
    log << epoch << "," << lr << "," << train_loss << "," << train_rmse << "," << val_rmse << ","
        << minutes() << "\n";
    log.flush();
    std::cout << "epoch " << epoch << "  lr " << std::setprecision(3) << lr << "  train loss "
              << train_loss << "  (~" << fixed(train_rmse, 2) << " deg)  val RMSE "
              << fixed(val_rmse, 2) << " deg  " << fixed(minutes(), 2) << " min" << std::endl;
    if (!r.finite) break;
    if (o.max_minutes > 0 && minutes() > o.max_minutes) {
      std::cout << "stopping: --max-minutes " << o.max_minutes << " reached\n";
      break;
    }
  }
  if (r.best_epoch > 0) {
    torch::load(net, best_state);
    std::cout << "model: epoch " << r.best_epoch << " (best validation RMSE " << fixed(best_val, 3)
              << " deg)\n";
  } else {
    r.best_epoch = r.epochs_run;
  }
  net->eval();
  return r;
}

// The export's provenance line: the options and the recordings of each split.
std::string provenance(const Options& o, const Split& split, const TrainingResult& t) {
  std::ostringstream prov;
  prov << "phasesync-train-recon seed " << o.seed << " epochs " << t.epochs_run << " selected "
       << t.best_epoch << " lr " << o.lr << " batch " << o.batch << " weight_decay "
       << o.weight_decay << " dropout " << o.dropout << " offset_augment " << o.offset_augment
       << " noise_augment " << o.noise_augment << " max_grad_norm " << o.max_grad_norm
       << " lr_final_fraction " << o.lr_final_fraction << " train";
  for (const auto& r : split.train) prov << " " << fs::path(r.path).filename().string();
  prov << " val";
  for (const auto& r : split.val) prov << " " << fs::path(r.path).filename().string();
  prov << " test";
  for (const auto& r : split.test) prov << " " << fs::path(r.path).filename().string();
  return prov.str();
}

void write_metrics_json(const fs::path& path, const Options& o, const Split& split,
                        const Windows& train, const TrainingResult& t, double wall_minutes,
                        double diff, const Metrics& m, const Metrics& base) {
  phasesync_sim::Json tests = phasesync_sim::Json::array();
  for (const auto& r : split.test) tests.push_back(r.path);
  char diff_text[32];
  std::snprintf(diff_text, sizeof diff_text, "%.3e", diff);
  const phasesync_sim::Json j = {{"test_recordings", tests},
                                 {"train_recordings", split.train.size()},
                                 {"validation_recordings", split.val.size()},
                                 {"train_windows", train.x.size(0)},
                                 {"epochs_run", t.epochs_run},
                                 {"selected_epoch", t.best_epoch},
                                 {"seed", o.seed},
                                 {"wall_minutes", rounded(wall_minutes, 2)},
                                 {"max_abs_torch_vs_header_rad", std::strtod(diff_text, nullptr)},
                                 {"model", metrics_json(m)},
                                 {"training_mean_baseline", metrics_json(base)},
                                 {"reduction_vs_baseline",
                                  {{"mae", rounded(1.0 - m.mae / base.mae, 4)},
                                   {"rmse", rounded(1.0 - m.rmse / base.rmse, 4)}}}};
  phasesync_sim::write_json_file(path.string(), j);
}

// The run's verdict: finite training, the exported file agreeing with libtorch, finite test
// predictions.
bool final_checks(bool finite, double diff, const HeaderEval& h, const Metrics& m) {
  bool ok = finite;
  if (!finite) std::cerr << "error: non-finite training loss\n";
  if (!(diff < 1e-4)) {
    std::cerr << "error: the exported model and the libtorch model disagree by " << diff
              << " rad\n";
    ok = false;
  }
  if (h.pred_deg.empty() || !std::isfinite(m.rmse)) {
    std::cerr << "error: no finite test predictions\n";
    ok = false;
  }
  return ok;
}

int fail(const std::string& error) {
  std::cerr << "error: " << error << "\n";
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  // OpenMP's default active wait makes torch's threads spin against everything else on the
  // machine; the policy is read when libgomp loads, so set it and re-execute once. (phasesync-train
  // spins 10,000 times instead, measured on its update; this trainer was not measured with that.)
  if (std::getenv("PHASESYNC_TRAIN_REEXEC") == nullptr) {
    setenv("OMP_WAIT_POLICY", "PASSIVE", 0);
    setenv("PHASESYNC_TRAIN_REEXEC", "1", 1);
    execv("/proc/self/exe", argv);  // returns only on failure: carry on in this process
  }
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, std::numeric_limits<int>::max());
  Options o;
  CLI::App app{"phasesync-train-recon: the causal CNN-Transformer joint-angle reconstructor"};
  add_options(app, o);
  CLI11_PARSE(app, argc, argv);

  const auto start = std::chrono::steady_clock::now();
  const std::function<double()> minutes = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() / 60.0;
  };
  const fs::path out(o.out);
  fs::create_directories(out);
  std::string error;
  Split split;
  if (!prepare_split(o, out, split, error)) return fail(error);
  const Scaling scaling = training_scaling(split.train);
  const Windows train = make_windows(split.train, scaling);
  const Windows test = make_windows(split.test, scaling);
  const Windows val = split.val.empty() ? Windows{} : make_windows(split.val, scaling);
  const torch::Tensor spread = recording_spread(split.train, scaling);
  print_split(split, train, val, test, spread);
  ReconNet net = make_net(o, scaling);
  const TrainingResult t = train_model(o, out, net, split, scaling, train, val, spread, minutes);
  const fs::path model_path = out / "model.safetensors";
  if (!export_model(net, model_path, provenance(o, split, t), error)) return fail(error);

  // Table I on the test recording(s), with the header.
  HeaderEval h;
  for (const auto& r : split.test) {
    if (!header_eval(model_path, r, h, error)) return fail(error);
  }
  const double diff = torch_vs_header(net, test, scaling, h);
  const Metrics m = metrics_of(h.truth_deg, h.pred_deg);
  const Metrics base = metrics_of(h.truth_deg, h.baseline_deg);
  const double wall = minutes();
  write_metrics_json(out / "metrics.json", o, split, train, t, wall, diff, m, base);
  std::ofstream md(out / "metrics.md");
  md << metrics_markdown(m, base, split.test.front().path);
  md.close();
  write_predictions(out / "predictions.csv", h);
  write_plot(out / "predictions.svg", h, m, o.plot_seconds);
  std::cout << metrics_markdown(m, base, split.test.front().path);
  std::cout << "torch vs header (exported file): max |diff| " << std::scientific << diff << " rad\n"
            << std::defaultfloat << "wall time " << fixed(wall, 2) << " min; wrote "
            << model_path.string() << ", metrics.json, metrics.md, predictions.csv/svg, log.csv\n";
  return final_checks(t.finite, diff, h, m) ? 0 : 1;
}
