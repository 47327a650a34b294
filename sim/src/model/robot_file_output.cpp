// Writing an exported robot file whole or not at all (robot_file_output.hpp).
#include "phasesync_sim/model/robot_file_output.hpp"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "phasesync_sim/model/robot_files.hpp"

namespace phasesync_sim {

namespace fs = std::filesystem;

bool is_exported_robot_file(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return false;
  std::ifstream in(path);
  std::string declaration, mark;
  if (!std::getline(in, declaration) || !std::getline(in, mark)) return false;
  return mark.rfind(kRobotFileMark, 0) == 0;
}

void require_replaceable_robot_file(const std::string& path, bool overwrite) {
  std::error_code ec;
  const fs::file_status status = fs::symlink_status(path, ec);
  if (!fs::exists(status)) return;
  if (!is_exported_robot_file(path) || fs::is_symlink(status))
    throw std::runtime_error(path +
                             ": exists and is not a file phasesync-model-export wrote; it is "
                             "never replaced, even with --overwrite (move it away first)");
  if (!overwrite)
    throw std::runtime_error(path + ": holds an earlier export; pass --overwrite to replace it");
}

void write_robot_file(const std::string& path, const std::string& text, bool overwrite) {
  require_replaceable_robot_file(path, overwrite);
  const fs::path target(path);
  std::error_code ec;
  if (target.has_parent_path()) {
    fs::create_directories(target.parent_path(), ec);
    if (ec) throw std::runtime_error(path + ": cannot create its folder: " + ec.message());
  }
  const std::string temporary = path + ".tmp-" + std::to_string(::getpid());
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out << text;
    out.close();
    if (!out) {
      fs::remove(temporary, ec);
      throw std::runtime_error(path + ": cannot write " + temporary);
    }
  }
  fs::rename(temporary, target, ec);
  if (ec) {
    const std::string reason = ec.message();
    fs::remove(temporary, ec);
    throw std::runtime_error(path + ": cannot rename " + temporary + " onto it: " + reason);
  }
}

}  // namespace phasesync_sim
