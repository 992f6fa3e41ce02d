// A kinematic tree of compile-time size: frames with fixed offsets, revolute joints about
// arbitrary axes, link masses and local centres of mass; several chains from one root.
// Thesis 2.2.1 (robot model) and 2.4.1 (masses).
//
// Model: frame 0 is the root. Every other frame i has a parent p(i) < i (frames are added in
// topological order, so one forward pass computes all poses) and
//     parent_from_i(q) = parent_from_i_at_zero * rotation_about(axis_i, q_j)   (revolute joint j)
//     parent_from_i(q) = parent_from_i_at_zero                                  (fixed frame)
// i.e. the joint sits at the frame's origin and turns it about its own `axis` (unit, in frame i).
// This is the thesis' "translation and alignment from the parent, then the joint's rotation on
// the right", without forcing the joint axis onto a local y axis.
#pragma once

#include <array>
#include <cmath>
#include <limits>

#include <Eigen/Core>

#include "capstep/kinematics/transform.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace kinematics {

/// Index of a frame in a tree, or -1 when adding it failed.
struct FrameId {
  int frame;      ///< the new frame's index; -1 when status != ok
  Status status;  ///< ok, invalid_parameter (full tree, bad parent, bad axis, NaN, mass < 0)
};

/// One frame of a KinematicTree.
template <typename Scalar>
struct TreeFrame {
  int parent = -1;                                           ///< parent frame (-1 for the root)
  int joint = -1;                                            ///< joint index, -1 for a fixed frame
  Transform<Scalar> parent_from_frame_at_zero{};             ///< offset at q = 0
  Vector3<Scalar> axis_in_frame = Vector3<Scalar>::UnitZ();  ///< unit joint axis
  Scalar mass = Scalar(0);                                   ///< link mass [kg]
  Vector3<Scalar> com_in_frame = Vector3<Scalar>::Zero();    ///< link centre of mass [m]
  /// FK shortcuts, set by the tree: the offset has no rotation; the axis is +-x, +-y or +-z
  /// (unit_axis 0, 1, 2; -1 for any other axis) with sign axis_sign.
  bool offset_is_translation = true;
  bool offset_is_zero = true;  ///< and the translation is zero too: the frame's origin is its parent's
  int unit_axis = 2;
  Scalar axis_sign = Scalar(1);
  int turned_a = 0, turned_b = 1;  ///< the columns a unit-axis joint turns: (k + 1) % 3, (k + 2) % 3
};

/// A tree of NumFrames frames (the root included) and NumJoints revolute joints.
template <typename Scalar, int NumJoints, int NumFrames>
class KinematicTree {
  static_assert(NumFrames >= 1, "a tree has at least its root frame");
  static_assert(NumJoints >= 1 && NumJoints < NumFrames, "each joint moves one non-root frame");

 public:
  using scalar_type = Scalar;
  static constexpr int num_joints = NumJoints;
  static constexpr int num_frames = NumFrames;
  static constexpr int root = 0;
  using JointVector = Eigen::Matrix<Scalar, NumJoints, 1>;

  KinematicTree() noexcept {
    lower_.setConstant(-std::numeric_limits<Scalar>::max());
    upper_.setConstant(std::numeric_limits<Scalar>::max());
    joint_frames_.fill(-1);
  }

  /// Adds a rigidly attached frame.
  [[nodiscard]] FrameId add_fixed(int parent, const Transform<Scalar>& parent_from_frame,
                                  Scalar mass = Scalar(0),
                                  const Vector3<Scalar>& com_in_frame = Vector3<Scalar>::Zero()) noexcept {
    return add(parent, parent_from_frame, -1, Vector3<Scalar>::UnitZ(), mass, com_in_frame);
  }

  /// Adds a frame turned by the next revolute joint (joint index = number of joints so far)
  /// about `axis_in_frame` (normalised here; must be non-zero).
  [[nodiscard]] FrameId add_revolute(int parent, const Transform<Scalar>& parent_from_frame,
                                     const Vector3<Scalar>& axis_in_frame, Scalar mass = Scalar(0),
                                     const Vector3<Scalar>& com_in_frame = Vector3<Scalar>::Zero()) noexcept {
    if (joint_count_ >= NumJoints) return {-1, Status::invalid_parameter};
    const Scalar n = axis_in_frame.norm();
    if (!std::isfinite(n) || !(n > Scalar(0))) return {-1, Status::invalid_parameter};
    return add(parent, parent_from_frame, joint_count_, axis_in_frame / n, mass, com_in_frame);
  }

  /// Adds a frame turned by revolute joint `joint` (0 <= joint < NumJoints, not yet used): for a
  /// chain whose joints are numbered in another order than they are mounted (a leg whose hip
  /// joints come pitch, roll, yaw from the torso, indexed yaw, roll, pitch as leg::LegJoint).
  /// Every consumer of the tree reads a frame's joint index, never assumes it follows the frames.
  [[nodiscard]] FrameId add_revolute_as(int joint, int parent, const Transform<Scalar>& parent_from_frame,
                                        const Vector3<Scalar>& axis_in_frame) noexcept {
    if (joint < 0 || joint >= NumJoints) return {-1, Status::invalid_parameter};
    const Scalar n = axis_in_frame.norm();
    if (!std::isfinite(n) || !(n > Scalar(0))) return {-1, Status::invalid_parameter};
    return add(parent, parent_from_frame, joint, axis_in_frame / n, Scalar(0), Vector3<Scalar>::Zero());
  }

  /// Mass [kg] and centre of mass [m] of an existing frame's link (the root's too).
  [[nodiscard]] Status set_mass(int frame, Scalar mass, const Vector3<Scalar>& com_in_frame) noexcept {
    if (frame < 0 || frame >= frame_count_ || !std::isfinite(mass) || !(mass >= Scalar(0)) ||
        !capstep::detail::all_finite(com_in_frame)) {
      return Status::invalid_parameter;
    }
    frames_[frame].mass = mass;
    frames_[frame].com_in_frame = com_in_frame;
    refresh_masses();
    return Status::ok;
  }

  /// Joint position limits [rad], lower <= upper. Default: unlimited.
  [[nodiscard]] Status set_joint_limits(int joint, Scalar lower, Scalar upper) noexcept {
    if (joint < 0 || joint >= NumJoints || std::isnan(lower) || std::isnan(upper) || !(lower <= upper)) {
      return Status::invalid_parameter;
    }
    lower_[joint] = lower;
    upper_[joint] = upper;
    return Status::ok;
  }

  /// True once all NumFrames frames and NumJoints joints are added: FK requires it.
  bool complete() const noexcept { return frame_count_ == NumFrames && joint_count_ == NumJoints; }
  int frame_count() const noexcept { return frame_count_; }
  int joint_count() const noexcept { return joint_count_; }
  const TreeFrame<Scalar>& frame(int i) const noexcept { return frames_[i]; }
  /// The frame a joint turns.
  int joint_frame(int joint) const noexcept { return joint_frames_[joint]; }
  const JointVector& lower_limits() const noexcept { return lower_; }
  const JointVector& upper_limits() const noexcept { return upper_; }
  bool valid_frame(int i) const noexcept { return i >= 0 && i < frame_count_; }

  /// Sum of link masses [kg].
  Scalar total_mass() const noexcept { return total_mass_; }
  /// Mass [kg] of frame i's link and all links below it (the root's: every link, summed leaves
  /// first). Kept with the masses: the CoM Jacobian and the static torques need them per pass.
  Scalar subtree_mass(int i) const noexcept { return subtree_mass_[i]; }

 private:
  FrameId add(int parent, const Transform<Scalar>& parent_from_frame, int joint, const Vector3<Scalar>& axis,
              Scalar mass, const Vector3<Scalar>& com) noexcept {
    if (frame_count_ >= NumFrames || parent < 0 || parent >= frame_count_ ||
        !parent_from_frame.all_finite() || !std::isfinite(mass) || !(mass >= Scalar(0)) ||
        !capstep::detail::all_finite(com) || (joint >= 0 && joint_frames_[joint] >= 0)) {
      return {-1, Status::invalid_parameter};  // ... or a joint index already used
    }
    TreeFrame<Scalar>& f = frames_[frame_count_];
    f.parent = parent;
    f.joint = joint;
    f.parent_from_frame_at_zero = parent_from_frame;
    f.axis_in_frame = axis;
    f.mass = mass;
    f.com_in_frame = com;
    f.offset_is_translation = parent_from_frame.rotation == Matrix3<Scalar>::Identity();
    f.offset_is_zero = f.offset_is_translation && parent_from_frame.translation == Vector3<Scalar>::Zero();
    f.unit_axis = -1;
    f.axis_sign = Scalar(1);
    for (int k = 0; k < 3; ++k) {
      if (std::abs(axis[k]) == Scalar(1) && axis.squaredNorm() == Scalar(1)) {
        f.unit_axis = k;
        f.axis_sign = axis[k];
        f.turned_a = (k + 1) % 3;
        f.turned_b = (k + 2) % 3;
      }
    }
    if (joint >= 0) {
      joint_frames_[joint] = frame_count_;
      ++joint_count_;
    }
    const int id = frame_count_++;
    refresh_masses();
    return {id, Status::ok};
  }

  void refresh_masses() noexcept {
    total_mass_ = Scalar(0);
    for (int i = 0; i < frame_count_; ++i) {
      total_mass_ += frames_[i].mass;
      subtree_mass_[i] = frames_[i].mass;
    }
    for (int i = frame_count_ - 1; i > 0; --i) subtree_mass_[frames_[i].parent] += subtree_mass_[i];
  }

  std::array<TreeFrame<Scalar>, NumFrames> frames_{};
  std::array<int, NumJoints> joint_frames_{};  // -1: not added yet
  JointVector lower_;
  JointVector upper_;
  std::array<Scalar, NumFrames> subtree_mass_{};
  Scalar total_mass_ = Scalar(0);
  int frame_count_ = 1;  // the root
  int joint_count_ = 0;
};

template <int NumJoints, int NumFrames>
using KinematicTreef = KinematicTree<float, NumJoints, NumFrames>;
template <int NumJoints, int NumFrames>
using KinematicTreed = KinematicTree<double, NumJoints, NumFrames>;

}  // namespace kinematics
}  // namespace capstep
