// LIPM closed-form propagation with the ZMP held (thesis 3.1, 3.2 with the ZMP offset): one axis,
// both axes, and the cache of cosh(C dt), sinh(C dt) for a fixed period. Part of capstep/lipm.hpp.
#pragma once

#include <limits>

#include <Eigen/Core>

#include "capstep/lipm/pendulum.hpp"
#include "capstep/lipm/hyperbolic.hpp"
#include "capstep/scalar.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace lipm {

/// Result of propagate().
template <typename Scalar, typename State>
struct Propagated {
  State state;    ///< the state after dt; the input state when status != ok
  Status status;  ///< ok, invalid_input (NaN/Inf), invalid_parameter (C), overflow (the state
                  ///< after dt is out of the Scalar's range, e.g. |C dt| beyond ~log(max))
};

/// The state after dt [s] (dt < 0 propagates backwards) with the ZMP held at `zmp` [m].
/// Thesis 3.1, 3.2 with the ZMP offset: x(t) = z + (x0 - z) cosh(Ct) + x0'/C sinh(Ct).
template <typename Scalar>
[[nodiscard]] inline Propagated<Scalar, PendulumState<Scalar>> propagate(Scalar C,
                                                                         const PendulumState<Scalar>& state,
                                                                         Scalar zmp, Scalar dt) noexcept {
  if (!detail::valid_constant(C)) return {state, Status::invalid_parameter};
  if (!capstep::detail::all_finite(state.position, state.velocity, zmp, dt)) {
    return {state, Status::invalid_input};
  }
  const detail::HyperbolicPair<Scalar> h = detail::cosh_sinh(C * dt);
  const Scalar u0 = state.position - zmp;
  const Scalar w0 = state.velocity / C;
  const PendulumState<Scalar> next{zmp + u0 * h.cosh + w0 * h.sinh, C * (u0 * h.sinh + w0 * h.cosh)};
  if (h.saturated || !capstep::detail::all_finite(next.position, next.velocity)) {
    return {state, Status::overflow};
  }
  return {next, Status::ok};
}

/// cosh(Ct) and sinh(Ct) of the last Ct asked for, recomputed only when Ct changes: a control
/// loop with a fixed period (or a fixed lookahead) propagates by the same C dt every cycle.
/// The values are those of a fresh evaluation, bit for bit.
template <typename Scalar>
class PropagationCache {
 public:
  const detail::HyperbolicPair<Scalar>& at(Scalar Ct) noexcept {
    if (!(Ct == Ct_)) {  // also true while Ct_ is the initial NaN
      pair_ = detail::cosh_sinh(Ct);
      Ct_ = Ct;
    }
    return pair_;
  }
  /// Holds Ct with em = expm1(|Ct|) already computed by the caller.
  void set_from_expm1(Scalar Ct, Scalar em) noexcept {
    pair_ = detail::cosh_sinh_from_expm1(Ct, em);
    Ct_ = Ct;
  }

 private:
  Scalar Ct_ = std::numeric_limits<Scalar>::quiet_NaN();
  detail::HyperbolicPair<Scalar> pair_{Scalar(1), Scalar(0), false};
};

/// Both axes over dt [s] with the ZMP at `zmp` (x, y) [m]; one expm1 serves both axes, none
/// when `cache` holds C dt already.
template <typename Scalar>
[[nodiscard]] inline Propagated<Scalar, PlanarState<Scalar>> propagate(
    Scalar C, const PlanarState<Scalar>& state,
    const capstep::detail::non_deduced<Eigen::Matrix<Scalar, 2, 1>>& zmp,
    capstep::detail::non_deduced<Scalar> dt, PropagationCache<Scalar>* cache = nullptr) noexcept {
  if (!detail::valid_constant(C)) return {state, Status::invalid_parameter};
  if (!capstep::detail::all_finite(state.position, state.velocity, zmp, dt)) {
    return {state, Status::invalid_input};
  }
  const detail::HyperbolicPair<Scalar> h = cache != nullptr ? cache->at(C * dt) : detail::cosh_sinh(C * dt);
  const Eigen::Matrix<Scalar, 2, 1> u0 = state.position - zmp;
  const Eigen::Matrix<Scalar, 2, 1> w0 = state.velocity / C;
  PlanarState<Scalar> next{zmp + u0 * h.cosh + w0 * h.sinh, C * (u0 * h.sinh + w0 * h.cosh)};
  if (h.saturated || !capstep::detail::all_finite(next.position, next.velocity)) {
    return {state, Status::overflow};
  }
  return {next, Status::ok};
}

}  // namespace lipm
}  // namespace capstep
