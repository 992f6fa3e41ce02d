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
// Local-frame recursion (from the joint angles, no FK pass: the walker's). With d = c - w a -
// (1 - w) b the common shift (a' = a + d, b' = b + d), each reaction's G_j splits into
// w M g up . (k_j x (a - o_j)) + w M g k_j . (d x up): a negative mass -w M at the sole's origin
// and a term in d. With S'_j, M'_j the first moment and mass of B_j's links and of the negative
// masses in B_j, and W_j the reaction mass in B_j (w M for a, (1 - w) M for b):
//     tau_j = g up . (k_j x (S'_j - M'_j o_j)) - W_j g k_j . (d x up),
// every case above at once (off both paths W_j = 0; on both M'_j - M_j = -M). Each term is taken
// in frame j's own axes: s_j = R_j^T (S'_j - M'_j o_j) sums up the tree, s_p += R_pi s_i + M'_i t_pi
// (R_pi, t_pi: frame i in its parent at q; a planar turn of two axes for a unit-axis joint), and
// u = g up and e = d x u turn down it, u_i = R_pi^T u_p. At the root M'_0 = 0 and s_0 = M d.
// For a unit axis k_j = +-e_k: tau_j = +-((s_j)_a (u_j)_b - (s_j)_b (u_j)_a - W_j (e_j)_k).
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

/// The static torques' input checks: invalid_parameter (incomplete or massless tree, bad frame),
/// invalid_input (NaN/Inf up vector, gravity or share) or ok.
template <typename Scalar, int NumJoints, int NumFrames>
inline Status torque_input_status(const kinematics::KinematicTree<Scalar, NumJoints, NumFrames>& tree,
                                  int frame_a, int frame_b, Scalar share_a,
                                  const Eigen::Matrix<Scalar, 3, 1>& up_in_root, Scalar gravity) noexcept {
  if (!tree.complete() || !tree.valid_frame(frame_a) || !tree.valid_frame(frame_b) ||
      !(tree.total_mass() > Scalar(0))) {
    return Status::invalid_parameter;
  }
  return capstep::detail::all_finite(up_in_root, gravity, share_a) ? Status::ok : Status::invalid_input;
}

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
  out.status = torque_input_status(tree, frame_a, frame_b, share_a, up_in_root, gravity);
  if (out.status != Status::ok) return out;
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

/// True for the common frame: a translation from its parent, and no joint or one about a unit
/// axis (its rotation in the parent then turns the axes turned_a, turned_b by c, s).
template <typename Scalar>
inline bool planar_frame(const kinematics::TreeFrame<Scalar>& f) noexcept {
  return f.offset_is_translation && (f.joint < 0 || f.unit_axis >= 0);
}

/// R_pi of any other frame f at q, as kinematics::forward_kinematics turns it.
template <typename Scalar, int NumJoints>
inline kinematics::Matrix3<Scalar> parent_rotation(const kinematics::TreeFrame<Scalar>& f,
                                                   const Eigen::Matrix<Scalar, NumJoints, 1>& q,
                                                   const capstep::detail::SineCosine<Scalar>& sc) noexcept {
  kinematics::Matrix3<Scalar> R = f.offset_is_translation ? kinematics::Matrix3<Scalar>::Identity()
                                                          : f.parent_from_frame_at_zero.rotation;
  if (f.joint < 0) return R;
  if (f.unit_axis < 0)
    return kinematics::Matrix3<Scalar>(R * kinematics::rotation_about(f.axis_in_frame, q[f.joint]));
  const Scalar c = sc.cos, s = f.axis_sign * sc.sin;
  const kinematics::Vector3<Scalar> col_a = R.col(f.turned_a), col_b = R.col(f.turned_b);
  R.col(f.turned_a) = c * col_a + s * col_b;
  R.col(f.turned_b) = c * col_b - s * col_a;
  return R;
}

/// to += R s for a planar frame turning about axis K by (c, sn) (constant indices: the firmware
/// keeps the vectors in registers).
template <int K, typename Scalar>
inline void turn_up(kinematics::Vector3<Scalar>& to, const kinematics::Vector3<Scalar>& s, Scalar c,
                    Scalar sn) noexcept {
  constexpr int a = (K + 1) % 3, b = (K + 2) % 3;
  to[K] += s[K];
  to[a] += c * s[a] - sn * s[b];
  to[b] += sn * s[a] + c * s[b];
}

/// u = R^T u_p and e = R^T e_p for a planar joint frame about axis K; returns its torque over
/// the axis' sign, (s x u)_K - W e_K (file comment).
template <int K, typename Scalar>
inline Scalar turn_down(const kinematics::Vector3<Scalar>& u_p, const kinematics::Vector3<Scalar>& e_p,
                        kinematics::Vector3<Scalar>& u, kinematics::Vector3<Scalar>& e,
                        const kinematics::Vector3<Scalar>& s, Scalar c, Scalar sn, Scalar held) noexcept {
  constexpr int a = (K + 1) % 3, b = (K + 2) % 3;
  u[K] = u_p[K];
  u[a] = c * u_p[a] + sn * u_p[b];
  u[b] = c * u_p[b] - sn * u_p[a];
  e[K] = e_p[K];
  e[a] = c * e_p[a] + sn * e_p[b];
  e[b] = c * e_p[b] - sn * e_p[a];
  return s[a] * u[b] - s[b] * u[a] - held * e[K];
}

/// shared_static_torques at the joint angles q by the local-frame recursion (file comment):
/// `joint_sin_cos(j)` gives q[j]'s sine and cosine for a unit-axis joint. A NaN/Inf angle gives
/// invalid_input (through the torques).
template <typename Scalar, int NumJoints, int NumFrames, typename JointSinCos>
inline StaticTorques<Scalar, NumJoints> local_static_torques(
    const kinematics::KinematicTree<Scalar, NumJoints, NumFrames>& tree,
    const Eigen::Matrix<Scalar, NumJoints, 1>& q, const JointSinCos& joint_sin_cos, int frame_a, int frame_b,
    Scalar share_a, const Eigen::Matrix<Scalar, 3, 1>& up_in_root, Scalar gravity) noexcept {
  using V3 = Eigen::Matrix<Scalar, 3, 1>;
  StaticTorques<Scalar, NumJoints> out{Eigen::Matrix<Scalar, NumJoints, 1>::Zero(), Status::ok};
  out.status = torque_input_status(tree, frame_a, frame_b, share_a, up_in_root, gravity);
  if (out.status != Status::ok) return out;
  const Scalar M = tree.subtree_mass(0);
  std::array<V3, NumFrames> moment;                                 // s_i
  std::array<Scalar, NumFrames> held;                               // W_i
  std::array<capstep::detail::SineCosine<Scalar>, NumFrames> turn;  // c, +-s of a planar frame
  std::array<kinematics::Matrix3<Scalar>, NumFrames> rotation;      // R_pi of any other
  for (int i = 0; i < NumFrames; ++i) {
    const kinematics::TreeFrame<Scalar>& f = tree.frame(i);
    moment[i] = f.mass == Scalar(0) ? V3::Zero() : V3(f.mass * f.com_in_frame);
    held[i] = Scalar(0);
  }
  held[frame_a] += share_a * M;
  held[frame_b] += M - share_a * M;
  for (int i = NumFrames - 1; i > 0; --i) {  // up the tree, p(i) < i
    const kinematics::TreeFrame<Scalar>& f = tree.frame(i);
    const V3& s = moment[i];
    V3& to = moment[f.parent];
    if (!f.offset_is_zero) to += (tree.subtree_mass(i) - held[i]) * f.parent_from_frame_at_zero.translation;
    held[f.parent] += held[i];
    if (!planar_frame(f)) {
      const capstep::detail::SineCosine<Scalar> fixed{Scalar(0), Scalar(1)};
      rotation[i] = parent_rotation(f, q, f.joint >= 0 ? joint_sin_cos(f.joint) : fixed);
      to += rotation[i] * s;
    } else if (f.joint < 0) {
      to += s;
    } else {
      const capstep::detail::SineCosine<Scalar> sc = joint_sin_cos(f.joint);
      const Scalar c = sc.cos, sn = f.axis_sign * sc.sin;
      turn[i] = {sn, c};
      if (f.unit_axis == 0)
        turn_up<0>(to, s, c, sn);
      else if (f.unit_axis == 1)
        turn_up<1>(to, s, c, sn);
      else
        turn_up<2>(to, s, c, sn);
    }
  }
  std::array<V3, NumFrames> load, shift;  // u_i and e_i
  load[0] = gravity * up_in_root;
  shift[0] = (moment[0] / M).cross(load[0]);
  for (int i = 1; i < NumFrames; ++i) {  // down the tree
    const kinematics::TreeFrame<Scalar>& f = tree.frame(i);
    const V3& u_p = load[f.parent];
    const V3& e_p = shift[f.parent];
    V3& u = load[i];
    V3& e = shift[i];
    const V3& s = moment[i];
    if (!planar_frame(f)) {
      u.noalias() = rotation[i].transpose() * u_p;
      e.noalias() = rotation[i].transpose() * e_p;
      if (f.joint >= 0) {
        const V3& k = f.axis_in_frame;
        out.torque[f.joint] = u.dot(k.cross(s)) - held[i] * k.dot(e);
      }
    } else if (f.joint < 0) {
      u = u_p;
      e = e_p;
    } else {
      const Scalar c = turn[i].cos, sn = turn[i].sin, W = held[i];
      const Scalar tau = f.unit_axis == 0   ? turn_down<0>(u_p, e_p, u, e, s, c, sn, W)
                         : f.unit_axis == 1 ? turn_down<1>(u_p, e_p, u, e, s, c, sn, W)
                                            : turn_down<2>(u_p, e_p, u, e, s, c, sn, W);
      out.torque[f.joint] = f.axis_sign * tau;
    }
  }
  if (!capstep::detail::all_finite(out.torque)) {  // a NaN/Inf angle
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

namespace detail {

/// gravity_feedforward's checks and offsets around `torques(w)`, the static torques at the
/// clamped share w.
template <typename Scalar, int NumJoints, typename Torques>
inline GravityFeedforward<Scalar, NumJoints> feedforward_with(
    const GravityFeedforwardParams<Scalar>& params, const Eigen::Matrix<Scalar, NumJoints, 1>& intended,
    Scalar support_share, const Torques& torques) noexcept {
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
  const StaticTorques<Scalar, NumJoints> tau =
      torques(capstep::detail::clamp(support_share, Scalar(0), Scalar(1)));
  if (tau.status != Status::ok) {
    out.status = tau.status;
    return out;
  }
  out.torque = tau.torque;
  for (int i = 0; i < NumJoints; ++i) {
    if (i < 32 && ((params.joint_mask >> i) & 1u) == 0u) continue;
    out.target[i] +=
        capstep::detail::clamp(out.torque[i] / params.stiffness, -params.max_offset, params.max_offset);
  }
  return out;
}

}  // namespace detail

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
  return detail::feedforward_with(params, intended, support_share, [&](Scalar w) {
    return detail::shared_static_torques(tree, poses, moments, support_sole, other_sole, w, up_in_root,
                                         params.gravity);
  });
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

/// As above without poses: the local-frame recursion of the file comment at `intended`, whose
/// sines and cosines are `sin_cos` (as kinematics::forward_kinematics takes them; the walker's,
/// from its leg IK). Same result as the FK of `intended` given to the overloads above.
template <typename Scalar, int NumJoints, int NumFrames>
[[nodiscard]] inline GravityFeedforward<Scalar, NumJoints> gravity_feedforward(
    const GravityFeedforwardParams<Scalar>& params,
    const kinematics::KinematicTree<Scalar, NumJoints, NumFrames>& tree,
    const Eigen::Matrix<Scalar, NumJoints, 1>& intended,
    const std::array<capstep::detail::SineCosine<Scalar>, static_cast<std::size_t>(NumJoints)>& sin_cos,
    const Eigen::Matrix<Scalar, 3, 1>& up_in_root, int support_sole, int other_sole,
    Scalar support_share) noexcept {
  return detail::feedforward_with(params, intended, support_share, [&](Scalar w) {
    return detail::local_static_torques(
        tree, intended, [&sin_cos](int j) { return sin_cos[j]; }, support_sole, other_sole, w, up_in_root,
        params.gravity);
  });
}

using GravityFeedforwardParamsf = GravityFeedforwardParams<float>;
using GravityFeedforwardParamsd = GravityFeedforwardParams<double>;

}  // namespace gait
}  // namespace capstep
