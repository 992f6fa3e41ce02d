// The walker's parameters (gait::Walker, walker.hpp): the gait limits, the parts' parameters and
// the optional feedbacks. gait::derive_walker_params (derive_params.hpp) sets every value from a
// robot description; the defaults here are the components' own.
#pragma once

#include <Eigen/Core>

#include "capstep/capture_step/controller.hpp"
#include "capstep/capture_step/params.hpp"
#include "capstep/gait/command.hpp"
#include "capstep/gait/gravity_feedforward.hpp"
#include "capstep/gait/motion.hpp"
#include "capstep/gait/state_machine.hpp"

namespace capstep {
namespace gait {

template <typename Scalar>
struct WalkerParams {
  capture_step::Limits<Scalar> limits{};                ///< gait limits; limits.com_height is used throughout
  capture_step::ControllerConfig<Scalar> controller{};  ///< .balance switches the balance off
  MotionParams<Scalar> motion{};                        ///< motion.com_height is set to limits.com_height
  CommandLimits<Scalar> command{};
  StateMachineParams<Scalar> states{};  ///< states.shift_time: the CoM shifts at start and stop
  /// Gravity-load feed-forward (gravity_feedforward.hpp): targets raised by tau / kp with
  /// gravity.stiffness the servos' kp. Off by default.
  bool gravity_feedforward = false;
  GravityFeedforwardParams<Scalar> gravity{};
  /// Phase window at each end of a step over which the weight passes between the soles for the
  /// feed-forward (the implicit double support of the push-into-ground lift); 0: none [1].
  Scalar load_transfer = Scalar(0);
  /// The feed-forward's load includes the pendulum's acceleration: while stepping every link is
  /// taken to accelerate with the CoM, a = C^2 (c - ZMP) (thesis 3.1 differentiated twice, C from
  /// 3.7), so the load per unit mass is g up + a, which passes through the ZMP. Static gravity
  /// alone (false) asks the support ankle for the torque that would hold the CoM over the foot,
  /// which moves the real ZMP toward the CoM and fights the controller's plan.
  bool inertial_load = true;
  Scalar max_turn_per_step = Scalar(0.3);  ///< [rad]
  /// A joint whose reading is missing (WalkerInput::joint_valid clear, or NaN/Inf) is measured at
  /// its last valid reading for at most this long [s]; beyond it the walker enters joint_fault
  /// (state_machine.hpp) and holds its targets.
  Scalar max_stale_time = Scalar(0.05);
  /// per cycle, the measured CoM into the controller's pendulum (ControllerConfig::position_weight, the
  /// walker sets blend_position), in [0, 1]
  Scalar measurement_weight = Scalar(0.05);
  Scalar lookahead = Scalar(0.02);  ///< [s] the placed CoM leads the pendulum by this
  /// Stride velocity feedback (stride_feedback.hpp): each stride of two steps, measured by FK,
  /// adds stride_feedback_gain times its velocity error (the command integrated over the stride
  /// minus the feet's progress, over its duration) to a scale of (V_x, V_y), |scale| <=
  /// stride_scale_limit, while the command asks for a tenth of the gait's V^max or more, and to an
  /// offset, within stride_offset_limit times V^max, below that (walking in place). 0: off.
  Scalar stride_feedback_gain = Scalar(0);
  Scalar stride_scale_limit = Scalar(0.5);
  Scalar stride_offset_limit = Scalar(0.25);
  /// The stride feedback's step is measured this long after the exchange [s]: the foot lands a
  /// servo lag after the plan's touchdown, and measured at the exchange it is still in the air.
  Scalar step_measure_delay = Scalar(0);
  /// Each leg's joint targets move at most this fast [rad/s], its joints scaled together
  /// (joint_speed_limit.hpp); 0: no limit.
  Scalar max_joint_speed = Scalar(0);
  /// Heading feedback from the IMU: each swing foot lands at the commanded heading (the integral
  /// of V_theta since walking started) instead of V_theta * step time from the support foot, so
  /// yaw slip of the feet is made up on the next steps. Needs an IMU whose yaw does not drift.
  bool heading_feedback = false;
};

}  // namespace gait
}  // namespace capstep
