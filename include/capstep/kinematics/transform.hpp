// Rigid transforms on Eigen fixed-size types: rotations about x/y/z and about any axis,
// translations, composition, inverse, and the rotation logarithm used for orientation errors.
// Thesis 2.2.1.
//
// Departure from the thesis: 2.2.1 prints the roll/pitch/yaw matrices in their passive
// (coordinate-change) form, e.g. roll = [[1,0,0],[0,c,s],[0,-s,c]]. Composed left to right as the
// text describes ("parent, then the joint's rotation on the right"), poses need the active
// right-handed rotations, which are the transposes: rotation_x(phi) = [[1,0,0],[0,c,-s],[0,s,c]].
// A Transform is stored as (rotation, translation) rather than a 4x4 matrix: same algebra,
// 12 numbers instead of 16, and no 0 0 0 1 row to multiply.
#pragma once

#include <cmath>
#include <type_traits>

#include <Eigen/Core>

#include "capstep/scalar.hpp"

namespace capstep {
namespace kinematics {

template <typename Scalar>
using Vector3 = Eigen::Matrix<Scalar, 3, 1>;
template <typename Scalar>
using Matrix3 = Eigen::Matrix<Scalar, 3, 3>;

namespace detail {
/// Blocks template deduction for an argument, so Eigen expressions (e.g. Vector3::Zero()) bind.
template <typename T>
using nondeduced = typename std::common_type<T>::type;
}  // namespace detail

/// A rigid transform `a_from_b`: maps coordinates in frame b to frame a, p_a = R p_b + t.
template <typename Scalar>
struct Transform {
  Matrix3<Scalar> rotation = Matrix3<Scalar>::Identity();  ///< R (orthonormal, det +1)
  Vector3<Scalar> translation = Vector3<Scalar>::Zero();   ///< t, origin of b in a [m]

  static Transform identity() noexcept { return Transform{}; }

  /// p_a = R p_b + t.
  Vector3<Scalar> apply(const Vector3<Scalar>& point_in_b) const noexcept {
    return rotation * point_in_b + translation;
  }

  /// (a_from_b * b_from_c) = a_from_c.
  Transform operator*(const Transform& b_from_c) const noexcept {
    return Transform{rotation * b_from_c.rotation, rotation * b_from_c.translation + translation};
  }

  /// b_from_a = (R^T, -R^T t).
  Transform inverse() const noexcept {
    const Matrix3<Scalar> Rt = rotation.transpose();
    return Transform{Rt, -(Rt * translation)};
  }

  bool all_finite() const noexcept { return capstep::detail::all_finite(rotation, translation); }
};

using Transformf = Transform<float>;
using Transformd = Transform<double>;

/// Active rotation about x from the sine and cosine of its angle (e.g. an IK's own terms). The
/// rotations are filled element by element: Eigen's comma initializer stays an out-of-line call
/// per element on the firmware (arm-none-eabi-gcc -O2, ~15 instructions each).
template <typename Scalar>
inline Matrix3<Scalar> rotation_x(const capstep::detail::SineCosine<Scalar>& sc) noexcept {
  const Scalar c = sc.cos, s = sc.sin;
  Matrix3<Scalar> R;
  R(0, 0) = Scalar(1), R(0, 1) = Scalar(0), R(0, 2) = Scalar(0);
  R(1, 0) = Scalar(0), R(1, 1) = c, R(1, 2) = -s;
  R(2, 0) = Scalar(0), R(2, 1) = s, R(2, 2) = c;
  return R;
}

/// Active rotation about x by `angle` [rad] (roll; transpose of the thesis' printed matrix).
template <typename Scalar>
inline Matrix3<Scalar> rotation_x(Scalar angle) noexcept {
  return rotation_x(capstep::detail::sin_cos(angle));
}

/// Active rotation about y from the sine and cosine of its angle (e.g. an IK's own terms).
template <typename Scalar>
inline Matrix3<Scalar> rotation_y(const capstep::detail::SineCosine<Scalar>& sc) noexcept {
  const Scalar c = sc.cos, s = sc.sin;
  Matrix3<Scalar> R;
  R(0, 0) = c, R(0, 1) = Scalar(0), R(0, 2) = s;
  R(1, 0) = Scalar(0), R(1, 1) = Scalar(1), R(1, 2) = Scalar(0);
  R(2, 0) = -s, R(2, 1) = Scalar(0), R(2, 2) = c;
  return R;
}

/// Active rotation about y by `angle` [rad] (pitch).
template <typename Scalar>
inline Matrix3<Scalar> rotation_y(Scalar angle) noexcept {
  return rotation_y(capstep::detail::sin_cos(angle));
}

/// Active rotation about z from the sine and cosine of its angle (e.g. an IK's own terms).
template <typename Scalar>
inline Matrix3<Scalar> rotation_z(const capstep::detail::SineCosine<Scalar>& sc) noexcept {
  const Scalar c = sc.cos, s = sc.sin;
  Matrix3<Scalar> R;
  R(0, 0) = c, R(0, 1) = -s, R(0, 2) = Scalar(0);
  R(1, 0) = s, R(1, 1) = c, R(1, 2) = Scalar(0);
  R(2, 0) = Scalar(0), R(2, 1) = Scalar(0), R(2, 2) = Scalar(1);
  return R;
}

/// Active rotation about z by `angle` [rad] (yaw).
template <typename Scalar>
inline Matrix3<Scalar> rotation_z(Scalar angle) noexcept {
  return rotation_z(capstep::detail::sin_cos(angle));
}

/// Rotation by `angle` [rad] about the unit vector `axis` (Rodrigues):
/// R = I + sin(a) [k]x + (1 - cos(a)) [k]x^2. `axis` must be unit length.
template <typename Scalar>
inline Matrix3<Scalar> rotation_about(const Vector3<Scalar>& axis, Scalar angle) noexcept {
  const capstep::detail::SineCosine<Scalar> sc = capstep::detail::sin_cos(angle);
  const Scalar c = sc.cos, s = sc.sin, v = Scalar(1) - c;
  const Scalar x = axis.x(), y = axis.y(), z = axis.z();
  Matrix3<Scalar> R;
  R << c + x * x * v, x * y * v - z * s, x * z * v + y * s,  //
      y * x * v + z * s, c + y * y * v, y * z * v - x * s,   //
      z * x * v - y * s, z * y * v + x * s, c + z * z * v;
  return R;
}

/// R = Rz(yaw) Ry(pitch) Rx(roll): the fixed-axis roll, pitch, yaw order of thesis 2.2.1.
template <typename Scalar>
inline Matrix3<Scalar> rotation_rpy(Scalar roll, Scalar pitch, Scalar yaw) noexcept {
  return rotation_z(yaw) * rotation_y(pitch) * rotation_x(roll);
}

/// A pure translation [m].
template <typename Scalar>
inline Transform<Scalar> translation(const Vector3<Scalar>& offset) noexcept {
  return Transform<Scalar>{Matrix3<Scalar>::Identity(), offset};
}

/// A pure translation (x, y, z) [m].
template <typename Scalar>
inline Transform<Scalar> translation(Scalar x, Scalar y, Scalar z) noexcept {
  return translation(Vector3<Scalar>(x, y, z));
}

/// A pure rotation.
template <typename Scalar>
inline Transform<Scalar> rotation(const Matrix3<Scalar>& R) noexcept {
  return Transform<Scalar>{R, Vector3<Scalar>::Zero()};
}

/// The rotation vector (axis * angle, angle in [0, pi]) of R: the logarithm of SO(3), so that
/// rotation_about(log/|log|, |log|) = R. Accurate near 0 (series for angle/sin) and near pi
/// (axis from the symmetric part, where the antisymmetric part vanishes). Finite for any
/// finite R; for a non-finite R it returns zero.
template <typename Scalar>
inline Vector3<Scalar> rotation_log(const Matrix3<Scalar>& R) noexcept {
  const Vector3<Scalar> v(Scalar(0.5) * (R(2, 1) - R(1, 2)), Scalar(0.5) * (R(0, 2) - R(2, 0)),
                          Scalar(0.5) * (R(1, 0) - R(0, 1)));  // sin(angle) * axis
  const Scalar sin_angle = v.norm();
  const Scalar cos_angle = Scalar(0.5) * (R.trace() - Scalar(1));
  if (!std::isfinite(sin_angle) || !std::isfinite(cos_angle)) return Vector3<Scalar>::Zero();
  const Scalar angle = std::atan2(sin_angle, cos_angle);
  if (cos_angle > Scalar(0)) {
    // angle < pi/2: angle / sin(angle) is well conditioned; series below sqrt(eps).
    const Scalar a2 = angle * angle;
    const Scalar scale = sin_angle > std::sqrt(capstep::detail::epsilon<Scalar>())
                             ? angle / sin_angle
                             : Scalar(1) + a2 / Scalar(6);
    return scale * v;
  }
  // angle >= pi/2: (R + R^T)/2 - cos I = (1 - cos) k k^T; take its largest column for k.
  Matrix3<Scalar> B = Scalar(0.5) * (R + R.transpose());
  B.diagonal().array() -= cos_angle;
  int i = 0;
  B.diagonal().maxCoeff(&i);
  Vector3<Scalar> axis = B.col(i);
  const Scalar n = axis.norm();
  if (!(n > Scalar(0))) return Vector3<Scalar>::Zero();
  axis /= n;
  if (axis.dot(v) < Scalar(0)) axis = -axis;  // sign from the antisymmetric part
  return angle * axis;
}

}  // namespace kinematics
}  // namespace capstep
