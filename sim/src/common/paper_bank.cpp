#include "phasesync_sim/common/paper_bank.hpp"

#include "phasesync/motion_family_io.hpp"

#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <system_error>

namespace phasesync_sim {

std::string installed_share_dir() {
#ifdef PHASESYNC_SIM_SHARE_FROM_BIN
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) return (exe.parent_path() / PHASESYNC_SIM_SHARE_FROM_BIN).lexically_normal().string();
#endif
  return "";
}

std::string source_or_installed(const std::string& source_path, const std::string& share_sub) {
  std::error_code ec;
  if (std::filesystem::exists(source_path, ec)) return source_path;
  const std::string share = installed_share_dir();
  if (!share.empty() && std::filesystem::exists(share + "/" + share_sub, ec)) {
    return share + "/" + share_sub;
  }
  return source_path;  // the loader's message then names the path that is missing
}

std::string default_data_dir() {
  if (const char* env = std::getenv("PHASESYNC_DATA_DIR")) return env;
    // sim/src/common/paper_bank.cpp -> <repo>/data
#ifdef PHASESYNC_SOURCE_DIR
  const std::string here = PHASESYNC_SOURCE_DIR "/sim/src/common/paper_bank.cpp";
#else
  const std::string here = __FILE__;
#endif
  const std::size_t cut = here.rfind("/sim/src/");
  return source_or_installed(
      cut == std::string::npos ? std::string("data") : here.substr(0, cut) + "/data", "data");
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
