// Shared helpers for capstep_bench: the `allocs` counter (heap allocations per call, from the
// counting operator new / malloc of tests/support) and a cheap varied-input cycle.
#pragma once

#include <cstddef>

#include <benchmark/benchmark.h>

#include "alloc_counter.hpp"

namespace capstep_bench {

/// Call at the start of the timed loop's scope; set_allocs() reports allocations per iteration.
class AllocationMeter {
 public:
  AllocationMeter() noexcept : start_(capstep_test::allocation_count()) {}
  void report(benchmark::State& state) const {
    const auto n = capstep_test::allocation_count() - start_;
    state.counters["allocs"] = benchmark::Counter(static_cast<double>(n), benchmark::Counter::kAvgIterations);
  }

 private:
  std::size_t start_;
};

/// A small ring of inputs so the optimiser cannot fold a call into a constant.
template <typename T, std::size_t N = 64>
struct InputRing {
  T items[N];
  std::size_t next = 0;
  const T& operator()() noexcept {
    const T& item = items[next];
    next = (next + 1) % N;
    return item;
  }
};

}  // namespace capstep_bench
