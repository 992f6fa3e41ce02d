// Closed-form leg IK at exactly the stretched knee (leg_ik.hpp): FK at q4 = 0 puts the target
// within rounding of the stretched length t + s, often a few eps (t + s) beyond it; such targets
// are reached (status ok, reach error 0) up to leg::reach_tolerance = 16 eps (t + s), and a
// target beyond that stays unreachable.
#include <catch2/catch.hpp>

#include <capstep/kinematics/forward.hpp>
#include <capstep/leg/leg_ik.hpp>
#include <capstep/leg/leg_model.hpp>

#include "fixtures.hpp"
#include "random.hpp"

namespace kin = capstep::kinematics;
namespace leg = capstep::leg;
using capstep::Status;

TEMPLATE_TEST_CASE("leg_ik: targets made by FK at exactly the stretched knee are reachable", "[leg]", float,
                   double) {
  using S = TestType;
  auto rng = capstep_test::seeded_rng(311);
  const S eps = std::numeric_limits<S>::epsilon();
  int beyond_stretched = 0;  // targets that rounding put beyond t + s (the ones that used to fail)
  for (int n = 0; n < 1000; ++n) {
    leg::LegParameters<S> params;
    if (n % 2) {  // random proportions as well as the default leg
      params.thigh_length = capstep_test::uniform<S>(rng, 0.06, 0.15);
      params.shin_length = capstep_test::uniform<S>(rng, 0.06, 0.15);
      params.hip_in_root.y() = capstep_test::uniform<S>(rng, 0.02, 0.08);
    }
    const leg::Side side = n % 4 < 2 ? leg::Side::left : leg::Side::right;
    capstep_test::LegTree<S> tree;
    const leg::LegFrames frames = capstep_test::build_leg(tree, side, params);
    Eigen::Matrix<S, 6, 1> q = capstep_test::random_leg_q<S>(rng);
    q[leg::knee] = S(0);
    kin::FramePoses<S, 8> poses;
    REQUIRE(kin::forward_kinematics(tree, q, poses) == Status::ok);
    const kin::Transform<S> target = poses.root_from_frame[frames.sole];
    const S t = params.thigh_length, s = params.shin_length;
    const kin::Vector3<S> ankle_in_hip =
        target.translation - target.rotation * params.sole_for(side) - params.hip_for(side);
    if (ankle_in_hip.norm() > t + s) ++beyond_stretched;
    const leg::LegIkResult<S> ik = leg::leg_ik(params, side, target);
    INFO("case " << n << " q " << q.transpose() << " |ankle - hip| - (t + s) "
                 << ankle_in_hip.norm() - (t + s) << " status " << capstep::to_string(ik.status)
                 << " reach error " << ik.reach_error);
    REQUIRE(ik.status == Status::ok);
    CHECK(ik.reach_error == S(0));
    // 1 - cos q4 = ((t + s)^2 - L^2) / (2 t s) ~ (t + s)(t + s - L) / (t s) for |t + s - L| within
    // the tolerance: q4 ~ sqrt(2 (1 - cos q4)), exactly 0 where the cosine was clamped.
    CHECK(ik.q[leg::knee] >= S(0));
    CHECK(ik.q[leg::knee] <= std::sqrt(S(2) * (t + s) * leg::reach_tolerance(t, s) / (t * s)));
    // The pose is reached up to rounding: the angles are exact to ~eps (the yaw and ankle-roll
    // split may be ill-conditioned where their axes align, but not their sum's effect), and
    // the FK of them multiplies that by levers below t + s + |hip| + |sole| < 0.5 m.
    REQUIRE(kin::forward_kinematics(tree, ik.q, poses) == Status::ok);
    const kin::Transform<S>& reached = poses.root_from_frame[frames.sole];
    CAPTURE(ik.q.transpose(), (reached.translation - target.translation).norm());
    CHECK((reached.translation - target.translation).norm() < S(64) * eps);
    CHECK(kin::rotation_log<S>(reached.rotation * target.rotation.transpose()).norm() < S(64) * eps);
  }
  // Rounding put a good share beyond the stretched length (a quarter to three quarters).
  CHECK(beyond_stretched > 100);
}

TEMPLATE_TEST_CASE("leg_ik: beyond the reach tolerance a target stays unreachable", "[leg]", float, double) {
  using S = TestType;
  const leg::LegParameters<S> params;
  const S t = params.thigh_length, s = params.shin_length;
  const S tolerance = leg::reach_tolerance(t, s);
  CHECK(tolerance == S(16) * std::numeric_limits<S>::epsilon() * (t + s));
  const kin::Vector3<S> down(S(0), S(0), S(-1));
  const auto at = [&](S length) {
    const kin::Transform<S> target{
        kin::Matrix3<S>::Identity(),
        params.hip_for(leg::Side::left) + length * down + params.sole_for(leg::Side::left)};
    return leg::leg_ik(params, leg::Side::left, target);
  };
  CHECK(at(t + s).status == Status::ok);
  const auto outside = at((t + s) * (S(1) + S(64) * std::numeric_limits<S>::epsilon()));
  CHECK(outside.status == Status::unreachable);
  CHECK(outside.reach_error > tolerance);
  CHECK(outside.q[leg::knee] == S(0));
}
