#include "phasesync_sim/output_directory.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <vector>

namespace phasesync_sim {

namespace fs = std::filesystem;

namespace {

// Written into the staging directory as soon as it exists, so that a later run recognises a
// staging directory left by an interrupted run as the project's own (docs/decisions.md, "What
// --overwrite may replace").
constexpr const char* kStagingMark = ".phasesync-staging";

bool is_empty_directory(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec) && fs::is_empty(p, ec) && !ec;
}

bool has_file(const fs::path& dir, const char* name) {
  std::error_code ec;
  return fs::is_regular_file(dir / name, ec);
}

// "a, b/, c, ... (N entries)": the first entries by name, so that a refusal shows what is at stake.
std::string describe_contents(const fs::path& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    std::error_code type_ec;
    const bool sub = it->is_directory(type_ec);
    names.push_back(it->path().filename().string() + (sub ? "/" : ""));
  }
  std::sort(names.begin(), names.end());
  constexpr std::size_t kShown = 5;
  std::string s;
  for (std::size_t i = 0; i < names.size() && i < kShown; ++i) s += (i ? ", " : "") + names[i];
  if (names.size() > kShown) s += ", ...";
  return s + " (" + std::to_string(names.size()) + (names.size() == 1 ? " entry)" : " entries)");
}

}  // namespace

void require_replaceable_output(const std::string& out, bool overwrite) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(out, ec);
  if (ec || !fs::exists(st)) return;
  if (!fs::is_directory(fs::status(out, ec))) {
    throw std::runtime_error("--out " + out +
                             ": exists and is not a directory, so not a phasesync run; it is left "
                             "untouched (give another --out)");
  }
  if (is_empty_directory(out)) return;
  if (!has_file(out, kCompleteMark)) {
    throw std::runtime_error("--out " + out + ": not a phasesync run (no " +
                             std::string(kCompleteMark) + " mark) and not empty: holds " +
                             describe_contents(out) +
                             "; it is left untouched, with or without --overwrite (give a new or "
                             "empty --out)");
  }
  if (!overwrite) {
    throw std::runtime_error("--out " + out +
                             ": holds an earlier run (give --overwrite to replace it, or "
                             "another --out)");
  }
}

namespace {

// Removes `dir` when it is the project's own leftover (empty, or carrying the staging or the
// COMPLETE mark); throws when it is anything else.
void remove_own_leftover(const std::string& dir, const char* what) {
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(dir, ec))) return;
  const bool ours =
      fs::is_directory(fs::symlink_status(dir, ec)) &&
      (is_empty_directory(dir) || has_file(dir, kStagingMark) || has_file(dir, kCompleteMark));
  if (!ours) {
    throw std::runtime_error(
        dir + ": in the way of " + what + ", but not a phasesync run or staging directory: holds " +
        (fs::is_directory(dir, ec) ? describe_contents(dir) : std::string("a file")) +
        "; it is left untouched (move it away, or give another --out)");
  }
  fs::remove_all(dir, ec);
  if (ec) throw std::runtime_error("cannot remove " + dir + ": " + ec.message());
}

}  // namespace

StagedOutput::StagedOutput(std::string out, bool overwrite)
    : out_(std::move(out)), overwrite_(overwrite) {
  if (out_.empty()) throw std::runtime_error("--out: empty path");
  while (out_.size() > 1 && out_.back() == '/') out_.pop_back();
  staging_ = out_ + ".incomplete";
  require_replaceable_output(out_, overwrite_);
  remove_own_leftover(staging_, "the staging directory");  // an interrupted run's: incomplete
  std::error_code ec;
  fs::create_directories(staging_, ec);
  if (ec) throw std::runtime_error("cannot create " + staging_ + ": " + ec.message());
  // Killed before the mark exists, the directory is empty, which also counts as ours.
  std::ofstream mark(staging_ + "/" + kStagingMark, std::ios::trunc);
  mark << "phasesync staging directory of " << out_ << '\n';
  mark.close();
  if (!mark) throw std::runtime_error("cannot write " + staging_ + "/" + kStagingMark);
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
    if (e.path() == fs::path(staging_) / kStagingMark) continue;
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
  fs::remove(fs::path(staging_) / kStagingMark, ec);  // COMPLETE now marks it as ours
  // Checked again: <out> may have changed while the run ran. An earlier run (only with
  // --overwrite) or an empty directory gives way; a kill between the two renames leaves no <out>,
  // the old run under "<out>.replaced" and the new one complete under "<out>.incomplete".
  require_replaceable_output(out_, overwrite_);
  const std::string replaced = out_ + ".replaced";
  if (fs::exists(out_, ec)) {
    remove_own_leftover(replaced, "the earlier run's move aside");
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
