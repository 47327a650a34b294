#include "phasesync_sim/trials/trial_pool.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <filesystem>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "phasesync_sim/rollout/batched_rollouts.hpp"

namespace phasesync_sim {

namespace {

// The shared state of a run's worker threads: the trial counter, the records and the first error.
struct TrialPool {
  TrialPool(const std::vector<TrialSpec>& trials_in, std::vector<TrialRecord>& records_in,
            const EvaluationOptions& options_in, const TrialAnalysis& analyse_in)
      : trials(trials_in),
        records(records_in),
        options(options_in),
        analyse(analyse_in),
        rollout_dir(options_in.out_dir + "/rollouts") {}

  const std::vector<TrialSpec>& trials;
  std::vector<TrialRecord>& records;
  const EvaluationOptions& options;
  const TrialAnalysis& analyse;
  std::string rollout_dir;
  std::atomic<std::size_t> next{0};
  std::atomic<long> done{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;

  const RolloutConfig* take(std::size_t& i) {
    i = next.fetch_add(1);
    return i < trials.size() && !failed.load() ? &trials[i].config : nullptr;
  }

  // Records a finished rollout and writes its CSV when asked (or when a figure needs it).
  void finish(std::size_t i, RolloutResult&& r) {
    const TrialSpec& spec = trials[i];
    if (!(options.write_csv || spec.figure)) {
      records[i] = record_trial(spec, std::move(r), nullptr, analyse);
    } else {
      RolloutResult csv;
      csv.config = spec.config;
      records[i] = record_trial(spec, std::move(r), &csv.samples, analyse);
      csv.metrics = records[i].metrics;
      write_rollout_csv(rollout_dir + "/" + spec.name + ".csv", csv);
    }
    done.fetch_add(1);
  }

  // One worker: lockstep batches of options.batch rollouts (batched_rollouts.hpp).
  void work(const phasesync::MotionBankView<double>& bank, const PolicyFactory& factory) {
    try {
      std::unique_ptr<BatchPolicy> policy = make_batch_policy(factory, options.batch);
      run_batched_rollouts(
          bank, *policy, [this](std::size_t& i) { return take(i); },
          [this](std::size_t i, RolloutResult&& r) { finish(i, std::move(r)); });
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      failed.store(true);
    }
  }
};

}  // namespace

std::vector<TrialRecord> run_trials(const std::vector<TrialSpec>& trials,
                                    const phasesync::MotionBankView<double>& bank,
                                    const PolicyFactory& factory, const EvaluationOptions& o,
                                    const ProgressFn& progress, const TrialAnalysis& analyse) {
  if (o.batch < 1) throw std::invalid_argument("--batch must be >= 1");
  std::vector<TrialRecord> records(trials.size());
  TrialPool pool_state(trials, records, o, analyse);
  bool need_dir = false;
  for (const TrialSpec& t : trials) need_dir = need_dir || o.write_csv || t.figure;
  if (need_dir) std::filesystem::create_directories(pool_state.rollout_dir);
  std::atomic<long>& done = pool_state.done;
  std::atomic<bool>& failed = pool_state.failed;
  auto worker = [&]() { pool_state.work(bank, factory); };

  const int n_threads =
      std::max(1, std::min<int>(o.threads, int(std::max<std::size_t>(1, trials.size()))));
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  std::vector<std::thread> pool;
  for (int k = 0; k < n_threads; ++k) pool.emplace_back(worker);
  const long total = long(trials.size());
  while (progress && done.load() < total && !failed.load()) {
    progress(done.load(), total, elapsed());
    // Poll at 5 Hz; a worker finishing a trial is never blocked by this.
    for (int k = 0; k < 20 && done.load() < total && !failed.load(); ++k) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  for (std::thread& t : pool) t.join();
  if (progress) progress(done.load(), total, elapsed());
  if (pool_state.error) std::rethrow_exception(pool_state.error);
  return records;
}

}  // namespace phasesync_sim
