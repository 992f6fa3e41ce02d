// Prioritised damped-least-squares IK (thesis 2.2.2, 2.3): a task stack of compile-time bound,
// batch tasks per priority, a strict hierarchy in the recursive null-space form, joint limits
// kept by clamping plus a limit-avoidance term, warm start, stop criteria and a status.
//
// One iteration at q, with levels i = 1..L in priority order (J_i, e_i: weighted task rows):
//   dq_0 = (clamped joints' steps), P_0 = S (identity with clamped joints' entries zeroed)
//   Jt_i = J_i P_{i-1},  et_i = e_i - J_i dq_{i-1}
//   dq_i = dq_{i-1} + Jt_i^# et_i,            Jt^# = Jt^T (Jt Jt^T + lambda^2 I)^-1 (dls.hpp)
//   P_i  = P_{i-1} - Jt_i^# Jt_i
//   dq   = dq_L + P_L g,   g = limit-avoidance gradient (pushes joints out of the margin band)
// This recursive form departs from the thesis' 2.3, which adds
// N_{i-1} J_i^# e_i: that projects each lower task's own solution but neither compensates it for
// the higher tasks' motion (e_i - J_i dq_{i-1}) nor inverts the projected Jacobian J_i N_{i-1},
// so the lower task is not solved optimally in the room the higher ones leave. The thesis form
// is kept as Hierarchy::thesis_projection. With lambda = 0 (away from singularities) P_i is the
// exact null-space projector, so J_k dq does not depend on the tasks below k.
// Trust region (Levenberg-Marquardt style): the rule's lambda^2 is multiplied by mu, set from the
// gain ratio rho = (actual decrease of the top priority's weighted |e|^2) / (decrease its
// linearisation predicted for the step taken, |e|^2 - |e - J dq|^2) (Marquardt's rule, as in
// Madsen, Nielsen & Tingleff 2004, 2.2): rho > 3/4 (the model is good) shrinks mu x1/4, down to
// 1e-4; rho < 1/4 grows it x2; a step that raised the error is undone and retaken with mu x4, up
// to 16. So the top task's error never increases (no oscillation), near a singular target the
// damping does not keep the iteration crawling once the steps prove good, and where the model is
// poor (the stretched knee's second-order shortening) mu settles instead of alternating between
// a rejected small and an accepted large damping, which wasted every other iteration.
// Joint limits: after each step, joints that would leave [lower, upper] are clamped at the limit
// and removed from S, and the step is recomputed for the others (at most NumJoints passes); so
// q never leaves the limits, and the other joints take over what the clamped ones cannot do.
#pragma once

#include <array>
#include <cmath>
#include <limits>

#include <Eigen/Core>

#include "capstep/ik/dls.hpp"
#include "capstep/ik/task.hpp"
#include "capstep/kinematics/forward.hpp"
#include "capstep/kinematics/tree.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace ik {

/// The tasks of one IK problem (at most MaxTasks) and the posture reference.
template <typename Scalar, int NumJoints, int MaxTasks>
struct TaskStack {
  static_assert(MaxTasks >= 1, "a stack holds at least one task");
  std::array<Task<Scalar>, MaxTasks> tasks{};
  int count = 0;
  Eigen::Matrix<Scalar, NumJoints, 1> posture_reference = Eigen::Matrix<Scalar, NumJoints, 1>::Zero();  ///< [rad]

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
  int max_iterations = 50;                   ///< iteration bound
  Scalar position_tolerance = Scalar(1e-6);  ///< [m] every position/com task error below this
  Scalar orientation_tolerance = Scalar(1e-5);  ///< [rad] every orientation/axis error below this
  Scalar step_tolerance = Scalar(1e-9);      ///< [rad] max |dq| below which the iteration stalled
  /// Relative decrease of the top task's squared error below which the iteration stalled (1e-9;
  /// 1e-6 in float, whose rounding noise in |e|^2 is ~1e-7 relative).
  Scalar progress_tolerance = sizeof(Scalar) < sizeof(double) ? Scalar(1e-6) : Scalar(1e-9);
  Scalar max_step = Scalar(0.5);             ///< [rad] max |dq| per iteration (scaled down above)
  /// [rad] band inside the limits where the avoidance term pushes joints out, through the null
  /// space of all tasks. Off (0) by default: a damped task leaves a partial null space (P has
  /// eigenvalues lambda^2 / (sigma^2 + lambda^2) near singularities), so a target that needs a
  /// joint at its limit - the stretched knee - would only be reached up to that leak. Use it for
  /// redundant chains; clamping alone already keeps every limit.
  Scalar limit_margin = Scalar(0);
  Scalar limit_gain = Scalar(0.5);           ///< fraction of the band intrusion undone per step
  /// [rad] once, when the iteration stalls away from the targets with joints resting on a limit,
  /// those joints are moved this far inside before giving up. A joint clamped at a singular
  /// limit (the stretched knee at 0) has no first-order effect (the leg length is stationary
  /// there), so Gauss-Newton alone could never bend it again for a target that needs it.
  Scalar limit_escape = Scalar(0.1);
  DampingParameters<Scalar> damping{};
  Hierarchy hierarchy = Hierarchy::recursive;
};

/// Result of IkSolver::solve().
template <typename Scalar>
struct IkResult {
  Status status;             ///< ok (converged), max_iterations, unreachable (stalled away from
                             ///< the targets: q is the prioritised least-squares pose),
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

namespace detail {
template <int NumJoints>
constexpr int default_max_rows() noexcept {
  return NumJoints > 12 ? NumJoints : 12;
}
}  // namespace detail

/// The solver and its workspace (no heap; not thread-safe: one per thread). MaxRows bounds the
/// rows of one priority level.
template <typename Scalar, int NumJoints, int NumFrames, int MaxTasks = 4,
          int MaxRows = detail::default_max_rows<NumJoints>()>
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

  Status validate(const Tree& tree, const Stack& stack, const SolveOptions<Scalar>& o) const noexcept;

  /// Moves joints resting on (within escape/100 of) a limit `escape` inside; false when none is.
  static bool escape_limits(const Tree& tree, JointVector& q, Scalar escape) noexcept {
    bool moved = false;
    const Scalar near = Scalar(0.01) * escape;
    for (int j = 0; j < NumJoints; ++j) {
      const Scalar lo = tree.lower_limits()[j], hi = tree.upper_limits()[j];
      if (!(hi - lo > Scalar(2) * escape)) continue;
      if (q[j] <= lo + near) {
        q[j] = lo + escape;
        moved = true;
      } else if (q[j] >= hi - near) {
        q[j] = hi - escape;
        moved = true;
      }
    }
    return moved;
  }

  static JointVector clamp_to_limits(const Tree& tree, const JointVector& q) noexcept {
    return q.cwiseMax(tree.lower_limits()).cwiseMin(tree.upper_limits());
  }

  /// Task rows at the current poses, the error norms and the priority levels.
  void evaluate(const Tree& tree, const Stack& stack, const JointVector& q, bool with_jacobian) noexcept;

  void compute_step(const Tree& tree, const Stack& stack, const JointVector& q,
                    const SolveOptions<Scalar>& o, JointVector& dq) noexcept;

  /// |e|^2 - |e - J dq|^2 over the top level's rows: the decrease of its weighted squared error
  /// that the linearisation at the current q predicts for the step dq.
  Scalar top_predicted_decrease(const Stack& stack, const JointVector& dq) const noexcept;

  /// Removes what the lower levels' steps leaked into the top level's linearised error: P is
  /// exact only up to rounding (~eps cond(J J^T) of the top level, 1e-3 in float for a biped's
  /// CoM + foot + torso stack), and that leak alone kept float solves from converging. One
  /// refinement with the top level's own factorisation: dq += Jt_0^# (e_0 - J_0 dq).
  void correct_top_level(const Stack& stack, JointVector& dq) noexcept;

  kinematics::FramePoses<Scalar, NumFrames> poses_{};
  std::array<Rows, MaxTasks> rows_{};
  std::array<int, MaxTasks> levels_{};
  int level_count_ = 0;
  bool has_posture_ = false;
  Scalar position_error_ = Scalar(0);
  Scalar orientation_error_ = Scalar(0);
  Scalar top_error_ = Scalar(0);  // weighted squared error of the top priority level
  Scalar mu_ = Scalar(1);         // trust-region factor on lambda^2
  Scalar predicted_decrease_ = Scalar(0);  // of top_error_ by the last step, linearised
  detail::RowsMatrix<Scalar, MaxRows, NumJoints> Jt_;
  Eigen::Matrix<Scalar, MaxRows, 1> et_;
  Eigen::Matrix<Scalar, MaxRows, 1> y_;
  Eigen::Matrix<Scalar, MaxRows, MaxRows> A_;
  detail::RowsMatrix<Scalar, MaxRows, NumJoints> Z_;
  Eigen::Matrix<Scalar, NumJoints, NumJoints> P_;
  // One factorisation per level: level 0's serves correct_top_level(), and each keeps its own
  // inverse-iteration vector for the next iteration's warm start (dls.hpp).
  std::array<detail::SymmetricFactor<Scalar, MaxRows>, MaxTasks> factors_;
  detail::RowsMatrix<Scalar, MaxRows, NumJoints> Jt_top_;  // the top level's Jt, for correct_top_level()
  int top_rows_ = 0;
};

template <typename Scalar, int NumJoints, int NumFrames, int MaxTasks, int MaxRows>
IkResult<Scalar> IkSolver<Scalar, NumJoints, NumFrames, MaxTasks, MaxRows>::solve(const Tree& tree, const Stack& stack, JointVector& q,
                                     const SolveOptions<Scalar>& options) noexcept {
  IkResult<Scalar> result{Status::ok, 0, Scalar(0), Scalar(0)};
  const Status valid = validate(tree, stack, options);
  if (valid != Status::ok) {
    result.status = valid;
    return result;
  }
  if (!q.allFinite()) {
    q = clamp_to_limits(tree, stack.posture_reference);
    result.status = Status::invalid_input;
    return result;
  }
  q = clamp_to_limits(tree, q);
  for (auto& f : factors_) f.min_vector_size = 0;  // a new problem: cold sigma_min estimates
  bool stalled = false;
  bool escaped = false;
  mu_ = Scalar(1);
  Scalar previous_error = std::numeric_limits<Scalar>::max();
  JointVector q_previous = q;
  Scalar best_error = std::numeric_limits<Scalar>::max();
  int no_progress = 0;  // consecutive accepted steps that did not lower the best top error
  for (int it = 0;; ++it) {
    // Errors only: the Jacobians are needed only when a step follows (not at the last q).
    kinematics::detail::forward_kinematics_unchecked(tree, q, poses_);
    evaluate(tree, stack, q, false);
    if (top_error_ > previous_error * (Scalar(1) + Scalar(16) * capstep::detail::epsilon<Scalar>()) &&
        mu_ < Scalar(16) && it < options.max_iterations) {
      // The last step made the top task worse: undo it, retake it more damped.
      mu_ = mu_ < Scalar(4) ? Scalar(4) * mu_ : Scalar(16);
      q = q_previous;
      kinematics::detail::forward_kinematics_unchecked(tree, q, poses_);
      evaluate(tree, stack, q, false);
    } else {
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
    previous_error = top_error_;
    q_previous = q;
    result.iterations = it;
    result.position_error = position_error_;
    result.orientation_error = orientation_error_;
    const bool geometric_ok = position_error_ <= options.position_tolerance &&
                              orientation_error_ <= options.orientation_tolerance;
    if (geometric_ok && (!has_posture_ || stalled)) return result;
    if (stalled && !geometric_ok && !escaped && options.limit_escape > Scalar(0)) {
      escaped = true;
      if (escape_limits(tree, q, options.limit_escape)) {
        stalled = false;
        previous_error = best_error = std::numeric_limits<Scalar>::max();  // a deliberate jump
        mu_ = Scalar(1);
        continue;  // re-evaluate at the moved q (counts as an iteration)
      }
    }
    if (stalled) {
      result.status = geometric_ok ? Status::ok : Status::unreachable;
      return result;
    }
    if (it >= options.max_iterations) {
      result.status = Status::max_iterations;
      return result;
    }
    JointVector dq;
    for (int i = 0; i < stack.count; ++i) (void)detail::task_jacobian(tree, poses_, stack.tasks[i], rows_[i]);
    compute_step(tree, stack, q, options, dq);
    stalled = dq.cwiseAbs().maxCoeff() < options.step_tolerance;
    const JointVector q_next = clamp_to_limits(tree, JointVector(q + dq));
    predicted_decrease_ = top_predicted_decrease(stack, JointVector(q_next - q));
    q = q_next;
  }
}

template <typename Scalar, int NumJoints, int NumFrames, int MaxTasks, int MaxRows>
IkStep<Scalar, NumJoints> IkSolver<Scalar, NumJoints, NumFrames, MaxTasks, MaxRows>::step(const Tree& tree, const Stack& stack, const JointVector& q,
                                             const SolveOptions<Scalar>& options) noexcept {
  IkStep<Scalar, NumJoints> out{JointVector::Zero(), validate(tree, stack, options)};
  if (out.status != Status::ok) return out;
  if (!q.allFinite()) {
    out.status = Status::invalid_input;
    return out;
  }
  kinematics::detail::forward_kinematics_unchecked(tree, q, poses_);
  evaluate(tree, stack, q, true);
  compute_step(tree, stack, q, options, out.dq);
  return out;
}

template <typename Scalar, int NumJoints, int NumFrames, int MaxTasks, int MaxRows>
Status IkSolver<Scalar, NumJoints, NumFrames, MaxTasks, MaxRows>::validate(const Tree& tree, const Stack& stack, const SolveOptions<Scalar>& o) const noexcept {
  if (!tree.complete() || stack.count < 0 || stack.count > MaxTasks || o.max_iterations < 0 ||
      !(o.position_tolerance > Scalar(0)) || !(o.orientation_tolerance > Scalar(0)) ||
      !(o.step_tolerance >= Scalar(0)) || !(o.progress_tolerance >= Scalar(0)) || !(o.max_step > Scalar(0)) || !(o.limit_margin >= Scalar(0)) ||
      !(o.limit_gain >= Scalar(0)) || !(o.limit_escape >= Scalar(0)) || !(o.damping.singular_threshold > Scalar(0)) ||
      !(o.damping.max_damping >= Scalar(0)) || !(o.damping.residual_gain >= Scalar(0)) ||
      !std::isfinite(o.max_step)) {
    return Status::invalid_parameter;
  }
  if (!stack.posture_reference.allFinite()) return Status::invalid_input;
  for (int i = 0; i < stack.count; ++i) {
    const Task<Scalar>& t = stack.tasks[i];
    if (!t.target.all_finite() || !t.point_in_frame.allFinite()) return Status::invalid_input;
    if (!detail::task_valid(t, NumFrames)) return Status::invalid_parameter;
    int rows = 0;  // rows of this task's level
    for (int k = 0; k < stack.count; ++k) {
      if (stack.tasks[k].priority == t.priority) rows += task_rows<NumJoints>(stack.tasks[k].kind);
    }
    if (rows > MaxRows) return Status::invalid_parameter;
  }
  return Status::ok;
}

template <typename Scalar, int NumJoints, int NumFrames, int MaxTasks, int MaxRows>
void IkSolver<Scalar, NumJoints, NumFrames, MaxTasks, MaxRows>::evaluate(const Tree& tree, const Stack& stack, const JointVector& q, bool with_jacobian) noexcept {
  position_error_ = orientation_error_ = top_error_ = Scalar(0);
  has_posture_ = false;
  int top = stack.count > 0 ? stack.tasks[0].priority : 0;
  for (int i = 1; i < stack.count; ++i) top = stack.tasks[i].priority < top ? stack.tasks[i].priority : top;
  for (int i = 0; i < stack.count; ++i) {
    (void)detail::evaluate_task(tree, poses_, stack.tasks[i], q, stack.posture_reference, with_jacobian,
                                rows_[i]);
    if (stack.tasks[i].priority == top) top_error_ += rows_[i].e.head(rows_[i].rows).squaredNorm();
    if (rows_[i].position_error > position_error_) position_error_ = rows_[i].position_error;
    if (rows_[i].orientation_error > orientation_error_) orientation_error_ = rows_[i].orientation_error;
    if (stack.tasks[i].kind == TaskKind::posture) has_posture_ = true;
  }
  // Distinct priorities, ascending (a selection sort over at most MaxTasks entries).
  level_count_ = 0;
  int last = -1;
  for (;;) {
    int next = -1;
    for (int i = 0; i < stack.count; ++i) {
      const int p = stack.tasks[i].priority;
      if (p > last && (next < 0 || p < next)) next = p;
    }
    if (next < 0) break;
    levels_[level_count_++] = next;
    last = next;
  }
}

template <typename Scalar, int NumJoints, int NumFrames, int MaxTasks, int MaxRows>
void IkSolver<Scalar, NumJoints, NumFrames, MaxTasks, MaxRows>::compute_step(const Tree& tree, const Stack& stack, const JointVector& q,
                  const SolveOptions<Scalar>& o, JointVector& dq) noexcept {
  const JointVector& lo = tree.lower_limits();
  const JointVector& hi = tree.upper_limits();
  const bool thesis = o.hierarchy == Hierarchy::thesis_projection;
  // Limit avoidance: how far each joint has entered the margin band (zero outside it).
  JointVector g = JointVector::Zero();
  bool avoid = false;
  for (int j = 0; j < NumJoints && o.limit_margin > Scalar(0); ++j) {
    if (!(hi[j] - lo[j] > Scalar(2) * o.limit_margin)) continue;
    if (q[j] < lo[j] + o.limit_margin) g[j] = o.limit_gain * (lo[j] + o.limit_margin - q[j]);
    if (q[j] > hi[j] - o.limit_margin) g[j] = o.limit_gain * (hi[j] - o.limit_margin - q[j]);
    avoid = avoid || g[j] != Scalar(0);
  }
  JointVector free = JointVector::Ones();
  JointVector dq_fixed = JointVector::Zero();
  // The projector is needed by lower levels and by the avoidance term only (one level: P_0 = S
  // acts on steps that are already zero in the clamped joints).
  const bool projector = level_count_ > 1 || avoid;
  for (int pass = 0; pass <= NumJoints; ++pass) {
    dq = dq_fixed;
    if (projector) {
      P_.setZero();
      P_.diagonal() = free;
    }
    for (int l = 0; l < level_count_; ++l) {
      int m = 0;
      for (int i = 0; i < stack.count; ++i) {
        if (stack.tasks[i].priority != levels_[l]) continue;
        const Rows& r = rows_[i];
        for (int k = 0; k < r.rows; ++k, ++m) {
          if (l == 0 || thesis) {
            Jt_.row(m) = r.J.row(k).cwiseProduct(free.transpose());
            et_[m] = r.e[k] - r.J.row(k).dot(thesis ? dq_fixed : dq);
          } else {
            Jt_.row(m) = r.J.row(k) * P_;
            et_[m] = r.e[k] - r.J.row(k).dot(dq);
          }
        }
      }
      if (m == MaxRows) {  // a full level (one pose task): fixed-size, vectorised products
        A_.noalias() = Jt_ * Jt_.transpose();
      } else {
        for (int a = 0; a < m; ++a) {
          for (int b = 0; b <= a; ++b) A_(a, b) = Jt_.row(a).dot(Jt_.row(b));
        }
      }
      const Scalar residual = et_.head(m).norm();
      // The trust-region factor is measured on the top level and scales its damping only: lower
      // levels keep the rule's damping, which also bounds their steps along directions where
      // Jt is only the rounding noise of the projector (float: ~eps cond(A) of the level above).
      detail::SymmetricFactor<Scalar, MaxRows>& factor_ = factors_[l];
      (void)detail::damped_factor<Scalar, MaxRows>(A_, m, residual, o.damping, factor_,
                                                   l == 0 ? mu_ : Scalar(1));
      y_.head(m) = et_.head(m);
      factor_.solve_in_place(y_);
      JointVector level_step = JointVector::Zero();
      if (m == MaxRows) {
        level_step.noalias() = Jt_.transpose() * y_;
      } else {
        for (int a = 0; a < m; ++a) level_step += y_[a] * Jt_.row(a).transpose();
      }
      dq += thesis && l > 0 ? JointVector(P_ * level_step) : level_step;  // P_0 level_step = level_step
      if (l == 0 && level_count_ > 1 && !thesis) {
        top_rows_ = m;
        Jt_top_.topRows(m) = Jt_.topRows(m);
      }
      if (l + 1 < level_count_ || avoid) {
        // Z = (Jt Jt^T + lambda^2)^-1 Jt, then P -= Jt^T Z (thesis: P -= P Jt^T Z).
        for (int j = 0; j < NumJoints; ++j) {
          for (int a = 0; a < m; ++a) y_[a] = Jt_(a, j);
          factor_.solve_in_place(y_);
          for (int a = 0; a < m; ++a) Z_(a, j) = y_[a];
        }
        Eigen::Matrix<Scalar, NumJoints, NumJoints> JtZ = Eigen::Matrix<Scalar, NumJoints, NumJoints>::Zero();
        for (int a = 0; a < m; ++a) JtZ += Jt_.row(a).transpose() * Z_.row(a);
        if (thesis) {
          P_ -= P_ * JtZ;
        } else {
          P_ -= JtZ;
        }
      }
    }
    if (avoid) dq += P_ * g.cwiseProduct(free);
    if (level_count_ > 1 && !thesis) correct_top_level(stack, dq);
    const Scalar largest = dq.cwiseAbs().maxCoeff();
    if (largest > o.max_step) dq *= o.max_step / largest;
    bool clamped = false;
    for (int j = 0; j < NumJoints; ++j) {
      if (free[j] == Scalar(0)) continue;
      const Scalar next = q[j] + dq[j];
      if (next < lo[j] || next > hi[j]) {
        free[j] = Scalar(0);
        dq_fixed[j] = (next < lo[j] ? lo[j] : hi[j]) - q[j];
        clamped = true;
      }
    }
    if (!clamped) break;
  }
  if (!dq.allFinite()) dq.setZero();
}

template <typename Scalar, int NumJoints, int NumFrames, int MaxTasks, int MaxRows>
Scalar IkSolver<Scalar, NumJoints, NumFrames, MaxTasks, MaxRows>::top_predicted_decrease(const Stack& stack, const JointVector& dq) const noexcept {
  Scalar decrease = Scalar(0);
  for (int i = 0; i < stack.count; ++i) {
    if (stack.tasks[i].priority != levels_[0]) continue;
    const Rows& r = rows_[i];
    for (int k = 0; k < r.rows; ++k) {
      const Scalar Jdq = r.J.row(k).dot(dq);
      decrease += Jdq * (Scalar(2) * r.e[k] - Jdq);
    }
  }
  return decrease;
}

template <typename Scalar, int NumJoints, int NumFrames, int MaxTasks, int MaxRows>
void IkSolver<Scalar, NumJoints, NumFrames, MaxTasks, MaxRows>::correct_top_level(const Stack& stack, JointVector& dq) noexcept {
  int m = 0;
  for (int i = 0; i < stack.count; ++i) {
    if (stack.tasks[i].priority != levels_[0]) continue;
    const Rows& r = rows_[i];
    for (int k = 0; k < r.rows; ++k, ++m) y_[m] = r.e[k] - r.J.row(k).dot(dq);
  }
  factors_[0].solve_in_place(y_);
  for (int a = 0; a < top_rows_; ++a) dq += y_[a] * Jt_top_.row(a).transpose();
}

}  // namespace ik
}  // namespace capstep
