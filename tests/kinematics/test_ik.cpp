// Prioritised DLS IK: the DLS step against an SVD oracle, FK(IK(target)) = target, analytic leg
// IK = numeric IK, null-space invariance, the lower task's optimum, the recursive form vs the
// thesis' projection, thesis 5.1.2's example, stretched knees, unreachable targets, joint
// limits, CoM and foot-to-foot tasks, bad input, allocations.
#include <catch2/catch.hpp>

#include <Eigen/SVD>

#include <capstep/ik/dls.hpp>
#include <capstep/ik/solver.hpp>
#include <capstep/ik/task.hpp>
#include <capstep/kinematics/com.hpp>
#include <capstep/leg/leg_ik.hpp>

#include "alloc_counter.hpp"
#include "fixtures.hpp"
#include "ik_fixtures.hpp"
#include "random.hpp"

namespace kin = capstep::kinematics;
namespace ik = capstep::ik;
namespace leg = capstep::leg;
using capstep::Status;
using namespace capstep_test;

namespace {

template <typename S>
bool is_float() { return std::is_same<S, float>::value; }

/// Numeric tolerances the solver is asked for, per Scalar (float cannot resolve 1e-6 m on a
/// 0.2 m leg to spare: its FK rounding alone is ~3e-8 m, so float gets 10x looser targets).
template <typename S>
ik::SolveOptions<S> options() {
  ik::SolveOptions<S> o;
  if (is_float<S>()) {
    o.position_tolerance = S(1e-5);
    o.orientation_tolerance = S(1e-4);
    o.step_tolerance = S(1e-6);
  }
  return o;
}

template <typename S>
using LegSolver = ik::IkSolver<S, 6, 8>;
template <typename S>
using LegStack = ik::TaskStack<S, 6, 4>;

template <typename S>
struct Leg {
  LegTree<S> tree;
  leg::LegFrames frames;
  explicit Leg(leg::Side side = leg::Side::left) : frames(build_leg(tree, side)) { set_leg_limits(tree, 0); }
  kin::Transform<S> sole(const Eigen::Matrix<S, 6, 1>& q) const {
    kin::FramePoses<S, 8> poses;
    (void)kin::forward_kinematics(tree, q, poses);
    return poses.root_from_frame[frames.sole];
  }
};

template <typename S>
Eigen::Matrix<S, 6, 1> noisy(std::mt19937_64& rng, Eigen::Matrix<S, 6, 1> q, double amplitude) {
  for (int j = 0; j < 6; ++j) q[j] += uniform<S>(rng, -amplitude, amplitude);
  return q;
}

template <typename S>
Eigen::Matrix<S, 6, 1> neutral_leg() {
  Eigen::Matrix<S, 6, 1> q;
  q << S(0), S(0), S(-0.4), S(0.8), S(-0.4), S(0);
  return q;
}

/// A random 7-joint arm at a random configuration, with its poses there.
template <typename S>
struct RandomArm {
  ArmTree<S> tree;
  int tip;
  Eigen::Matrix<S, 7, 1> q;
  kin::FramePoses<S, 9> poses;
  explicit RandomArm(std::mt19937_64& rng) : tip(build_arm(rng, tree)), q(random_q<S, 7>(rng)) {
    (void)kin::forward_kinematics(tree, q, poses);
  }
};

}  // namespace

TEMPLATE_TEST_CASE("dls_step equals the SVD form sum sigma/(sigma^2+lambda^2) u^T e v with the rule damping", "[ik]", float, double) {
  using S = TestType;
  auto rng = seeded_rng(401);
  const ik::DampingParameters<S> p;
  const S tol = is_float<S>() ? S(2e-3) : S(1e-9);
  int damped = 0;
  for (int n = 0; n < 400; ++n) {
    Eigen::Matrix<S, 6, 6> J;
    for (int i = 0; i < 36; ++i) J.data()[i] = uniform<S>(rng, -0.2, 0.2);
    // Make it near singular in a third of the cases: shrink one singular value.
    Eigen::JacobiSVD<Eigen::Matrix<S, 6, 6>> svd0(J, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix<S, 6, 1> sv = svd0.singularValues();
    if (n % 3 == 0) sv[5] = S(std::pow(10.0, uniform<double>(rng, -6, -2.2)));
    J = svd0.matrixU() * sv.asDiagonal() * svd0.matrixV().transpose();
    Eigen::Matrix<S, 6, 1> e;
    for (int i = 0; i < 6; ++i) e[i] = uniform<S>(rng, -0.05, 0.05);
    const auto step = ik::dls_step(J, e, p);
    REQUIRE(step.status == Status::ok);
    Eigen::JacobiSVD<Eigen::Matrix<S, 6, 6>> svd(J, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const S lambda2 = step.damping * step.damping;
    Eigen::Matrix<S, 6, 1> oracle = Eigen::Matrix<S, 6, 1>::Zero();
    for (int i = 0; i < 6; ++i) {
      const S s = svd.singularValues()[i];
      oracle += (s / (s * s + lambda2)) * svd.matrixU().col(i).dot(e) * svd.matrixV().col(i);
    }
    const S sigma_min = svd.singularValues()[5];
    INFO("case " << n << " sigma_min " << sigma_min << " estimate " << step.sigma_min << " lambda " << step.damping);
    CHECK((step.dq - oracle).norm() <= tol * (S(1) + oracle.norm()));
    // The factorisation carries a tiny shift (dls.hpp): sigma below sqrt(shift) is not resolved,
    // and an undamped step still has lambda^2 = shift.
    const S shift = S(1e-9) * p.singular_threshold * p.singular_threshold +
                    std::numeric_limits<S>::epsilon() * (J * J.transpose()).trace();
    // The estimate is an upper bound, tight when sigma_min is well separated.
    if (sigma_min * sigma_min > S(100) * shift) CHECK(step.sigma_min >= sigma_min * (S(1) - S(1e-3)));
    if (sigma_min < S(0.1) * svd.singularValues()[4] && sigma_min * sigma_min > S(100) * shift) {
      CHECK(step.sigma_min == Approx(sigma_min).epsilon(0.02));
    }
    if (sigma_min > S(1.5) * p.singular_threshold) CHECK(lambda2 <= shift * S(1.0001));
    if (step.sigma_min < p.singular_threshold) {
      ++damped;
      const S bound = std::min(p.max_damping * p.max_damping, p.residual_gain * e.norm());
      CHECK(lambda2 == Approx(bound * (S(1) - step.sigma_min * step.sigma_min /
                                                     (p.singular_threshold * p.singular_threshold))).epsilon(1e-3));
    }
  }
  CHECK(damped > 50);  // the damped branch was exercised
  Eigen::Matrix<S, 3, 4> J = Eigen::Matrix<S, 3, 4>::Ones();
  J(0, 0) = std::numeric_limits<S>::quiet_NaN();
  const auto bad = ik::dls_step(J, Eigen::Matrix<S, 3, 1>::Ones().eval());
  CHECK(bad.status == Status::invalid_input);
  CHECK(bad.dq.allFinite());
}

TEMPLATE_TEST_CASE("ik: FK(IK(target)) = target and numeric IK = analytic leg IK", "[ik]", float, double) {
  using S = TestType;
  auto rng = seeded_rng(402);
  for (const leg::Side side : {leg::Side::left, leg::Side::right}) {
    Leg<S> model(side);
    LegSolver<S> solver;
    const auto o = options<S>();
    int total_iterations = 0, cold_failures = 0;
    for (int n = 0; n < 300; ++n) {
      const Eigen::Matrix<S, 6, 1> q_true = random_leg_q<S>(rng, n % 5 == 0 ? 0.0 : 0.1, n % 5 == 0 ? 0.05 : 2.0);
      const kin::Transform<S> target = model.sole(q_true);
      LegStack<S> stack;
      REQUIRE(stack.add(ik::pose_task<S>(model.frames.sole, 0, target)) == Status::ok);
      // Warm start: the target's solution plus noise, as from the previous cycle; or neutral.
      Eigen::Matrix<S, 6, 1> q = n % 2 ? noisy(rng, q_true, 0.1) : neutral_leg<S>();
      const Eigen::Matrix<S, 6, 1> q_start = q;
      const ik::IkResult<S> r = solver.solve(model.tree, stack, q, o);
      const kin::Transform<S> reached = model.sole(q);
      INFO("case " << n << " q_true " << q_true.transpose() << " start " << q_start.transpose() << " q " << q.transpose()
                   << " status " << capstep::to_string(r.status) << " iterations " << r.iterations);
      // Newton-type IK converges locally: from a neutral pose far from an extreme target it may
      // end in a local minimum against the limits (counted below); from a warm start it must not.
      if (n % 2 == 0 && r.status != Status::ok) {
        ++cold_failures;
        continue;
      }
      REQUIRE(r.status == Status::ok);
      CHECK((reached.translation - target.translation).norm() <= o.position_tolerance);
      CHECK(kin::rotation_log<S>(target.rotation * reached.rotation.transpose()).norm() <= o.orientation_tolerance);
      // Same solution in joint space, up to what the task tolerance allows: |dq| <= |dx| / sigma_min.
      const leg::LegIkResult<S> analytic = leg::leg_ik(leg::LegParameters<S>{}, side, target);
      kin::FramePoses<S, 8> poses;
      (void)kin::forward_kinematics(model.tree, analytic.q, poses);
      kin::PoseJacobian<S, 6> J;
      (void)kin::jacobian_pose(model.tree, poses, model.frames.sole, 0, kin::Vector3<S>::Zero(), J);
      const S sigma_min = Eigen::JacobiSVD<kin::PoseJacobian<S, 6>>(J).singularValues()[5];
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

TEMPLATE_TEST_CASE("ik: a lower priority never changes a higher task's error to first order", "[ik]", float, double) {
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
    const kin::Vector3<S> p_target = poses.root_from_frame[tip].translation + random_vector<S>(rng, -0.05, 0.05);
    ik::TaskStack<S, 7, 4> s1, s12, s123;
    const auto t1 = ik::position_task<S>(tip, 0, p_target, 0);
    const auto t2 = ik::axis_task<S>(tip, 0, kin::Vector3<S>::UnitZ(), random_unit<S>(rng), 1);
    const auto t3 = ik::posture_task<S>(2, S(0.1));
    (void)s1.add(t1);
    (void)s12.add(t1); (void)s12.add(t2);
    (void)s123.add(t1); (void)s123.add(t2); (void)s123.add(t3);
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
    Eigen::JacobiSVD<Eigen::Matrix<S, 5, 7>> svd12(J12);
    Eigen::JacobiSVD<Eigen::Matrix<S, 3, 7>> svd1(J_pos_q);
    if (svd1.singularValues()[2] < S(3) * o.damping.singular_threshold ||
        svd12.singularValues()[4] < S(3) * o.damping.singular_threshold) continue;
    ++tested;
    ik::IkSolver<S, 7, 9> solver;
    const auto d1 = solver.step(arm, s1, q, o);
    const auto d12 = solver.step(arm, s12, q, o);
    const auto d123 = solver.step(arm, s123, q, o);
    REQUIRE(d123.status == Status::ok);
    INFO("case " << n << " q " << q.transpose());
    // Rounding in the solves grows with the condition number squared (normal equations).
    const S cond = svd12.singularValues()[0] / svd12.singularValues()[4];
    const S scale = (S(1) + d123.dq.norm()) * std::max(tol, S(100) * std::numeric_limits<S>::epsilon() * cond * cond);
    CAPTURE(cond);
    CHECK((J_pos_q * (d12.dq - d1.dq)).norm() < scale);
    CHECK((J_pos_q * (d123.dq - d1.dq)).norm() < scale);
    CHECK((J12 * (d123.dq - d12.dq)).norm() < scale);
    // ...and the lower tasks did move something (the check above is not vacuous).
    CHECK((d12.dq - d1.dq).norm() > S(10) * scale / (S(1) + d123.dq.norm()));
  }
  CHECK(tested > 60);
}

TEMPLATE_TEST_CASE("ik: the lowest task reaches its optimum in the room the higher tasks leave", "[ik]", float, double) {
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
    (void)stack.add(ik::axis_task<S>(tip, 0, kin::Vector3<S>::UnitX(), poses.root_from_frame[tip].rotation.col(0), 1));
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
    Eigen::JacobiSVD<Eigen::Matrix<S, 5, 7>> svd(J12, Eigen::ComputeFullV);
    const Eigen::Matrix<S, 7, 2> null_basis = svd.matrixV().template rightCols<2>();
    const Eigen::Matrix<S, 7, 1> posture_error = stack.posture_reference - q;
    CAPTURE(posture_error.transpose(), (null_basis.transpose() * posture_error).transpose());
    CHECK((null_basis.transpose() * posture_error).norm() < (is_float<S>() ? S(1e-3) : S(1e-6)) * (S(1) + posture_error.norm()));
    CHECK(r.position_error <= o.position_tolerance);
    CHECK(r.orientation_error <= o.orientation_tolerance);
  }
  CHECK(tested > 45);
}

TEMPLATE_TEST_CASE("ik: the recursive form solves the lower task better than the thesis' projection", "[ik]", float, double) {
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
    (void)stack.add(ik::position_task<S>(tip, 0, poses.root_from_frame[tip].translation + random_vector<S>(rng, -0.03, 0.03), 0));
    (void)stack.add(ik::orientation_task<S>(tip, 0, random_rotation<S>(rng, 0.3) * poses.root_from_frame[tip].rotation, 1));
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
    Eigen::JacobiSVD<Eigen::Matrix<S, 3, 7>> svd1(J1);
    if (svd1.singularValues()[2] < S(3) * o.damping.singular_threshold) continue;
    const S res_rec = (e2 - J2 * rec.dq).norm(), res_the = (e2 - J2 * the.dq).norm();
    INFO("case " << n << " recursive residual " << res_rec << " thesis residual " << res_the);
    // Both keep the first task (it is not damped here), up to rounding ~ eps cond^2...
    const S cond = svd1.singularValues()[0] / svd1.singularValues()[2];
    const S tol1 = (S(1) + e1.norm()) * std::max(is_float<S>() ? S(1e-5) : S(1e-9), S(100) * std::numeric_limits<S>::epsilon() * cond * cond);
    CHECK((e1 - J1 * rec.dq).norm() < tol1);
    CHECK((e1 - J1 * the.dq).norm() < tol1);
    // ...but only the recursive form is the least-squares optimum for the second in that room.
    CHECK(res_rec <= res_the * (S(1) + S(1e-4)) + S(1e-6));
    if (res_rec < S(0.9) * res_the) ++strictly_better;
  }
  CHECK(strictly_better > 50);
}

TEMPLATE_TEST_CASE("ik: thesis 5.1.2 - moving the root sideways over the foot with the torso kept - hip and ankle roll share", "[ik]", float, double) {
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

TEMPLATE_TEST_CASE("ik: stretched-knee targets converge without oscillation and outputs stay finite", "[ik]", float, double) {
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
    INFO("case " << n << " q_true " << q_true.transpose() << " start " << start.transpose() << " q " << q.transpose()
                 << " status " << capstep::to_string(r.status) << " it " << r.iterations);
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

TEMPLATE_TEST_CASE("ik: from the stretched knee at its limit a target that needs a bent knee is reached", "[ik]", float, double) {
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
    INFO("case " << n << " q_true " << q_true.transpose() << " q " << q.transpose() << " it " << r.iterations);
    CHECK(r.status == Status::ok);
    CHECK(r.position_error <= o.position_tolerance);
    CHECK(r.orientation_error <= o.orientation_tolerance);
  }
}

TEMPLATE_TEST_CASE("ik: unreachable targets end at the closest pose with status unreachable", "[ik]", float, double) {
  using S = TestType;
  auto rng = seeded_rng(407);
  Leg<S> model;
  LegSolver<S> solver;
  auto o = options<S>();
  o.max_iterations = 100;
  const leg::LegParameters<S> params;
  for (int n = 0; n < 60; ++n) {
    const kin::Vector3<S> dir = kin::Vector3<S>(uniform<S>(rng, -0.4, 0.4), uniform<S>(rng, -0.4, 0.4), S(-1)).normalized();
    const S beyond = uniform<S>(rng, 0.005, 0.08);
    const kin::Matrix3<S> R = random_rotation<S>(rng, 0.3);
    const kin::Vector3<S> ankle = params.hip_for(leg::Side::left) + (params.thigh_length + params.shin_length + beyond) * dir;
    const kin::Transform<S> target{R, ankle + R * params.sole_for(leg::Side::left)};
    LegStack<S> stack;
    (void)stack.add(ik::position_task<S>(model.frames.sole, 0, target.translation));
    Eigen::Matrix<S, 6, 1> q = neutral_leg<S>();
    const auto r = solver.solve(model.tree, stack, q, o);
    INFO("case " << n << " beyond " << beyond << " q " << q.transpose() << " status " << capstep::to_string(r.status)
                 << " it " << r.iterations);
    REQUIRE(q.allFinite());
    CHECK(r.status == Status::unreachable);
    // Stretched: up to the knee angle whose length change c q^2 / 2 (c = t s / (t + s)) the
    // Scalar cannot resolve on a 0.2 m leg.
    const S c = params.thigh_length * params.shin_length / (params.thigh_length + params.shin_length);
    CHECK(q[leg::knee] < std::max(S(1e-3), std::sqrt(S(2) * S(64) * std::numeric_limits<S>::epsilon() * S(0.2) / c)));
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
    Eigen::Matrix<S, 6, 1> gradient = J_pos_q.transpose() * (target.translation - poses.root_from_frame[model.frames.sole].translation);
    gradient[leg::knee] = 0;  // at its limit
    // The stop rule (relative progress < 1e-9 of |e|^2 ~ 1e-3 m^2, curvature ~ sigma^2 ~ 1e-2 m^2)
    // leaves |J^T e| ~ sqrt(1e-12 * 1e-2) ~ 1e-7 m^2.
    CHECK(gradient.cwiseAbs().maxCoeff() < (is_float<S>() ? S(1e-5) : S(1e-6)));
  }
}

TEMPLATE_TEST_CASE("ik: joint limits are never violated - also from a start outside them", "[ik]", float, double) {
  using S = TestType;
  auto rng = seeded_rng(408);
  auto o = options<S>();
  for (int n = 0; n < 200; ++n) {
    Leg<S> model;
    // Tight random limits around a random pose; targets from elsewhere, often outside.
    const Eigen::Matrix<S, 6, 1> centre = random_leg_q<S>(rng, 0.3, 1.5);
    for (int j = 0; j < 6; ++j) {
      (void)model.tree.set_joint_limits(j, centre[j] - uniform<S>(rng, 0.05, 0.3), centre[j] + uniform<S>(rng, 0.05, 0.3));
    }
    const kin::Transform<S> target = model.sole(random_leg_q<S>(rng, 0.3, 1.5));
    LegStack<S> stack;
    (void)stack.add(ik::pose_task<S>(model.frames.sole, 0, target));
    Eigen::Matrix<S, 6, 1> q = n % 2 ? random_leg_q<S>(rng) : centre;
    LegSolver<S> solver;
    const auto r = solver.solve(model.tree, stack, q, o);
    INFO("case " << n << " q " << q.transpose() << " status " << capstep::to_string(r.status));
    CHECK((q.array() >= model.tree.lower_limits().array()).all());
    CHECK((q.array() <= model.tree.upper_limits().array()).all());
    CHECK(r.status != Status::invalid_input);
  }
}

TEMPLATE_TEST_CASE("ik: CoM over the support foot and foot-to-foot pose on a biped with the torso upright", "[ik]", float, double) {
  using S = TestType;
  auto rng = seeded_rng(409);
  BipedTree<S> biped;
  const BipedFrames f = build_biped(biped);
  ik::IkSolver<S, 12, 15, 4> solver;
  auto o = options<S>();
  o.max_iterations = 100;
  int solved = 0;
  for (int n = 0; n < 40; ++n) {
    Eigen::Matrix<S, 12, 1> q0;
    q0 << neutral_leg<S>(), neutral_leg<S>();
    kin::FramePoses<S, 15> poses;
    (void)kin::forward_kinematics(biped, q0, poses);
    const kin::Vector3<S> com0 = kin::center_of_mass(biped, poses, f.left.sole).com_in_reference;
    const kin::Transform<S> foot0 = kin::relative_pose(poses, f.left.sole, f.right.sole).a_from_b;
    // Shift the CoM over the left foot, step the right foot, keep the torso upright.
    const kin::Vector3<S> com_target = com0 + kin::Vector3<S>(uniform<S>(rng, -0.02, 0.02), uniform<S>(rng, -0.03, 0.01), uniform<S>(rng, -0.01, 0.0));
    kin::Transform<S> foot_target = foot0;
    foot_target.translation += kin::Vector3<S>(uniform<S>(rng, -0.04, 0.04), uniform<S>(rng, -0.02, 0.01), uniform<S>(rng, 0.0, 0.03));
    foot_target.rotation = kin::rotation_z(uniform<S>(rng, -0.3, 0.3));
    ik::TaskStack<S, 12, 4> stack;
    (void)stack.add(ik::com_task<S>(f.left.sole, com_target, 0));
    (void)stack.add(ik::pose_task<S>(f.right.sole, f.left.sole, foot_target, 0));
    (void)stack.add(ik::axis_task<S>(0, f.left.sole, kin::Vector3<S>::UnitZ(), kin::Vector3<S>::UnitZ(), 0));
    (void)stack.add(ik::posture_task<S>(1, S(0.01)));
    stack.posture_reference = q0;
    Eigen::Matrix<S, 12, 1> q = q0;
    const auto r = solver.solve(biped, stack, q, o);
    INFO("case " << n << " status " << capstep::to_string(r.status) << " it " << r.iterations << " q " << q.transpose());
    REQUIRE(q.allFinite());
    CHECK(r.status == Status::ok);
    (void)kin::forward_kinematics(biped, q, poses);
    CHECK((kin::center_of_mass(biped, poses, f.left.sole).com_in_reference - com_target).norm() <= o.position_tolerance);
    const kin::Transform<S> foot = kin::relative_pose(poses, f.left.sole, f.right.sole).a_from_b;
    CHECK((foot.translation - foot_target.translation).norm() <= o.position_tolerance);
    const kin::Vector3<S> torso_z = kin::relative_pose(poses, f.left.sole, 0).a_from_b.rotation.col(2);
    CHECK((torso_z - kin::Vector3<S>::UnitZ()).norm() <= S(2) * o.orientation_tolerance);
    if (r.status == Status::ok) ++solved;
  }
  CHECK(solved == 40);
}

TEMPLATE_TEST_CASE("ik: bad input and bad stacks give a status and finite joint angles", "[ik]", float, double) {
  using S = TestType;
  Leg<S> model;
  LegSolver<S> solver;
  LegStack<S> stack;
  (void)stack.add(ik::pose_task<S>(model.frames.sole, 0, model.sole(neutral_leg<S>())));
  Eigen::Matrix<S, 6, 1> q = neutral_leg<S>();
  q[2] = std::numeric_limits<S>::quiet_NaN();
  auto r = solver.solve(model.tree, stack, q, options<S>());
  CHECK(r.status == Status::invalid_input);
  CHECK(q.allFinite());
  CHECK(solver.step(model.tree, stack, q * std::numeric_limits<S>::infinity(), options<S>()).status == Status::invalid_input);
  q = neutral_leg<S>();
  stack.tasks[0].target.translation.x() = std::numeric_limits<S>::infinity();
  const Eigen::Matrix<S, 6, 1> before = q;
  CHECK(solver.solve(model.tree, stack, q, options<S>()).status == Status::invalid_input);
  CHECK(q == before);
  stack.tasks[0] = ik::pose_task<S>(42, 0, kin::Transform<S>{});
  CHECK(solver.solve(model.tree, stack, q, options<S>()).status == Status::invalid_parameter);
  stack.tasks[0] = ik::pose_task<S>(model.frames.sole, 0, kin::Transform<S>{}, 0, S(-1));
  CHECK(solver.solve(model.tree, stack, q, options<S>()).status == Status::invalid_parameter);
  // Too many rows at one priority for MaxRows.
  ik::IkSolver<S, 6, 8, 4, 6> small;
  LegStack<S> wide;
  (void)wide.add(ik::pose_task<S>(model.frames.sole, 0, kin::Transform<S>{}));
  (void)wide.add(ik::position_task<S>(model.frames.sole, 0, kin::Vector3<S>::Zero()));
  CHECK(small.solve(model.tree, wide, q, options<S>()).status == Status::invalid_parameter);
  auto bad_options = options<S>();
  bad_options.position_tolerance = S(0);
  stack.tasks[0] = ik::pose_task<S>(model.frames.sole, 0, model.sole(neutral_leg<S>()));
  CHECK(solver.solve(model.tree, stack, q, bad_options).status == Status::invalid_parameter);
  CHECK(stack.add(ik::posture_task<S>(1)) == Status::ok);
  CHECK(stack.add(ik::posture_task<S>(1)) == Status::ok);
  CHECK(stack.add(ik::posture_task<S>(1)) == Status::ok);
  CHECK(stack.add(ik::posture_task<S>(1)) == Status::invalid_parameter);  // full
  CHECK(q.allFinite());
}

TEMPLATE_TEST_CASE("ik: solve and step never allocate", "[ik][alloc]", float, double) {
  using S = TestType;
  BipedTree<S> biped;
  const BipedFrames f = build_biped(biped);
  ik::IkSolver<S, 12, 15, 4> solver;
  Eigen::Matrix<S, 12, 1> q;
  q << neutral_leg<S>(), neutral_leg<S>();
  ik::TaskStack<S, 12, 4> stack;
  (void)stack.add(ik::com_task<S>(f.left.sole, kin::Vector3<S>(S(0.01), S(-0.03), S(0.2)), 0));
  (void)stack.add(ik::pose_task<S>(f.right.sole, f.left.sole, kin::translation<S>(S(0.03), S(-0.07), S(0.02)), 0));
  (void)stack.add(ik::axis_task<S>(0, f.left.sole, kin::Vector3<S>::UnitZ(), kin::Vector3<S>::UnitZ(), 1));
  (void)stack.add(ik::posture_task<S>(2, S(0.01)));
  stack.posture_reference = q;
  Leg<S> model;
  LegSolver<S> leg_solver;
  LegStack<S> leg_stack;
  (void)leg_stack.add(ik::pose_task<S>(model.frames.sole, 0, model.sole(neutral_leg<S>())));
  auto rng = seeded_rng(410);
  Eigen::Matrix<S, 6, 1> q_leg = noisy(rng, neutral_leg<S>(), 0.1);
  ik::IkResult<S> r1{}, r2{};
  ik::IkStep<S, 12> s{};
  const auto o = options<S>();
  const std::size_t n = count_allocations([&] {
    r1 = solver.solve(biped, stack, q, o);
    s = solver.step(biped, stack, q, o);
    r2 = leg_solver.solve(model.tree, leg_stack, q_leg, o);
  });
  CHECK(n == 0);
  CHECK(r1.status != Status::invalid_input);
  CHECK(r2.status == Status::ok);
  CHECK(s.status == Status::ok);
}
