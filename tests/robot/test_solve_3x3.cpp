// The leg geometry check's 3 x 3 solve (robot::detail::solve_3x3, written out instead of Eigen's
// PartialPivLU for compile time) against Eigen's LU, an independent oracle, on random
// well-conditioned and near-singular systems: A = R1 diag(s) R2 with known singular values s.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <random>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "random.hpp"

#include "capstep/robot/leg_geometry.hpp"

using capstep::robot::detail::solve_3x3;

namespace {

template <typename S>
using M3 = Eigen::Matrix<S, 3, 3>;
template <typename S>
using V3 = Eigen::Matrix<S, 3, 1>;

template <typename S>
M3<S> random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix().cast<S>();
}

/// Solves `count` random systems whose singular values are 1, a in [0.5, 2] and `smallest`
/// (cond(A) = 1 / smallest up to a factor 2), and checks each against Eigen's LU: the two agree to
/// a few eps cond(A) relative (both are backward stable), and where the compiler contracts no
/// multiply-add (x86 without FMA) bit for bit, as solve_3x3 follows Eigen's operation order.
template <typename S>
void compare_with_lu(std::mt19937_64& rng, S smallest, int count) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), a(0.5, 2.0);
  const S eps = std::numeric_limits<S>::epsilon();
  const S cond = S(2) / smallest;
  int mismatched_bits = 0;
  for (int i = 0; i < count; ++i) {
    const V3<S> s(S(1), S(a(rng)), smallest);
    const M3<S> A = random_rotation<S>(rng) * s.asDiagonal() * random_rotation<S>(rng);
    const V3<S> b(S(u(rng)), S(u(rng)), S(u(rng)));
    const V3<S> oracle = A.partialPivLu().solve(b);
    const V3<S> x = solve_3x3(A, b);
    INFO("case " << i << " smallest " << smallest << " x " << x.transpose() << " LU " << oracle.transpose());
    REQUIRE(x.allFinite());
    REQUIRE((x - oracle).norm() <= S(8) * eps * cond * oracle.norm());
    // Backward stable: the residual is rounding of |A| |x|, whatever the condition.
    REQUIRE((A * x - b).norm() <= S(16) * eps * (A.norm() * x.norm() + b.norm()));
    mismatched_bits += std::memcmp(x.data(), oracle.data(), sizeof(x)) != 0 ? 1 : 0;
  }
#if defined(__x86_64__) && !defined(__FMA__)
  CHECK(mismatched_bits == 0);
#else
  (void)mismatched_bits;
#endif
}

}  // namespace

TEST_CASE("solve_3x3 against Eigen's LU: well-conditioned random systems", "[robot]") {
  auto rng = capstep_test::seeded_rng(301);
  compare_with_lu<double>(rng, 0.5, 20000);
  compare_with_lu<float>(rng, 0.5f, 20000);
}

TEST_CASE("solve_3x3 against Eigen's LU: near-singular random systems", "[robot]") {
  auto rng = capstep_test::seeded_rng(302);
  for (double smallest : {1e-4, 1e-8, 1e-12}) compare_with_lu<double>(rng, smallest, 5000);
  for (float smallest : {1e-2f, 1e-4f}) compare_with_lu<float>(rng, smallest, 5000);
}

TEST_CASE("solve_3x3: pivoting, exact systems, and a singular one", "[robot]") {
  // A zero leading entry needs the row exchange; integer systems with an exact solution come out exact.
  M3<double> A;
  A << 0, 2, 1, 1, 1, 0, 2, 0, 3;
  const V3<double> x(1, -2, 3);
  CHECK(solve_3x3(A, V3<double>(A * x)) == x);
  CHECK(solve_3x3<double>(M3<double>(2 * M3<double>::Identity()), V3<double>(1, 2, 3)) ==
        V3<double>(0.5, 1, 1.5));
  // The hip's normal equations (leg_geometry.hpp (2)) for three axis lines through one point.
  const V3<double> p(0.001, 0.04, -0.01);
  M3<double> N = M3<double>::Zero();
  V3<double> c = V3<double>::Zero();
  const V3<double> axes[3] = {V3<double>::UnitZ(), V3<double>::UnitX(), V3<double>::UnitY()};
  for (const V3<double>& axis : axes) {
    const M3<double> P = M3<double>::Identity() - axis * axis.transpose();
    N += P;
    c += P * V3<double>(p + 0.3 * axis);  // anchors anywhere along the axes
  }
  CHECK((solve_3x3(N, c) - p).norm() < 1e-15);
  // Singular (two equal rows): not finite, as Eigen's LU, never a plausible-looking point.
  M3<double> S;
  S << 1, 2, 3, 1, 2, 3, 0, 1, 1;
  CHECK_FALSE(solve_3x3(S, V3<double>(1, 1, 1)).allFinite());
  CHECK_FALSE(S.partialPivLu().solve(V3<double>(1, 1, 1)).allFinite());
}
