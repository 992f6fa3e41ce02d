// The robot as the walker sees it: the kinematic tree of both legs below the torso with a mass
// model, built from leg parameters alone or from a robot description (robot/description.hpp).
#pragma once

#include <Eigen/Core>

#include "capstep/kinematics/transform.hpp"
#include "capstep/kinematics/tree.hpp"
#include "capstep/leg/leg_model.hpp"
#include "capstep/robot/description.hpp"
#include "capstep/robot/leg_geometry.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace gait {

inline constexpr int walker_joints = 12;  ///< left hip yaw .. ankle roll, then the right leg
inline constexpr int walker_frames = 15;  ///< torso + 2 x (6 joint frames + sole)
static_assert(walker_joints == robot::leg_joint_count, "the walker drives the description's leg joints");

template <typename Scalar>
using JointVector = Eigen::Matrix<Scalar, walker_joints, 1>;

/// One leg alone below the torso frame: its 6 joints and the sole (frames: torso, 6, sole), for
/// the numeric IK of a leg modelled from its axes.
template <typename Scalar>
using LegTree = kinematics::KinematicTree<Scalar, 6, 8>;

/// The robot as the walker sees it: leg geometry and a mass model (torso + both legs).
template <typename Scalar>
struct BodyModel {
  kinematics::KinematicTree<Scalar, walker_joints, walker_frames> tree;
  leg::LegParameters<Scalar> leg;
  leg::LegFrames frames[2];  ///< [0] left, [1] right
  /// true: both legs are the closed-form leg (leg_model.hpp), solved by leg::leg_ik; false: the
  /// tree comes from the description's axis lines and the walker solves it with the numeric IK.
  bool closed_form_legs = true;
  /// Each leg alone (closed_form_legs false): the numeric IK solves a leg on its own 6-joint tree
  /// (cheaper than one 12-joint solve, and small enough for Eigen's fixed-size products).
  LegTree<Scalar> leg_trees[2];
  leg::LegFrames leg_tree_frames[2];
  robot::LegGeometryCheck<Scalar> geometry[2]{};  ///< the check of each leg's axes (has_leg_axes)
  Status status = Status::invalid_parameter;
};

/// Builds the tree (torso root, left leg, right leg; joints 0..5 left, 6..11 right). Set the link
/// masses afterwards with tree.set_mass(frames[side].joint_frame[k], ...) and the torso's
/// (everything not in a leg) with tree.set_mass(0, ...).
template <typename Scalar>
[[nodiscard]] BodyModel<Scalar> make_body_model(const leg::LegParameters<Scalar>& leg_params) noexcept {
  BodyModel<Scalar> body;
  body.leg = leg_params;
  body.frames[0] = leg::add_leg(body.tree, 0, leg_params, leg::Side::left);
  body.frames[1] = leg::add_leg(body.tree, 0, leg_params, leg::Side::right);
  body.status =
      body.frames[0].status == Status::ok && body.frames[1].status == Status::ok && body.tree.complete()
          ? Status::ok
          : Status::invalid_parameter;
  return body;
}

/// The body of a description: its leg, its link masses (each in the frame its joint turns) and
/// its torso. With description.has_leg_axes, each leg's axes are checked (check_leg_geometry,
/// 1 mm); when a leg fails, or a leg's joints are mounted in another order than the canonical one
/// (description.leg_chain), both legs are built from their axis lines instead, in their chain
/// order (robot::add_leg_from_axes), and closed_form_legs is false. The trees' joints stay in the
/// canonical order either way. status: ok, or invalid_parameter (description.validate() fails,
/// or a tree cannot be built).
template <typename Scalar>
[[nodiscard]] BodyModel<Scalar> make_body_model(const robot::RobotDescription<Scalar>& description) noexcept {
  if (description.validate() != Status::ok) return BodyModel<Scalar>{};
  BodyModel<Scalar> body;
  bool closed_form = description.canonical_chains();  // one chain order has a closed form
  if (description.has_leg_axes) {
    for (int side = 0; side < 2; ++side) {
      body.geometry[side] = robot::check_leg_geometry(description.leg_axes[side]);
      closed_form = closed_form && body.geometry[side].status == Status::ok;
    }
  }
  bool ok = true;
  if (closed_form) {
    const robot::LegGeometryCheck<Scalar> geometry[2] = {body.geometry[0], body.geometry[1]};
    body = make_body_model(description.leg);
    body.geometry[0] = geometry[0];
    body.geometry[1] = geometry[1];
    ok = body.status == Status::ok;
  } else {
    body.leg = description.leg;
    body.closed_form_legs = false;
    for (int side = 0; side < 2; ++side) {
      const robot::LegAxes<Scalar>& axes = description.leg_axes[side];
      const robot::LegChainOrder& chain = description.leg_chain[side];
      const kinematics::Vector3<Scalar>& sole = description.sole_in_torso[side];
      body.frames[side] = robot::add_leg_from_axes(body.tree, 0, axes, sole, chain);
      body.leg_tree_frames[side] = robot::add_leg_from_axes(body.leg_trees[side], 0, axes, sole, chain);
      ok = ok && body.frames[side].status == Status::ok && body.leg_tree_frames[side].status == Status::ok &&
           body.leg_trees[side].complete();
    }
    ok = ok && body.tree.complete();
  }
  for (int i = 0; ok && i < walker_joints; ++i) {
    const robot::LinkMass<Scalar>& link = description.links[i];
    const int side = i / 6, k = i % 6;
    kinematics::Vector3<Scalar> com = link.com;  // from the closed-form leg's frame origin
    if (!closed_form) {                          // from the joint's anchor instead
      kinematics::Vector3<Scalar> origin = description.leg.hip_for(side_from_index(side));
      if (k >= leg::knee) origin.z() -= description.leg.thigh_length;
      if (k >= leg::ankle_pitch) origin.z() -= description.leg.shin_length;
      com += origin - description.leg_axes[side].joint[k].anchor;
    }
    ok = body.tree.set_mass(body.frames[side].joint_frame[k], link.mass, com) == Status::ok;
  }
  ok = ok && body.tree.set_mass(0, description.torso.mass, description.torso.com) == Status::ok;
  body.status = ok ? Status::ok : Status::invalid_parameter;
  return body;
}

}  // namespace gait
}  // namespace capstep
