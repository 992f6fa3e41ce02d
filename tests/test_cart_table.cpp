// Cart-table ZMP: for a LIPM motion (constant height, x'' = C^2 (x - z)) it must return the
// pendulum's ZMP; bad input gives a status and a finite ZMP.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include <capstep/cart_table.hpp>
#include <capstep/lipm.hpp>

#include "alloc_counter.hpp"
#include "generators.hpp"

using capstep::Status;
#ifdef CAPSTEP_HAVE_RAPIDCHECK
using capstep_test::gen_real;
#endif  // CAPSTEP_HAVE_RAPIDCHECK

TEMPLATE_TEST_CASE("cart_table_zmp: at rest the ZMP is under the CoM and vertical acceleration scales it",
                   "[cart_table]", float, double) {
  using S = TestType;
  const Eigen::Matrix<S, 3, 1> com(S(0.01), S(-0.02), S(0.25));
  const auto rest = capstep::cart_table_zmp(com, Eigen::Matrix<S, 3, 1>::Zero());
  REQUIRE(rest.status == Status::ok);
  REQUIRE(rest.zmp.x() == com.x());
  REQUIRE(rest.zmp.y() == com.y());
  // Pushing down harder (c''_z > 0) makes a horizontal acceleration shift the ZMP less.
  const Eigen::Matrix<S, 3, 1> acc_flat(S(1), S(0), S(0)), acc_up(S(1), S(0), S(5));
  const auto flat = capstep::cart_table_zmp(com, acc_flat);
  const auto up = capstep::cart_table_zmp(com, acc_up);
  REQUIRE(std::fabs(up.zmp.x() - com.x()) < std::fabs(flat.zmp.x() - com.x()));
}

TEMPLATE_TEST_CASE("cart_table_zmp bad input gives a status and a finite ZMP", "[cart_table][robustness]",
                   float, double) {
  using S = TestType;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const Eigen::Matrix<S, 3, 1> com(S(0.01), S(0.0), S(0.25));
  auto r =
      capstep::cart_table_zmp(Eigen::Matrix<S, 3, 1>(nan, S(0), S(0.25)), Eigen::Matrix<S, 3, 1>::Zero());
  REQUIRE(r.status == Status::invalid_input);
  REQUIRE(r.zmp.allFinite());
  r = capstep::cart_table_zmp(com, Eigen::Matrix<S, 3, 1>(S(0), nan, S(0)));
  REQUIRE(r.status == Status::invalid_input);
  REQUIRE(r.zmp.allFinite());
  // free fall (c''_z = -g): no contact force, no ZMP
  r = capstep::cart_table_zmp(com, Eigen::Matrix<S, 3, 1>(S(1), S(0), -capstep::standard_gravity<S>));
  REQUIRE(r.status == Status::invalid_parameter);
  REQUIRE(r.zmp.allFinite());
  // CoM below the ground plane
  r = capstep::cart_table_zmp(Eigen::Matrix<S, 3, 1>(S(0), S(0), S(-0.1)), Eigen::Matrix<S, 3, 1>::Zero());
  REQUIRE(r.status == Status::invalid_parameter);
  std::size_t n = 0;
  S sink = 0;
  n = capstep_test::count_allocations(
      [&] { sink += capstep::cart_table_zmp(com, Eigen::Matrix<S, 3, 1>(S(0.2), S(0), S(0))).zmp.x(); });
  REQUIRE(n == 0);
  REQUIRE(std::isfinite(sink));
}

#ifdef CAPSTEP_HAVE_RAPIDCHECK
// Properties (RapidCheck): skipped in a build without it (tests/support/CMakeLists.txt).

TEMPLATE_TEST_CASE("cart_table_zmp recovers the LIPM's ZMP from x'' = C^2 (x - z)", "[cart_table]", float,
                   double) {
  using S = TestType;
  rc::prop("cart-table == LIPM", [] {
    const S height = *gen_real<S>(0.1, 1.0);
    const S g = capstep::standard_gravity<S>;
    const S C = capstep::lipm::pendulum_constant(height, g).C;
    const Eigen::Matrix<S, 3, 1> com(*gen_real<S>(-0.1, 0.1), *gen_real<S>(-0.1, 0.1), height);
    const Eigen::Matrix<S, 2, 1> zmp(*gen_real<S>(-0.05, 0.05), *gen_real<S>(-0.05, 0.05));
    Eigen::Matrix<S, 3, 1> acc;
    acc << C * C * (com.x() - zmp.x()), C * C * (com.y() - zmp.y()), S(0);
    const auto out = capstep::cart_table_zmp(com, acc, g);
    RC_ASSERT(out.status == Status::ok);
    const S tol = S(32) * std::numeric_limits<S>::epsilon() * S(0.2);
    RC_ASSERT(std::fabs(out.zmp.x() - zmp.x()) <= tol);
    RC_ASSERT(std::fabs(out.zmp.y() - zmp.y()) <= tol);
  });
}

#endif  // CAPSTEP_HAVE_RAPIDCHECK
