// The paper's 17-variant motion bank for the simulator, built once from the shipped source gait.
#pragma once

#include <memory>
#include <string>

#include "phasesync/motion_family.hpp"

namespace phasesync_sim {

// Directory of the shipped data: PHASESYNC_DATA_DIR at run time, else data/ of the source tree,
// else (an installed program whose source tree is gone) share/phasesync/data.
std::string default_data_dir();

// share/phasesync of an installed program (bin/../share/phasesync, from /proc/self/exe), or ""
// in a build that is not installed.
std::string installed_share_dir();
// `source_path` when it exists (a build next to its source tree), else installed_share_dir() +
// "/" + share_sub when that exists (an installed program whose source tree is gone), else
// `source_path`.
std::string source_or_installed(const std::string& source_path, const std::string& share_sub);

// Loads the Fukuchi source cycle and builds the 17-variant bank; throws std::runtime_error with
// the loader's message (file, line, field) on failure.
std::unique_ptr<phasesync::PaperMotionBank<double>> build_paper_bank(
    const std::string& gait_csv_path = default_data_dir() + "/nominal_gait_fukuchi2018.csv");

}  // namespace phasesync_sim
