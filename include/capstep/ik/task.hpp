// IK tasks (thesis 2.3, 5.1.2): frame position, frame orientation, relative pose between two
// frames, single-axis alignment, centre of mass, posture; each gives its error rows e and
// Jacobian rows J (both in the task's reference frame) so that J dq ~ e to first order.
//
// Errors, with X = reference_from_frame at the current q:
//   position     e = p* - X p                                  (3 rows, [m])
//   orientation  e = log(R* X.R^T): the rotation that takes the frame onto the target, in the
//                reference frame, so exp([J_rot dq]) X.R = R* to first order       (3 rows)
//   pose         both of the above                                                 (6 rows)
//   axis         d = X.R u should point along d*: e = the two components of
//                atan2(|d x d*|, d.d*) (d x d*)/|d x d*| orthogonal to d (the rotation that
//                aligns them; its component along d does nothing), J = those rows of J_rot (2 rows)
//   com          e = c* - c                                   (3 rows, [m])
//   posture      e = q_ref - q, J = I                          (NumJoints rows)
// Batch tasks of the thesis (2.3, 5.1.2) are tasks sharing a priority; rows are scaled by
// sqrt(weight) so the least-squares cost is sum weight |e|^2.
#pragma once

#include <cmath>
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross()

#include "capstep/kinematics/com.hpp"
#include "capstep/kinematics/forward.hpp"
#include "capstep/kinematics/jacobian.hpp"
#include "capstep/kinematics/transform.hpp"
#include "capstep/kinematics/tree.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace ik {

enum class TaskKind : std::uint8_t { position, orientation, pose, axis, com, posture };

/// One task. Build it with the *_task() helpers below.
template <typename Scalar>
struct Task {
  TaskKind kind = TaskKind::position;
  int frame = 0;      ///< the moving frame (ignored by com and posture)
  int reference = 0;  ///< the frame targets are expressed in (ignored by posture)
  /// position/pose: point on the frame [m]; axis: unit axis of the frame
  kinematics::Vector3<Scalar> point_in_frame = kinematics::Vector3<Scalar>::Zero();
  /// position/com: translation [m]; orientation: rotation; pose: both; axis: translation =
  /// target direction (unit)
  kinematics::Transform<Scalar> target{};
  Scalar weight = Scalar(1);           ///< row weight (position rows of a pose)
  Scalar rotation_weight = Scalar(1);  ///< pose only: weight of the rotation rows
  int priority = 0;                    ///< 0 = highest; equal priorities form one batch
};

using Taskf = Task<float>;
using Taskd = Task<double>;

namespace detail {
/// The fields every task builder sets.
template <typename Scalar>
inline Task<Scalar> make_task(TaskKind kind, int frame, int reference, int priority, Scalar weight) noexcept {
  Task<Scalar> t;
  t.kind = kind;
  t.frame = frame;
  t.reference = reference;
  t.priority = priority;
  t.weight = weight;
  return t;
}
}  // namespace detail

/// Position of `point_in_frame` on `frame`, in `reference`, toward `target_in_reference` [m].
template <typename Scalar>
inline Task<Scalar> position_task(int frame, int reference,
                                  const kinematics::Vector3<Scalar>& target_in_reference, int priority = 0,
                                  Scalar weight = Scalar(1),
                                  const kinematics::detail::nondeduced<kinematics::Vector3<Scalar>>&
                                      point_in_frame = kinematics::Vector3<Scalar>::Zero()) noexcept {
  Task<Scalar> t = detail::make_task(TaskKind::position, frame, reference, priority, weight);
  t.point_in_frame = point_in_frame;
  t.target.translation = target_in_reference;
  return t;
}

/// Orientation of `frame` in `reference` toward `reference_R_frame`.
template <typename Scalar>
inline Task<Scalar> orientation_task(int frame, int reference,
                                     const kinematics::Matrix3<Scalar>& reference_R_frame, int priority = 0,
                                     Scalar weight = Scalar(1)) noexcept {
  Task<Scalar> t = detail::make_task(TaskKind::orientation, frame, reference, priority, weight);
  t.target.rotation = reference_R_frame;
  return t;
}

/// Full pose of `frame` relative to `reference` (also across chains: foot to foot, root to foot).
template <typename Scalar>
inline Task<Scalar> pose_task(int frame, int reference,
                              const kinematics::Transform<Scalar>& reference_from_frame, int priority = 0,
                              Scalar weight = Scalar(1), Scalar rotation_weight = Scalar(1)) noexcept {
  Task<Scalar> t = detail::make_task(TaskKind::pose, frame, reference, priority, weight);
  t.target = reference_from_frame;
  t.rotation_weight = rotation_weight;
  return t;
}

/// The unit `axis_in_frame` of `frame` should point along `direction_in_reference` (e.g. keep
/// the torso's z up, keep the sole level).
template <typename Scalar>
inline Task<Scalar> axis_task(
    int frame, int reference, const kinematics::Vector3<Scalar>& axis_in_frame,
    const kinematics::detail::nondeduced<kinematics::Vector3<Scalar>>& direction_in_reference,
    int priority = 0, Scalar weight = Scalar(1)) noexcept {
  Task<Scalar> t = detail::make_task(TaskKind::axis, frame, reference, priority, weight);
  t.point_in_frame = axis_in_frame.normalized();
  t.target.translation = direction_in_reference.normalized();
  return t;
}

/// Whole-body centre of mass, in `reference`, toward `target_in_reference` [m].
template <typename Scalar>
inline Task<Scalar> com_task(int reference, const kinematics::Vector3<Scalar>& target_in_reference,
                             int priority = 0, Scalar weight = Scalar(1)) noexcept {
  Task<Scalar> t = detail::make_task(TaskKind::com, 0, reference, priority, weight);
  t.target.translation = target_in_reference;
  return t;
}

/// Joint regularisation toward the stack's posture reference (usually the lowest priority).
template <typename Scalar>
inline Task<Scalar> posture_task(int priority, Scalar weight = Scalar(1)) noexcept {
  return detail::make_task(TaskKind::posture, 0, 0, priority, weight);
}

/// A set of task kinds, a bit per TaskKind: what an IkSolver compiles. A solver given only the
/// kinds it is used with (the walker's legs: pose) does not compile the others' errors and
/// Jacobians (each kind's Eigen expressions cost compile time in every unit that instantiates it).
using TaskKinds = std::uint8_t;
constexpr TaskKinds task_kind_bit(TaskKind kind) noexcept { return TaskKinds(1u << unsigned(kind)); }
constexpr bool has_task_kind(TaskKinds kinds, TaskKind kind) noexcept {
  return (kinds & task_kind_bit(kind)) != 0;
}
inline constexpr TaskKinds all_task_kinds = 0x3f;  ///< every TaskKind (the default)
inline constexpr TaskKinds pose_tasks_only = task_kind_bit(TaskKind::pose);

/// Number of rows a task contributes.
template <int NumJoints>
constexpr int task_rows(TaskKind kind) noexcept {
  return kind == TaskKind::pose ? 6 : kind == TaskKind::axis ? 2 : kind == TaskKind::posture ? NumJoints : 3;
}

namespace detail {

template <int NumJoints>
constexpr int max_task_rows() noexcept {
  return NumJoints > 6 ? NumJoints : 6;
}

/// Row-major storage for stacks of Jacobian rows: the solver reads them a row at a time
/// (J J^T, J_k dq), which then are contiguous and vectorise (Eigen needs column-major for N = 1).
template <typename Scalar, int Rows, int NumJoints>
using RowsMatrix = Eigen::Matrix<Scalar, Rows, NumJoints, NumJoints == 1 ? Eigen::ColMajor : Eigen::RowMajor>;

/// Weighted rows of one task at the current poses, and its unweighted error norms.
template <typename Scalar, int NumJoints>
struct TaskRows {
  static constexpr int max_rows = max_task_rows<NumJoints>();
  RowsMatrix<Scalar, max_rows, NumJoints> J;
  Eigen::Matrix<Scalar, max_rows, 1> e;
  int rows = 0;
  Scalar position_error = Scalar(0);     ///< [m]; geometric tasks only
  Scalar orientation_error = Scalar(0);  ///< [rad]; geometric tasks only
};

template <typename Scalar>
inline bool task_valid(const Task<Scalar>& t, int frame_count) noexcept {
  const bool frames_ok =
      t.kind == TaskKind::posture || ((t.kind == TaskKind::com || (t.frame >= 0 && t.frame < frame_count)) &&
                                      t.reference >= 0 && t.reference < frame_count);
  return frames_ok && t.priority >= 0 && std::isfinite(t.weight) && t.weight >= Scalar(0) &&
         std::isfinite(t.rotation_weight) && t.rotation_weight >= Scalar(0) &&
         capstep::detail::all_finite(t.point_in_frame) && t.target.all_finite();
}

/// Two unit vectors orthogonal to the unit vector d and to each other.
template <typename Scalar>
inline void orthonormal_basis(const kinematics::Vector3<Scalar>& d, kinematics::Vector3<Scalar>& b1,
                              kinematics::Vector3<Scalar>& b2) noexcept {
  const kinematics::Vector3<Scalar> seed = std::abs(d.x()) < Scalar(0.6)
                                               ? kinematics::Vector3<Scalar>::UnitX()
                                               : kinematics::Vector3<Scalar>::UnitY();
  b1 = d.cross(seed).normalized();
  b2 = d.cross(b1);
}

/// Fills the Jacobian rows out.J of task `t` at `poses` (the rows evaluate_task() reports);
/// invalid_parameter for a kind not in Kinds.
template <TaskKinds Kinds = all_task_kinds, typename Scalar, int NumJoints, int NumFrames>
inline Status task_jacobian(const kinematics::KinematicTree<Scalar, NumJoints, NumFrames>& tree,
                            const kinematics::FramePoses<Scalar, NumFrames>& poses, const Task<Scalar>& t,
                            TaskRows<Scalar, NumJoints>& out) noexcept {
  using V = kinematics::Vector3<Scalar>;
  namespace k = kinematics;
  const Scalar w = std::sqrt(t.weight);
  switch (t.kind) {
    case TaskKind::posture:
      if constexpr (has_task_kind(Kinds, TaskKind::posture)) {
        out.J.template topRows<NumJoints>().setZero();
        out.J.template topRows<NumJoints>().diagonal().setConstant(w);
        return Status::ok;
      }
      return Status::invalid_parameter;
    case TaskKind::com: {
      if constexpr (has_task_kind(Kinds, TaskKind::com)) {
        k::Jacobian3<Scalar, NumJoints> J_com_q;
        const Status s = k::jacobian_com(tree, poses, t.reference, J_com_q);
        if (s != Status::ok) return s;
        out.J.template topRows<3>() = w * J_com_q;
        return Status::ok;
      }
      return Status::invalid_parameter;
    }
    case TaskKind::position: {
      if constexpr (has_task_kind(Kinds, TaskKind::position)) {
        k::Jacobian3<Scalar, NumJoints> J_pos_q;
        (void)k::jacobian_position(tree, poses, t.frame, t.reference, t.point_in_frame, J_pos_q);
        out.J.template topRows<3>() = w * J_pos_q;
        return Status::ok;
      }
      return Status::invalid_parameter;
    }
    case TaskKind::orientation: {
      if constexpr (has_task_kind(Kinds, TaskKind::orientation)) {
        k::Jacobian3<Scalar, NumJoints> J_rot_q;
        (void)k::jacobian_orientation(tree, poses, t.frame, t.reference, J_rot_q);
        out.J.template topRows<3>() = w * J_rot_q;
        return Status::ok;
      }
      return Status::invalid_parameter;
    }
    case TaskKind::pose: {
      if constexpr (has_task_kind(Kinds, TaskKind::pose)) {
        const Scalar wr = std::sqrt(t.weight * t.rotation_weight);
        k::PoseJacobian<Scalar, NumJoints> J_pose_q;
        (void)k::jacobian_pose(tree, poses, t.frame, t.reference, t.point_in_frame, J_pose_q);
        out.J.template topRows<3>() = w * J_pose_q.template topRows<3>();
        out.J.template middleRows<3>(3) = wr * J_pose_q.template bottomRows<3>();
        return Status::ok;
      }
      return Status::invalid_parameter;
    }
    case TaskKind::axis: {
      if constexpr (has_task_kind(Kinds, TaskKind::axis)) {
        // The rows are J_rot projected on the basis orthogonal to the current axis d (as the error).
        const V d = (poses.root_from_frame[t.reference].rotation.transpose() *
                     poses.root_from_frame[t.frame].rotation) *
                    t.point_in_frame;
        V b1, b2;
        orthonormal_basis(d, b1, b2);
        k::Jacobian3<Scalar, NumJoints> J_rot_q;
        (void)k::jacobian_orientation(tree, poses, t.frame, t.reference, J_rot_q);
        out.J.row(0) = w * (b1.transpose() * J_rot_q);
        out.J.row(1) = w * (b2.transpose() * J_rot_q);
        return Status::ok;
      }
      return Status::invalid_parameter;
    }
    default: return Status::invalid_parameter;
  }
}

/// Fills `out` for task `t`: its error rows and norms, and with `with_jacobian` also its
/// Jacobian rows (task_jacobian()); without, the errors only (convergence test). invalid_parameter
/// for a kind not in Kinds.
template <TaskKinds Kinds = all_task_kinds, typename Scalar, int NumJoints, int NumFrames>
inline Status evaluate_task(const kinematics::KinematicTree<Scalar, NumJoints, NumFrames>& tree,
                            const kinematics::FramePoses<Scalar, NumFrames>& poses, const Task<Scalar>& t,
                            const Eigen::Matrix<Scalar, NumJoints, 1>& q,
                            const Eigen::Matrix<Scalar, NumJoints, 1>& q_reference, bool with_jacobian,
                            TaskRows<Scalar, NumJoints>& out) noexcept {
  using V = kinematics::Vector3<Scalar>;
  namespace k = kinematics;
  out.rows = task_rows<NumJoints>(t.kind);
  out.position_error = Scalar(0);
  out.orientation_error = Scalar(0);
  const Scalar w = std::sqrt(t.weight);
  if (t.kind == TaskKind::posture) {
    if constexpr (has_task_kind(Kinds, TaskKind::posture)) {
      out.e.template head<NumJoints>() = w * (q_reference - q);
    } else {
      return Status::invalid_parameter;
    }
  } else if (t.kind == TaskKind::com) {
    if constexpr (has_task_kind(Kinds, TaskKind::com)) {
      const k::CenterOfMass<Scalar> c = k::center_of_mass(tree, poses, t.reference);
      if (c.status != Status::ok) return c.status;
      const V e = t.target.translation - c.com_in_reference;
      out.position_error = e.norm();
      out.e.template head<3>() = w * e;
    } else {
      return Status::invalid_parameter;
    }
  } else {
    const k::Transform<Scalar> X =
        poses.root_from_frame[t.reference].inverse() * poses.root_from_frame[t.frame];
    switch (t.kind) {
      case TaskKind::position: {
        if constexpr (has_task_kind(Kinds, TaskKind::position)) {
          const V e = t.target.translation - X.apply(t.point_in_frame);
          out.position_error = e.norm();
          out.e.template head<3>() = w * e;
        } else {
          return Status::invalid_parameter;
        }
        break;
      }
      case TaskKind::orientation: {
        if constexpr (has_task_kind(Kinds, TaskKind::orientation)) {
          const V e = k::rotation_log<Scalar>(t.target.rotation * X.rotation.transpose());
          out.orientation_error = e.norm();
          out.e.template head<3>() = w * e;
        } else {
          return Status::invalid_parameter;
        }
        break;
      }
      case TaskKind::pose: {
        if constexpr (has_task_kind(Kinds, TaskKind::pose)) {
          const V e_pos = t.target.translation - X.apply(t.point_in_frame);
          const V e_rot = k::rotation_log<Scalar>(t.target.rotation * X.rotation.transpose());
          out.position_error = e_pos.norm();
          out.orientation_error = e_rot.norm();
          out.e.template head<3>() = w * e_pos;
          out.e.template segment<3>(3) = std::sqrt(t.weight * t.rotation_weight) * e_rot;
        } else {
          return Status::invalid_parameter;
        }
        break;
      }
      case TaskKind::axis: {
        if constexpr (has_task_kind(Kinds, TaskKind::axis)) {
          const V d = X.rotation * t.point_in_frame;
          const V& d_target = t.target.translation;
          const V cross = d.cross(d_target);
          const Scalar s = cross.norm(), c = d.dot(d_target);
          const Scalar angle = std::atan2(s, c);
          V b1, b2;
          orthonormal_basis(d, b1, b2);
          // The aligning rotation; for d = -d* any axis orthogonal to d will do.
          const V rotation = s > Scalar(0) ? V(cross * (angle / s)) : V(angle * b1);
          out.orientation_error = angle;
          out.e[0] = w * b1.dot(rotation);
          out.e[1] = w * b2.dot(rotation);
        } else {
          return Status::invalid_parameter;
        }
        break;
      }
      default: return Status::invalid_parameter;
    }
  }
  return with_jacobian ? task_jacobian<Kinds>(tree, poses, t, out) : Status::ok;
}

}  // namespace detail
}  // namespace ik
}  // namespace capstep
