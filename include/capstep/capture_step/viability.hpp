// One-step viability of a capture-step state (not in the thesis): can the next step, timed freely,
// still capture the pendulum? Part of capture_step/balance.hpp, whose balance() reports it for the
// state after the planned step.
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "capstep/capture_step/params.hpp"
#include "capstep/lipm/pendulum.hpp"
#include "capstep/lipm/capture_point.hpp"
#include "capstep/scalar.hpp"
#include "capstep/side.hpp"

namespace capstep {
namespace capture_step {

/// One-step viability: can the next step (timed freely, ZMP inside the foot) still put the
/// capture point inside the region the step after it can reach?
template <typename Scalar>
struct Viability {
  bool viable;         ///< a common step time exists for both axes (exact, see viability())
  Scalar margin;       ///< [m] min over the axes of the capture point's distance from the edge of
                       ///< its viable interval, ignoring timing; negative: that axis is lost
  Scalar time_window;  ///< [s] t_hi - t_lo of the step times that work (t_lo >= min_step_time);
                       ///< negative: no common time; capped at 30/C
};

namespace detail {

/// Feasible E = e^{Ct} >= 1 for one axis: d(t) = d E + z (1 - E) with |z| <= z_max must reach
/// [lo, hi], i.e. E (d - z_max) <= hi - z_max and E (d + z_max) >= lo + z_max.
template <typename Scalar>
inline void feasible_growth(Scalar d, Scalar lo, Scalar hi, Scalar z_max, Scalar& E_lo,
                            Scalar& E_hi) noexcept {
  const Scalar a = d - z_max, b = d + z_max;
  if (a > Scalar(0)) {
    const Scalar bound = (hi - z_max) / a;
    if (bound < E_hi) E_hi = bound;
  } else if (hi - z_max < Scalar(0)) {
    E_hi = Scalar(-1);  // cannot happen for sane limits; keeps the window empty
  }
  if (b > Scalar(0)) {
    const Scalar bound = (lo + z_max) / b;
    if (bound > E_lo) E_lo = bound;
  } else if (b < Scalar(0)) {
    if (lo + z_max < Scalar(0)) {
      const Scalar bound = (lo + z_max) / b;
      if (bound < E_hi) E_hi = bound;
    } else {
      E_hi = Scalar(-1);  // d diverges below lo + z_max: unreachable
    }
  } else if (lo + z_max > Scalar(0)) {
    E_hi = Scalar(-1);  // d = -z_max stays there at best
  }
}

}  // namespace detail

/// Viability of `state_in_support` (CoM relative to the `support` foot, e.g. just after an
/// exchange; lambda = swing_sign(support)). With the capture point d = x + x'/C and the
/// ZMP z held, d(t) = z + (d - z) e^{Ct}: from inside the foot's ZMP range d can be driven
/// anywhere, from outside it only moves further out. The next footstep lands within
/// [-step_x_max, step_x_max] sagittally and at [step_y_min, step_y_max] toward lambda, and the
/// pendulum is captured on it when d lies within that foot's ZMP range, so the target intervals
/// are those widened by the ZMP limits, and (ignoring timing)
///   sagittal: margin = step_x_max + z_x - |d_x|
///   lateral (e = lambda d_y): margin = min(e + z_y, step_y_max + z_y - e);
/// e < -z_y means the CoM falls toward the support side, which only a crossover step could catch.
/// viable additionally needs one step time, no sooner than limits.min_step_time (the state is
/// taken as the start of a step), that serves both axes (time_window >= 0).
template <typename Scalar>
[[nodiscard]] inline Viability<Scalar> viability(const Params<Scalar>& params,
                                                 const lipm::PlanarState<Scalar>& state_in_support,
                                                 Side support) noexcept {
  const Limits<Scalar>& L = params.limits;
  if (!capstep::detail::all_finite(state_in_support.position, state_in_support.velocity)) {
    return {false, -Scalar(1), -Scalar(1)};
  }
  const Scalar C = params.C;
  const Scalar lambda = swing_sign<Scalar>(support);
  const Eigen::Matrix<Scalar, 2, 1> d = lipm::capture_point(C, state_in_support);
  const Scalar mx = L.step_x_max + L.zmp_x_max - std::fabs(d.x());
  const Scalar e = lambda * d.y();
  const Scalar inner = e + L.zmp_y_max;
  const Scalar outer = L.step_y_max + L.zmp_y_max - e;
  const Scalar my = inner < outer ? inner : outer;
  const Scalar m = mx < my ? mx : my;

  const Scalar t_cap = Scalar(30) / C;
  // The next step cannot land sooner than min_step_time after this exchange.
  const Scalar t_first = capstep::detail::clamp(L.min_step_time, Scalar(0), t_cap);
  const Scalar Ct_first = C * t_first;
  // e^{C t_first} and its log are constant per parameter set (Params::first_step).
  Scalar E_lo = Ct_first == params.first_step.arg ? params.first_step.exp : std::exp(Ct_first);
  Scalar E_hi = std::exp(Scalar(30));
  detail::feasible_growth(d.x(), -(L.step_x_max + L.zmp_x_max), L.step_x_max + L.zmp_x_max, L.zmp_x_max, E_lo,
                          E_hi);
  detail::feasible_growth(e, L.step_y_min - L.zmp_y_max, L.step_y_max + L.zmp_y_max, L.zmp_y_max, E_lo, E_hi);
  // Negative: the gap between the axes' windows, or how late it already is.
  const Scalar log_E_lo = E_lo == params.first_step.exp ? params.first_step.log_exp : std::log(E_lo);
  Scalar window = E_hi > Scalar(0) ? (std::log(E_hi) - log_E_lo) / C : -t_cap;
  window = capstep::detail::clamp(window, -t_cap, t_cap);
  return {window >= Scalar(0) && m >= Scalar(0), m, window};
}

}  // namespace capture_step
}  // namespace capstep
