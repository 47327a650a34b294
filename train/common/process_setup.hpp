// Process settings both trainers make before they start: the libraries' load-time settings
// (environment variables, then one re-execution) and glibc's malloc thresholds.
#pragma once

#include <functional>

namespace phasesync_train {

// Unless this process is already the re-executed one (PHASESYNC_TRAIN_REEXEC set), calls
// set_environment, then re-executes the program once so that the libraries read the variables when
// they load. Returns only when the re-execution failed or has happened: the program carries on.
void reexec_once(char** argv, const std::function<void()>& set_environment);

// glibc's default thresholds make libtorch's large temporaries go through mmap/munmap and trim the
// heap on every iteration; raise them (as the MALLOC_*_ environment variables would).
void tune_malloc();

}  // namespace phasesync_train
