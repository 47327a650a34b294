#include "phasesync_sim/trials/trial.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "phasesync/circular_phase.hpp"

namespace phasesync_sim {

std::uint64_t trial_seed(std::uint64_t seed, long index) noexcept {
  // splitmix64 of the run seed combined with the trial index.
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (std::uint64_t(index) + 1ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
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

}  // namespace phasesync_sim
