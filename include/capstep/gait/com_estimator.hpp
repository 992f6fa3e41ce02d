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

/// The CoM estimate with `support` as the support sole; `world_from_torso` is the
/// IMU's orientation of the torso, `joint_position` the measured angles (canonical joint space).
template <typename Scalar>
[[nodiscard]] ComEstimate<Scalar> estimate_com(const BodyModel<Scalar>& body,
                                               const JointVector<Scalar>& joint_position,
                                               const Eigen::Matrix<Scalar, 3, 3>& world_from_torso,
                                               Side support) noexcept;

template <typename Scalar>
ComEstimate<Scalar> estimate_com(const BodyModel<Scalar>& body, const JointVector<Scalar>& joint_position,
                                 const Eigen::Matrix<Scalar, 3, 3>& world_from_torso,
                                 Side support_side) noexcept {
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  using Mat3 = Eigen::Matrix<Scalar, 3, 3>;
  using Transform = kinematics::Transform<Scalar>;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  ComEstimate<Scalar> e;
  kinematics::FramePoses<Scalar, walker_frames> poses;
  const int support = index(support_side);
  if (!capstep::detail::all_finite(world_from_torso) ||
      kinematics::forward_kinematics(body.tree, joint_position, poses) != Status::ok) {
    return e;
  }
  const kinematics::CenterOfMass<Scalar> com = kinematics::center_of_mass(body.tree, poses, 0);
  const Transform& torso_from_sole = poses.root_from_frame[body.frames[support].sole];
  const Transform& torso_from_other = poses.root_from_frame[body.frames[1 - support].sole];
  // The translations of torso_from_other^-1 torso_from_sole and of its inverse, without rotations.
  const auto in_frame_of = [](const Transform& torso_from_a, const Transform& torso_from_b) -> Vec2 {
    const Mat3 a_from_torso = torso_from_a.rotation.transpose();
    const Vec3 b_in_a = a_from_torso * torso_from_b.translation - a_from_torso * torso_from_a.translation;
    return b_in_a.template head<2>();
  };
  e.support_sole_in_other = in_frame_of(torso_from_other, torso_from_sole);
  e.other_sole_in_support = in_frame_of(torso_from_sole, torso_from_other);
  for (int side = 0; side < 2; ++side) {
    const Vec3 x_world = world_from_torso * poses.root_from_frame[body.frames[side].sole].rotation.col(0);
    e.sole_heading[side] = std::atan2(x_world.y(), x_world.x());
  }
  // Level frame: the world's vertical, the support sole's heading.
  const Mat3 level_from_world = kinematics::rotation_z(-e.sole_heading[support]);
  const Mat3 level_from_torso = level_from_world * world_from_torso;
  e.torso_tilt = Eigen::Matrix<Scalar, 2, 1>(
      std::atan2(level_from_torso(2, 1), level_from_torso(2, 2)),
      std::asin(capstep::detail::clamp(-level_from_torso(2, 0), Scalar(-1), Scalar(1))));
  const Vec3 d = level_from_world * (world_from_torso * (com.com_in_reference - torso_from_sole.translation));
  e.com_in_support = d.template head<2>();
  const Vec3 d_other = kinematics::rotation_z(-e.sole_heading[1 - support]) *
                       (world_from_torso * (com.com_in_reference - torso_from_other.translation));
  e.com_in_other = d_other.template head<2>();
  e.status = Status::ok;
  return e;
}

}  // namespace gait
}  // namespace capstep
