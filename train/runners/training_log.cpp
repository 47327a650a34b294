#include "training_log.hpp"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <vector>

#include "phasesync_sim/report/report_vocabulary.hpp"

namespace phasesync_train {

namespace fs = std::filesystem;
using phasesync_sim::split_csv;

namespace {

std::string plot_script() {
#ifdef PHASESYNC_TRAIN_SOURCE_DIR
  return std::string(PHASESYNC_TRAIN_SOURCE_DIR) + "/plot_log.py";
#else
  return "train/plot_log.py";
#endif
}

}  // namespace

std::string csv_header() {
  std::string h = "iteration,samples,wall_s,mean_reward";
  for (int k = 0; k < phasesync_sim::kNumRewardTerms; ++k) {
    h += std::string(",r_") + phasesync_sim::reward_term_name(k);
  }
  h += ",episodes,episode_length,episode_return,fall_rate,tracking_rate,timeout_rate,policy_loss,"
       "value_loss,entropy,kl,"
       "bc_loss,lr,curriculum_progress,action_std,collect_s,learn_s,steps_per_s";
  return h;
}

std::string csv_row(const TrainState& st, const IterationLog& l, double progress, double std_mean,
                    long step_samples) {
  std::ostringstream s;
  s << std::setprecision(6) << st.iteration << ',' << st.samples << ',' << st.wall_s << ','
    << l.mean_reward;
  for (double t : l.terms) s << ',' << t;
  s << ',' << l.episodes << ',' << l.episode_length << ',' << l.episode_return << ',' << l.fall_rate
    << ',' << l.tracking_rate << ',' << l.timeout_rate << ',' << l.losses.policy_loss << ','
    << l.losses.value_loss << ',' << l.losses.entropy << ',' << l.losses.kl << ','
    << l.losses.bc_loss << ',' << st.lr << ',' << progress << ',' << std_mean << ',' << l.collect_s
    << ',' << l.learn_s << ',' << double(step_samples) / std::max(1e-9, l.collect_s + l.learn_s);
  return s.str();
}

void upgrade_log(const fs::path& path, const std::string& header) {
  std::ifstream in(path);
  std::string old_header;
  if (!in || !std::getline(in, old_header) || old_header == header) return;
  const std::vector<std::string> old_cols = split_csv(old_header), new_cols = split_csv(header);
  std::vector<int> from(new_cols.size(), -1);
  for (std::size_t i = 0; i < new_cols.size(); ++i) {
    for (std::size_t j = 0; j < old_cols.size(); ++j) {
      if (old_cols[j] == new_cols[i]) from[i] = int(j);
    }
  }
  const fs::path tmp = path.string() + ".tmp";
  std::ofstream out(tmp);
  out << header << "\n";
  for (std::string line; std::getline(in, line);) {
    const std::vector<std::string> v = split_csv(line);
    for (std::size_t i = 0; i < new_cols.size(); ++i) {
      if (i > 0) out << ',';
      if (from[i] >= 0 && std::size_t(from[i]) < v.size()) out << v[std::size_t(from[i])];
    }
    out << "\n";
  }
  out.close();
  in.close();
  fs::rename(path, path.string() + ".before_upgrade");
  fs::rename(tmp, path);
}

void truncate_log(const fs::path& path, long iteration) {
  std::ifstream in(path);
  std::string header;
  if (!in || !std::getline(in, header)) return;
  std::vector<std::string> keep;
  bool dropped = false;
  for (std::string line; std::getline(in, line);) {
    if (std::atol(line.c_str()) <= iteration) {
      keep.push_back(line);
    } else {
      dropped = true;
    }
  }
  in.close();
  if (!dropped) return;
  const fs::path tmp = path.string() + ".tmp";
  std::ofstream out(tmp);
  out << header << "\n";
  for (const std::string& line : keep) out << line << "\n";
  out.close();
  fs::rename(tmp, path);
}

void plot(const fs::path& out) {
  const std::string script = plot_script();
  if (!fs::exists(script)) return;
  const std::string cmd = "python3 '" + script + "' '" + (out / "log.csv").string() + "' '" +
                          (out / "training_curve.svg").string() + "' > /dev/null 2>&1";
  if (std::system(cmd.c_str()) != 0) std::cerr << "note: plotting failed (" << cmd << ")\n";
}

}  // namespace phasesync_train
