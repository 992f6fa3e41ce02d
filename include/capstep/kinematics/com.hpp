// Whole-body centre of mass in any frame and its Jacobian. Thesis 2.4.1 (F_com = sum F_c /
// sum m_c) and 2.3 ("express the joint's effect on the centre of mass").
//
// Derivation. c = sum_i m_i c_i / M with c_i the link CoM in the root. Joint j on frame f
// moves the subtree below f rigidly, so dc/dq_j = k_j x (S_f - M_f o_j) / M, where M_f and
// S_f = sum m_i c_i are the subtree's mass and first moment (one backward pass, children have
// larger indices). Seen from a reference frame a, c_a = R_a^T (c - o_a); as in jacobian.hpp the
// joints above a additionally contribute -k_j x (c - o_j), and the result is rotated by R_a^T.
#pragma once

#include <array>

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross()

#include "capstep/kinematics/forward.hpp"
#include "capstep/kinematics/jacobian.hpp"
#include "capstep/kinematics/transform.hpp"
#include "capstep/kinematics/tree.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace kinematics {

/// Result of center_of_mass().
template <typename Scalar>
struct CenterOfMass {
  Vector3<Scalar> com_in_reference;  ///< [m]; zero when status != ok
  Scalar mass;                       ///< total mass [kg]
  Status status;                     ///< ok, invalid_parameter (bad frame, no mass)
};

/// Each frame's first moment m_i c_i (its mass times its link CoM in the root): the terms of the
/// CoM, of its Jacobian and of the static joint torques (gait/gravity_feedforward.hpp), computed
/// once per FK pass where several of them are needed.
template <typename Scalar, int NumFrames>
struct LinkMoments {
  std::array<Vector3<Scalar>, NumFrames> moment{};  ///< [kg m], root frame
};

template <typename Scalar, int NumJoints, int NumFrames>
inline void link_moments(const KinematicTree<Scalar, NumJoints, NumFrames>& tree,
                         const FramePoses<Scalar, NumFrames>& poses,
                         LinkMoments<Scalar, NumFrames>& out) noexcept {
  for (int i = 0; i < NumFrames; ++i) {
    if (tree.frame(i).mass == Scalar(0)) {  // a massless frame (a sole): 0 without the product
      out.moment[i].setZero();
      continue;
    }
    out.moment[i] = tree.frame(i).mass * poses.root_from_frame[i].apply(tree.frame(i).com_in_frame);
  }
}

/// Whole-body centre of mass, expressed in `reference`, from the link moments of `poses`.
template <typename Scalar, int NumJoints, int NumFrames>
[[nodiscard]] inline CenterOfMass<Scalar> center_of_mass(
    const KinematicTree<Scalar, NumJoints, NumFrames>& tree, const FramePoses<Scalar, NumFrames>& poses,
    const LinkMoments<Scalar, NumFrames>& moments, int reference = 0) noexcept {
  const Scalar M = tree.total_mass();
  if (!tree.complete() || !tree.valid_frame(reference) || !(M > Scalar(0))) {
    return {Vector3<Scalar>::Zero(), M, Status::invalid_parameter};
  }
  Vector3<Scalar> moment = Vector3<Scalar>::Zero();
  for (int i = 0; i < NumFrames; ++i) moment += moments.moment[i];
  const Vector3<Scalar> com_in_root = moment / M;
  if (reference == 0) return {com_in_root, M, Status::ok};  // root_from_root is the identity
  return {poses.root_from_frame[reference].inverse().apply(com_in_root), M, Status::ok};
}

/// Whole-body centre of mass, expressed in `reference`.
template <typename Scalar, int NumJoints, int NumFrames>
[[nodiscard]] inline CenterOfMass<Scalar> center_of_mass(
    const KinematicTree<Scalar, NumJoints, NumFrames>& tree, const FramePoses<Scalar, NumFrames>& poses,
    int reference = 0) noexcept {
  LinkMoments<Scalar, NumFrames> moments;
  link_moments(tree, poses, moments);
  return center_of_mass(tree, poses, moments, reference);
}

/// 3 x N Jacobian of the whole-body CoM expressed in `reference`. Zero and invalid_parameter
/// for a bad frame or a massless tree.
template <typename Scalar, int NumJoints, int NumFrames>
[[nodiscard]] inline Status jacobian_com(const KinematicTree<Scalar, NumJoints, NumFrames>& tree,
                                         const FramePoses<Scalar, NumFrames>& poses, int reference,
                                         Jacobian3<Scalar, NumJoints>& J_com_q) noexcept {
  J_com_q.setZero();
  const Scalar M = tree.total_mass();
  if (!tree.complete() || !tree.valid_frame(reference) || !(M > Scalar(0))) {
    return Status::invalid_parameter;
  }
  LinkMoments<Scalar, NumFrames> links;
  link_moments(tree, poses, links);
  std::array<Vector3<Scalar>, NumFrames>& subtree_moment = links.moment;
  for (int i = NumFrames - 1; i > 0; --i) subtree_moment[tree.frame(i).parent] += subtree_moment[i];
  const Scalar inv_M = Scalar(1) / M;
  const Vector3<Scalar> com = subtree_moment[0] * inv_M;
  for (int i = 1; i < NumFrames; ++i) {
    const int j = tree.frame(i).joint;
    if (j < 0) continue;
    const Transform<Scalar>& X = poses.root_from_frame[i];
    const Vector3<Scalar> k = detail::joint_axis_in_root(tree, poses, i);
    J_com_q.col(j) = k.cross(subtree_moment[i] - tree.subtree_mass(i) * X.translation) * inv_M;
  }
  if (reference != 0) {
    for (int i = reference; i > 0; i = tree.frame(i).parent) {
      const int j = tree.frame(i).joint;
      if (j < 0) continue;
      const Transform<Scalar>& X = poses.root_from_frame[i];
      const Vector3<Scalar> k = detail::joint_axis_in_root(tree, poses, i);
      J_com_q.col(j) -= k.cross(com - X.translation);
    }
    J_com_q = (poses.root_from_frame[reference].rotation.transpose() * J_com_q).eval();
  }
  return Status::ok;
}

}  // namespace kinematics
}  // namespace capstep
