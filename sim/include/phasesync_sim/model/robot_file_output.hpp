// Writing an exported robot file (phasesync-model-export; docs/robot-files.md). A file is written
// whole or not at all: the text goes to "<path>.tmp-<pid>" and is renamed onto <path>, so a reader
// never sees half a file. As with phasesync-sim's output directories (docs/decisions.md, "What
// --overwrite may replace"), an earlier export (its second line starts with kRobotFileMark) is
// replaced only with `overwrite`, and any other existing file is never replaced.
#pragma once

#include <string>

namespace phasesync_sim {

// True when `path` is a regular file that phasesync-model-export wrote.
bool is_exported_robot_file(const std::string& path);

// Throws std::runtime_error (naming the path and what to do) unless `path` is absent, or an
// earlier export and `overwrite`; checks before any file is written, so a refusal writes nothing.
void require_replaceable_robot_file(const std::string& path, bool overwrite);

// Writes `text` to `path` atomically (see above); the parent directory is created if missing.
// Throws std::runtime_error on a refusal or an I/O error, leaving no temporary file.
void write_robot_file(const std::string& path, const std::string& text, bool overwrite);

}  // namespace phasesync_sim
