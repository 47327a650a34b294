// Property-test helpers: the number of random cases (PHASESYNC_PROPERTY_CASES, default 100000)
// and a fixed-seed generator per test, so every failure is reproducible.
#pragma once

#include <cstdlib>
#include <random>

namespace phasesync_test {

inline long property_cases(long fallback = 100000) {
  if (const char* env = std::getenv("PHASESYNC_PROPERTY_CASES")) {
    const long n = std::strtol(env, nullptr, 10);
    if (n > 0) return n;
  }
  return fallback;
}

inline std::mt19937_64 seeded_rng(unsigned long long seed) {
  return std::mt19937_64(seed);
}

template <typename S>
S uniform(std::mt19937_64& rng, S lo, S hi) {
  return std::uniform_real_distribution<double>(static_cast<double>(lo),
                                                static_cast<double>(hi))(rng);
}

}  // namespace phasesync_test
