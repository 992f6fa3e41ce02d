// Legs modelled from their axis lines (robot::add_leg_from_axes) and solved by the numeric IK:
// on a leg where the closed form also applies, the same FK and the same IK solutions as
// leg::add_leg / leg::leg_ik; on a leg whose hip axes miss by 3 mm, the body model switches to
// the axes and the walker stands and walks in place on it (kinematic robot, no allocation).
#include <catch2/catch.hpp>

#include <cmath>

#include "kinematic_walk.hpp"
#include "generators.hpp"

#include "capstep/gait/darwin_op.hpp"
#include "capstep/gait/derive_params.hpp"
#include "capstep/gait/walker.hpp"
#include "capstep/ik/solver.hpp"
#include "capstep/leg/leg_ik.hpp"
#include "capstep/robot/leg_geometry.hpp"

using namespace capstep;
#ifdef CAPSTEP_HAVE_RAPIDCHECK
using capstep_test::gen_real;
#endif  // CAPSTEP_HAVE_RAPIDCHECK
using V3 = Eigen::Vector3d;

namespace {

using LegTree = kinematics::KinematicTree<double, 6, 8>;  // root, 6 joints, sole

/// The canonical axis lines of a closed-form leg, each anchor slid along its axis by `slide` [m].
robot::LegAxes<double> axes_of(const leg::LegParametersd& p, leg::Side side, const double (&slide)[6]) {
  const V3 hip = p.hip_for(side), knee = hip - p.thigh_length * V3::UnitZ(),
           ankle = knee - p.shin_length * V3::UnitZ();
  const V3 point[6] = {hip, hip, hip, knee, ankle, ankle};
  const V3 axis[6] = {V3::UnitZ(), V3::UnitX(), V3::UnitY(), V3::UnitY(), V3::UnitY(), V3::UnitX()};
  robot::LegAxes<double> a;
  for (int k = 0; k < 6; ++k) a.joint[k] = {point[k] + slide[k] * axis[k], axis[k]};
  return a;
}

V3 sole_of(const leg::LegParametersd& p, leg::Side side) {
  return p.hip_for(side) - (p.thigh_length + p.shin_length) * V3::UnitZ() + p.sole_for(side);
}

#ifdef CAPSTEP_HAVE_RAPIDCHECK
leg::LegParametersd random_leg() {
  leg::LegParametersd p;
  p.hip_in_root = {*gen_real<double>(-0.01, 0.01), *gen_real<double>(0.03, 0.06),
                   *gen_real<double>(-0.05, 0.0)};
  p.thigh_length = *gen_real<double>(0.07, 0.15);
  p.shin_length = *gen_real<double>(0.07, 0.15);
  p.sole_in_ankle = {*gen_real<double>(-0.01, 0.01), *gen_real<double>(0.0, 0.005),
                     -*gen_real<double>(0.02, 0.04)};
  return p;
}
#endif  // CAPSTEP_HAVE_RAPIDCHECK

/// The DARwIn-OP-class description with its legs' axis lines, the left hip roll axis moved
/// `miss` [m] outward (it then misses the hip yaw axis by that much).
robot::RobotDescription<double> darwin_with_axes(double miss) {
  robot::RobotDescription<double> d = gait::darwin_op_description<double>();
  const double slide[6] = {0.02, -0.022, 0.019, 0.015, 0.012, 0.025};  // anchors where servos sit
  d.has_leg_axes = true;
  for (int side = 0; side < 2; ++side) {
    const leg::Side s = side == 0 ? leg::Side::left : leg::Side::right;
    d.leg_axes[side] = axes_of(d.leg, s, slide);
    d.sole_in_torso[side] = sole_of(d.leg, s);
  }
  d.leg_axes[0].joint[leg::hip_roll].anchor.y() += miss;
  return d;
}

#ifdef CAPSTEP_HAVE_RAPIDCHECK
/// A random leg twice: closed form (leg::add_leg) and from its axis lines with the anchors slid
/// randomly along the axes (robot::add_leg_from_axes).
struct LegPair {
  leg::LegParametersd p = random_leg();
  leg::Side side = *rc::gen::element(1, -1) > 0 ? leg::Side::left : leg::Side::right;
  LegTree closed, from_axes;
  leg::LegFrames a{}, b{};
  LegPair() {
    double slide[6];
    for (double& s : slide) s = *gen_real<double>(-0.03, 0.03);
    a = leg::add_leg(closed, 0, p, side);
    b = robot::add_leg_from_axes(from_axes, 0, axes_of(p, side, slide), sole_of(p, side));
  }
};
#endif  // CAPSTEP_HAVE_RAPIDCHECK

}  // namespace

TEST_CASE("leg from axes: hip axes missing by 3 mm switch the body to the axes and the walker walks it",
          "[robot]") {
  const robot::RobotDescription<double> near = darwin_with_axes(0.0003);
  const gait::BodyModel<double> closed = gait::make_body_model(near);
  REQUIRE(closed.status == Status::ok);
  CHECK(closed.closed_form_legs);  // 0.3 mm: within the 1 mm tolerance

  const robot::RobotDescription<double> d = darwin_with_axes(0.003);
  const gait::BodyModel<double> body = gait::make_body_model(d);
  REQUIRE(body.status == Status::ok);
  CHECK_FALSE(body.closed_form_legs);
  CHECK(body.geometry[0].issue == robot::LegGeometryIssue::axes_miss);
  CHECK(body.geometry[0].joint == leg::hip_roll);
  CHECK(body.geometry[0].miss == Approx(0.003).epsilon(1e-9));
  CHECK(body.geometry[1].status == Status::ok);
  CHECK(body.tree.total_mass() == Approx(d.total_mass()).epsilon(1e-12));

  const gait::DerivedWalkerParams<double> derived = gait::derive_walker_params(d);
  REQUIRE(derived.status == Status::ok);
  capstep_test::KinematicWalker kinematic(body, derived.params);  // stands 30 cycles
  const gait::WalkerOutput<double>& out = kinematic.out;
  CHECK(out.status == Status::ok);
  CAPTURE(out.joint_target.transpose());
  kinematics::FramePoses<double, gait::walker_frames> poses;
  REQUIRE(kinematics::forward_kinematics(body.tree, out.joint_target, poses) == Status::ok);
  const kinematics::Transformd& left = poses.root_from_frame[body.frames[0].sole];
  const kinematics::Transformd& right = poses.root_from_frame[body.frames[1].sole];
  CAPTURE(left.rotation, right.rotation, left.translation.transpose(), right.translation.transpose());
  CHECK((left.rotation - Eigen::Matrix3d::Identity()).norm() < 1e-6);  // soles flat, side by side
  CHECK((right.rotation - Eigen::Matrix3d::Identity()).norm() < 1e-6);
  CHECK(left.translation.z() == Approx(right.translation.z()).margin(1e-6));
  CHECK(left.translation.y() - right.translation.y() ==
        Approx(2 * derived.params.limits.lateral_offset).margin(1e-6));
  const V3 com = kinematics::center_of_mass(body.tree, poses, 0).com_in_reference;
  CHECK(com.z() - left.translation.z() == Approx(derived.params.limits.com_height).margin(1e-5));

  const capstep_test::InPlaceWalk run = kinematic.walk_in_place();
  CHECK(run.allocations == 0);
  CHECK(run.worst == Status::ok);  // the numeric IK reached both sole poses every cycle
  CHECK(run.exchanges >= 8);
}

TEST_CASE(
    "the walker's leg IK compiles the pose task alone: it solves as the full solver, rejects the others",
    "[robot]") {
  // The walker's solver (gait/leg_solver.hpp, compiled once in capstep_walker_instances) and one
  // with every task kind, on a leg from axis lines with the anchors slid along the axes.
  using PoseOnly = ik::IkSolver<double, 6, 8, 1, 6, ik::pose_tasks_only>;
  const leg::LegParametersd p;
  const double slide[6] = {0.02, -0.022, 0.019, 0.015, 0.012, 0.025};
  LegTree tree;
  const leg::LegFrames f =
      robot::add_leg_from_axes(tree, 0, axes_of(p, leg::Side::left, slide), sole_of(p, leg::Side::left));
  REQUIRE(f.status == Status::ok);
  Eigen::Matrix<double, 6, 1> bent;
  bent << 0.1, -0.05, -0.4, 0.8, -0.4, 0.05;
  kinematics::FramePoses<double, 8> poses;
  REQUIRE(kinematics::forward_kinematics(tree, bent, poses) == Status::ok);
  ik::TaskStack<double, 6, 1> stack;
  REQUIRE(stack.add(ik::pose_task<double>(f.sole, 0, poses.root_from_frame[f.sole])) == Status::ok);
  PoseOnly pose_only;
  ik::IkSolver<double, 6, 8, 1> every_kind;
  Eigen::Matrix<double, 6, 1> q_pose = Eigen::Matrix<double, 6, 1>::Zero(), q_every = q_pose;
  q_pose[leg::knee] = q_every[leg::knee] = 0.5;
  ik::SolveOptions<double> tight;  // converged far below the tolerance the comparison uses
  tight.position_tolerance = 1e-11;
  tight.orientation_tolerance = 1e-11;
  const ik::IkResult<double> r_pose = pose_only.solve(tree, stack, q_pose, tight);
  const ik::IkResult<double> r_every = every_kind.solve(tree, stack, q_every, tight);
  CHECK(r_pose.status == Status::ok);
  CHECK(r_every.status == Status::ok);
  CHECK((q_pose - bent).cwiseAbs().maxCoeff() < 1e-7);
  CHECK((q_pose - q_every).cwiseAbs().maxCoeff() < 1e-7);
  // Any other kind is invalid_parameter for the walker's solver and leaves q as it was.
  const ik::Task<double> others[] = {
      ik::position_task<double>(f.sole, 0, poses.root_from_frame[f.sole].translation),
      ik::orientation_task<double>(f.sole, 0, poses.root_from_frame[f.sole].rotation),
      ik::axis_task<double>(f.sole, 0, V3::UnitZ(), V3::UnitZ()), ik::com_task<double>(0, V3(0, 0, -0.1)),
      ik::posture_task<double>(0)};
  for (const ik::Task<double>& task : others) {
    ik::TaskStack<double, 6, 1> other;
    REQUIRE(other.add(task) == Status::ok);
    Eigen::Matrix<double, 6, 1> q = bent;
    CHECK(pose_only.solve(tree, other, q).status == Status::invalid_parameter);
    CHECK(q == bent);
    if (task.kind != ik::TaskKind::com) {  // (this leg has no masses: no CoM for any solver)
      CHECK(every_kind.solve(tree, other, q).status != Status::invalid_parameter);
    }
  }
}

#ifdef CAPSTEP_HAVE_RAPIDCHECK
// Properties (RapidCheck): skipped in a build without it (tests/support/CMakeLists.txt).

TEST_CASE("leg from axes: the same FK as the closed-form leg, anchors anywhere along the axes", "[robot]") {
  rc::prop("sole and joint frames agree for random legs, slides and angles", [] {
    const LegPair legs;
    const LegTree &closed = legs.closed, &from_axes = legs.from_axes;
    const leg::LegFrames &a = legs.a, &b = legs.b;
    RC_ASSERT(a.status == Status::ok);
    RC_ASSERT(b.status == Status::ok);
    Eigen::Matrix<double, 6, 1> q;
    for (int k = 0; k < 6; ++k) q[k] = *gen_real<double>(-1.5, 1.5);
    kinematics::FramePoses<double, 8> pa, pb;
    RC_ASSERT(kinematics::forward_kinematics(closed, q, pa) == Status::ok);
    RC_ASSERT(kinematics::forward_kinematics(from_axes, q, pb) == Status::ok);
    const kinematics::Transformd& sa = pa.root_from_frame[a.sole];
    const kinematics::Transformd& sb = pb.root_from_frame[b.sole];
    RC_ASSERT((sa.translation - sb.translation).norm() < 1e-12);
    RC_ASSERT((sa.rotation - sb.rotation).norm() < 1e-12);
    for (int k = 0; k < 6; ++k)  // each joint frame turns alike (its origin differs by the slide)
      RC_ASSERT(
          (pa.root_from_frame[a.joint_frame[k]].rotation - pb.root_from_frame[b.joint_frame[k]].rotation)
              .norm() < 1e-12);
  });
}

TEST_CASE("leg from axes: the numeric IK reaches the sole poses leg_ik reaches, with the same angles",
          "[robot]") {
  rc::prop("random reachable targets (knee bent), warm start within 0.1 rad", [] {
    const LegPair legs;
    const leg::LegFrames &a = legs.a, &b = legs.b;
    RC_ASSERT(a.status == Status::ok && b.status == Status::ok);
    Eigen::Matrix<double, 6, 1> q;
    q << *gen_real<double>(-0.5, 0.5), *gen_real<double>(-0.3, 0.3), *gen_real<double>(-0.8, 0.3),
        *gen_real<double>(0.2, 1.8), *gen_real<double>(-0.8, 0.8), *gen_real<double>(-0.3, 0.3);
    kinematics::FramePoses<double, 8> poses;
    RC_ASSERT(kinematics::forward_kinematics(legs.closed, q, poses) == Status::ok);
    const kinematics::Transformd target = poses.root_from_frame[a.sole];
    const leg::LegIkResult<double> closed_form = leg::leg_ik(legs.p, legs.side, target);
    RC_ASSERT(closed_form.status == Status::ok);
    ik::TaskStack<double, 6, 1> stack;
    RC_ASSERT(stack.add(ik::pose_task<double>(b.sole, 0, target)) == Status::ok);
    Eigen::Matrix<double, 6, 1> q_numeric = q;
    for (int k = 0; k < 6; ++k) q_numeric[k] += *gen_real<double>(-0.1, 0.1);
    q_numeric[leg::knee] = std::max(q_numeric[leg::knee], 0.0);
    ik::IkSolver<double, 6, 8, 1> solver;
    ik::SolveOptions<double> tight;  // converged far below the tolerance the comparison uses
    tight.position_tolerance = 1e-11;
    tight.orientation_tolerance = 1e-11;
    const ik::IkResult<double> r = solver.solve(legs.from_axes, stack, q_numeric, tight);
    RC_LOG() << "numeric " << q_numeric.transpose() << "\nclosed  " << closed_form.q.transpose() << "\n";
    RC_ASSERT(r.status == Status::ok);
    RC_ASSERT(r.position_error < 1e-11);
    RC_ASSERT((q_numeric - closed_form.q).cwiseAbs().maxCoeff() < 1e-7);
  });
}

#endif  // CAPSTEP_HAVE_RAPIDCHECK
