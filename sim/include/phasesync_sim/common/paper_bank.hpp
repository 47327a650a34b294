// The paper's 17-variant motion bank for the simulator, built once from the shipped source gait.
#pragma once

#include <memory>
#include <string>

#include "phasesync/motion_family.hpp"

namespace phasesync_sim {

// Directory of the shipped data (data/ of the source tree, or PHASESYNC_DATA_DIR at run time).
std::string default_data_dir();

// Loads the Fukuchi source cycle and builds the 17-variant bank; throws std::runtime_error with
// the loader's message (file, line, field) on failure.
std::unique_ptr<phasesync::PaperMotionBank<double>> build_paper_bank(
    const std::string& gait_csv_path = default_data_dir() + "/nominal_gait_fukuchi2018.csv");

}  // namespace phasesync_sim
