// Gravity-load feed-forward for position servos: a position servo of stiffness kp holds its joint
// at q = q_target - tau / kp under a static load torque tau, so a loaded support leg sags (a
// kid-size robot's knees by several degrees, which pitches the torso back). Raising each target
// by tau(q_intended) / kp makes the servo settle at the intended angle. This generalises the
// thesis' servo-lag correction (5.3.2: raise the target where it lags) from a measured error to a
// predicted one; the load comes from the walker's mass model (thesis 2.4, F_com = sum F_c / sum m_c).
//
// Static joint torques with one sole fixed to the ground (the supporting foot). Let V(q) be the
// potential energy M g (up . c) of the whole body with that sole held still. The torque a joint
// must exert to hold the pose is tau_j = dV/dq_j (virtual work: tau_j dq_j = dV). For joint j with
// world axis k_j through o_j, and a set X of links of mass M_X and first moment S_X = sum m_i c_i:
//     G_j(X) = g up . (k_j x (S_X - M_X o_j))
// A joint not between the root and the fixed sole moves its subtree B_j by +dq, so tau_j = G_j(B_j);
// a joint on that path moves everything except B_j by -dq (the tree is rooted at the torso), so
// tau_j = G_j(B_j) - G_j(all). (The same backward pass of subtree moments as the CoM Jacobian,
// kinematics/com.hpp.) G_j(all) is the moment of the ground's reaction: a force M g up on the
// CoM's vertical, the only one a single fixed sole can carry.
// Double support: the reaction is shared w : (1 - w) as forces along up at the two soles' points
// a, b, both shifted by one vector d so that they balance the weight, w (a + d) + (1 - w)(b + d) = c:
//     a' = c + (1 - w)(a - b),   b' = c - w (a - b),
// the shift that minimises w |d_a|^2 + (1 - w) |d_b|^2 (a Lagrange multiplier gives d_a = d_b).
// A joint on a's path only then carries G_j(B_j) - w M g up . (k_j x (a' - o_j)), one on b's path
// the same with 1 - w and b', one on both paths G_j(B_j) - G_j(all). At w = 1 it is the
// single-sole solution. (Blending the two single-sole solutions instead puts the whole weight on
// each foot at the CoM's vertical, a centre of pressure beside the foot: a heavy robot on soft
// servos then asks its hip rolls for more than max_offset.)
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross()

#include "capstep/kinematics/com.hpp"
#include "capstep/kinematics/forward.hpp"
#include "capstep/kinematics/transform.hpp"
#include "capstep/kinematics/tree.hpp"
#include "capstep/scalar.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace gait {

/// Result of static_joint_torques().
template <typename Scalar, int N>
struct StaticTorques {
  Eigen::Matrix<Scalar, N, 1> torque;  ///< [N m] each joint must exert; zero when status != ok
  Status status;                       ///< ok; invalid_parameter (incomplete or massless tree, bad frame);
                                       ///< invalid_input (NaN/Inf up vector, gravity or pose)
};

namespace detail {

/// Static torques with the ground's reaction shared `share_a` : (1 - share_a) between two frames
/// (file comment), in one pass: the subtree moments do not depend on the reaction, only the path
/// terms do.
template <typename Scalar, int NumJoints, int NumFrames>
inline StaticTorques<Scalar, NumJoints> shared_static_torques(
    const kinematics::KinematicTree<Scalar, NumJoints, NumFrames>& tree,
    const kinematics::FramePoses<Scalar, NumFrames>& poses,
    const kinematics::LinkMoments<Scalar, NumFrames>& moments, int frame_a, int frame_b, Scalar share_a,
    const Eigen::Matrix<Scalar, 3, 1>& up_in_root, Scalar gravity) noexcept {
  using V3 = Eigen::Matrix<Scalar, 3, 1>;
  StaticTorques<Scalar, NumJoints> out{Eigen::Matrix<Scalar, NumJoints, 1>::Zero(), Status::ok};
  if (!tree.complete() || !tree.valid_frame(frame_a) || !tree.valid_frame(frame_b) ||
      !(tree.total_mass() > Scalar(0))) {
    out.status = Status::invalid_parameter;
    return out;
  }
  if (!capstep::detail::all_finite(up_in_root, gravity, share_a)) {
    out.status = Status::invalid_input;
    return out;
  }
  std::array<V3, NumFrames> moment = moments.moment;
  for (int i = NumFrames - 1; i > 0; --i) moment[tree.frame(i).parent] += moment[i];  // p(i) < i
  // Which sole's reaction each joint carries: bit 0 frame_a's path, bit 1 frame_b's.
  std::array<unsigned char, NumFrames> on_path{};
  for (int i = frame_a; i > 0; i = tree.frame(i).parent) on_path[i] |= 1u;
  for (int i = frame_b; i > 0; i = tree.frame(i).parent) on_path[i] |= 2u;
  const Scalar M = tree.subtree_mass(0);
  // The reactions' masses and first moments (file comment): w M, w M a' and the rest.
  const Scalar mass_a = share_a * M, mass_b = M - mass_a;
  const V3 apart =
      M * (poses.root_from_frame[frame_a].translation - poses.root_from_frame[frame_b].translation);
  const V3 moment_a = share_a * (moment[0] + (Scalar(1) - share_a) * apart);
  const V3 moment_b = moment[0] - moment_a;
  const V3 weight_up = gravity * up_in_root;
  for (int i = 1; i < NumFrames; ++i) {
    const int j = tree.frame(i).joint;
    if (j < 0) continue;
    const kinematics::TreeFrame<Scalar>& f = tree.frame(i);
    const kinematics::Transform<Scalar>& X = poses.root_from_frame[i];
    const V3 k =
        f.unit_axis >= 0 ? V3(f.axis_sign * X.rotation.col(f.unit_axis)) : V3(X.rotation * f.axis_in_frame);
    // up . (k x r) = r . (up x k): one cross product for all terms.
    const V3 lever = weight_up.cross(k);
    Scalar tau = lever.dot(moment[i] - tree.subtree_mass(i) * X.translation);
    if (on_path[i] == 3u)
      tau -= lever.dot(moment[0] - M * X.translation);
    else if (on_path[i] == 1u)
      tau -= lever.dot(moment_a - mass_a * X.translation);
    else if (on_path[i] == 2u)
      tau -= lever.dot(moment_b - mass_b * X.translation);
    out.torque[j] = tau;
  }
  if (!capstep::detail::all_finite(out.torque)) {  // a NaN/Inf pose
    out.torque.setZero();
    out.status = Status::invalid_input;
  }
  return out;
}

}  // namespace detail

/// Joint torques [N m] that hold the pose `poses` (FK of the tree, root frame) against gravity
/// `gravity` [m/s^2] with the frame `fixed_frame` (a sole) held still; `up_in_root` is the unit
/// upward vertical in the root frame. See the file comment for the derivation. For a body whose
/// links all accelerate with a (the quasi-static load of a walking robot), pass
/// up_in_root = (g up + a) / g: the load per unit mass is gravity * up_in_root.
template <typename Scalar, int NumJoints, int NumFrames>
[[nodiscard]] inline StaticTorques<Scalar, NumJoints> static_joint_torques(
    const kinematics::KinematicTree<Scalar, NumJoints, NumFrames>& tree,
    const kinematics::FramePoses<Scalar, NumFrames>& poses, int fixed_frame,
    const Eigen::Matrix<Scalar, 3, 1>& up_in_root, Scalar gravity = Scalar(9.81)) noexcept {
  kinematics::LinkMoments<Scalar, NumFrames> moments;
  kinematics::link_moments(tree, poses, moments);
  return detail::shared_static_torques(tree, poses, moments, fixed_frame, fixed_frame, Scalar(1), up_in_root,
                                       gravity);
}

/// As above in double support: the reaction shared `share_a` : (1 - share_a) between the sole
/// frames `frame_a` and `frame_b` (share_a in [0, 1]; the file comment gives the forces).
template <typename Scalar, int NumJoints, int NumFrames>
[[nodiscard]] inline StaticTorques<Scalar, NumJoints> static_joint_torques(
    const kinematics::KinematicTree<Scalar, NumJoints, NumFrames>& tree,
    const kinematics::FramePoses<Scalar, NumFrames>& poses, int frame_a, int frame_b, Scalar share_a,
    const Eigen::Matrix<Scalar, 3, 1>& up_in_root, Scalar gravity = Scalar(9.81)) noexcept {
  kinematics::LinkMoments<Scalar, NumFrames> moments;
  kinematics::link_moments(tree, poses, moments);
  return detail::shared_static_torques(tree, poses, moments, frame_a, frame_b, share_a, up_in_root, gravity);
}

/// Share of the weight on sole a when both soles are down and the CoM is at `com` (all three
/// in one level frame [m]): the lever rule along a -> b, w = 1 - (com - a).(b - a) / |b - a|^2,
/// in [0, 1]. With it the reactions of static_joint_torques sit at the soles' points (the shift d
/// is then only across the line a-b): the static load of a CoM shifted between the feet. 0.5
/// when the soles coincide; invalid input gives 0.5.
template <typename Scalar>
[[nodiscard]] inline Scalar lever_rule_share(const Eigen::Matrix<Scalar, 2, 1>& com,
                                             const Eigen::Matrix<Scalar, 2, 1>& sole_a,
                                             const Eigen::Matrix<Scalar, 2, 1>& sole_b) noexcept {
  const Eigen::Matrix<Scalar, 2, 1> ab = sole_b - sole_a;
  const Scalar length2 = ab.squaredNorm();
  const Scalar along = (com - sole_a).dot(ab);
  if (!(length2 > Scalar(0)) || !std::isfinite(length2) || !std::isfinite(along)) return Scalar(0.5);
  return capstep::detail::clamp(Scalar(1) - along / length2, Scalar(0), Scalar(1));
}

template <typename Scalar>
struct GravityFeedforwardParams {
  Scalar stiffness = Scalar(20);           ///< servo position gain kp [N m/rad] (MX-28-like)
  Scalar gravity = Scalar(9.81);           ///< [m/s^2]
  Scalar max_offset = Scalar(0.15);        ///< bound of tau / kp per joint [rad]
  std::uint32_t joint_mask = 0xffffffffu;  ///< bit i set: joint i is fed forward (i < 32)

  bool valid() const noexcept {
    return capstep::detail::all_finite(stiffness, gravity, max_offset) && stiffness > Scalar(0) &&
           gravity >= Scalar(0) && max_offset >= Scalar(0);
  }
};

/// Result of gravity_feedforward().
template <typename Scalar, int N>
struct GravityFeedforward {
  Eigen::Matrix<Scalar, N, 1> target;  ///< intended + tau / kp, each offset bounded [rad]
  Eigen::Matrix<Scalar, N, 1> torque;  ///< the predicted static torques [N m]
  Status status;                       ///< ok; invalid_parameter / invalid_input (then target = intended)
};

/// Targets for servos of stiffness params.stiffness that settle at `intended` [rad] under their
/// static load, with the weight shared `support_share` : (1 - support_share) between the soles
/// `support_sole` and `other_sole` (frames of the tree). `poses`: FK of `intended`; `up_in_root`:
/// unit vertical in the root frame; `moments`: kinematics::link_moments of `poses`.
template <typename Scalar, int NumJoints, int NumFrames>
[[nodiscard]] inline GravityFeedforward<Scalar, NumJoints> gravity_feedforward(
    const GravityFeedforwardParams<Scalar>& params,
    const kinematics::KinematicTree<Scalar, NumJoints, NumFrames>& tree,
    const kinematics::FramePoses<Scalar, NumFrames>& poses,
    const kinematics::LinkMoments<Scalar, NumFrames>& moments,
    const Eigen::Matrix<Scalar, NumJoints, 1>& intended, const Eigen::Matrix<Scalar, 3, 1>& up_in_root,
    int support_sole, int other_sole, Scalar support_share) noexcept {
  GravityFeedforward<Scalar, NumJoints> out{intended, Eigen::Matrix<Scalar, NumJoints, 1>::Zero(),
                                            Status::ok};
  if (!params.valid()) {
    out.status = Status::invalid_parameter;
    return out;
  }
  if (!std::isfinite(support_share) || !capstep::detail::all_finite(intended)) {
    out.status = Status::invalid_input;
    out.target = intended.unaryExpr([](Scalar v) { return std::isfinite(v) ? v : Scalar(0); });
    return out;
  }
  const Scalar w = capstep::detail::clamp(support_share, Scalar(0), Scalar(1));
  const auto torques = detail::shared_static_torques(tree, poses, moments, support_sole, other_sole, w,
                                                     up_in_root, params.gravity);
  if (torques.status != Status::ok) {
    out.status = torques.status;
    return out;
  }
  out.torque = torques.torque;
  for (int i = 0; i < NumJoints; ++i) {
    if (i < 32 && ((params.joint_mask >> i) & 1u) == 0u) continue;
    out.target[i] +=
        capstep::detail::clamp(out.torque[i] / params.stiffness, -params.max_offset, params.max_offset);
  }
  return out;
}

/// As above, the link moments computed from `poses`.
template <typename Scalar, int NumJoints, int NumFrames>
[[nodiscard]] inline GravityFeedforward<Scalar, NumJoints> gravity_feedforward(
    const GravityFeedforwardParams<Scalar>& params,
    const kinematics::KinematicTree<Scalar, NumJoints, NumFrames>& tree,
    const kinematics::FramePoses<Scalar, NumFrames>& poses,
    const Eigen::Matrix<Scalar, NumJoints, 1>& intended, const Eigen::Matrix<Scalar, 3, 1>& up_in_root,
    int support_sole, int other_sole, Scalar support_share) noexcept {
  kinematics::LinkMoments<Scalar, NumFrames> moments;
  kinematics::link_moments(tree, poses, moments);
  return gravity_feedforward(params, tree, poses, moments, intended, up_in_root, support_sole, other_sole,
                             support_share);
}

using GravityFeedforwardParamsf = GravityFeedforwardParams<float>;
using GravityFeedforwardParamsd = GravityFeedforwardParams<double>;

}  // namespace gait
}  // namespace capstep
