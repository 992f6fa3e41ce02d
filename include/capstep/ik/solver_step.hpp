// One iteration's step of the prioritised IK (solver.hpp), out-of-line members of IkSolver: the
// task evaluation (errors, Jacobian rows, priority levels), the limit avoidance term, the top
// level's clamping (the joint its step takes furthest out of its limits is clamped there and
// removed from S, one per pass), the lower levels in the room the higher ones leave (a joint one
// pushes out leaves its room: P - P e_j e_j^T P / P_jj), the shifted projectors P_i = P_{i-1} -
// Jt_i^T (Jt_i Jt_i^T + shift I)^-1 Jt_i, the top level's leak correction dq -= Jt_0^T (Jt_0
// Jt_0^T + shift I)^-1 J_0 (dq - dq_top), the strict-priority step bound, the limit escape, the
// rotation re-weighting, and the geodesic acceleration v + J^# (e(q + v) - (e - J v)) (Transtrum
// & Sethna 2012). Why: docs/library.md, "The numeric IK, in detail".
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Core>

#include "capstep/ik/dls.hpp"
#include "capstep/ik/solve_types.hpp"
#include "capstep/ik/solver.hpp"
#include "capstep/ik/task.hpp"
#include "capstep/kinematics/forward.hpp"
#include "capstep/status.hpp"

namespace capstep {
namespace ik {

template <typename Scalar, int NumJoints, int NumFrames, int MaxTasks, int MaxRows, TaskKinds Kinds>
void IkSolver<Scalar, NumJoints, NumFrames, MaxTasks, MaxRows, Kinds>::evaluate(const Tree& tree,
                                                                                const Stack& stack,
                                                                                const JointVector& q,
                                                                                bool with_jacobian) noexcept {
  position_error_ = orientation_error_ = top_error_ = lower_error_ = Scalar(0);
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
    } else if constexpr (has_lower_levels) {
      lower_error_ += rows_[i].e.head(rows_[i].rows).squaredNorm();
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
bool IkSolver<Scalar, NumJoints, NumFrames, MaxTasks, MaxRows, Kinds>::reweight_top_rotation(
    const Stack& stack, const SolveOptions<Scalar>& o) noexcept {
  const Scalar ratio = o.position_tolerance / o.orientation_tolerance;
  const Scalar factor = ratio * ratio;
  if (!(factor > Scalar(0)) || !std::isfinite(factor) || factor == Scalar(1)) return false;
  reweighted_stack_ = stack;
  bool changed = false;
  for (int i = 0; i < stack.count; ++i) {
    Task<Scalar>& t = reweighted_stack_.tasks[i];
    if (t.priority != levels_[0] || t.kind != TaskKind::pose) continue;
    t.rotation_weight *= factor;
    changed = changed || t.rotation_weight > Scalar(0);
  }
  return changed;
}

template <typename Scalar, int NumJoints, int NumFrames, int MaxTasks, int MaxRows, TaskKinds Kinds>
bool IkSolver<Scalar, NumJoints, NumFrames, MaxTasks, MaxRows, Kinds>::escape_limits(
    const Tree& tree, const Stack& stack, JointVector& q, const SolveOptions<Scalar>& o) noexcept {
  // The top level's rows at q (poses_ are q's), every joint free: A = J J^T.
  for (int i = 0; i < stack.count; ++i)
    (void)detail::task_jacobian<Kinds>(tree, poses_, stack.tasks[i], rows_[i]);
  const int m = load_level(stack, 0, JointVector::Ones(), JointVector::Zero());
  const Scalar shift = detail::factor_shift<Scalar, MaxRows>(A_, m, o.damping);
  const bool factored = projector_factor_.factor(A_, m, shift);
  const Scalar eps2 = o.damping.singular_threshold * o.damping.singular_threshold;
  bool moved = false;
  for (int j = 0; j < NumJoints; ++j) {
    const Scalar lo = tree.lower_limits()[j], hi = tree.upper_limits()[j];
    if (!(hi > lo)) continue;
    const Scalar move = std::min(o.limit_escape, Scalar(0.5) * (hi - lo));
    const Scalar near = Scalar(0.01) * move;
    const bool at_lower = q[j] <= lo + near;
    if (!at_lower && !(q[j] >= hi - near)) continue;
    if (factored) {
      // Moved only if the other joints, following to first order, leave the top level's rows
      // changing by less than the damping rule's singular threshold epsilon per radian of it
      // (a direction the damped step leaves alone): c < epsilon, with c^2 = min_x |J_j - J_o x|^2
      // + shift |x|^2 = shift (1 - P_jj) / P_jj, P_jj = 1 - J_j^T (A + shift I)^-1 J_j. The
      // stretched knee on its limit (c ~ sigma_min; 2e-7 in CAPSTEP_SEED=18 case 91354) is moved;
      // a joint the target holds on its limit (c ~ |J_j|: there the hip yaw 0.67, roll 0.19)
      // stays: moving it only threw the iteration away from the target, and the damped steps
      // back took the knee onto its singular limit again.
      for (int a = 0; a < m; ++a) y_[a] = Jt_(a, j);
      projector_factor_.solve_in_place(y_);
      Scalar p = Scalar(1);
      for (int a = 0; a < m; ++a) p -= Jt_(a, j) * y_[a];
      if (!(shift * (Scalar(1) - p) < eps2 * p)) continue;
    }
    q[j] = at_lower ? lo + move : hi - move;
    moved = true;
  }
  return moved;
}

template <typename Scalar, int NumJoints, int NumFrames, int MaxTasks, int MaxRows, TaskKinds Kinds>
int IkSolver<Scalar, NumJoints, NumFrames, MaxTasks, MaxRows, Kinds>::load_level(
    const Stack& stack, int l, const JointVector& free, const JointVector& dq_fixed,
    const Eigen::Matrix<Scalar, NumJoints, NumJoints>* P, const JointVector* dq) noexcept {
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

template <typename Scalar, int NumJoints, int NumFrames, int MaxTasks, int MaxRows, TaskKinds Kinds>
void IkSolver<Scalar, NumJoints, NumFrames, MaxTasks, MaxRows, Kinds>::solve_level(
    int m, const SolveOptions<Scalar>& o, int l, JointVector& level_step) noexcept {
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

template <typename Scalar, int NumJoints, int NumFrames, int MaxTasks, int MaxRows, TaskKinds Kinds>
const detail::SymmetricFactor<Scalar, MaxRows>*
IkSolver<Scalar, NumJoints, NumFrames, MaxTasks, MaxRows, Kinds>::project_out_level(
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

template <typename Scalar, int NumJoints, int NumFrames, int MaxTasks, int MaxRows, TaskKinds Kinds>
bool IkSolver<Scalar, NumJoints, NumFrames, MaxTasks, MaxRows, Kinds>::remove_from_room(int j) noexcept {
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
