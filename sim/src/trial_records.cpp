#include "phasesync_sim/trial_records.hpp"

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

namespace phasesync_sim {

namespace {

template <typename T>
void parse_integer(const std::string& s, T& out) {
  if constexpr (std::is_unsigned_v<T>) {
    out = T(std::stoull(s));
  } else {
    out = T(std::stoll(s));
  }
}

// --- trials.csv columns: one table drives both writing and reading -------------------------------
struct Column {
  const char* name;
  std::function<std::string(const TrialRecord&)> get;
  std::function<void(TrialRecord&, const std::string&)> set;
};

#define PS_COL_D(name, member)                                                \
  Column {                                                                    \
    name, [](const TrialRecord& r) { return g17(r.member); },                 \
        [](TrialRecord& r, const std::string& s) { r.member = std::stod(s); } \
  }
#define PS_COL_L(name, member)                                                   \
  Column {                                                                       \
    name, [](const TrialRecord& r) { return std::to_string(r.member); },         \
        [](TrialRecord& r, const std::string& s) { parse_integer(s, r.member); } \
  }
#define PS_COL_B(name, member)                                                    \
  Column {                                                                        \
    name, [](const TrialRecord& r) { return std::string(r.member ? "1" : "0"); }, \
        [](TrialRecord& r, const std::string& s) { r.member = s == "1"; }         \
  }
#define PS_COL_S(name, member)                                     \
  Column {                                                         \
    name, [](const TrialRecord& r) { return r.member; },           \
        [](TrialRecord& r, const std::string& s) { r.member = s; } \
  }
#define PS_COL_WINDOW(prefix, w)                                               \
  PS_COL_L(prefix "_samples", derating.w.samples),                             \
      PS_COL_D(prefix "_phase_mae_deg", derating.w.phase_mae_deg),             \
      PS_COL_D(prefix "_hip_rmse_to_ref_deg", derating.w.hip_rmse_to_ref_deg), \
      PS_COL_D(prefix "_hip_rmse_to_human_deg", derating.w.hip_rmse_to_human_deg)

const std::vector<Column>& columns() {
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
      PS_COL_WINDOW("derating_before", before),
      PS_COL_WINDOW("derating_during", during),
      PS_COL_WINDOW("derating_after", after),
      PS_COL_D("derating_pre_level_deg", derating.pre_level_deg),
      PS_COL_D("derating_threshold_deg", derating.threshold_deg),
      PS_COL_D("derating_recovery_time_s", derating.recovery_time_s),
      PS_COL_B("derating_walking_continues", derating.walking_continues),
  };
  return cols;
}

#undef PS_COL_D
#undef PS_COL_L
#undef PS_COL_B
#undef PS_COL_S
#undef PS_COL_WINDOW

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
        if (std::sscanf(value.c_str(), "%d/%d", &info.shard_index, &info.shard_count) != 2) {
          fail("bad shard " + value);
        }
      } else if (key == "total_trials") {
        info.total_trials = std::stol(value);
      } else if (key == "threads") {
        info.threads = std::stoi(value);
      } else if (key == "wall_time_s") {
        info.wall_time_s = std::stod(value);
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
    try {
      for (std::size_t i = 0; i < cols.size(); ++i) cols[i].set(r, v[std::size_t(map[i])]);
    } catch (const std::exception& e) {
      fail(std::string("bad value: ") + e.what());
    }
    records.push_back(std::move(r));
  }
  if (header.empty()) throw std::runtime_error(path + ": no header");
  // Curves.
  const std::string cpath = dir + "/curves.csv";
  std::ifstream c(cpath);
  if (!c) throw std::runtime_error("cannot read " + cpath);
  std::map<long, std::vector<float>> curves;
  while (std::getline(c, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("index,", 0) == 0) continue;
    const std::vector<std::string> v = split_csv(line);
    if (v.size() < 3) throw std::runtime_error(cpath + ": short row");
    std::vector<float>& curve = curves[std::stol(v[0])];
    for (std::size_t i = 3; i < v.size(); ++i) curve.push_back(std::stof(v[i]));
  }
  for (TrialRecord& r : records) {
    auto it = curves.find(r.spec.index);
    if (it != curves.end()) r.phase_error_curve_deg = it->second;
  }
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
