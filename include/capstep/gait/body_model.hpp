// The robot as the walker sees it: the kinematic tree of both legs below the torso with a mass
// model, built from leg parameters alone or from a robot description (robot/description.hpp).
#pragma once

#include <Eigen/Core>

#include "capstep/kinematics/transform.hpp"
#include "capstep/kinematics/tree.hpp"
#include "capstep/leg/leg_model.hpp"
#include "capstep/robot/description.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace gait {

inline constexpr int walker_joints = 12;  ///< left hip yaw .. ankle roll, then the right leg
inline constexpr int walker_frames = 15;  ///< torso + 2 x (6 joint frames + sole)
static_assert(walker_joints == robot::leg_joint_count, "the walker drives the description's leg joints");

template <typename Scalar>
using JointVector = Eigen::Matrix<Scalar, walker_joints, 1>;

/// The robot as the walker sees it: leg geometry and a mass model (torso + both legs).
template <typename Scalar>
struct BodyModel {
  kinematics::KinematicTree<Scalar, walker_joints, walker_frames> tree;
  leg::LegParameters<Scalar> leg;
  leg::LegFrames frames[2];  ///< [0] left, [1] right
  Status status = Status::invalid_parameter;
};

/// Builds the tree (torso root, left leg, right leg; joints 0..5 left, 6..11 right). Set the link
/// masses afterwards with tree.set_mass(frames[side].joint_frame[k], ...) and the torso's
/// (everything not in a leg) with tree.set_mass(0, ...).
template <typename Scalar>
[[nodiscard]] inline BodyModel<Scalar> make_body_model(const leg::LegParameters<Scalar>& leg_params) noexcept {
  BodyModel<Scalar> body;
  body.leg = leg_params;
  body.frames[0] = leg::add_leg(body.tree, 0, leg_params, leg::Side::left);
  body.frames[1] = leg::add_leg(body.tree, 0, leg_params, leg::Side::right);
  body.status = body.frames[0].status == Status::ok && body.frames[1].status == Status::ok && body.tree.complete()
                    ? Status::ok
                    : Status::invalid_parameter;
  return body;
}

/// The body of a description: its leg, its link masses (each in the frame its joint turns) and
/// its torso. status: ok, or invalid_parameter (description.validate() fails).
template <typename Scalar>
[[nodiscard]] inline BodyModel<Scalar> make_body_model(const robot::RobotDescription<Scalar>& description) noexcept {
  if (description.validate() != Status::ok) return BodyModel<Scalar>{};
  BodyModel<Scalar> body = make_body_model(description.leg);
  bool ok = body.status == Status::ok;
  for (int i = 0; i < walker_joints; ++i) {
    const robot::LinkMass<Scalar>& link = description.links[i];
    ok = ok && body.tree.set_mass(body.frames[i / 6].joint_frame[i % 6], link.mass, link.com) == Status::ok;
  }
  ok = ok && body.tree.set_mass(0, description.torso.mass, description.torso.com) == Status::ok;
  body.status = ok ? Status::ok : Status::invalid_parameter;
  return body;
}

}  // namespace gait
}  // namespace capstep
