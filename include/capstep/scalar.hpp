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

/// The planar vector `v` (x, y) turned by the angle whose sine and cosine `sc` holds:
/// (c x - s y, s x + c y). With the sine and cosine of -yaw it is v re-expressed in a frame turned
/// by yaw about the vertical (a turned support foot, a sole's level frame).
template <typename Vec2, typename Scalar>
inline Vec2 rotate_planar(const SineCosine<Scalar>& sc, const Vec2& v) noexcept {
  return Vec2(sc.cos * v.x() - sc.sin * v.y(), sc.sin * v.x() + sc.cos * v.y());
}

/// atan2 of float arguments by a polynomial: min(|x|, |y|) / max(|x|, |y|) in [0, 1], atan there
/// by Abramowitz & Stegun 4.4.49 (|error| <= 2e-8), then reflected into the quadrant. Within
/// 3.0e-7 rad of the exact value, about libm's atan2f (2.5e-7; both measured over 2e6 random
/// arguments, tests/test_scalar.cpp), with std::atan2's quadrants and signed zeros; a non-finite
/// argument and y = x = 0 go to std::atan2. One division and eight multiply-adds, against
/// newlib's fdlibm atan2f + atanf.
inline float atan2_poly(float y, float x) noexcept {
  const float ax = std::fabs(x), ay = std::fabs(y);
  const bool steep = ay > ax;
  const float big = steep ? ay : ax, small = steep ? ax : ay;
  if (!(big > 0.0f) || !(big <= std::numeric_limits<float>::max())) return std::atan2(y, x);
  const float a = small / big, s = a * a;
  float r = 0.0028662257f;
  r = r * s - 0.0161657367f;
  r = r * s + 0.0429096138f;
  r = r * s - 0.0752896400f;
  r = r * s + 0.1065626393f;
  r = r * s - 0.1420889944f;
  r = r * s + 0.1999355085f;
  r = r * s - 0.3333314528f;
  r = a + a * s * r;
  if (steep) r = 1.57079632679489662f - r;
  if (std::signbit(x)) r = 3.14159265358979324f - r;
  return std::copysign(r, y);
}

/// std::atan2, except float on newlib (the bare-metal firmware): atan2_poly there, where libm's
/// atan2f is the costliest call of the walker's leg IK and CoM estimate.
template <typename Scalar>
inline Scalar atan2(Scalar y, Scalar x) noexcept {
  return std::atan2(y, x);
}
#ifdef _NEWLIB_VERSION
template <>
inline float atan2(float y, float x) noexcept {
  return atan2_poly(y, x);
}
#endif

}  // namespace detail
}  // namespace capstep
