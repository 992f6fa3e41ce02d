// The walker's leg IK stage: both legs' joint angles that put each sole at its pose in the torso
// frame, for a BodyModel. Closed-form legs (BodyModel::closed_form_legs) are solved by
// leg::leg_ik (thesis 4.3); legs modelled from their axis lines by the numeric IK (ik/solver.hpp),
// one pose task per leg on the leg's own 6-joint tree, warm-started from the previous angles.
//
// CAPSTEP_NO_NUMERIC_LEG_IK (define it for the whole program, before any capstep include): the
// stage, and with it the walker, compiles without the numeric IK, for firmware whose legs are
// closed-form. A body whose legs are not (BodyModel::closed_form_legs false) then gets
// invalid_parameter and its angles unchanged. The walker's code is about half without it
// (docs/arm.md) and a unit that compiles the walker builds faster.
#pragma once

#include <array>

#include <Eigen/Core>

#include "capstep/gait/body_model.hpp"
#ifndef CAPSTEP_NO_NUMERIC_LEG_IK
#include "capstep/ik/solver.hpp"
#include "capstep/ik/task.hpp"
#endif
#include "capstep/kinematics/transform.hpp"
#include "capstep/leg/leg_ik.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace gait {

/// Holds the numeric IK's workspace (no heap); one per walker.
template <typename Scalar>
class LegSolver {
 public:
  using Transform = kinematics::Transform<Scalar>;

  /// Sets both legs of `joint_angles` (in: the warm start, out: the solution) so that the sole of
  /// leg `side` (0 left, 1 right) is at torso_from_sole[side]. A leg whose solve fails with
  /// invalid_input or invalid_parameter keeps its angles; an unreachable pose gets the closest
  /// angles the solver found. Returns the first non-ok status of the two legs.
  /// With `sin_cos`, each angle's sine and cosine are set where its angle is (closed-form legs:
  /// leg::LegIkResult::sin_cos, no libm call; numeric legs: sin_cos of the angle), for an FK of
  /// the angles (kinematics::forward_kinematics with sin_cos).
  Status solve(const BodyModel<Scalar>& body, const Transform (&torso_from_sole)[2],
               JointVector<Scalar>& joint_angles,
               std::array<capstep::detail::SineCosine<Scalar>, walker_joints>* sin_cos = nullptr) noexcept;

  /// The numeric IK's iteration limit per leg and cycle: at 100 Hz the warm start is a cycle old
  /// and 2-4 iterations converge; the limit bounds the worst case.
  int max_iterations = 20;

#ifndef CAPSTEP_NO_NUMERIC_LEG_IK
 private:
  /// MaxRows 6 keeps every product below Eigen's GEMM threshold (no blocking workspace, which
  /// may use the heap); one pose task, and only its code compiled (compile time, task.hpp).
  ik::IkSolver<Scalar, 6, 8, 1, 6, ik::pose_tasks_only> numeric_{};
#endif
};

template <typename Scalar>
Status LegSolver<Scalar>::solve(
    const BodyModel<Scalar>& body, const Transform (&torso_from_sole)[2], JointVector<Scalar>& joint_angles,
    std::array<capstep::detail::SineCosine<Scalar>, walker_joints>* sin_cos) noexcept {
  Status status = Status::ok;
  for (int side = 0; side < 2; ++side) {
    Status leg_status;
    if (body.closed_form_legs) {
      const leg::LegIkResult<Scalar> ik = leg::leg_ik(body.leg, side_from_index(side), torso_from_sole[side]);
      leg_status = ik.status;
      if (ik.status == Status::ok || ik.status == Status::unreachable) {
        joint_angles.template segment<6>(6 * side) = ik.q;
        if (sin_cos != nullptr) {
          for (int k = 0; k < 6; ++k) (*sin_cos)[6 * side + k] = ik.sin_cos[k];
        }
      }
    } else {
#ifdef CAPSTEP_NO_NUMERIC_LEG_IK
      leg_status = Status::invalid_parameter;  // compiled without the numeric IK
#else
      ik::SolveOptions<Scalar> options;
      options.max_iterations = max_iterations;
      ik::TaskStack<Scalar, 6, 1> stack;
      (void)stack.add(ik::pose_task<Scalar>(body.leg_tree_frames[side].sole, 0, torso_from_sole[side]));
      Eigen::Matrix<Scalar, 6, 1> q = joint_angles.template segment<6>(6 * side);
      leg_status = numeric_.solve(body.leg_trees[side], stack, q, options).status;
      if (leg_status != Status::invalid_input && leg_status != Status::invalid_parameter) {
        joint_angles.template segment<6>(6 * side) = q;
        if (sin_cos != nullptr) {
          for (int k = 0; k < 6; ++k) (*sin_cos)[6 * side + k] = capstep::detail::sin_cos(q[k]);
        }
      }
#endif
    }
    if (leg_status != Status::ok && status == Status::ok) status = leg_status;
  }
  return status;
}

}  // namespace gait
}  // namespace capstep

/// Explicit instantiation of this stage for one Scalar (see walker.hpp, CAPSTEP_EXTERN_TEMPLATES).
#ifdef CAPSTEP_NO_NUMERIC_LEG_IK
#define CAPSTEP_LEG_SOLVER_INSTANCES(EXTERN, S) EXTERN template class capstep::gait::LegSolver<S>;
#else
#define CAPSTEP_LEG_SOLVER_INSTANCES(EXTERN, S)                                             \
  EXTERN template class capstep::ik::IkSolver<S, 6, 8, 1, 6, capstep::ik::pose_tasks_only>; \
  EXTERN template class capstep::gait::LegSolver<S>;
#endif

#ifdef CAPSTEP_EXTERN_TEMPLATES
CAPSTEP_LEG_SOLVER_INSTANCES(extern, float)
CAPSTEP_LEG_SOLVER_INSTANCES(extern, double)
#endif
