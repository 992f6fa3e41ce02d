// Prioritised DLS IK: null-space invariance, the lower task's optimum, the recursive form vs the thesis' projection.
#include <catch2/catch.hpp>

#include "ik_test_support.hpp"
#include "svd_oracle.hpp"

namespace kin = capstep::kinematics;
namespace ik = capstep::ik;
namespace leg = capstep::leg;
using capstep::Status;
using namespace capstep_test;

TEMPLATE_TEST_CASE("ik: a lower priority never changes a higher task's error to first order", "[ik]", float,
                   double) {
  using S = TestType;
  auto rng = seeded_rng(403);
  auto o = options<S>();
  o.max_step = S(1e3);  // compare raw hierarchy steps (no step-length cap)
  const S tol = is_float<S>() ? S(1e-4) : S(1e-8);
  int tested = 0;
  for (int n = 0; n < 200; ++n) {
    RandomArm<S> a(rng);
    const ArmTree<S>& arm = a.tree;
    const int tip = a.tip;
    const auto& q = a.q;
    const kin::FramePoses<S, 9>& poses = a.poses;
    const kin::Vector3<S> p_target =
        poses.root_from_frame[tip].translation + random_vector<S>(rng, -0.05, 0.05);
    ik::TaskStack<S, 7, 4> s1, s12, s123;
    const auto t1 = ik::position_task<S>(tip, 0, p_target, 0);
    const auto t2 = ik::axis_task<S>(tip, 0, kin::Vector3<S>::UnitZ(), random_unit<S>(rng), 1);
    const auto t3 = ik::posture_task<S>(2, S(0.1));
    (void)s1.add(t1);
    (void)s12.add(t1);
    (void)s12.add(t2);
    (void)s123.add(t1);
    (void)s123.add(t2);
    (void)s123.add(t3);
    s123.posture_reference = random_q<S, 7>(rng);
    // Skip configurations where a level is near singular (there the damping, by design, lets the
    // lower task leak in at order lambda^2).
    kin::Jacobian3<S, 7> J_pos_q, J_rot_q;
    (void)kin::jacobian_position(arm, poses, tip, 0, kin::Vector3<S>::Zero(), J_pos_q);
    (void)kin::jacobian_orientation(arm, poses, tip, 0, J_rot_q);
    Eigen::Matrix<S, 5, 7> J12;
    {
      ik::detail::TaskRows<S, 7> rows;
      (void)ik::detail::evaluate_task(arm, poses, t2, q, s123.posture_reference, true, rows);
      J12.template topRows<3>() = J_pos_q;
      J12.template bottomRows<2>() = rows.J.template topRows<2>();
    }
    const Eigen::Matrix<S, 5, 1> sigma12 = svd_of(J12).singular_values;
    const Eigen::Matrix<S, 3, 1> sigma1 = svd_of(J_pos_q).singular_values;
    if (sigma1[2] < S(3) * o.damping.singular_threshold || sigma12[4] < S(3) * o.damping.singular_threshold)
      continue;
    ++tested;
    ik::IkSolver<S, 7, 9> solver;
    const auto d1 = solver.step(arm, s1, q, o);
    const auto d12 = solver.step(arm, s12, q, o);
    const auto d123 = solver.step(arm, s123, q, o);
    REQUIRE(d123.status == Status::ok);
    INFO("case " << n << " q " << q.transpose());
    // Rounding in the solves grows with the condition number squared (normal equations).
    const S cond = sigma12[0] / sigma12[4];
    const S scale =
        (S(1) + d123.dq.norm()) * std::max(tol, S(100) * std::numeric_limits<S>::epsilon() * cond * cond);
    CAPTURE(cond);
    CHECK((J_pos_q * (d12.dq - d1.dq)).norm() < scale);
    CHECK((J_pos_q * (d123.dq - d1.dq)).norm() < scale);
    CHECK((J12 * (d123.dq - d12.dq)).norm() < scale);
    // ...and the lower tasks did move something (the check above is not vacuous).
    CHECK((d12.dq - d1.dq).norm() > S(10) * scale / (S(1) + d123.dq.norm()));
  }
  CHECK(tested > 60);
}

TEMPLATE_TEST_CASE("ik: the lowest task reaches its optimum in the room the higher tasks leave", "[ik]",
                   float, double) {
  using S = TestType;
  auto rng = seeded_rng(404);
  auto o = options<S>();
  o.max_iterations = 200;
  int tested = 0;
  for (int n = 0; n < 60; ++n) {
    ArmTree<S> arm;
    const int tip = build_arm(rng, arm);
    const auto q_true = random_q<S, 7>(rng, 1.5);
    kin::FramePoses<S, 9> poses;
    (void)kin::forward_kinematics(arm, q_true, poses);
    ik::TaskStack<S, 7, 4> stack;
    (void)stack.add(ik::position_task<S>(tip, 0, poses.root_from_frame[tip].translation, 0));
    (void)stack.add(
        ik::axis_task<S>(tip, 0, kin::Vector3<S>::UnitX(), poses.root_from_frame[tip].rotation.col(0), 1));
    (void)stack.add(ik::posture_task<S>(2, S(0.05)));
    stack.posture_reference = q_true + random_q<S, 7>(rng, 0.3);
    Eigen::Matrix<S, 7, 1> q = q_true + random_q<S, 7>(rng, 0.05);
    ik::IkSolver<S, 7, 9> solver;
    const auto r = solver.solve(arm, stack, q, o);
    INFO("case " << n << " status " << capstep::to_string(r.status) << " it " << r.iterations);
    if (r.status != Status::ok) continue;  // e.g. a singular pose on the way; counted below
    ++tested;
    // KKT: the posture error has no component in the null space of the higher tasks.
    kin::Jacobian3<S, 7> J_pos_q;
    (void)kin::forward_kinematics(arm, q, poses);
    (void)kin::jacobian_position(arm, poses, tip, 0, kin::Vector3<S>::Zero(), J_pos_q);
    ik::detail::TaskRows<S, 7> rows;
    (void)ik::detail::evaluate_task(arm, poses, stack.tasks[1], q, stack.posture_reference, true, rows);
    Eigen::Matrix<S, 5, 7> J12;
    J12.template topRows<3>() = J_pos_q;
    J12.template bottomRows<2>() = rows.J.template topRows<2>();
    const Eigen::Matrix<S, 7, 2> null_basis = svd_of(J12).V.rightCols(2);
    const Eigen::Matrix<S, 7, 1> posture_error = stack.posture_reference - q;
    CAPTURE(posture_error.transpose(), (null_basis.transpose() * posture_error).transpose());
    CHECK((null_basis.transpose() * posture_error).norm() <
          (is_float<S>() ? S(1e-3) : S(1e-6)) * (S(1) + posture_error.norm()));
    CHECK(r.position_error <= o.position_tolerance);
    CHECK(r.orientation_error <= o.orientation_tolerance);
  }
  CHECK(tested > 45);
}

TEMPLATE_TEST_CASE("ik: the recursive form solves the lower task better than the thesis' projection", "[ik]",
                   float, double) {
  using S = TestType;
  auto rng = seeded_rng(405);
  auto o = options<S>();
  o.max_step = S(1e3);  // compare raw hierarchy steps (no step-length cap)
  int strictly_better = 0;
  for (int n = 0; n < 200; ++n) {
    RandomArm<S> a(rng);
    const ArmTree<S>& arm = a.tree;
    const int tip = a.tip;
    const auto& q = a.q;
    const kin::FramePoses<S, 9>& poses = a.poses;
    ik::TaskStack<S, 7, 4> stack;
    (void)stack.add(ik::position_task<S>(
        tip, 0, poses.root_from_frame[tip].translation + random_vector<S>(rng, -0.03, 0.03), 0));
    (void)stack.add(ik::orientation_task<S>(
        tip, 0, random_rotation<S>(rng, 0.3) * poses.root_from_frame[tip].rotation, 1));
    ik::IkSolver<S, 7, 9> solver;
    o.hierarchy = ik::Hierarchy::recursive;
    const auto rec = solver.step(arm, stack, q, o);
    o.hierarchy = ik::Hierarchy::thesis_projection;
    const auto the = solver.step(arm, stack, q, o);
    ik::detail::TaskRows<S, 7> r1, r2;
    (void)ik::detail::evaluate_task(arm, poses, stack.tasks[0], q, stack.posture_reference, true, r1);
    (void)ik::detail::evaluate_task(arm, poses, stack.tasks[1], q, stack.posture_reference, true, r2);
    const Eigen::Matrix<S, 3, 7> J1 = r1.J.template topRows<3>(), J2 = r2.J.template topRows<3>();
    const Eigen::Matrix<S, 3, 1> e1 = r1.e.template head<3>(), e2 = r2.e.template head<3>();
    const Eigen::Matrix<S, 3, 1> sigma1 = svd_of(J1).singular_values;
    if (sigma1[2] < S(3) * o.damping.singular_threshold) continue;
    const S res_rec = (e2 - J2 * rec.dq).norm(), res_the = (e2 - J2 * the.dq).norm();
    INFO("case " << n << " recursive residual " << res_rec << " thesis residual " << res_the);
    // Both keep the first task (it is not damped here), up to rounding ~ eps cond^2...
    const S cond = sigma1[0] / sigma1[2];
    const S tol1 = (S(1) + e1.norm()) * std::max(is_float<S>() ? S(1e-5) : S(1e-9),
                                                 S(100) * std::numeric_limits<S>::epsilon() * cond * cond);
    CHECK((e1 - J1 * rec.dq).norm() < tol1);
    CHECK((e1 - J1 * the.dq).norm() < tol1);
    // ...but only the recursive form is the least-squares optimum for the second in that room.
    CHECK(res_rec <= res_the * (S(1) + S(1e-4)) + S(1e-6));
    if (res_rec < S(0.9) * res_the) ++strictly_better;
  }
  CHECK(strictly_better > 50);
}
