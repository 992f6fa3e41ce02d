// The capture-step controller: the per-cycle composition of reference (once per step), observer
// and balance (every cycle), support-exchange bookkeeping and frame re-expression.
//
// Timing contract (what makes any call rate give the same gait): each output says "hold this ZMP
// offset and land the swing foot at `footstep` in `remaining_time` seconds". The plant (motion
// generator, simulation) performs the exchange at that time, even between two calls. At the next
// call the controller sees that the previous remaining time was within the elapsed dt, so it
// predicts its estimate up to the exchange, re-expresses it in the new support frame (minus the
// step S, turned by the footstep's yaw when the caller sets one), swaps the support side,
// computes the new step's reference and nominal time, and predicts the rest of dt with the ZMP
// at the new foot's centre. From then on the measurement is expected relative to the new
// support foot. A caller that measures the CoM relative to both feet (a walker with FK) passes
// both (Measurement::has_swing_foot) and the controller takes the one relative to its support
// after this update: the caller never needs to know when the exchange falls.
//
// Nominal step time T^ (3.23 departs): the thesis sets T^ = 2 tau. Here T^ = (time from the
// planned entry state to the lateral apex) + tau_out of the new reference, which is 2 tau for
// symmetric steps and the exact limit-cycle time when the two steps of a cycle differ (V_y != 0).
//
// Balance off: ZMP at the foot centre, footsteps and timing of the reference only (open loop),
// for comparison.
#pragma once

#include <cmath>
#include <limits>

#include <Eigen/Core>

#include "capstep/capture_step/balance.hpp"
#include "capstep/capture_step/observer.hpp"
#include "capstep/capture_step/params.hpp"
#include "capstep/capture_step/reference.hpp"
#include "capstep/lipm.hpp"
#include "capstep/scalar.hpp"
#include "capstep/side.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace capture_step {

template <typename Scalar>
struct ControllerConfig {
  bool balance = true;                     ///< false: open-loop reference footsteps only
  Scalar observer_bandwidth = Scalar(60);  ///< w_o [rad/s] (observer.hpp)
  /// The observer's correction: false, the two-state observer of bandwidth w_o; true, the
  /// complementary one, the position pulled by position_weight per update and the velocity
  /// the pendulum's (MotionObserver::blend_position).
  bool blend_position = false;
  Scalar position_weight = Scalar(0.05);  ///< in [0, 1], with blend_position
};

/// One cycle's measurement, relative to the current support foot (the new one when the last
/// output's remaining_time has elapsed), or with has_swing_foot relative to both feet.
template <typename Scalar>
struct Measurement {
  Eigen::Matrix<Scalar, 2, 1> com_position = Eigen::Matrix<Scalar, 2, 1>::Zero();      ///< [m]
  Eigen::Matrix<Scalar, 2, 1> com_velocity = Eigen::Matrix<Scalar, 2, 1>::Zero();      ///< [m/s]
  Eigen::Matrix<Scalar, 2, 1> com_acceleration = Eigen::Matrix<Scalar, 2, 1>::Zero();  ///< [m/s^2]
  /// [m] the CoM relative to the last output's swing foot (its level frame, x along its heading),
  /// with has_swing_foot: com_position is then relative to the last output's support foot, and
  /// the controller uses this one when the exchange falls within the update. Position only: not
  /// with has_velocity.
  Eigen::Matrix<Scalar, 2, 1> com_in_swing_foot = Eigen::Matrix<Scalar, 2, 1>::Zero();
  bool has_velocity = false;      ///< use com_velocity as measured (observer bypassed)
  bool has_acceleration = false;  ///< predict with com_acceleration instead of the model
  bool has_swing_foot = false;    ///< com_in_swing_foot is measured (see there)
};

/// What the controller commands, in the current support frame.
template <typename Scalar>
struct ControllerOutput {
  Eigen::Matrix<Scalar, 2, 1> zmp;         ///< ZMP offset from the support foot [m], to hold
  Eigen::Matrix<Scalar, 2, 1> footstep;    ///< S: where the swing foot lands [m]
  Scalar remaining_time;                   ///< T: when it lands [s] from now
  lipm::PlanarState<Scalar> end_of_step;   ///< c', c'' target at the exchange [m, m/s]
  lipm::PlanarState<Scalar> com_estimate;  ///< observer estimate this cycle [m, m/s]
  Scalar phase;                            ///< elapsed / (elapsed + T) of this step, in [0, 1]
  Side support;                            ///< the support foot of the current step
  bool exchanged;                          ///< a support exchange happened since the last call
  Eigen::Matrix<Scalar, 2, 1> last_step;   ///< S of that exchange (old frame) when exchanged [m]
  Scalar last_step_yaw;                    ///< the new support foot's yaw in the old frame [rad]
  Viability<Scalar> viability;             ///< of the planned step
  bool zmp_clamped;
  bool footstep_clamped;
  bool command_clamped;
  int steps;      ///< support exchanges since reset
  Status status;  ///< the balance status, or invalid_input for a bad dt / measurement
};

/// Per-cycle capture-step controller (see file comment). No heap; copyable.
template <typename Scalar>
class Controller {
 public:
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Output = ControllerOutput<Scalar>;

  explicit Controller(const Params<Scalar>& params,
                      const ControllerConfig<Scalar>& config = ControllerConfig<Scalar>{}) noexcept
      : params_(params), config_(config), observer_(config.observer_bandwidth) {
    reset(Side::right, lipm::PlanarState<Scalar>{Vec2(Scalar(0), params.alpha), Vec2::Zero()},
          Command<Scalar>{Scalar(0), Scalar(0)});
  }

  /// Starts a step on the `support` foot from `com_in_support`, with T^ =
  /// `remaining_nominal_time` (default, NaN: tau_out, as from the lateral apex) and
  /// `elapsed_in_step` [s] since its support exchange (default, NaN: 0, the step begins now: the
  /// phase starts at 0 and the first exchange comes no sooner than limits.min_step_time; a
  /// caller starting in the middle of a limit cycle passes the time already spent in it).
  /// Returns the first command for the plant. No exchange happens sooner than
  /// limits.min_step_time after the previous one.
  Output reset(Side support, const lipm::PlanarState<Scalar>& com_in_support, const Command<Scalar>& command,
               Scalar remaining_nominal_time = std::numeric_limits<Scalar>::quiet_NaN(),
               Scalar elapsed_in_step = std::numeric_limits<Scalar>::quiet_NaN()) noexcept {
    support_ = support;
    ref_ = reference(params_, command, support_);
    nominal_remaining_ = std::isfinite(remaining_nominal_time) ? remaining_nominal_time : ref_.half_step_time;
    elapsed_ = std::isfinite(elapsed_in_step) ? elapsed_in_step : Scalar(0);
    steps_ = 0;
    footstep_yaw_ = Scalar(0);
    observer_.reset(com_in_support);
    last_ = plan(false, Vec2::Zero(), Scalar(0), Status::ok);
    return last_;
  }

  /// One control cycle of dt [s] (> 0, finite). Measurement relative to the current support foot
  /// (the new one once the previous output's remaining_time has elapsed). The command is read at
  /// each support exchange. Bad dt: the last output again, status invalid_input, nothing
  /// advanced. NaN measurement or command: status invalid_input, the observer keeps its
  /// prediction, the command is taken as zero.
  Output update(Scalar dt, const Measurement<Scalar>& m, const Command<Scalar>& command) noexcept {
    if (!std::isfinite(dt) || !(dt > Scalar(0))) {
      Output out = last_;
      out.exchanged = false;
      out.status = Status::invalid_input;
      return out;
    }
    const Scalar C = params_.C;
    Command<Scalar> cmd = command;  // a NaN/Inf command counts as standing still
    const bool command_ok = capstep::detail::all_finite(cmd.vx, cmd.vy, cmd.vyaw);
    if (!command_ok) cmd = {Scalar(0), Scalar(0), Scalar(0)};
    bool exchanged = false;
    Vec2 step = Vec2::Zero();
    Scalar step_yaw = Scalar(0);
    Scalar rest = dt;
    if (exchanges_within(dt)) {
      const Scalar t_x = last_.remaining_time > Scalar(0) ? last_.remaining_time : Scalar(0);
      advance(m, last_.zmp, t_x);
      step = last_.footstep;
      step_yaw = footstep_yaw_;
      observer_.shift_origin(step);
      observer_.turn_frame(step_yaw);
      footstep_yaw_ = Scalar(0);  // the next step's, until the caller sets it
      const Scalar tau_prev = ref_.half_step_time;
      support_ = other(support_);
      ref_ = reference(params_, cmd, support_);
      Scalar tau_entry = tau_prev;
      if (config_.balance) {  // time from the planned entry state to the lateral apex
        const lipm::PendulumState<Scalar> entry{last_.end_of_step.position.y() - step.y(),
                                                last_.end_of_step.velocity.y()};
        const lipm::EarliestCrossing<Scalar> apex = lipm::velocity_apex(C, entry, Scalar(0));
        tau_entry =
            apex.status == Status::ok && apex.crossing.time > Scalar(0) ? apex.crossing.time : Scalar(0);
      }
      nominal_remaining_ = tau_entry + ref_.half_step_time;
      elapsed_ = Scalar(0);
      ++steps_;
      exchanged = true;
      rest = dt - t_x;
      advance(m, Vec2::Zero(), rest);
    } else {
      advance(m, last_.zmp, dt);
    }
    // Saturated, so that dt of any finite size keeps the bookkeeping finite (overdue, phase 1).
    nominal_remaining_ = lipm::detail::saturate(nominal_remaining_ - rest);
    elapsed_ = lipm::detail::saturate(elapsed_ + rest);

    Status meas_status = Status::ok;
    if (m.has_velocity) {
      if (capstep::detail::all_finite(m.com_position, m.com_velocity)) {
        observer_.set_measured(lipm::PlanarState<Scalar>{m.com_position, m.com_velocity});
      } else {
        meas_status = Status::invalid_input;
      }
    } else {
      const Vec2& y = exchanged && m.has_swing_foot ? m.com_in_swing_foot : m.com_position;
      meas_status = config_.blend_position ? observer_.blend_position(y, config_.position_weight)
                                           : observer_.correct(y);
    }
    if (!command_ok) meas_status = Status::invalid_input;
    last_ = plan(exchanged, step, step_yaw, meas_status);
    return last_;
  }

  /// The yaw [rad] the swing foot lands turned by, relative to the support foot: at the exchange
  /// the estimate is re-expressed in the turned frame. Holds for the current step (0 from each
  /// exchange and reset on); not finite: 0.
  void set_footstep_yaw(Scalar yaw) noexcept { footstep_yaw_ = std::isfinite(yaw) ? yaw : Scalar(0); }

  /// True when update(dt, ...) exchanges the support (the last output's remaining_time elapses
  /// within dt): a caller that measures relative to both feet needs com_in_swing_foot only then.
  bool exchanges_within(Scalar dt) const noexcept {
    return std::isfinite(dt) && dt > Scalar(0) && last_.remaining_time <= dt;
  }

  Side support() const noexcept { return support_; }
  const Reference<Scalar>& current_reference() const noexcept { return ref_; }
  Scalar remaining_nominal_time() const noexcept { return nominal_remaining_; }
  const Params<Scalar>& params() const noexcept { return params_; }

 private:
  void advance(const Measurement<Scalar>& m, const Vec2& zmp, Scalar dt) noexcept {
    // A finite measured state replaces the estimate at the end of this update (set_measured):
    // a prediction would be thrown away, so none is computed.
    if (m.has_velocity && capstep::detail::all_finite(m.com_position, m.com_velocity)) return;
    if (m.has_acceleration && capstep::detail::all_finite(m.com_acceleration)) {
      observer_.predict_with_acceleration(m.com_acceleration, dt);
    } else {
      observer_.predict(params_.C, zmp, dt);
    }
  }

  Output plan(bool exchanged, const Vec2& step, Scalar step_yaw, Status meas_status) noexcept {
    const lipm::PlanarState<Scalar>& est = observer_.state();
    Output out{};
    out.com_estimate = est;
    out.support = support_;
    out.exchanged = exchanged;
    out.last_step = step;
    out.last_step_yaw = step_yaw;
    out.steps = steps_;
    out.command_clamped = ref_.command_clamped;
    if (config_.balance) {
      const Scalar earliest = params_.limits.min_step_time - elapsed_;
      const Balance<Scalar> b = balance(params_, ref_, est, nominal_remaining_, support_, earliest);
      out.zmp = b.zmp;
      out.footstep = b.footstep;
      out.remaining_time = b.remaining_time;
      out.end_of_step = b.end_of_step;
      out.viability = b.viability;
      out.zmp_clamped = b.zmp_x_clamped || b.zmp_y_clamped;
      out.footstep_clamped = b.footstep_clamped;
      out.status = b.status;
    } else {
      out.zmp = Vec2::Zero();
      const Scalar earliest = params_.limits.min_step_time - elapsed_;
      out.remaining_time = nominal_remaining_ > earliest ? nominal_remaining_ : earliest;
      if (!(out.remaining_time > Scalar(0))) out.remaining_time = Scalar(0);
      out.footstep = ref_.footstep;
      out.footstep_clamped =
          detail::clamp_footstep(params_.limits, swing_sign<Scalar>(support_), out.footstep);
      out.zmp_clamped = false;
      const auto end = lipm::propagate(params_.C, est, out.zmp, out.remaining_time);
      out.end_of_step = end.state;
      out.viability =
          viability(params_, lipm::PlanarState<Scalar>{end.state.position - out.footstep, end.state.velocity},
                    other(support_));
      out.status = !capstep::detail::all_finite(est.position, est.velocity) ? Status::invalid_input
                   : end.status != Status::ok                               ? end.status
                   : !out.viability.viable                                  ? Status::not_capturable
                                                                            : Status::ok;
    }
    const Scalar total = elapsed_ + out.remaining_time;
    out.phase =
        total > Scalar(0) ? capstep::detail::clamp(elapsed_ / total, Scalar(0), Scalar(1)) : Scalar(1);
    if (meas_status != Status::ok) out.status = meas_status;
    return out;
  }

  Params<Scalar> params_;
  ControllerConfig<Scalar> config_;
  MotionObserver<Scalar> observer_;
  Reference<Scalar> ref_{};
  Side support_ = Side::right;
  Scalar nominal_remaining_ = Scalar(0);
  Scalar elapsed_ = Scalar(0);
  Scalar footstep_yaw_ = Scalar(0);
  int steps_ = 0;
  Output last_{};
};

using Controllerf = Controller<float>;
using Controllerd = Controller<double>;

}  // namespace capture_step
}  // namespace capstep
