// A ready-made DARwIn-OP-class robot for the walker: the library's default leg (hip 0.037 m to
// the side, thigh and shin 0.093 m, ankle to sole 0.0335 m) and link masses that add up to the
// robot's 2.9 kg (see below). For firmware, examples and benchmarks that need a plausible kid-size body
// without an MJCF (2.898 kg in all); a real robot should take its masses from its own model.
#pragma once

#include "capstep/gait/body_model.hpp"
#include "capstep/gait/walker.hpp"
#include "capstep/robot/description.hpp"

namespace capstep {
namespace gait {

/// The DARwIn-OP-class robot as a description: servos on the canonical axes (signs +1, offsets 0)
/// with the joint ranges and the MX-28-like kp 20 N*m/rad of examples/sim/models/darwin_class.xml;
/// leg links [kg] and their centres [m] in each joint frame (hip yaw .. ankle roll, both legs
/// alike); the torso carries everything above the hips (arms, head, electronics): 1.64 kg.
template <typename Scalar>
[[nodiscard]] inline robot::RobotDescription<Scalar> darwin_op_description() noexcept {
  using V3 = kinematics::Vector3<Scalar>;
  robot::RobotDescription<Scalar> d;
  const Scalar masses[6] = {Scalar(0.027), Scalar(0.167), Scalar(0.119),
                            Scalar(0.070), Scalar(0.167), Scalar(0.079)};
  const V3 centres[6] = {V3(0, 0, Scalar(0.01)),    V3(0, 0, 0), V3(0, 0, Scalar(-0.0465)),
                         V3(0, 0, Scalar(-0.0465)), V3(0, 0, 0), V3(0, 0, Scalar(-0.025))};
  const Scalar range[6][2] = {{Scalar(-1.2), Scalar(1.2)}, {Scalar(-1.0), Scalar(1.0)},
                              {Scalar(-1.8), Scalar(1.2)}, {Scalar(-0.1), Scalar(2.4)},
                              {Scalar(-1.4), Scalar(1.4)}, {Scalar(-1.0), Scalar(1.0)}};
  for (int i = 0; i < robot::leg_joint_count; ++i) {
    d.links[i] = {masses[i % 6], centres[i % 6]};
    d.joints[i].lower = range[i % 6][0];
    d.joints[i].upper = range[i % 6][1];
    d.joints[i].stiffness = Scalar(20);
    d.joints[i].max_speed = Scalar(5.76);  // MX-28: 55 rpm without load at 12 V
  }
  d.torso = {Scalar(1.64), V3(Scalar(-0.005), 0, Scalar(0.095))};
  return d;
}

/// The walker's body of darwin_op_description().
template <typename Scalar>
[[nodiscard]] inline BodyModel<Scalar> darwin_op_body() noexcept {
  return make_body_model(darwin_op_description<Scalar>());
}

/// Gait limits for that body: CoM 0.2 m high, feet nominally at the hips' width, apex 0.03 m.
template <typename Scalar>
[[nodiscard]] inline WalkerParams<Scalar> darwin_op_walker_params() noexcept {
  WalkerParams<Scalar> p;
  p.limits.com_height = Scalar(0.2);        // [m]
  p.limits.lateral_offset = Scalar(0.037);  // [m]
  p.limits.apex_offset = Scalar(0.03);      // [m]
  return p;
}

}  // namespace gait
}  // namespace capstep
