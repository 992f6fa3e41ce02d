#include "walker_source.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace capstep_sim {

capstep::gait::BodyModel<double> body_model_from(const Robot& robot) {
  return capstep::gait::make_body_model(robot.description);
}

capstep::gait::WalkerParamsd walker_params_for(const Robot& robot, bool balance, double control_rate) {
  // Everything from the library's derivation (gait/derive_params.hpp); the simulated IMU's yaw
  // does not drift, so heading feedback is on.
  capstep::gait::RobotSetup<double> setup;
  setup.control_rate = control_rate;
  setup.imu_heading = true;
  setup.balance = balance;
  return capstep::gait::derive_walker_params(robot.description, setup).params;
}

std::array<Command, 9> walk_table_commands(double max_velocity_y) {
  const double vy = max_velocity_y >= 0.05 ? 0.05 : std::min(0.03, max_velocity_y);
  return {{{0.1, 0, 0},
           {0.2, 0, 0},
           {-0.1, 0, 0},
           {-0.15, 0, 0},
           {0, vy, 0},
           {0, -vy, 0},
           {0, 0, 0.4},
           {0, 0, -0.4},
           {0.15, 0, 0.3}}};
}

bool set_walker_param(capstep::gait::WalkerParamsd& p, const std::string& name, double value) {
  struct Entry {
    const char* name;
    double* field;
  };
  const Entry entries[] = {
      {"com_height", &p.limits.com_height},
      {"step_height", &p.motion.step_height},
      {"push_depth", &p.motion.push_depth},
      {"torso_pitch", &p.motion.torso_pitch},
      {"swing_begin", &p.motion.swing_begin},
      {"swing_end", &p.motion.swing_end},
      {"measurement_weight", &p.measurement_weight},
      {"lookahead", &p.lookahead},
      {"step_measure_delay", &p.step_measure_delay},
      {"max_joint_speed", &p.max_joint_speed},
      {"stride_feedback_gain", &p.stride_feedback_gain},
      {"stride_scale_limit", &p.stride_scale_limit},
      {"stride_offset_limit", &p.stride_offset_limit},
      {"zmp_x_max", &p.limits.zmp_x_max},
      {"zmp_y_max", &p.limits.zmp_y_max},
      {"step_x_max", &p.limits.step_x_max},
      {"max_turn_per_step", &p.max_turn_per_step},
      {"accel_x", &p.command.accel_x},
      {"brake_x", &p.command.brake_x},
      {"tilt_feedback_roll", &p.motion.tilt_feedback.x()},
      {"tilt_feedback_pitch", &p.motion.tilt_feedback.y()},
      {"servo_stiffness", &p.gravity.stiffness},
      {"gravity_max_offset", &p.gravity.max_offset},
      {"load_transfer", &p.load_transfer},
  };
  if (name == "gravity_joint_mask") {
    p.gravity.joint_mask = static_cast<std::uint32_t>(value);
    return true;
  }
  if (name == "gravity_feedforward") {  // kp: the description's (D8), or --set servo_stiffness
    p.gravity_feedforward = value != 0;
    return true;
  }
  if (name == "heading_feedback") {
    p.heading_feedback = value != 0;
    return true;
  }
  if (name == "max_velocity_x" || name == "max_velocity_y") {  // the filter's bound follows (D6)
    (name == "max_velocity_x" ? p.limits.max_velocity_x : p.limits.max_velocity_y) = value;
    (name == "max_velocity_x" ? p.command.max_forward : p.command.max_lateral) = value;
    return true;
  }
  if (name == "apex_ratio") {
    p.limits.apex_offset = value * p.limits.lateral_offset;
    return true;
  }
  for (const Entry& e : entries) {
    if (name == e.name) {
      *e.field = value;
      return true;
    }
  }
  return false;
}

WalkerSource::WalkerSource(const Robot& robot, const capstep::gait::WalkerParamsd& params) noexcept
    : walker_(body_model_from(robot), params),
      command_limits_(params.command),
      max_turn_per_step_(params.max_turn_per_step),
      description_(robot.description),
      imu_from_torso_(robot.torso_from_imu.conjugate()) {}

std::vector<CommandClamp> WalkerSource::command_clamps(const Command& command) const {
  // Stage 1, the command filter's bound: with the rate limit out of the way (one long step) its
  // `current` is the target clamped as the walker's filter clamps it.
  capstep::gait::CommandFilterd filter{command_limits_, {}};
  (void)filter.update({command.vx, command.vy, command.vyaw}, 1e6);
  const capstep::gait::VelocityCommandd filtered = filter.current;
  // Stage 2, the capture-step reference of the filtered command (either support side: its limits
  // are symmetric); for V_theta the turn per nominal step.
  const capstep::capture_step::Paramsd& gait = walker_.gait_params();
  const auto reference =
      capstep::capture_step::reference(gait, {filtered.vx, filtered.vy}, capstep::Side::right);
  const double turn_limit = max_turn_per_step_ / (2 * gait.tau);  // [rad/s] at the nominal step time
  const double turn = std::clamp(filtered.vyaw, -turn_limit, turn_limit);

  std::vector<CommandClamp> out;
  // The limit named is the one that sets the final value: stage 2's where it changed it.
  auto report = [&](const char* component, double commanded, double first, double final_value,
                    const char* first_limit, const char* second_limit) {
    if (final_value == commanded) return;
    out.push_back({component, commanded, final_value, final_value != first ? second_limit : first_limit});
  };
  const bool at_max_x = std::fabs(reference.command.vx) == gait.limits.max_velocity_x;
  report("vx", command.vx, filtered.vx, reference.command.vx, command.vx > 0 ? "max_forward" : "max_backward",
         at_max_x ? "max_velocity_x" : "step_x_max");
  report("vy", command.vy, filtered.vy, reference.command.vy, "max_lateral", "max_velocity_y");
  report("vyaw", command.vyaw, filtered.vyaw, turn, "max_turn", "max_turn_per_step");
  return out;
}

void WalkerSource::to_servo(const capstep::gait::JointVector<double>& canonical,
                            JointVector& targets) noexcept {
  capstep::gait::JointVector<double> servo;
  for (int i = 0; i < kLegJoints; ++i) servo[i] = targets[i];
  (void)capstep::robot::canonical_to_servo(description_, canonical, servo);
  for (int i = 0; i < kLegJoints; ++i) targets[i] = servo[i];
}

void WalkerSource::update(double dt, const SensorFrame& sensors, const Command& command,
                          JointVector& targets) noexcept {
  capstep::gait::WalkerInput<double> in;
  in.dt = dt > 0 ? dt : 0.01;
  // Servo angles -> capstep's canonical joint space (a non-finite reading keeps the last one).
  capstep::gait::JointVector<double> measured;
  for (int i = 0; i < kLegJoints; ++i) measured[i] = sensors.joint_position[i];
  (void)capstep::robot::servo_to_canonical(description_, measured, measured_canonical_);
  in.joint_position = measured_canonical_;
  in.world_from_torso = (sensors.world_from_imu * imu_from_torso_).toRotationMatrix();
  in.command = {command.vx, command.vy, command.vyaw};
  in.walk_in_place = true;
  if (dt <= 0) {  // the harness' placement query: the standing pose, nothing advanced
    capstep::gait::Walkerd probe = walker_;
    in.joint_position.setZero();
    in.walk_in_place = false;
    in.command = {};
    in.dt = 0.01;
    const auto out = probe.update(in);
    to_servo(out.joint_target, targets);
    return;
  }
  last_ = walker_.update(in);
  to_servo(last_.joint_target, targets);
}

}  // namespace capstep_sim
