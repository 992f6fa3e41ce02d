// The DARwIn-OP-class description with its legs given as axis lines, each anchor slid along its
// axis, and the left hip roll axis 3 mm off: a body the closed form does not fit
// (BodyModel::closed_form_legs false, the numeric leg IK). Shared by the stage tests and the
// walker benchmark.
#pragma once

#include <Eigen/Core>

#include "capstep/gait/darwin_op.hpp"

namespace capstep_test {

/// Anchor slides along each leg axis [m] (hip yaw, roll, pitch, knee, ankle pitch, roll): where
/// the servos sit rather than where the axes meet.
inline constexpr double servo_anchor_slides[6] = {0.02, -0.022, 0.019, 0.015, 0.012, 0.025};

template <typename S = double>
capstep::robot::RobotDescription<S> darwin_with_axis_legs(const double (&slide)[6] = servo_anchor_slides) {
  using V3 = Eigen::Matrix<S, 3, 1>;
  namespace leg = capstep::leg;
  capstep::robot::RobotDescription<S> d = capstep::gait::darwin_op_description<S>();
  d.has_leg_axes = true;
  for (int side = 0; side < 2; ++side) {
    const leg::Side s = side == 0 ? leg::Side::left : leg::Side::right;
    const V3 hip = d.leg.hip_for(s), knee = hip - d.leg.thigh_length * V3::UnitZ(),
             ankle = knee - d.leg.shin_length * V3::UnitZ();
    const V3 point[6] = {hip, hip, hip, knee, ankle, ankle};
    const V3 axis[6] = {V3::UnitZ(), V3::UnitX(), V3::UnitY(), V3::UnitY(), V3::UnitY(), V3::UnitX()};
    for (int k = 0; k < 6; ++k) d.leg_axes[side].joint[k] = {point[k] + S(slide[k]) * axis[k], axis[k]};
    d.sole_in_torso[side] = ankle + d.leg.sole_for(s);
  }
  d.leg_axes[0].joint[leg::hip_roll].anchor.y() += S(0.003);
  return d;
}

}  // namespace capstep_test
