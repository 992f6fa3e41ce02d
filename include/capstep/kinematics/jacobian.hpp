// Analytic Jacobians from joint axes and positions (thesis 2.2.2, eq. 2.7): the velocity of a
// point on frame b and the angular velocity of b, both relative to a reference frame a and
// expressed in a; the Jacobian of a single axis direction (keep the torso upright, the sole level).
//
// Derivation. Joint j (on frame i, unit axis k_j = R_i axis_i, origin o_j = t_i in the root)
// turns every frame below i with angular velocity k_j q'_j, so a point p on b moves with
// k_j x (p - o_j) q'_j when j is an ancestor of b. For p seen from a,
//     p_a = R_a^T (p - o_a),  p_a' = R_a^T (p' - o_a' - w_a x (p - o_a)),
// and for a joint above a the terms o_a' + w_a x (p - o_a) = k_j x (p - o_j) q'_j as well, so
//     J_pos_a(:, j) = s_j R_a^T (k_j x (p - o_j)),   J_rot_a(:, j) = s_j R_a^T k_j,
// s_j = +1 if j is above b only, -1 if above a only, 0 if above both (it moves them rigidly).
// The joints with s_j != 0 are exactly those met walking from a and b up to their common
// ancestor; parents have smaller indices, so "step up whichever index is larger" finds them.
// This is the thesis' cross product of the joint axis with the difference vector, generalised
// to any reference frame (the thesis builds inverted chains for that).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross()

#include "capstep/kinematics/forward.hpp"
#include "capstep/kinematics/transform.hpp"
#include "capstep/kinematics/tree.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace kinematics {

template <typename Scalar, int NumJoints>
using PoseJacobian = Eigen::Matrix<Scalar, 6, NumJoints>;  ///< rows: linear [m/rad], angular [1]
template <typename Scalar, int NumJoints>
using Jacobian3 = Eigen::Matrix<Scalar, 3, NumJoints>;

namespace detail {

/// Calls visit(frame_index, sign) for every jointed frame between `frame` and `reference`
/// (sign +1 on the frame's side, -1 on the reference's side), see the derivation above.
template <typename Tree, typename Visit>
inline void for_each_relative_joint(const Tree& tree, int frame, int reference, Visit&& visit) noexcept {
  using Scalar = typename Tree::scalar_type;
  int b = frame, a = reference;
  while (b != a) {
    if (b > a) {
      if (tree.frame(b).joint >= 0) visit(b, Scalar(1));
      b = tree.frame(b).parent;
    } else {
      if (tree.frame(a).joint >= 0) visit(a, Scalar(-1));
      a = tree.frame(a).parent;
    }
  }
}

/// The joint axis of frame i in root coordinates: a signed column of its rotation when the axis
/// is a unit axis of the frame (the tree's FK shortcut), else the rotated axis.
template <typename Tree, typename Scalar, int NumFrames>
inline Vector3<Scalar> joint_axis_in_root(const Tree& tree, const FramePoses<Scalar, NumFrames>& poses,
                                          int i) noexcept {
  const auto& f = tree.frame(i);
  const Matrix3<Scalar>& R = poses.root_from_frame[i].rotation;
  return f.unit_axis >= 0 ? Vector3<Scalar>(f.axis_sign * R.col(f.unit_axis))
                          : Vector3<Scalar>(R * f.axis_in_frame);
}

template <typename Tree>
inline bool valid_pair(const Tree& tree, int frame, int reference) noexcept {
  return tree.complete() && tree.valid_frame(frame) && tree.valid_frame(reference);
}

/// Rotates the root-coordinate rows of J into `reference` coordinates (R_a^T J).
template <typename Scalar, typename Derived>
inline void rotate_rows_into(const Matrix3<Scalar>& root_R_reference, int reference,
                             Eigen::MatrixBase<Derived>&& rows) noexcept {
  if (reference != 0) rows = (root_R_reference.transpose() * rows).eval();
}

}  // namespace detail

/// 6 x N Jacobian of (velocity of the point `point_in_frame` [m] fixed to `frame`; angular
/// velocity of `frame`), both relative to `reference` and expressed in it. Zero and
/// invalid_parameter for an incomplete tree or a bad frame index.
template <typename Scalar, int NumJoints, int NumFrames>
[[nodiscard]] inline Status jacobian_pose(const KinematicTree<Scalar, NumJoints, NumFrames>& tree,
                                          const FramePoses<Scalar, NumFrames>& poses, int frame,
                                          int reference,
                                          const detail::nondeduced<Vector3<Scalar>>& point_in_frame,
                                          PoseJacobian<Scalar, NumJoints>& J_pose_q) noexcept {
  J_pose_q.setZero();
  if (!detail::valid_pair(tree, frame, reference)) return Status::invalid_parameter;
  const Vector3<Scalar> p = poses.root_from_frame[frame].apply(point_in_frame);
  detail::for_each_relative_joint(tree, frame, reference, [&](int i, Scalar sign) {
    const Transform<Scalar>& X = poses.root_from_frame[i];
    const Vector3<Scalar> k = sign * detail::joint_axis_in_root(tree, poses, i);
    const int j = tree.frame(i).joint;
    J_pose_q.template block<3, 1>(0, j) = k.cross(p - X.translation);
    J_pose_q.template block<3, 1>(3, j) = k;
  });
  const Matrix3<Scalar>& R_a = poses.root_from_frame[reference].rotation;
  detail::rotate_rows_into(R_a, reference, J_pose_q.template topRows<3>());
  detail::rotate_rows_into(R_a, reference, J_pose_q.template bottomRows<3>());
  return Status::ok;
}

/// 3 x N Jacobian of the position of `point_in_frame` [m] on `frame`, in `reference`.
template <typename Scalar, int NumJoints, int NumFrames>
[[nodiscard]] inline Status jacobian_position(const KinematicTree<Scalar, NumJoints, NumFrames>& tree,
                                              const FramePoses<Scalar, NumFrames>& poses, int frame,
                                              int reference,
                                              const detail::nondeduced<Vector3<Scalar>>& point_in_frame,
                                              Jacobian3<Scalar, NumJoints>& J_pos_q) noexcept {
  J_pos_q.setZero();
  if (!detail::valid_pair(tree, frame, reference)) return Status::invalid_parameter;
  const Vector3<Scalar> p = poses.root_from_frame[frame].apply(point_in_frame);
  detail::for_each_relative_joint(tree, frame, reference, [&](int i, Scalar sign) {
    const Transform<Scalar>& X = poses.root_from_frame[i];
    const Vector3<Scalar> k = sign * detail::joint_axis_in_root(tree, poses, i);
    J_pos_q.col(tree.frame(i).joint) = k.cross(p - X.translation);
  });
  detail::rotate_rows_into(poses.root_from_frame[reference].rotation, reference, J_pos_q.topRows(3));
  return Status::ok;
}

/// 3 x N Jacobian of the angular velocity of `frame` relative to `reference`, in `reference`.
template <typename Scalar, int NumJoints, int NumFrames>
[[nodiscard]] inline Status jacobian_orientation(const KinematicTree<Scalar, NumJoints, NumFrames>& tree,
                                                 const FramePoses<Scalar, NumFrames>& poses, int frame,
                                                 int reference,
                                                 Jacobian3<Scalar, NumJoints>& J_rot_q) noexcept {
  J_rot_q.setZero();
  if (!detail::valid_pair(tree, frame, reference)) return Status::invalid_parameter;
  detail::for_each_relative_joint(tree, frame, reference, [&](int i, Scalar sign) {
    J_rot_q.col(tree.frame(i).joint) = sign * detail::joint_axis_in_root(tree, poses, i);
  });
  detail::rotate_rows_into(poses.root_from_frame[reference].rotation, reference, J_rot_q.topRows(3));
  return Status::ok;
}

/// 3 x N Jacobian of the direction d = R_a^T R_b axis_in_frame (a unit vector of `frame`, seen
/// in `reference`): d' = w_rel x d, so J_axis_q = -[d]x J_rot_q.
template <typename Scalar, int NumJoints, int NumFrames>
[[nodiscard]] inline Status jacobian_axis(const KinematicTree<Scalar, NumJoints, NumFrames>& tree,
                                          const FramePoses<Scalar, NumFrames>& poses, int frame,
                                          int reference,
                                          const detail::nondeduced<Vector3<Scalar>>& axis_in_frame,
                                          Jacobian3<Scalar, NumJoints>& J_axis_q) noexcept {
  const Status s = jacobian_orientation(tree, poses, frame, reference, J_axis_q);
  if (s != Status::ok) return s;
  const Vector3<Scalar> d = poses.root_from_frame[reference].rotation.transpose() *
                            (poses.root_from_frame[frame].rotation * axis_in_frame);
  for (int j = 0; j < NumJoints; ++j) {
    const Vector3<Scalar> w = J_axis_q.col(j);
    J_axis_q.col(j) = w.cross(d);
  }
  return Status::ok;
}

}  // namespace kinematics
}  // namespace capstep
