// LIPM inverse time functions (thesis 3.3, 3.4 corrected): when the CoM passes a position or
// reaches a velocity, both roots; the earliest future crossing; the velocity and position apexes.
// Part of capstep/lipm.hpp; u = x - z, w = x'/C, c1, c2 as in lipm/pendulum.hpp.
//
// With E = e^{Ct}, "u(t) = u*" and "x'(t) = v*" are quadratics in E:
//
//     c1 E^2 - 2 u* E + c2 = 0   ->  E = (u* +- sqrt(u*^2 - c1 c2)) / c1               (3.3)
//     c1 E^2 - 2 w* E - c2 = 0   ->  E = (w* +- sqrt(w*^2 + c1 c2)) / c1,  w* = v*/C   (3.4)
//
// The thesis prints 3.4 as x'/(C c1) +- sqrt(x'^2/c1^2 + c2/c1): the C^2 under the root is
// missing. Energy conservation gives the roots a meaning: u*^2 - c1 c2 = (v at the crossing)^2/C^2,
// so the "+" root of 3.3 is the crossing with velocity +C s and the "-" root the one with -C s;
// likewise the roots of 3.4 are the crossings at u = +r and u = -r. Each quadratic is solved in
// the cancellation-free form (q = b + sign(b) sqrt(D), roots q/a and c/q), and the discriminants
// are evaluated as products of differences so nothing cancels near the branch points.
#pragma once

#include <cmath>
#include <limits>

#include "capstep/lipm/pendulum.hpp"
#include "capstep/scalar.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace lipm {

/// One crossing of a target by the pendulum.
template <typename Scalar>
struct Crossing {
  bool exists;      ///< a real crossing on this branch, at any time (past or future)
  Scalar time;      ///< [s] from now; negative for a past crossing; 0 when !exists
  Scalar position;  ///< CoM position at the crossing [m]
  Scalar velocity;  ///< CoM velocity at the crossing [m/s]
};

/// Both roots of an inverse time function, earliest first (a missing root sorts last).
template <typename Scalar>
struct Crossings {
  Crossing<Scalar> root[2];
  Status status;  ///< ok if at least one root exists; never_reached, invalid_input/_parameter,
                  ///< overflow (the state or target is out of the range these squares fit in)
};

namespace detail {

template <typename Scalar>
inline Crossing<Scalar> no_crossing() noexcept {
  return {false, Scalar(0), Scalar(0), Scalar(0)};
}

/// A root E = e^{Ct} of one of the quadratics; it is a crossing only for finite E > 0.
/// E = num / den; where that quotient leaves the Scalar's normal range (E > max or < min: |Ct|
/// beyond ~log(max)) the time is log|num| - log|den| instead, so a crossing that far away is
/// still found.
template <typename Scalar>
inline Crossing<Scalar> crossing_from_exponential(Scalar C, Scalar num, Scalar den, Scalar position,
                                                  Scalar velocity) noexcept {
  const Scalar E = num / den;
  if (!(E > Scalar(0))) return no_crossing<Scalar>();
  const bool normal = E <= std::numeric_limits<Scalar>::max() && E >= std::numeric_limits<Scalar>::min();
  const Scalar t = normal ? std::log(E) / C : (std::log(std::fabs(num)) - std::log(std::fabs(den))) / C;
  if (!std::isfinite(t)) return no_crossing<Scalar>();
  return {true, t, position, velocity};
}

/// A discriminant that is negative only by rounding (|D| within a few ulps of the squares it
/// is made of) is a tangent crossing, D = 0: the target is the turning point itself.
template <typename Scalar>
inline Scalar tangent_as_zero(Scalar discriminant, Scalar magnitude) noexcept {
  const Scalar rounding = Scalar(8) * capstep::detail::epsilon<Scalar>() * magnitude;
  return (discriminant < Scalar(0) && discriminant >= -rounding) ? Scalar(0) : discriminant;
}

template <typename Scalar>
inline Crossings<Scalar> sorted(Crossing<Scalar> a, Crossing<Scalar> b) noexcept {
  const bool swap = (!a.exists && b.exists) || (a.exists && b.exists && b.time < a.time);
  Crossings<Scalar> out{{swap ? b : a, swap ? a : b}, Status::ok};
  out.status = (out.root[0].exists ? Status::ok : Status::never_reached);
  return out;
}

template <typename Scalar>
inline Crossings<Scalar> never() noexcept {
  return {{no_crossing<Scalar>(), no_crossing<Scalar>()}, Status::never_reached};
}

template <typename Scalar>
inline Crossings<Scalar> failed(Status status) noexcept {
  return {{no_crossing<Scalar>(), no_crossing<Scalar>()}, status};
}

/// The roots E of 3.3/3.4 depend only on the ratios of u0, w0 and the target: when their largest
/// magnitude is outside the range whose squares are safe, all three are scaled by the same power
/// of two (exact), and `scale` is what the position/velocity outputs are multiplied back by.
template <typename Scalar>
inline Scalar rescale(Scalar& u0, Scalar& w0, Scalar& target) noexcept {
  const Scalar m = std::fmax(std::fabs(u0), std::fmax(std::fabs(w0), std::fabs(target)));
  const Scalar safe_hi = std::sqrt(std::numeric_limits<Scalar>::max()) / Scalar(8);
  const Scalar safe_lo = std::sqrt(std::numeric_limits<Scalar>::min()) / capstep::detail::epsilon<Scalar>();
  if (!(m > safe_hi || (m < safe_lo && m > Scalar(0))) || !std::isfinite(m)) return Scalar(1);
  const int e = std::ilogb(m);
  u0 = std::scalbn(u0, -e);
  w0 = std::scalbn(w0, -e);
  target = std::scalbn(target, -e);
  return std::scalbn(Scalar(1), e);
}

/// The quadratics of 3.3/3.4 square the state: a state, target or discriminant that is not finite
/// after that is an overflow, not a "never reached".
template <typename Scalar>
inline bool quadratic_overflows(Scalar u0, Scalar w0, Scalar target, Scalar discriminant,
                                Scalar magnitude) noexcept {
  return !capstep::detail::all_finite(u0, w0, target, u0 + w0, u0 - w0, discriminant, magnitude);
}

}  // namespace detail

/// When the CoM passes `target_position` [m] (thesis 3.3, with the ZMP offset). Both roots,
/// each with the velocity at that crossing: one crosses with velocity +C s, the other with -C s,
/// s = sqrt(u*^2 - c1 c2). status never_reached when the target lies beyond the turning point
/// (no real root) or is approached only asymptotically; a root at a past time is still returned
/// (exists, negative time): use earliest_crossing() to pick a future one. overflow (no roots) when
/// (x - z), x'/C, the target or the speed at the crossing are out of the Scalar's range (states
/// whose squares would overflow or underflow are rescaled by a power of two first).
template <typename Scalar>
[[nodiscard]] inline Crossings<Scalar> time_to_position(Scalar C, const PendulumState<Scalar>& state,
                                                        Scalar zmp, Scalar target_position) noexcept {
  if (!detail::valid_constant(C)) return detail::failed<Scalar>(Status::invalid_parameter);
  if (!capstep::detail::all_finite(state.position, state.velocity, zmp, target_position)) {
    return detail::failed<Scalar>(Status::invalid_input);
  }
  Scalar u0 = state.position - zmp;
  Scalar w0 = state.velocity / C;
  Scalar ut = target_position - zmp;
  const Scalar scale = detail::rescale(u0, w0, ut);
  const Scalar c1 = u0 + w0;
  const Scalar c2 = u0 - w0;
  if (c1 == Scalar(0) && c2 == Scalar(0)) {  // at rest on the ZMP: only the ZMP is "reached"
    if (ut != Scalar(0)) return detail::never<Scalar>();
    const Crossing<Scalar> now{true, Scalar(0), target_position, Scalar(0)};
    return {{now, detail::no_crossing<Scalar>()}, Status::ok};
  }
  // u*^2 - c1 c2 = (u* - u0)(u* + u0) + w0^2: no cancellation between u*^2 and u0^2.
  const Scalar magnitude = ut * ut + u0 * u0 + w0 * w0;
  // u* - u0 = target - x, scaled like the rest (exact when unscaled).
  const Scalar raw = (scale == Scalar(1) ? target_position - state.position : ut - u0) * (ut + u0) + w0 * w0;
  if (detail::quadratic_overflows(u0, w0, ut, raw, magnitude)) {
    return detail::failed<Scalar>(Status::overflow);
  }
  const Scalar discriminant = detail::tangent_as_zero(raw, magnitude);
  if (!(discriminant >= Scalar(0))) return detail::never<Scalar>();
  const Scalar s = std::sqrt(discriminant);
  const Scalar q = ut >= Scalar(0) ? ut + s : ut - s;  // |q| = |ut| + s, no cancellation
  if (q == Scalar(0)) return detail::never<Scalar>();  // reaches the ZMP only as t -> +-inf
  // c1 E^2 - 2 ut E + c2 = 0: roots q/c1 and c2/q. The root (ut + s)/c1 crosses with +C s.
  const Scalar speed = C * s * scale;
  if (!std::isfinite(speed)) return detail::failed<Scalar>(Status::overflow);
  const Scalar v_q = ut >= Scalar(0) ? speed : -speed;
  return detail::sorted(detail::crossing_from_exponential(C, q, c1, target_position, v_q),
                        detail::crossing_from_exponential(C, c2, q, target_position, -v_q));
}

/// When the CoM velocity equals `target_velocity` [m/s] (thesis 3.4, corrected: the root is
/// sqrt(x'^2/(C^2 c1^2) + c2/c1)). Both roots, each with the position at that crossing
/// (z + r and z - r, r = sqrt(w*^2 + c1 c2)). Statuses as time_to_position().
template <typename Scalar>
[[nodiscard]] inline Crossings<Scalar> time_to_velocity(Scalar C, const PendulumState<Scalar>& state,
                                                        Scalar zmp, Scalar target_velocity) noexcept {
  if (!detail::valid_constant(C)) return detail::failed<Scalar>(Status::invalid_parameter);
  if (!capstep::detail::all_finite(state.position, state.velocity, zmp, target_velocity)) {
    return detail::failed<Scalar>(Status::invalid_input);
  }
  Scalar u0 = state.position - zmp;
  Scalar w0 = state.velocity / C;
  Scalar wt = target_velocity / C;
  const Scalar scale = detail::rescale(u0, w0, wt);
  const Scalar c1 = u0 + w0;
  const Scalar c2 = u0 - w0;
  if (c1 == Scalar(0) && c2 == Scalar(0)) {  // at rest on the ZMP: velocity stays 0
    if (wt != Scalar(0)) return detail::never<Scalar>();
    const Crossing<Scalar> now{true, Scalar(0), state.position, Scalar(0)};
    return {{now, detail::no_crossing<Scalar>()}, Status::ok};
  }
  // w*^2 + c1 c2 = (w* - w0)(w* + w0) + u0^2.
  const Scalar magnitude = wt * wt + w0 * w0 + u0 * u0;
  const Scalar raw =
      (scale == Scalar(1) ? (target_velocity - state.velocity) / C : wt - w0) * (wt + w0) + u0 * u0;
  if (detail::quadratic_overflows(u0, w0, wt, raw, magnitude)) {
    return detail::failed<Scalar>(Status::overflow);
  }
  const Scalar discriminant = detail::tangent_as_zero(raw, magnitude);
  if (!(discriminant >= Scalar(0))) return detail::never<Scalar>();
  const Scalar r = std::sqrt(discriminant);
  const Scalar q = wt >= Scalar(0) ? wt + r : wt - r;
  const Scalar radius = r * scale;
  if (q == Scalar(0)) return detail::never<Scalar>();
  // c1 E^2 - 2 w* E - c2 = 0: roots q/c1 and -c2/q. The root (w* + r)/c1 is at u = +r.
  if (!capstep::detail::all_finite(zmp + radius, zmp - radius)) {
    return detail::failed<Scalar>(Status::overflow);
  }
  const Scalar r_q = wt >= Scalar(0) ? radius : -radius;
  return detail::sorted(detail::crossing_from_exponential(C, q, c1, zmp + r_q, target_velocity),
                        detail::crossing_from_exponential(C, -c2, q, zmp - r_q, target_velocity));
}

/// Which crossings earliest_crossing() may pick.
enum class CrossingDirection : unsigned char {
  any,                ///< either root
  velocity_positive,  ///< only a crossing with velocity >= 0 (moving toward +axis)
  velocity_negative,  ///< only a crossing with velocity <= 0
  position_positive,  ///< only a crossing at position >= ZMP (for velocity targets)
  position_negative,  ///< only a crossing at position <= ZMP
};

/// Result of earliest_crossing().
template <typename Scalar>
struct EarliestCrossing {
  Crossing<Scalar> crossing;  ///< exists == false when status != ok
  Status status;              ///< ok, or never_reached (nothing at t >= 0 passing the filter)
};

/// The earliest crossing at time >= 0 that passes `direction` (relative to `zmp` for the
/// position filters). The capture-step balance asks for the lateral crossing with the outward
/// velocity, which is often not the first root.
template <typename Scalar>
[[nodiscard]] inline EarliestCrossing<Scalar> earliest_crossing(
    const Crossings<Scalar>& crossings, CrossingDirection direction = CrossingDirection::any,
    Scalar zmp = Scalar(0)) noexcept {
  for (const Crossing<Scalar>& c : crossings.root) {
    if (!c.exists || c.time < Scalar(0)) continue;
    bool passes = true;
    switch (direction) {
      case CrossingDirection::any: break;
      case CrossingDirection::velocity_positive: passes = c.velocity >= Scalar(0); break;
      case CrossingDirection::velocity_negative: passes = c.velocity <= Scalar(0); break;
      case CrossingDirection::position_positive: passes = c.position >= zmp; break;
      case CrossingDirection::position_negative: passes = c.position <= zmp; break;
    }
    if (passes) return {c, Status::ok};
  }
  return {detail::no_crossing<Scalar>(),
          crossings.status == Status::ok ? Status::never_reached : crossings.status};
}

/// The velocity apex: where x' = 0 and the CoM turns around (the lateral apex, at alpha in the
/// capture-step gait). Exists (status ok) exactly when the CoM does not pass over the ZMP
/// (orbital energy < 0, or at rest), whichever way it moves: `time` > 0 while it moves toward the
/// ZMP (the apex is ahead), < 0 while it moves away (the apex is behind), 0 at the apex. A
/// caller that wants the coming apex checks time > 0. never_reached for orbital energy >= 0
/// with x' != 0; other statuses as time_to_velocity().
template <typename Scalar>
[[nodiscard]] inline EarliestCrossing<Scalar> velocity_apex(Scalar C, const PendulumState<Scalar>& state,
                                                            Scalar zmp) noexcept {
  const Crossings<Scalar> c = time_to_velocity(C, state, zmp, Scalar(0));
  // Only one root has E > 0, so root[0] is the apex whenever it exists.
  return {c.root[0], c.status};
}

/// The position apex: where the CoM passes over the ZMP (the sagittal apex, minimum speed).
/// Exists only for orbital energy >= 0; reports the next passage, or the last one if it is behind
/// (negative time). Statuses as time_to_position().
template <typename Scalar>
[[nodiscard]] inline EarliestCrossing<Scalar> position_apex(Scalar C, const PendulumState<Scalar>& state,
                                                            Scalar zmp) noexcept {
  const Crossings<Scalar> c = time_to_position(C, state, zmp, zmp);
  return {c.root[0], c.status};
}

}  // namespace lipm
}  // namespace capstep
