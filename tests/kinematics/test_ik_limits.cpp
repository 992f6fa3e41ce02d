// Prioritised DLS IK: joint limits, bad input and bad stacks.
#include <catch2/catch.hpp>

#include "ik_test_support.hpp"

namespace kin = capstep::kinematics;
namespace ik = capstep::ik;
namespace leg = capstep::leg;
using capstep::Status;
using namespace capstep_test;

TEMPLATE_TEST_CASE("ik: joint limits are never violated - also from a start outside them", "[ik]", float,
                   double) {
  using S = TestType;
  auto rng = seeded_rng(408);
  auto o = options<S>();
  for (int n = 0; n < 200; ++n) {
    Leg<S> model;
    // Tight random limits around a random pose; targets from elsewhere, often outside.
    const Eigen::Matrix<S, 6, 1> centre = random_leg_q<S>(rng, 0.3, 1.5);
    for (int j = 0; j < 6; ++j) {
      (void)model.tree.set_joint_limits(j, centre[j] - uniform<S>(rng, 0.05, 0.3),
                                        centre[j] + uniform<S>(rng, 0.05, 0.3));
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

TEMPLATE_TEST_CASE("ik: bad input and bad stacks give a status and finite joint angles", "[ik]", float,
                   double) {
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
  CHECK(solver.step(model.tree, stack, q * std::numeric_limits<S>::infinity(), options<S>()).status ==
        Status::invalid_input);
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
