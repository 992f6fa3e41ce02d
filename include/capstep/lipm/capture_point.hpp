// LIPM orbital energy and capture point (divergent component of motion): status-less, saturating
// helpers, not in the thesis. Part of capstep/lipm.hpp.
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "capstep/lipm/pendulum.hpp"
#include "capstep/lipm/hyperbolic.hpp"

namespace capstep {
namespace lipm {

// The four helpers below have no status. For finite inputs their outputs are finite: a C <= 0 is
// taken as 1, and a value beyond the Scalar's range saturates at +-max() (detail::saturate). A NaN
// or Inf input propagates to the output.

/// Orbital energy E = x'^2/2 - C^2 (x - z)^2 / 2 [m^2/s^2], conserved while the ZMP is held.
/// E > 0: the CoM passes over the ZMP; E < 0: it turns around before it. Evaluated as
/// 2 (x'/2 - C u/2)(x'/2 + C u/2), u = x - z: no cancellation of the squares, no overflow of the
/// factors (u/2 is formed as x/2 - z/2 where x - z itself overflows).
template <typename Scalar>
[[nodiscard]] inline Scalar orbital_energy(Scalar C, const PendulumState<Scalar>& state,
                                           Scalar zmp) noexcept {
  const Scalar half_v = Scalar(0.5) * state.velocity;
  const Scalar u = state.position - zmp;
  const Scalar half_u = std::isfinite(u) ? Scalar(0.5) * u : Scalar(0.5) * state.position - Scalar(0.5) * zmp;
  const Scalar half_cu = detail::constant_or_one(C) * half_u;
  return detail::saturate(Scalar(2) * ((half_v - half_cu) * (half_v + half_cu)));
}

/// Capture point / divergent component of motion xi = x + x'/C [m]; xi' = C (xi - z).
template <typename Scalar>
[[nodiscard]] inline Scalar capture_point(Scalar C, const PendulumState<Scalar>& state) noexcept {
  return detail::saturate(state.position + state.velocity / detail::constant_or_one(C));
}

/// Both axes' capture point [m].
template <typename Scalar>
[[nodiscard]] inline Eigen::Matrix<Scalar, 2, 1> capture_point(Scalar C,
                                                               const PlanarState<Scalar>& state) noexcept {
  const Scalar c = detail::constant_or_one(C);
  return Eigen::Matrix<Scalar, 2, 1>(detail::saturate(state.position.x() + state.velocity.x() / c),
                                     detail::saturate(state.position.y() + state.velocity.y() / c));
}

/// Rate of the capture point, xi' = C (xi - z) [m/s]: it diverges from the ZMP.
template <typename Scalar>
[[nodiscard]] inline Scalar capture_point_velocity(Scalar C, const PendulumState<Scalar>& state,
                                                   Scalar zmp) noexcept {
  const Scalar c = detail::constant_or_one(C);
  return detail::saturate(c * (capture_point(c, state) - zmp));
}

}  // namespace lipm
}  // namespace capstep
