// Evaluations (docs/protocols.md): trial counts of every protocol, seeds independent of threads and
// sharding, merge of shards equal to the unsharded run, summary.json keys, well-formed SVGs.
#include <unistd.h>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "phasesync_sim/evaluations.hpp"
#include "phasesync_sim/paper_bank.hpp"
#include "phasesync_sim/report.hpp"
#include "phasesync_sim/study.hpp"
#include "phasesync_sim/svg_plot.hpp"

using namespace phasesync_sim;

namespace {

const phasesync::PaperMotionBank<double>& bank() {
  static const auto b = build_paper_bank();
  return *b;
}

std::string temp_dir(const std::string& name) {
  const auto p = std::filesystem::temp_directory_path() /
                 ("phasesync_eval_" + std::to_string(getpid()) + "_" + name);
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

std::string read_file(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

EvaluationOptions tiny(const std::string& out) {
  EvaluationOptions o;
  o.harness = true;
  o.seed = 7;
  o.trials_limit = 4;
  o.duration_s = 1.0;
  o.write_csv = false;
  o.quiet = true;
  o.out_dir = out;
  return o;
}

std::map<std::string, long> count_by_rule(const std::vector<TrialSpec>& t, bool shams) {
  std::map<std::string, long> n;
  for (const TrialSpec& s : t) {
    if (s.sham == shams) ++n[s.rule];
  }
  return n;
}

void require_same(const std::vector<TrialRecord>& a, const std::vector<TrialRecord>& b) {
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    INFO("trial " << a[i].spec.index);
    CHECK(a[i].spec.index == b[i].spec.index);
    CHECK(a[i].spec.seed == b[i].spec.seed);
    CHECK(a[i].metrics.completed == b[i].metrics.completed);
    CHECK(a[i].metrics.phase_mae_deg == b[i].metrics.phase_mae_deg);
    CHECK(a[i].metrics.hip_rmse_to_ref_deg == b[i].metrics.hip_rmse_to_ref_deg);
    CHECK(a[i].metrics.hip_rmse_to_human_deg == b[i].metrics.hip_rmse_to_human_deg);
    CHECK(a[i].metrics.final_lag_cycles == b[i].metrics.final_lag_cycles);
    CHECK(a[i].metrics.ankle_rmse_to_ref_deg == b[i].metrics.ankle_rmse_to_ref_deg);
    REQUIRE(a[i].phase_error_curve_deg.size() == b[i].phase_error_curve_deg.size());
    for (std::size_t k = 0; k < a[i].phase_error_curve_deg.size(); ++k) {
      const float x = a[i].phase_error_curve_deg[k], y = b[i].phase_error_curve_deg[k];
      REQUIRE(((std::isnan(x) && std::isnan(y)) || x == y));
    }
  }
}

bool well_formed_svg(const std::string& path) {
  const std::string s = read_file(path);
  const std::string end = "</svg>\n";
  return s.rfind("<svg", 0) == 0 && s.size() > end.size() &&
         s.compare(s.size() - end.size(), end.size(), end) == 0;
}

}  // namespace

std::vector<TrialSpec> trials_of(const std::string& study, const EvaluationOptions& o) {
  return make_trials(*make_trial_study(study), o);
}

TEST_CASE("protocol trial counts", "[evaluations]") {
  EvaluationOptions o;
  const auto grid = trials_of("grid", o);
  CHECK(grid.size() == 357);
  long figures = 0;
  for (const TrialSpec& t : grid) figures += t.figure;
  CHECK(figures == 3);
  CHECK(grid.back().config.duration_s == 10.0);
  CHECK(grid.back().config.stats_skip_s == 1.0);
  CHECK(grid.back().config.synchronizer.rate.rule == phasesync::RateRule::RobotRelative);
  CHECK(grid.back().config.synchronizer.rate.bound == Approx(0.10));

  const auto cons = trials_of("consistency", o);
  CHECK(cons.size() == 120);
  CHECK(count_by_rule(cons, false) ==
        std::map<std::string, long>{{"FC", 40}, {"HCA", 40}, {"RRC", 40}});
  CHECK(cons.front().config.warmup_s == 2.0);
  CHECK(cons.front().config.duration_s == 20.0);

  const auto reacq = trials_of("reacquisition", o);
  CHECK(reacq.size() == 300);
  CHECK(count_by_rule(reacq, false) ==
        std::map<std::string, long>{{"FC", 80}, {"FC-reset", 80}, {"HCA", 80}});
  CHECK(count_by_rule(reacq, true) ==
        std::map<std::string, long>{{"FC", 20}, {"FC-reset", 20}, {"HCA", 20}});

  CHECK(trials_of("derating", o).size() == 5);
  o.rules = "FC,HCA";
  CHECK(trials_of("derating", o).size() == 10);
  CHECK_THROWS_AS(trials_of("grid", o), std::invalid_argument);  // the grid runs one rule
  CHECK_THROWS_AS(make_trial_study("paper"), std::invalid_argument);
  CHECK_THROWS_AS(make_trial_study("human"), std::invalid_argument);  // not made of trials

  // Sharding partitions the list.
  o.rules.clear();
  long covered = 0;
  for (int k = 1; k <= 3; ++k) {
    o.shard_index = k;
    o.shard_count = 3;
    for (const TrialSpec& t : select_trials(trials_of("reacquisition", o), o)) {
      CHECK(t.index % 3 == k - 1);
      ++covered;
    }
  }
  CHECK(covered == 300);
  o.shard_index = 4;
  CHECK_THROWS_AS(select_trials(trials_of("reacquisition", o), o), std::invalid_argument);
  CHECK_THROWS_AS(parse_rules("XYZ"), std::invalid_argument);
}

TEST_CASE("trial results do not depend on threads or sharding, and merge equals the unsharded run",
          "[evaluations]") {
  const PolicyFactory factory = make_policy_factory("feed-through");
  const std::string dir = temp_dir("shards");
  const auto study = make_trial_study("consistency");
  EvaluationOptions o = tiny(dir + "/whole");
  o.threads = 1;
  const std::vector<TrialSpec> trials = select_trials(make_trials(*study, o), o);
  REQUIRE(trials.size() == 4);
  const std::vector<TrialRecord> one = run_trials(trials, bank().view(), factory, o);
  o.threads = 2;
  const std::vector<TrialRecord> two = run_trials(trials, bank().view(), factory, o);
  require_same(one, two);

  RunInfo info;
  info.study = study->name();
  info.config = describe_options(*study, o);
  info.version = "test";
  info.total_trials = 4;
  write_trials_files(o.out_dir, info, one);

  std::vector<std::string> shard_dirs;
  for (int k = 1; k <= 2; ++k) {
    EvaluationOptions s = o;
    s.shard_index = k;
    s.shard_count = 2;
    s.out_dir = dir + "/shard" + std::to_string(k);
    const std::vector<TrialSpec> part = select_trials(make_trials(*study, s), s);
    REQUIRE(part.size() == 2);
    RunInfo si = info;
    si.shard_index = k;
    si.shard_count = 2;
    write_trials_files(s.out_dir, si, run_trials(part, bank().view(), factory, s));
    shard_dirs.push_back(s.out_dir);
  }
  RunInfo merged;
  const std::vector<TrialRecord> m = merge_shards(shard_dirs, merged);
  RunInfo whole_info;
  std::vector<TrialRecord> whole;
  read_trials_files(o.out_dir, whole_info, whole);
  require_same(whole, m);
  require_same(one, m);
  merged.version = whole_info.version = "test";
  merged.wall_time_s = whole_info.wall_time_s = 0;
  merged.shards_merged = whole_info.shards_merged = 1;
  CHECK(summary_json(*study, merged, m) == summary_json(*study, whole_info, whole));

  // A missing shard and a duplicated shard are errors.
  RunInfo bad;
  CHECK_THROWS_AS(merge_shards({shard_dirs[0]}, bad), std::runtime_error);
  CHECK_THROWS_AS(merge_shards({shard_dirs[0], shard_dirs[0]}, bad), std::runtime_error);
  std::filesystem::remove_all(dir);
}

TEST_CASE("reports: summary.json keys, tables and well-formed SVG figures", "[evaluations]") {
  const PolicyFactory factory = make_policy_factory("feed-through");
  const std::string dir = temp_dir("reports");

  // Timing study: consistency on four trials.
  const auto consistency = make_trial_study("consistency");
  EvaluationOptions o = tiny(dir + "/consistency");
  std::vector<TrialRecord> cons =
      run_trials(select_trials(make_trials(*consistency, o), o), bank().view(), factory, o);
  RunInfo info;
  info.study = consistency->name();
  info.config = describe_options(*consistency, o);
  info.version = "test";
  info.total_trials = long(cons.size());
  write_reports(*consistency, o.out_dir, info, cons, bank().view(), {o.out_dir});
  const std::string json = read_file(o.out_dir + "/summary.json");
  for (const char* key : {"\"rules\"",
                          "\"FC\"",
                          "\"RRC\"",
                          "\"HCA\"",
                          "\"trials\"",
                          "\"completed\"",
                          "\"falls\"",
                          "\"phase_mae_deg\"",
                          "\"steady_phase_mae_deg\"",
                          "\"hip_rmse_to_human_deg\"",
                          "\"hip_rmse_to_ref_deg\"",
                          "\"ref0to2s_hip_rmse_deg\"",
                          "\"final_lag_cycles\"",
                          "\"onset_jumps\"",
                          "\"backward_jumps\"",
                          "\"configuration\"",
                          "\"policy\"",
                          "\"harness\"",
                          "\"seed\"",
                          "\"version\"",
                          "\"wall_time_s\""}) {
    INFO(key);
    CHECK(json.find(key) != std::string::npos);
  }
  CHECK(read_file(o.out_dir + "/table.md").find("| Human-clock phase MAE") != std::string::npos);
  CHECK(well_formed_svg(o.out_dir + "/fig9_phase_error.svg"));

  // Grid: the three figure trials (short), for Figs. 6-8.
  const auto grid_study = make_trial_study("grid");
  EvaluationOptions g = tiny(dir + "/grid");
  g.trials_limit = -1;
  g.duration_s = 2.0;
  std::vector<TrialSpec> figure_trials;
  for (const TrialSpec& t : make_trials(*grid_study, g)) {
    if (t.figure) figure_trials.push_back(t);
  }
  REQUIRE(figure_trials.size() == 3);
  const std::vector<TrialRecord> grid = run_trials(figure_trials, bank().view(), factory, g);
  RunInfo gi = info;
  gi.study = grid_study->name();
  gi.config = describe_options(*grid_study, g);
  gi.total_trials = 3;
  write_reports(*grid_study, g.out_dir, gi, grid, bank().view(), {g.out_dir});
  const std::string gjson = read_file(g.out_dir + "/summary.json");
  for (const char* key : {"\"grid\"", "\"conditions\"", "\"totals\"", "\"by_cadence\""}) {
    INFO(key);
    CHECK(gjson.find(key) != std::string::npos);
  }
  for (const char* fig : {"fig6_grid_heatmap.svg", "fig7_joint_traces.svg", "fig8_filmstrip.svg"}) {
    INFO(fig);
    CHECK(well_formed_svg(g.out_dir + "/" + fig));
  }
  write_fig9(dir + "/fig9_both.svg", {{"consistency", &cons}, {"again", &cons}});
  CHECK(well_formed_svg(dir + "/fig9_both.svg"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("derating analysis: recovery time from the trailing 1-s hip RMSE", "[evaluations]") {
  RolloutConfig c;
  c.warmup_s = 2.0;
  c.duration_s = 8.0;
  c.derating.enabled = true;
  c.derating.start_s = 5.0;
  c.derating.end_s = 6.0;
  std::vector<RolloutSample> samples;
  const int hip = phasesync::joint_index(phasesync::JointGroup::Hip, phasesync::Side::Left);
  for (long k = 0; k < long(10.0 / kControlDt); ++k) {
    RolloutSample s;
    s.time_s = double(k) * kControlDt;
    // 2 deg error on the left hip, 20 deg during the drop and until t = 7 s.
    const double err_deg = (s.time_s >= 5.0 && s.time_s < 7.0) ? 20.0 : 2.0;
    s.q_robot[hip] = err_deg * kPi / 180.0;
    samples.push_back(s);
  }
  const DeratingResult d = analyse_derating(samples, c, true);
  CHECK(d.walking_continues);
  CHECK(d.pre_level_deg == Approx(2.0 / std::sqrt(2.0)));  // one of two sides in error
  CHECK(d.threshold_deg == Approx(d.pre_level_deg + 1.0));
  // The 1-s window ending at t must lie after 7 s (up to the threshold's slack of 1 deg).
  CHECK(d.recovery_time_s == Approx(2.0).margin(0.05));
  CHECK(d.during.hip_rmse_to_ref_deg == Approx(20.0 / std::sqrt(2.0)));
}

TEST_CASE("svg helpers", "[evaluations]") {
  const auto ticks = svg::nice_ticks(0.0, 1.0, 5);
  REQUIRE(ticks.size() >= 5);
  CHECK(ticks.front() == 0.0);
  CHECK(svg::escape("a<b&\"c\"") == "a&lt;b&amp;&quot;c&quot;");
  svg::Document doc(100, 50);
  doc.text(1, 2, "x < y");
  const std::string s = doc.str();
  CHECK(s.rfind("<svg", 0) == 0);
  CHECK(s.find("x &lt; y") != std::string::npos);
}
