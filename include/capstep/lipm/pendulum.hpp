// The linear inverted pendulum (LIPM) itself: one axis' and both axes' CoM state, the pendulum
// constant C (thesis 3.7). Part of capstep/lipm.hpp, which includes every LIPM header.
//
// Everything follows from the pendulum ODE with the ZMP z held constant:
//
//     x'' = C^2 (x - z),      C = sqrt(g / h)                                     (thesis 3.7)
//
// With u = x - z and w = x'/C the solution is
//
//     u(t) = u0 cosh(Ct) + w0 sinh(Ct) = (c1 e^{Ct} + c2 e^{-Ct}) / 2            (thesis 3.1)
//     x'(t)/C = u0 sinh(Ct) + w0 cosh(Ct) = (c1 e^{Ct} - c2 e^{-Ct}) / 2         (thesis 3.2)
//     c1 = u0 + w0,  c2 = u0 - w0                                   (thesis 3.5, 3.6, with z)
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "capstep/scalar.hpp"
#include "capstep/status.hpp"

// Every LIPM header that opens lipm::detail includes this one first: pendulum_constant() below
// names capstep::detail as detail::, which only works before lipm::detail exists.

namespace capstep {
namespace lipm {

/// State of one pendulum axis, in the frame the ZMP is given in.
template <typename Scalar>
struct PendulumState {
  Scalar position;  ///< CoM position [m]
  Scalar velocity;  ///< CoM velocity [m/s]
};

/// Sagittal and lateral pendulums together: decoupled, one C (thesis 2.1.3).
template <typename Scalar>
struct PlanarState {
  Eigen::Matrix<Scalar, 2, 1> position;  ///< CoM (x, y) [m]
  Eigen::Matrix<Scalar, 2, 1> velocity;  ///< CoM (x', y') [m/s]
};

/// Result of pendulum_constant().
template <typename Scalar>
struct PendulumConstant {
  Scalar C;       ///< [1/s]; 1 when status != ok, so downstream math stays finite
  Status status;  ///< ok, or invalid_parameter for height/gravity <= 0, NaN or Inf
};

/// C = sqrt(g / h_CoM) (thesis 3.7).
template <typename Scalar>
[[nodiscard]] inline PendulumConstant<Scalar> pendulum_constant(
    Scalar com_height, Scalar gravity = standard_gravity<Scalar>) noexcept {
  if (!detail::all_finite(com_height, gravity) || !(com_height > Scalar(0)) || !(gravity > Scalar(0))) {
    return {Scalar(1), Status::invalid_parameter};
  }
  const Scalar C = std::sqrt(gravity / com_height);
  if (!std::isfinite(C) || !(C > Scalar(0))) return {Scalar(1), Status::invalid_parameter};
  return {C, Status::ok};
}

namespace detail {

template <typename Scalar>
inline bool valid_constant(Scalar C) noexcept {
  return std::isfinite(C) && C > Scalar(0);
}

/// The C the status-less helpers of lipm/capture_point.hpp use: C itself when valid, else 1
/// (pendulum_constant()'s fallback), so their outputs stay finite for every finite input.
template <typename Scalar>
inline Scalar constant_or_one(Scalar C) noexcept {
  return valid_constant(C) ? C : Scalar(1);
}

}  // namespace detail

using PendulumStatef = PendulumState<float>;
using PendulumStated = PendulumState<double>;
using PlanarStatef = PlanarState<float>;
using PlanarStated = PlanarState<double>;

}  // namespace lipm
}  // namespace capstep
