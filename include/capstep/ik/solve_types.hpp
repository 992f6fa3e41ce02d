// The plain types of the prioritised IK (solver.hpp): the task stack one problem is posed in, how
// its levels are combined (Hierarchy), the solve options (tolerances, step bound, limit margin and
// escape, damping) and the results of IkSolver::solve() and step(). Apart from the solver, so code
// that only builds stacks or reads results does not parse the iteration.
#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Core>

#include "capstep/ik/dls.hpp"
#include "capstep/ik/task.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace ik {

/// The tasks of one IK problem (at most MaxTasks) and the posture reference.
template <typename Scalar, int NumJoints, int MaxTasks>
struct TaskStack {
  static_assert(MaxTasks >= 1, "a stack holds at least one task");
  std::array<Task<Scalar>, MaxTasks> tasks{};
  int count = 0;
  Eigen::Matrix<Scalar, NumJoints, 1> posture_reference =
      Eigen::Matrix<Scalar, NumJoints, 1>::Zero();  ///< [rad]

  /// Appends a task; invalid_parameter when the stack is full.
  [[nodiscard]] Status add(const Task<Scalar>& task) noexcept {
    if (count >= MaxTasks) return Status::invalid_parameter;
    tasks[count++] = task;
    return Status::ok;
  }
  void clear() noexcept { count = 0; }
};

/// How levels are combined.
enum class Hierarchy : std::uint8_t {
  recursive,          ///< dq_i = dq_{i-1} + (J_i N_{i-1})^# (e_i - J_i dq_{i-1}) (default)
  thesis_projection,  ///< dq_i = dq_{i-1} + N_{i-1} J_i^# e_i (thesis 2.3)
};

template <typename Scalar>
struct SolveOptions {
  int max_iterations = 50;                      ///< iteration bound
  Scalar position_tolerance = Scalar(1e-6);     ///< [m] every position/com task error below this
  Scalar orientation_tolerance = Scalar(1e-5);  ///< [rad] every orientation/axis error below this
  Scalar step_tolerance = Scalar(1e-9);         ///< [rad] max |dq| below which the iteration stalled
  /// Relative decrease of the top task's squared error below which the iteration stalled (1e-9;
  /// 1e-6 in float, whose rounding noise in |e|^2 is ~1e-7 relative).
  Scalar progress_tolerance = sizeof(Scalar) < sizeof(double) ? Scalar(1e-6) : Scalar(1e-9);
  Scalar max_step = Scalar(0.5);  ///< [rad] max |dq| per iteration (scaled down above)
  /// [rad] with a posture task in the stack, the solve ends `ok` once the geometric tasks are
  /// within their tolerances and the lower priorities' part of the last step (what they moved
  /// in the room the higher ones leave) was below this: they are at their optimum to first order.
  Scalar lower_step_tolerance = Scalar(1e-6);
  /// [rad] band inside the limits where the avoidance term pushes joints out, through the null
  /// space of all tasks. Off (0) by default: a task at a singularity leaves a null direction
  /// that is one to first order only (bending the stretched knee with the hip and ankle shortens
  /// the leg at second order), so a target that needs a joint at its limit - the stretched knee -
  /// would be pushed off it until the trust region cuts the push. Use it for redundant chains;
  /// clamping alone already keeps every limit.
  Scalar limit_margin = Scalar(0);
  Scalar limit_gain = Scalar(0.5);  ///< fraction of the band intrusion undone per step
  /// [rad] once, when the iteration stalls away from the targets with joints resting on a limit,
  /// those joints are moved this far inside before giving up. A joint clamped at a singular
  /// limit (the stretched knee at 0) has no first-order effect (the leg length is stationary
  /// there), so Gauss-Newton alone could never bend it again for a target that needs it. Only
  /// such joints: those whose move the other joints compensate to first order up to
  /// damping.singular_threshold per radian. A joint the target holds on its limit stays (moving
  /// it only takes the iteration away from the target, and back: the knee may not come along).
  Scalar limit_escape = Scalar(0.1);
  /// Once, when the iteration stalls away from the targets (after limit_escape), the top level's
  /// pose tasks are re-solved from there with their rotation rows weighted (position_tolerance /
  /// orientation_tolerance)^2, the two errors counted in units of their tolerances. A minimum of
  /// the error with metres and radians counted equally need not be one in that weighting, and
  /// the tolerances are what ok is judged by. Kept only if it ends within them; otherwise q
  /// returns to where the first solve stalled (unreachable at its local minimum).
  bool reweight_rotation = true;
  DampingParameters<Scalar> damping{};
  Hierarchy hierarchy = Hierarchy::recursive;
};

/// Result of IkSolver::solve().
template <typename Scalar>
struct IkResult {
  Status status;             ///< ok (converged), not_converged (max_iterations), unreachable (stalled away
                             ///< from the targets: q is the prioritised least-squares pose),
                             ///< invalid_input (NaN/Inf q or target), invalid_parameter (stack)
  int iterations;            ///< steps taken
  Scalar position_error;     ///< [m] largest position/com error at the returned q
  Scalar orientation_error;  ///< [rad] largest orientation/axis error at the returned q
};

/// Result of IkSolver::step().
template <typename Scalar, int NumJoints>
struct IkStep {
  Eigen::Matrix<Scalar, NumJoints, 1> dq;  ///< [rad]; zero when status != ok
  Status status;
};

}  // namespace ik
}  // namespace capstep
