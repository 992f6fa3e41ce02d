// The walker's velocity command (V_x, V_y, V_theta) with limits and acceleration limits: the
// commanded gait velocity changes by at most a * dt per cycle, so a step command starts and
// stops the walk over a few steps. Not in the thesis (its motion process takes the command as
// is); part of the reference walker (walker.hpp).
#pragma once

#include <cmath>

#include "capstep/scalar.hpp"
#include "capstep/status.hpp"
#include "capstep/velocity_command.hpp"

namespace capstep {
namespace gait {

using capstep::VelocityCommand;  // velocity_command.hpp: the controller's command too

/// Bounds of the command and of its rate of change. The speed bounds default to the default
/// gait's (capture_step::Limits: V_x^max 0.3, V_y^max 0.05 m/s); the walker never lets them
/// exceed its own gait's V^max, so the filter, not the controller, is what clamps a command.
template <typename Scalar>
struct CommandLimits {
  Scalar max_forward = Scalar(0.3);    ///< [m/s]
  Scalar max_backward = Scalar(0.15);  ///< [m/s], a positive number
  Scalar max_lateral = Scalar(0.05);   ///< |vy| [m/s]
  Scalar max_turn = Scalar(0.8);       ///< |vyaw| [rad/s]
  Scalar accel_x = Scalar(0.4);        ///< [m/s^2] while |V_x| grows
  Scalar brake_x = Scalar(0.4);        ///< [m/s^2] while |V_x| falls toward zero (a stop, a reversal)
  Scalar accel_y = Scalar(0.3);        ///< [m/s^2]
  Scalar accel_yaw = Scalar(1.5);      ///< [rad/s^2]

  bool valid() const noexcept {
    return capstep::detail::all_finite(max_forward, max_backward, max_lateral, max_turn, accel_x, brake_x,
                                       accel_y, accel_yaw) &&
           max_forward >= Scalar(0) && max_backward >= Scalar(0) && max_lateral >= Scalar(0) &&
           max_turn >= Scalar(0) && accel_x > Scalar(0) && brake_x > Scalar(0) && accel_y > Scalar(0) &&
           accel_yaw > Scalar(0);
  }
};

/// Result of CommandFilter::update().
struct CommandUpdate {
  Status status;  ///< ok; invalid_input (NaN/Inf target: treated as stop); invalid_parameter
  bool clamped;   ///< the target was beyond the limits and was clamped
};

namespace detail {

/// `current` moved toward `target` by at most `max_step`.
template <typename Scalar>
inline Scalar step_toward(Scalar current, Scalar target, Scalar max_step) noexcept {
  const Scalar delta = target - current;
  if (delta > max_step) return current + max_step;
  if (delta < -max_step) return current - max_step;
  return target;
}

}  // namespace detail

/// Rate-limits the command each control cycle; `current` is what the gait should use.
template <typename Scalar>
struct CommandFilter {
  CommandLimits<Scalar> limits{};
  VelocityCommand<Scalar> current{};

  /// Moves `current` toward `target` (clamped to the limits) by at most accel * dt [s] per axis.
  /// A NaN/Inf target decelerates toward zero (status invalid_input); invalid limits or dt <= 0
  /// leave `current` unchanged (invalid_parameter).
  CommandUpdate update(const VelocityCommand<Scalar>& target, Scalar dt) noexcept {
    if (!limits.valid() || !std::isfinite(dt) || !(dt > Scalar(0))) return {Status::invalid_parameter, false};
    VelocityCommand<Scalar> goal = target;
    Status status = Status::ok;
    if (!capstep::detail::all_finite(target.vx, target.vy, target.vyaw)) {
      goal = VelocityCommand<Scalar>{};
      status = Status::invalid_input;
    }
    using capstep::detail::clamp;
    const VelocityCommand<Scalar> bounded{clamp(goal.vx, -limits.max_backward, limits.max_forward),
                                          clamp(goal.vy, -limits.max_lateral, limits.max_lateral),
                                          clamp(goal.vyaw, -limits.max_turn, limits.max_turn)};
    const bool clamped = bounded.vx != goal.vx || bounded.vy != goal.vy || bounded.vyaw != goal.vyaw;
    // V_x toward zero at brake_x, down to zero at most (a reversal then speeds up at accel_x).
    const bool braking = (current.vx > Scalar(0) && bounded.vx < current.vx) ||
                         (current.vx < Scalar(0) && bounded.vx > current.vx);
    if (braking) {
      const Scalar toward = current.vx * bounded.vx < Scalar(0) ? Scalar(0) : bounded.vx;
      current.vx = detail::step_toward(current.vx, toward, limits.brake_x * dt);
    } else {
      current.vx = detail::step_toward(current.vx, bounded.vx, limits.accel_x * dt);
    }
    current.vy = detail::step_toward(current.vy, bounded.vy, limits.accel_y * dt);
    current.vyaw = detail::step_toward(current.vyaw, bounded.vyaw, limits.accel_yaw * dt);
    return {status, clamped};
  }
};

using VelocityCommandf = VelocityCommand<float>;
using VelocityCommandd = VelocityCommand<double>;
using CommandLimitsf = CommandLimits<float>;
using CommandLimitsd = CommandLimits<double>;
using CommandFilterf = CommandFilter<float>;
using CommandFilterd = CommandFilter<double>;

}  // namespace gait
}  // namespace capstep
