// The registry of studies (study.hpp). A built-in study is its file in this folder, which defines
// make_<name>_study(), and one line in PHASESYNC_SIM_STUDIES below; the order here is the order of
// `phasesync-sim --help` and of `paper`.
#include <algorithm>
#include <stdexcept>

#include "phasesync_sim/studies/derating.hpp"
#include "phasesync_sim/studies/faults.hpp"
#include "phasesync_sim/studies/study.hpp"

namespace phasesync_sim {

//        name           help                                                             in paper
#define PHASESYNC_SIM_STUDIES(X)                                                            \
  X(grid, "amplitude-frequency grid: 357 trials (Table III, Figs. 6-8)", true)              \
  X(consistency, "human-clock consistency: FC/RRC/HCA x 40 (Table IV, Fig. 9)", true)       \
  X(reacquisition,                                                                          \
    "phase reacquisition: FC cont./FC reset/HCA x (80 + 20 shams) (Table V, Fig. 9)", true) \
  X(derating, "temporary actuator derating mid-walk", false)                                \
  X(faults, "faults while walking: fault models x rules x onsets", false)                   \
  X(rollout, "one configurable rollout with its CSV time series", false)                    \
  X(human,                                                                                  \
    "the human-side chain alone: kinematic human -> two IMUs -> reconstruction -> phase "   \
    "estimator (and a time-based baseline) against the true clock (docs/human-phase.md)",   \
    false)

#define PHASESYNC_SIM_DECLARE(name, help, in_paper) std::unique_ptr<Study> make_##name##_study();
PHASESYNC_SIM_STUDIES(PHASESYNC_SIM_DECLARE)
#undef PHASESYNC_SIM_DECLARE

namespace {

std::vector<StudyEntry>& registry() {
#define PHASESYNC_SIM_ENTRY(name, help, in_paper) {#name, help, in_paper, make_##name##_study},
  static std::vector<StudyEntry> studies = {PHASESYNC_SIM_STUDIES(PHASESYNC_SIM_ENTRY)};
#undef PHASESYNC_SIM_ENTRY
  return studies;
}

}  // namespace

const std::vector<StudyColumn>& study_columns() {
  // The derating and faults studies analyse their trials; another study with per-trial figures of
  // its own appends its columns here, so every trials.csv keeps one layout.
  static const std::vector<StudyColumn> columns = [] {
    std::vector<StudyColumn> c = derating_columns();
    for (StudyColumn& f : fault_columns()) c.push_back(f);
    return c;
  }();
  return columns;
}

const std::vector<StudyEntry>& study_registry() {
  return registry();
}

void register_study(StudyEntry entry) {
  if (entry.name.empty() || !entry.make) throw std::invalid_argument("study without name or maker");
  if (find_study(entry.name) || entry.name == "paper" || entry.name == "merge") {
    throw std::invalid_argument("study name '" + entry.name + "' is taken");
  }
  registry().push_back(std::move(entry));
}

const StudyEntry* find_study(const std::string& name) {
  const auto& r = registry();
  const auto it =
      std::find_if(r.begin(), r.end(), [&](const StudyEntry& e) { return e.name == name; });
  return it == r.end() ? nullptr : &*it;
}

}  // namespace phasesync_sim
