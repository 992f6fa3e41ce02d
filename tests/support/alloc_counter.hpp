// Counting heap allocations, so a test can say "this block allocates zero times".
//
//   const auto n = capstep_test::count_allocations([&] { out = capstep::lipm::propagate(...); });
//   REQUIRE(n == 0);
//
// Counted: every global operator new (all forms) and, on Linux, every malloc/calloc/realloc
// call made from code linked into the executable (capstep's headers are). While the block runs,
// Eigen's own run-time check (EIGEN_RUNTIME_NO_MALLOC) is armed as well, so an Eigen temporary
// that reaches the heap aborts the test with Eigen's message. Keep Catch macros out of the block:
// they allocate.
#pragma once

#include <cstddef>

#include <Eigen/Core>

namespace capstep_test {

/// Number of heap allocations made by this thread since it started (monotonic).
std::size_t allocation_count() noexcept;

/// Runs `block` with Eigen's run-time malloc check armed and returns how many heap
/// allocations it made.
template <typename Block>
std::size_t count_allocations(Block&& block) {
  const std::size_t before = allocation_count();
  const bool eigen_was_allowed = Eigen::internal::is_malloc_allowed();
  Eigen::internal::set_is_malloc_allowed(false);
  block();
  Eigen::internal::set_is_malloc_allowed(eigen_was_allowed);
  return allocation_count() - before;
}

}  // namespace capstep_test
