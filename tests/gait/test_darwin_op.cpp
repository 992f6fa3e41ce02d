// The ready-made DARwIn-OP-class body (capstep/gait/darwin_op.hpp): a 2.9 kg robot whose walker
// steps in float and double alike.
#include <catch2/catch.hpp>

#include "capstep/gait/darwin_op.hpp"

using namespace capstep;
using namespace capstep::gait;

TEMPLATE_TEST_CASE("darwin_op body: complete tree of about 2.9 kg", "[gait]", float, double) {
  const BodyModel<TestType> body = darwin_op_body<TestType>();
  REQUIRE(body.status == Status::ok);
  CHECK(body.tree.total_mass() == Approx(2.898).epsilon(1e-6));  // 1.64 torso + 2 x 0.629 legs
}

TEMPLATE_TEST_CASE("darwin_op walker: float and double take the same steps on the same cycles", "[gait]",
                   float, double) {
  // The start shift lasts a whole number of cycles (0.8 s at 100 Hz): summing dt in float lands
  // next to the multiple, and the walker must not start stepping one cycle apart in the two precisions.
  Walker<TestType> walker(darwin_op_body<TestType>(), darwin_op_walker_params<TestType>());
  Walker<double> reference(darwin_op_body<double>(), darwin_op_walker_params<double>());
  WalkerInput<TestType> in;
  WalkerInput<double> in_ref;
  in.command = VelocityCommand<TestType>{TestType(0.1), TestType(0), TestType(0)};
  in_ref.command = VelocityCommand<double>{0.1, 0, 0};
  int exchanges = 0;
  for (int k = 0; k < 300; ++k) {
    const WalkerOutput<TestType> out = walker.update(in);
    const WalkerOutput<double> out_ref = reference.update(in_ref);
    in.joint_position = out.joint_target;  // perfect servos
    in_ref.joint_position = out_ref.joint_target;
    INFO("cycle " << k);
    REQUIRE(out.exchanged == out_ref.exchanged);
    REQUIRE(out.support == out_ref.support);
    // Float rounding accumulates through the closed loop (the targets are the next cycle's
    // measurement) and jumps at each exchange: measured worst 1.05e-4 rad at cycle 291 with the
    // ratio form of 3.22 (8.5e-5 with the cosh form it replaced); the bound leaves 2x of that.
    REQUIRE((out.joint_target.template cast<double>() - out_ref.joint_target).cwiseAbs().maxCoeff() < 2e-4);
    exchanges += out.exchanged ? 1 : 0;
  }
  CHECK(exchanges >= 6);
}
