#include "joint_sources.hpp"

#include <algorithm>
#include <cmath>

namespace capstep_sim {
namespace {

double stretched_length(const LegDimensions& dim) { return dim.thigh + dim.shin + dim.ankle_to_sole; }

/// Sole under its hip at `hip_height`: the sole keeps the zero pose's offset from the ankle.
Eigen::Vector3d sole_under_hip(const LegDimensions& dim, double hip_height) {
  return Eigen::Vector3d(dim.sole_in_ankle.x(), dim.sole_in_ankle.y(), -hip_height);
}

}  // namespace

LegLayout leg_layout(const Robot& robot) {
  return {{robot.legs[left].dimensions, robot.legs[right].dimensions}, robot.description};
}

bool joint_targets_for(const LegLayout& layout, const FootPlacement& feet, JointVector& targets) noexcept {
  bool reachable = true;
  capstep::robot::LegJointVector<double> canonical, servo;
  for (int side = 0; side < 2; ++side) {
    const LegAngles angles = leg_angles_for_sole(layout.legs[side], feet.sole_from_hip[side], feet.yaw[side]);
    reachable = reachable && angles.reachable;
    for (int k = 0; k < kJointsPerLeg; ++k) canonical[side * kJointsPerLeg + k] = angles.q[k];
  }
  (void)capstep::robot::canonical_to_servo(layout.description, canonical, servo);
  for (int i = 0; i < kLegJoints; ++i) targets[i] = servo[i];
  return reachable;
}

StandingSource::StandingSource(const LegLayout& layout, double hip_height) noexcept {
  FootPlacement feet;
  for (int side = 0; side < 2; ++side)
    feet.sole_from_hip[side] = sole_under_hip(layout.legs[side], hip_height);
  (void)joint_targets_for(layout, feet, pose_);
}

void StandingSource::update(double, const SensorFrame&, const Command&, JointVector& targets) noexcept {
  targets = pose_;
}

OpenLoopGait::OpenLoopGait(const LegLayout& layout, const OpenLoopGaitParams& params) noexcept
    : layout_(layout), params_(params) {
  if (!(params_.hip_height > 0)) {
    params_.hip_height =
        0.92 * std::min(stretched_length(layout.legs[left]), stretched_length(layout.legs[right]));
  }
}

FootPlacement OpenLoopGait::placement(double t, const Command& command) const noexcept {
  const OpenLoopGaitParams& p = params_;
  const double T = p.step_time;
  const double ramp = std::clamp(t / p.ramp_time, 0.0, 1.0);
  const double steps = t / T;
  const long n = static_cast<long>(std::floor(steps));
  const double phase = steps - static_cast<double>(n);  // 0..1 within the step
  const int support = (n % 2 == 0) ? left : right;      // left supports the first step
  // Swing progress: 0 before the double-support window ends, 1 after the next one starts.
  const double ds = p.double_support;
  const double swing = std::clamp((phase - ds) / (1 - 2 * ds), 0.0, 1.0);
  const double swing_smooth = 0.5 * (1 - std::cos(M_PI * swing));
  const double sway = -p.sway * ramp * std::sin(M_PI * steps);  // pelvis toward the support foot
  const double lift = p.lift * ramp * std::sin(M_PI * swing);
  const double stride_x = command.vx * T * ramp, stride_y = command.vy * T * ramp;
  const double turn = command.vyaw * T * ramp;

  FootPlacement feet;
  for (int side = 0; side < 2; ++side) {
    const bool supporting = side == support;
    // The support foot moves back under the pelvis from +s/2 to -s/2 over the step. The swing foot
    // moves with the ground too while it is down (the double-support windows), forward between.
    double progress = 0.5 - phase;
    if (!supporting) {
      if (phase < ds) {
        progress = -0.5 - phase;
      } else if (phase > 1 - ds) {
        progress = 0.5 + (1 - phase);
      } else {
        progress = -(0.5 + ds) + (1 + 2 * ds) * swing_smooth;
      }
    }
    Eigen::Vector3d sole = sole_under_hip(layout_.legs[side], p.hip_height);
    sole.x() += stride_x * progress;
    sole.y() += stride_y * progress + sway;
    if (!supporting) sole.z() += lift;
    feet.sole_from_hip[side] = sole;
    feet.yaw[side] = turn * progress;
  }
  return feet;
}

void OpenLoopGait::update(double dt, const SensorFrame&, const Command& command,
                          JointVector& targets) noexcept {
  (void)joint_targets_for(layout_, placement(time_, command), targets);
  time_ += dt;
}

void ServoCorrected::update(double dt, const SensorFrame& sensors, const Command& command,
                            JointVector& targets) noexcept {
  inner_.update(dt, sensors, command, targets);
  desired_ = targets;
  if (dt <= 0) return;  // the harness' placement query: no measurement yet
  const Eigen::Map<const Eigen::Matrix<double, kLegJoints, 1>> target(targets.data());
  const Eigen::Map<const Eigen::Matrix<double, kLegJoints, 1>> measured(sensors.joint_position.data());
  const auto corrected = capstep::gait::correct_servo_targets<double, kLegJoints>(params_, target, measured);
  for (int i = 0; i < kLegJoints; ++i) targets[i] = corrected.target[i];
}

}  // namespace capstep_sim
