// Infinite-step capturability of the capture-step pendulum within the step limits: the exact
// rule behind "fell" (not in the thesis; the N-step analysis of Koolen et al. 2012, extended to
// alternating support sides whose feet may not cross).
//
// Model (per axis, support frame): capture point d = x + x'/C, d(t) = z + (d0 - z) e^{Ct} under a
// ZMP z held within +-z_max; a step lands no sooner than t_min = limits.min_step_time after the
// previous exchange, E = e^{C t_min}. Once |d| <= z_max the ZMP alone brings the CoM to rest.
// Beyond that d diverges away from z, so the best any strategy can do is to hold z at the limit on
// the side of d, step as early as allowed, and land as far toward the fall as allowed; the
// capturable set is the interval whose boundary that strategy holds fixed:
//  * sagittal (steps up to +-l_x both ways): d' = z + (d - z) E - l_x = d at
//        |d_x| <= d_x* = z_x + l_x / (E - 1);
//  * lateral, e = lambda d_y (positive toward the swing side). Falling toward the swing side (A)
//    the foot lands up to l_max away; the next swing side is then the other one (B), where the
//    foot must stay at least l_min on the far side of the support foot (no crossing), which sends
//    the capture point l_min further. Two steps A -> B -> A give
//        e'' = z + ((e - z) E - l_max) E + l_min,   fixed point
//        e_A* = z_y + (E l_max - l_min) / (E^2 - 1),
//    and falling toward the support side (B first, u = -e) must reach A inside e_A*:
//        u <= e_B* = z_y + (e_A* - l_min - z_y) / E.
// Each axis is exact on its own; the two share the step times, so the product of the intervals
// is an outer bound: a state outside it is lost whatever the controller does.
//
// Mid-step (capturability(..., earliest_step)): the first step can land after t_1 (what is left of
// t_min), E_1 = e^{C t_1}; the later ones every t_min as above. Holding z toward the fall until t_1
// and stepping then gives the bounds one step earlier:
//        |d_x| <= z_x + (d_x* + l_x - z_x) / E_1,
//        e <= z_y + (e_B* + l_max - z_y) / E_1   (the wide step leaves it within e_B* of the foot),
//        u <= z_y + (e_A* - l_min - z_y) / E_1   (the inner step leaves it within e_A*),
// which equal d_x*, e_A*, e_B* for t_1 = t_min.
#pragma once

#include <cmath>
#include <limits>

#include <Eigen/Core>

#include "capstep/capture_step/params.hpp"
#include "capstep/lipm.hpp"
#include "capstep/scalar.hpp"
#include "capstep/side.hpp"

namespace capstep {
namespace capture_step {

/// Result of capturability().
template <typename Scalar>
struct Capturability {
  bool capturable;  ///< inside the capturable set on both axes
  Scalar margin_x;  ///< [m] d_x* - |d_x|; negative: lost sagittally
  Scalar margin_y;  ///< [m] min(e_A* - e, e_B* + e); negative: lost laterally
};

/// The capturable set's bounds for `limits` (see the file comment) [m]; saturated at max() (no
/// bound) for t_min = 0 or a bound beyond the Scalar's range.
template <typename Scalar>
struct CapturableBounds {
  Scalar sagittal;        ///< d_x*
  Scalar toward_swing;    ///< e_A*
  Scalar toward_support;  ///< e_B*
};

/// With `earliest_step` [s] (clamped to [0, min_step_time]; NaN: min_step_time) the bounds for a
/// state whose first step can land no sooner than that (mid-step); the default is a state at an
/// exchange. Evaluated in q = 1/E = e^{-C t_min}, q_1 = 1/E_1, so that no e^{Ct} overflows:
/// d_x* = z_x + l_x q / (1 - q), e_A* = z_y + q (l_max - l_min q) / ((1 - q)(1 + q)),
/// e_B* = z_y + (e_A* - l_min - z_y) q, and the mid-step forms with q_1 in place of 1/E_1.
template <typename Scalar>
[[nodiscard]] inline CapturableBounds<Scalar> capturable_bounds(
    const Params<Scalar>& params, Scalar earliest_step = std::numeric_limits<Scalar>::quiet_NaN()) noexcept {
  const Limits<Scalar>& L = params.limits;
  const Scalar one_minus_q = -std::expm1(-params.C * L.min_step_time);  // 1 - 1/E >= 0
  if (!(one_minus_q > Scalar(0))) {
    const Scalar big = std::numeric_limits<Scalar>::max();
    return {big, big, big};
  }
  const Scalar q = Scalar(1) - one_minus_q;
  using lipm::detail::saturate;
  const Scalar sag = saturate(L.zmp_x_max + L.step_x_max * q / one_minus_q);
  const Scalar a =
      saturate(L.zmp_y_max + q * (L.step_y_max - L.step_y_min * q) / (one_minus_q * (Scalar(1) + q)));
  const Scalar b = saturate(L.zmp_y_max + (a - L.step_y_min - L.zmp_y_max) * q);
  if (!(earliest_step < L.min_step_time)) return {sag, a, b};  // at an exchange (or NaN)
  const Scalar t1 = earliest_step > Scalar(0) ? earliest_step : Scalar(0);
  const Scalar q1 = std::exp(-params.C * t1);
  return {saturate(L.zmp_x_max + (sag + L.step_x_max - L.zmp_x_max) * q1),
          saturate(L.zmp_y_max + (b + L.step_y_max - L.zmp_y_max) * q1),
          saturate(L.zmp_y_max + (a - L.step_y_min - L.zmp_y_max) * q1)};
}

/// Whether `state_in_support` (CoM relative to the `support` foot, lambda = swing_sign(support)) can
/// still be brought to rest by any sequence of steps within the limits. `earliest_step` [s]: when
/// the first step can land at the soonest (default: min_step_time, a state at an exchange).
template <typename Scalar>
[[nodiscard]] inline Capturability<Scalar> capturability(
    const Params<Scalar>& params, const lipm::PlanarState<Scalar>& state_in_support, Side support,
    Scalar earliest_step = std::numeric_limits<Scalar>::quiet_NaN()) noexcept {
  if (!capstep::detail::all_finite(state_in_support.position, state_in_support.velocity)) {
    return {false, -Scalar(1), -Scalar(1)};
  }
  const CapturableBounds<Scalar> b = capturable_bounds(params, earliest_step);
  const Eigen::Matrix<Scalar, 2, 1> d = lipm::capture_point(params.C, state_in_support);
  const Scalar e = swing_sign<Scalar>(support) * d.y();
  const Scalar mx = b.sagittal - std::fabs(d.x());
  const Scalar ma = b.toward_swing - e, mb = b.toward_support + e;
  const Scalar my = ma < mb ? ma : mb;
  // Unbounded sets (t_min = 0) give a huge margin, and a huge state a huge negative one; keep
  // both to +-1e6 m for callers that log them.
  const Scalar big = Scalar(1e6);
  return {mx >= Scalar(0) && my >= Scalar(0), capstep::detail::clamp(mx, -big, big),
          capstep::detail::clamp(my, -big, big)};
}

using Capturabilityf = Capturability<float>;
using Capturabilityd = Capturability<double>;

}  // namespace capture_step
}  // namespace capstep
