// Prioritised damped-least-squares IK (thesis 2.2.2, 2.3): a task stack of compile-time bound,
// batch tasks per priority, a strict hierarchy in the recursive null-space form, joint limits
// kept by clamping plus a limit-avoidance term, warm start, stop criteria and a status.
//
// One iteration at q, with levels i = 1..L in priority order (J_i, e_i: weighted task rows):
//   dq_1 = dq_fixed + Jt_1^# (e_1 - J_1 dq_fixed),  Jt_1 = J_1 S   (S: identity, clamped joints zeroed)
//   Jt_i = J_i P_{i-1},  et_i = e_i - J_i dq_{i-1}                    (i > 1)
//   dq_i = dq_{i-1} + Jt_i^# et_i,            Jt^# = Jt^T (Jt Jt^T + lambda^2 I)^-1 (dls.hpp)
//   P_0 = S,  P_i = P_{i-1} - Jt_i^T (Jt_i Jt_i^T + shift I)^-1 Jt_i
//   dq   = dq_L + P_L g,   g = limit-avoidance gradient (pushes joints out of the margin band)
// This header: the solver class, solve() (the trust region on the top level's damping, when a
// rise gets the geodesic acceleration or is undone, the stop rule), step() and validation. The
// task evaluation, the step itself (levels, clamping, room, projectors, correction), the limit
// escape and the rotation re-weighting are solver_step.hpp; the types are solve_types.hpp. Why
// each rule is as it is (the recursive form over the thesis' 2.3, shifted projectors,
// Marquardt's gain ratio, one clamp per pass, the stop rule): docs/library.md, "The numeric IK,
// in detail".
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <Eigen/Core>

#include "capstep/ik/dls.hpp"
#include "capstep/ik/solve_types.hpp"
#include "capstep/ik/task.hpp"
#include "capstep/kinematics/forward.hpp"
#include "capstep/kinematics/tree.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace ik {

namespace detail {
template <int NumJoints>
constexpr int default_max_rows() noexcept {
  return NumJoints > 12 ? NumJoints : 12;
}
}  // namespace detail

/// The solver and its workspace (no heap; not thread-safe: one per thread). MaxRows bounds the
/// rows of one priority level. Kinds: the task kinds it compiles (task.hpp; all by default); a
/// stack with another kind is invalid_parameter.
template <typename Scalar, int NumJoints, int NumFrames, int MaxTasks = 4,
          int MaxRows = detail::default_max_rows<NumJoints>(), TaskKinds Kinds = all_task_kinds>
class IkSolver {
 public:
  using Tree = kinematics::KinematicTree<Scalar, NumJoints, NumFrames>;
  using Stack = TaskStack<Scalar, NumJoints, MaxTasks>;
  using JointVector = Eigen::Matrix<Scalar, NumJoints, 1>;

  /// Iterates from the warm start `q` [rad] (the previous cycle's solution) and leaves the
  /// result in q, always finite and within the tree's joint limits.
  [[nodiscard]] IkResult<Scalar> solve(const Tree& tree, const Stack& stack, JointVector& q,
                                       const SolveOptions<Scalar>& options = {}) noexcept;

  /// One iteration's step at q (FK, tasks, hierarchy, limits), without applying it.
  [[nodiscard]] IkStep<Scalar, NumJoints> step(const Tree& tree, const Stack& stack, const JointVector& q,
                                               const SolveOptions<Scalar>& options = {}) noexcept;

  /// Poses at the last q the solver evaluated (after solve(): the returned q).
  const kinematics::FramePoses<Scalar, NumFrames>& poses() const noexcept { return poses_; }

 private:
  using Rows = detail::TaskRows<Scalar, NumJoints>;
  /// One task is one priority level: a one-task solver (the walker's legs) compiles no lower
  /// levels (their projection, room and correction code: about a tenth of its compile time).
  static constexpr bool has_lower_levels = MaxTasks > 1;

  Status validate(const Tree& tree, const Stack& stack, const SolveOptions<Scalar>& o) const noexcept;

  /// Moves joints resting on (within a hundredth of the move of) a limit o.limit_escape inside,
  /// or to the middle of a range narrower than 2 limit_escape (a knee limited to [0, 0.02] needs
  /// its bend as much as a wide one): only those whose move the other joints compensate to first
  /// order up to the damping's singular threshold (a singular limit: the stretched knee); false
  /// when none.
  bool escape_limits(const Tree& tree, const Stack& stack, JointVector& q,
                     const SolveOptions<Scalar>& o) noexcept;
  /// reweighted_stack_ = `stack` with the top level's pose tasks' rotation weight times
  /// (position_tolerance / orientation_tolerance)^2; false when that changes nothing.
  bool reweight_top_rotation(const Stack& stack, const SolveOptions<Scalar>& o) noexcept;

  static JointVector clamp_to_limits(const Tree& tree, const JointVector& q) noexcept {
    return q.cwiseMax(tree.lower_limits()).cwiseMin(tree.upper_limits());
  }

  /// Task rows at the current poses, the error norms and the priority levels.
  void evaluate(const Tree& tree, const Stack& stack, const JointVector& q, bool with_jacobian) noexcept;

  void compute_step(const Tree& tree, const Stack& stack, const JointVector& q, const SolveOptions<Scalar>& o,
                    JointVector& dq) noexcept;

  /// Loads level l's rows into Jt_ and et_; returns their count. Without `P` (the top level, and
  /// every level of the thesis' form): Jt = J S and et = e - J dq_fixed; with it: Jt = J P and
  /// et = e - J dq (the recursive form).
  int load_level(const Stack& stack, int l, const JointVector& free, const JointVector& dq_fixed,
                 const Eigen::Matrix<Scalar, NumJoints, NumJoints>* P = nullptr,
                 const JointVector* dq = nullptr) noexcept;

  /// The damped step of the loaded level, Jt^T (Jt Jt^T + lambda^2 I)^-1 et.
  void solve_level(int m, const SolveOptions<Scalar>& o, int l, JointVector& level_step) noexcept;

  /// P -= Jt^T (Jt Jt^T + shift I)^-1 Jt for the loaded level (thesis: P -= P Jt^T (...)^-1 Jt):
  /// with the factorisation's tiny shift only, never the step's damping. A damped projector
  /// I - Jt^T (Jt Jt^T + lambda^2 I)^-1 Jt keeps the fraction lambda^2 / (sigma^2 + lambda^2) of
  /// each direction of singular value sigma, and the lower level's step, which inverts J P,
  /// scales that leak back up to its full size: near a singularity (the bending knee) the lower
  /// level moved the higher level's joints as if unprojected. A damped step's A + shift I goes
  /// to `shifted` (the top level's is kept for correct_top_level()); returns the factor used.
  const detail::SymmetricFactor<Scalar, MaxRows>* project_out_level(
      int m, const SolveOptions<Scalar>& o, bool thesis,
      detail::SymmetricFactor<Scalar, MaxRows>& shifted) noexcept;

  /// Removes joint j's direction from the room P (the projector onto the room's intersection with
  /// e_j's orthogonal complement, P - P e_j e_j^T P / P_jj); false when P leaves j no room.
  bool remove_from_room(int j) noexcept;

  /// |e|^2 - |e - J dq|^2 over the top level's rows: the decrease of its weighted squared error
  /// that the linearisation at the current q predicts for the step dq (e - J dq is kept for
  /// accelerate()).
  Scalar top_predicted_decrease(const Stack& stack, const JointVector& dq) noexcept;

  /// Geodesic acceleration (Transtrum & Sethna 2012, "Improvements to the Levenberg-Marquardt
  /// algorithm", 3): for a step v that raised the top error, the second-order term of e along
  /// v is, by the finite difference over the step itself (h = 1), d = e(q + v) - (e - J v), and
  /// v + J^# d (the same damped factorisation, the same clamped joints) follows the curved
  /// valley of a near-singular target to second order, where v alone leaves it. q is the
  /// trial q + v on entry; true (q the accelerated point, its errors evaluated) when that
  /// lowers the top error below `previous_error`, else q and its errors are left as they were.
  bool accelerate(const Tree& tree, const Stack& stack, JointVector& q, Scalar previous_error) noexcept;

  /// Removes what the lower levels' steps leaked into the top level's linearised error: P is
  /// exact only up to rounding (~eps cond(J J^T) of the top level, 1e-3 in float for a biped's
  /// CoM + foot + torso stack), and that leak alone kept float solves from converging. One
  /// refinement with the factorisation of the top level's projector (A + shift I, never the
  /// step's damping): dq -= Jt_0^T (Jt_0 Jt_0^T + shift I)^-1 J_0 (dq - dq_top), with dq_top the
  /// top level's own step, which removes the leak's part in the top level's row space (a
  /// projection: never larger than the leak). With the damped factor the leak's part along a
  /// near-singular direction stayed, and a posture dragged the top task along it a little more
  /// each step (the knee and ankle on their limits, sigma_min 1e-5). Only the leak: the top
  /// step's own damping residual e_0 - J_0 dq_top is left alone, or the top level would take a
  /// less damped step than the trust region chose for it (and than the same task alone takes).
  void correct_top_level(const Stack& stack, JointVector& dq, const JointVector& dq_top) noexcept;

  kinematics::FramePoses<Scalar, NumFrames> poses_{};
  std::array<Rows, MaxTasks> rows_{};
  std::array<int, MaxTasks> levels_{};
  int level_count_ = 0;
  bool has_posture_ = false;
  Scalar position_error_ = Scalar(0);
  Scalar orientation_error_ = Scalar(0);
  Scalar top_error_ = Scalar(0);              // weighted squared error of the top priority level
  Scalar top_position_error_ = Scalar(0);     // largest of the top level's tasks [m]
  Scalar top_orientation_error_ = Scalar(0);  // [rad]
  Scalar lower_error_ = Scalar(0);            // weighted squared error of the levels below the top
  Scalar mu_ = Scalar(1);                     // trust-region factor on lambda^2
  Scalar predicted_decrease_ = Scalar(0);     // of top_error_ by the last step, linearised
  detail::RowsMatrix<Scalar, MaxRows, NumJoints> Jt_;
  Eigen::Matrix<Scalar, MaxRows, 1> et_;
  Eigen::Matrix<Scalar, MaxRows, 1> y_;
  Eigen::Matrix<Scalar, MaxRows, MaxRows> A_;
  detail::RowsMatrix<Scalar, MaxRows, NumJoints> Z_;
  Eigen::Matrix<Scalar, NumJoints, NumJoints> P_;
  detail::SymmetricFactor<Scalar, MaxRows> projector_factor_;  // the top level's A + shift I, when damped
  const detail::SymmetricFactor<Scalar, MaxRows>* top_projector_ = nullptr;  // its projector's factor
  const detail::SymmetricFactor<Scalar, MaxRows>* level_factor_ = nullptr;   // the last solve_level()'s
  Scalar damping_squared_ = Scalar(0);  // lambda^2 of the last solve_level()
  Scalar lower_scale_ = Scalar(1);      // share of the lower levels' part taken (cut after rejected steps)
  Scalar lower_step_ = Scalar(0);  // max |dq| the lower levels (and the avoidance) added to the last step
  // One factorisation per level: level 0's serves correct_top_level(), and each keeps its own
  // inverse-iteration vector for the next iteration's warm start (dls.hpp).
  std::array<detail::SymmetricFactor<Scalar, MaxRows>, MaxTasks> factors_;
  detail::RowsMatrix<Scalar, MaxRows, NumJoints> Jt_top_;  // the top level's Jt, for correct_top_level()
  int top_rows_ = 0;
  Stack reweighted_stack_{};  // solve()'s re-weighted copy (SolveOptions::reweight_rotation)
  Eigen::Matrix<Scalar, MaxRows, 1> top_predicted_;  // e - J dq of the top level for the last step
};

template <typename Scalar, int NumJoints, int NumFrames, int MaxTasks, int MaxRows, TaskKinds Kinds>
IkResult<Scalar> IkSolver<Scalar, NumJoints, NumFrames, MaxTasks, MaxRows, Kinds>::solve(
    const Tree& tree, const Stack& stack, JointVector& q, const SolveOptions<Scalar>& options) noexcept {
  IkResult<Scalar> result{Status::ok, 0, Scalar(0), Scalar(0)};
  const Status valid = validate(tree, stack, options);
  if (valid != Status::ok) {
    result.status = valid;
    return result;
  }
  if (!capstep::detail::all_finite(q)) {
    q = clamp_to_limits(tree, stack.posture_reference);
    result.status = Status::invalid_input;
    return result;
  }
  q = clamp_to_limits(tree, q);
  for (auto& f : factors_) f.min_vector_size = 0;  // a new problem: cold sigma_min estimates
  bool stalled = false;
  bool escaped = false;
  mu_ = Scalar(1);
  lower_scale_ = Scalar(1);
  Scalar previous_error = std::numeric_limits<Scalar>::max();
  JointVector q_previous = q;
  Scalar best_error = std::numeric_limits<Scalar>::max();
  int no_progress = 0;  // consecutive accepted steps that did not lower the best top error
  Scalar best_lower = std::numeric_limits<Scalar>::max();  // of lower_error_, the top within tolerance
  int exchanges = 0;  // accepted rises of the top error since best_lower, the top within tolerance
  bool kept_rise = false;
  Scalar net_step = std::numeric_limits<Scalar>::max();  // max |dq| the last accepted step moved q
  const Stack* active = &stack;  // the stack being solved: `stack`, or its re-weighted copy
  int iteration_limit = options.max_iterations;
  JointVector q_stalled = q;
  IkResult<Scalar> stalled_result = result;
  const auto restart = [&] {  // after a deliberate jump: progress is measured afresh
    stalled = false;
    previous_error = best_error = best_lower = std::numeric_limits<Scalar>::max();
    no_progress = exchanges = 0;
    mu_ = Scalar(1);
    lower_scale_ = Scalar(1);
  };
  for (int it = 0;; ++it) {
    // Errors only: the Jacobians are needed only when a step follows (not at the last q).
    kinematics::detail::forward_kinematics_unchecked(tree, q, poses_);
    evaluate(tree, *active, q, false);
    const auto rose = [&] {
      return top_error_ > previous_error * (Scalar(1) + Scalar(16) * capstep::detail::epsilon<Scalar>());
    };
    // With lower levels, a rise that leaves the top level within its tolerances is their
    // second-order cost in a redundant chain, which the next step's top level takes back.
    const auto top_within = [&] {
      return top_position_error_ <= options.position_tolerance &&
             top_orientation_error_ <= options.orientation_tolerance;
    };
    // A rise the step's second-order term explains: follow the valley before retreating.
    if (it > 0 && rose() && !(level_count_ > 1 && top_within()))
      (void)accelerate(tree, *active, q, previous_error);
    if (rose() && !(level_count_ > 1 && top_within()) &&
        (mu_ < Scalar(16) || (lower_scale_ > Scalar(0) && level_count_ > 1)) && it < iteration_limit) {
      // The last step made the top task worse: undo it, retake it more damped, and with the
      // lower levels' part cut to a quarter (after three cuts in a row: off for this solve).
      // Their part lies in the top level's null space to first order only: where the top task
      // is singular (the stretched knee) a first-order null direction can still cost it at
      // second order, and that must not be traded against a lower priority.
      mu_ = mu_ < Scalar(4) ? Scalar(4) * mu_ : Scalar(16);
      lower_scale_ = lower_scale_ > Scalar(0.1) ? Scalar(0.25) * lower_scale_ : Scalar(0);
      net_step = std::numeric_limits<Scalar>::max();
      q = q_previous;
      kinematics::detail::forward_kinematics_unchecked(tree, q, poses_);
      evaluate(tree, *active, q, false);
      kept_rise = false;
    } else {
      kept_rise = it > 0 && rose();
      net_step = (q - q_previous).cwiseAbs().maxCoeff();
      lower_scale_ = lower_scale_ < Scalar(0.25) ? Scalar(4) * lower_scale_ : Scalar(1);
      if (top_error_ < (Scalar(1) - options.progress_tolerance) * previous_error) {
        // Gain ratio of the accepted step (predicted_decrease_ > 0 whenever the error fell).
        const Scalar gain = (previous_error - top_error_) / predicted_decrease_;
        if (!(gain < Scalar(0.75))) {
          mu_ = mu_ > Scalar(4e-4) ? Scalar(0.25) * mu_ : Scalar(1e-4);
        } else if (gain < Scalar(0.25)) {
          mu_ = mu_ < Scalar(8) ? Scalar(2) * mu_ : Scalar(16);
        }
      }
      // Progress is a new best error: at a rounding floor (float, near a singular limit) the
      // error jitters up and down, and comparing with the previous step alone never stalls.
      if (top_error_ < (Scalar(1) - options.progress_tolerance) * best_error) {
        best_error = top_error_;
        no_progress = 0;
      } else if (it > 0 && ++no_progress >= 3) {
        stalled = true;  // the top task is at its (least-squares) optimum, up to rounding
      }
    }
    if constexpr (has_lower_levels) {
      // An exchange: a kept rise of the top error (the lower levels' step, within the top's
      // tolerances) that buys the lower levels no new best error. A strict priority lets them
      // raise the top error only for their own progress. At a target that needs the knee
      // stretched on its limit, sigma_min^2 of the top level comes within a decade of the
      // projector's shift (dls.hpp): the posture leaks the fraction shift / (sigma^2 + shift)
      // of its pull into the top's weakest direction and bends the knee ~1e-5 rad, and the top's
      // second-order error straightens it one step later. The leak grows as the knee straightens
      // (~sigma^-4), so the exchange has no stable fixed point: a 2-cycle whose steps never fall
      // below lower_step_tolerance, neither error improving. Counted only while the top level
      // is within its tolerances (before, its own steps move q and may raise the lower error).
      if (level_count_ > 1 && top_within()) {
        if (lower_error_ < (Scalar(1) - options.progress_tolerance) * best_lower) {
          best_lower = lower_error_;
          exchanges = 0;
        } else if (kept_rise) {
          ++exchanges;
        }
      } else {
        best_lower = std::numeric_limits<Scalar>::max();
        exchanges = 0;
      }
    }
    previous_error = top_error_;
    q_previous = q;
    result.iterations = it;
    result.position_error = position_error_;
    result.orientation_error = orientation_error_;
    const bool geometric_ok =
        position_error_ <= options.position_tolerance && orientation_error_ <= options.orientation_tolerance;
    // (Not while the lower levels are cut off: their step says nothing then.) Cut off, they take
    // no part in this solve's remaining steps, which are the top level's alone: the solve ends
    // where that task alone would, at its tolerances (at a stretched knee on its limit the top
    // error keeps shrinking by a fixed fraction a step and would never count as stalled).
    // Settled too when the whole step moved q less than the tolerance: the top level takes back
    // what they move (there the posture's first-order step bends the knee, and the top level's
    // second-order pull straightens it again, step after step).
    const bool lower_settled =
        it > 0 && lower_scale_ > Scalar(0) &&
        (lower_step_ < options.lower_step_tolerance || net_step < options.lower_step_tolerance);
    const bool lower_off = level_count_ > 1 && lower_scale_ == Scalar(0);
    const bool lower_stalled = exchanges >= 2;  // the top level takes back what they move
    if (geometric_ok && (!has_posture_ || lower_settled || lower_off || lower_stalled || stalled))
      return result;
    if (stalled && !geometric_ok && !escaped && options.limit_escape > Scalar(0)) {
      escaped = true;
      if (escape_limits(tree, *active, q, options)) {
        restart();
        continue;  // re-evaluate at the moved q (counts as an iteration)
      }
    }
    const bool reweighted = active != &stack;
    if (stalled && !geometric_ok && !reweighted && options.reweight_rotation &&
        reweight_top_rotation(*active, options)) {
      // Resumed from here in the tolerances' units (SolveOptions::reweight_rotation).
      q_stalled = q;
      stalled_result = result;
      active = &reweighted_stack_;
      iteration_limit = it + options.max_iterations;
      restart();
      continue;
    }
    if (stalled || (reweighted && it >= iteration_limit && !geometric_ok)) {
      if (reweighted && !geometric_ok) {  // not within the tolerances either way: the first stall
        q = q_stalled;
        stalled_result.iterations = it;
        stalled_result.status = Status::unreachable;
        return stalled_result;
      }
      result.status = geometric_ok ? Status::ok : Status::unreachable;
      return result;
    }
    if (it >= iteration_limit) {
      result.status = Status::not_converged;
      return result;
    }
    JointVector dq;
    for (int i = 0; i < active->count; ++i)
      (void)detail::task_jacobian<Kinds>(tree, poses_, active->tasks[i], rows_[i]);
    compute_step(tree, *active, q, options, dq);
    stalled = dq.cwiseAbs().maxCoeff() < options.step_tolerance;
    const JointVector q_next = clamp_to_limits(tree, JointVector(q + dq));
    predicted_decrease_ = top_predicted_decrease(*active, JointVector(q_next - q));
    q = q_next;
  }
}

template <typename Scalar, int NumJoints, int NumFrames, int MaxTasks, int MaxRows, TaskKinds Kinds>
IkStep<Scalar, NumJoints> IkSolver<Scalar, NumJoints, NumFrames, MaxTasks, MaxRows, Kinds>::step(
    const Tree& tree, const Stack& stack, const JointVector& q,
    const SolveOptions<Scalar>& options) noexcept {
  IkStep<Scalar, NumJoints> out{JointVector::Zero(), validate(tree, stack, options)};
  if (out.status != Status::ok) return out;
  if (!capstep::detail::all_finite(q)) {
    out.status = Status::invalid_input;
    return out;
  }
  kinematics::detail::forward_kinematics_unchecked(tree, q, poses_);
  evaluate(tree, stack, q, true);
  lower_scale_ = Scalar(1);
  compute_step(tree, stack, q, options, out.dq);
  return out;
}

template <typename Scalar, int NumJoints, int NumFrames, int MaxTasks, int MaxRows, TaskKinds Kinds>
Status IkSolver<Scalar, NumJoints, NumFrames, MaxTasks, MaxRows, Kinds>::validate(
    const Tree& tree, const Stack& stack, const SolveOptions<Scalar>& o) const noexcept {
  if (!tree.complete() || stack.count < 0 || stack.count > MaxTasks || o.max_iterations < 0 ||
      !(o.position_tolerance > Scalar(0)) || !(o.orientation_tolerance > Scalar(0)) ||
      !(o.step_tolerance >= Scalar(0)) || !(o.lower_step_tolerance >= Scalar(0)) ||
      !(o.progress_tolerance >= Scalar(0)) || !(o.max_step > Scalar(0)) || !(o.limit_margin >= Scalar(0)) ||
      !(o.limit_gain >= Scalar(0)) || !(o.limit_escape >= Scalar(0)) ||
      !(o.damping.singular_threshold > Scalar(0)) || !(o.damping.max_damping >= Scalar(0)) ||
      !(o.damping.residual_gain >= Scalar(0)) || !std::isfinite(o.max_step)) {
    return Status::invalid_parameter;
  }
  if (!capstep::detail::all_finite(stack.posture_reference)) return Status::invalid_input;
  for (int i = 0; i < stack.count; ++i) {
    const Task<Scalar>& t = stack.tasks[i];
    if (!t.target.all_finite() || !capstep::detail::all_finite(t.point_in_frame))
      return Status::invalid_input;
    if (!detail::task_valid(t, NumFrames) || !has_task_kind(Kinds, t.kind)) return Status::invalid_parameter;
    int rows = 0;  // rows of this task's level
    for (int k = 0; k < stack.count; ++k) {
      if (stack.tasks[k].priority == t.priority) rows += task_rows<NumJoints>(stack.tasks[k].kind);
    }
    if (rows > MaxRows) return Status::invalid_parameter;
  }
  return Status::ok;
}

}  // namespace ik
}  // namespace capstep

// The out-of-line definitions of the step (after the class, as Eigen does).
#include "capstep/ik/solver_step.hpp"
