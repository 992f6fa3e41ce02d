// The robot description (capstep/robot/description.hpp): servo <-> canonical joint space for
// every sign and offset, limits in servo space, the body it builds; and the leg geometry check
// (capstep/robot/leg_geometry.hpp) on axis lines with anchors anywhere along them.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "alloc_counter.hpp"
#include "generators.hpp"

#include "capstep/gait/body_model.hpp"
#include "capstep/gait/darwin_op.hpp"
#include "capstep/robot/description.hpp"
#include "capstep/robot/leg_geometry.hpp"

using namespace capstep;
using namespace capstep::robot;
using capstep::leg::ankle_roll;
using capstep::leg::hip_roll;
using capstep::leg::knee;

namespace {

template <typename S>
RobotDescription<S> mirrored_description(const S offsets[leg_joint_count]) {
  RobotDescription<S> d;
  // A maker's mirrored mounting: right hip yaw -z, hip roll -x, the right pitch joints -y.
  const int signs[leg_joint_count] = {1, 1, 1, 1, 1, 1, -1, -1, -1, -1, -1, 1};
  for (int i = 0; i < leg_joint_count; ++i) {
    d.joints[i].axis_sign = signs[i];
    d.joints[i].zero_offset = offsets[i];
  }
  return d;
}

/// A DARwIn-like left leg as a maker models it: each anchor slid along its own axis.
LegAxes<double> maker_leg() {
  using V = Eigen::Vector3d;
  const V hip(0.001, 0.04, -0.01);
  LegAxes<double> a;
  a.joint[leg::hip_yaw] = {hip + V(0, 0, 0.025), V(0, 0, -1)};
  a.joint[leg::hip_roll] = {hip + V(0.021, 0, 0), V(-1, 0, 0)};
  a.joint[leg::hip_pitch] = {hip + V(0, 0.019, 0), V(0, 1, 0)};
  a.joint[leg::knee] = {hip + V(0, -0.012, -0.1), V(0, 1, 0)};
  a.joint[leg::ankle_pitch] = {hip + V(0, 0.016, -0.2), V(0, -1, 0)};
  a.joint[leg::ankle_roll] = {hip + V(-0.03, 0, -0.2), V(1, 0, 0)};
  return a;
}

}  // namespace

TEST_CASE("description: the 4 sign/offset combinations of one joint, by hand", "[robot]") {
  for (int sign : {1, -1}) {
    for (double offset : {0.0, 0.3}) {
      ServoJoint<double> j;
      j.axis_sign = sign;
      j.zero_offset = offset;
      CAPTURE(sign, offset);
      CHECK(j.to_canonical(offset) == 0.0);
      CHECK(j.to_canonical(offset + 0.2) == Approx(sign * 0.2));
      double servo = 0;
      CHECK(j.to_servo(0.2, servo) == Status::ok);
      CHECK(servo == Approx(offset + sign * 0.2));
    }
  }
}

TEST_CASE("description: targets clamp in servo space and say which, non-finite inputs are reported",
          "[robot]") {
  const double offsets[leg_joint_count] = {0, 0, 0, 0.5, 0, 0, 0, 0, 0, 0.5, 0, 0};
  RobotDescription<double> d = mirrored_description<double>(offsets);
  for (ServoJoint<double>& j : d.joints) {
    j.lower = -0.4;
    j.upper = 1.0;
  }
  LegJointVector<double> q = LegJointVector<double>::Zero(), servo = LegJointVector<double>::Constant(7);
  q[knee] = 0.8;      // left knee, +y: servo 1.3 beyond 1.0
  q[6 + knee] = 0.8;  // right knee, -y: servo -0.3 within
  q[hip_roll] = std::numeric_limits<double>::quiet_NaN();
  JointMapStatus s;
  CHECK(capstep_test::count_allocations([&] { s = canonical_to_servo(d, q, servo); }) == 0);
  CHECK(s.status == Status::invalid_input);
  CHECK(s.non_finite == (1u << hip_roll));
  CHECK(s.clamped == (1u << knee));
  CHECK(servo[knee] == 1.0);
  CHECK(servo[6 + knee] == Approx(-0.3));
  CHECK(servo[hip_roll] == 7.0);  // left as it was
  q[hip_roll] = 0;
  CHECK(canonical_to_servo(d, q, servo).status == Status::unreachable);

  LegJointVector<double> measured = LegJointVector<double>::Zero(),
                         canonical = LegJointVector<double>::Constant(3);
  measured[ankle_roll] = std::numeric_limits<double>::infinity();
  const JointMapStatus m = servo_to_canonical(d, measured, canonical);
  CHECK(m.status == Status::invalid_input);
  CHECK(m.non_finite == (1u << ankle_roll));
  CHECK(canonical[ankle_roll] == 3.0);
  CHECK(canonical[knee] == Approx(-0.5));
}

TEST_CASE("description: invalid servos, masses and foot sizes are refused", "[robot]") {
  RobotDescription<double> d = gait::darwin_op_description<double>();
  REQUIRE(d.validate() == Status::ok);
  RobotDescription<double> bad = d;
  bad.joints[3].axis_sign = 0;
  CHECK(bad.validate() == Status::invalid_parameter);
  bad = d;
  bad.joints[2].lower = 2;  // above upper
  CHECK(bad.validate() == Status::invalid_parameter);
  bad = d;
  bad.links[5].mass = -1;
  CHECK(bad.validate() == Status::invalid_parameter);
  bad = d;
  bad.foot_size.x() = 0;
  CHECK(bad.validate() == Status::invalid_parameter);
  CHECK(gait::make_body_model(bad).status == Status::invalid_parameter);
}

TEMPLATE_TEST_CASE("description: the DARwIn-OP body is built from its description, masses in place",
                   "[robot]", float, double) {
  const RobotDescription<TestType> d = gait::darwin_op_description<TestType>();
  const gait::BodyModel<TestType> body = gait::make_body_model(d);
  REQUIRE(body.status == Status::ok);
  CHECK(body.tree.total_mass() == Approx(d.total_mass()).epsilon(1e-6));
  CHECK(d.total_mass() == Approx(2.898).epsilon(1e-6));
  CHECK(body.leg.thigh_length == d.leg.thigh_length);
}

TEST_CASE("leg geometry: anchors anywhere along the axes, signs either way, measured centres", "[robot]") {
  const LegAxes<double> axes = maker_leg();
  const LegGeometryCheck<double> g = check_leg_geometry(axes);
  INFO(to_string(g.issue) << " joint " << g.joint << " miss " << g.miss);
  REQUIRE(g.status == Status::ok);
  const int expected_signs[6] = {-1, -1, 1, 1, -1, 1};
  for (int k = 0; k < 6; ++k) CHECK(g.axis_sign[k] == expected_signs[k]);
  CHECK((g.hip_centre - Eigen::Vector3d(0.001, 0.04, -0.01)).norm() < 1e-9);
  CHECK((g.ankle_centre - Eigen::Vector3d(0.001, 0.04, -0.21)).norm() < 1e-9);
  CHECK(g.thigh == Approx(0.1).epsilon(1e-12));
  CHECK(g.shin == Approx(0.1).epsilon(1e-12));
}

TEST_CASE("leg geometry: hip axes missing by 0.3 mm pass the 1 mm tolerance, 5 mm fail naming the joint",
          "[robot]") {
  using leg::LegJoint;
  LegAxes<double> axes = maker_leg();
  axes.joint[leg::hip_pitch].anchor.x() += 0.0003;  // the pitch line passes 0.3 mm ahead of the others
  const LegGeometryCheck<double> near = check_leg_geometry(axes);
  REQUIRE(near.status == Status::ok);
  CHECK(std::fabs(near.hip_centre.x() - 0.001) < 0.0003);

  axes.joint[leg::hip_pitch].anchor.x() += 0.0047;  // 5 mm
  const LegGeometryCheck<double> far = check_leg_geometry(axes);
  CHECK(far.status == Status::invalid_parameter);
  CHECK(far.issue == LegGeometryIssue::axes_miss);
  CHECK(far.joint == leg::hip_pitch);
  CHECK(far.other == leg::hip_yaw);
  CHECK(far.miss == Approx(0.005).epsilon(1e-9));

  LegAxes<double> ankle = maker_leg();
  ankle.joint[leg::ankle_roll].anchor.z() += 0.005;  // 5 mm above the pitch line
  const LegGeometryCheck<double> a = check_leg_geometry(ankle);
  CHECK(a.issue == LegGeometryIssue::axes_miss);
  CHECK(a.joint == leg::ankle_roll);
  CHECK(a.other == leg::ankle_pitch);
  CHECK(a.miss == Approx(0.005).epsilon(1e-9));
  // A looser tolerance accepts it.
  CHECK(check_leg_geometry(ankle, LegGeometryTolerance<double>{0.006, 1e-3}).status == Status::ok);
}

TEST_CASE("leg geometry: tilted, non-parallel, offset and degenerate axes are named", "[robot]") {
  LegAxes<double> tilted = maker_leg();
  tilted.joint[leg::hip_roll].axis = Eigen::Vector3d(1, 0, 0.05);
  const LegGeometryCheck<double> t = check_leg_geometry(tilted);
  CHECK(t.issue == LegGeometryIssue::not_aligned);
  CHECK(t.joint == leg::hip_roll);
  CHECK(t.miss == Approx(std::atan(0.05)).epsilon(1e-9));

  LegAxes<double> offset = maker_leg();
  offset.joint[leg::knee].anchor.x() += 0.004;  // a knee 4 mm ahead of the hip
  const LegGeometryCheck<double> o = check_leg_geometry(offset);
  CHECK(o.issue == LegGeometryIssue::offset);
  CHECK(o.joint == leg::knee);
  CHECK(o.miss == Approx(0.004).epsilon(1e-9));

  LegAxes<double> zero = maker_leg();
  zero.joint[leg::ankle_pitch].axis.setZero();
  const LegGeometryCheck<double> z = check_leg_geometry(zero);
  CHECK(z.status == Status::invalid_input);
  CHECK(z.issue == LegGeometryIssue::bad_axis);
  CHECK(z.joint == leg::ankle_pitch);
}

#ifdef CAPSTEP_HAVE_RAPIDCHECK
// Properties (RapidCheck): skipped in a build without it (tests/support/CMakeLists.txt).

TEMPLATE_TEST_CASE("description: servo -> canonical -> servo round-trips for every sign and offset",
                   "[robot]", float, double) {
  using S = TestType;
  const S tol = std::is_same<S, float>::value ? S(2e-6) : S(1e-14);
  rc::prop("round trip within the limits, both directions", [tol] {
    S offsets[leg_joint_count];
    for (S& o : offsets) o = *capstep_test::gen_real<S>(-1.0, 1.0);
    RobotDescription<S> d = mirrored_description<S>(offsets);
    for (int i = 0; i < leg_joint_count; ++i) d.joints[i].axis_sign = *rc::gen::element(1, -1);
    LegJointVector<S> servo, canonical = LegJointVector<S>::Zero(), back = LegJointVector<S>::Zero();
    for (int i = 0; i < leg_joint_count; ++i) servo[i] = *capstep_test::gen_real<S>(-3.0, 3.0);
    const JointMapStatus in = servo_to_canonical(d, servo, canonical);
    RC_ASSERT(in.status == Status::ok);
    for (int i = 0; i < leg_joint_count; ++i) {
      // (1): q = s (theta - theta0), the canonical angle of a mirrored joint turns the other way.
      RC_ASSERT(std::fabs(canonical[i] - S(d.joints[i].axis_sign) * (servo[i] - d.joints[i].zero_offset)) <=
                tol);
    }
    const JointMapStatus out = canonical_to_servo(d, canonical, back);
    RC_ASSERT(out.status == Status::ok);
    RC_ASSERT(out.clamped == 0u);
    RC_ASSERT((back - servo).cwiseAbs().maxCoeff() <= S(4) * tol);
  });
}

#endif  // CAPSTEP_HAVE_RAPIDCHECK
