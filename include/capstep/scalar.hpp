// Scalar helpers shared by every component: finiteness checks, per-Scalar tolerances, and sin and
// cos of one angle in one call.
#pragma once

#include <cmath>
#include <limits>
#include <type_traits>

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
inline std::enable_if_t<std::is_arithmetic<Scalar>::value, bool> all_finite(Scalar a) noexcept {
  return std::isfinite(a);
}
/// Every coefficient of an Eigen matrix or expression finite. Branch-free: x * 0 is 0 for a
/// finite x and NaN for an infinite or NaN one. Inlined for fixed sizes, where Eigen's
/// allFinite() became an out-of-line call per check (x86 callgrind: 770 instructions of a walker
/// update went to those calls).
template <typename Matrix>
inline auto all_finite(const Matrix& m) noexcept -> decltype(m.coeff(0, 0), m.rows(), m.cols(), bool()) {
  using Scalar = std::decay_t<decltype(m.coeff(0, 0))>;
  Scalar zero_if_finite = Scalar(0);
  for (decltype(m.cols()) c = 0; c < m.cols(); ++c) {
    for (decltype(m.rows()) r = 0; r < m.rows(); ++r) zero_if_finite += m.coeff(r, c) * Scalar(0);
  }
  return zero_if_finite == Scalar(0);
}
template <typename First, typename Second, typename... Rest>
inline bool all_finite(const First& a, const Second& b, const Rest&... rest) noexcept {
  return all_finite(a) && all_finite(b, rest...);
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

/// sin(angle) and cos(angle) [rad] of one angle.
template <typename Scalar>
struct SineCosine {
  Scalar sin;
  Scalar cos;
};

/// Both in one libm call, sincos(f), where the compiler has the builtin: the C library computes
/// the pair with the same code as sin and cos, so the results are the same bit for bit, at about
/// the cost of one. GCC merges a sin and a cos of one angle itself only at -O1 and above and only
/// for a C library it knows has sincos (glibc); on newlib (arm-none-eabi) it calls both.
template <typename Scalar>
inline SineCosine<Scalar> sin_cos(Scalar angle) noexcept {
  return {std::sin(angle), std::cos(angle)};
}
#if defined(__GNUC__) && !defined(__clang__)  // clang 14 has no __builtin_sincos
template <>
inline SineCosine<float> sin_cos(float angle) noexcept {
  SineCosine<float> r;
  __builtin_sincosf(angle, &r.sin, &r.cos);
  return r;
}
template <>
inline SineCosine<double> sin_cos(double angle) noexcept {
  SineCosine<double> r;
  __builtin_sincos(angle, &r.sin, &r.cos);
  return r;
}
#endif

}  // namespace detail
}  // namespace capstep
