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
  void predict(Scalar C, const Vec2& zmp, Scalar dt) noexcept {
    const auto next = lipm::propagate(C, state_, zmp, dt);
    if (next.status == Status::ok) state_ = next.state;
    C_ = C;
    pending_dt_ += dt;
  }

  /// Prediction over dt [s] with a measured CoM acceleration [m/s^2] held.
  void predict_with_acceleration(const Vec2& acceleration, Scalar dt) noexcept {
    if (acceleration.allFinite() && std::isfinite(dt)) {
      state_.position += state_.velocity * dt + Scalar(0.5) * dt * dt * acceleration;
      state_.velocity += dt * acceleration;
    }
    pending_kinematic_ = true;
    pending_dt_ += dt;
  }

  /// Re-expresses the estimate in a frame whose origin is `new_origin` in the current one.
  void shift_origin(const Vec2& new_origin) noexcept { state_.position -= new_origin; }

  /// Correction with the measured CoM position [m] after the predictions since the last one.
  /// invalid_input for a NaN/Inf measurement (the prediction is kept).
  Status correct(const Vec2& measured_position) noexcept {
    const Scalar dt = pending_dt_;
    const bool kinematic = pending_kinematic_;
    pending_dt_ = Scalar(0);
    pending_kinematic_ = false;
    if (!measured_position.allFinite()) return Status::invalid_input;
    if (!(dt > Scalar(0))) return Status::ok;
    Scalar phi11 = Scalar(1), phi12 = dt, phi22 = Scalar(1);
    if (!kinematic) {
      const lipm::detail::HyperbolicPair<Scalar> h = lipm::detail::cosh_sinh(C_ * dt);
      phi11 = h.cosh;
      phi12 = h.sinh / C_;
      phi22 = h.cosh;
    }
    const Scalar r = std::exp(-bandwidth_ * dt);
    const Scalar k1 = Scalar(1) - r * r;
    const Scalar k2 = (r * r * phi11 + phi22 - Scalar(2) * r) / phi12;
    const Vec2 innovation = measured_position - state_.position;
    state_.position += k1 * innovation;
    state_.velocity += k2 * innovation;
    return Status::ok;
  }

  /// Replaces the estimate by a full measured state (no filtering), e.g. from motion capture.
  void set_measured(const lipm::PlanarState<Scalar>& state) noexcept {
    if (state.position.allFinite() && state.velocity.allFinite()) state_ = state;
    pending_dt_ = Scalar(0);
    pending_kinematic_ = false;
  }

  const lipm::PlanarState<Scalar>& state() const noexcept { return state_; }
  Scalar bandwidth() const noexcept { return bandwidth_; }

 private:
  Scalar bandwidth_;
  Scalar C_ = Scalar(1);
  lipm::PlanarState<Scalar> state_;
  Scalar pending_dt_ = Scalar(0);
  bool pending_kinematic_ = false;
};

using MotionObserverf = MotionObserver<float>;
using MotionObserverd = MotionObserver<double>;

}  // namespace capture_step
}  // namespace capstep
