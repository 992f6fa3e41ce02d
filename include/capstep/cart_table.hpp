// Cart-table model (thesis 2.1.1): the ZMP of a single point mass from its position and
// acceleration. The multi-mass ZMP lives in stability.hpp and reduces to this for one mass.
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "capstep/scalar.hpp"
#include "capstep/status.hpp"

namespace capstep {

/// Result of cart_table_zmp().
template <typename Scalar>
struct CartTableZmp {
  Eigen::Matrix<Scalar, 2, 1> zmp;  ///< ZMP on the ground plane z = 0 [m]; CoM (x, y) when status != ok
  Status status;                    ///< ok, invalid_input (NaN/Inf), invalid_parameter (no contact force)
};

/// ZMP of a point mass at `com` [m] (ground plane z = 0) with acceleration `com_acceleration`
/// [m/s^2]: from the moment balance about the ZMP, p = c_xy - c_z c''_xy / (c''_z + g).
/// With c''_z = 0 and c_z = h this is the LIPM's z = x - x''/C^2.
template <typename Scalar>
[[nodiscard]] inline CartTableZmp<Scalar> cart_table_zmp(
    const Eigen::Matrix<Scalar, 3, 1>& com,
    const detail::non_deduced<Eigen::Matrix<Scalar, 3, 1>>& com_acceleration,
    detail::non_deduced<Scalar> gravity = standard_gravity<Scalar>) noexcept {
  if (!capstep::detail::all_finite(com, com_acceleration) || !std::isfinite(gravity)) {
    const Eigen::Matrix<Scalar, 2, 1> fallback = capstep::detail::all_finite(com.template head<2>())
                                                     ? Eigen::Matrix<Scalar, 2, 1>(com.template head<2>())
                                                     : Eigen::Matrix<Scalar, 2, 1>::Zero();
    return {fallback, Status::invalid_input};
  }
  const Scalar vertical_force_per_mass = com_acceleration.z() + gravity;
  if (!(vertical_force_per_mass > Scalar(0)) || !(com.z() > Scalar(0))) {
    return {com.template head<2>(), Status::invalid_parameter};  // no contact force, or below ground
  }
  return {com.template head<2>() - (com.z() / vertical_force_per_mass) * com_acceleration.template head<2>(),
          Status::ok};
}

}  // namespace capstep
