// Running a trial study and writing its output directory (study.hpp).
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "phasesync_sim/report/output_directory.hpp"
#include "phasesync_sim/report/report.hpp"
#include "phasesync_sim/report/trial_records.hpp"
#include "phasesync_sim/studies/study.hpp"
#include "phasesync_sim/trials/trial_pool.hpp"

namespace phasesync_sim {

namespace {

std::string clock_text(double s) {
  if (!(s >= 0) || s > 360000) return "--:--";
  const long t = long(s + 0.5);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%02ld:%02ld", t / 60, t % 60);
  return buf;
}

// Progress bar on stderr: trials done/total, elapsed, ETA. Redrawn in place on a terminal; on a
// pipe or file, one line per 10 % so logs stay short.
ProgressFn progress_bar(const std::string& label, bool quiet) {
  if (quiet) return {};
  const bool tty = isatty(STDERR_FILENO) != 0;
  auto last_decile = std::make_shared<long>(-1);
  return [label, tty, last_decile](long done, long total, double elapsed) {
    const double frac = total ? double(done) / double(total) : 1.0;
    const double eta = done ? elapsed * double(total - done) / double(done) : -1.0;
    const int width = 30;
    const int filled = int(frac * width + 0.5);
    char line[256];
    std::snprintf(line, sizeof line, "%-14s [%s%s] %ld/%ld  elapsed %s  ETA %s", label.c_str(),
                  std::string(std::size_t(filled), '#').c_str(),
                  std::string(std::size_t(width - filled), '.').c_str(), done, total,
                  clock_text(elapsed).c_str(), clock_text(eta).c_str());
    if (tty) {
      std::fprintf(stderr, "\r%s", line);
      if (done == total) std::fprintf(stderr, "\n");
    } else {
      const long decile = long(frac * 10);
      if (decile != *last_decile) {
        *last_decile = decile;
        std::fprintf(stderr, "%s\n", line);
      }
    }
    std::fflush(stderr);
  };
}

}  // namespace

std::vector<TrialRecord> run_trial_study(const TrialStudy& study, const EvaluationOptions& o,
                                         const PolicyFactory& factory, const StudyContext& context,
                                         RunInfo& info) {
  const auto t0 = std::chrono::steady_clock::now();
  // Before the sweep, not after it: refuses an --out with an earlier run, makes the staging
  // directory everything is written into (output_directory.hpp).
  StagedOutput stage(o.out_dir, o.overwrite);
  EvaluationOptions with_models = o;
  with_models.out_dir = stage.path();
  load_sensing_models(with_models, context.bank);
  std::vector<TrialSpec> all = make_trials(study, with_models);
  const long total =
      o.trials_limit >= 0 ? std::min<long>(long(all.size()), o.trials_limit) : long(all.size());
  const std::vector<TrialSpec> trials = select_trials(std::move(all), o);
  std::vector<TrialRecord> records = run_trials(
      trials, context.bank, factory, with_models, progress_bar(study.name(), o.quiet),
      [&study](const TrialSpec& spec, const std::vector<RolloutSample>& samples, bool completed,
               StudyValues& values) { study.analyse_trial(spec, samples, completed, values); });
  info.study = study.name();
  info.config = describe_options(study, o);
  info.version = context.version;
  info.threads = o.threads;
  info.total_trials = total;
  info.shard_index = o.shard_index;
  info.shard_count = o.shard_count;
  info.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  write_run_directory(study, stage.path(), info, records, context.bank, {stage.path()});
  stage.commit(context.version + ": " + study.name() + " shard " + std::to_string(o.shard_index) +
               "/" + std::to_string(o.shard_count));
  if (o.quiet) return records;
  if (o.shard_count == 1) {
    std::fprintf(stderr, "%s: %zu trials in %.1f s -> %s/summary.json, table.md\n",
                 study.name().c_str(), records.size(), info.wall_time_s, o.out_dir.c_str());
  } else {
    std::fprintf(stderr, "%s shard %d/%d: %zu trials in %.1f s -> %s/trials.csv (merge next)\n",
                 study.name().c_str(), o.shard_index, o.shard_count, records.size(),
                 info.wall_time_s, o.out_dir.c_str());
  }
  return records;
}

void write_run_directory(const TrialStudy& study, const std::string& dir, const RunInfo& info,
                         const std::vector<TrialRecord>& records,
                         const phasesync::MotionBankView<double>& bank,
                         const std::vector<std::string>& series_dirs) {
  write_trials_files(dir, info, records);
  if (info.shard_count == 1) write_reports(study, dir, info, records, bank, series_dirs);
}

}  // namespace phasesync_sim
