#include "checkpoint.hpp"

#include <fstream>
#include <iomanip>
#include <stdexcept>
#include <string>

namespace phasesync_train {

namespace fs = std::filesystem;

void save_checkpoint(const fs::path& dir, ActorCritic& net, torch::optim::Adam& opt,
                     const TrainState& st) {
  fs::create_directories(dir);
  const std::string gen = "gen-" + std::to_string(st.iteration);
  const fs::path tmp = dir / (gen + ".tmp");
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  torch::save(net, (tmp / "model.pt").string());
  torch::save(opt, (tmp / "optim.pt").string());
  {
    std::ofstream f(tmp / "state.txt");
    f << std::setprecision(17) << "iteration " << st.iteration << "\nsamples " << st.samples
      << "\nwall_s " << st.wall_s << "\nlr " << st.lr << "\n";
    f.close();
    if (!f) throw std::runtime_error("cannot write " + (tmp / "state.txt").string());
  }
  // A second save of the same iteration gets a fresh name: the generation `current` names is
  // never written to.
  fs::path final_dir = dir / gen;
  for (int k = 1; fs::exists(final_dir); ++k) final_dir = dir / (gen + "." + std::to_string(k));
  fs::rename(tmp, final_dir);
  const fs::path link_tmp = dir / "current.tmp";
  fs::remove(link_tmp);
  fs::create_directory_symlink(final_dir.filename(), link_tmp);
  fs::rename(link_tmp, dir / "current");  // the switch: atomic replace of the symlink
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    const bool generation = name.rfind("gen-", 0) == 0;
    const bool legacy = name == "model.pt" || name == "optim.pt" || name == "state.txt";
    if ((generation && name != final_dir.filename().string()) || legacy) fs::remove_all(e.path());
  }
}

bool load_checkpoint(const fs::path& dir_or_run, ActorCritic& net, torch::optim::Adam& opt,
                     TrainState& st) {
  const fs::path dir =
      fs::exists(dir_or_run / "current") ? fs::path(dir_or_run / "current") : dir_or_run;
  if (!fs::exists(dir / "state.txt") || !fs::exists(dir / "model.pt")) return false;
  torch::load(net, (dir / "model.pt").string());
  torch::load(opt, (dir / "optim.pt").string());
  std::ifstream f(dir / "state.txt");
  std::string key;
  while (f >> key) {
    if (key == "iteration")
      f >> st.iteration;
    else if (key == "samples")
      f >> st.samples;
    else if (key == "wall_s")
      f >> st.wall_s;
    else if (key == "lr")
      f >> st.lr;
  }
  return true;
}

void set_lr(torch::optim::Adam& opt, double lr) {
  for (auto& g : opt.param_groups()) static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
}

std::string foreign_run_files(const fs::path& out, const fs::path& ckpt) {
  std::error_code ec;
  if (fs::exists(fs::symlink_status(ckpt, ec))) {
    if (!fs::is_directory(ckpt, ec)) return ckpt.string() + " is not a checkpoint folder";
    for (const fs::directory_entry& e : fs::directory_iterator(ckpt, ec)) {
      const std::string name = e.path().filename().string();
      const bool own = name.rfind("gen-", 0) == 0 || name == "current" || name == "current.tmp" ||
                       name == "model.pt" || name == "optim.pt" || name == "state.txt";
      if (!own) {
        return ckpt.string() + " holds '" + name + "', which no phasesync-train checkpoint has";
      }
    }
  }
  const fs::path log = out / "log.csv";
  if (fs::exists(fs::symlink_status(log, ec))) {
    std::ifstream in(log);
    std::string header;
    std::getline(in, header);
    if (header.rfind("iteration,samples,wall_s,", 0) != 0) {
      return log.string() + " is not a phasesync-train log (its first line is '" +
             header.substr(0, 60) + "')";
    }
  }
  return "";
}

}  // namespace phasesync_train
