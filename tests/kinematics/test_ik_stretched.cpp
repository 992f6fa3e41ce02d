// Prioritised DLS IK: stretched knees, the knee stranded on its limit, unreachable targets.
#include <catch2/catch.hpp>

#include "ik_test_support.hpp"

namespace kin = capstep::kinematics;
namespace ik = capstep::ik;
namespace leg = capstep::leg;
using capstep::Status;
using namespace capstep_test;

TEMPLATE_TEST_CASE("ik: stretched-knee targets converge without oscillation and outputs stay finite", "[ik]",
                   float, double) {
  using S = TestType;
  auto rng = seeded_rng(406);
  Leg<S> model;
  LegSolver<S> solver;
  const auto o = options<S>();
  for (int n = 0; n < 100; ++n) {
    Eigen::Matrix<S, 6, 1> q_true = random_leg_q<S>(rng, 0.0, 0.03);
    if (n % 4 == 0) q_true[leg::knee] = S(0);
    const kin::Transform<S> target = model.sole(q_true);
    LegStack<S> stack;
    (void)stack.add(ik::pose_task<S>(model.frames.sole, 0, target));
    // Warm starts as from a previous cycle: within the limits, knee bent by up to 0.1 rad more.
    Eigen::Matrix<S, 6, 1> start = n % 2 ? noisy(rng, q_true, 0.1) : neutral_leg<S>();
    start[leg::knee] = q_true[leg::knee] + uniform<S>(rng, 0.0, 0.1);
    Eigen::Matrix<S, 6, 1> q = start;
    const auto r = solver.solve(model.tree, stack, q, o);
    INFO("case " << n << " q_true " << q_true.transpose() << " start " << start.transpose() << " q "
                 << q.transpose() << " status " << capstep::to_string(r.status) << " it " << r.iterations);
    REQUIRE(q.allFinite());
    CHECK(r.status == Status::ok);
    CHECK(r.iterations <= 25);
    // No oscillation: the knee never goes through its limit and the error never grows between
    // iterations - except once, when a knee stranded on its (singular) limit is moved off it
    // (SolveOptions::limit_escape).
    S previous = std::numeric_limits<S>::max();
    int increases = 0;
    for (int k = 0; k <= r.iterations; ++k) {
      ik::SolveOptions<S> ok = o;
      ok.max_iterations = k;
      Eigen::Matrix<S, 6, 1> qk = start;
      const auto rk = solver.solve(model.tree, stack, qk, ok);
      const S err = rk.position_error + S(0.1) * rk.orientation_error;
      CAPTURE(k, err, previous);
      CHECK(qk[leg::knee] >= S(0));
      if (err > previous * S(1.01) + o.position_tolerance) ++increases;
      previous = err;
    }
    CHECK(increases <= 1);
  }
}

TEMPLATE_TEST_CASE("ik: from the stretched knee at its limit a target that needs a bent knee is reached",
                   "[ik]", float, double) {
  using S = TestType;
  auto rng = seeded_rng(411);
  Leg<S> model;
  LegSolver<S> solver;
  const auto o = options<S>();
  for (int n = 0; n < 100; ++n) {
    const Eigen::Matrix<S, 6, 1> q_true = random_leg_q<S>(rng, 0.01, 0.6);
    LegStack<S> stack;
    (void)stack.add(ik::pose_task<S>(model.frames.sole, 0, model.sole(q_true)));
    Eigen::Matrix<S, 6, 1> q = noisy(rng, q_true, 0.05);
    q[leg::knee] = S(n % 2 ? 0 : -0.05);  // on the limit, or outside it (clamped to it)
    const auto r = solver.solve(model.tree, stack, q, o);
    INFO("case " << n << " q_true " << q_true.transpose() << " q " << q.transpose() << " it "
                 << r.iterations);
    CHECK(r.status == Status::ok);
    CHECK(r.position_error <= o.position_tolerance);
    CHECK(r.orientation_error <= o.orientation_tolerance);
  }
}

TEMPLATE_TEST_CASE("ik: unreachable targets end at the closest pose with status unreachable", "[ik]", float,
                   double) {
  using S = TestType;
  auto rng = seeded_rng(407);
  Leg<S> model;
  LegSolver<S> solver;
  auto o = options<S>();
  o.max_iterations = 100;
  const leg::LegParameters<S> params;
  for (int n = 0; n < 60; ++n) {
    const kin::Vector3<S> dir =
        kin::Vector3<S>(uniform<S>(rng, -0.4, 0.4), uniform<S>(rng, -0.4, 0.4), S(-1)).normalized();
    const S beyond = uniform<S>(rng, 0.005, 0.08);
    const kin::Matrix3<S> R = random_rotation<S>(rng, 0.3);
    const kin::Vector3<S> ankle =
        params.hip_for(leg::Side::left) + (params.thigh_length + params.shin_length + beyond) * dir;
    const kin::Transform<S> target{R, ankle + R * params.sole_for(leg::Side::left)};
    LegStack<S> stack;
    (void)stack.add(ik::position_task<S>(model.frames.sole, 0, target.translation));
    Eigen::Matrix<S, 6, 1> q = neutral_leg<S>();
    const auto r = solver.solve(model.tree, stack, q, o);
    INFO("case " << n << " beyond " << beyond << " q " << q.transpose() << " status "
                 << capstep::to_string(r.status) << " it " << r.iterations);
    REQUIRE(q.allFinite());
    CHECK(r.status == Status::unreachable);
    // Stretched: up to the knee angle whose length change c q^2 / 2 (c = t s / (t + s)) the
    // Scalar cannot resolve on a 0.2 m leg.
    const S c = params.thigh_length * params.shin_length / (params.thigh_length + params.shin_length);
    CHECK(q[leg::knee] <
          std::max(S(1e-3), std::sqrt(S(2) * S(64) * std::numeric_limits<S>::epsilon() * S(0.2) / c)));
    // The closest pose: the sole as near to the target as the stretched leg allows, i.e. the
    // distance is the analytic reach error up to the sole offset's lever.
    const S distance = (model.sole(q).translation - target.translation).norm();
    CHECK(distance == Approx(r.position_error).margin(1e-6));
    CHECK(distance <= beyond + S(1e-4));
    // Stationary: the least-squares gradient J^T e vanishes in the free joints.
    kin::FramePoses<S, 8> poses;
    (void)kin::forward_kinematics(model.tree, q, poses);
    kin::Jacobian3<S, 6> J_pos_q;
    (void)kin::jacobian_position(model.tree, poses, model.frames.sole, 0, kin::Vector3<S>::Zero(), J_pos_q);
    Eigen::Matrix<S, 6, 1> gradient =
        J_pos_q.transpose() * (target.translation - poses.root_from_frame[model.frames.sole].translation);
    gradient[leg::knee] = 0;  // at its limit
    // The stop rule (relative progress < 1e-9 of |e|^2 ~ 1e-3 m^2, curvature ~ sigma^2 ~ 1e-2 m^2)
    // leaves |J^T e| ~ sqrt(1e-12 * 1e-2) ~ 1e-7 m^2.
    CHECK(gradient.cwiseAbs().maxCoeff() < (is_float<S>() ? S(1e-5) : S(1e-6)));
  }
}
