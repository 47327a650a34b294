#include "phasesync_sim/trials/trial.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <limits>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "phasesync/circular_phase.hpp"
#include "phasesync/paper_defaults.hpp"
#include "phasesync_sim/human/real_eval.hpp"
#include "phasesync_sim/rollout/batched_rollouts.hpp"

namespace phasesync_sim {

using phasesync::RateRule;

std::string lowercase(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto b = item.find_first_not_of(" \t");
    const auto e = item.find_last_not_of(" \t");
    if (b != std::string::npos) out.push_back(item.substr(b, e - b + 1));
  }
  return out;
}

std::vector<RuleSpec> parse_rules(const std::string& list) {
  std::vector<RuleSpec> rules;
  for (const std::string& item : split_list(list)) {
    const std::string l = lowercase(item);
    if (l == "fc" || l == "fc-cont" || l == "fixed-clock") {
      rules.push_back({"FC", RateRule::FixedClock});
    } else if (l == "fc-reset" || l == "reset") {
      rules.push_back({"FC-reset", RateRule::FixedClockReset});
    } else if (l == "rrc") {
      rules.push_back({"RRC", RateRule::RobotRelative});
    } else if (l == "hca") {
      rules.push_back({"HCA", RateRule::HumanClockAnchored});
    } else {
      throw std::invalid_argument("unknown rule '" + item + "' (FC, FC-reset, RRC, HCA)");
    }
  }
  if (rules.empty()) throw std::invalid_argument("empty rule list");
  return rules;
}

std::uint64_t trial_seed(std::uint64_t seed, long index) noexcept {
  // splitmix64 of the run seed combined with the trial index.
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (std::uint64_t(index) + 1ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

void load_sensing_models(EvaluationOptions& o, const phasesync::MotionBankView<double>& bank) {
  if (!o.real_human.empty() && o.real_human_replays.empty()) {
    if (o.sensed_human)
      throw std::invalid_argument("--real-human and --sensed-human exclude each other");
    const std::string path = o.reconstructor.empty() ? real_reconstructor_path() : o.reconstructor;
    o.real_human_replays = load_real_human_replays(
        o.real_human, sibling_recordings(o.real_human.front()), path, o.real_human_offset_cycles);
  }
  if (!o.sensed_human) return;
  const std::string path = o.reconstructor.empty() ? default_reconstructor_path() : o.reconstructor;
  o.human_sensing_models = load_human_sensing_models(bank, path);
}

std::vector<TrialSpec> select_trials(std::vector<TrialSpec> trials, const EvaluationOptions& o) {
  if (o.shard_count < 1 || o.shard_index < 1 || o.shard_index > o.shard_count) {
    throw std::invalid_argument("--shard K/N needs 1 <= K <= N");
  }
  if (o.trials_limit >= 0 && long(trials.size()) > o.trials_limit) {
    trials.resize(std::size_t(o.trials_limit));
  }
  std::vector<TrialSpec> kept;
  for (TrialSpec& t : trials) {
    if (t.index % o.shard_count == o.shard_index - 1) kept.push_back(std::move(t));
  }
  return kept;
}

DeratingResult analyse_derating(const std::vector<RolloutSample>& samples, const RolloutConfig& c,
                                bool completed) {
  DeratingResult d;
  const double t_end = c.warmup_s + c.duration_s;
  const double pre_start = std::max(c.warmup_s, c.derating.start_s - 5.0);
  d.before = window_metrics(samples, pre_start, c.derating.start_s);
  d.during = window_metrics(samples, c.derating.start_s, c.derating.end_s);
  d.after = window_metrics(samples, c.derating.end_s, t_end);
  d.walking_continues = completed;
  d.pre_level_deg = d.before.hip_rmse_to_ref_deg;
  d.threshold_deg = std::max(1.10 * d.pre_level_deg, d.pre_level_deg + 1.0);
  // Trailing 1-s window of the bilateral hip error, from prefix sums over the samples.
  const long w = std::lround(1.0 / kControlDt);
  std::vector<double> prefix(samples.size() + 1, 0.0);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    double e2 = 0;
    for (int side = 0; side < 2; ++side) {
      const int j = phasesync::joint_index(phasesync::JointGroup::Hip, phasesync::Side(side));
      const double e = samples[i].q_robot[j] - samples[i].q_ref[j];
      e2 += e * e;
    }
    prefix[i + 1] = prefix[i] + e2;
  }
  constexpr double kRadToDeg = 180.0 / kPi;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const double t_window_end = samples[i].time_s + kControlDt;  // window [t_end - 1 s, t_end)
    if (t_window_end < c.derating.end_s - 1e-9 || long(i) + 1 < w) continue;
    const double rmse =
        std::sqrt((prefix[i + 1] - prefix[i + 1 - std::size_t(w)]) / (2.0 * w)) * kRadToDeg;
    if (rmse <= d.threshold_deg) {
      d.recovery_time_s = std::max(0.0, t_window_end - c.derating.end_s);
      break;
    }
  }
  return d;
}

TrialRecord record_trial(const TrialSpec& spec, RolloutResult&& r,
                         std::vector<RolloutSample>* samples_out) {
  TrialRecord rec;
  rec.spec = spec;
  rec.metrics = r.metrics;
  const long onset = std::lround(spec.config.warmup_s / kControlDt);
  const long total = onset + std::lround(spec.config.duration_s / kControlDt);
  rec.phase_error_curve_deg.assign(std::size_t(total - onset),
                                   std::numeric_limits<float>::quiet_NaN());
  for (std::size_t k = std::size_t(onset); k < r.samples.size(); ++k) {
    const RolloutSample& s = r.samples[k];
    if (!std::isfinite(s.robot_phase_observer)) continue;
    const double e = phasesync::wrap_signed_cycles(s.robot_phase_observer - s.human_phase);
    rec.phase_error_curve_deg[k - std::size_t(onset)] = float(std::fabs(e) * 360.0);
  }
  if (spec.config.derating.enabled) {
    rec.derating = analyse_derating(r.samples, spec.config, r.metrics.completed);
  }
  if (samples_out) *samples_out = std::move(r.samples);
  return rec;
}

TrialRecord run_trial(const TrialSpec& spec, const phasesync::MotionBankView<double>& bank,
                      Policy& policy, std::vector<RolloutSample>* samples_out) {
  return record_trial(spec, run_rollout(bank, policy, spec.config), samples_out);
}

namespace {

// The shared state of a run's worker threads: the trial counter, the records and the first error.
struct TrialPool {
  TrialPool(const std::vector<TrialSpec>& trials_in, std::vector<TrialRecord>& records_in,
            const EvaluationOptions& options_in)
      : trials(trials_in),
        records(records_in),
        options(options_in),
        rollout_dir(options_in.out_dir + "/rollouts") {}

  const std::vector<TrialSpec>& trials;
  std::vector<TrialRecord>& records;
  const EvaluationOptions& options;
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
      records[i] = record_trial(spec, std::move(r), nullptr);
    } else {
      RolloutResult csv;
      csv.config = spec.config;
      records[i] = record_trial(spec, std::move(r), &csv.samples);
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
                                    const ProgressFn& progress) {
  if (o.batch < 1) throw std::invalid_argument("--batch must be >= 1");
  std::vector<TrialRecord> records(trials.size());
  TrialPool pool_state(trials, records, o);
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
