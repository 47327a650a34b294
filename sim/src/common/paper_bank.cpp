#include "phasesync_sim/common/paper_bank.hpp"

#include "phasesync/motion_family_io.hpp"

#include <cstdlib>
#include <stdexcept>

namespace phasesync_sim {

std::string default_data_dir() {
  if (const char* env = std::getenv("PHASESYNC_DATA_DIR")) return env;
  // sim/src/common/paper_bank.cpp -> <repo>/data
  std::string here = __FILE__;
  const std::size_t cut = here.rfind("/sim/src/");
  return cut == std::string::npos ? std::string("data") : here.substr(0, cut) + "/data";
}

std::unique_ptr<phasesync::PaperMotionBank<double>> build_paper_bank(
    const std::string& gait_csv_path) {
  auto bank = std::make_unique<phasesync::PaperMotionBank<double>>();
  std::string error;
  if (!phasesync::load_paper_motion_bank(gait_csv_path, *bank, &error)) {
    throw std::runtime_error(error);
  }
  return bank;
}

}  // namespace phasesync_sim
