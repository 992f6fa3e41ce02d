// Joint-target sources: what drives the 12 leg servos each control cycle. The harness calls
// update() once per cycle with the sensor frame; every update is allocation-free (test_sim).
//
// StandingSource and OpenLoopGait are PLACEHOLDERS that validate the model, contacts and servo
// gains before the capture-step walker exists: the open-loop gait has no feedback, no balance and
// no capture steps, and must not be taken for capstep's walker.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "capstep/gait/servo_correction.hpp"
#include "leg_geometry.hpp"
#include "robot.hpp"

namespace capstep_sim {

/// What the controller sees each cycle (possibly with noise added by the harness).
struct SensorFrame {
  double time = 0;                                  ///< [s] since the start of the run
  JointVector joint_position{};                     ///< [rad]
  JointVector joint_velocity{};                     ///< [rad/s]
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();   ///< [rad/s] IMU frame
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();  ///< [m/s^2] IMU frame (specific force)
  Eigen::Quaterniond world_from_imu = Eigen::Quaterniond::Identity();
};

/// Velocity command in the robot's heading frame.
struct Command {
  double vx = 0;    ///< [m/s] forward
  double vy = 0;    ///< [m/s] left
  double vyaw = 0;  ///< [rad/s] counter-clockwise
};

/// One command component a source does not walk as commanded: beyond one of its limits.
struct CommandClamp {
  const char* component = "";  ///< "vx", "vy" or "vyaw"
  double commanded = 0;        ///< [m/s] or [rad/s]
  double used = 0;             ///< what the source walks instead
  const char* limit = "";      ///< the parameter that limits it
};

class JointTargetSource {
 public:
  virtual ~JointTargetSource() = default;
  virtual const char* name() const noexcept = 0;
  /// Joint targets for this cycle [rad]; `dt` is the control period [s].
  virtual void update(double dt, const SensorFrame& sensors, const Command& command,
                      JointVector& targets) noexcept = 0;
  /// The joint angles the source wants reached, when they differ from the targets it sends
  /// (a servo correction); the harness measures tracking against these.
  virtual const JointVector* desired() const noexcept { return nullptr; }
  /// The components of `command` the source will clamp to its limits (none: it has none).
  virtual std::vector<CommandClamp> command_clamps(const Command&) const { return {}; }
};

/// Placement of both soles relative to their hips (torso axes) and their yaw, as the two
/// placeholder sources produce it.
struct FootPlacement {
  std::array<Eigen::Vector3d, 2> sole_from_hip;  ///< [m]
  std::array<double, 2> yaw{};                   ///< [rad]
};

/// The leg dimensions of both legs and the robot's description: what the placeholder sources need.
struct LegLayout {
  std::array<LegDimensions, 2> legs;
  capstep::robot::RobotDescription<double> description;
};
LegLayout leg_layout(const Robot& robot);

/// Servo targets for a foot placement from the closed-form leg geometry, mapped to the servos by
/// the description; false if a leg was out of reach (it is then stretched toward the target).
bool joint_targets_for(const LegLayout& layout, const FootPlacement& feet, JointVector& targets) noexcept;

/// Standing still: both soles level under their hips, knees bent so the hip sits `hip_height`
/// [m] above the soles.
class StandingSource final : public JointTargetSource {
 public:
  StandingSource(const LegLayout& layout, double hip_height) noexcept;
  const char* name() const noexcept override { return "standing"; }
  void update(double dt, const SensorFrame& sensors, const Command& command,
              JointVector& targets) noexcept override;
  const JointVector& pose() const noexcept { return pose_; }

 private:
  JointVector pose_{};
};

/// Parameters of the open-loop stepping gait.
struct OpenLoopGaitParams {
  double hip_height = 0;        ///< [m] hip above sole; 0: 92% of the stretched leg
  double step_time = 0.3;       ///< [s] one step (half a gait cycle)
  double sway = 0.022;          ///< [m] lateral pelvis sway amplitude toward the support foot
  double lift = 0.025;          ///< [m] swing foot lift
  double double_support = 0.2;  ///< fraction of each step at the start and end with both feet down
  double ramp_time = 1.5;       ///< [s] sway, lift and stride fade in over this time
};

/// Open-loop sinusoidal stepping (placeholder, no feedback): pelvis sway sin(pi t / T), the
/// swing foot lifted on a sine bump between the double-support windows, strides from the command
/// (vx T, vy T per step; hip yaw vyaw T). Validates model and gains; it is not the capture-step
/// walker.
class OpenLoopGait final : public JointTargetSource {
 public:
  OpenLoopGait(const LegLayout& layout, const OpenLoopGaitParams& params) noexcept;
  const char* name() const noexcept override { return "open_loop"; }
  void update(double dt, const SensorFrame& sensors, const Command& command,
              JointVector& targets) noexcept override;
  /// The foot placement at gait time `t` [s] for `command` (what update() drives).
  FootPlacement placement(double t, const Command& command) const noexcept;
  const OpenLoopGaitParams& params() const noexcept { return params_; }

 private:
  LegLayout layout_;
  OpenLoopGaitParams params_;
  double time_ = 0;
};

/// Any source with capstep's servo-lag correction (thesis 5.3.2) applied to its targets, from the
/// measured joint angles of the same cycle.
class ServoCorrected final : public JointTargetSource {
 public:
  ServoCorrected(JointTargetSource& inner, const capstep::gait::ServoCorrectionParamsd& params) noexcept
      : inner_(inner), params_(params) {}
  const char* name() const noexcept override { return inner_.name(); }
  void update(double dt, const SensorFrame& sensors, const Command& command,
              JointVector& targets) noexcept override;
  const JointVector* desired() const noexcept override { return &desired_; }

 private:
  JointTargetSource& inner_;
  JointVector desired_{};
  capstep::gait::ServoCorrectionParamsd params_;
};

}  // namespace capstep_sim
