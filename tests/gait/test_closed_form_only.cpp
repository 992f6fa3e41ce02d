// The walker compiled without the numeric leg IK (CAPSTEP_NO_NUMERIC_LEG_IK, set for this whole
// binary by tests/CMakeLists.txt; it links no walker instances compiled with it): closed-form
// legs walk, legs modelled from axis lines are refused with finite targets.
#include <catch2/catch.hpp>

#include "axis_legs.hpp"

#include "capstep/gait/darwin_op.hpp"
#include "capstep/gait/walker.hpp"

#ifndef CAPSTEP_NO_NUMERIC_LEG_IK
#error "this test must be built with CAPSTEP_NO_NUMERIC_LEG_IK"
#endif

using namespace capstep;
using namespace capstep::gait;

TEST_CASE("closed-form-only walker: no numeric IK workspace, closed-form legs walk in place", "[gait]") {
  // The leg stage keeps nothing but its iteration limit.
  STATIC_REQUIRE(sizeof(LegSolver<double>) == sizeof(int));
  const BodyModel<double> body = darwin_op_body<double>();
  REQUIRE(body.closed_form_legs);
  Walkerd walker(body, darwin_op_walker_params<double>());
  WalkerInput<double> in;
  in.walk_in_place = true;
  int exchanges = 0, supports[2] = {0, 0};
  for (int k = 0; k < 400; ++k) {  // 4 s at 100 Hz, perfect servos
    const WalkerOutput<double> out = walker.update(in);
    REQUIRE(out.status == Status::ok);
    REQUIRE(out.joint_target.allFinite());
    in.joint_position = out.joint_target;
    exchanges += out.exchanged ? 1 : 0;
    ++supports[index(out.support)];
  }
  CHECK(walker.state() == WalkerState::walking);
  CHECK(exchanges >= 10);  // steps of about 0.2 s after the 0.8 s shift
  CHECK(supports[0] > 100);
  CHECK(supports[1] > 100);
}

TEST_CASE("closed-form-only walker: legs from axis lines give invalid_parameter and finite targets",
          "[gait]") {
  const BodyModel<double> body = make_body_model(capstep_test::darwin_with_axis_legs());
  REQUIRE(body.status == Status::ok);
  REQUIRE_FALSE(body.closed_form_legs);
  Walkerd walker(body, darwin_op_walker_params<double>());
  WalkerInput<double> in;
  in.walk_in_place = true;
  for (int k = 0; k < 200; ++k) {
    const WalkerOutput<double> out = walker.update(in);
    CHECK(out.status == Status::invalid_parameter);
    REQUIRE(out.joint_target.allFinite());
    in.joint_position = out.joint_target;
  }
}
