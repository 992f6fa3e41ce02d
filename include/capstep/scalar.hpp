// Scalar helpers shared by every component: finiteness checks and per-Scalar tolerances.
#pragma once

#include <cmath>
#include <limits>

namespace capstep {

/// Standard gravity [m/s^2], the default for pendulum constants.
template <typename Scalar>
inline constexpr Scalar standard_gravity = Scalar(9.80665);

namespace detail {

/// Blocks template argument deduction, so Eigen expressions (Zero(), a + b) bind to Matrix
/// parameters whose Scalar comes from another argument.
template <typename T>
struct type_identity {
  using type = T;
};
template <typename T>
using non_deduced = typename type_identity<T>::type;

template <typename Scalar>
constexpr Scalar epsilon() noexcept {
  return std::numeric_limits<Scalar>::epsilon();
}

template <typename Scalar>
inline bool all_finite(Scalar a) noexcept {
  return std::isfinite(a);
}
template <typename Scalar, typename... Rest>
inline bool all_finite(Scalar a, Rest... rest) noexcept {
  return std::isfinite(a) && all_finite(rest...);
}

template <typename Scalar>
constexpr Scalar clamp(Scalar value, Scalar lo, Scalar hi) noexcept {
  return value < lo ? lo : (value > hi ? hi : value);
}

/// +1 for x >= 0, -1 otherwise (never 0: used to pick a branch).
template <typename Scalar>
constexpr Scalar sign_nonzero(Scalar x) noexcept {
  return x >= Scalar(0) ? Scalar(1) : Scalar(-1);
}

}  // namespace detail
}  // namespace capstep
