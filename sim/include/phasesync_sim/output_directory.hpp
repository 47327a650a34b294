// An output directory that is complete or absent (docs/summary-schema.md, "Complete or absent").
// A run writes everything into "<out>.incomplete", then the completion mark COMPLETE (the byte
// size of every file the run wrote, so a file cut short later is caught too), and only then renames
// the directory to <out>. An interrupted run (SIGINT, SIGKILL, a crash, an exception) leaves no
// <out>, only "<out>.incomplete" without the mark; the next run into the same <out> removes it
// (the staging directory carries its own mark, .phasesync-staging, from its creation on, so a
// foreign folder of that name is refused instead). An <out> that holds an earlier run (a COMPLETE
// mark) is refused unless --overwrite, so one directory never mixes the summary of one run with
// the trial data of another; any other non-empty <out> is not a phasesync run and is refused even
// with --overwrite, naming what it holds (docs/decisions.md, "What --overwrite may replace").
// `merge` reads only directories whose mark matches their files.
#pragma once

#include <string>

namespace phasesync_sim {

inline constexpr const char* kCompleteMark = "COMPLETE";

class StagedOutput {
 public:
  // Throws std::runtime_error when `out` exists and is neither an empty directory nor a run with
  // the COMPLETE mark, when it is such a run and not `overwrite` (with it, the run is replaced at
  // commit()), or when the staging directory is a foreign folder or cannot be made.
  StagedOutput(std::string out, bool overwrite);
  // Without commit() (an exception on the way), the staging directory is removed.
  ~StagedOutput();
  StagedOutput(const StagedOutput&) = delete;
  StagedOutput& operator=(const StagedOutput&) = delete;

  const std::string& path() const { return staging_; }  // where the run writes
  const std::string& out() const { return out_; }       // where it ends up
  // Writes COMPLETE (first line `header`, then "<bytes> <relative path>" per file) and renames the
  // staging directory to out().
  void commit(const std::string& header);

 private:
  std::string out_, staging_;
  bool overwrite_ = false, committed_ = false;
};

// The check StagedOutput makes first, for a tool that works long before it stages its output:
// throws std::runtime_error unless `out` is absent, an empty directory, or (with `overwrite`) a
// run with the COMPLETE mark; a refusal of a foreign folder names its first entries and count.
void require_replaceable_output(const std::string& out, bool overwrite);

// Throws std::runtime_error("<dir>: not a complete run (...)") unless `dir` holds a COMPLETE mark
// whose files all exist with the recorded sizes.
void require_complete_output(const std::string& dir);

}  // namespace phasesync_sim
