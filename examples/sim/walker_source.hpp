// capstep's walker (include/capstep/gait/walker.hpp) as the harness' joint-target source: its
// body model (leg geometry, link masses) is built from the loaded MJCF.
#pragma once

#include <array>
#include <string>

#include "capstep/gait/derive_params.hpp"
#include "capstep/gait/walker.hpp"
#include "capstep/robot/description.hpp"
#include "joint_sources.hpp"
#include "robot.hpp"

namespace capstep_sim {

/// The walker's body model from the MJCF: make_body_model of the robot's description (leg
/// parameters from the left leg's dimensions, the right leg mirrors it; each body's mass lumped
/// into the leg frame that moves it, the torso frame for everything else, arms and head included).
capstep::gait::BodyModel<double> body_model_from(const Robot& robot);

/// Walker parameters for a robot: capstep::gait::derive_walker_params of its description (from the
/// MJCF), with heading feedback (the simulated IMU does not drift).
capstep::gait::WalkerParamsd walker_params_for(const Robot& robot, bool balance, double control_rate = 100);

/// Overrides one walker parameter by name (capstep_sim --set NAME=VALUE, for tuning); false for an
/// unknown name. Names: apex_ratio (alpha / delta), com_height, step_height, push_depth,
/// torso_pitch, swing_begin, swing_end, measurement_weight, lookahead, stride_feedback_gain,
/// stride_scale_limit, stride_offset_limit, step_measure_delay, max_joint_speed, max_velocity_x,
/// max_velocity_y, zmp_x_max, zmp_y_max, step_x_max, max_turn_per_step, accel_x, tilt_feedback_roll,
/// tilt_feedback_pitch,
/// servo_stiffness (the feed-forward's kp), gravity_max_offset, load_transfer, gravity_joint_mask
/// (bit i: joint i), heading_feedback (0 or 1),
/// gravity_feedforward (0 or 1).
bool set_walker_param(capstep::gait::WalkerParamsd& params, const std::string& name, double value);

/// The walk table's nine commands (issue 11): forward 0.1 and 0.2, backward -0.1 and -0.15,
/// sideways +-0.05 m/s, or +-0.03 where the robot's V_y^max (`max_velocity_y`, derived: D22) is
/// lower, and +-V_y^max itself below that; turning +-0.4 rad/s; the curve 0.15 m/s at 0.3 rad/s.
std::array<Command, 9> walk_table_commands(double max_velocity_y);

/// The walker on the robot's servos: measured angles go to the walker in capstep's canonical
/// joint space and its targets back to servo space, both through the robot's description.
class WalkerSource final : public JointTargetSource {
 public:
  WalkerSource(const Robot& robot, const capstep::gait::WalkerParamsd& params) noexcept;
  const char* name() const noexcept override { return "walker"; }
  void update(double dt, const SensorFrame& sensors, const Command& command,
              JointVector& targets) noexcept override;
  const capstep::gait::WalkerOutput<double>& last() const noexcept { return last_; }
  /// Where the walker limits `command`, reported without changing what it walks: the command
  /// filter's bounds (WalkerParams::command: max_forward, max_backward, max_lateral, max_turn;
  /// gait/command.hpp), then the capture-step reference's (capture_step/reference.hpp: V_x^max and
  /// V_y^max, max_velocity_x/y, and V_x scaled down until the nominal steps fit step_x_max), and
  /// for V_theta the turn per nominal step (max_turn_per_step over 2 tau). The walker's own
  /// corrections (step-length and lateral scales) can push a command inside these limits against
  /// them; those are the walker's business and not reported.
  std::vector<CommandClamp> command_clamps(const Command& command) const override;

 private:
  /// Canonical targets -> servo targets (clamped to the servo limits; a non-finite target keeps
  /// the entry of `targets`).
  void to_servo(const capstep::gait::JointVector<double>& canonical, JointVector& targets) noexcept;

  capstep::gait::Walkerd walker_;
  capstep::gait::CommandLimitsd command_limits_;
  double max_turn_per_step_ = 0;  ///< [rad]
  capstep::robot::RobotDescription<double> description_;
  capstep::gait::JointVector<double> measured_canonical_ = capstep::gait::JointVector<double>::Zero();
  Eigen::Quaterniond imu_from_torso_;
  capstep::gait::WalkerOutput<double> last_{};
};

}  // namespace capstep_sim
