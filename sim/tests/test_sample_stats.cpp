// Figures over zero samples (sample_stats.hpp; docs/decisions.md, "Figures over zero samples"):
// with hand-built inputs, no sample gives NaN, "—" with a reason in the tables and null in JSON;
// one sample gives exactly its value. And what --overwrite may replace (output_directory.hpp):
// a user's folder is refused and left as it was, an earlier run is replaced.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "phasesync_sim/output_directory.hpp"
#include "phasesync_sim/real_eval.hpp"
#include "phasesync_sim/report.hpp"
#include "phasesync_sim/rollout.hpp"
#include "phasesync_sim/sample_stats.hpp"
#include "phasesync_sim/study.hpp"
#include "phasesync_sim/tables.hpp"

using namespace phasesync_sim;
namespace fs = std::filesystem;

namespace {

RolloutSample sample_at(double t, double robot_phase, double human_phase, double hip_error_rad) {
  RolloutSample s;
  s.time_s = t;
  s.human_phase = human_phase;
  s.robot_phase_observer = robot_phase;
  s.q_ref.setZero();
  s.q_human.setZero();
  s.q_robot.setConstant(hip_error_rad);
  return s;
}

// A trial as the trials file holds it: only the fields the summary and the tables read.
TrialRecord trial(const std::string& rule, bool completed, double phase_mae_deg) {
  TrialRecord r;
  r.spec.rule = rule;
  r.spec.name = "rollout_" + rule;
  r.metrics.completed = completed;
  r.metrics.fell = !completed;
  r.metrics.phase_mae_deg = phase_mae_deg;
  r.metrics.evaluated_steps = std::isfinite(phase_mae_deg) ? 1 : 0;
  return r;
}

std::string read_text(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

}  // namespace

TEST_CASE("sample statistics: none is NaN, one is its value", "[sample_stats]") {
  CHECK(std::isnan(mean_over(0.0, 0)));
  CHECK(std::isnan(rms_over(0.0, 0)));
  CHECK(std::isnan(share_of(0.0, 0)));
  CHECK(mean_over(2.5, 1) == 2.5);
  CHECK(rms_over(9.0, 1) == 3.0);
  CHECK(share_of(1.0, 1) == 1.0);
  phasesync::CircularErrorStats<double> none, one;
  CHECK(std::isnan(mae_deg(none)));
  CHECK(std::isnan(rmse_cycles(none)));
  CHECK(none.mae_deg() == 0.0);  // the real-time counter keeps its 0
  one.add(0.125, 0.0);
  CHECK(mae_deg(one) == Approx(45.0).epsilon(1e-12));
  CHECK(rmse_cycles(one) == Approx(0.125).epsilon(1e-12));
  // The outputs' spelling of NaN.
  CHECK(fixed(kNoSamples, 2) == "—");
  CHECK(json_number(kNoSamples).is_null());
}

TEST_CASE("window metrics: an empty window is NaN, one sample is exact", "[sample_stats]") {
  const std::vector<RolloutSample> samples = {sample_at(1.0, 0.25, 0.0, 0.01)};
  const WindowMetrics empty = window_metrics(samples, 2.0, 3.0);
  CHECK(empty.samples == 0);
  CHECK(std::isnan(empty.phase_mae_deg));
  CHECK(std::isnan(empty.hip_rmse_to_ref_deg));
  CHECK(std::isnan(empty.hip_rmse_to_human_deg));
  const WindowMetrics w = window_metrics(samples, 0.0, 2.0);
  CHECK(w.samples == 1);
  CHECK(w.phase_mae_deg == Approx(90.0).epsilon(1e-12));
  CHECK(w.hip_rmse_to_ref_deg == Approx(0.01 * 180.0 / M_PI).epsilon(1e-12));
  // No observer estimate in the window: the phase MAE is not measured, the hip RMSE is.
  const WindowMetrics no_phase =
      window_metrics({sample_at(1.0, std::nan(""), 0.0, 0.01)}, 0.0, 2.0);
  CHECK(std::isnan(no_phase.phase_mae_deg));
  CHECK(no_phase.hip_rmse_to_ref_deg == Approx(w.hip_rmse_to_ref_deg));
}

TEST_CASE("a rule without a completed trial has null means and a dash with the reason",
          "[sample_stats]") {
  const std::vector<TrialRecord> records = {trial("HCA", false, kNoSamples),
                                            trial("FC", true, 1.25)};
  const std::vector<RuleSummary> rules = rule_summaries(records, false);
  REQUIRE(rules.size() == 2);
  const Json hca = rule_json(rules[0]), fc = rule_json(rules[1]);
  CHECK(hca["completed"] == 0);
  CHECK(hca["phase_mae_deg"].is_null());
  CHECK(hca["hip_rmse_to_ref_deg"].is_null());
  CHECK(fc["phase_mae_deg"] == 1.25);  // one trial: its value exactly
  std::ostringstream md;
  rule_table_head(md, rules, false, nullptr);
  rule_table_row(md, "Phase MAE (°)", rules, fixed_cell(&RuleSummary::phase_mae_deg, 2), nullptr);
  CHECK_THAT(md.str(), Catch::Contains("| HCA (no completed trial: no means) | FC |"));
  CHECK_THAT(md.str(), Catch::Contains("| Phase MAE (°) | — | 1.25 |"));
}

TEST_CASE("a rollout that falls before its evaluation window prints dashes and why",
          "[sample_stats]") {
  TrialRecord r = trial("HCA", false, kNoSamples);
  r.metrics.fall_reason = "torso_height";
  r.metrics.fall_time_s = 0.65;
  for (double RolloutMetrics::*f :
       {&RolloutMetrics::steady_phase_mae_deg, &RolloutMetrics::hip_rmse_to_human_deg,
        &RolloutMetrics::hip_rmse_to_ref_deg, &RolloutMetrics::ref0to2s_hip_rmse_deg,
        &RolloutMetrics::knee_rmse_to_ref_deg, &RolloutMetrics::ankle_rmse_to_ref_deg}) {
    r.metrics.*f = kNoSamples;
  }
  RunInfo info;
  info.study = "rollout";
  const std::string table = make_trial_study("rollout")->table(info, {r});
  CHECK_THAT(table, Catch::Contains("| Phase MAE (°) | — |"));
  CHECK_THAT(table, Catch::Contains("| Hip RMSE to ref (°) | — |"));
  CHECK_THAT(table, !Catch::Contains("| 0.00 |"));
  CHECK_THAT(table, Catch::Contains("no step of the evaluation window was simulated (the rollout "
                                    "fell at 0.65 s, before it began)"));
}

namespace {

// A hip swinging at 1 Hz, sampled at 20 Hz for duration_s, with or without a truth phase.
GaitSignal walk(double duration_s, bool truth) {
  GaitSignal s;
  s.path = truth ? "with_truth.csv" : "no_truth.csv";
  s.angle_name = kGaitSignalHip;
  s.has_truth = truth;
  for (double t = 0; t < duration_s; t += 0.05) {
    s.time_s.push_back(t);
    s.angle_rad.push_back(0.35 * std::cos(2 * M_PI * t));
    if (truth) s.truth_phase_cycles.push_back(phasesync::wrap_unit_cycles(t));
  }
  return s;
}

}  // namespace

TEST_CASE("real-data evaluation: without truth the valid share is the one measured, and why",
          "[sample_stats][real_eval]") {
  RealEvalConfig cfg;
  cfg.skip_s = 5.0;
  const GaitSignal s = walk(30.0, false);
  const RealEvalResult r = evaluate_real({s}, cfg);
  const PhaseMetrics& m = r.recordings[0].metrics[0];
  const PhaseTrace& tr = r.recordings[0].traces[0];
  std::size_t considered = 0, valid = 0;
  for (std::size_t k = 0; k < s.size(); ++k) {
    if (s.time_s[k] < cfg.skip_s) continue;
    ++considered;
    valid += tr.valid[k] ? 1 : 0;
  }
  REQUIRE(valid > 0);
  CHECK_FALSE(m.available);
  CHECK(m.considered == considered);
  CHECK(m.valid_share == double(valid) / double(considered));
  const std::string table = real_eval_table(r);
  CHECK_THAT(table, Catch::Contains("no truth phase"));
  char share[16];
  std::snprintf(share, sizeof share, "| %.1f |", 100.0 * m.valid_share);
  CHECK_THAT(table, Catch::Contains(share));
}

TEST_CASE("real-data evaluation: a recording shorter than --skip-s has null figures",
          "[sample_stats][real_eval]") {
  RealEvalConfig cfg;
  cfg.skip_s = 15.0;
  const std::vector<GaitSignal> signals = {walk(10.0, true)};
  const RealEvalResult r = evaluate_real(signals, cfg);
  const PhaseMetrics& m = r.recordings[0].metrics[0];
  CHECK_FALSE(m.available);
  CHECK(m.considered == 0);
  CHECK(std::isnan(m.valid_share));
  CHECK(m.valid_share_all >= 0.0);
  CHECK_THAT(m.missing, Catch::Contains("ends before --skip-s (15 s)"));
  const std::string table = real_eval_table(r);
  CHECK_THAT(table, Catch::Contains("| — | — | — | — | — | — |"));
  CHECK_THAT(table, Catch::Contains("ends before --skip-s"));
  const fs::path dir = fs::temp_directory_path() / "phasesync_test_sample_stats_real";
  fs::remove_all(dir);
  write_real_eval(r, signals, dir.string(), false);
  const nlohmann::json j = nlohmann::json::parse(read_text(dir / "summary.json"));
  const nlohmann::json& rec = j["recordings"]["with_truth"]["recorded"];
  CHECK(rec["valid_share"].is_null());
  CHECK(rec["phase_rmse_pct"].is_null());
  CHECK(rec["phase_mae_pct"].is_null());
  CHECK(rec["scored_samples"] == 0);
  CHECK_THAT(rec["missing"].get<std::string>(), Catch::Contains("--skip-s"));
  fs::remove_all(dir);
}

TEST_CASE("StagedOutput: --overwrite replaces an earlier run, never a folder without the mark",
          "[sample_stats][output_directory]") {
  const fs::path dir = fs::temp_directory_path() / "phasesync_test_out_folder";
  const std::string out = dir.string();
  fs::remove_all(dir);
  fs::remove_all(out + ".incomplete");
  fs::create_directories(dir / "sub");
  std::ofstream(dir / "notes.txt") << "mine\n";
  for (bool overwrite : {false, true}) {
    CHECK_THROWS_WITH(StagedOutput(out, overwrite),
                      Catch::Contains("not a phasesync run") &&
                          Catch::Contains("holds notes.txt, sub/ (2 entries)"));
  }
  CHECK(read_text(dir / "notes.txt") == "mine\n");
  CHECK(fs::is_directory(dir / "sub"));
  CHECK_FALSE(fs::exists(out + ".incomplete"));
  // A foreign folder under the staging name is refused too, and kept.
  fs::rename(dir, out + ".incomplete");
  CHECK_THROWS_WITH(StagedOutput(out, true), Catch::Contains("not a phasesync run or staging"));
  CHECK(read_text(fs::path(out + ".incomplete") / "notes.txt") == "mine\n");
  fs::remove_all(out + ".incomplete");
  // A run's own staging folder (its mark) and an earlier run (COMPLETE) give way.
  {
    StagedOutput first(out, false);
    std::ofstream(fs::path(first.path()) / "a.txt") << "first\n";
    first.commit("test: first");
  }
  CHECK_NOTHROW(require_complete_output(out));
  CHECK_FALSE(fs::exists(dir / ".phasesync-staging"));
  CHECK_THROWS_WITH(StagedOutput(out, false), Catch::Contains("holds an earlier run"));
  {
    StagedOutput second(out, true);
    std::ofstream(fs::path(second.path()) / "b.txt") << "second\n";
    second.commit("test: second");
  }
  CHECK_FALSE(fs::exists(dir / "a.txt"));
  CHECK(read_text(dir / "b.txt") == "second\n");
  fs::remove_all(dir);
}
