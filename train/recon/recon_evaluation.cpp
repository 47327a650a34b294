#include "recon_evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <memory>
#include <sstream>

#include "phasesync/safetensors.hpp"
#include "phasesync_sim/report/svg_plot.hpp"

namespace phasesync_train::recon {

namespace fs = std::filesystem;
using Reconstructor = phasesync::JointAngleReconstructor<double>;

namespace {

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

}  // namespace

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

}  // namespace phasesync_train::recon
