// An output directory that is complete or absent (docs/summary-schema.md, "Complete or absent").
// A run writes everything into "<out>.incomplete", then the completion mark COMPLETE (the byte
// size of every file the run wrote, so a file cut short later is caught too), and only then renames
// the directory to <out>. An interrupted run (SIGINT, SIGKILL, a crash, an exception) leaves no
// <out>, only "<out>.incomplete" without the mark; the next run into the same <out> removes it.
// An <out> that holds an earlier run is refused unless --overwrite, so one directory never mixes
// the summary of one run with the trial data of another. `merge` reads only directories whose
// mark matches their files.
#pragma once

#include <string>

namespace phasesync_sim {

inline constexpr const char* kCompleteMark = "COMPLETE";

class StagedOutput {
 public:
  // Throws std::runtime_error when `out` exists and is not an empty directory (unless overwrite:
  // then it is replaced at commit()), or when the staging directory cannot be made.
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

// Throws std::runtime_error("<dir>: not a complete run (...)") unless `dir` holds a COMPLETE mark
// whose files all exist with the recorded sizes.
void require_complete_output(const std::string& dir);

}  // namespace phasesync_sim
