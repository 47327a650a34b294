#include "phasesync_sim/report/output_directory.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <vector>

namespace phasesync_sim {

namespace fs = std::filesystem;

namespace {

bool is_empty_directory(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec) && fs::is_empty(p, ec) && !ec;
}

}  // namespace

StagedOutput::StagedOutput(std::string out, bool overwrite)
    : out_(std::move(out)), overwrite_(overwrite) {
  if (out_.empty()) throw std::runtime_error("--out: empty path");
  while (out_.size() > 1 && out_.back() == '/') out_.pop_back();
  staging_ = out_ + ".incomplete";
  std::error_code ec;
  if (fs::exists(out_, ec) && !is_empty_directory(out_) && !overwrite_) {
    throw std::runtime_error("--out " + out_ +
                             ": holds an earlier run (give --overwrite to replace it, or "
                             "another --out)");
  }
  fs::remove_all(staging_, ec);  // left by an interrupted run: incomplete by definition
  if (ec) throw std::runtime_error("cannot remove " + staging_ + ": " + ec.message());
  fs::create_directories(staging_, ec);
  if (ec) throw std::runtime_error("cannot create " + staging_ + ": " + ec.message());
}

StagedOutput::~StagedOutput() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

void StagedOutput::commit(const std::string& header) {
  std::vector<std::pair<std::string, std::uintmax_t>> files;
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(staging_)) {
    if (!e.is_regular_file()) continue;
    files.emplace_back(fs::relative(e.path(), staging_).generic_string(), e.file_size());
  }
  {
    std::ofstream mark(staging_ + "/" + kCompleteMark, std::ios::trunc);
    mark << header << '\n';
    for (const auto& f : files) mark << f.second << ' ' << f.first << '\n';
    mark.close();
    if (!mark) throw std::runtime_error("cannot write " + staging_ + "/" + kCompleteMark);
  }
  std::error_code ec;
  // An earlier run (only with --overwrite) or an empty directory gives way; a kill between the
  // two renames leaves no <out>, the old run under "<out>.replaced" and the new one complete
  // under "<out>.incomplete".
  const std::string replaced = out_ + ".replaced";
  if (fs::exists(out_, ec)) {
    fs::remove_all(replaced, ec);
    fs::rename(out_, replaced, ec);
    if (ec) throw std::runtime_error("cannot move the earlier " + out_ + " aside: " + ec.message());
  }
  fs::rename(staging_, out_, ec);
  if (ec)
    throw std::runtime_error("cannot rename " + staging_ + " to " + out_ + ": " + ec.message());
  committed_ = true;
  fs::remove_all(replaced, ec);
}

void require_complete_output(const std::string& dir) {
  const std::string mark_path = dir + "/" + kCompleteMark;
  std::ifstream mark(mark_path);
  if (!mark) {
    throw std::runtime_error(dir + ": not a complete run (no " + std::string(kCompleteMark) +
                             " mark: interrupted, still running, or not a phasesync-sim output)");
  }
  std::string line;
  std::getline(mark, line);  // header
  int files = 0;
  while (std::getline(mark, line)) {
    if (line.empty()) continue;
    std::istringstream row(line);
    std::uintmax_t bytes = 0;
    std::string name;
    if (!(row >> bytes) || row.get() != ' ' || !std::getline(row, name) || name.empty()) {
      throw std::runtime_error(mark_path + ": malformed line '" + line.substr(0, 80) + "'");
    }
    std::error_code ec;
    const std::uintmax_t actual = fs::file_size(dir + "/" + name, ec);
    if (ec || actual != bytes) {
      throw std::runtime_error(dir + ": not a complete run (" + name +
                               (ec ? " is missing"
                                   : " is " + std::to_string(actual) + " bytes, the run wrote " +
                                         std::to_string(bytes)) +
                               ")");
    }
    ++files;
  }
  if (files == 0) throw std::runtime_error(mark_path + ": lists no files");
}

}  // namespace phasesync_sim
