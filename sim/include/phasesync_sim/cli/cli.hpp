// The phasesync-sim command line (docs/protocols.md): one subcommand per registered study
// (study.hpp), plus `paper` (the studies marked in_paper, into OUT/<name>, and the combined Fig. 9)
// and `merge` (shard directories into reports).
#pragma once

#include <string>

namespace phasesync_sim {

// Parses argv and runs the command; returns the process exit code (0 on success, CLI11's code on
// a usage error, 1 after printing "phasesync-sim: <reason>" for a failed run).
int run_command_line(int argc, const char* const* argv, const std::string& version);

}  // namespace phasesync_sim
