// Interpolation curves on the step phase [0, 1]: value, first and second derivative w.r.t. phase.
// Thesis 4.4.3, 4.5.2, 4.6 and figures 4.2/4.3 (the thesis gives the curves in words only; the
// closed forms below are ours, derived from that text, and each doc comment says where it departs).
//
// Every curve is dimensionless: scale the value by the step's amplitude [m] and, for a phase
// p = t / T of a step of duration T [s], divide the first derivative by T and the second by T^2 to
// get [m/s] and [m/s^2].
//
// Common behaviour (all curves):
//  - phase in [0, 1]: the formula; at exactly 0 and 1 the derivatives are the one-sided ones
//    stated in each doc comment, and the boundary values are exact (no rounding residue);
//  - phase < 0 or > 1 (including +-Inf): clamped to the nearest end, derivatives 0, status ok;
//  - NaN phase: the value at phase 0, derivatives 0, status invalid_input;
//  - a shape parameter out of its stated range is clamped into it (NaN: the stated fallback), the
//    sample is computed with the clamped value and the status is invalid_parameter.
// Outputs are finite for every input. Scalar = float evaluates in float only (no promotion).
#pragma once

#include <cmath>

#include "capstep/scalar.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace curves {

/// One sample of a curve.
template <typename Scalar>
struct CurveSample {
  Scalar value;              ///< curve value [-]
  Scalar first_derivative;   ///< d value / d phase [-]
  Scalar second_derivative;  ///< d^2 value / d phase^2 [-]
  Status status;             ///< ok, invalid_input (NaN phase) or invalid_parameter
};

using CurveSamplef = CurveSample<float>;
using CurveSampled = CurveSample<double>;

namespace detail {

template <typename Scalar>
inline constexpr Scalar pi = Scalar(3.141592653589793238462643383279502884L);

/// The phase after clamping; `moving` is false outside [0, 1] (and for NaN): derivatives are 0.
template <typename Scalar>
struct Phase {
  Scalar phase;
  bool moving;
  Status status;
};

template <typename Scalar>
constexpr Phase<Scalar> clamp_phase(Scalar phase) noexcept {
  if (phase != phase) return {Scalar(0), false, Status::invalid_input};
  if (phase < Scalar(0)) return {Scalar(0), false, Status::ok};
  if (phase > Scalar(1)) return {Scalar(1), false, Status::ok};
  return {phase, true, Status::ok};
}

/// A shape parameter clamped into [lo, hi] (NaN -> fallback), with ok / invalid_parameter.
template <typename Scalar>
struct Parameter {
  Scalar value;
  Status status;
};

template <typename Scalar>
constexpr Parameter<Scalar> clamp_parameter(Scalar value, Scalar lo, Scalar hi, Scalar fallback) noexcept {
  if (value != value) return {fallback, Status::invalid_parameter};
  if (value < lo) return {lo, Status::invalid_parameter};
  if (value > hi) return {hi, Status::invalid_parameter};
  return {value, Status::ok};
}

/// Assembles the sample: zero derivatives when not moving; a NaN phase outranks a bad parameter.
template <typename Scalar>
constexpr CurveSample<Scalar> finish(const Phase<Scalar>& p, Scalar value, Scalar first, Scalar second,
                                     Status parameter_status = Status::ok) noexcept {
  const Status status = p.status != Status::ok ? p.status : parameter_status;
  if (!p.moving) return {value, Scalar(0), Scalar(0), status};
  return {value, first, second, status};
}

template <typename Scalar>
using SinCos = capstep::detail::SineCosine<Scalar>;

/// sin(pi p), cos(pi p) for p in [0, 1], evaluated at min(p, 1 - p) (1 - p is exact there), so
/// sin is exactly 0 at both ends and cos exactly +-1.
template <typename Scalar>
inline SinCos<Scalar> half_turn(Scalar p) noexcept {
  const bool upper = p > Scalar(0.5);
  const Scalar x = pi<Scalar> * (upper ? Scalar(1) - p : p);
  const capstep::detail::SineCosine<Scalar> sc = capstep::detail::sin_cos(x);
  return {sc.sin, upper ? -sc.cos : sc.cos};
}

/// sin(2 pi p), cos(2 pi p) for p in [0, 1], exact at both ends (same reflection).
template <typename Scalar>
inline SinCos<Scalar> full_turn(Scalar p) noexcept {
  const bool upper = p > Scalar(0.5);
  const Scalar x = Scalar(2) * pi<Scalar> * (upper ? Scalar(1) - p : p);
  const capstep::detail::SineCosine<Scalar> sc = capstep::detail::sin_cos(x);
  return {upper ? -sc.sin : sc.sin, sc.cos};
}

/// The quintic 10p^3 - 15p^4 + 6p^5 and its derivatives, for p already in [0, 1].
template <typename Scalar>
constexpr CurveSample<Scalar> quintic_unchecked(Scalar p) noexcept {
  const Scalar p2 = p * p;
  const Scalar q = Scalar(1) - p;  // exact 0 at p = 1
  // value = p^3 (6p^2 - 15p + 10); 1 - value = q^3 (6q^2 - 15q + 10) by symmetry: use the form
  // that is exact at the nearer end.
  const Scalar value = p <= Scalar(0.5)
                           ? p2 * p * (Scalar(10) + p * (Scalar(-15) + Scalar(6) * p))
                           : Scalar(1) - q * q * q * (Scalar(10) + q * (Scalar(-15) + Scalar(6) * q));
  const Scalar pq = p * q;
  return {value, Scalar(30) * pq * pq, Scalar(60) * pq * (q - p), Status::ok};
}

}  // namespace detail

/// Smoothstep 3p^2 - 2p^3 (cubic Hermite, 0 -> 1).
/// Boundary: f(0) = 0, f(1) = 1, f'(0) = f'(1) = 0, f''(0) = 6, f''(1) = -6.
/// Range [0, 1], monotone, f'(1/2) = 3/2 (the maximum).
template <typename Scalar>
[[nodiscard]] constexpr CurveSample<Scalar> smoothstep(Scalar phase) noexcept {
  const detail::Phase<Scalar> p = detail::clamp_phase(phase);
  const Scalar x = p.phase;
  const Scalar q = Scalar(1) - x;
  // 3x^2 - 2x^3 = x^2 (3 - 2x), and 1 - f(x) = f(1 - x): exact at both ends.
  const Scalar value = x <= Scalar(0.5) ? x * x * (Scalar(3) - Scalar(2) * x)
                                        : Scalar(1) - q * q * (Scalar(3) - Scalar(2) * q);
  return detail::finish(p, value, Scalar(6) * x * q, Scalar(6) * (q - x));
}

/// Quintic minimum-jerk curve 10p^3 - 15p^4 + 6p^5 (0 -> 1; the rest-to-rest profile that
/// minimises the integral of the squared third derivative).
/// Boundary: f(0) = 0, f(1) = 1, f'(0) = f'(1) = 0, f''(0) = f''(1) = 0.
/// Range [0, 1], monotone, f'(1/2) = 15/8 (the maximum).
template <typename Scalar>
[[nodiscard]] constexpr CurveSample<Scalar> quintic(Scalar phase) noexcept {
  const detail::Phase<Scalar> p = detail::clamp_phase(phase);
  const CurveSample<Scalar> s = detail::quintic_unchecked(p.phase);
  return detail::finish(p, s.value, s.first_derivative, s.second_derivative);
}

/// Linear-plus-sine blend f(p) = p - w sin(2 pi p) / (2 pi), 0 -> 1; w = 0 is linear, w = 1 the
/// cycloidal profile (rest to rest with zero acceleration at both ends), w < 0 is fastest at the
/// ends. (Not in the thesis; a one-parameter relative of its sagittal curve.)
/// Boundary: f(0) = 0, f(1) = 1, f'(0) = f'(1) = 1 - w, f''(0) = f''(1) = 0; f'(1/2) = 1 + w.
/// Range [0, 1] and monotone for w in [-1, 1] (the valid range; NaN falls back to w = 1).
template <typename Scalar>
[[nodiscard]] inline CurveSample<Scalar> linear_sine_blend(
    Scalar phase, capstep::detail::non_deduced<Scalar> sine_weight) noexcept {
  const detail::Phase<Scalar> p = detail::clamp_phase(phase);
  const detail::Parameter<Scalar> w = detail::clamp_parameter(sine_weight, Scalar(-1), Scalar(1), Scalar(1));
  const detail::SinCos<Scalar> t = detail::full_turn(p.phase);
  const Scalar two_pi = Scalar(2) * detail::pi<Scalar>;
  return detail::finish(p, p.phase - w.value * t.sin / two_pi, Scalar(1) - w.value * t.cos,
                        two_pi * w.value * t.sin, w.status);
}

/// The thesis' sagittal (x) curve (4.4.3, 4.6, fig. 4.3a): linear plus a cosine on [-pi, 0],
/// scaled to run 0 -> 1 with the highest speed at support exchange:
///     f(p) = p + (r - 1) (p - g(p)),   g(p) = (1 + cos(pi p - pi)) / 2 = (1 - cos(pi p)) / 2,
/// where r = `exchange_slope` = f'(0) = f'(1), the phase rate at support exchange relative to the
/// mean rate 1 (r = 1: linear; r = 0: pure cosine ease; the thesis gives no weight, so it is a
/// parameter here; an LIPM passing its apex at mid-step has r = (CT/2) / tanh(CT/2)).
/// Boundary: f(0) = 0, f(1) = 1, f'(0) = f'(1) = r, f''(0) = -(r - 1) pi^2 / 2,
/// f''(1) = +(r - 1) pi^2 / 2; f'(1/2) = r - (r - 1) pi / 2.
/// Range [0, 1] and monotone for r in [0, pi / (pi - 2)] (the valid range; at the upper end
/// f'(1/2) = 0). NaN falls back to r = 2.
template <typename Scalar>
[[nodiscard]] inline CurveSample<Scalar> sagittal(
    Scalar phase, capstep::detail::non_deduced<Scalar> exchange_slope = Scalar(2)) noexcept {
  const detail::Phase<Scalar> p = detail::clamp_phase(phase);
  const Scalar pi = detail::pi<Scalar>;
  const detail::Parameter<Scalar> r =
      detail::clamp_parameter(exchange_slope, Scalar(0), pi / (pi - Scalar(2)), Scalar(2));
  const Scalar k = r.value - Scalar(1);
  const detail::SinCos<Scalar> t = detail::half_turn(p.phase);
  const Scalar g = Scalar(0.5) * (Scalar(1) - t.cos);  // exactly 0 and 1 at the ends
  const Scalar half_pi = Scalar(0.5) * pi;
  return detail::finish(p, p.phase + k * (p.phase - g), Scalar(1) + k * (Scalar(1) - half_pi * t.sin),
                        -k * half_pi * pi * t.cos, r.status);
}

/// The thesis' lateral (y) curve (4.5.2, 4.6): a sine on [0, pi], f(p) = sin(pi p); scale by
/// the lateral swing amplitude (the thesis takes it comparable to the pendulum's).
/// Boundary: f(0) = f(1) = 0, f'(0) = pi, f'(1) = -pi, f''(0) = f''(1) = 0.
/// Range [0, 1]; the peak f(1/2) = 1.
template <typename Scalar>
[[nodiscard]] inline CurveSample<Scalar> lateral(Scalar phase) noexcept {
  const detail::Phase<Scalar> p = detail::clamp_phase(phase);
  const Scalar pi = detail::pi<Scalar>;
  const detail::SinCos<Scalar> t = detail::half_turn(p.phase);
  return detail::finish(p, t.sin, pi * t.cos, -pi * pi * t.sin);
}

/// The thesis' swing-foot lift (z) curve (4.4.3, fig. 4.2): a sine on [-pi/2, 3pi/2], shifted and
/// scaled to run 0 -> 1 -> 0:  f(p) = (1 + sin(2 pi p - pi/2)) / 2 = (1 - cos(2 pi p)) / 2.
/// Boundary: f(0) = f(1) = 0, f'(0) = f'(1) = 0, f''(0) = f''(1) = 2 pi^2.
/// Range [0, 1]; the peak f(1/2) = 1. Scale by the lift height [m].
template <typename Scalar>
[[nodiscard]] inline CurveSample<Scalar> lift(Scalar phase) noexcept {
  const detail::Phase<Scalar> p = detail::clamp_phase(phase);
  const Scalar pi = detail::pi<Scalar>;
  const detail::SinCos<Scalar> t = detail::full_turn(p.phase);
  return detail::finish(p, Scalar(0.5) * (Scalar(1) - t.cos), pi * t.sin, Scalar(2) * pi * pi * t.cos);
}

namespace detail {

/// Constants of the thesis' push curve h(s) = sin(Θ s) + κ s, Θ = 1.7 pi, κ = -sin Θ = sin(0.3 pi)
/// = (1 + √5)/4, so h(0) = h(1) = 0. Its maximum is at s* = acos(-κ/Θ)/Θ, its minimum at
/// (2pi - acos(-κ/Θ))/Θ (tests recompute all of these independently).
template <typename Scalar>
struct PushShape {
  static constexpr Scalar theta = Scalar(5.340707511102648L);            // 1.7 pi
  static constexpr Scalar kappa = Scalar(0.8090169943749474241L);        // -sin(1.7 pi)
  static constexpr Scalar cos_theta = Scalar(0.5877852522924731292L);    // cos(1.7 pi)
  static constexpr Scalar h_max = Scalar(1.2494415497658067L);           // h(s*)
  static constexpr Scalar natural_depth = Scalar(0.23823191293498644L);  // -h_min / h_max
  static constexpr Scalar blend_begin = Scalar(0.5);  // the push weight moves on [0.5, 0.7],
  static constexpr Scalar blend_end = Scalar(0.7);    // between the peak and h's zero (0.70117)
};

}  // namespace detail

/// The thesis' natural push depth: the raw curve's trough over its peak, 0.2382...
template <typename Scalar>
inline constexpr Scalar push_lift_thesis_depth = detail::PushShape<Scalar>::natural_depth;

/// The thesis' "push into the ground" lift curve (4.6, fig. 4.3b): a sine on [0, 1.7 pi] plus the
/// linear term that brings it back to 0, of a warped argument s = w(p):
///     h(s) = sin(1.7 pi s) + κ s,   κ = -sin(1.7 pi),   w(p) = p + warp p (1 - p),
/// normalised to peak 1. Departures from the thesis (which gives no numbers): the trough depth is
/// the parameter `push_depth` d (relative to the peak; the raw curve's is d0 =
/// push_lift_thesis_depth): f = m(s) h(s) / h_max with a weight m = 1 on [0, 0.5], m = d / d0 on
/// [0.7, 1], and a quintic blend in between, where h > 0, so the curve stays C^2 and the trough is
/// exactly -d; the warp is a parameter (the thesis only says the argument is "not linear").
/// d = 0 lands softly at s = 0.7 (zero velocity and acceleration) and stays at 0: a double support.
/// Boundary, with K1 = (Θ + κ)/h_max, K2 = (Θ cos Θ + κ)/h_max, K3 = κ Θ^2/h_max, Θ = 1.7 pi:
///     f(0) = f(1) = 0 exactly, f'(0) = (1 + warp) K1, f''(0) = -2 warp K1,
///     f'(1) = (d/d0)(1 - warp) K2, f''(1) = (d/d0) ((1 - warp)^2 K3 - 2 warp K2).
/// Range [-d, 1]: the peak is 1, the trough -d (for d > 0; d = 0 gives [0, 1]).
/// Valid: push_depth in [0, 1] (NaN falls back to d0), warp in [-1, 1] (NaN falls back to 0.5;
/// warp > 0 lifts faster after support exchange and lands slower).
template <typename Scalar>
[[nodiscard]] inline CurveSample<Scalar> push_lift(
    Scalar phase, capstep::detail::non_deduced<Scalar> push_depth,
    capstep::detail::non_deduced<Scalar> warp = Scalar(0.5)) noexcept {
  using Shape = detail::PushShape<Scalar>;
  const detail::Phase<Scalar> p = detail::clamp_phase(phase);
  const detail::Parameter<Scalar> d =
      detail::clamp_parameter(push_depth, Scalar(0), Scalar(1), Shape::natural_depth);
  const detail::Parameter<Scalar> k = detail::clamp_parameter(warp, Scalar(-1), Scalar(1), Scalar(0.5));
  const Status parameter_status = d.status != Status::ok ? d.status : k.status;

  // Warped argument: s(0) = 0 and s(1) = 1 exactly, s' >= 0 (> 0 inside) for |warp| <= 1.
  const Scalar x = p.phase;
  const Scalar s = x + k.value * x * (Scalar(1) - x);
  const Scalar ds = Scalar(1) + k.value * (Scalar(1) - Scalar(2) * x);
  const Scalar dds = Scalar(-2) * k.value;

  // h and its s-derivatives. Near s = 1 in terms of t = 1 - s, where sin(Θ(1 - t)) expands to
  // -κ cos(Θt) - cos(Θ) sin(Θt): exactly 0 at t = 0, and no cancellation of two O(1) terms.
  const Scalar th = Shape::theta;
  Scalar h = Scalar(0), dh = Scalar(0), ddh = Scalar(0);
  if (s < Shape::blend_end) {
    const Scalar a = th * s;
    const capstep::detail::SineCosine<Scalar> sc = capstep::detail::sin_cos(a);
    const Scalar sa = sc.sin, ca = sc.cos;
    h = sa + Shape::kappa * s;
    dh = th * ca + Shape::kappa;
    ddh = -th * th * sa;
  } else {
    const Scalar t = Scalar(1) - s;
    const Scalar a = th * t;
    const capstep::detail::SineCosine<Scalar> sc = capstep::detail::sin_cos(a);
    const Scalar sa = sc.sin, ca = sc.cos;
    h = Shape::kappa * ((Scalar(1) - ca) - t) - Shape::cos_theta * sa;
    dh = Shape::kappa * (Scalar(1) - th * sa) + Shape::cos_theta * th * ca;
    ddh = th * th * (Shape::kappa * ca + Shape::cos_theta * sa);
  }

  // Weight m(s) from 1 to mu = d / d0 (a quintic in s on [blend_begin, blend_end]).
  const Scalar mu = d.value / Shape::natural_depth;
  const Scalar width = Shape::blend_end - Shape::blend_begin;
  Scalar m = Scalar(1), dm = Scalar(0), ddm = Scalar(0);
  if (s >= Shape::blend_end) {
    m = mu;
  } else if (s > Shape::blend_begin) {
    const CurveSample<Scalar> q = detail::quintic_unchecked((s - Shape::blend_begin) / width);
    m = Scalar(1) + (mu - Scalar(1)) * q.value;
    dm = (mu - Scalar(1)) * q.first_derivative / width;
    ddm = (mu - Scalar(1)) * q.second_derivative / (width * width);
  }

  const Scalar inv = Scalar(1) / Shape::h_max;
  const Scalar F = m * h * inv;
  const Scalar dF = (dm * h + m * dh) * inv;
  const Scalar ddF = (ddm * h + Scalar(2) * dm * dh + m * ddh) * inv;
  return detail::finish(p, F, dF * ds, ddF * ds * ds + dF * dds, parameter_status);
}

/// The phase at which push_lift(., push_depth, warp) first comes back to the ground: where the swing
/// foot touches down, for every push_depth > 0 (the weight m(s) is positive, so the zero is h's,
/// s0 = 0.7011750..., found by Newton's method on h), through the warped argument s = p + warp p (1 - p)
/// solved for p. 0.5793 at the default warp 0.5; the rest of the step pushes into the ground.
/// (push_depth 0 lands at s = blend_end = 0.7 instead, 0.16% earlier in s.) warp is clamped to [-1, 1].
template <typename Scalar>
[[nodiscard]] inline Scalar push_lift_touchdown(
    capstep::detail::non_deduced<Scalar> warp = Scalar(0.5)) noexcept {
  using Shape = detail::PushShape<Scalar>;
  Scalar s = Shape::blend_end;  // h(0.7) > 0 and h is decreasing there: Newton converges from it
  for (int i = 0; i < 8; ++i) {
    const capstep::detail::SineCosine<Scalar> sc = capstep::detail::sin_cos(Shape::theta * s);
    const Scalar h = sc.sin + Shape::kappa * s;
    const Scalar dh = Shape::theta * sc.cos + Shape::kappa;
    s -= h / dh;
  }
  const Scalar w = std::isnan(warp) ? Scalar(0.5) : capstep::detail::clamp(warp, Scalar(-1), Scalar(1));
  // w p^2 - (1 + w) p + s = 0: its root in [0, 1], in the form without cancellation (and p = s at w = 0).
  const Scalar b = Scalar(1) + w;
  return Scalar(2) * s / (b + std::sqrt(b * b - Scalar(4) * w * s));
}

}  // namespace curves
}  // namespace capstep
