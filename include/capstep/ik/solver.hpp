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
// This recursive form departs from the thesis' 2.3, which adds
// N_{i-1} J_i^# e_i: that projects each lower task's own solution but neither compensates it for
// the higher tasks' motion (e_i - J_i dq_{i-1}) nor inverts the projected Jacobian J_i N_{i-1},
// so the lower task is not solved optimally in the room the higher ones leave. The thesis form
// is kept as Hierarchy::thesis_projection.
// The projectors P_i take the factorisation's tiny shift only (dls.hpp), never the step's
// damping lambda: a damped projector keeps the fraction lambda^2 / (sigma^2 + lambda^2) of each
// direction of singular value sigma < epsilon, and the next level, which inverts J P, scales
// that leak back up to full size - near a singularity of a higher task (a knee close to
// stretched) the lower one moved that task's joints as if nothing were above it. With the
// shifted projector J_k dq does not depend on the tasks below k up to shift / sigma^2 (what is
// left, and the projector's rounding, is taken back by one correction step of the top level).
// Trust region (Levenberg-Marquardt style): the rule's lambda^2 is multiplied by mu, set from the
// gain ratio rho = (actual decrease of the top priority's weighted |e|^2) / (decrease its
// linearisation predicted for the step taken, |e|^2 - |e - J dq|^2) (Marquardt's rule, as in
// Madsen, Nielsen & Tingleff 2004, 2.2): rho > 3/4 (the model is good) shrinks mu x1/4, down to
// 1e-4; rho < 1/4 grows it x2; a step that raised the error is undone and retaken with mu x4, up
// to 16, and the lower levels' part cut to a quarter (off after three cuts in a row); with
// lower levels a rise that leaves the top level within its tolerances is kept (their
// second-order cost in a redundant chain, which the next top step takes back). So the top
// task's error never increases beyond its tolerances (no oscillation), near a singular target
// the damping does not keep the iteration crawling once the steps prove good, and where the
// model is poor (the stretched knee's second-order shortening) mu settles instead of
// alternating between a rejected small and an accepted large damping, which wasted every other
// iteration. The lower levels'
// cut matters at a singular top task only: a first-order null direction there (bending the
// stretched knee with the hip and ankle) can still cost the top task at second order.
// Before a rise is undone, the step gets its geodesic acceleration (Transtrum & Sethna 2012):
// near a singular target (the knee bent, sigma_min down to 1e-5) the solution lies at the end
// of a curved valley, which a damped step leaves at second order; the trust region alone then
// alternated a rejected step with an accepted 4% decrease and ran out of iterations. Where no
// step raises the error, nothing changes.
// Joint limits: the top level decides which joints are clamped, from its own step: the joint it
// would take furthest out of [lower, upper] is clamped at the limit and removed from S, and the
// level is recomputed for the others, one joint per pass (at most NumJoints clamps). A lower
// level never clamps a joint for the ones above: a joint it would push out of its limits leaves
// its room instead (P loses that joint's direction, P - P e_j e_j^T P / P_jj) and it is
// re-solved. So q never leaves the limits,
// the other joints take over what the clamped ones cannot do, and a joint resting on a limit
// that a lower task pushes against is still free for the top task to move off it.
// Stop: `ok` once every geometric task is within its tolerance and, with a posture task, the
// lower levels' part of the last step (or the whole step) was below lower_step_tolerance (they
// are at their optimum in the room left), they were cut off, or the top task has stalled.
#pragma once

#include <algorithm>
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
  /// there), so Gauss-Newton alone could never bend it again for a target that needs it.
  Scalar limit_escape = Scalar(0.1);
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

  /// Moves joints resting on (within a hundredth of the move of) a limit `escape` inside, or to
  /// the middle of a range narrower than 2 escape (a knee limited to [0, 0.02] needs its bend as
  /// much as a wide one); false when none is.
  static bool escape_limits(const Tree& tree, JointVector& q, Scalar escape) noexcept {
    bool moved = false;
    for (int j = 0; j < NumJoints; ++j) {
      const Scalar lo = tree.lower_limits()[j], hi = tree.upper_limits()[j];
      if (!(hi > lo)) continue;
      const Scalar move = std::min(escape, Scalar(0.5) * (hi - lo));
      const Scalar near = Scalar(0.01) * move;
      if (q[j] <= lo + near) {
        q[j] = lo + move;
        moved = true;
      } else if (q[j] >= hi - near) {
        q[j] = hi - move;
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

  void compute_step(const Tree& tree, const Stack& stack, const JointVector& q, const SolveOptions<Scalar>& o,
                    JointVector& dq) noexcept;

  /// Loads level l's rows into Jt_ and et_; returns their count. Without `P` (the top level, and
  /// every level of the thesis' form): Jt = J S and et = e - J dq_fixed; with it: Jt = J P and
  /// et = e - J dq (the recursive form).
  int load_level(const Stack& stack, int l, const JointVector& free, const JointVector& dq_fixed,
                 const Eigen::Matrix<Scalar, NumJoints, NumJoints>* P = nullptr,
                 const JointVector* dq = nullptr) noexcept {
    int m = 0;
    for (int i = 0; i < stack.count; ++i) {
      if (stack.tasks[i].priority != levels_[l]) continue;
      const Rows& r = rows_[i];
      for (int k = 0; k < r.rows; ++k, ++m) {
        if constexpr (has_lower_levels) {
          if (P != nullptr) {
            Jt_.row(m) = r.J.row(k) * (*P);
            et_[m] = r.e[k] - r.J.row(k).dot(*dq);
            continue;
          }
        }
        Jt_.row(m) = r.J.row(k).cwiseProduct(free.transpose());
        et_[m] = r.e[k] - r.J.row(k).dot(dq_fixed);
      }
    }
    if (m == MaxRows) {  // a full level (one pose task): fixed-size, vectorised products
      A_.noalias() = Jt_ * Jt_.transpose();
    } else {
      for (int a = 0; a < m; ++a) {
        for (int b = 0; b <= a; ++b) A_(a, b) = Jt_.row(a).dot(Jt_.row(b));
      }
    }
    return m;
  }

  /// The damped step of the loaded level, Jt^T (Jt Jt^T + lambda^2 I)^-1 et.
  void solve_level(int m, const SolveOptions<Scalar>& o, int l, JointVector& level_step) noexcept {
    const Scalar residual = et_.head(m).norm();
    // The trust-region factor is measured on the top level and scales its damping only: lower
    // levels keep the rule's damping, which also bounds their steps along directions where
    // Jt is only the rounding noise of the projector (float: ~eps cond(A) of the level above).
    detail::SymmetricFactor<Scalar, MaxRows>& factor = factors_[l];
    damping_squared_ =
        detail::damped_factor<Scalar, MaxRows>(A_, m, residual, o.damping, factor, l == 0 ? mu_ : Scalar(1))
            .damping_squared;
    y_.head(m) = et_.head(m);
    factor.solve_in_place(y_);
    level_step.setZero();
    if (m == MaxRows) {
      level_step.noalias() = Jt_.transpose() * y_;
    } else {
      for (int a = 0; a < m; ++a) level_step += y_[a] * Jt_.row(a).transpose();
    }
    level_factor_ = &factor;
  }

  /// P -= Jt^T (Jt Jt^T + shift I)^-1 Jt for the loaded level (thesis: P -= P Jt^T (...)^-1 Jt):
  /// with the factorisation's tiny shift only, never the step's damping. A damped projector
  /// I - Jt^T (Jt Jt^T + lambda^2 I)^-1 Jt keeps the fraction lambda^2 / (sigma^2 + lambda^2) of
  /// each direction of singular value sigma, and the lower level's step, which inverts J P,
  /// scales that leak back up to its full size: near a singularity (the bending knee) the lower
  /// level moved the higher level's joints as if unprojected. A damped step's A + shift I goes
  /// to `shifted` (the top level's is kept for correct_top_level()); returns the factor used.
  const detail::SymmetricFactor<Scalar, MaxRows>* project_out_level(
      int m, const SolveOptions<Scalar>& o, bool thesis,
      detail::SymmetricFactor<Scalar, MaxRows>& shifted) noexcept {
    const detail::SymmetricFactor<Scalar, MaxRows>* factor = level_factor_;
    const Scalar shift = detail::factor_shift<Scalar, MaxRows>(A_, m, o.damping);
    if (!(damping_squared_ == shift)) {                   // the step was damped: factor A + shift I alone
      if (!shifted.factor(A_, m, shift)) return nullptr;  // non-finite: leave P (the step is discarded)
      factor = &shifted;
    }
    for (int j = 0; j < NumJoints; ++j) {
      for (int a = 0; a < m; ++a) y_[a] = Jt_(a, j);
      factor->solve_in_place(y_);
      for (int a = 0; a < m; ++a) Z_(a, j) = y_[a];
    }
    Eigen::Matrix<Scalar, NumJoints, NumJoints> JtZ = Eigen::Matrix<Scalar, NumJoints, NumJoints>::Zero();
    for (int a = 0; a < m; ++a) JtZ += Jt_.row(a).transpose() * Z_.row(a);
    if (thesis) {
      P_ -= P_ * JtZ;
    } else {
      P_ -= JtZ;
    }
    return factor;
  }

  /// Removes joint j's direction from the room P (the projector onto the room's intersection with
  /// e_j's orthogonal complement, P - P e_j e_j^T P / P_jj); false when P leaves j no room.
  bool remove_from_room(int j) noexcept {
    const Scalar pjj = P_(j, j);
    if (!(pjj > Scalar(1e3) * capstep::detail::epsilon<Scalar>())) {
      const bool had =
          P_.col(j).cwiseAbs().maxCoeff() > Scalar(0) || P_.row(j).cwiseAbs().maxCoeff() > Scalar(0);
      P_.col(j).setZero();
      P_.row(j).setZero();
      return had;
    }
    const JointVector column = P_.col(j);
    const Eigen::Matrix<Scalar, 1, NumJoints> row = P_.row(j);
    P_.noalias() -= (column / pjj) * row;
    P_.col(j).setZero();  // exactly, not up to rounding
    P_.row(j).setZero();
    return true;
  }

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
  /// each step (the knee and ankle on their limits, sigma_min 1e-5). Only the leak: the top step's own damping residual
  /// e_0 - J_0 dq_top is left alone, or the top level would take a less damped step than the
  /// trust region chose for it (and than the same task alone takes).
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
  Scalar net_step = std::numeric_limits<Scalar>::max();  // max |dq| the last accepted step moved q
  for (int it = 0;; ++it) {
    // Errors only: the Jacobians are needed only when a step follows (not at the last q).
    kinematics::detail::forward_kinematics_unchecked(tree, q, poses_);
    evaluate(tree, stack, q, false);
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
      (void)accelerate(tree, stack, q, previous_error);
    if (rose() && !(level_count_ > 1 && top_within()) &&
        (mu_ < Scalar(16) || (lower_scale_ > Scalar(0) && level_count_ > 1)) && it < options.max_iterations) {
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
      evaluate(tree, stack, q, false);
    } else {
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
    if (geometric_ok && (!has_posture_ || lower_settled || lower_off || stalled)) return result;
    if (stalled && !geometric_ok && !escaped && options.limit_escape > Scalar(0)) {
      escaped = true;
      if (escape_limits(tree, q, options.limit_escape)) {
        stalled = false;
        previous_error = best_error = std::numeric_limits<Scalar>::max();  // a deliberate jump
        mu_ = Scalar(1);
        lower_scale_ = Scalar(1);
        continue;  // re-evaluate at the moved q (counts as an iteration)
      }
    }
    if (stalled) {
      result.status = geometric_ok ? Status::ok : Status::unreachable;
      return result;
    }
    if (it >= options.max_iterations) {
      result.status = Status::not_converged;
      return result;
    }
    JointVector dq;
    for (int i = 0; i < stack.count; ++i)
      (void)detail::task_jacobian<Kinds>(tree, poses_, stack.tasks[i], rows_[i]);
    compute_step(tree, stack, q, options, dq);
    stalled = dq.cwiseAbs().maxCoeff() < options.step_tolerance;
    const JointVector q_next = clamp_to_limits(tree, JointVector(q + dq));
    predicted_decrease_ = top_predicted_decrease(stack, JointVector(q_next - q));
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

template <typename Scalar, int NumJoints, int NumFrames, int MaxTasks, int MaxRows, TaskKinds Kinds>
void IkSolver<Scalar, NumJoints, NumFrames, MaxTasks, MaxRows, Kinds>::evaluate(const Tree& tree,
                                                                                const Stack& stack,
                                                                                const JointVector& q,
                                                                                bool with_jacobian) noexcept {
  position_error_ = orientation_error_ = top_error_ = Scalar(0);
  top_position_error_ = top_orientation_error_ = Scalar(0);
  has_posture_ = false;
  int top = stack.count > 0 ? stack.tasks[0].priority : 0;
  for (int i = 1; i < stack.count; ++i) top = stack.tasks[i].priority < top ? stack.tasks[i].priority : top;
  for (int i = 0; i < stack.count; ++i) {
    (void)detail::evaluate_task<Kinds>(tree, poses_, stack.tasks[i], q, stack.posture_reference,
                                       with_jacobian, rows_[i]);
    if (stack.tasks[i].priority == top) {
      top_error_ += rows_[i].e.head(rows_[i].rows).squaredNorm();
      if (rows_[i].position_error > top_position_error_) top_position_error_ = rows_[i].position_error;
      if (rows_[i].orientation_error > top_orientation_error_)
        top_orientation_error_ = rows_[i].orientation_error;
    }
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

template <typename Scalar, int NumJoints, int NumFrames, int MaxTasks, int MaxRows, TaskKinds Kinds>
void IkSolver<Scalar, NumJoints, NumFrames, MaxTasks, MaxRows, Kinds>::compute_step(
    const Tree& tree, const Stack& stack, const JointVector& q, const SolveOptions<Scalar>& o,
    JointVector& dq) noexcept {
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
  // The top level decides which joints are clamped, from its own step alone: of the joints its
  // step takes out of their limits, the one taken furthest is clamped there and removed from S,
  // and the level is re-solved in the others (at most NumJoints clamps). One joint per pass:
  // the joints a step overshoots together are not all needed at their limits. At a stretched
  // knee the minimum-norm step bends the hip and ankle rather than the knee; with the hip
  // fixed by its limits, the re-solved step moves the knee off its limit, which a knee clamped
  // in the same pass (for a rounding-sized push) could no longer do.
  // A lower level never clamps a joint for the top one.
  JointVector free = JointVector::Ones();
  JointVector dq_fixed = JointVector::Zero();
  JointVector level_step;
  int m = 0;
  for (int pass = 0; pass <= NumJoints; ++pass) {
    m = load_level(stack, 0, free, dq_fixed);
    solve_level(m, o, 0, level_step);
    dq = dq_fixed + level_step;
    const Scalar largest = dq.cwiseAbs().maxCoeff();
    const Scalar scale = largest > o.max_step ? o.max_step / largest : Scalar(1);
    int worst = -1;
    Scalar worst_overshoot = Scalar(0);
    Scalar worst_limit = Scalar(0);  // the limit the worst joint overshoots
    for (int j = 0; j < NumJoints; ++j) {
      if (free[j] == Scalar(0)) continue;
      const Scalar next = q[j] + scale * dq[j];
      const bool below = next < lo[j];
      const Scalar overshoot = below ? lo[j] - next : next - hi[j];
      if (overshoot > worst_overshoot) {
        worst = j;
        worst_overshoot = overshoot;
        worst_limit = below ? lo[j] : hi[j];
      }
    }
    if (worst < 0) break;
    free[worst] = Scalar(0);
    dq_fixed[worst] = worst_limit - q[worst];
  }
  // The projector is needed by lower levels and by the avoidance term only.
  if (level_count_ > 1 || avoid) {
    P_.setZero();
    P_.diagonal() = free;
    if (level_count_ > 1) Jt_top_.topRows(m) = Jt_.topRows(m);
    top_projector_ = project_out_level(m, o, thesis, projector_factor_);
  }
  top_rows_ = m;
  const JointVector dq_top = dq;
  if constexpr (has_lower_levels) {
    for (int l = 1; l < level_count_; ++l) {
      // A joint this level pushes out of its limits leaves the room of this level and of the
      // levels below (P loses that joint's direction), and the level is re-solved: a lower level
      // only moves joints the higher ones left free, within their limits.
      for (int pass = 0; pass <= NumJoints; ++pass) {
        m = load_level(stack, l, free, dq_fixed, thesis ? nullptr : &P_, &dq);
        solve_level(m, o, l, level_step);
        if (thesis) level_step = P_ * level_step;
        bool removed = false;
        for (int j = 0; j < NumJoints; ++j) {
          const Scalar next = q[j] + dq[j] + level_step[j];
          const bool out =
              (next < lo[j] && level_step[j] < Scalar(0)) || (next > hi[j] && level_step[j] > Scalar(0));
          if (out && remove_from_room(j)) removed = true;
        }
        if (!removed) break;
      }
      dq += level_step;
      // (Level l's own factorisation is not needed after its step: it takes the shifted one.)
      if (l + 1 < level_count_ || avoid) (void)project_out_level(m, o, thesis, factors_[l]);
    }
  }
  if (avoid) dq += P_ * g.cwiseProduct(free);
  if (lower_scale_ != Scalar(1)) dq = dq_top + lower_scale_ * (dq - dq_top);
  if constexpr (has_lower_levels) {
    if (level_count_ > 1 && !thesis) correct_top_level(stack, dq, dq_top);
  }
  // What the lower levels moved, after the correction took back what leaked into the top level
  // (before their cut: the stop rule asks whether they are at their optimum).
  lower_step_ = level_count_ > 1 || avoid ? (dq - dq_top).cwiseAbs().maxCoeff() : Scalar(0);
  if (lower_scale_ > Scalar(0)) lower_step_ /= lower_scale_;
  const Scalar largest = dq.cwiseAbs().maxCoeff();
  if (largest > o.max_step && (level_count_ > 1 || avoid)) {
    // Strict priority in the step bound too: the top level's step is scaled as the task's alone
    // would be, and the lower levels' part gets the room left (the largest t <= 1 keeping every
    // |dq_j| <= max_step). Scaling the sum let a lower level's large move (a posture pulling
    // the other leg) shorten the top step and lead it to another minimum of its error.
    const Scalar top_largest = dq_top.cwiseAbs().maxCoeff();
    const JointVector top =
        top_largest > o.max_step ? JointVector(dq_top * (o.max_step / top_largest)) : dq_top;
    const JointVector lower = dq - dq_top;
    Scalar t = Scalar(1);
    for (int j = 0; j < NumJoints; ++j) {
      if (!(std::abs(top[j] + lower[j]) > o.max_step)) continue;
      // |top_j| <= max_step: the room towards lower_j's sign is >= 0 and lower_j != 0.
      t = std::min(t, ((lower[j] > Scalar(0) ? o.max_step : -o.max_step) - top[j]) / lower[j]);
    }
    dq = top + t * lower;
    lower_step_ *= t;
  } else if (largest > o.max_step) {
    dq *= o.max_step / largest;
    lower_step_ *= o.max_step / largest;
  }
  if (!capstep::detail::all_finite(dq)) {
    dq.setZero();
    lower_step_ = std::numeric_limits<Scalar>::max();
  }
}

template <typename Scalar, int NumJoints, int NumFrames, int MaxTasks, int MaxRows, TaskKinds Kinds>
Scalar IkSolver<Scalar, NumJoints, NumFrames, MaxTasks, MaxRows, Kinds>::top_predicted_decrease(
    const Stack& stack, const JointVector& dq) noexcept {
  Scalar decrease = Scalar(0);
  int m = 0;
  for (int i = 0; i < stack.count; ++i) {
    if (stack.tasks[i].priority != levels_[0]) continue;
    const Rows& r = rows_[i];
    for (int k = 0; k < r.rows; ++k, ++m) {
      const Scalar Jdq = r.J.row(k).dot(dq);
      decrease += Jdq * (Scalar(2) * r.e[k] - Jdq);
      top_predicted_[m] = r.e[k] - Jdq;
    }
  }
  return decrease;
}

template <typename Scalar, int NumJoints, int NumFrames, int MaxTasks, int MaxRows, TaskKinds Kinds>
bool IkSolver<Scalar, NumJoints, NumFrames, MaxTasks, MaxRows, Kinds>::accelerate(
    const Tree& tree, const Stack& stack, JointVector& q, Scalar previous_error) noexcept {
  int m = 0;
  for (int i = 0; i < stack.count; ++i) {
    if (stack.tasks[i].priority != levels_[0]) continue;
    const Rows& r = rows_[i];
    for (int k = 0; k < r.rows; ++k, ++m) y_[m] = r.e[k] - top_predicted_[m];
  }
  factors_[0].solve_in_place(y_);
  const detail::RowsMatrix<Scalar, MaxRows, NumJoints>& Jt = level_count_ > 1 ? Jt_top_ : Jt_;
  JointVector a = JointVector::Zero();
  for (int r = 0; r < top_rows_; ++r) a += y_[r] * Jt.row(r).transpose();
  if (!capstep::detail::all_finite(a)) return false;
  const JointVector q_trial = q;
  q = clamp_to_limits(tree, JointVector(q_trial + a));
  kinematics::detail::forward_kinematics_unchecked(tree, q, poses_);
  evaluate(tree, stack, q, false);
  if (top_error_ < previous_error) return true;
  q = q_trial;
  kinematics::detail::forward_kinematics_unchecked(tree, q, poses_);
  evaluate(tree, stack, q, false);
  return false;
}

template <typename Scalar, int NumJoints, int NumFrames, int MaxTasks, int MaxRows, TaskKinds Kinds>
void IkSolver<Scalar, NumJoints, NumFrames, MaxTasks, MaxRows, Kinds>::correct_top_level(
    const Stack& stack, JointVector& dq, const JointVector& dq_top) noexcept {
  int m = 0;
  const JointVector leak = dq - dq_top;
  for (int i = 0; i < stack.count; ++i) {
    if (stack.tasks[i].priority != levels_[0]) continue;
    const Rows& r = rows_[i];
    for (int k = 0; k < r.rows; ++k, ++m) y_[m] = -r.J.row(k).dot(leak);
  }
  if (top_projector_ == nullptr) return;  // a non-finite factorisation: the step is discarded
  top_projector_->solve_in_place(y_);
  for (int a = 0; a < top_rows_; ++a) dq += y_[a] * Jt_top_.row(a).transpose();
}

}  // namespace ik
}  // namespace capstep
