#include "process_setup.hpp"

#include <malloc.h>
#include <unistd.h>

#include <cstdlib>
#include <limits>

namespace phasesync_train {

void reexec_once(char** argv, const std::function<void()>& set_environment) {
  if (std::getenv("PHASESYNC_TRAIN_REEXEC") != nullptr) return;
  set_environment();
  setenv("PHASESYNC_TRAIN_REEXEC", "1", 1);
  execv("/proc/self/exe", argv);  // returns only on failure: carry on in this process
}

void tune_malloc() {
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, std::numeric_limits<int>::max());
  mallopt(M_TOP_PAD, 256 << 20);
}

}  // namespace phasesync_train
