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

TrialRecord record_trial(const TrialSpec& spec, RolloutResult&& r,
                         std::vector<RolloutSample>* samples_out, const TrialAnalysis& analyse) {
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
  if (analyse) analyse(spec, r.samples, r.metrics.completed, rec.study_values);
  if (samples_out) *samples_out = std::move(r.samples);
  return rec;
}

TrialRecord run_trial(const TrialSpec& spec, const phasesync::MotionBankView<double>& bank,
                      Policy& policy, std::vector<RolloutSample>* samples_out,
                      const TrialAnalysis& analyse) {
  return record_trial(spec, run_rollout(bank, policy, spec.config), samples_out, analyse);
}

}  // namespace phasesync_sim
