// Peak heap use through operator new, for the loaders' memory bounds (tests/main.cpp tracks the
// live bytes with malloc_usable_size). Eigen's own malloc calls are not seen; std::string and
// std::vector are.
#pragma once

#include <atomic>

namespace phasesync_test {

extern std::atomic<long> g_live_bytes;
extern std::atomic<long> g_peak_live_bytes;

// While alive, tracks the peak of the bytes live through operator new above those live at its
// start. Not for concurrent use.
class PeakBytesScope {
 public:
  PeakBytesScope() : start_(g_live_bytes.load()) { g_peak_live_bytes.store(start_); }
  long peak_bytes() const { return g_peak_live_bytes.load() - start_; }

 private:
  long start_;
};

}  // namespace phasesync_test
