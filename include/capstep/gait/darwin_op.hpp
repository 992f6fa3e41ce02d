// A ready-made DARwIn-OP-class robot for the walker: the library's default leg (hip 0.037 m to
// the side, thigh and shin 0.093 m, ankle to sole 0.0335 m) and link masses that add up to the
// robot's 2.9 kg (see below). For firmware, examples and benchmarks that need a plausible kid-size body
// without an MJCF (2.898 kg in all); a real robot should take its masses from its own model.
#pragma once

#include "capstep/gait/walker.hpp"

namespace capstep {
namespace gait {

/// Leg links [kg] and their centres [m] in each joint frame (hip yaw .. ankle roll); the torso
/// carries everything above the hips (arms, head, electronics): 1.64 kg.
template <typename Scalar>
[[nodiscard]] inline BodyModel<Scalar> darwin_op_body() noexcept {
  using V3 = kinematics::Vector3<Scalar>;
  BodyModel<Scalar> body = make_body_model(leg::LegParameters<Scalar>{});
  const Scalar masses[6] = {Scalar(0.027), Scalar(0.167), Scalar(0.119),
                            Scalar(0.070), Scalar(0.167), Scalar(0.079)};
  const V3 centres[6] = {V3(0, 0, Scalar(0.01)), V3(0, 0, 0), V3(0, 0, Scalar(-0.0465)),
                         V3(0, 0, Scalar(-0.0465)), V3(0, 0, 0), V3(0, 0, Scalar(-0.025))};
  bool ok = body.status == Status::ok;
  for (int side = 0; side < 2; ++side) {
    for (int k = 0; k < 6; ++k) {
      ok = ok && body.tree.set_mass(body.frames[side].joint_frame[k], masses[k], centres[k]) == Status::ok;
    }
  }
  ok = ok && body.tree.set_mass(0, Scalar(1.64), V3(Scalar(-0.005), 0, Scalar(0.095))) == Status::ok;
  body.status = ok ? Status::ok : Status::invalid_parameter;
  return body;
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
