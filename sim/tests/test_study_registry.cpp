// The study registry (study.hpp): a new study is one file and one registry line. This file is that
// file for a trivial study, a single short nominal walk in the harness, and the test runs it
// through the phasesync-sim command line and reads back the summary it wrote.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "phasesync_sim/cli/cli.hpp"
#include "phasesync_sim/report/json_output.hpp"
#include "phasesync_sim/studies/study.hpp"

using namespace phasesync_sim;

namespace {

class OneWalkStudy final : public TrialStudy {
 public:
  OneWalkStudy() : TrialStudy("one-walk") {}
  std::string default_rules() const override { return "HCA"; }

  void make_trials(TrialList& trials) const override {
    TrialSpec t = trials.start(trials.single_rule(name()));
    t.name = "one_walk";
    t.config.warmup_s = 0.5;
    t.config.duration_s = trials.options().duration_s.value_or(1.0);
    t.config.steady_window_s = t.config.duration_s;
    t.config.acquisition_window_s = 0.0;
    t.config.cadence = {1.0, 1.0, t.config.warmup_s};
    trials.add(t);
  }

  void add_summary(Json& summary, const RunInfo&,
                   const std::vector<TrialRecord>& records) const override {
    summary["one_walk"] = {{"completed", records.at(0).metrics.completed},
                           {"steps", records.at(0).metrics.steps}};
  }

  std::string table(const RunInfo&, const std::vector<TrialRecord>& records) const override {
    return "# One walk\n\nCompleted: " +
           std::string(records.at(0).metrics.completed ? "yes" : "no") + "\n";
  }
};

// The one registry line.
const bool kRegistered = (register_study({"one-walk", "a single short nominal walk", false,
                                          [] { return std::make_unique<OneWalkStudy>(); }}),
                          true);

std::string read_text(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

}  // namespace

TEST_CASE("a study added in one file and one registry line runs and writes a summary",
          "[study_registry]") {
  REQUIRE(kRegistered);
  REQUIRE(find_study("one-walk") != nullptr);
  CHECK(study_registry().back().name == "one-walk");
  const std::string dir =
      (std::filesystem::temp_directory_path() / ("phasesync_one_walk_" + std::to_string(getpid())))
          .string();
  std::filesystem::remove_all(dir);
  const char* argv[] = {"phasesync-sim", "one-walk", "--harness", "--quiet", "--out", dir.c_str()};
  REQUIRE(run_command_line(6, argv, "phasesync-sim test") == 0);

  const Json s = read_json_file(dir + "/summary.json");
  CHECK(s.at("schema") == "phasesync-sim-summary/1");
  CHECK(s.at("evaluation") == "one-walk");
  CHECK(s.at("version") == "phasesync-sim test");
  CHECK(s.at("trials_total") == 1);
  CHECK(s.at("rules").at("HCA").at("trials") == 1);
  CHECK(s.at("configuration").at("policy") == "feed-through");
  // The study's own section, with what the rollout measured.
  CHECK(s.at("one_walk").at("completed") == true);
  CHECK(s.at("one_walk").at("steps").get<long>() == std::lround(1.5 / kControlDt));
  CHECK(read_text(dir + "/table.md").rfind("# One walk\n\nCompleted: yes\n", 0) == 0);
  CHECK(std::filesystem::exists(dir + "/trials.csv"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("the registry holds the built-in studies and refuses a taken name", "[study_registry]") {
  for (const char* name :
       {"grid", "consistency", "reacquisition", "derating", "rollout", "human"}) {
    INFO(name);
    CHECK(find_study(name) != nullptr);
  }
  CHECK(find_study("nope") == nullptr);
  auto make = [] { return std::make_unique<OneWalkStudy>(); };
  CHECK_THROWS_AS(register_study({"grid", "again", false, make}), std::invalid_argument);
  CHECK_THROWS_AS(register_study({"merge", "a command", false, make}), std::invalid_argument);
  // Unknown options of a study are a usage error, not a run.
  const char* argv[] = {"phasesync-sim", "one-walk", "--no-such-option"};
  CHECK(run_command_line(3, argv, "test") != 0);
}
