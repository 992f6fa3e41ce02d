// Prioritised DLS IK: FK(IK(target)) = target, numeric = analytic leg IK, thesis 5.1.2's example.
#include <catch2/catch.hpp>

#include <capstep/leg/leg_ik.hpp>

#include "ik_test_support.hpp"
#include "svd_oracle.hpp"

namespace kin = capstep::kinematics;
namespace ik = capstep::ik;
namespace leg = capstep::leg;
using capstep::Status;
using namespace capstep_test;

TEMPLATE_TEST_CASE("ik: FK(IK(target)) = target and numeric IK = analytic leg IK", "[ik]", float, double) {
  using S = TestType;
  auto rng = seeded_rng(402);
  for (const leg::Side side : {leg::Side::left, leg::Side::right}) {
    Leg<S> model(side);
    LegSolver<S> solver;
    const auto o = options<S>();
    int total_iterations = 0, cold_failures = 0;
    for (int n = 0; n < 300; ++n) {
      const Eigen::Matrix<S, 6, 1> q_true =
          random_leg_q<S>(rng, n % 5 == 0 ? 0.0 : 0.1, n % 5 == 0 ? 0.05 : 2.0);
      const kin::Transform<S> target = model.sole(q_true);
      LegStack<S> stack;
      REQUIRE(stack.add(ik::pose_task<S>(model.frames.sole, 0, target)) == Status::ok);
      // Warm start: the target's solution plus noise, as from the previous cycle; or neutral.
      Eigen::Matrix<S, 6, 1> q = n % 2 ? noisy(rng, q_true, 0.1) : neutral_leg<S>();
      const Eigen::Matrix<S, 6, 1> q_start = q;
      const ik::IkResult<S> r = solver.solve(model.tree, stack, q, o);
      const kin::Transform<S> reached = model.sole(q);
      INFO("case " << n << " q_true " << q_true.transpose() << " start " << q_start.transpose() << " q "
                   << q.transpose() << " status " << capstep::to_string(r.status) << " iterations "
                   << r.iterations);
      // Newton-type IK converges locally: from a neutral pose far from an extreme target it may
      // end in a local minimum against the limits (counted below); from a warm start it must not.
      if (n % 2 == 0 && r.status != Status::ok) {
        ++cold_failures;
        continue;
      }
      REQUIRE(r.status == Status::ok);
      CHECK((reached.translation - target.translation).norm() <= o.position_tolerance);
      CHECK(kin::rotation_log<S>(target.rotation * reached.rotation.transpose()).norm() <=
            o.orientation_tolerance);
      // Same solution in joint space, up to what the task tolerance allows: |dq| <= |dx| / sigma_min.
      const leg::LegIkResult<S> analytic = leg::leg_ik(leg::LegParameters<S>{}, side, target);
      kin::FramePoses<S, 8> poses;
      (void)kin::forward_kinematics(model.tree, analytic.q, poses);
      kin::PoseJacobian<S, 6> J;
      (void)kin::jacobian_pose(model.tree, poses, model.frames.sole, 0, kin::Vector3<S>::Zero(), J);
      const S sigma_min = svd_of(J).singular_values[5];
      const S task_error = (reached.translation - target.translation).norm() +
                           kin::rotation_log<S>(target.rotation * reached.rotation.transpose()).norm();
      CAPTURE(sigma_min, task_error);
      CHECK((analytic.q - q).norm() < S(2) * task_error / sigma_min + (is_float<S>() ? S(1e-3) : S(1e-9)));
      total_iterations += r.iterations;
    }
    CHECK(total_iterations < 300 * 12);  // a handful of iterations per solve on average
    CHECK(cold_failures <= 3);           // of 150 cold starts
  }
}

TEMPLATE_TEST_CASE(
    "ik: thesis 5.1.2 - moving the root sideways over the foot with the torso kept - hip and ankle roll "
    "share",
    "[ik]", float, double) {
  using S = TestType;
  Leg<S> model(leg::Side::left);
  const Eigen::Matrix<S, 6, 1> q0 = neutral_leg<S>();
  kin::FramePoses<S, 8> poses;
  (void)kin::forward_kinematics(model.tree, q0, poses);
  // The root seen from the support foot (the thesis' inverted chain), moved 2 cm to the left.
  const kin::Transform<S> sole_from_root = kin::relative_pose(poses, model.frames.sole, 0).a_from_b;
  kin::Transform<S> moved = sole_from_root;
  moved.translation.y() += S(0.02);
  auto o = options<S>();
  LegSolver<S> solver;
  // Batch task: position and the torso's orientation (what a human does).
  LegStack<S> batch;
  (void)batch.add(ik::pose_task<S>(0, model.frames.sole, moved));
  Eigen::Matrix<S, 6, 1> q = q0;
  const auto r = solver.solve(model.tree, batch, q, o);
  REQUIRE(r.status == Status::ok);
  INFO("batch q " << q.transpose());
  CHECK(std::abs(q[leg::hip_roll]) > S(0.05));
  CHECK(q[leg::hip_roll] == Approx(-q[leg::ankle_roll]).margin(1e-4));  // the leg tilts as a parallelogram
  // Position only: the "lazy" answer the thesis saw (figure 5.1a) - correct, but the torso tilts.
  LegStack<S> lazy;
  (void)lazy.add(ik::position_task<S>(0, model.frames.sole, moved.translation));
  Eigen::Matrix<S, 6, 1> q_lazy = q0;
  const auto r_lazy = solver.solve(model.tree, lazy, q_lazy, o);
  REQUIRE(r_lazy.status == Status::ok);
  (void)kin::forward_kinematics(model.tree, q_lazy, poses);
  const kin::Transform<S> lazy_pose = kin::relative_pose(poses, model.frames.sole, 0).a_from_b;
  INFO("lazy q " << q_lazy.transpose());
  CHECK(kin::rotation_log<S>(lazy_pose.rotation * sole_from_root.rotation.transpose()).norm() > S(0.02));
  CHECK(std::abs(q_lazy[leg::hip_roll] + q_lazy[leg::ankle_roll]) > S(0.02));
}
