// Prioritised DLS IK: the DLS step against an SVD oracle.
#include <catch2/catch.hpp>

#include "ik_test_support.hpp"
#include "svd_oracle.hpp"

namespace kin = capstep::kinematics;
namespace ik = capstep::ik;
namespace leg = capstep::leg;
using capstep::Status;
using namespace capstep_test;

TEMPLATE_TEST_CASE("dls_step equals the SVD form sum sigma/(sigma^2+lambda^2) u^T e v with the rule damping",
                   "[ik]", float, double) {
  using S = TestType;
  auto rng = seeded_rng(401);
  const ik::DampingParameters<S> p;
  const S tol = is_float<S>() ? S(2e-3) : S(1e-9);
  int damped = 0;
  for (int n = 0; n < 400; ++n) {
    Eigen::Matrix<S, 6, 6> J;
    for (int i = 0; i < 36; ++i) J.data()[i] = uniform<S>(rng, -0.2, 0.2);
    // Make it near singular in a third of the cases: shrink one singular value.
    const Svd<S> svd0 = svd_of(J);
    Eigen::Matrix<S, 6, 1> sv = svd0.singular_values;
    if (n % 3 == 0) sv[5] = S(std::pow(10.0, uniform<double>(rng, -6, -2.2)));
    const Eigen::Matrix<S, 6, 6> U0 = svd0.U, V0 = svd0.V;
    J = U0 * sv.asDiagonal() * V0.transpose();
    Eigen::Matrix<S, 6, 1> e;
    for (int i = 0; i < 6; ++i) e[i] = uniform<S>(rng, -0.05, 0.05);
    const auto step = ik::dls_step(J, e, p);
    REQUIRE(step.status == Status::ok);
    const Svd<S> svd = svd_of(J);
    const Eigen::Matrix<S, 6, 1> sigma = svd.singular_values;
    const Eigen::Matrix<S, 6, 6> U = svd.U, V = svd.V;
    const S lambda2 = step.damping * step.damping;
    Eigen::Matrix<S, 6, 1> oracle = Eigen::Matrix<S, 6, 1>::Zero();
    for (int i = 0; i < 6; ++i) {
      const S s = sigma[i];
      oracle += (s / (s * s + lambda2)) * U.col(i).dot(e) * V.col(i);
    }
    const S sigma_min = sigma[5];
    INFO("case " << n << " sigma_min " << sigma_min << " estimate " << step.sigma_min << " lambda "
                 << step.damping);
    CHECK((step.dq - oracle).norm() <= tol * (S(1) + oracle.norm()));
    // The factorisation carries a tiny shift (dls.hpp): sigma below sqrt(shift) is not resolved,
    // and an undamped step still has lambda^2 = shift.
    const S shift = S(1e-9) * p.singular_threshold * p.singular_threshold +
                    std::numeric_limits<S>::epsilon() * (J * J.transpose()).trace();
    // The estimate is an upper bound, tight when sigma_min is well separated.
    if (sigma_min * sigma_min > S(100) * shift) CHECK(step.sigma_min >= sigma_min * (S(1) - S(1e-3)));
    if (sigma_min < S(0.1) * sigma[4] && sigma_min * sigma_min > S(100) * shift) {
      CHECK(step.sigma_min == Approx(sigma_min).epsilon(0.02));
    }
    if (sigma_min > S(1.5) * p.singular_threshold) CHECK(lambda2 <= shift * S(1.0001));
    if (step.sigma_min < p.singular_threshold) {
      ++damped;
      const S bound = std::min(p.max_damping * p.max_damping, p.residual_gain * e.norm());
      CHECK(lambda2 == Approx(bound * (S(1) - step.sigma_min * step.sigma_min /
                                                  (p.singular_threshold * p.singular_threshold)))
                           .epsilon(1e-3));
    }
  }
  CHECK(damped > 50);  // the damped branch was exercised
  Eigen::Matrix<S, 3, 4> J = Eigen::Matrix<S, 3, 4>::Ones();
  J(0, 0) = std::numeric_limits<S>::quiet_NaN();
  const auto bad = ik::dls_step(J, Eigen::Matrix<S, 3, 1>::Ones().eval());
  CHECK(bad.status == Status::invalid_input);
  CHECK(bad.dq.allFinite());
}
