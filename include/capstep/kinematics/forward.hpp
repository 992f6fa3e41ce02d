// Forward kinematics of a KinematicTree: every frame's pose in the root in one pass, and the
// pose of any frame relative to any other (also across chains: foot to foot, foot to torso).
// Thesis 2.2.1.
//
// Departure from the thesis: relative poses are always a_from_b = (root_from_a)^-1 root_from_b
// (the thesis' "alternative"), never a walk down an inverted chain with negated angles; one FK
// pass serves every pair.
#pragma once

#include <array>
#include <cmath>

#include <Eigen/Core>

#include "capstep/kinematics/transform.hpp"
#include "capstep/kinematics/tree.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace kinematics {

/// Poses of all frames of a tree in its root frame (identity until the first FK).
template <typename Scalar, int NumFrames>
struct FramePoses {
  std::array<Transform<Scalar>, NumFrames> root_from_frame{};
};

namespace detail {

/// FK without input checks: the tree is complete and q finite; `joint_sin_cos(j)` gives the sine
/// and cosine of q[j] for a unit-axis joint (a general axis turns by rotation_about(q[j])).
template <typename Scalar, int NumJoints, int NumFrames, typename JointSinCos>
inline void forward_kinematics_unchecked(const KinematicTree<Scalar, NumJoints, NumFrames>& tree,
                                         const Eigen::Matrix<Scalar, NumJoints, 1>& q,
                                         FramePoses<Scalar, NumFrames>& poses,
                                         const JointSinCos& joint_sin_cos) noexcept {
  poses.root_from_frame[0] = tree.frame(0).parent_from_frame_at_zero;
  for (int i = 1; i < NumFrames; ++i) {
    const TreeFrame<Scalar>& f = tree.frame(i);
    const Transform<Scalar>& root_from_parent = poses.root_from_frame[f.parent];
    Transform<Scalar>& out = poses.root_from_frame[i];
    // A joint at its parent's origin (a hip's or an ankle's second and third axis): R 0 + t is t.
    out.translation = f.offset_is_zero ? root_from_parent.translation
                                       : root_from_parent.apply(f.parent_from_frame_at_zero.translation);
    if (f.offset_is_translation && f.joint >= 0 && f.unit_axis >= 0) {
      // The common joint: the parent's columns turned straight into this frame's (as below).
      const capstep::detail::SineCosine<Scalar> sc = joint_sin_cos(f.joint);
      const Scalar c = sc.cos, s = f.axis_sign * sc.sin;
      const Matrix3<Scalar>& P = root_from_parent.rotation;
      out.rotation.col(f.unit_axis) = P.col(f.unit_axis);
      out.rotation.col(f.turned_a) = c * P.col(f.turned_a) + s * P.col(f.turned_b);
      out.rotation.col(f.turned_b) = c * P.col(f.turned_b) - s * P.col(f.turned_a);
      continue;
    }
    if (f.offset_is_translation) {
      out.rotation = root_from_parent.rotation;
    } else {
      out.rotation.noalias() = root_from_parent.rotation * f.parent_from_frame_at_zero.rotation;
    }
    if (f.joint < 0) continue;
    if (f.unit_axis < 0) {
      out.rotation = Matrix3<Scalar>(out.rotation * rotation_about(f.axis_in_frame, q[f.joint]));
      continue;
    }
    // R Rot(+-e_k, q): only the two columns other than k turn, by +-q (thesis 2.2.1's roll,
    // pitch and yaw matrices applied on the right).
    const capstep::detail::SineCosine<Scalar> sc = joint_sin_cos(f.joint);
    const Scalar c = sc.cos, s = f.axis_sign * sc.sin;
    const int a = f.turned_a, b = f.turned_b;
    const Vector3<Scalar> col_a = out.rotation.col(a), col_b = out.rotation.col(b);
    out.rotation.col(a) = c * col_a + s * col_b;
    out.rotation.col(b) = c * col_b - s * col_a;
  }
}

template <typename Scalar, int NumJoints, int NumFrames>
inline void forward_kinematics_unchecked(const KinematicTree<Scalar, NumJoints, NumFrames>& tree,
                                         const Eigen::Matrix<Scalar, NumJoints, 1>& q,
                                         FramePoses<Scalar, NumFrames>& poses) noexcept {
  forward_kinematics_unchecked(tree, q, poses, [&q](int j) { return capstep::detail::sin_cos(q[j]); });
}

}  // namespace detail

/// root_from_frame for every frame at joint angles `q` [rad].
/// Returns invalid_parameter for an incomplete tree, invalid_input for a NaN/Inf angle; on
/// error `poses` is left as it was (finite).
template <typename Scalar, int NumJoints, int NumFrames>
[[nodiscard]] inline Status forward_kinematics(const KinematicTree<Scalar, NumJoints, NumFrames>& tree,
                                               const Eigen::Matrix<Scalar, NumJoints, 1>& q,
                                               FramePoses<Scalar, NumFrames>& poses) noexcept {
  if (!tree.complete()) return Status::invalid_parameter;
  if (!capstep::detail::all_finite(q)) return Status::invalid_input;
  detail::forward_kinematics_unchecked(tree, q, poses);
  return Status::ok;
}

/// As above, with each joint's sine and cosine given (sin_cos[j] of q[j], e.g. the terms of the
/// IK that made q: leg::LegIkResult::sin_cos): no libm call for a unit-axis joint.
template <typename Scalar, int NumJoints, int NumFrames>
[[nodiscard]] inline Status forward_kinematics(
    const KinematicTree<Scalar, NumJoints, NumFrames>& tree, const Eigen::Matrix<Scalar, NumJoints, 1>& q,
    const std::array<capstep::detail::SineCosine<Scalar>, static_cast<std::size_t>(NumJoints)>& sin_cos,
    FramePoses<Scalar, NumFrames>& poses) noexcept {
  if (!tree.complete()) return Status::invalid_parameter;
  if (!capstep::detail::all_finite(q)) return Status::invalid_input;
  detail::forward_kinematics_unchecked(tree, q, poses, [&sin_cos](int j) { return sin_cos[j]; });
  return Status::ok;
}

/// Result of relative_pose().
template <typename Scalar>
struct RelativePose {
  Transform<Scalar> a_from_b;  ///< identity when status != ok
  Status status;               ///< ok or invalid_parameter (frame index out of range)
};

/// The pose of frame b in frame a: a_from_b = (root_from_a)^-1 root_from_b.
template <typename Scalar, int NumFrames>
[[nodiscard]] inline RelativePose<Scalar> relative_pose(const FramePoses<Scalar, NumFrames>& poses,
                                                        int frame_a, int frame_b) noexcept {
  if (frame_a < 0 || frame_a >= NumFrames || frame_b < 0 || frame_b >= NumFrames) {
    return {Transform<Scalar>{}, Status::invalid_parameter};
  }
  return {poses.root_from_frame[frame_a].inverse() * poses.root_from_frame[frame_b], Status::ok};
}

}  // namespace kinematics
}  // namespace capstep
