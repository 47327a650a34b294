// Allocation guard for tests: counts global operator new calls and switches Eigen's run-time
// malloc check off inside a scope. Include this header before any Eigen header in a test file
// that uses it, because EIGEN_RUNTIME_NO_MALLOC must be defined before Eigen is first included.
#pragma once

#ifndef EIGEN_RUNTIME_NO_MALLOC
#define EIGEN_RUNTIME_NO_MALLOC
#endif

#include <Eigen/Core>
#include <atomic>

namespace phasesync_test {

extern std::atomic<long> g_allocation_count;

// While alive, any Eigen heap allocation asserts and every operator new is counted.
class NoAllocationScope {
 public:
  NoAllocationScope() : start_(g_allocation_count.load()) {
    Eigen::internal::set_is_malloc_allowed(false);
  }
  ~NoAllocationScope() { Eigen::internal::set_is_malloc_allowed(true); }
  long allocations() const { return g_allocation_count.load() - start_; }

  NoAllocationScope(const NoAllocationScope&) = delete;
  NoAllocationScope& operator=(const NoAllocationScope&) = delete;

 private:
  long start_;
};

}  // namespace phasesync_test
