// Closed-form 6-DOF leg IK: FK(IK(target)) = target, IK(FK(q)) = q on the principal branch,
// unreachable targets clamp to the closest stretched pose continuously, mirror symmetry, bad
// input, allocations. FK is the tree of leg_model.hpp (an independent forward computation).
#include <algorithm>
#include <array>
#include <cmath>

#include <catch2/catch.hpp>

#include <capstep/kinematics/forward.hpp>
#include <capstep/leg/leg_ik.hpp>
#include <capstep/leg/leg_model.hpp>

#include "alloc_counter.hpp"
#include "fixtures.hpp"
#include "random.hpp"

namespace kin = capstep::kinematics;
namespace leg = capstep::leg;
using capstep::Status;
using namespace capstep_test;

namespace {

template <typename S>
leg::LegParameters<S> random_params(std::mt19937_64& rng) {
  leg::LegParameters<S> p;
  p.hip_in_root =
      kin::Vector3<S>(uniform<S>(rng, -0.02, 0.02), uniform<S>(rng, 0.02, 0.08), uniform<S>(rng, -0.05, 0.0));
  p.thigh_length = uniform<S>(rng, 0.06, 0.15);
  p.shin_length = uniform<S>(rng, 0.06, 0.15);
  p.sole_in_ankle = kin::Vector3<S>(uniform<S>(rng, -0.02, 0.02), uniform<S>(rng, -0.01, 0.01),
                                    uniform<S>(rng, -0.05, -0.02));
  return p;
}

template <typename S>
kin::Transform<S> leg_fk(const leg::LegParameters<S>& params, leg::Side side,
                         const Eigen::Matrix<S, 6, 1>& q) {
  LegTree<S> tree;
  const leg::LegFrames f = build_leg(tree, side, params);
  kin::FramePoses<S, 8> poses;
  REQUIRE(f.status == Status::ok);
  REQUIRE(kin::forward_kinematics(tree, q, poses) == Status::ok);
  return poses.root_from_frame[f.sole];
}

template <typename S>
S pose_distance(const kin::Transform<S>& a, const kin::Transform<S>& b) {
  return (a.translation - b.translation).norm() +
         kin::rotation_log<S>(a.rotation * b.rotation.transpose()).norm();
}

template <typename S>
S tol_fk() {
  return std::is_same<S, float>::value ? S(2e-5) : S(1e-11);
}

}  // namespace

TEMPLATE_TEST_CASE("leg_ik: FK(IK(target)) = target for reachable targets, stretched knee included", "[leg]",
                   float, double) {
  using S = TestType;
  auto rng = seeded_rng(301);
  for (int n = 0; n < 2000; ++n) {
    const leg::LegParameters<S> params = n % 2 ? leg::LegParameters<S>{} : random_params<S>(rng);
    const leg::Side side = n % 3 ? leg::Side::left : leg::Side::right;
    const double knee_hi = n % 4 == 0 ? 1e-3 : 2.5;
    Eigen::Matrix<S, 6, 1> q = random_leg_q<S>(rng, 0.0, knee_hi);
    if (n % 10 == 0) q[leg::knee] = S(0);
    const kin::Transform<S> target = leg_fk(params, side, q);
    const leg::LegIkResult<S> ik = leg::leg_ik(params, side, target);
    INFO("case " << n << " q " << q.transpose() << " ik " << ik.q.transpose() << " status "
                 << capstep::to_string(ik.status));
    // At the exact stretched knee, rounding may put the target a hair out of reach.
    if (q[leg::knee] > S(1e-3)) REQUIRE(ik.status == Status::ok);
    CHECK(ik.reach_error < S(1e3) * std::numeric_limits<S>::epsilon());
    CHECK(pose_distance(leg_fk(params, side, ik.q), target) < S(20) * tol_fk<S>());
  }
}

TEMPLATE_TEST_CASE("leg_ik: IK(FK(q)) = q on the principal branch", "[leg]", float, double) {
  using S = TestType;
  auto rng = seeded_rng(302);
  const S tol = std::is_same<S, float>::value ? S(2e-3) : S(1e-8);
  for (int n = 0; n < 2000; ++n) {
    const leg::LegParameters<S> params = n % 2 ? leg::LegParameters<S>{} : random_params<S>(rng);
    const leg::Side side = n % 2 ? leg::Side::left : leg::Side::right;
    const Eigen::Matrix<S, 6, 1> q = random_leg_q<S>(rng, 0.05, 2.5);
    const leg::LegIkResult<S> ik = leg::leg_ik(params, side, leg_fk(params, side, q));
    INFO("case " << n << " q " << q.transpose() << " ik " << ik.q.transpose());
    REQUIRE(ik.status == Status::ok);
    CHECK((ik.q - q).cwiseAbs().maxCoeff() < tol);
  }
}

// LegIkResult::sin_cos come from the solve's terms (atan2 arguments over their norm, the knee's
// cosine), not from libm: each within 4 eps of std::sin / std::cos of q (the roundings of the
// norm and the division, and atan2's and sin's own in the libm value; measured at most 2.5 eps
// in float, 2 in double), and FK with them within the FK tolerance of FK of q.
TEMPLATE_TEST_CASE("leg_ik: sin_cos are the sine and cosine of q, and FK with them is FK of q", "[leg]",
                   float, double) {
  using S = TestType;
  auto rng = seeded_rng(307);
  const S eps = std::numeric_limits<S>::epsilon();
  S worst = S(0);
  for (int n = 0; n < 4000; ++n) {
    const leg::LegParameters<S> params = n % 2 ? leg::LegParameters<S>{} : random_params<S>(rng);
    const leg::Side side = n % 3 ? leg::Side::left : leg::Side::right;
    Eigen::Matrix<S, 6, 1> q = random_leg_q<S>(rng, 0.0, 2.5);
    if (n % 10 == 0) q[leg::knee] = S(0);
    kin::Transform<S> target = leg_fk(params, side, q);
    if (n % 7 == 0) target.translation += S(0.05) * kin::Vector3<S>(0, 0, -1);  // out of reach
    const leg::LegIkResult<S> ik = leg::leg_ik(params, side, target);
    REQUIRE((ik.status == Status::ok || ik.status == Status::unreachable));
    LegTree<S> tree;
    const leg::LegFrames f = build_leg(tree, side, params);
    std::array<capstep::detail::SineCosine<S>, 6> sc;
    for (int k = 0; k < 6; ++k) {
      sc[k] = ik.sin_cos[k];
      INFO("case " << n << " joint " << k << " q " << ik.q[k]);
      const S err =
          std::max(std::abs(sc[k].sin - std::sin(ik.q[k])), std::abs(sc[k].cos - std::cos(ik.q[k])));
      worst = std::max(worst, err);
      CHECK(err < S(4) * eps);
    }
    kin::FramePoses<S, 8> given, computed;
    REQUIRE(kin::forward_kinematics(tree, ik.q, sc, given) == Status::ok);
    REQUIRE(kin::forward_kinematics(tree, ik.q, computed) == Status::ok);
    CHECK(pose_distance(given.root_from_frame[f.sole], computed.root_from_frame[f.sole]) < tol_fk<S>());
  }
  INFO("worst |sin_cos - libm| " << worst / eps << " eps");
  CHECK(worst > S(0));
}

TEMPLATE_TEST_CASE("leg_ik: unreachable targets end at the closest stretched pose, continuously", "[leg]",
                   float, double) {
  using S = TestType;
  auto rng = seeded_rng(303);
  const leg::LegParameters<S> params;
  const S reach = params.thigh_length + params.shin_length;
  const S tol = std::is_same<S, float>::value ? S(1e-5) : S(1e-12);
  for (int n = 0; n < 500; ++n) {
    const leg::Side side = n % 2 ? leg::Side::left : leg::Side::right;
    const kin::Matrix3<S> R = random_rotation<S>(rng, 0.6);
    const kin::Vector3<S> dir =
        (kin::Vector3<S>(uniform<S>(rng, -0.5, 0.5), uniform<S>(rng, -0.5, 0.5), S(-1))).normalized();
    const S beyond = uniform<S>(rng, 1e-4, 0.1);
    const kin::Vector3<S> hip = params.hip_for(side);
    const kin::Vector3<S> ankle_target = hip + (reach + beyond) * dir;
    const kin::Transform<S> target{R, ankle_target + R * params.sole_for(side)};
    const leg::LegIkResult<S> ik = leg::leg_ik(params, side, target);
    INFO("case " << n << " beyond " << beyond << " ik " << ik.q.transpose());
    REQUIRE(ik.status == Status::unreachable);
    REQUIRE(ik.q.allFinite());
    CHECK(ik.q[leg::knee] == S(0));
    CHECK(ik.reach_error == Approx(beyond).margin(10 * tol));
    const kin::Transform<S> reached = leg_fk(params, side, ik.q);
    // Orientation exact; ankle at the reachable point nearest to the target ankle.
    CHECK(kin::rotation_log<S>(reached.rotation * R.transpose()).norm() < S(10) * tol);
    const kin::Vector3<S> ankle = reached.translation - reached.rotation * params.sole_for(side);
    CHECK((ankle - (hip + reach * dir)).norm() < S(10) * tol);
    // Continuity across the reach boundary: just inside and just outside give nearly the same q.
    const S h = std::is_same<S, float>::value ? S(1e-4) : S(1e-8);
    const kin::Transform<S> inside{R, hip + (reach - h) * dir + R * params.sole_for(side)};
    const kin::Transform<S> outside{R, hip + (reach + h) * dir + R * params.sole_for(side)};
    const auto qi = leg::leg_ik(params, side, inside), qo = leg::leg_ik(params, side, outside);
    CHECK(qi.status == Status::ok);
    CHECK(qo.status == Status::unreachable);
    // The knee is sqrt-sensitive at the boundary (acos near 1): |dq| ~ sqrt(2h / (t s / L)).
    CHECK((qi.q - qo.q).cwiseAbs().maxCoeff() <
          S(4) * std::sqrt(h * reach / (params.thigh_length * params.shin_length)));
  }
  // Too close to the hip for unequal thigh and shin: folded knee, status unreachable.
  leg::LegParameters<S> unequal;
  unequal.shin_length = S(0.05);
  const kin::Transform<S> close{
      kin::Matrix3<S>::Identity(),
      unequal.hip_for(leg::Side::left) + kin::Vector3<S>(0, 0, S(-0.01)) + unequal.sole_for(leg::Side::left)};
  const auto folded = leg::leg_ik(unequal, leg::Side::left, close);
  CHECK(folded.status == Status::unreachable);
  CHECK(folded.q[leg::knee] == Approx(S(3.14159265358979)).margin(1e-5));
  CHECK(folded.q.allFinite());
}

TEMPLATE_TEST_CASE("leg_ik: left and right legs are mirror images", "[leg]", float, double) {
  using S = TestType;
  auto rng = seeded_rng(304);
  const S tol = std::is_same<S, float>::value ? S(1e-4) : S(1e-10);
  const kin::Matrix3<S> M = kin::Vector3<S>(1, -1, 1).asDiagonal();
  for (int n = 0; n < 500; ++n) {
    const leg::LegParameters<S> params = random_params<S>(rng);
    const kin::Transform<S> left_target = leg_fk(params, leg::Side::left, random_leg_q<S>(rng, 0.05, 2.0));
    const kin::Transform<S> right_target{M * left_target.rotation * M, M * left_target.translation};
    const auto l = leg::leg_ik(params, leg::Side::left, left_target);
    const auto r = leg::leg_ik(params, leg::Side::right, right_target);
    Eigen::Matrix<S, 6, 1> mirrored = l.q;
    mirrored[leg::hip_yaw] = -mirrored[leg::hip_yaw];
    mirrored[leg::hip_roll] = -mirrored[leg::hip_roll];
    mirrored[leg::ankle_roll] = -mirrored[leg::ankle_roll];
    INFO("case " << n << " left " << l.q.transpose() << " right " << r.q.transpose());
    CHECK((r.q - mirrored).cwiseAbs().maxCoeff() < tol);
  }
}

TEMPLATE_TEST_CASE("leg_ik: bad input and parameters give a status and finite angles", "[leg]", float,
                   double) {
  using S = TestType;
  const leg::LegParameters<S> params;
  kin::Transform<S> target = kin::translation<S>(0, S(0.037), S(-0.2));
  target.translation.z() = std::numeric_limits<S>::quiet_NaN();
  auto r = leg::leg_ik(params, leg::Side::left, target);
  CHECK(r.status == Status::invalid_input);
  CHECK(r.q.allFinite());
  target.translation.z() = S(-0.2);
  target.rotation(1, 1) = std::numeric_limits<S>::infinity();
  CHECK(leg::leg_ik(params, leg::Side::left, target).status == Status::invalid_input);
  leg::LegParameters<S> bad;
  bad.thigh_length = S(0);
  r = leg::leg_ik(bad, leg::Side::left, kin::translation<S>(0, 0, S(-0.2)));
  CHECK(r.status == Status::invalid_parameter);
  CHECK(r.q.allFinite());
  // The ankle exactly at the hip (degenerate directions): finite, unreachable.
  const kin::Transform<S> at_hip =
      kin::translation<S>(params.hip_for(leg::Side::left) + params.sole_for(leg::Side::left));
  r = leg::leg_ik(params, leg::Side::left, at_hip);
  CHECK(r.q.allFinite());
  CHECK(r.status == Status::ok);  // thigh == shin: folding the knee fully reaches the hip
}

TEMPLATE_TEST_CASE("leg_ik: never allocates", "[leg][alloc]", float, double) {
  using S = TestType;
  const leg::LegParameters<S> params;
  const kin::Transform<S> target{kin::rotation_rpy<S>(S(0.1), S(-0.2), S(0.3)),
                                 kin::Vector3<S>(S(0.02), S(0.05), S(-0.2))};
  leg::LegIkResult<S> r{};
  const std::size_t n = count_allocations([&] { r = leg::leg_ik(params, leg::Side::left, target); });
  CHECK(n == 0);
  CHECK(r.status == Status::ok);
}
