#include "phasesync_sim/paper_bank.hpp"

#include <cstdlib>
#include <stdexcept>

namespace phasesync_sim {

std::string default_data_dir() {
  if (const char* env = std::getenv("PHASESYNC_DATA_DIR")) return env;
  // sim/src/paper_bank.cpp -> <repo>/data
  std::string here = __FILE__;
  const std::size_t cut = here.rfind("/sim/src/");
  return cut == std::string::npos ? std::string("data") : here.substr(0, cut) + "/data";
}

std::unique_ptr<phasesync::PaperMotionBank<double>> build_paper_bank(
    const std::string& gait_csv_path) {
  phasesync::SourceGait<double> source;
  std::string error;
  if (!phasesync::load_nominal_gait_csv(gait_csv_path, source, &error)) {
    throw std::runtime_error(error);
  }
  auto bank = std::make_unique<phasesync::PaperMotionBank<double>>();
  const phasesync::Validation v =
      phasesync::build_paper_motion_bank(phasesync::ExoskeletonModel<double>{}, source, *bank);
  if (!v) throw std::runtime_error(gait_csv_path + ": motion family: " + v.message);
  return bank;
}

}  // namespace phasesync_sim
