// The saturating hyperbolic helpers of the LIPM closed forms (lipm::detail): cosh and sinh from
// one expm1, saturated beyond the Scalar's range; tanh and sech, finite for every Ct; saturate().
// Part of capstep/lipm.hpp.
#pragma once

#include <cmath>
#include <limits>

#include "capstep/lipm/pendulum.hpp"  // first, see there
#include "capstep/scalar.hpp"

namespace capstep {
namespace lipm {

namespace detail {

/// cosh(Ct) and sinh(Ct) from one expm1 of |Ct|: accurate for small Ct (no 1 - 1 cancellation
/// in sinh), one transcendental call instead of two. Evaluated at |Ct| and signed by parity,
/// since for Ct << 0 the sum 1 + expm1(Ct) would cancel.
///
/// Saturation: where e^{|Ct|} overflows the Scalar (|Ct| > log(max), 709.8 in double, 88.7 in
/// float) the pair is e^{|Ct| - ln 2} (exact to rounding there, since e^{-2|Ct|} < eps), and where
/// even that overflows, cosh = max(), sinh = +-max() and `saturated` is set: the true values are
/// out of range, and a caller that scales a state by them must report Status::overflow. Callers
/// that only need ratios use tanh_sech(), which never saturates.
template <typename Scalar>
struct HyperbolicPair {
  Scalar cosh;
  Scalar sinh;
  bool saturated;  ///< cosh(Ct) > max(): cosh and |sinh| are max(), not the true values
};

/// The pair from em = expm1(|Ct|), for a caller that needs that expm1 itself.
template <typename Scalar>
inline HyperbolicPair<Scalar> cosh_sinh_from_expm1(Scalar Ct, Scalar em) noexcept {
  const Scalar ax = std::fabs(Ct);
  if (!(em <= std::numeric_limits<Scalar>::max())) {  // overflowed (or |Ct| is NaN)
    const Scalar half = std::exp(ax - Scalar(0.693147180559945309417232121458176568L));
    const bool saturated = !(half <= std::numeric_limits<Scalar>::max());
    const Scalar mag = saturated ? std::numeric_limits<Scalar>::max() : half;
    return {mag, Ct < Scalar(0) ? -mag : mag, saturated};
  }
  const Scalar e = Scalar(1) + em;
  const Scalar half_em = Scalar(0.5) * em;
  const Scalar sinh_abs = half_em * (Scalar(1) + Scalar(1) / e);
  return {Scalar(1) + half_em * (em / e), Ct < Scalar(0) ? -sinh_abs : sinh_abs, false};
}

template <typename Scalar>
inline HyperbolicPair<Scalar> cosh_sinh(Scalar Ct) noexcept {
  return cosh_sinh_from_expm1(Ct, std::expm1(std::fabs(Ct)));  // e^{|Ct|} - 1; +inf beyond log(max)
}

/// tanh(Ct) and sech(Ct) = 1/cosh(Ct): the ratio forms of the closed forms, finite for every Ct
/// (tanh -> +-1, sech -> 0 as |Ct| -> inf; sech = 2q/(1 + q^2), q = e^{-|Ct|}, has no
/// cancellation at either end).
template <typename Scalar>
struct HyperbolicRatios {
  Scalar tanh;
  Scalar sech;
};

template <typename Scalar>
inline HyperbolicRatios<Scalar> tanh_sech(Scalar Ct) noexcept {
  const Scalar q = std::exp(-std::fabs(Ct));
  return {std::tanh(Ct), Scalar(2) * q / (Scalar(1) + q * q)};
}

/// x clamped to [-max(), max()]: the saturated value of a result whose true value is out of the
/// Scalar's range (NaN stays NaN).
template <typename Scalar>
inline Scalar saturate(Scalar x) noexcept {
  const Scalar big = std::numeric_limits<Scalar>::max();
  return capstep::detail::clamp(x, -big, big);
}

}  // namespace detail

}  // namespace lipm
}  // namespace capstep
