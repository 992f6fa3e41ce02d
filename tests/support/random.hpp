// Seeded randomness for tests that are not RapidCheck properties. The seed comes from the
// environment (CAPSTEP_SEED) or a fixed default, and is printed so any failure can be replayed:
//   CAPSTEP_SEED=1234 ctest -R <test>
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <random>

namespace capstep_test {

inline std::uint64_t test_seed() {
  static const std::uint64_t seed = [] {
    const char* env = std::getenv("CAPSTEP_SEED");
    const std::uint64_t s = env != nullptr ? std::strtoull(env, nullptr, 10) : 20261213u;
    std::fprintf(stderr, "capstep test seed: CAPSTEP_SEED=%llu\n", static_cast<unsigned long long>(s));
    return s;
  }();
  return seed;
}

/// A generator seeded from test_seed() and a per-test salt, so tests do not share streams.
inline std::mt19937_64 seeded_rng(std::uint64_t salt) {
  return std::mt19937_64(test_seed() ^ (salt * 0x9E3779B97F4A7C15ull));
}

}  // namespace capstep_test
