// The walker's per-cycle input and output (gait::Walker::update, walker.hpp): the measured
// joints, IMU and command in; the joint targets, the state and what the parts measured out.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "capstep/capture_step/controller.hpp"
#include "capstep/gait/body_model.hpp"
#include "capstep/gait/command.hpp"
#include "capstep/gait/joint_readings.hpp"
#include "capstep/gait/state_machine.hpp"
#include "capstep/side.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace gait {

template <typename Scalar>
struct WalkerInput {
  Scalar dt = Scalar(0.01);                                          ///< [s] since the last update
  JointVector<Scalar> joint_position = JointVector<Scalar>::Zero();  ///< measured [rad]
  /// Bit i set: joint_position[i] was read this cycle. Clear it for a servo that did not answer
  /// (its entry is then ignored); a NaN/Inf entry counts as not read.
  std::uint32_t joint_valid = all_joints_valid;
  Eigen::Matrix<Scalar, 3, 3> world_from_torso = Eigen::Matrix<Scalar, 3, 3>::Identity();  ///< IMU
  VelocityCommand<Scalar> command{};
  bool walk_in_place = false;  ///< walk even with a zero command
  bool frozen = false;
  bool reset = false;  ///< leave `fallen` or `joint_fault` once upright (and every joint read)
};

template <typename Scalar>
struct WalkerOutput {
  JointVector<Scalar> joint_target = JointVector<Scalar>::Zero();  ///< [rad]
  WalkerState state = WalkerState::standing;
  capture_step::ControllerOutput<Scalar> step{};  ///< the controller's plan (when walking)
  Eigen::Matrix<Scalar, 2, 1> measured_com = Eigen::Matrix<Scalar, 2, 1>::Zero();   ///< support frame [m]
  Eigen::Matrix<Scalar, 2, 1> commanded_com = Eigen::Matrix<Scalar, 2, 1>::Zero();  ///< support frame [m]
  Eigen::Matrix<Scalar, 2, 1> measured_step = Eigen::Matrix<Scalar, 2, 1>::
      Zero();  ///< support sole in the other sole's frame, FK (at an exchange: the step made) [m]
  JointVector<Scalar> load_torque =
      JointVector<Scalar>::Zero();   ///< predicted static torques (feed-forward on) [N m]
  std::uint32_t stale_joints = 0;    ///< bit i: joint i measured at its last valid reading
  std::uint32_t faulted_joints = 0;  ///< bit i: joint i missing beyond max_stale_time
  Side support = Side::right;        ///< the support leg (index(): its joints' block)
  bool exchanged = false;
  Status status = Status::ok;  ///< first non-ok status of the parts this cycle
};

}  // namespace gait
}  // namespace capstep
