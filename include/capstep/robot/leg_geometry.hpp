// A leg's real geometry from its joint axes: checks that a leg as its maker modelled it (each
// joint an axis line through an anchor, torso frame, zero pose) has the layout capstep's closed-
// form leg (leg_model.hpp) assumes, within a tolerance, and measures it.
//
// Makers put a joint's anchor where its servo sits, anywhere along the axis, so the check
// compares axis LINES, never anchor points. Lines p = a_i + t u_i, p = a_j + s u_j (u unit):
//   d_ij = |(a_j - a_i) . (u_i x u_j)| / |u_i x u_j|          (skew lines)
//   d_ij = |(a_j - a_i) x u_i|                                 (parallel lines)           (1)
// The hip centre is the point closest to the three hip lines, the ankle centre to the two ankle
// lines, in the least-squares sense:  sum_i (I - u_i u_i^T) p = sum_i (I - u_i u_i^T) a_i   (2)
// The knee centre is the point of the knee line closest to the hip centre. The closed form needs
// each axis along its canonical one (yaw z, roll x, pitch y; either sign), the hip lines meeting,
// the ankle lines meeting, the knee and ankle pitch axes parallel to the hip pitch axis (they are
// all along y), the knee and ankle centres straight below the hip centre.
#pragma once

#include <cmath>
#include <utility>

#include <Eigen/Core>

#include "capstep/kinematics/transform.hpp"
#include "capstep/kinematics/tree.hpp"
#include "capstep/leg/leg_model.hpp"
#include "capstep/robot/leg_chain.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace robot {

/// A joint's axis line at the zero pose, torso frame.
template <typename Scalar>
struct AxisLine {
  kinematics::Vector3<Scalar> anchor = kinematics::Vector3<Scalar>::Zero();  ///< a point on it [m]
  kinematics::Vector3<Scalar> axis = kinematics::Vector3<Scalar>::UnitZ();   ///< direction (any length > 0)
};

/// The six joints of one leg, hip yaw .. ankle roll (leg::LegJoint order).
template <typename Scalar>
struct LegAxes {
  AxisLine<Scalar> joint[6];
};

enum class LegGeometryIssue : int {
  none = 0,
  bad_axis,      ///< a non-finite anchor or a zero / non-finite axis
  not_aligned,   ///< an axis is not along its canonical one; miss is the angle [rad]
  axes_miss,     ///< two hip lines or the two ankle lines miss each other; miss by (1) [m]
  not_parallel,  ///< the knee or ankle pitch axis is not parallel to hip pitch; miss [rad]
  offset,        ///< the knee or ankle centre is not below the hip centre; miss [m]
};

constexpr const char* to_string(LegGeometryIssue issue) noexcept {
  switch (issue) {
    case LegGeometryIssue::none: return "none";
    case LegGeometryIssue::bad_axis: return "bad_axis";
    case LegGeometryIssue::not_aligned: return "not_aligned";
    case LegGeometryIssue::axes_miss: return "axes_miss";
    case LegGeometryIssue::not_parallel: return "not_parallel";
    case LegGeometryIssue::offset: return "offset";
  }
  return "unknown";
}

/// Tolerances of check_leg_geometry.
template <typename Scalar>
struct LegGeometryTolerance {
  Scalar distance = Scalar(1e-3);  ///< [m] line misses (1) and centre offsets
  Scalar angle = Scalar(1e-3);     ///< [rad] axis alignment and parallelism
};

/// The check's verdict and the leg as measured (centres and lengths: exact when status is ok;
/// least-squares estimates when only the misses, parallelism or offsets fail; zero when an axis
/// is bad or not aligned).
template <typename Scalar>
struct LegGeometryCheck {
  Status status = Status::invalid_parameter;  ///< ok, invalid_input (bad_axis), invalid_parameter
  LegGeometryIssue issue = LegGeometryIssue::none;
  int joint = -1;                         ///< the joint at fault (leg::LegJoint), -1 when ok
  int other = -1;                         ///< the joint it is measured against, -1 when none
  Scalar miss = Scalar(0);                ///< the measured miss, [m] or [rad] (see issue)
  int axis_sign[6] = {1, 1, 1, 1, 1, 1};  ///< each axis against its canonical one
  kinematics::Vector3<Scalar> hip_centre = kinematics::Vector3<Scalar>::Zero();    ///< (2) [m]
  kinematics::Vector3<Scalar> knee_centre = kinematics::Vector3<Scalar>::Zero();   ///< [m]
  kinematics::Vector3<Scalar> ankle_centre = kinematics::Vector3<Scalar>::Zero();  ///< (2) [m]
  Scalar thigh = Scalar(0);  ///< hip centre to knee centre [m]
  Scalar shin = Scalar(0);   ///< knee centre to ankle centre [m]
};

namespace detail {

/// Distance between two lines with unit directions, (1).
template <typename Scalar>
Scalar line_distance(const AxisLine<Scalar>& a, const AxisLine<Scalar>& b) noexcept {
  const kinematics::Vector3<Scalar> d = b.anchor - a.anchor;
  const kinematics::Vector3<Scalar> n = a.axis.cross(b.axis);
  const Scalar sin_angle = n.norm();
  if (sin_angle > Scalar(1e-6)) return std::fabs(d.dot(n)) / sin_angle;
  return d.cross(a.axis).norm();
}

/// x = A^-1 b for a 3 x 3 A: Gaussian elimination with partial pivoting, the operations of
/// Eigen's PartialPivLU<Matrix3>::solve in its order (the same result bit for bit where the
/// compiler contracts neither into FMAs), written out because Eigen's LU instantiates its
/// dynamic-size kernels even for a fixed 3 x 3 (about a tenth of a user unit's compile time,
/// docs/build_times.md). A zero pivot (A singular) gives non-finite entries, as Eigen's does.
template <typename Scalar>
kinematics::Vector3<Scalar> solve_3x3(Eigen::Matrix<Scalar, 3, 3> a, kinematics::Vector3<Scalar> x) noexcept {
  for (int k = 0; k < 2; ++k) {
    int p = k;  // the first row of largest |a(i, k)|, i >= k
    Scalar largest = std::fabs(a(k, k));
    for (int i = k + 1; i < 3; ++i) {
      if (std::fabs(a(i, k)) > largest) {
        largest = std::fabs(a(i, k));
        p = i;
      }
    }
    if (largest != Scalar(0)) {
      for (int j = 0; j < 3; ++j) std::swap(a(k, j), a(p, j));
      std::swap(x[k], x[p]);  // b's permutation, applied as it is found
      for (int i = k + 1; i < 3; ++i) a(i, k) /= a(k, k);
    }
    for (int i = k + 1; i < 3; ++i) {
      for (int j = k + 1; j < 3; ++j) a(i, j) -= a(i, k) * a(k, j);
    }
  }
  x[1] -= a(1, 0) * x[0];  // L (unit lower), then U, as Eigen's unrolled triangular solves
  x[2] -= a(2, 0) * x[0] + a(2, 1) * x[1];
  x[2] /= a(2, 2);
  x[1] = (x[1] - a(1, 2) * x[2]) / a(1, 1);
  x[0] = (x[0] - (a(0, 1) * x[1] + a(0, 2) * x[2])) / a(0, 0);
  return x;
}

/// The point closest to three lines with unit directions not all parallel, (2).
template <typename Scalar>
kinematics::Vector3<Scalar> closest_point(const AxisLine<Scalar> (&lines)[3]) noexcept {
  Eigen::Matrix<Scalar, 3, 3> A = Eigen::Matrix<Scalar, 3, 3>::Zero();
  kinematics::Vector3<Scalar> b = kinematics::Vector3<Scalar>::Zero();
  for (const AxisLine<Scalar>& line : lines) {
    Eigen::Matrix<Scalar, 3, 3> P;  // I - u u^T, by coefficient (Eigen's outer product: compile time)
    for (int j = 0; j < 3; ++j) {
      for (int i = 0; i < 3; ++i) P(i, j) = (i == j ? Scalar(1) : Scalar(0)) - line.axis[i] * line.axis[j];
    }
    A += P;
    b += P * line.anchor;
  }
  return solve_3x3(A, b);
}

/// The point closest to two non-parallel lines with unit directions: the midpoint of their common
/// perpendicular, (2) for two lines (whose A is singular along u_1 x u_2).
template <typename Scalar>
kinematics::Vector3<Scalar> closest_point(const AxisLine<Scalar>& a, const AxisLine<Scalar>& b) noexcept {
  const kinematics::Vector3<Scalar> w = a.anchor - b.anchor;
  const Scalar c = a.axis.dot(b.axis), den = Scalar(1) - c * c;
  const Scalar da = a.axis.dot(w), db = b.axis.dot(w);
  const Scalar t = (c * db - da) / den, s = (db - c * da) / den;  // a.anchor + t u_a, b.anchor + s u_b
  return (a.anchor + t * a.axis + b.anchor + s * b.axis) / Scalar(2);
}

template <typename Scalar>
kinematics::Vector3<Scalar> closest_on_line(const AxisLine<Scalar>& line,
                                            const kinematics::Vector3<Scalar>& p) noexcept {
  return line.anchor + (p - line.anchor).dot(line.axis) * line.axis;
}

}  // namespace detail

/// Checks and measures one leg (see the file comment); the first fault in chain order is reported.
template <typename Scalar>
[[nodiscard]] inline LegGeometryCheck<Scalar> check_leg_geometry(
    const LegAxes<Scalar>& axes, const LegGeometryTolerance<Scalar>& tolerance = {}) noexcept {
  using V = kinematics::Vector3<Scalar>;
  using namespace leg;
  LegGeometryCheck<Scalar> out;
  const V canonical[6] = {V::UnitZ(), V::UnitX(), V::UnitY(), V::UnitY(), V::UnitY(), V::UnitX()};
  AxisLine<Scalar> line[6];
  auto fail = [&](LegGeometryIssue issue, int joint, int other, Scalar miss) {
    out.issue = issue;
    out.joint = joint;
    out.other = other;
    out.miss = miss;
    out.status = issue == LegGeometryIssue::bad_axis ? Status::invalid_input : Status::invalid_parameter;
    return out;
  };
  for (int k = 0; k < 6; ++k) {
    const Scalar n = axes.joint[k].axis.norm();
    if (!capstep::detail::all_finite(axes.joint[k].anchor, n) || !(n > Scalar(0)))
      return fail(LegGeometryIssue::bad_axis, k, -1, Scalar(0));
    line[k] = {axes.joint[k].anchor, axes.joint[k].axis / n};
    const Scalar dot = line[k].axis.dot(canonical[k]);
    out.axis_sign[k] = dot >= Scalar(0) ? 1 : -1;
    const Scalar angle = line[k].axis.cross(canonical[k]).norm();
    if (!(angle <= tolerance.angle) || dot == Scalar(0))
      return fail(LegGeometryIssue::not_aligned, k, -1, std::asin(angle < Scalar(1) ? angle : Scalar(1)));
  }
  // The centres and lengths first, so a leg that fails below is still measured (the numeric IK
  // takes such a leg; its nominal centres and lengths describe it approximately).
  const AxisLine<Scalar> hip_lines[3] = {line[hip_yaw], line[hip_roll], line[hip_pitch]};
  out.hip_centre = detail::closest_point(hip_lines);
  out.ankle_centre = detail::closest_point(line[ankle_pitch], line[ankle_roll]);
  out.knee_centre = detail::closest_on_line(line[knee], out.hip_centre);
  const V thigh = out.knee_centre - out.hip_centre, shin = out.ankle_centre - out.knee_centre;
  out.thigh = -thigh.z();
  out.shin = -shin.z();
  const int pairs[4][2] = {
      {hip_yaw, hip_roll}, {hip_yaw, hip_pitch}, {hip_roll, hip_pitch}, {ankle_pitch, ankle_roll}};
  for (const auto& p : pairs) {
    const Scalar d = detail::line_distance(line[p[0]], line[p[1]]);
    if (!(d <= tolerance.distance)) return fail(LegGeometryIssue::axes_miss, p[1], p[0], d);
  }
  for (int k : {int(knee), int(ankle_pitch)}) {
    const Scalar angle = line[k].axis.cross(line[hip_pitch].axis).norm();
    if (!(angle <= tolerance.angle)) return fail(LegGeometryIssue::not_parallel, k, hip_pitch, angle);
  }
  const Scalar knee_offset = thigh.template head<2>().norm(), ankle_offset = shin.template head<2>().norm();
  if (!(knee_offset <= tolerance.distance) || !(out.thigh > Scalar(0)))
    return fail(LegGeometryIssue::offset, knee, hip_pitch, knee_offset);
  if (!(ankle_offset <= tolerance.distance) || !(out.shin > Scalar(0)))
    return fail(LegGeometryIssue::offset, ankle_pitch, knee, ankle_offset);
  out.status = Status::ok;
  return out;
}

/// Adds a leg to `tree` from its axis lines as mounted (torso frame, zero pose; parent: the torso
/// frame): each joint frame at its anchor, aligned with the torso at the zero pose, turning about
/// its axis (the canonical direction, unit or not); the sole frame at sole_in_root. The frames
/// follow `chain` from the torso down (leg_chain.hpp); the tree's joint first_joint + k is
/// leg::LegJoint k whatever its place in the chain, so joint vectors stay canonical. For legs the
/// closed form does not fit; the numeric IK solves them. The knee is limited to [0, pi] (the
/// leg's natural bend, as leg::add_leg does). invalid_parameter also for an invalid chain.
template <typename Scalar, int NumJoints, int NumFrames>
[[nodiscard]] inline leg::LegFrames add_leg_from_axes(
    kinematics::KinematicTree<Scalar, NumJoints, NumFrames>& tree, int parent, const LegAxes<Scalar>& axes,
    const kinematics::Vector3<Scalar>& sole_in_root,
    const LegChainOrder& chain = canonical_leg_chain) noexcept {
  leg::LegFrames out{{-1, -1, -1, -1, -1, -1}, -1, tree.joint_count(), Status::invalid_parameter};
  if (!capstep::detail::all_finite(sole_in_root) || !chain.valid()) return out;
  kinematics::Vector3<Scalar> at_point = kinematics::Vector3<Scalar>::Zero();  // the parent frame's origin
  int at = parent;
  for (int n = 0; n < 6; ++n) {
    const int k = chain.joint[n];
    const AxisLine<Scalar>& line = axes.joint[k];
    if (!capstep::detail::all_finite(line.anchor)) return out;
    const kinematics::FrameId id = tree.add_revolute_as(
        out.first_joint + k, at, kinematics::translation<Scalar>(line.anchor - at_point), line.axis);
    if (id.status != Status::ok) return out;
    out.joint_frame[k] = at = id.frame;
    at_point = line.anchor;
  }
  const Scalar pi = Scalar(3.14159265358979323846);
  if (tree.set_joint_limits(out.first_joint + leg::knee, Scalar(0), pi) != Status::ok) return out;
  const kinematics::FrameId sole =
      tree.add_fixed(at, kinematics::translation<Scalar>(sole_in_root - at_point));
  if (sole.status != Status::ok) return out;
  out.sole = sole.frame;
  out.status = Status::ok;
  return out;
}

}  // namespace robot
}  // namespace capstep
