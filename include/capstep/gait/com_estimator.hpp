// The walker's first stage: where the centre of mass is relative to the support sole, from what
// the robot measures. One FK pass over the measured joint angles gives, with the body's mass
// model and the IMU's torso orientation:
//   - the CoM relative to the support sole, in the level frame at that sole with its heading
//     (the capture-step observer's input, thesis 3.4: x relative to the support point), and
//     relative to the other sole the same way (the controller's input should it exchange the
//     support within the cycle: capture_step::Measurement::has_swing_foot);
//   - each sole relative to the other (after an exchange: the step the feet really made);
//   - each sole's heading in the world (IMU x FK) and the torso's roll and pitch in the support
//     sole's level frame (Z-Y-X), for the heading and tilt feedbacks.
// The walker splits it: estimate_com_at_support every cycle, add_other_sole (the CoM relative to
// the other sole, the other sole in the support's frame) only in a cycle whose controller
// exchanges the support (capture_step::Controller::exchanges_within).
#pragma once

#include <cmath>
#include <limits>

#include <Eigen/Core>

#include "capstep/gait/body_model.hpp"
#include "capstep/kinematics/com.hpp"
#include "capstep/kinematics/forward.hpp"
#include "capstep/kinematics/transform.hpp"
#include "capstep/scalar.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace gait {

template <typename Scalar>
struct ComEstimate {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  /// CoM in the support sole's level frame (origin at the sole, x along its heading) [m]
  Vec2 com_in_support = Vec2::Constant(std::numeric_limits<Scalar>::quiet_NaN());
  /// CoM in the other sole's level frame [m]
  Vec2 com_in_other = Vec2::Constant(std::numeric_limits<Scalar>::quiet_NaN());
  /// the support sole's origin in the other sole's frame (x, y) [m]
  Vec2 support_sole_in_other = Vec2::Constant(std::numeric_limits<Scalar>::quiet_NaN());
  /// the other sole's origin in the support sole's frame (x, y) [m]
  Vec2 other_sole_in_support = Vec2::Constant(std::numeric_limits<Scalar>::quiet_NaN());
  Scalar sole_heading[2] = {Scalar(0), Scalar(0)};  ///< world heading of the left, right sole [rad]
  Vec2 torso_tilt = Vec2::Zero();  ///< torso (roll, pitch) in the support sole's level frame [rad]
  /// ok; invalid_input (a non-finite IMU orientation or joint angle; the fields above keep their
  /// defaults)
  Status status = Status::invalid_input;
};

/// The FK pass of the measured joints, for a caller that reuses it (the walker's mass model: the
/// CoM in the torso): the poses, their link moments and the CoM in the torso (root) frame.
template <typename Scalar>
struct MeasuredPass {
  kinematics::FramePoses<Scalar, walker_frames> poses;
  kinematics::LinkMoments<Scalar, walker_frames> moments;
  kinematics::CenterOfMass<Scalar> com{};  ///< in the torso (root) frame
  /// ok (the poses and moments hold the pass); invalid_input (a non-finite joint angle) or
  /// invalid_parameter (an incomplete tree): they are stale
  Status status = Status::invalid_input;
};

/// The CoM estimate with `support` as the support sole; `world_from_torso` is the
/// IMU's orientation of the torso, `joint_position` the measured angles (canonical joint space).
template <typename Scalar>
[[nodiscard]] ComEstimate<Scalar> estimate_com(const BodyModel<Scalar>& body,
                                               const JointVector<Scalar>& joint_position,
                                               const Eigen::Matrix<Scalar, 3, 3>& world_from_torso,
                                               Side support) noexcept;

/// As above, the FK pass left in `pass` (its status ok whenever the joints and the body are valid,
/// whatever the IMU and `support`).
template <typename Scalar>
[[nodiscard]] ComEstimate<Scalar> estimate_com(const BodyModel<Scalar>& body,
                                               const JointVector<Scalar>& joint_position,
                                               const Eigen::Matrix<Scalar, 3, 3>& world_from_torso,
                                               Side support, MeasuredPass<Scalar>& pass) noexcept;

/// As above without what only an exchange cycle needs: com_in_other and other_sole_in_support
/// stay NaN until add_other_sole() (the walker asks for them when its controller exchanges).
template <typename Scalar>
[[nodiscard]] ComEstimate<Scalar> estimate_com_at_support(const BodyModel<Scalar>& body,
                                                          const JointVector<Scalar>& joint_position,
                                                          const Eigen::Matrix<Scalar, 3, 3>& world_from_torso,
                                                          Side support, MeasuredPass<Scalar>& pass) noexcept;

/// Completes `e` (from estimate_com_at_support with the same pass, IMU and support) with the CoM
/// in the other sole's level frame and the other sole in the support sole's frame; nothing when
/// e.status is not ok.
template <typename Scalar>
void add_other_sole(const BodyModel<Scalar>& body, const MeasuredPass<Scalar>& pass,
                    const Eigen::Matrix<Scalar, 3, 3>& world_from_torso, Side support,
                    ComEstimate<Scalar>& e) noexcept;

namespace detail {

/// The origin of frame b in frame a (x, y), both given in the torso: the translation of
/// torso_from_a^-1 torso_from_b, without its rotation.
template <typename Scalar>
inline Eigen::Matrix<Scalar, 2, 1> origin_in_frame(
    const kinematics::Transform<Scalar>& torso_from_a,
    const kinematics::Transform<Scalar>& torso_from_b) noexcept {
  const Eigen::Matrix<Scalar, 3, 3> a_from_torso = torso_from_a.rotation.transpose();
  const Eigen::Matrix<Scalar, 3, 1> b_in_a =
      a_from_torso * torso_from_b.translation - a_from_torso * torso_from_a.translation;
  return b_in_a.template head<2>();
}

/// The CoM `com_in_torso` in the level frame at sole a (the world's vertical, the sole's world
/// heading `heading_a` [rad]): level_from_world = rotation_z(-heading), whose x and y need only
/// the world's x and y.
template <typename Scalar>
inline Eigen::Matrix<Scalar, 2, 1> com_in_level_frame(const Eigen::Matrix<Scalar, 3, 3>& world_from_torso,
                                                      const Eigen::Matrix<Scalar, 3, 1>& com_in_torso,
                                                      const kinematics::Transform<Scalar>& torso_from_a,
                                                      Scalar heading_a) noexcept {
  const Eigen::Matrix<Scalar, 2, 1> u =
      world_from_torso.template topRows<2>() * (com_in_torso - torso_from_a.translation);
  return capstep::detail::rotate_planar(capstep::detail::sin_cos(-heading_a), u);
}

}  // namespace detail

template <typename Scalar>
ComEstimate<Scalar> estimate_com(const BodyModel<Scalar>& body, const JointVector<Scalar>& joint_position,
                                 const Eigen::Matrix<Scalar, 3, 3>& world_from_torso, Side support) noexcept {
  MeasuredPass<Scalar> pass;
  return estimate_com(body, joint_position, world_from_torso, support, pass);
}

template <typename Scalar>
ComEstimate<Scalar> estimate_com(const BodyModel<Scalar>& body, const JointVector<Scalar>& joint_position,
                                 const Eigen::Matrix<Scalar, 3, 3>& world_from_torso, Side support,
                                 MeasuredPass<Scalar>& pass) noexcept {
  ComEstimate<Scalar> e = estimate_com_at_support(body, joint_position, world_from_torso, support, pass);
  add_other_sole(body, pass, world_from_torso, support, e);
  return e;
}

template <typename Scalar>
ComEstimate<Scalar> estimate_com_at_support(const BodyModel<Scalar>& body,
                                            const JointVector<Scalar>& joint_position,
                                            const Eigen::Matrix<Scalar, 3, 3>& world_from_torso,
                                            Side support_side, MeasuredPass<Scalar>& m) noexcept {
  using Transform = kinematics::Transform<Scalar>;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  const int support = index(support_side);
  ComEstimate<Scalar> e;
  m.status = kinematics::forward_kinematics(body.tree, joint_position, m.poses);
  if (m.status != Status::ok) return e;
  kinematics::link_moments(body.tree, m.poses, m.moments);
  m.com = kinematics::center_of_mass(body.tree, m.poses, m.moments, 0);
  if (!capstep::detail::all_finite(world_from_torso)) return e;
  const kinematics::FramePoses<Scalar, walker_frames>& poses = m.poses;
  const Transform& torso_from_sole = poses.root_from_frame[body.frames[support].sole];
  const Transform& torso_from_other = poses.root_from_frame[body.frames[1 - support].sole];
  e.support_sole_in_other = detail::origin_in_frame(torso_from_other, torso_from_sole);
  for (int side = 0; side < 2; ++side) {  // x and y of the sole's x axis in the world
    const Vec2 x_world = world_from_torso.template topRows<2>() *
                         poses.root_from_frame[body.frames[side].sole].rotation.col(0);
    e.sole_heading[side] = capstep::detail::atan2(x_world.y(), x_world.x());
  }
  // Level frame: the world's vertical, the support sole's heading. level_from_world =
  // rotation_z(-heading): its last row is (0, 0, 1), so level_from_torso's (the only one the tilt
  // needs) is world_from_torso's.
  const auto up_row = world_from_torso.row(2);
  e.torso_tilt = Vec2(capstep::detail::atan2(up_row(1), up_row(2)),
                      std::asin(capstep::detail::clamp(-up_row(0), Scalar(-1), Scalar(1))));
  e.com_in_support = detail::com_in_level_frame(world_from_torso, m.com.com_in_reference, torso_from_sole,
                                                e.sole_heading[support]);
  e.status = Status::ok;
  return e;
}

template <typename Scalar>
void add_other_sole(const BodyModel<Scalar>& body, const MeasuredPass<Scalar>& m,
                    const Eigen::Matrix<Scalar, 3, 3>& world_from_torso, Side support_side,
                    ComEstimate<Scalar>& e) noexcept {
  if (e.status != Status::ok) return;
  const int support = index(support_side);
  const kinematics::Transform<Scalar>& torso_from_sole = m.poses.root_from_frame[body.frames[support].sole];
  const kinematics::Transform<Scalar>& torso_from_other =
      m.poses.root_from_frame[body.frames[1 - support].sole];
  e.other_sole_in_support = detail::origin_in_frame(torso_from_sole, torso_from_other);
  e.com_in_other = detail::com_in_level_frame(world_from_torso, m.com.com_in_reference, torso_from_other,
                                              e.sole_heading[1 - support]);
}

}  // namespace gait
}  // namespace capstep
