// Closed-form inverse kinematics of the 6-DOF humanoid leg of leg_model.hpp: all six angles
// from the sole pose in the root. The fast path for walking and the oracle of the numeric IK.
// No thesis equation: the thesis solves legs numerically (2.2.2); 5.2.2 (eqs. 5.1-5.3) is a
// planar special case of the knee/ankle step below.
//
// Derivation (q1..q6 = hip yaw, roll, pitch, knee, ankle pitch, ankle roll; t, s = thigh, shin):
//   ankle_in_hip  a = Rz(q1) Rx(q2) Ry(q3) [ (0,0,-t) + Ry(q4) (0,0,-s) ]
//   hip_R_foot    R = Rz(q1) Rx(q2) Ry(q3+q4+q5) Rx(q6)
// The hip seen from the ankle, in foot coordinates, r = -R^T a, depends on q4..q6 only:
//   r = Rx(-q6) Ry(-q5) w,   w = (-t sin q4, 0, s + t cos q4),
// so |r|^2 = t^2 + s^2 + 2 t s cos q4 (knee, q4 in [0, pi]), q6 = atan(r_y / r_z) (|q6| <= pi/2)
// and q5 = atan2(w_x, w_z) - atan2(r_x, sign(r_z) sqrt(r_y^2 + r_z^2)). The hip angles follow from
//   Rz(q1) Rx(q2) Ry(q3) = R Rx(-q6) Ry(-(q4+q5)) =: M
// as the z-x-y Euler angles: q2 = asin(M21), q1 = atan2(-M01, M11), q3 = atan2(-M20, M22).
// Out of reach (|r| > t + s, or |r| < |t - s|) cos q4 is clamped: the leg points at the target
// with the knee stretched (or folded), the sole orientation is still exact, and the ankle ends at
// the reachable point closest to the target ankle position; the clamp is continuous in the target.
// Within reach_tolerance(t, s) = 16 eps (t + s) of the stretched (or folded) length the target
// counts as reached (status ok, reach_error 0): a target made by FK at exactly q4 = 0 lands up to
// a few eps (t + s) beyond t + s by rounding alone (at most 3.4 eps (t + s) measured over 1e5
// random stretched poses, in float and double), and cos q4 is clamped to 1 there.
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "capstep/kinematics/transform.hpp"
#include "capstep/leg/leg_model.hpp"
#include "capstep/scalar.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace leg {

/// Result of leg_ik().
template <typename Scalar>
struct LegIkResult {
  Eigen::Matrix<Scalar, 6, 1> q;  ///< hip yaw, hip roll, hip pitch, knee, ankle pitch, ankle roll [rad]
  Scalar reach_error;             ///< distance of the ankle from its target [m] (0 when reachable)
  Status status;                  ///< ok, unreachable (closest pose), invalid_input, invalid_parameter
  /// sin and cos of each q, from the solve's own terms (each atan2's arguments over their norm,
  /// the knee's clamped cosine), for an FK of q without a libm call; (0, 1) where q is 0 for an
  /// error. They agree with std::sin / std::cos of q within a few eps (tests/kinematics/test_leg.cpp;
  /// on newlib, where float q come from capstep::detail::atan2_poly, within its 3e-7 rad).
  capstep::detail::SineCosine<Scalar> sin_cos[6] = {};
};

namespace detail {

/// sin and cos of atan2(y, x) (0 and 1 for y = x = 0, as atan2 gives 0).
template <typename Scalar>
inline capstep::detail::SineCosine<Scalar> sin_cos_of_atan2(Scalar y, Scalar x, Scalar norm) noexcept {
  if (!(norm > Scalar(0))) return {Scalar(0), Scalar(1)};
  return {y / norm, x / norm};
}

}  // namespace detail

/// How far [m] beyond the stretched length t + s (or short of the folded |t - s|) a target still
/// counts as reachable: 16 eps (t + s), the rounding of the FK and of |r| (see above).
template <typename Scalar>
constexpr Scalar reach_tolerance(Scalar thigh, Scalar shin) noexcept {
  return Scalar(16) * capstep::detail::epsilon<Scalar>() * (thigh + shin);
}

/// The six joint angles that put the sole at `root_from_sole` (a rotation and a position [m]
/// in the root frame the leg hangs from).
template <typename Scalar>
[[nodiscard]] inline LegIkResult<Scalar> leg_ik(
    const LegParameters<Scalar>& params, Side side,
    const kinematics::Transform<Scalar>& root_from_sole) noexcept {
  using V = kinematics::Vector3<Scalar>;
  using kinematics::rotation_x;
  using kinematics::rotation_y;
  using SinCos = capstep::detail::SineCosine<Scalar>;
  LegIkResult<Scalar> out{Eigen::Matrix<Scalar, 6, 1>::Zero(), Scalar(0), Status::ok};
  for (SinCos& sc : out.sin_cos) sc = {Scalar(0), Scalar(1)};
  if (!params.valid()) {
    out.status = Status::invalid_parameter;
    return out;
  }
  if (!root_from_sole.all_finite()) {
    out.status = Status::invalid_input;
    return out;
  }
  const Scalar t = params.thigh_length, s = params.shin_length;
  const kinematics::Matrix3<Scalar>& R = root_from_sole.rotation;
  const V ankle_in_hip = root_from_sole.translation - R * params.sole_for(side) - params.hip_for(side);
  const V r = -(R.transpose() * ankle_in_hip);
  const Scalar L2 = r.squaredNorm();
  const Scalar L = std::sqrt(L2);
  Scalar cos_knee = (L2 - t * t - s * s) / (Scalar(2) * t * s);
  if (cos_knee > Scalar(1) || cos_knee < Scalar(-1)) {
    const Scalar excess = cos_knee > Scalar(0) ? L - (t + s) : std::abs(t - s) - L;
    cos_knee = capstep::detail::clamp(cos_knee, Scalar(-1), Scalar(1));
    if (excess > reach_tolerance(t, s)) {
      out.reach_error = excess;
      out.status = Status::unreachable;
    }
  }
  const Scalar q4 = std::acos(cos_knee);
  const SinCos sc4{std::sqrt((Scalar(1) - cos_knee) * (Scalar(1) + cos_knee)), cos_knee};  // q4 in [0, pi]
  // Principal branch |q6| <= pi/2: u_z takes the sign of r_z (the other branch, q6 + pi with
  // -u_z, turns the foot over).
  const Scalar z_sign = capstep::detail::sign_nonzero(r.z());
  const Scalar q6 = capstep::detail::atan2(z_sign * r.y(), z_sign * r.z());
  const Scalar yz = std::sqrt(r.y() * r.y() + r.z() * r.z());
  const Scalar u_z = z_sign * yz;
  const SinCos sc6 = detail::sin_cos_of_atan2(z_sign * r.y(), z_sign * r.z(), yz);
  // q5 = a - b: w's angle a (|w| = |r| within reach, recomputed for a clamped knee), r's b.
  const Scalar w_x = -t * sc4.sin, w_z = s + t * cos_knee;
  Scalar q5 = capstep::detail::atan2(w_x, w_z) - capstep::detail::atan2(r.x(), u_z);
  const Scalar pi = Scalar(3.14159265358979323846);
  if (q5 > pi) q5 -= Scalar(2) * pi;  // difference of two atan2: back into (-pi, pi]
  if (q5 <= -pi) q5 += Scalar(2) * pi;
  const SinCos a = detail::sin_cos_of_atan2(w_x, w_z, std::sqrt(w_x * w_x + w_z * w_z));
  const SinCos b = detail::sin_cos_of_atan2(r.x(), u_z, L);
  const SinCos sc5{a.sin * b.cos - a.cos * b.sin, a.cos * b.cos + a.sin * b.sin};
  const SinCos sc45{sc4.sin * sc5.cos + sc4.cos * sc5.sin, sc4.cos * sc5.cos - sc4.sin * sc5.sin};
  const kinematics::Matrix3<Scalar> M =
      R * rotation_x(SinCos{-sc6.sin, sc6.cos}) * rotation_y(SinCos{-sc45.sin, sc45.cos});
  const Scalar xy = std::sqrt(M(0, 1) * M(0, 1) + M(1, 1) * M(1, 1));
  const Scalar q1 = capstep::detail::atan2(-M(0, 1), M(1, 1));
  const Scalar q2 = capstep::detail::atan2(M(2, 1), xy);
  const Scalar q3 = capstep::detail::atan2(-M(2, 0), M(2, 2));
  out.q(0) = q1, out.q(1) = q2, out.q(2) = q3, out.q(3) = q4, out.q(4) = q5, out.q(5) = q6;  // no comma init.
  if (!capstep::detail::all_finite(out.q)) {  // cannot happen for finite input; keep the promise anyway
    out.q.setZero();
    out.status = Status::overflow;
    return out;
  }
  out.sin_cos[0] = detail::sin_cos_of_atan2(-M(0, 1), M(1, 1), xy);
  out.sin_cos[1] = detail::sin_cos_of_atan2(M(2, 1), xy, std::sqrt(M(2, 1) * M(2, 1) + xy * xy));
  out.sin_cos[2] =
      detail::sin_cos_of_atan2(-M(2, 0), M(2, 2), std::sqrt(M(2, 0) * M(2, 0) + M(2, 2) * M(2, 2)));
  out.sin_cos[3] = sc4;
  out.sin_cos[4] = sc5;
  out.sin_cos[5] = sc6;
  return out;
}

}  // namespace leg
}  // namespace capstep
