// Catch2 main plus a global, counting replacement of operator new. The allocation tests read the
// counter around real-time calls (see support/allocation_guard.hpp), after dm_robotics'
// "DoesNotAllocateMemoryAfterConstruction" tests.
#include <malloc.h>

#include "support/catch_main.hpp"

#include <cstdlib>
#include <new>

#include "support/allocation_guard.hpp"
#include "support/peak_bytes.hpp"

namespace phasesync_test {
std::atomic<long> g_allocation_count{0};
std::atomic<long> g_live_bytes{0};
std::atomic<long> g_peak_live_bytes{0};
}  // namespace phasesync_test

namespace {
// Live bytes through operator new (malloc_usable_size, so frees need no size), and their peak, for
// the loaders' memory bounds (support/peak_bytes.hpp).
void* track(void* p) {
  if (p == nullptr) return p;
  const long live = phasesync_test::g_live_bytes.fetch_add(long(malloc_usable_size(p))) +
                    long(malloc_usable_size(p));
  long peak = phasesync_test::g_peak_live_bytes.load();
  while (live > peak && !phasesync_test::g_peak_live_bytes.compare_exchange_weak(peak, live)) {
  }
  return p;
}
void counted_free(void* p) {
  if (p != nullptr) phasesync_test::g_live_bytes.fetch_sub(long(malloc_usable_size(p)));
  std::free(p);
}
void* counted_alloc(std::size_t n) {
  phasesync_test::g_allocation_count.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return track(p);
  throw std::bad_alloc();
}
void* counted_aligned_alloc(std::size_t n, std::align_val_t a) {
  phasesync_test::g_allocation_count.fetch_add(1, std::memory_order_relaxed);
  const std::size_t align = static_cast<std::size_t>(a);
  const std::size_t size = ((n == 0 ? 1 : n) + align - 1) / align * align;
  if (void* p = std::aligned_alloc(align, size)) return track(p);
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t n) {
  return counted_alloc(n);
}
void* operator new[](std::size_t n) {
  return counted_alloc(n);
}
void* operator new(std::size_t n, std::align_val_t a) {
  return counted_aligned_alloc(n, a);
}
void* operator new[](std::size_t n, std::align_val_t a) {
  return counted_aligned_alloc(n, a);
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  phasesync_test::g_allocation_count.fetch_add(1, std::memory_order_relaxed);
  return track(std::malloc(n == 0 ? 1 : n));
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  phasesync_test::g_allocation_count.fetch_add(1, std::memory_order_relaxed);
  return track(std::malloc(n == 0 ? 1 : n));
}
void operator delete(void* p, const std::nothrow_t&) noexcept {
  counted_free(p);
}
void operator delete[](void* p, const std::nothrow_t&) noexcept {
  counted_free(p);
}
void operator delete(void* p) noexcept {
  counted_free(p);
}
void operator delete[](void* p) noexcept {
  counted_free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  counted_free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  counted_free(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  counted_free(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  counted_free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  counted_free(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  counted_free(p);
}
