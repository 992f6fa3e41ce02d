// The walking velocity command, one type for the capture-step controller (capture_step::Command,
// which reads vx and vy) and the walker (gait::VelocityCommand, whose command filter and stride
// feedbacks also turn by vyaw).
#pragma once

namespace capstep {

/// A velocity command in the walking frame (x along the support foot's heading, y to its left).
template <typename Scalar>
struct VelocityCommand {
  Scalar vx = Scalar(0);    ///< forward [m/s]
  Scalar vy = Scalar(0);    ///< left [m/s]
  Scalar vyaw = Scalar(0);  ///< counter-clockwise [rad/s]
};

using VelocityCommandf = VelocityCommand<float>;
using VelocityCommandd = VelocityCommand<double>;

}  // namespace capstep
