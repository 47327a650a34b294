#include "phasesync_sim/report/trial_records.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "phasesync_sim/common/strict_number.hpp"

namespace phasesync_sim {

namespace {

// Every cell is read in full (strict_number.hpp): "1.5garbage" or "abc" is an error naming the
// column, not 1.5 or an exception from std::stod. Reals may be nan or inf (the writer's mark for
// "not applicable"), nothing else.
template <typename T>
void parse_integer(const std::string& s, T& out) {
  if (!parse_number(std::string_view(s), out)) throw std::invalid_argument("'" + s + "'");
}

template <typename T>
T parse_real(const std::string& s) {
  T v{};
  const char* end = s.data() + s.size();
  const std::from_chars_result r = std::from_chars(s.data(), end, v);
  if (s.empty() || r.ec != std::errc() || r.ptr != end) {
    throw std::invalid_argument("'" + s.substr(0, 40) + "'");
  }
  return v;
}

bool parse_bool(const std::string& s) {
  if (s != "0" && s != "1")
    throw std::invalid_argument("'" + s.substr(0, 40) + "', expected 0 or 1");
  return s == "1";
}

// --- trials.csv columns: one table drives both writing and reading -------------------------------
struct Column {
  const char* name;
  std::function<std::string(const TrialRecord&)> get;
  std::function<void(TrialRecord&, const std::string&)> set;
};

#define PS_COL_D(name, member)                                                         \
  Column {                                                                             \
    name, [](const TrialRecord& r) { return g17(r.member); },                          \
        [](TrialRecord& r, const std::string& s) { r.member = parse_real<double>(s); } \
  }
#define PS_COL_L(name, member)                                                   \
  Column {                                                                       \
    name, [](const TrialRecord& r) { return std::to_string(r.member); },         \
        [](TrialRecord& r, const std::string& s) { parse_integer(s, r.member); } \
  }
#define PS_COL_B(name, member)                                                    \
  Column {                                                                        \
    name, [](const TrialRecord& r) { return std::string(r.member ? "1" : "0"); }, \
        [](TrialRecord& r, const std::string& s) { r.member = parse_bool(s); }    \
  }
#define PS_COL_S(name, member)                                     \
  Column {                                                         \
    name, [](const TrialRecord& r) { return r.member; },           \
        [](TrialRecord& r, const std::string& s) { r.member = s; } \
  }
// The columns every trial has: its spec and its rollout metrics.
const std::vector<Column>& generic_columns() {
  static const std::vector<Column> cols = {
      PS_COL_L("index", spec.index),
      PS_COL_L("condition", spec.condition),
      PS_COL_S("name", spec.name),
      PS_COL_S("rule", spec.rule),
      PS_COL_B("sham", spec.sham),
      PS_COL_B("figure", spec.figure),
      PS_COL_L("variant", spec.variant),
      PS_COL_D("cadence", spec.cadence),
      PS_COL_D("cadence_after", spec.cadence_after),
      PS_COL_L("start_frame", spec.start_frame),
      PS_COL_D("start_phase", spec.start_phase),
      PS_COL_D("common_shift", spec.common_shift),
      PS_COL_D("human_offset", spec.human_offset),
      PS_COL_L("seed", spec.seed),
      PS_COL_B("completed", metrics.completed),
      PS_COL_B("fell", metrics.fell),
      PS_COL_D("fall_time_s", metrics.fall_time_s),
      PS_COL_S("fall_reason", metrics.fall_reason),
      PS_COL_L("steps", metrics.steps),
      PS_COL_L("evaluated_steps", metrics.evaluated_steps),
      PS_COL_L("policy_failures", metrics.policy_failures),
      PS_COL_D("phase_mae_deg", metrics.phase_mae_deg),
      PS_COL_D("steady_phase_mae_deg", metrics.steady_phase_mae_deg),
      PS_COL_D("hip_rmse_to_human_deg", metrics.hip_rmse_to_human_deg),
      PS_COL_D("hip_rmse_to_ref_deg", metrics.hip_rmse_to_ref_deg),
      PS_COL_D("ref0to2s_hip_rmse_deg", metrics.ref0to2s_hip_rmse_deg),
      PS_COL_D("knee_rmse_to_ref_deg", metrics.knee_rmse_to_ref_deg),
      PS_COL_D("ankle_rmse_to_ref_deg", metrics.ankle_rmse_to_ref_deg),
      PS_COL_D("hip_correlation", metrics.hip_correlation),
      PS_COL_D("knee_correlation", metrics.knee_correlation),
      PS_COL_D("ankle_correlation", metrics.ankle_correlation),
      PS_COL_D("hip_amplitude_ratio", metrics.hip_amplitude_ratio),
      PS_COL_D("final_lag_cycles", metrics.final_lag_cycles),
      PS_COL_L("onset_jumps", metrics.onset_jumps),
      PS_COL_L("backward_jumps", metrics.backward_jumps),
      PS_COL_D("max_abs_delta", metrics.max_abs_delta),
      PS_COL_D("human_estimate_mae_deg", metrics.human_estimate_mae_deg),
      PS_COL_D("human_estimate_valid_fraction", metrics.human_estimate_valid_fraction),
      PS_COL_D("reconstructed_hip_rmse_deg", metrics.reconstructed_hip_rmse_deg),
  };
  return cols;
}

// A study's own column (study_columns()): its value, or `unset` when the study did not set it.
Column study_column(const StudyColumn& c) {
  using Kind = StudyColumn::Kind;
  return {c.name.c_str(),
          [c](const TrialRecord& r) {
            const auto it = r.study_values.find(c.name);
            const double v = it == r.study_values.end() ? c.unset : it->second;
            if (c.kind == Kind::Count) return std::to_string(long(v));
            if (c.kind == Kind::Flag) return std::string(v != 0 ? "1" : "0");
            return g17(v);
          },
          [c](TrialRecord& r, const std::string& s) {
            double& v = r.study_values[c.name];
            if (c.kind == Kind::Count) {
              long n = 0;
              parse_integer(s, n);
              v = double(n);
            } else if (c.kind == Kind::Flag) {
              v = parse_bool(s) ? 1.0 : 0.0;
            } else {
              v = parse_real<double>(s);
            }
          }};
}

// Every column: the trial and its rollout metrics, then every study's own (study_columns()).
const std::vector<Column>& columns() {
  static const std::vector<Column> cols = [] {
    std::vector<Column> all = generic_columns();
    for (const StudyColumn& c : study_columns()) all.push_back(study_column(c));
    return all;
  }();
  return cols;
}

#undef PS_COL_D
#undef PS_COL_L
#undef PS_COL_B
#undef PS_COL_S

}  // namespace

void write_trials_files(const std::string& dir, const RunInfo& info,
                        const std::vector<TrialRecord>& records) {
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir + "/trials.csv");
    if (!f) throw std::runtime_error("cannot write " + dir + "/trials.csv");
    f << "# phasesync-sim trials " << info.version << '\n';
    f << "# kind=" << info.study << '\n';
    f << "# shard=" << info.shard_index << '/' << info.shard_count << '\n';
    f << "# total_trials=" << info.total_trials << '\n';
    f << "# threads=" << info.threads << '\n';
    f << "# wall_time_s=" << g17(info.wall_time_s) << '\n';
    for (const auto& kv : info.config) f << "# config." << kv.first << '=' << kv.second << '\n';
    const auto& cols = columns();
    for (std::size_t i = 0; i < cols.size(); ++i) f << (i ? "," : "") << cols[i].name;
    f << '\n';
    for (const TrialRecord& r : records) {
      for (std::size_t i = 0; i < cols.size(); ++i) f << (i ? "," : "") << cols[i].get(r);
      f << '\n';
    }
    if (!f) throw std::runtime_error("error writing " + dir + "/trials.csv");
  }
  std::ofstream f(dir + "/curves.csv");
  if (!f) throw std::runtime_error("cannot write " + dir + "/curves.csv");
  f << "# |wrap(observer - human)| in degrees at t = onset + k/60 s, k = 0.. (nan: no estimate)\n";
  f << "index,rule,sham,values...\n";
  char buf[32];
  for (const TrialRecord& r : records) {
    f << r.spec.index << ',' << r.spec.rule << ',' << int(r.spec.sham);
    for (float v : r.phase_error_curve_deg) {
      std::snprintf(buf, sizeof buf, "%.9g", double(v));
      f << ',' << buf;
    }
    f << '\n';
  }
}

namespace {

// curves.csv into the records read from trials.csv: one row per trial, in the trials' order (the
// writer's), every value a number or nan.
void read_curves_file(const std::string& dir, std::vector<TrialRecord>& records) {
  std::string line;
  const std::string cpath = dir + "/curves.csv";
  std::ifstream c(cpath);
  if (!c) throw std::runtime_error("cannot read " + cpath);
  std::size_t row = 0;
  long cline = 0;
  while (std::getline(c, line)) {
    ++cline;
    if (line.empty() || line[0] == '#' || line.rfind("index,", 0) == 0) continue;
    const auto cfail = [&](const std::string& what) {
      throw std::runtime_error(cpath + ":" + std::to_string(cline) + ": " + what);
    };
    const std::vector<std::string> v = split_csv(line);
    if (v.size() < 3) cfail("short row (index, rule, sham, values...)");
    if (row >= records.size()) cfail("more rows than trials.csv has trials");
    TrialRecord& r = records[row++];
    long index = -1;
    if (!parse_number(std::string_view(v[0]), index) || index != r.spec.index ||
        v[1] != r.spec.rule || v[2] != (r.spec.sham ? "1" : "0")) {
      cfail("row for trial '" + v[0].substr(0, 20) + "' where trials.csv has trial " +
            std::to_string(r.spec.index) + " (" + r.spec.rule + ")");
    }
    r.phase_error_curve_deg.clear();
    for (std::size_t i = 3; i < v.size(); ++i) {
      try {
        r.phase_error_curve_deg.push_back(parse_real<float>(v[i]));
      } catch (const std::exception& e) {
        cfail("value " + std::to_string(i - 2) + ": not a number: " + e.what());
      }
    }
  }
  if (row != records.size()) {
    throw std::runtime_error(cpath + ": " + std::to_string(row) + " curve rows for " +
                             std::to_string(records.size()) + " trials (file cut short?)");
  }
}

}  // namespace

void read_trials_files(const std::string& dir, RunInfo& info, std::vector<TrialRecord>& records) {
  const std::string path = dir + "/trials.csv";
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot read " + path);
  std::string line;
  long line_no = 0;
  std::vector<std::string> header;
  info.config.clear();
  records.clear();
  const auto& cols = columns();
  std::vector<int> map;
  while (std::getline(f, line)) {
    ++line_no;
    if (line.empty()) continue;
    auto fail = [&](const std::string& what) {
      throw std::runtime_error(path + ":" + std::to_string(line_no) + ": " + what);
    };
    if (line[0] == '#') {
      const auto eq = line.find('=');
      if (eq == std::string::npos) continue;
      const std::string key = line.substr(2, eq - 2), value = line.substr(eq + 1);
      if (key == "kind") {
        if (value.empty()) fail("empty kind");
        info.study = value;
      } else if (key == "shard") {
        try {
          parse_shard(value, info.shard_index, info.shard_count);
        } catch (const std::exception&) {
          fail("shard: expected K/N with 1 <= K <= N, got '" + value.substr(0, 40) + "'");
        }
      } else if (key == "total_trials") {
        info.total_trials = number_in_range(value, 0L, 100000000L, path + ": total_trials");
      } else if (key == "threads") {
        info.threads = number_in_range(value, 1, 256, path + ": threads");
      } else if (key == "wall_time_s") {
        info.wall_time_s = number_in_range(value, 0.0, 1e9, path + ": wall_time_s");
      } else if (key.rfind("config.", 0) == 0) {
        info.config.emplace_back(key.substr(7), value);
      }
      continue;
    }
    const std::vector<std::string> v = split_csv(line);
    if (header.empty()) {
      header = v;
      for (const Column& c : cols) {
        auto it = std::find(header.begin(), header.end(), c.name);
        if (it == header.end()) fail(std::string("missing column ") + c.name);
        map.push_back(int(it - header.begin()));
      }
      continue;
    }
    if (v.size() != header.size()) fail("expected " + std::to_string(header.size()) + " fields");
    TrialRecord r;
    for (std::size_t i = 0; i < cols.size(); ++i) {
      try {
        cols[i].set(r, v[std::size_t(map[i])]);
      } catch (const std::exception& e) {
        fail(std::string("column ") + cols[i].name + ": not a valid value: " + e.what());
      }
    }
    records.push_back(std::move(r));
  }
  if (header.empty()) throw std::runtime_error(path + ": no header");
  if (info.study.empty() || info.shard_count < 1 || info.total_trials < 0) {
    throw std::runtime_error(path + ": the # kind, # shard or # total_trials line is missing");
  }
  read_curves_file(dir, records);
}

std::vector<TrialRecord> merge_shards(const std::vector<std::string>& dirs, RunInfo& merged) {
  if (dirs.empty()) throw std::runtime_error("merge: no input directories");
  std::vector<TrialRecord> all;
  std::set<long> seen;
  merged.wall_time_s = 0;
  merged.shards_merged = 0;
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    RunInfo info;
    std::vector<TrialRecord> recs;
    read_trials_files(dirs[i], info, recs);
    if (i == 0) {
      merged.study = info.study;
      merged.config = info.config;
      merged.total_trials = info.total_trials;
      merged.threads = info.threads;
    } else if (info.study != merged.study || info.config != merged.config ||
               info.total_trials != merged.total_trials) {
      throw std::runtime_error("merge: " + dirs[i] + " comes from a different run than " + dirs[0] +
                               " (evaluation, options or trial count differ)");
    }
    merged.wall_time_s += info.wall_time_s;
    ++merged.shards_merged;
    for (TrialRecord& r : recs) {
      if (!seen.insert(r.spec.index).second) {
        throw std::runtime_error("merge: trial " + std::to_string(r.spec.index) + " appears twice");
      }
      all.push_back(std::move(r));
    }
  }
  if (long(all.size()) != merged.total_trials) {
    throw std::runtime_error("merge: the shards hold " + std::to_string(all.size()) + " of " +
                             std::to_string(merged.total_trials) + " trials");
  }
  std::sort(all.begin(), all.end(),
            [](const TrialRecord& a, const TrialRecord& b) { return a.spec.index < b.spec.index; });
  merged.shard_index = 1;
  merged.shard_count = 1;
  return all;
}

}  // namespace phasesync_sim
