// Faults while walking (docs/faults/): every fault model of faults/fault.hpp at a ladder of
// severities, each under the rules (FC, RRC, HCA, and FC reset where phi_h itself is faulted) at
// several onsets in the gait cycle, shipped policy, free mode. Each trial walks `--before` s after
// the 2 s warm-up, takes its fault, then walks `--after` s more; reported per window before,
// during and after, with the reference jumps, the largest |delta|, the time the human clock takes
// to come back within 5 deg and the Result codes the loop saw. The envelope is the largest
// severity of each fault at which HCA has no fall, no reference jump and recovers in time.
#include "phasesync_sim/studies/faults.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>

#include "phasesync/circular_phase.hpp"
#include "phasesync/result.hpp"
#include "phasesync_sim/common/sample_stats.hpp"
#include "phasesync_sim/common/strict_number.hpp"
#include "phasesync_sim/faults/fault.hpp"
#include "phasesync_sim/report/svg_plot.hpp"
#include "phasesync_sim/report/tables.hpp"
#include "phasesync_sim/studies/study.hpp"

namespace phasesync_sim {

namespace {

constexpr double kRadToDeg = 180.0 / kPi;
constexpr int kResultOffset = 9;  // bit (code + 9) of the result mask: codes -9..2

double clock_error_deg(const RolloutSample& s) {
  return std::fabs(phasesync::circular_difference_cycles(s.delivered_phase, s.human_phase)) * 360.0;
}

FaultWindow window_of(const std::vector<RolloutSample>& samples, double t0, double t1) {
  double clock = 0, hip = 0;
  long n = 0;
  for (const RolloutSample& s : samples) {
    if (s.time_s < t0 || s.time_s >= t1) continue;
    ++n;
    clock += clock_error_deg(s);
    for (int side = 0; side < 2; ++side) {
      const int j = phasesync::joint_index(phasesync::JointGroup::Hip, phasesync::Side(side));
      const double e = s.q_robot[j] - s.q_ref[j];
      hip += e * e;
    }
  }
  FaultWindow w;
  w.clock_mae_deg = mean_over(clock, double(n));
  w.hip_rmse_to_ref_deg = rms_over(hip, 2.0 * double(n)) * kRadToDeg;
  return w;
}

}  // namespace

FaultTrialResult analyse_fault_trial(const std::vector<RolloutSample>& samples,
                                     const RolloutConfig& c, bool completed) {
  FaultTrialResult r;
  if (c.faults.faults.empty()) return r;
  const Fault& f = c.faults.faults.front();
  r.kind = double(static_cast<int>(f.kind));
  r.magnitude = f.magnitude;
  r.duration_s = f.duration_s;
  r.onset_s = f.onset_s;
  r.target = f.target;
  const double t_end = c.warmup_s + c.duration_s;
  const double end = std::max(f.end_s(), f.onset_s + kControlDt);  // at least one step
  r.before = window_of(samples, std::max(c.warmup_s, f.onset_s - 4.0), f.onset_s);
  r.during = window_of(samples, f.onset_s, end);
  r.after = window_of(samples, end, t_end);
  r.walking_continues = completed ? 1 : 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const RolloutSample& s = samples[i];
    if (s.time_s < c.warmup_s) continue;
    const int bit = std::clamp(s.result + kResultOffset, 0, 30);
    r.result_mask = double(long(r.result_mask) | (1L << bit));
    if (s.time_s >= f.onset_s) {
      r.max_abs_delta = std::max(r.max_abs_delta, std::fabs(s.delta));
      r.held_steps += s.held ? 1 : 0;
    }
    // A jump: this step's advance of phi_d departs from the previous step's by more than
    // kJumpCycles (the onset's restart step excluded).
    if (i < 2 || samples[i - 2].time_s < c.warmup_s) continue;
    const double a1 =
        phasesync::circular_difference_cycles(s.delivered_phase, samples[i - 1].delivered_phase);
    const double a0 = phasesync::circular_difference_cycles(samples[i - 1].delivered_phase,
                                                            samples[i - 2].delivered_phase);
    const double departure = std::fabs(a1 - a0);
    if (departure > kJumpCycles) {
      ++r.reference_jumps;
      r.max_jump_cycles = std::max(r.max_jump_cycles, departure);
    }
  }
  if (!completed) return r;
  // 1-s windows of the clock error from prefix sums: the recovery time is the start of the first
  // window that starts at or after the fault's end and is within kRecoveredDeg (so a window
  // reaching back into the walk before the fault never counts).
  const long w = std::lround(1.0 / kControlDt);
  std::vector<double> prefix(samples.size() + 1, 0.0);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    prefix[i + 1] = prefix[i] + clock_error_deg(samples[i]);
  }
  for (std::size_t i = 0; i + std::size_t(w) <= samples.size(); ++i) {
    if (samples[i].time_s < end - 1e-9) continue;
    const double mae = (prefix[i + std::size_t(w)] - prefix[i]) / double(w);
    if (mae <= kRecoveredDeg) {
      r.recovery_time_s = std::max(0.0, samples[i].time_s - end);
      break;
    }
  }
  return r;
}

namespace {

struct FaultField {
  const char* name;
  StudyColumn::Kind kind;
  double FaultTrialResult::*member;
  FaultWindow FaultTrialResult::*window = nullptr;
  double FaultWindow::*window_member = nullptr;
};

const std::vector<FaultField>& fault_fields() {
  using K = StudyColumn::Kind;
  using R = FaultTrialResult;
  static const std::vector<FaultField> fields = {
      {"fault_kind", K::Count, &R::kind},
      {"fault_level", K::Count, &R::level},
      {"fault_magnitude", K::Real, &R::magnitude},
      {"fault_duration_s", K::Real, &R::duration_s},
      {"fault_onset_s", K::Real, &R::onset_s},
      {"fault_target", K::Count, &R::target},
      {"fault_before_clock_mae_deg", K::Real, nullptr, &R::before, &FaultWindow::clock_mae_deg},
      {"fault_during_clock_mae_deg", K::Real, nullptr, &R::during, &FaultWindow::clock_mae_deg},
      {"fault_after_clock_mae_deg", K::Real, nullptr, &R::after, &FaultWindow::clock_mae_deg},
      {"fault_before_hip_rmse_to_ref_deg", K::Real, nullptr, &R::before,
       &FaultWindow::hip_rmse_to_ref_deg},
      {"fault_during_hip_rmse_to_ref_deg", K::Real, nullptr, &R::during,
       &FaultWindow::hip_rmse_to_ref_deg},
      {"fault_after_hip_rmse_to_ref_deg", K::Real, nullptr, &R::after,
       &FaultWindow::hip_rmse_to_ref_deg},
      {"fault_reference_jumps", K::Count, &R::reference_jumps},
      {"fault_max_jump_cycles", K::Real, &R::max_jump_cycles},
      {"fault_max_abs_delta", K::Real, &R::max_abs_delta},
      {"fault_held_steps", K::Count, &R::held_steps},
      {"fault_result_mask", K::Count, &R::result_mask},
      {"fault_recovery_time_s", K::Real, &R::recovery_time_s},
      {"fault_walking_continues", K::Flag, &R::walking_continues},
  };
  return fields;
}

double& field_ref(const FaultField& f, FaultTrialResult& r) {
  return f.member ? r.*f.member : (r.*f.window).*f.window_member;
}

}  // namespace

std::vector<StudyColumn> fault_columns() {
  std::vector<StudyColumn> columns;
  FaultTrialResult unset;
  for (const FaultField& f : fault_fields())
    columns.push_back({f.name, f.kind, field_ref(f, unset)});
  return columns;
}

void store_fault_result(const FaultTrialResult& result, StudyValues& values) {
  FaultTrialResult r = result;
  for (const FaultField& f : fault_fields()) values[f.name] = field_ref(f, r);
}

FaultTrialResult fault_result_of(const TrialRecord& record) {
  FaultTrialResult r;
  for (const FaultField& f : fault_fields()) {
    const auto it = record.study_values.find(f.name);
    if (it != record.study_values.end()) field_ref(f, r) = it->second;
  }
  return r;
}

namespace {

// One severity of a fault: magnitude, duration (s) and target.
struct Severity {
  double magnitude;
  double duration_s;
  int target;
};

int joint(phasesync::JointGroup g) {
  return phasesync::joint_index(g, phasesync::Side::Left);
}

// The severity ladders, mildest first (docs/faults/ says why these values).
std::vector<Severity> ladder(FaultKind kind) {
  const double step = kControlDt;
  const int hip = joint(phasesync::JointGroup::Hip), knee = joint(phasesync::JointGroup::Knee);
  constexpr int kThighGyroY = 4;
  switch (kind) {
    case FaultKind::HumanPhaseLost:
    case FaultKind::HumanPhaseFrozen:
      return {{0, 0.1, 0}, {0, 0.5, 0}, {0, 1.0, 0}, {0, 3.0, 0}};
    case FaultKind::HumanPhaseJump:
      return {{0.1, 2, 0}, {-0.1, 2, 0}, {0.25, 2, 0}, {-0.25, 2, 0}, {0.45, 2, 0}, {-0.45, 2, 0}};
    case FaultKind::HumanPhaseStale:
      return {{0.2, 0.1, 0}, {0.2, 0.5, 0}, {0.2, 1.0, 0}, {0.2, 3.0, 0}};
    case FaultKind::CadenceSpike:
      return {{1.25, 0.5, 0}, {1.5, 0.5, 0}, {2.0, 0.5, 0}, {3.0, 0.5, 0}};
    case FaultKind::ImuChannelDropped:
    case FaultKind::ImuChannelStuck:
      return {{0, 0.5, kThighGyroY}, {0, 1.0, kThighGyroY}, {0, 3.0, kThighGyroY}};
    case FaultKind::ImuChannelSaturated:
      return {{2.0, 1.0, kThighGyroY}, {1.0, 1.0, kThighGyroY}, {0.5, 1.0, kThighGyroY}};
    case FaultKind::ImuBiasStep:
      return {{0.2, 1.0, kThighGyroY}, {0.5, 1.0, kThighGyroY}, {1.0, 1.0, kThighGyroY}};
    case FaultKind::ImuRateHalved:
      return {{0, 1.0, 0}, {0, 3.0, 0}};
    case FaultKind::EncoderStale:
      return {{0.1, step, 0}, {0.1, 0.1, 0}, {0.1, 0.5, 0}, {0.1, 1.0, 0}};
    case FaultKind::EncoderNaN:
      return {{0, step, hip}, {0, 0.1, hip}, {0, 0.5, hip}, {0, 1.0, hip}};
    case FaultKind::EncoderStuck:
      return {{0, 0.1, hip}, {0, 0.5, hip}, {0, 1.0, hip}, {0, 3.0, hip}};
    case FaultKind::EncoderSpike:
      return {{0.2, step, hip}, {0.5, step, hip}, {1.0, step, hip}, {2.0, step, hip}};
    case FaultKind::DtJitter:
      return {{1.25, 3.0, 0}, {1.5, 3.0, 0}, {2.0, 3.0, 0}};
    case FaultKind::MissedStep:
      return {{0, step, 0}, {0, 3 * step, 0}, {0, 6 * step, 0}, {0, 12 * step, 0}};
    case FaultKind::SensingDelaySpike:
      return {{1, 0.5, 0}, {2, 0.5, 0}, {3, 0.5, 0}, {6, 0.5, 0}};
    case FaultKind::TorqueLost:
      return {{0, 0.1, hip}, {0, 0.5, hip}, {0, 1.0, hip}, {0, 3.0, hip}};
    case FaultKind::VelocityRunaway:
      return {{1, 0.05, knee}, {1, 0.1, knee}, {1, 0.25, knee}, {1, 0.5, knee}};
  }
  return {};
}

// A fault's place on its kind's ladder.
int level_of(const Fault& f) {
  const std::vector<Severity> levels = ladder(f.kind);
  for (std::size_t i = 0; i < levels.size(); ++i) {
    if (levels[i].magnitude == f.magnitude && levels[i].duration_s == f.duration_s &&
        levels[i].target == f.target) {
      return int(i);
    }
  }
  throw std::logic_error("faults: a trial's fault is not on its ladder");
}

// Whether FC reset belongs to a fault's trials: where phi_h itself is faulted.
bool phi_h_fault(FaultKind kind) {
  const FaultFamily f = family_of(kind);
  return f == FaultFamily::HumanPhase || f == FaultFamily::Imu;
}

struct FaultsOptions {
  std::string kinds = "all";  // "all" or a comma list of fault names or family names
  int onsets = 4;             // onsets k / onsets of a cycle after the before window
  int max_levels = 6;         // the first L severities of each ladder
  double before_s = 4.0;
  double after_s = 6.0;
  double recovery_limit_s = 5.0;  // the envelope's stated recovery time
};

std::vector<FaultKind> selected_kinds(const FaultsOptions& o, bool sensed_human) {
  std::vector<FaultKind> kinds;
  for (const std::string& item : split_list(lowercase(o.kinds))) {
    bool matched = false;
    for (int k = 0; k < kFaultKinds; ++k) {
      const FaultKind kind = FaultKind(k);
      const bool all = item == "all" && (family_of(kind) != FaultFamily::Imu || sensed_human);
      if (all || item == fault_kind_name(kind) || item == fault_family_name(family_of(kind))) {
        if (std::find(kinds.begin(), kinds.end(), kind) == kinds.end()) kinds.push_back(kind);
        matched = true;
      }
    }
    if (!matched) parse_fault_kind(item);  // throws, naming the choices
  }
  for (FaultKind k : kinds) {
    if (family_of(k) == FaultFamily::Imu && !sensed_human) {
      throw std::invalid_argument(std::string("faults: ") + fault_kind_name(k) +
                                  " feeds the IMU chain: add --sensed-human");
    }
  }
  return kinds;
}

// Three significant digits: the ladders' values are round, a step is 0.0167 s.
std::string short_number(double v) {
  std::ostringstream s;
  s.precision(3);
  s << v;
  return s.str();
}

std::string severity_label(FaultKind kind, double magnitude, double duration_s) {
  const std::string unit = fault_magnitude_unit(kind);
  return (unit.empty() ? std::string() : short_number(magnitude) + ' ' + unit + " for ") +
         short_number(duration_s) + " s";
}

std::string codes_seen(long mask) {
  std::string out;
  for (int bit = 0; bit < 31; ++bit) {
    if (!(mask & (1L << bit))) continue;
    if (!out.empty()) out += ", ";
    out += phasesync::to_string(phasesync::Result(bit - kResultOffset));
  }
  return out.empty() ? "—" : out;
}

// The trials of one fault, severity and rule.
struct Cell {
  long trials = 0, walking = 0, with_jumps = 0, recovered = 0;
  double max_jump = 0, max_delta = 0, recovery_max_s = 0;
  FaultWindow before, during, after;  // means
  long mask = 0;
  bool passes(double limit_s) const {
    return trials > 0 && walking == trials && with_jumps == 0 && recovered == trials &&
           recovery_max_s <= limit_s;
  }
};

using CellKey = std::tuple<int, int, std::string>;  // kind, level, rule

std::map<CellKey, Cell> cells_of(const std::vector<TrialRecord>& records) {
  std::map<CellKey, Cell> cells;
  std::map<CellKey, long> counts;
  for (const TrialRecord& rec : records) {
    const FaultTrialResult r = fault_result_of(rec);
    if (r.kind < 0) continue;
    Cell& c = cells[{int(r.kind), int(r.level), rec.spec.rule}];
    ++c.trials;
    c.walking += r.walking_continues != 0;
    c.with_jumps += r.reference_jumps > 0;
    c.max_jump = std::max(c.max_jump, r.max_jump_cycles);
    c.max_delta = std::max(c.max_delta, r.max_abs_delta);
    if (r.recovery_time_s >= 0) {
      ++c.recovered;
      c.recovery_max_s = std::max(c.recovery_max_s, r.recovery_time_s);
    }
    c.mask |= long(r.result_mask);
    auto add = [&](FaultWindow& sum, const FaultWindow& w) {
      sum.clock_mae_deg += w.clock_mae_deg;
      sum.hip_rmse_to_ref_deg += w.hip_rmse_to_ref_deg;
    };
    add(c.before, r.before);
    add(c.during, r.during);
    add(c.after, r.after);
  }
  for (auto& [key, c] : cells) {
    for (FaultWindow* w : {&c.before, &c.during, &c.after}) {
      w->clock_mae_deg /= double(c.trials);
      w->hip_rmse_to_ref_deg /= double(c.trials);
    }
  }
  return cells;
}

// The severities (magnitude, duration) of a kind's trials, by level.
std::map<int, std::pair<double, double>> severities(const std::vector<TrialRecord>& records,
                                                    int kind) {
  std::map<int, std::pair<double, double>> s;
  for (const TrialRecord& rec : records) {
    const FaultTrialResult r = fault_result_of(rec);
    if (int(r.kind) == kind) s[int(r.level)] = {r.magnitude, r.duration_s};
  }
  return s;
}

std::vector<int> kinds_in(const std::vector<TrialRecord>& records) {
  std::vector<int> kinds;
  for (const TrialRecord& rec : records) {
    const int k = int(fault_result_of(rec).kind);
    if (k >= 0 && std::find(kinds.begin(), kinds.end(), k) == kinds.end()) kinds.push_back(k);
  }
  std::sort(kinds.begin(), kinds.end());
  return kinds;
}

// The envelope of one kind under `rule`: the largest level such that it and every milder level
// pass; -1 when the mildest fails. `all_fall`: a level at which every rule fell.
struct Envelope {
  int largest_passing = -1;
  int first_failing = -1;
  std::vector<int> all_rules_fall;
};

Envelope envelope_of(const std::map<CellKey, Cell>& cells, int kind, const std::string& rule,
                     const std::vector<std::string>& rules, int levels, double limit_s) {
  Envelope e;
  for (int level = 0; level < levels; ++level) {
    const auto it = cells.find({kind, level, rule});
    if (it == cells.end()) break;
    if (e.first_failing < 0 && it->second.passes(limit_s)) e.largest_passing = level;
    if (e.first_failing < 0 && !it->second.passes(limit_s)) e.first_failing = level;
    bool every_rule_fell = true;
    for (const std::string& other : rules) {
      const auto o = cells.find({kind, level, other});
      if (o != cells.end() && o->second.walking > 0) every_rule_fell = false;
    }
    if (every_rule_fell) e.all_rules_fall.push_back(level);
  }
  return e;
}

std::string three(const FaultWindow& b, const FaultWindow& d, const FaultWindow& a,
                  double FaultWindow::*m) {
  return fixed(b.*m, 1) + " / " + fixed(d.*m, 1) + " / " + fixed(a.*m, 1);
}

std::string faults_table(const RunInfo& info, const std::vector<TrialRecord>& records) {
  const std::map<CellKey, Cell> cells = cells_of(records);
  const std::vector<std::string> rules = rules_in_order(records);
  const double limit_s = std::stod(config_value(info, "faults_recovery_limit_s"));
  std::ostringstream md;
  md << "# Faults while walking\n\n" << harness_note(info);
  md << "\nEach trial: 2 s warm-up, " << config_value(info, "faults_before_s")
     << " s of walking (the before window: its last 4 s), the fault at one of "
     << config_value(info, "faults_onsets") << " onsets spread over a gait cycle, then "
     << config_value(info, "faults_after_s")
     << " s after its end. Clock = |wrap(φ_d − φ_h)| of the delivered reference against the "
        "true human clock; a reference jump = a step whose advance of φ_d departs from the "
        "previous step's by more than "
     << short_number(kJumpCycles)
     << " cycle; recovery time = the start of the first 1-s window after the fault's end whose "
        "clock MAE is within "
     << short_number(kRecoveredDeg)
     << "° (never, after a fall). Models and responses: docs/faults/.\n\n";

  md << "## Envelope (HCA)\n\nThe largest severity at which HCA has no fall, no reference jump "
        "and every trial's human clock back within "
     << short_number(kRecoveredDeg) << "° within " << short_number(limit_s)
     << " s of the fault's end.\n\n";
  md << "| Fault | Envelope | First failing severity | Falls under every rule |\n"
        "|---|---|---|---|\n";
  for (int kind : kinds_in(records)) {
    const auto sev = severities(records, kind);
    const FaultKind k = FaultKind(kind);
    const Envelope e = envelope_of(cells, kind, "HCA", rules, int(sev.size()), limit_s);
    auto label = [&](int level) {
      const auto it = sev.find(level);
      return it == sev.end() ? std::string("—")
                             : severity_label(k, it->second.first, it->second.second);
    };
    std::string fall;
    for (int level : e.all_rules_fall) fall += (fall.empty() ? "" : "; ") + label(level);
    md << "| " << fault_kind_name(k) << " | "
       << (e.largest_passing >= 0 ? label(e.largest_passing) : std::string("none tested")) << " | "
       << (e.first_failing >= 0 ? label(e.first_failing) : std::string("—")) << " | "
       << (fall.empty() ? std::string("no") : "yes: " + fall) << " |\n";
  }

  md << "\n## Every fault, severity and rule\n\n"
        "| Fault | Severity | Rule | Trials | Walking | Trials with jumps (max, cycle) | max "
        "\\|δ\\| | Clock MAE before/during/after (°) | Hip RMSE to ref before/during/after (°) | "
        "Recovered (max, s) | Result codes seen |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [key, c] : cells) {
    const auto& [kind, level, rule] = key;
    const auto sev = severities(records, kind).at(level);
    md << "| " << fault_kind_name(FaultKind(kind)) << " | "
       << severity_label(FaultKind(kind), sev.first, sev.second) << " | " << rule << " | "
       << c.trials << " | " << c.walking << "/" << c.trials << " | " << c.with_jumps << " ("
       << fixed(c.max_jump, 3) << ") | " << fixed(c.max_delta, 3) << " | "
       << three(c.before, c.during, c.after, &FaultWindow::clock_mae_deg) << " | "
       << three(c.before, c.during, c.after, &FaultWindow::hip_rmse_to_ref_deg) << " | "
       << c.recovered << "/" << c.trials << " ("
       << (c.recovered ? fixed(c.recovery_max_s, 2) : std::string("—")) << ") | "
       << codes_seen(c.mask) << " |\n";
  }
  return md.str();
}

// One figure per family: for each fault and severity, per rule, the share of trials that walk on
// with no jump and recover (the envelope's test).
void write_family_figure(const std::string& path, FaultFamily family,
                         const std::map<CellKey, Cell>& cells,
                         const std::vector<TrialRecord>& records,
                         const std::vector<std::string>& rules, double limit_s) {
  std::vector<std::pair<int, int>> groups;  // kind, level
  for (const auto& [key, c] : cells) {
    const int kind = std::get<0>(key), level = std::get<1>(key);
    if (family_of(FaultKind(kind)) != family) continue;
    if (groups.empty() || groups.back() != std::make_pair(kind, level))
      groups.push_back({kind, level});
  }
  const double bar = 10, gap = 14;
  const double group_w = bar * double(rules.size()) + gap;
  svg::Document doc(std::max(420.0, 90 + group_w * double(groups.size())), 420);
  svg::Axes ax;
  ax.left = 60;
  ax.top = 40;
  ax.width = group_w * double(groups.size());
  ax.height = 220;
  ax.x0 = 0;
  ax.x1 = double(groups.size());
  ax.y0 = 0;
  ax.y1 = 1;
  ax.draw(doc, "", "share of trials",
          std::string("Faults: ") + fault_family_name(family) +
              " (walks on, no jump, clock back within 5° in " + short_number(limit_s) + " s)",
          0, 5);
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const auto [kind, level] = groups[g];
    for (std::size_t r = 0; r < rules.size(); ++r) {
      const auto it = cells.find({kind, level, rules[r]});
      if (it == cells.end()) continue;
      const Cell& c = it->second;
      long ok = 0;
      for (const TrialRecord& rec : records) {
        const FaultTrialResult t = fault_result_of(rec);
        if (int(t.kind) != kind || int(t.level) != level || rec.spec.rule != rules[r]) continue;
        ok += t.walking_continues != 0 && t.reference_jumps == 0 && t.recovery_time_s >= 0 &&
              t.recovery_time_s <= limit_s;
      }
      const double share = double(ok) / double(c.trials);
      const double x = ax.left + group_w * double(g) + gap / 2 + bar * double(r);
      doc.rect(x, ax.py(share), bar - 1, ax.py(0) - ax.py(share), svg::palette(int(r)));
      if (c.walking < c.trials) doc.text(x + bar / 2, ax.py(0) - 2, "F", 8, "middle");
    }
    const auto sev = severities(records, kind).at(level);
    doc.text(ax.left + group_w * (double(g) + 0.5), ax.py(0) + 10,
             std::string(fault_kind_name(FaultKind(kind))) + ": " +
                 severity_label(FaultKind(kind), sev.first, sev.second),
             9, "end", -60);
  }
  std::vector<std::pair<std::string, svg::Color>> legend;
  for (std::size_t r = 0; r < rules.size(); ++r) legend.push_back({rules[r], svg::palette(int(r))});
  ax.legend(doc, legend);
  doc.text(ax.left, doc.height() - 8, "F: some trials fell", 9);
  doc.save(path);
}

class FaultsStudy final : public TrialStudy {
 public:
  FaultsStudy() : TrialStudy("faults") {}
  std::string default_rules() const override { return "FC,FC-reset,RRC,HCA"; }

  void make_trials(TrialList& trials) const override {
    const FaultsOptions& o = o_;
    if (o.onsets < 1 || o.max_levels < 1) {
      throw std::invalid_argument("faults: --onsets and --levels must be >= 1");
    }
    const double cycle_s = 1.0 / cycle_hz(1.0);
    long condition = 0;
    for (FaultKind kind : selected_kinds(o, trials.options().sensed_human)) {
      const std::vector<Severity> levels = ladder(kind);
      for (int level = 0; level < std::min(o.max_levels, int(levels.size())); ++level) {
        const Severity& sev = levels[std::size_t(level)];
        for (int k = 0; k < o.onsets; ++k, ++condition) {
          const double offset_s = cycle_s * double(k) / double(o.onsets);
          for (const RuleSpec& rule : trials.rules()) {
            if (rule.label == "FC-reset" && !phi_h_fault(kind)) continue;
            TrialSpec t = trials.start(rule);
            t.condition = condition;
            t.name = std::string("faults_") + fault_kind_name(kind) + "_l" + std::to_string(level) +
                     "_o" + std::to_string(k) + "_" + rule.label;
            apply_timing_window(t, trials.options());
            t.config.duration_s = o.before_s + offset_s + sev.duration_s + o.after_s;
            t.config.steady_window_s = std::min(10.0, t.config.duration_s);
            Fault f;
            f.kind = kind;
            f.onset_s = t.config.warmup_s + o.before_s + offset_s;
            f.duration_s = sev.duration_s;
            f.magnitude = sev.magnitude;
            f.target = sev.target;
            t.config.faults.faults = {f};
            t.config.faults.seed = trial_seed(trials.options().seed, trials.size()) ^ 0xfa17ULL;
            trials.add(t);
          }
        }
      }
    }
  }

  void describe(ConfigList& kv) const override {
    kv.emplace_back("faults_kinds", o_.kinds);
    kv.emplace_back("faults_onsets", std::to_string(o_.onsets));
    kv.emplace_back("faults_levels", std::to_string(o_.max_levels));
    kv.emplace_back("faults_before_s", config_number(o_.before_s));
    kv.emplace_back("faults_after_s", config_number(o_.after_s));
    kv.emplace_back("faults_recovery_limit_s", config_number(o_.recovery_limit_s));
  }

  void add_summary(Json& summary, const RunInfo& info,
                   const std::vector<TrialRecord>& records) const override {
    const std::map<CellKey, Cell> cells = cells_of(records);
    const std::vector<std::string> rules = rules_in_order(records);
    const double limit_s = std::stod(config_value(info, "faults_recovery_limit_s"));
    Json& faults = summary["faults"] = Json::object();
    for (const auto& [key, c] : cells) {
      const auto& [kind, level, rule] = key;
      const auto sev = severities(records, kind).at(level);
      Json& k = faults[fault_kind_name(FaultKind(kind))];
      k["family"] = fault_family_name(family_of(FaultKind(kind)));
      Json& l = k["levels"][std::to_string(level)];
      l["magnitude"] = json_number(sev.first);
      l["duration_s"] = json_number(sev.second);
      l["rules"][rule] = {
          {"trials", c.trials},
          {"walking_continues", c.walking},
          {"trials_with_reference_jumps", c.with_jumps},
          {"max_jump_cycles", json_number(c.max_jump)},
          {"max_abs_delta", json_number(c.max_delta)},
          {"recovered", c.recovered},
          {"recovery_time_s_max", json_number(c.recovered ? c.recovery_max_s : kNaN)},
          {"clock_mae_deg",
           {json_number(c.before.clock_mae_deg), json_number(c.during.clock_mae_deg),
            json_number(c.after.clock_mae_deg)}},
          {"hip_rmse_to_ref_deg",
           {json_number(c.before.hip_rmse_to_ref_deg), json_number(c.during.hip_rmse_to_ref_deg),
            json_number(c.after.hip_rmse_to_ref_deg)}},
          {"result_codes", codes_seen(c.mask)}};
    }
    Json& env = summary["faults_envelope_hca"] = Json::object();
    for (int kind : kinds_in(records)) {
      const auto sev = severities(records, kind);
      const Envelope e = envelope_of(cells, kind, "HCA", rules, int(sev.size()), limit_s);
      Json j = {{"largest_passing_level", e.largest_passing},
                {"first_failing_level", e.first_failing}};
      if (e.largest_passing >= 0) {
        j["magnitude"] = json_number(sev.at(e.largest_passing).first);
        j["duration_s"] = json_number(sev.at(e.largest_passing).second);
      }
      j["levels_where_every_rule_falls"] = e.all_rules_fall;
      env[fault_kind_name(FaultKind(kind))] = j;
    }
  }

  std::string table(const RunInfo& info, const std::vector<TrialRecord>& records) const override {
    return faults_table(info, records);
  }

  void write_figures(const FigureInput& in, std::vector<std::string>& notes) const override {
    (void)notes;
    const std::map<CellKey, Cell> cells = cells_of(in.records);
    const std::vector<std::string> rules = rules_in_order(in.records);
    const double limit_s = std::stod(config_value(in.info, "faults_recovery_limit_s"));
    for (int f = 0; f < kFaultFamilies; ++f) {
      bool any = false;
      for (const auto& [key, c] : cells)
        any = any || family_of(FaultKind(std::get<0>(key))) == FaultFamily(f);
      if (!any) continue;
      write_family_figure(in.out_dir + "/faults_" + fault_family_name(FaultFamily(f)) + ".svg",
                          FaultFamily(f), cells, in.records, rules, limit_s);
    }
  }

  void analyse_trial(const TrialSpec& spec, const std::vector<RolloutSample>& samples,
                     bool completed, StudyValues& values) const override {
    if (spec.config.faults.empty()) return;
    FaultTrialResult r = analyse_fault_trial(samples, spec.config, completed);
    r.level = level_of(spec.config.faults.faults.front());
    store_fault_result(r, values);
  }

 protected:
  void add_study_options(CLI::App& sub) override {
    sub.add_option("--faults", o_.kinds,
                   "all, or a comma list of fault or family names (docs/faults/)")
        ->type_name("LIST")
        ->capture_default_str();
    add_number_option(sub, "--onsets", o_.onsets, 1, 64, "onsets k/onsets of a gait cycle")
        ->type_name("COUNT");
    add_number_option(sub, "--levels", o_.max_levels, 1, 16,
                      "the first LEVELS severities of each fault's ladder")
        ->type_name("COUNT");
    add_number_option(sub, "--before", o_.before_s, 1.0, 60.0, "walking before the fault, s")
        ->type_name("SECONDS");
    add_number_option(sub, "--after", o_.after_s, 1.0, 60.0, "walking after the fault, s")
        ->type_name("SECONDS");
    add_number_option(sub, "--recovery-limit", o_.recovery_limit_s, 0.0, 60.0,
                      "the envelope's recovery time, s")
        ->type_name("SECONDS");
  }

 private:
  FaultsOptions o_;
};

}  // namespace

std::unique_ptr<Study> make_faults_study() {
  return std::make_unique<FaultsStudy>();
}

}  // namespace phasesync_sim
