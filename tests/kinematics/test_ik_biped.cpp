// Prioritised DLS IK: CoM and foot-to-foot tasks on a biped, no allocation.
#include <catch2/catch.hpp>

#include <capstep/kinematics/com.hpp>

#include "alloc_counter.hpp"

#include "ik_test_support.hpp"

namespace kin = capstep::kinematics;
namespace ik = capstep::ik;
namespace leg = capstep::leg;
using capstep::Status;
using namespace capstep_test;

TEMPLATE_TEST_CASE("ik: CoM over the support foot and foot-to-foot pose on a biped with the torso upright",
                   "[ik]", float, double) {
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
    const kin::Vector3<S> com_target =
        com0 + kin::Vector3<S>(uniform<S>(rng, -0.02, 0.02), uniform<S>(rng, -0.03, 0.01),
                               uniform<S>(rng, -0.01, 0.0));
    kin::Transform<S> foot_target = foot0;
    foot_target.translation += kin::Vector3<S>(uniform<S>(rng, -0.04, 0.04), uniform<S>(rng, -0.02, 0.01),
                                               uniform<S>(rng, 0.0, 0.03));
    foot_target.rotation = kin::rotation_z(uniform<S>(rng, -0.3, 0.3));
    ik::TaskStack<S, 12, 4> stack;
    (void)stack.add(ik::com_task<S>(f.left.sole, com_target, 0));
    (void)stack.add(ik::pose_task<S>(f.right.sole, f.left.sole, foot_target, 0));
    (void)stack.add(ik::axis_task<S>(0, f.left.sole, kin::Vector3<S>::UnitZ(), kin::Vector3<S>::UnitZ(), 0));
    (void)stack.add(ik::posture_task<S>(1, S(0.01)));
    stack.posture_reference = q0;
    Eigen::Matrix<S, 12, 1> q = q0;
    const auto r = solver.solve(biped, stack, q, o);
    INFO("case " << n << " status " << capstep::to_string(r.status) << " it " << r.iterations << " q "
                 << q.transpose());
    REQUIRE(q.allFinite());
    CHECK(r.status == Status::ok);
    (void)kin::forward_kinematics(biped, q, poses);
    CHECK((kin::center_of_mass(biped, poses, f.left.sole).com_in_reference - com_target).norm() <=
          o.position_tolerance);
    const kin::Transform<S> foot = kin::relative_pose(poses, f.left.sole, f.right.sole).a_from_b;
    CHECK((foot.translation - foot_target.translation).norm() <= o.position_tolerance);
    const kin::Vector3<S> torso_z = kin::relative_pose(poses, f.left.sole, 0).a_from_b.rotation.col(2);
    CHECK((torso_z - kin::Vector3<S>::UnitZ()).norm() <= S(2) * o.orientation_tolerance);
    if (r.status == Status::ok) ++solved;
  }
  CHECK(solved == 40);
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
  (void)stack.add(
      ik::pose_task<S>(f.right.sole, f.left.sole, kin::translation<S>(S(0.03), S(-0.07), S(0.02)), 0));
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
