// The allocation counter must be able to fail: these cases prove it sees each kind of heap use.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <memory>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "alloc_counter.hpp"

TEST_CASE("alloc counter sees operator new") {
  std::unique_ptr<int> p;
  const auto n = capstep_test::count_allocations([&] { p.reset(new int(3)); });
  REQUIRE(n == 1);
}

TEST_CASE("alloc counter sees a std::vector growing") {
  std::vector<double> v;
  const auto n = capstep_test::count_allocations([&] { v.resize(100); });
  REQUIRE(n >= 1);
}

#if defined(CAPSTEP_COUNTS_MALLOC)
TEST_CASE("alloc counter sees malloc") {
  void* volatile p = nullptr;  // volatile: at -O2 GCC may otherwise drop the malloc/free pair
  const auto n = capstep_test::count_allocations([&] { p = std::malloc(64); });
  std::free(p);
  REQUIRE(n == 1);
}
#endif

TEST_CASE("alloc counter counts nothing for fixed-size Eigen arithmetic") {
  Eigen::Matrix<double, 6, 6> a = Eigen::Matrix<double, 6, 6>::Random();
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Random();
  Eigen::Matrix<double, 6, 1> x;
  const auto n = capstep_test::count_allocations([&] { x = a.ldlt().solve(b); });
  REQUIRE(n == 0);
  REQUIRE(x.allFinite());
}

TEST_CASE("alloc counter sees a dynamic-size Eigen allocation outside the Eigen guard") {
  Eigen::VectorXd v;
  const auto before = capstep_test::allocation_count();
  v.resize(1000);
  REQUIRE(capstep_test::allocation_count() - before >= 1);
}
