// log.csv: one row per iteration (csv_header, csv_row); a resumed run's log brought to the current
// columns (upgrade_log) and cut back to its checkpoint (truncate_log); training_curve.svg (plot).
#pragma once

#include <array>
#include <filesystem>
#include <string>

#include "../algorithms/ppo.hpp"
#include "checkpoint.hpp"
#include "phasesync_sim/training/walk_env.hpp"

namespace phasesync_train {

// What one iteration measured.
struct IterationLog {
  double mean_reward = 0;
  std::array<double, phasesync_sim::kNumRewardTerms> terms{};
  double episode_length = 0, episode_return = 0, fall_rate = 0, tracking_rate = 0, timeout_rate = 0;
  long episodes = 0;
  PpoLosses losses;
  double collect_s = 0, learn_s = 0, env_s = 0, gae_s = 0;
  // CPU seconds of the whole process (every thread): rollout, of it the environment, and update.
  double rollout_cpu_s = 0, env_cpu_s = 0, learn_cpu_s = 0;
  // Data parallel: the bytes this rank passed to the collectives and the wall time in them.
  double comm_bytes = 0, comm_s = 0;
};

std::string csv_header();
std::string csv_row(const TrainState& st, const IterationLog& l, double progress, double std_mean,
                    long step_samples);
// A log written by an older trainer (other columns) is rewritten under the current header, columns
// matched by name and missing ones left empty, so a resumed run keeps one consistent CSV.
void upgrade_log(const std::filesystem::path& path, const std::string& header);
// Drops rows logged after the checkpoint a run resumes from (a run stopped between checkpoints
// repeats those iterations), so the log has one row per iteration.
void truncate_log(const std::filesystem::path& path, long iteration);
// Draws out/log.csv into out/training_curve.svg with plot_log.py (a note when that fails).
void plot(const std::filesystem::path& out);

}  // namespace phasesync_train
