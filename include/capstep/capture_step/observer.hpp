// Motion observer: CoM velocity (and filtered position) from measured CoM positions, optionally
// with a measured CoM acceleration. Not in the thesis (it differentiates the measured state).
//
// A two-state observer per axis: predict with the pendulum model under the ZMP the controller
// applied (lipm::propagate), or with the measured acceleration held; then correct with the
// measured position, x+ = x- + K (y - x-). K is placed so that the error map (I - K H) Phi(dt)
// has the double eigenvalue r = e^{-w_o dt}: since det Phi = 1 for both models,
//     k1 = 1 - r^2,     k2 = (r^2 Phi11 + Phi22 - 2 r) / Phi12.
// The sampled error map thus has the eigenvalues of the continuous observer with a double pole at
// -w_o sampled at dt, whatever the call rate: the estimate converges at the same speed in time at
// 50 Hz and at 1 kHz. Stated lag: after a velocity step dv (a push) the velocity error at the
// correction instants is at most dv (1 + w_o t) e^{-w_o t}, the continuous observer's, which it
// approaches as dt -> 0 (below 5 % after 4.74 / w_o: 79 ms at the controller default
// w_o = 60 rad/s). A motion that follows the model is tracked without lag.
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "capstep/lipm.hpp"
#include "capstep/scalar.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace capture_step {

/// CoM state observer for both axes (see file comment).
template <typename Scalar>
class MotionObserver {
 public:
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;

  /// `bandwidth` w_o [rad/s] of the error dynamics; non-positive or non-finite -> 30.
  explicit MotionObserver(Scalar bandwidth = Scalar(30)) noexcept
      : bandwidth_(std::isfinite(bandwidth) && bandwidth > Scalar(0) ? bandwidth : Scalar(30)) {
    reset(lipm::PlanarState<Scalar>{Vec2::Zero(), Vec2::Zero()});
  }

  /// Sets the estimate (e.g. at start-up); no pending prediction.
  void reset(const lipm::PlanarState<Scalar>& state) noexcept {
    state_ = state;
    pending_dt_ = Scalar(0);
    pending_kinematic_ = false;
  }

  /// Pendulum prediction over dt [s] with the ZMP `zmp` [m] held (same frame as the state).
  /// Where lipm::propagate fails (bad C, NaN, overflow) the estimate is kept, and dt <= 0 keeps
  /// it exactly; an invalid C is not taken over for the correction (the last valid one,
  /// initially 1, is). cosh/sinh are reused while C dt repeats (a fixed control period).
  void predict(Scalar C, const Vec2& zmp, Scalar dt) noexcept {
    if (dt > Scalar(0)) {
      const auto next = lipm::propagate(C, state_, zmp, dt, &cosh_sinh_);
      if (next.status == Status::ok) state_ = next.state;
    }
    if (lipm::detail::valid_constant(C)) C_ = C;
    add_pending(dt);
  }

  /// Prediction over dt [s] with a measured CoM acceleration [m/s^2] held; the estimate is kept
  /// if the result would not be finite (NaN/Inf input or overflow).
  void predict_with_acceleration(const Vec2& acceleration, Scalar dt) noexcept {
    if (capstep::detail::all_finite(acceleration) && std::isfinite(dt)) {
      const lipm::PlanarState<Scalar> next{
          state_.position + state_.velocity * dt + Scalar(0.5) * dt * dt * acceleration,
          state_.velocity + dt * acceleration};
      if (capstep::detail::all_finite(next.position, next.velocity)) state_ = next;
    }
    pending_kinematic_ = true;
    add_pending(dt);
  }

  /// Re-expresses the estimate in a frame whose origin is `new_origin` in the current one (a
  /// coordinate beyond the Scalar's range saturates at +-max(); a NaN/Inf origin is ignored).
  void shift_origin(const Vec2& new_origin) noexcept {
    if (!capstep::detail::all_finite(new_origin)) return;
    state_.position = Vec2(lipm::detail::saturate(state_.position.x() - new_origin.x()),
                           lipm::detail::saturate(state_.position.y() - new_origin.y()));
  }

  /// Re-expresses the estimate in a frame turned by `yaw` [rad] about the vertical (a turned
  /// support foot): position and velocity rotated by -yaw (a coordinate beyond the Scalar's range
  /// saturates at +-max()). yaw 0 or not finite: unchanged.
  void turn_frame(Scalar yaw) noexcept {
    if (yaw == Scalar(0) || !std::isfinite(yaw)) return;
    const capstep::detail::SineCosine<Scalar> sc = capstep::detail::sin_cos(-yaw);
    const auto turn = [&](const Vec2& a) {
      const Vec2 turned = capstep::detail::rotate_planar(sc, a);
      return Vec2(lipm::detail::saturate(turned.x()), lipm::detail::saturate(turned.y()));
    };
    state_ = lipm::PlanarState<Scalar>{turn(state_.position), turn(state_.velocity)};
  }

  /// A complementary correction: the position pulled toward the measured one [m] by `weight` in
  /// [0, 1], x+ = x- + w (y - x-), the velocity left to the pendulum's prediction (trusting the
  /// model's velocity over a differentiated, noisy position). invalid_input for a NaN/Inf
  /// measurement or a weight outside [0, 1], overflow when the corrected position would leave the
  /// Scalar's range (in each case the prediction is kept).
  Status blend_position(const Vec2& measured_position, Scalar weight) noexcept {
    pending_dt_ = Scalar(0);
    pending_kinematic_ = false;
    if (!capstep::detail::all_finite(measured_position) || !(weight >= Scalar(0) && weight <= Scalar(1))) {
      return Status::invalid_input;
    }
    const Vec2 next = state_.position + weight * (measured_position - state_.position);
    if (!capstep::detail::all_finite(next)) return Status::overflow;
    state_.position = next;
    return Status::ok;
  }

  /// Correction with the measured CoM position [m] after the predictions since the last one.
  /// invalid_input for a NaN/Inf measurement, overflow when the corrected state would leave the
  /// Scalar's range (in both cases the prediction is kept).
  Status correct(const Vec2& measured_position) noexcept {
    const Scalar dt = pending_dt_;
    const bool kinematic = pending_kinematic_;
    pending_dt_ = Scalar(0);
    pending_kinematic_ = false;
    if (!capstep::detail::all_finite(measured_position)) return Status::invalid_input;
    if (!(dt > Scalar(0))) return Status::ok;
    const Scalar r = std::exp(-bandwidth_ * dt);
    const Scalar one_minus_r = -std::expm1(-bandwidth_ * dt);
    const Scalar k1 = one_minus_r * (Scalar(1) + r);  // 1 - r^2
    // Kinematic: Phi = [1 dt; 0 1], k2 = (1 - r)^2 / dt. Pendulum: Phi11 = Phi22 = cosh(C dt),
    // Phi12 = sinh(C dt)/C; divided through by cosh, with 1 - sech = tanh(C dt) tanh(C dt/2),
    //     k2 = C (1 - r)^2 / tanh(C dt) + 2 C r tanh(C dt/2):
    // no cancellation, finite for every dt > 0 (-> C (1 + r^2) as dt -> inf, where cosh overflows).
    Scalar k2 = one_minus_r * one_minus_r / dt;
    if (!kinematic) {
      const Scalar x = C_ * dt;
      k2 = C_ * one_minus_r * one_minus_r / std::tanh(x) + Scalar(2) * C_ * r * std::tanh(Scalar(0.5) * x);
    }
    const Vec2 innovation = measured_position - state_.position;
    const lipm::PlanarState<Scalar> next{state_.position + k1 * innovation,
                                         state_.velocity + k2 * innovation};
    if (!capstep::detail::all_finite(next.position, next.velocity)) return Status::overflow;
    state_ = next;
    return Status::ok;
  }

  /// Replaces the estimate by a full measured state (no filtering), e.g. from motion capture.
  void set_measured(const lipm::PlanarState<Scalar>& state) noexcept {
    if (capstep::detail::all_finite(state.position, state.velocity)) state_ = state;
    pending_dt_ = Scalar(0);
    pending_kinematic_ = false;
  }

  const lipm::PlanarState<Scalar>& state() const noexcept { return state_; }
  Scalar bandwidth() const noexcept { return bandwidth_; }

 private:
  /// Time since the last correction, saturated at +-max() (finite dt only).
  void add_pending(Scalar dt) noexcept {
    if (std::isfinite(dt)) pending_dt_ = lipm::detail::saturate(pending_dt_ + dt);
  }

  Scalar bandwidth_;
  Scalar C_ = Scalar(1);
  lipm::PropagationCache<Scalar> cosh_sinh_{};
  lipm::PlanarState<Scalar> state_;
  Scalar pending_dt_ = Scalar(0);
  bool pending_kinematic_ = false;
};

using MotionObserverf = MotionObserver<float>;
using MotionObserverd = MotionObserver<double>;

}  // namespace capture_step
}  // namespace capstep
