// phasesync-train-recon: trains the causal CNN-Transformer joint-angle reconstructor of Section IV
// (include/phasesync/joint_angle_reconstructor.hpp; docs/reconstruction.md) with libtorch on IMU
// recording CSVs (include/phasesync/imu_recording.hpp), exports it in the header's safetensors
// layout and measures Table I's metrics on the held-out recording WITH THE HEADER, so the exported
// file is exactly what the metrics describe.
//
//   windows : every trailing window of 32 samples (stride 1) inside one recording, never across two
//   split   : whole recordings; by default the last file (in name order) is the test recording,
//             --val 1 holds out the one before it for model selection
//   scaling : per-channel input and per-joint target mean/std of the TRAINING windows only,
//             stored in the file (input_mean/std, target_mean/std)
//   augment : a constant random offset per channel and window, scaled by how much the channel's
//             mean differs between training recordings (bias, misalignment, heading)
//   loss    : MSE of the standardized angles at the window's last sample
//   optim   : AdamW (Adam with decoupled weight decay), cosine learning-rate decay, grad-norm clip
//
// The network is recon/recon_net.hpp, the split, scaling and windows recon/recording_windows.*, the
// export, metrics and the header's evaluation recon/recon_evaluation.*; this file holds the
// options, the smoke corpus, the epochs and main.
#include <torch/torch.h>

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
#include <sstream>
#include <string>
#include <vector>

#include "common/process_setup.hpp"
#include "phasesync/imu_recording.hpp"
#include "phasesync_sim/report/json_output.hpp"
#include "recon/recon_evaluation.hpp"
#include "recon/recon_net.hpp"
#include "recon/recording_windows.hpp"

namespace fs = std::filesystem;
using namespace phasesync_train::recon;

static_assert(Dims::channels == phasesync::kImuChannels, "recording channels != model inputs");
static_assert(Dims::joints == phasesync::kReconstructedJoints, "recording joints != model outputs");

namespace {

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
  return load_split(o.data, o.test, o.val, split, error);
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
  phasesync_train::reexec_once(argv, [] { setenv("OMP_WAIT_POLICY", "PASSIVE", 0); });
  phasesync_train::tune_malloc();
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
